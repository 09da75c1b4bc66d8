/* Vertex arrays in client memory: glInterleavedArrays and glMultiDrawArrays; glDrawArrays on
 * an interleaved (strided) array with
 * colours under GL_COLOR_MATERIAL, glDrawElements with unsigned-byte indices, glDrawRangeElements,
 * glArrayElement inside glBegin, all compiled into display lists called with glCallLists;
 * a glutSolidTeapot with culling and glPushAttrib/glPopAttrib around a state change; the
 * GL_SEPARATE_SPECULAR_COLOR light model. Double-buffered. */
#define GL_GLEXT_PROTOTYPES
#include <GL/glut.h>

static GLfloat inter[] = { /* x y z  r g b a */
    -0.5f, -0.5f, 0.0f, 1, 0, 0, 1,   0.5f, -0.5f, 0.0f, 0, 1, 0, 1,
    -0.5f,  0.5f, 0.2f, 0, 0, 1, 1,   0.5f,  0.5f, 0.2f, 1, 1, 0, 1,
    -0.5f,  1.0f, 0.0f, 1, 0, 1, 1,   0.5f,  1.0f, 0.0f, 0, 1, 1, 1};
static GLfloat pyr_v[] = {0, 0.6f, 0,  -0.5f, -0.3f, 0.5f,  0.5f, -0.3f, 0.5f,  0.5f, -0.3f, -0.5f,  -0.5f, -0.3f, -0.5f};
static GLfloat pyr_n[] = {0, 1, 0,  -0.6f, 0.3f, 0.7f,  0.6f, 0.3f, 0.7f,  0.6f, 0.3f, -0.7f,  -0.6f, 0.3f, -0.7f};
static GLubyte pyr_i[] = {0, 1, 2, 0, 2, 3, 0, 3, 4, 0, 4, 1};
static GLushort fan_i[] = {0, 1, 2, 3, 4, 1};
static GLfloat c4f_n3f_v3f[] = { /* two quads of a roof, GL_C4F_N3F_V3F */
    1, 0.5f, 0, 1,  0, 0.7f, 0.7f,  -0.6f, 0.0f, 0.3f,   1, 1, 0, 1,  0, 0.7f, 0.7f,  0.6f, 0.0f, 0.3f,
    0, 1, 0.5f, 1,  0, 0.7f, 0.7f,  0.6f, 0.3f, 0.0f,    0, 0.5f, 1, 1,  0, 0.7f, 0.7f,  -0.6f, 0.3f, 0.0f,
    1, 0, 1, 1,  0, 0.7f, -0.7f,  -0.6f, 0.3f, 0.0f,     1, 0, 0, 1,  0, 0.7f, -0.7f,  0.6f, 0.3f, 0.0f,
    1, 1, 1, 1,  0, 0.7f, -0.7f,  0.6f, 0.0f, -0.3f,     0, 0, 1, 1,  0, 0.7f, -0.7f,  -0.6f, 0.0f, -0.3f};
static GLint roof_first[] = {0, 4};
static GLsizei roof_count[] = {4, 4};

static void init(void)
{
    GLuint base = glGenLists(3);
    GLfloat pos[] = {-1, 2, 3, 0}, spec[] = {1, 1, 1, 1}, shine[] = {80};
    glClearColor(0.2, 0.2, 0.2, 1.0);
    glEnable(GL_DEPTH_TEST);
    glEnable(GL_LIGHTING);
    glEnable(GL_LIGHT0);
    glLightfv(GL_LIGHT0, GL_POSITION, pos);
    glLightModeli(GL_LIGHT_MODEL_COLOR_CONTROL, GL_SEPARATE_SPECULAR_COLOR);
    glMaterialfv(GL_FRONT, GL_SPECULAR, spec);
    glMaterialfv(GL_FRONT, GL_SHININESS, shine);

    glEnableClientState(GL_VERTEX_ARRAY);
    glEnableClientState(GL_COLOR_ARRAY);
    glVertexPointer(3, GL_FLOAT, 7 * sizeof(GLfloat), inter);
    glColorPointer(4, GL_FLOAT, 7 * sizeof(GLfloat), inter + 3);
    glNewList(base, GL_COMPILE);
    glEnable(GL_COLOR_MATERIAL);
    glNormal3f(0, 0, 1);
    glDrawArrays(GL_TRIANGLE_STRIP, 0, 6);
    glDisable(GL_COLOR_MATERIAL);
    glEndList();
    glDisableClientState(GL_COLOR_ARRAY);

    glEnableClientState(GL_NORMAL_ARRAY);
    glVertexPointer(3, GL_FLOAT, 0, pyr_v);
    glNormalPointer(GL_FLOAT, 0, pyr_n);
    glNewList(base + 1, GL_COMPILE);
    glDrawElements(GL_TRIANGLES, 12, GL_UNSIGNED_BYTE, pyr_i);
    glEndList();
    glNewList(base + 2, GL_COMPILE);
    glBegin(GL_TRIANGLE_FAN);
    glArrayElement(0);
    glArrayElement(4);
    glArrayElement(3);
    glEnd();
    glEndList();
    glListBase(base);
}

