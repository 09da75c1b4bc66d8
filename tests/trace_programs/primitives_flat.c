/* Every polygon primitive in immediate mode, flat shaded with a colour per vertex and lighting
 * off, so each triangle shows GL's provoking vertex (Table 2.2); then the same shapes lit and
 * smooth with glMaterial changed between vertices. Single-buffered: the frame ends at glFlush. */
#include <GL/glut.h>

static void shape(GLenum mode, int n, const GLfloat (*v)[2], float dx, float dy)
{
    int i;
    static const GLfloat colors[8][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 0},
                                         {0, 1, 1}, {1, 0, 1}, {1, 1, 1}, {0.5, 0.25, 0}};
    glBegin(mode);
    for (i = 0; i < n; i++) {
        glColor3fv(colors[i % 8]);
        glVertex2f(v[i][0] + dx, v[i][1] + dy);
    }
    glEnd();
}

static const GLfloat tri[6][2] = {{0, 0}, {0.8, 0}, {0.4, 0.7}, {0.1, 0.8}, {0.9, 0.9}, {0.5, 1.0}};
static const GLfloat strip[6][2] = {{0, 0}, {0, 0.8}, {0.4, 0.1}, {0.4, 0.9}, {0.9, 0}, {0.9, 0.8}};
static const GLfloat fan[6][2] = {{0.45, 0.1}, {0.9, 0.3}, {0.8, 0.8}, {0.45, 0.95}, {0.1, 0.8}, {0, 0.3}};
static const GLfloat quads[8][2] = {{0, 0}, {0.4, 0}, {0.45, 0.4}, {0, 0.45},
                                    {0.5, 0.5}, {0.9, 0.5}, {0.9, 0.9}, {0.5, 0.95}};
static const GLfloat poly[6][2] = {{0.3, 0}, {0.7, 0.05}, {0.95, 0.5}, {0.7, 0.95}, {0.3, 0.9}, {0.05, 0.5}};

static void display(void)
{
    GLfloat pos[] = {0.3, 0.5, 1.0, 0.0};
    GLfloat blue[] = {0.2, 0.3, 1.0, 1.0}, gold[] = {1.0, 0.8, 0.2, 1.0};
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glShadeModel(GL_FLAT);
    shape(GL_TRIANGLES, 6, tri, -2.0, 0.1);
    shape(GL_TRIANGLE_STRIP, 6, strip, -1.0, 0.1);
    shape(GL_TRIANGLE_FAN, 6, fan, 0.0, 0.1);
    shape(GL_QUADS, 8, quads, 1.0, 0.1);
    shape(GL_QUAD_STRIP, 6, strip, -2.0, -1.0);
    shape(GL_POLYGON, 6, poly, -1.0, -1.0);
    glRectf(0.1, -0.9, 0.8, -0.2);

    glEnable(GL_LIGHTING);
    glEnable(GL_LIGHT0);
    glLightfv(GL_LIGHT0, GL_POSITION, pos);
    glShadeModel(GL_SMOOTH);
    glNormal3f(0.0, 0.0, 1.0);
    glBegin(GL_QUAD_STRIP);
    glMaterialfv(GL_FRONT, GL_DIFFUSE, blue);
    glVertex2f(1.0, -0.9);
    glVertex2f(1.0, -0.1);
    glMaterialfv(GL_FRONT, GL_DIFFUSE, gold);
    glNormal3f(0.3, 0.0, 0.95);
    glVertex2f(1.5, -0.9);
    glVertex2f(1.5, -0.1);
    glMaterialfv(GL_FRONT, GL_DIFFUSE, blue);
    glVertex2f(1.9, -0.9);
    glVertex2f(1.9, -0.1);
    glEnd();
    glFlush();
}

static void reshape(int w, int h)
{
    glViewport(0, 0, w, h);
    glMatrixMode(GL_PROJECTION);
    glLoadIdentity();
    glOrtho(-2.1, 2.1, -1.1, 1.2, -1.0, 1.0);
    glMatrixMode(GL_MODELVIEW);
    glLoadIdentity();
}

int main(int argc, char **argv)
{
    glutInit(&argc, argv);
    glutInitDisplayMode(GLUT_SINGLE | GLUT_RGB | GLUT_DEPTH);
    glutInitWindowSize(240, 140);
    glutCreateWindow(argv[0]);
    glEnable(GL_DEPTH_TEST);
    glutDisplayFunc(display);
    glutReshapeFunc(reshape);
    glutMainLoop();
    return 0;
}
