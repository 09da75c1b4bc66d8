/* GLU quadrics (sphere, cylinder, disk) and a GLU NURBS surface, lit two-sided with back-face
 * culling on some draws, glFrontFace(GL_CW) on one, GL_RESCALE_NORMAL under a uniform scale,
 * and a light moved by a modelling transform. Double-buffered. */
#include <GL/glut.h>

static GLUquadricObj *quad;
static GLUnurbsObj *nurb;
static GLfloat ctl[4][4][3];

static void init(void)
{
    int u, v;
    GLfloat spec[] = {0.8, 0.8, 0.8, 1.0}, shine[] = {25.0};
    GLfloat back[] = {0.9, 0.2, 0.2, 1.0};
    glClearColor(0.0, 0.0, 0.0, 0.0);
    glEnable(GL_DEPTH_TEST);
    glEnable(GL_LIGHTING);
    glEnable(GL_LIGHT0);
    glLightModeli(GL_LIGHT_MODEL_TWO_SIDE, GL_TRUE);
    glLightModeli(GL_LIGHT_MODEL_LOCAL_VIEWER, GL_TRUE);
    glMaterialfv(GL_FRONT_AND_BACK, GL_SPECULAR, spec);
    glMaterialfv(GL_FRONT_AND_BACK, GL_SHININESS, shine);
    glMaterialfv(GL_BACK, GL_DIFFUSE, back);
    quad = gluNewQuadric();
    gluQuadricNormals(quad, GLU_SMOOTH);
    nurb = gluNewNurbsRenderer();
    gluNurbsProperty(nurb, GLU_SAMPLING_TOLERANCE, 25.0);
    gluNurbsProperty(nurb, GLU_DISPLAY_MODE, GLU_FILL);
    for (u = 0; u < 4; u++)
        for (v = 0; v < 4; v++) {
            ctl[u][v][0] = 0.5f * (u - 1.5f);
            ctl[u][v][1] = 0.5f * (v - 1.5f);
            ctl[u][v][2] = ((u == 1 || u == 2) && (v == 1 || v == 2)) ? 0.6f : -0.2f;
        }
}

static void display(void)
{
    GLfloat knots[8] = {0, 0, 0, 0, 1, 1, 1, 1};
    GLfloat lpos[] = {0.0, 0.0, 3.0, 1.0};
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glPushMatrix();
    glRotatef(30.0, 0.0, 1.0, 0.0);
    glLightfv(GL_LIGHT0, GL_POSITION, lpos);
    glPopMatrix();

    glPushMatrix();
    glTranslatef(-1.1, 0.6, 0.0);
    glEnable(GL_CULL_FACE);
    gluSphere(quad, 0.5, 16, 12);
    glDisable(GL_CULL_FACE);
    glPopMatrix();

    glPushMatrix();
    glTranslatef(0.2, 0.5, 0.0);
    glRotatef(-70.0, 1.0, 0.0, 0.0);
    gluCylinder(quad, 0.35, 0.15, 0.8, 14, 3);   /* open: its inside is lit with the back material */
    glPopMatrix();

    glPushMatrix();
    glTranslatef(1.3, 0.6, 0.0);
    glRotatef(-40.0, 1.0, 0.0, 0.0);
    glEnable(GL_RESCALE_NORMAL);
    glScalef(0.5, 0.5, 0.5);
    glFrontFace(GL_CW);
    gluDisk(quad, 0.3, 1.0, 16, 3);
    glFrontFace(GL_CCW);
    glDisable(GL_RESCALE_NORMAL);
    glPopMatrix();

    glPushMatrix();
    glTranslatef(0.0, -0.8, 0.0);
    glRotatef(-50.0, 1.0, 0.0, 0.0);
    glEnable(GL_AUTO_NORMAL);
    glEnable(GL_NORMALIZE);
    gluBeginSurface(nurb);
    gluNurbsSurface(nurb, 8, knots, 8, knots, 4 * 3, 3, &ctl[0][0][0], 4, 4, GL_MAP2_VERTEX_3);
    gluEndSurface(nurb);
    glDisable(GL_NORMALIZE);
    glPopMatrix();
    glutSwapBuffers();
}

static void reshape(int w, int h)
{
    glViewport(0, 0, w, h);
    glMatrixMode(GL_PROJECTION);
    glLoadIdentity();
    glFrustum(-0.6, 0.6, -0.5, 0.5, 1.5, 20.0);
    glMatrixMode(GL_MODELVIEW);
    glLoadIdentity();
    glTranslatef(0.0, 0.0, -4.0);
}

int main(int argc, char **argv)
{
    glutInit(&argc, argv);
    glutInitDisplayMode(GLUT_DOUBLE | GLUT_RGB | GLUT_DEPTH);
    glutInitWindowSize(240, 200);
    glutCreateWindow(argv[0]);
    init();
    glutDisplayFunc(display);
    glutReshapeFunc(reshape);
    glutMainLoop();
    return 0;
}
