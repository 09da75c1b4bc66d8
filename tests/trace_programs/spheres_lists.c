/* Three lit GLUT solids from display lists, state changed between draws: a flat-shaded
 * sphere, a torus under a second (spot) light, a cube with GL_COLOR_MATERIAL, and an unlit
 * colour-per-vertex quad strip helper. Double-buffered. */
#include <GL/glut.h>

static GLuint solids;

static void init(void)
{
    GLfloat white[] = {1.0, 1.0, 1.0, 1.0};
    GLfloat pos0[] = {2.0, 3.0, 4.0, 0.0};
    GLfloat pos1[] = {-1.0, 1.0, 2.0, 1.0};
    GLfloat red[] = {1.0, 0.3, 0.2, 1.0};
    GLfloat dir1[] = {0.5, -0.5, -1.0};
    GLfloat shiny[] = {40.0};
    GLfloat amb[] = {0.1, 0.1, 0.2, 1.0};

    glClearColor(0.1, 0.1, 0.15, 0.0);
    glEnable(GL_DEPTH_TEST);
    glLightfv(GL_LIGHT0, GL_POSITION, pos0);
    glLightfv(GL_LIGHT1, GL_DIFFUSE, red);
    glLightfv(GL_LIGHT1, GL_SPECULAR, white);
    glLightf(GL_LIGHT1, GL_SPOT_CUTOFF, 35.0);
    glLightf(GL_LIGHT1, GL_SPOT_EXPONENT, 8.0);
    glLightf(GL_LIGHT1, GL_LINEAR_ATTENUATION, 0.2);
    glLightModelfv(GL_LIGHT_MODEL_AMBIENT, amb);
    glMaterialfv(GL_FRONT, GL_SPECULAR, white);
    glMaterialfv(GL_FRONT, GL_SHININESS, shiny);
    glEnable(GL_LIGHTING);
    glEnable(GL_LIGHT0);

    solids = glGenLists(2);
    glNewList(solids, GL_COMPILE);
    glutSolidSphere(0.6, 18, 12);
    glEndList();
    glNewList(solids + 1, GL_COMPILE);
    glPushMatrix();
    glRotatef(30.0, 1.0, 0.0, 0.0);
    glCallList(solids);          /* nested */
    glPopMatrix();
    glEndList();
    (void)dir1;
}

static void display(void)
{
    GLfloat pos1[] = {-1.0, 1.0, 2.0, 1.0};
    GLfloat dir1[] = {0.5, -0.5, -1.0};
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);

    glPushMatrix();
    glTranslatef(-1.0, 0.6, 0.0);
    glShadeModel(GL_FLAT);
    glCallList(solids + 1);
    glShadeModel(GL_SMOOTH);
    glPopMatrix();

    glPushMatrix();
    glTranslatef(1.0, 0.6, 0.0);
    glLightfv(GL_LIGHT1, GL_POSITION, pos1);
    glLightfv(GL_LIGHT1, GL_SPOT_DIRECTION, dir1);
    glEnable(GL_LIGHT1);
    glRotatef(60.0, 1.0, 0.0, 0.0);
    glutSolidTorus(0.2, 0.45, 12, 20);
    glDisable(GL_LIGHT1);
    glPopMatrix();

    glPushMatrix();
    glTranslatef(-1.0, -0.8, 0.0);
    glRotatef(35.0, 1.0, 1.0, 0.0);
    glEnable(GL_COLOR_MATERIAL);
    glColorMaterial(GL_FRONT, GL_DIFFUSE);
    glColor3f(0.2, 0.8, 0.3);
    glEnable(GL_NORMALIZE);
    glScalef(1.5, 1.5, 1.5);
    glutSolidCube(0.5);
    glDisable(GL_NORMALIZE);
    glDisable(GL_COLOR_MATERIAL);
    glPopMatrix();

    glDisable(GL_LIGHTING);
    glBegin(GL_QUAD_STRIP);
    glColor3ub(255, 0, 0);   glVertex2f(0.3, -1.3);
    glColor3ub(0, 255, 0);   glVertex2f(0.3, -0.4);
    glColor3ub(0, 0, 255);   glVertex2f(1.0, -1.2);
    glColor3ub(255, 255, 0); glVertex2f(1.0, -0.5);
    glColor3ub(0, 255, 255); glVertex2f(1.6, -1.3);
    glColor3ub(255, 0, 255); glVertex2f(1.6, -0.4);
    glEnd();
    glEnable(GL_LIGHTING);
    glutSwapBuffers();
}

static void reshape(int w, int h)
{
    glViewport(0, 0, (GLsizei)w, (GLsizei)h);
    glMatrixMode(GL_PROJECTION);
    glLoadIdentity();
    gluPerspective(45.0, (GLfloat)w / (GLfloat)h, 1.0, 20.0);
    glMatrixMode(GL_MODELVIEW);
    glLoadIdentity();
    gluLookAt(0.0, 0.0, 5.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0);
}

int main(int argc, char **argv)
{
    glutInit(&argc, argv);
    glutInitDisplayMode(GLUT_DOUBLE | GLUT_RGB | GLUT_DEPTH);
    glutInitWindowSize(200, 160);
    glutCreateWindow(argv[0]);
    init();
    glutDisplayFunc(display);
    glutReshapeFunc(reshape);
    glutMainLoop();
    return 0;
}
