/* GL_COLOR_MATERIAL as programs of the period use it: enabled with a colour already current
 * over a diffuse glMaterial just set (Mesa lights with that glMaterial value until the next
 * glColor), glColor after enabling,
 * glColor between vertices, GL_AMBIENT_AND_DIFFUSE on both faces, and the material keeping
 * the last tracked colour once disabled. Lit rectangles facing a light on the z axis, so each
 * value can be worked out by hand. Single-buffered. */
#include <GL/glut.h>

static void rect(float x, float y)
{
    glNormal3f(0.0, 0.0, 1.0);
    glRectf(x, y, x + 0.8f, y + 0.8f);
}

static void display(void)
{
    GLfloat grey[] = {0.5, 0.5, 0.5, 1.0}, dir[] = {0.0, 0.0, 1.0, 0.0};
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glLightfv(GL_LIGHT0, GL_POSITION, dir);
    glEnable(GL_LIGHTING);
    glEnable(GL_LIGHT0);
    glMaterialfv(GL_FRONT, GL_DIFFUSE, grey);

    glColor3f(0.9, 0.2, 0.2);
    glColorMaterial(GL_FRONT, GL_DIFFUSE);
    glEnable(GL_COLOR_MATERIAL);
    rect(-1.8, 0.1);                 /* Mesa: kd = 0.5 (the glMaterial value) */
    glColor3f(0.2, 0.9, 0.2);
    rect(-0.9, 0.1);                 /* kd = the colour */
    glBegin(GL_QUADS);               /* a colour per vertex */
    glColor3f(1, 0, 0); glVertex2f(0.0, 0.1);
    glColor3f(0, 1, 0); glVertex2f(0.8, 0.1);
    glColor3f(0, 0, 1); glVertex2f(0.8, 0.9);
    glColor3f(1, 1, 0); glVertex2f(0.0, 0.9);
    glEnd();
    glColor3f(0.3, 0.3, 0.8);
    glDisable(GL_COLOR_MATERIAL);
    rect(0.9, 0.1);                  /* kd keeps (0.3, 0.3, 0.8) */

    glColorMaterial(GL_FRONT_AND_BACK, GL_AMBIENT_AND_DIFFUSE);
    glEnable(GL_COLOR_MATERIAL);
    glColor3f(0.8, 0.6, 0.1);
    rect(-1.8, -0.9);
    glShadeModel(GL_FLAT);
    glBegin(GL_TRIANGLE_FAN);
    glColor3f(0.2, 0.4, 1.0); glVertex2f(-0.5, -0.5);
    glColor3f(1.0, 0.4, 0.2); glVertex2f(-0.9, -0.9);
    glColor3f(0.4, 1.0, 0.2); glVertex2f(-0.1, -0.9);
    glColor3f(1.0, 1.0, 1.0); glVertex2f(-0.1, -0.1);
    glColor3f(0.6, 0.1, 0.6); glVertex2f(-0.9, -0.1);
    glEnd();
    glDisable(GL_COLOR_MATERIAL);
    glShadeModel(GL_SMOOTH);
    rect(0.0, -0.9);                 /* ambient and diffuse keep (0.6, 0.1, 0.6) */
    glFlush();
}

static void reshape(int w, int h)
{
    glViewport(0, 0, w, h);
    glMatrixMode(GL_PROJECTION);
    glLoadIdentity();
    glOrtho(-2.0, 2.0, -1.0, 1.0, -1.0, 1.0);
    glMatrixMode(GL_MODELVIEW);
    glLoadIdentity();
}

int main(int argc, char **argv)
{
    glutInit(&argc, argv);
    glutInitDisplayMode(GLUT_SINGLE | GLUT_RGB | GLUT_DEPTH);
    glutInitWindowSize(200, 100);
    glutCreateWindow(argv[0]);
    glEnable(GL_DEPTH_TEST);
    glutDisplayFunc(display);
    glutReshapeFunc(reshape);
    glutMainLoop();
    return 0;
}
