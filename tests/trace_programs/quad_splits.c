/* How Mesa splits quads, shown by smooth colours (lighting off): the same colour-per-vertex
 * quad and quad strip drawn by glBegin/glEnd, from a display list, by glDrawArrays, by
 * glDrawElements, by glMultiDrawElements and by glDrawArrays from a display list.
 * Single-buffered. */
#define GL_GLEXT_PROTOTYPES
#include <GL/glut.h>

static GLfloat quad_v[] = {0, 0, 0.8f, 0, 0.8f, 0.8f, 0, 0.8f};
static GLfloat quad_c[] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1};
static GLubyte quad_i[] = {0, 1, 2, 3};
static GLfloat strip_v[] = {0, 0, 0, 0.8f, 0.4f, 0, 0.4f, 0.8f, 0.8f, 0, 0.8f, 0.8f};
static GLfloat strip_c[] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1, 1, 0, 1, 0, 1, 1};

static void immediate(GLenum mode, const GLfloat *v, const GLfloat *c, int n, float dx, float dy)
{
    int i;
    glBegin(mode);
    for (i = 0; i < n; i++) {
        glColor3fv(c + 3 * i);
        glVertex2f(v[2 * i] + dx, v[2 * i + 1] + dy);
    }
    glEnd();
}

static void arrays(GLenum mode, int n, float dx, float dy, int indexed)
{
    glPushMatrix();
    glTranslatef(dx, dy, 0);
    if (indexed)
        glDrawElements(mode, n, GL_UNSIGNED_BYTE, quad_i);
    else
        glDrawArrays(mode, 0, n);
    glPopMatrix();
}

static void display(void)
{
    GLuint l = glGenLists(4);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    immediate(GL_QUADS, quad_v, quad_c, 4, -2.0, 0.1);
    glNewList(l, GL_COMPILE);
    immediate(GL_QUADS, quad_v, quad_c, 4, -1.0, 0.1);
    glEndList();
    glCallList(l);
    glEnableClientState(GL_VERTEX_ARRAY);
    glEnableClientState(GL_COLOR_ARRAY);
    glVertexPointer(2, GL_FLOAT, 0, quad_v);
    glColorPointer(3, GL_FLOAT, 0, quad_c);
    arrays(GL_QUADS, 4, 0.0, 0.1, 0);
    arrays(GL_QUADS, 4, 1.0, 0.1, 1);
    glNewList(l + 1, GL_COMPILE);
    arrays(GL_QUADS, 4, 1.0, -0.9, 0);
    glEndList();
    glCallList(l + 1);
    {
        const GLvoid *lists[1] = {quad_i};
        GLsizei counts[1] = {4};
        glPushMatrix();
        glTranslatef(2.0, 0.1, 0);
        glMultiDrawElements(GL_QUADS, counts, GL_UNSIGNED_BYTE, lists, 1);
        glPopMatrix();
    }

    glVertexPointer(2, GL_FLOAT, 0, strip_v);
    glColorPointer(3, GL_FLOAT, 0, strip_c);
    immediate(GL_QUAD_STRIP, strip_v, strip_c, 6, -2.0, -0.9);
    glNewList(l + 2, GL_COMPILE);
    immediate(GL_QUAD_STRIP, strip_v, strip_c, 6, -1.0, -0.9);
    glEndList();
    glCallList(l + 2);
    arrays(GL_QUAD_STRIP, 6, 0.0, -0.9, 0);
    glFlush();
}

static void reshape(int w, int h)
{
    glViewport(0, 0, w, h);
    glMatrixMode(GL_PROJECTION);
    glLoadIdentity();
    glOrtho(-2.1, 3.1, -1.1, 1.1, -1, 1);
    glMatrixMode(GL_MODELVIEW);
}

int main(int argc, char **argv)
{
    glutInit(&argc, argv);
    glutInitDisplayMode(GLUT_SINGLE | GLUT_RGB | GLUT_DEPTH);
    glutInitWindowSize(300, 120);
    glutCreateWindow(argv[0]);
    glEnable(GL_DEPTH_TEST);
    glutDisplayFunc(display);
    glutReshapeFunc(reshape);
    glutMainLoop();
    return 0;
}
