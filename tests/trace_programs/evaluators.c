/* Bezier evaluators: a bicubic patch with GL_AUTO_NORMAL through glMapGrid2f/glEvalMesh2, a
 * rational (GL_MAP2_VERTEX_4) patch, and a patch with GL_MAP2_NORMAL and GL_MAP2_COLOR_4
 * evaluated point by point with glEvalCoord2f and glEvalPoint2 inside glBegin, under
 * GL_COLOR_MATERIAL, flat shaded. Double-buffered. */
#include <GL/glut.h>

static GLfloat patch[4][4][3], rational[3][3][4];
static GLfloat normals[2][2][3] = {{{-0.3, -0.3, 1}, {0.3, -0.3, 1}}, {{-0.3, 0.3, 1}, {0.3, 0.3, 1}}};
static GLfloat colors[2][2][4] = {{{1, 0, 0, 1}, {0, 1, 0, 1}}, {{0, 0, 1, 1}, {1, 1, 0, 1}}};
static GLfloat flat[2][2][3] = {{{-0.5, -0.5, 0}, {0.5, -0.5, 0}}, {{-0.5, 0.5, 0}, {0.5, 0.5, 0}}};

static void init(void)
{
    int i, j;
    GLfloat diffuse[] = {0.6, 0.6, 0.9, 1.0}, spec[] = {1, 1, 1, 1}, shine[] = {60};
    GLfloat pos[] = {1.0, 1.0, 2.0, 0.0};
    for (i = 0; i < 4; i++)
        for (j = 0; j < 4; j++) {
            patch[i][j][0] = 0.33f * j - 0.5f;
            patch[i][j][1] = 0.33f * i - 0.5f;
            patch[i][j][2] = (i == 1 || i == 2) && (j == 1 || j == 2) ? 0.7f : (i + j) * 0.05f - 0.2f;
        }
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) {
            GLfloat w = (i == 1 && j == 1) ? 2.0f : 1.0f;
            rational[i][j][0] = (0.5f * j - 0.5f) * w;
            rational[i][j][1] = (0.5f * i - 0.5f) * w;
            rational[i][j][2] = ((i == 1) != (j == 1) ? 0.3f : 0.0f) * w;
            rational[i][j][3] = w;
        }
    glClearColor(0.05, 0.05, 0.05, 0.0);
    glEnable(GL_DEPTH_TEST);
    glEnable(GL_LIGHTING);
    glEnable(GL_LIGHT0);
    glLightfv(GL_LIGHT0, GL_POSITION, pos);
    glMaterialfv(GL_FRONT, GL_DIFFUSE, diffuse);
    glMaterialfv(GL_FRONT, GL_SPECULAR, spec);
    glMaterialfv(GL_FRONT, GL_SHININESS, shine);
}

static void display(void)
{
    int i, j;
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);

    glPushMatrix();
    glTranslatef(-1.2, 0.0, 0.0);
    glRotatef(-30.0, 1.0, 0.0, 0.0);
    glMap2f(GL_MAP2_VERTEX_3, 0, 1, 3, 4, 0, 1, 12, 4, &patch[0][0][0]);
    glEnable(GL_MAP2_VERTEX_3);
    glEnable(GL_AUTO_NORMAL);
    glMapGrid2f(10, 0.0, 1.0, 8, 0.0, 1.0);
    glEvalMesh2(GL_FILL, 0, 10, 0, 8);
    glDisable(GL_MAP2_VERTEX_3);
    glPopMatrix();

    glPushMatrix();
    glTranslatef(0.0, 0.0, 0.0);
    glRotatef(-35.0, 1.0, 0.0, 0.0);
    glMap2f(GL_MAP2_VERTEX_4, 0, 1, 4, 3, 0, 1, 12, 3, &rational[0][0][0]);
    glEnable(GL_MAP2_VERTEX_4);
    glMapGrid2f(12, 0.0, 1.0, 12, 0.0, 1.0);
    glEvalMesh2(GL_FILL, 0, 12, 0, 12);
    glDisable(GL_MAP2_VERTEX_4);
    glDisable(GL_AUTO_NORMAL);
    glPopMatrix();

    glPushMatrix();
    glTranslatef(1.2, 0.0, 0.0);
    glRotatef(-20.0, 1.0, 0.0, 0.0);
    glMap2f(GL_MAP2_VERTEX_3, 0, 1, 3, 2, 0, 1, 6, 2, &flat[0][0][0]);
    glMap2f(GL_MAP2_NORMAL, 0, 1, 3, 2, 0, 1, 6, 2, &normals[0][0][0]);
    glMap2f(GL_MAP2_COLOR_4, 0, 1, 4, 2, 0, 1, 8, 2, &colors[0][0][0]);
    glEnable(GL_MAP2_VERTEX_3);
    glEnable(GL_MAP2_NORMAL);
    glEnable(GL_MAP2_COLOR_4);
    glEnable(GL_COLOR_MATERIAL);
    glShadeModel(GL_FLAT);
    for (j = 0; j < 4; j++) {
        glBegin(GL_TRIANGLE_STRIP);
        for (i = 0; i <= 4; i++) {
            glEvalCoord2f(i / 4.0f, j / 4.0f);
            glEvalCoord2f(i / 4.0f, (j + 1) / 4.0f);
        }
        glEnd();
    }
    glShadeModel(GL_SMOOTH);
    glMapGrid2f(4, 0.0, 1.0, 4, 0.0, 1.0);
    glTranslatef(0.0, -1.1, 0.0);
    glBegin(GL_QUADS);
    for (j = 0; j < 4; j++)
        for (i = 0; i < 4; i++) {
            glEvalPoint2(i, j);
            glEvalPoint2(i + 1, j);
            glEvalPoint2(i + 1, j + 1);
            glEvalPoint2(i, j + 1);
        }
    glEnd();
    glDisable(GL_COLOR_MATERIAL);
    glPopMatrix();
    glutSwapBuffers();
}

static void reshape(int w, int h)
{
    glViewport(0, 0, w, h);
    glMatrixMode(GL_PROJECTION);
    glLoadIdentity();
    glOrtho(-2.0, 2.0, -1.8, 1.0, -5.0, 5.0);
    glMatrixMode(GL_MODELVIEW);
    glLoadIdentity();
}

int main(int argc, char **argv)
{
    glutInit(&argc, argv);
    glutInitDisplayMode(GLUT_DOUBLE | GLUT_RGB | GLUT_DEPTH);
    glutInitWindowSize(280, 200);
    glutCreateWindow(argv[0]);
    init();
    glutDisplayFunc(display);
    glutReshapeFunc(reshape);
    glutMainLoop();
    return 0;
}