static void display(void)
{
    static const GLubyte order[] = {0, 1, 2};
    GLfloat gold[] = {0.8, 0.6, 0.2, 1};
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glPushMatrix();
    glTranslatef(-1.3, -0.3, 0);
    glCallLists(1, GL_UNSIGNED_BYTE, order);
    glTranslatef(1.1, 0.3, 0);
    glRotatef(25, 1, 0, 0);
    glRotatef(30, 0, 1, 0);
    glCallLists(2, GL_UNSIGNED_BYTE, order + 1);
    glPopMatrix();

    glPushMatrix();
    glTranslatef(0.0, -0.9, 0.0);
    glRotatef(-60, 1, 0, 0);
    glDrawRangeElements(GL_TRIANGLE_FAN, 0, 4, 6, GL_UNSIGNED_SHORT, fan_i);
    glPopMatrix();

    glPushAttrib(GL_LIGHTING_BIT | GL_POLYGON_BIT);
    glMaterialfv(GL_FRONT, GL_DIFFUSE, gold);
    glEnable(GL_CULL_FACE);
    glFrontFace(GL_CW);          /* freeglut's teapot patches wind clockwise */
    glPushMatrix();
    glTranslatef(1.2, 0.0, 0.0);
    glRotatef(20, 1, 0, 0);
    glutSolidTeapot(0.5);
    glPopMatrix();
    glPopAttrib();
    glPushMatrix();
    glTranslatef(1.3, -0.9, 0.0);
    glutSolidSphere(0.3, 12, 8);
    glPopMatrix();

    glPushMatrix();                    /* interleaved arrays, drawn twice by glMultiDrawArrays */
    glTranslatef(-1.3, -1.0, 0.0);
    glRotatef(30, 1, 0, 0);
    glInterleavedArrays(GL_C4F_N3F_V3F, 0, c4f_n3f_v3f);
    glEnable(GL_COLOR_MATERIAL);
    glMultiDrawArrays(GL_QUADS, roof_first, roof_count, 2);
    glDisable(GL_COLOR_MATERIAL);
    glDisableClientState(GL_COLOR_ARRAY);
    glDisableClientState(GL_NORMAL_ARRAY);
    glDisableClientState(GL_VERTEX_ARRAY);
    glPopMatrix();
    glutSwapBuffers();
}

static void reshape(int w, int h)
{
    glViewport(0, 0, w, h);
    glMatrixMode(GL_PROJECTION);
    glLoadIdentity();
    gluPerspective(40.0, (double)w / h, 1.0, 30.0);
    glMatrixMode(GL_MODELVIEW);
    glLoadIdentity();
    gluLookAt(0, 0.5, 5, 0, 0, 0, 0, 1, 0);
}

int main(int argc, char **argv)
{
    glutInit(&argc, argv);
    glutInitDisplayMode(GLUT_DOUBLE | GLUT_RGB | GLUT_DEPTH);
    glutInitWindowSize(260, 200);
    glutCreateWindow(argv[0]);
    init();
    glutDisplayFunc(display);
    glutReshapeFunc(reshape);
    glutMainLoop();
    return 0;
}
