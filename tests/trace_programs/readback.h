/* Forced include for the legacy-program tests: gcc -include readback.h prog.c ...
 *
 * At the program's own glutSwapBuffers, glFlush or glFinish the colour buffer it drew into is
 * read with glReadPixels and written to the file named by $GL_READBACK ("RGBA8 W H\n", then
 * W*H*4 bytes, bottom row first, as GL returns them), and the program exits: the frame GL drew,
 * with the program's own code otherwise unchanged. The real call is made first, so the trace
 * holds it (apitrace counts frames at SwapBuffers, or glFlush/glFinish when single-buffered).
 */
#ifndef GL_LIGHTING_READBACK_H
#define GL_LIGHTING_READBACK_H
#include <GL/glut.h>
#include <stdio.h>
#include <stdlib.h>

static void readback_write(GLenum buffer)
{
    const char *path = getenv("GL_READBACK");
    GLint vp[4];
    int w = glutGet(GLUT_WINDOW_WIDTH), h = glutGet(GLUT_WINDOW_HEIGHT);
    unsigned char *pixels;
    FILE *f;
    (void)vp;
    if (!path || w <= 0 || h <= 0)
        return;
    pixels = malloc((size_t)w * h * 4);
    glReadBuffer(buffer);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, pixels);
    f = fopen(path, "wb");
    if (f) {
        fprintf(f, "RGBA8 %d %d\n", w, h);
        fwrite(pixels, 4, (size_t)w * h, f);
        fclose(f);
    }
    free(pixels);
}

static GLenum readback_draw_buffer(void)
{
    GLint b;
    glGetIntegerv(GL_DRAW_BUFFER, &b);
    return (GLenum)b;
}

static void readback_swap(void)
{
    readback_write(GL_BACK);
    glutSwapBuffers();
    exit(0);
}

static void readback_flush(void)
{
    glFlush();
    readback_write(readback_draw_buffer());
    exit(0);
}

static void readback_finish(void)
{
    glFinish();
    readback_write(readback_draw_buffer());
    exit(0);
}

#define glutSwapBuffers readback_swap
#define glFlush readback_flush
#define glFinish readback_finish
#endif
