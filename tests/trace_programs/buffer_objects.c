/* GL 1.5 buffer objects under the fixed-function pipeline: an interleaved position / normal /
 * colour array and an index array in buffer objects, part of the colours replaced with
 * glBufferSubData, drawn lit with GL_COLOR_MATERIAL by glDrawElements at an offset into the
 * index buffer; then a client-memory glDrawArrays with the buffers unbound. Double-buffered. */
#define GL_GLEXT_PROTOTYPES
#include <GL/glut.h>
#include <GL/glext.h>
#include <stddef.h>
#include <math.h>

/* a ring of quads around the y axis: x y z  nx ny nz  r g b */
#define SEG 12
static GLfloat ring[2 * SEG][9];
static GLushort quads[SEG * 4 + 2];
static GLuint vbo[2];

static void init(void)
{
    int i;
    GLfloat pos[] = {1.0, 2.0, 3.0, 0.0}, spec[] = {0.6, 0.6, 0.6, 1.0};
    GLfloat blue[3] = {0.1f, 0.2f, 1.0f};
    for (i = 0; i < SEG; i++) {
        float a = 6.2831853f * i / SEG, c = (float)cos(a), s = (float)sin(a);
        int k;
        for (k = 0; k < 2; k++) {
            GLfloat *v = ring[2 * i + k];
            v[0] = 0.8f * c; v[1] = k ? 0.5f : -0.5f; v[2] = 0.8f * s;
            v[3] = c; v[4] = 0.0f; v[5] = s;
            v[6] = 0.5f + 0.5f * c; v[7] = 0.5f + 0.5f * s; v[8] = k ? 0.2f : 0.8f;
        }
    }
    quads[0] = quads[1] = 0;  /* skipped: the draw starts at an offset */
    for (i = 0; i < SEG; i++) {
        int j = (i + 1) % SEG;
        quads[2 + 4 * i] = 2 * i; quads[3 + 4 * i] = 2 * j;
        quads[4 + 4 * i] = 2 * j + 1; quads[5 + 4 * i] = 2 * i + 1;
    }
    glGenBuffers(2, vbo);
    glBindBuffer(GL_ARRAY_BUFFER, vbo[0]);
    glBufferData(GL_ARRAY_BUFFER, sizeof ring, ring, GL_STATIC_DRAW);
    glBufferSubData(GL_ARRAY_BUFFER, 6 * sizeof(GLfloat), sizeof blue, blue);  /* vertex 0's colour */
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, vbo[1]);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, sizeof quads, quads, GL_STATIC_DRAW);

    glClearColor(0.0, 0.0, 0.0, 0.0);
    glEnable(GL_DEPTH_TEST);
    glEnable(GL_LIGHTING);
    glEnable(GL_LIGHT0);
    glLightfv(GL_LIGHT0, GL_POSITION, pos);
    glMaterialfv(GL_FRONT_AND_BACK, GL_SPECULAR, spec);
    glMaterialf(GL_FRONT_AND_BACK, GL_SHININESS, 30.0);
    glLightModeli(GL_LIGHT_MODEL_TWO_SIDE, GL_TRUE);
    glColorMaterial(GL_FRONT_AND_BACK, GL_DIFFUSE);
}

static void display(void)
{
    static const GLfloat tri[] = {-1.6f, -1.0f, 0.0f, -0.6f, -1.0f, 0.0f, -1.1f, -0.2f, 0.0f};
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glPushMatrix();
    glTranslatef(0.4, 0.2, 0.0);
    glRotatef(25.0, 1.0, 0.0, 0.0);
    glBindBuffer(GL_ARRAY_BUFFER, vbo[0]);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, vbo[1]);
    glEnableClientState(GL_VERTEX_ARRAY);
    glEnableClientState(GL_NORMAL_ARRAY);
    glEnableClientState(GL_COLOR_ARRAY);
    glVertexPointer(3, GL_FLOAT, 9 * sizeof(GLfloat), (void *)0);
    glNormalPointer(GL_FLOAT, 9 * sizeof(GLfloat), (void *)(3 * sizeof(GLfloat)));
    glColorPointer(3, GL_FLOAT, 9 * sizeof(GLfloat), (void *)(6 * sizeof(GLfloat)));
    glEnable(GL_COLOR_MATERIAL);
    glDrawElements(GL_QUADS, SEG * 4, GL_UNSIGNED_SHORT, (void *)(2 * sizeof(GLushort)));
    glDisable(GL_COLOR_MATERIAL);
    glDisableClientState(GL_COLOR_ARRAY);
    glDisableClientState(GL_NORMAL_ARRAY);
    glPopMatrix();

    glBindBuffer(GL_ARRAY_BUFFER, 0);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, 0);
    glNormal3f(0.0, 0.0, 1.0);
    glVertexPointer(3, GL_FLOAT, 0, tri);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glDisableClientState(GL_VERTEX_ARRAY);
    glutSwapBuffers();
}

static void reshape(int w, int h)
{
    glViewport(0, 0, w, h);
    glMatrixMode(GL_PROJECTION);
    glLoadIdentity();
    glOrtho(-1.8, 1.8, -1.2, 1.2, -5.0, 5.0);
    glMatrixMode(GL_MODELVIEW);
    glLoadIdentity();
}

int main(int argc, char **argv)
{
    glutInit(&argc, argv);
    glutInitDisplayMode(GLUT_DOUBLE | GLUT_RGB | GLUT_DEPTH);
    glutInitWindowSize(240, 160);
    glutCreateWindow(argv[0]);
    init();
    glutDisplayFunc(display);
    glutReshapeFunc(reshape);
    glutMainLoop();
    return 0;
}
