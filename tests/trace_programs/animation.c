/* An animated program: an idle callback turns a lit torus by 30 degrees per frame and changes
 * its material colour; it exits by itself after three frames (without the readback it draws
 * all three). Double-buffered, so apitrace counts a frame at each glutSwapBuffers. */
#include <GL/glut.h>
#include <stdlib.h>

static int frame = 0;

static void display(void)
{
    GLfloat colour[4] = {0.2f + 0.3f * frame, 0.5f, 0.8f - 0.3f * frame, 1.0f};
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glMaterialfv(GL_FRONT, GL_AMBIENT_AND_DIFFUSE, colour);
    glPushMatrix();
    glRotatef(30.0f * frame, 0.0, 0.0, 1.0);
    glRotatef(50.0, 1.0, 0.0, 0.0);
    glutSolidTorus(0.3, 0.8, 10, 18);
    glPopMatrix();
    glutSwapBuffers();
    if (++frame == 3)
        exit(0);
}

static void idle(void)
{
    glutPostRedisplay();
}

static void reshape(int w, int h)
{
    glViewport(0, 0, w, h);
    glMatrixMode(GL_PROJECTION);
    glLoadIdentity();
    glOrtho(-1.5, 1.5, -1.2, 1.2, -5.0, 5.0);
    glMatrixMode(GL_MODELVIEW);
    glLoadIdentity();
}

int main(int argc, char **argv)
{
    GLfloat pos[] = {1.0, 1.0, 2.0, 0.0};
    glutInit(&argc, argv);
    glutInitDisplayMode(GLUT_DOUBLE | GLUT_RGB | GLUT_DEPTH);
    glutInitWindowSize(150, 120);
    glutCreateWindow(argv[0]);
    glEnable(GL_DEPTH_TEST);
    glEnable(GL_LIGHTING);
    glEnable(GL_LIGHT0);
    glLightfv(GL_LIGHT0, GL_POSITION, pos);
    glutDisplayFunc(display);
    glutReshapeFunc(reshape);
    glutIdleFunc(idle);
    glutMainLoop();
    return 0;
}
