"""import-trace refuses bad input with `error: ...`, exit code 2 and no output file; what a
scene cannot hold is counted in the summary line, never dropped silently."""
import os
import subprocess

import pytest

import trace_capture as tc

LEGACY_EXTRAS = r"""
#include <GL/glut.h>
static void display(void)
{
    GLfloat pos[] = {0, 0, 1, 0};
    glClear(GL_COLOR_BUFFER_BIT);
    glEnable(GL_LIGHTING); glEnable(GL_LIGHT0); glLightfv(GL_LIGHT0, GL_POSITION, pos);
    glEnable(GL_FOG);
    glutSolidSphere(0.5, 8, 6);
    glDisable(GL_FOG);
    glBegin(GL_LINES); glVertex2f(-1, -1); glVertex2f(1, 1); glEnd();
    glBegin(GL_POINTS); glVertex2f(0.5, -0.5); glEnd();
    glRasterPos2f(0, 0);
    glBitmap(0, 0, 0, 0, 1, 1, NULL);
    glEnable(GL_TEXTURE_2D); glRectf(-0.9, -0.9, -0.8, -0.8); glDisable(GL_TEXTURE_2D);
    glEnable(GL_BLEND); glRectf(0.8, 0.8, 0.9, 0.9); glDisable(GL_BLEND);
    glutSwapBuffers();
}
int main(int argc, char **argv)
{
    glutInit(&argc, argv); glutInitDisplayMode(GLUT_DOUBLE | GLUT_RGB); glutInitWindowSize(64, 64);
    glutCreateWindow("x"); glutDisplayFunc(display); glutMainLoop(); return 0;
}
"""

SHADER = r"""
#define GL_GLEXT_PROTOTYPES
#include <GL/glut.h>
#include <GL/glext.h>
static void display(void)
{
    const char *src = "void main() { gl_FragColor = vec4(1.0, 0.0, 0.0, 1.0); }";
    GLuint fs = glCreateShader(GL_FRAGMENT_SHADER), prog = glCreateProgram();
    glShaderSource(fs, 1, &src, NULL); glCompileShader(fs); glAttachShader(prog, fs); glLinkProgram(prog);
    glClear(GL_COLOR_BUFFER_BIT);
    glUseProgram(prog);
    glRectf(-0.5, -0.5, 0.5, 0.5);
    glutSwapBuffers();
}
int main(int argc, char **argv)
{
    glutInit(&argc, argv); glutInitDisplayMode(GLUT_DOUBLE | GLUT_RGB); glutInitWindowSize(64, 64);
    glutCreateWindow("x"); glutDisplayFunc(display); glutMainLoop(); return 0;
}
"""

ARB_PROGRAM = r"""
#define GL_GLEXT_PROTOTYPES
#include <GL/glut.h>
#include <GL/glext.h>
#include <string.h>
static void display(void)
{
    static const char fp[] = "!!ARBfp1.0\nMOV result.color, fragment.color;\nEND\n";
    GLuint prog;
    glClear(GL_COLOR_BUFFER_BIT);
    glGenProgramsARB(1, &prog);
    glBindProgramARB(GL_FRAGMENT_PROGRAM_ARB, prog);
    glProgramStringARB(GL_FRAGMENT_PROGRAM_ARB, GL_PROGRAM_FORMAT_ASCII_ARB, (GLsizei)strlen(fp), fp);
    glEnable(GL_FRAGMENT_PROGRAM_ARB);
    glRectf(-0.5, -0.5, 0.5, 0.5);
    glutSwapBuffers();
}
int main(int argc, char **argv)
{
    glutInit(&argc, argv); glutInitDisplayMode(GLUT_DOUBLE | GLUT_RGB); glutInitWindowSize(64, 64);
    glutCreateWindow("x"); glutDisplayFunc(display); glutMainLoop(); return 0;
}
"""

NO_GL = r"""
#include <GL/glx.h>
#include <stdio.h>
int main(void)
{
    int major = 0, minor = 0;
    Display *dpy = XOpenDisplay(NULL);
    if (dpy) glXQueryVersion(dpy, &major, &minor);
    printf("%d.%d\n", major, minor);
    return 0;
}
"""


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    try:
        tc.check_tools()
    except tc.ToolsUnavailable as e:
        if os.environ.get("GL_LIGHTING_REQUIRE_MESA") == "1":
            pytest.fail(f"the legacy-program tests are required here (GL_LIGHTING_REQUIRE_MESA=1): {e}")
        pytest.skip(str(e))
    return tmp_path_factory.mktemp("trace_errors")


def _program(work, name, source, libs=("-lglut", "-lGLU", "-lGL", "-lm")):
    src = work / f"{name}.c"
    src.write_text(source)
    exe = work / name
    readback = ["-include", str(tc.READBACK)] if "-lglut" in libs else []
    subprocess.run(["gcc", "-w", *readback, str(src), "-o", str(exe), *libs, "-lX11"], check=True)
    return tc.capture(exe, work)


@pytest.fixture(scope="module")
def extras(work):
    return _program(work, "extras", LEGACY_EXTRAS)


def _refused(r, out, *words):
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert r.stderr.startswith("error: "), r.stderr
    for w in words:
        assert w in r.stderr, r.stderr
    assert not out.exists()
    assert not list(out.parent.glob(f".{out.name}.*"))  # no temporary left either


def test_left_out_features_are_counted_with_their_first_call(extras, work):
    out = work / "extras.json"
    r = tc.import_trace(extras.trace, out)
    assert r.returncode == 0, r.stderr
    line = r.stdout.strip()
    assert len(line.splitlines()) == 1
    dump = subprocess.run(["apitrace", "dump", str(extras.trace)], capture_output=True, text=True).stdout
    first = {}
    for l in dump.splitlines():
        parts = l.split(" ", 1)
        if parts[0].isdigit():
            first.setdefault(parts[1].split("(")[0] + ("" if "(" not in parts[1] else "(" + parts[1].split("(")[1]), int(parts[0]))
    calls = [(int(l.split()[0]), l.split(" ", 1)[1]) for l in dump.splitlines() if l.split(" ", 1)[0].isdigit()]
    lines_call = next(n for n, t in calls if t.startswith("glBegin(mode = GL_LINES"))
    points_call = next(n for n, t in calls if t.startswith("glBegin(mode = GL_POINTS"))
    bitmap_call = next(n for n, t in calls if t.startswith("glBitmap"))
    draws = [n for n, t in calls if t.startswith(("glDrawElements", "glRectf"))]
    assert f"lines x1 (first call {lines_call})" in line
    assert f"points x1 (first call {points_call})" in line
    assert f"bitmaps x1 (first call {bitmap_call})" in line
    assert f"fog x{len(draws) - 2} (first call {draws[0]})" in line  # every sphere strip drawn under fog
    assert f"textures x1 (first call {draws[-2]})" in line
    assert f"blending x1 (first call {draws[-1]})" in line
    assert line.index("lines") < line.index("points") < line.index("bitmaps") < line.index("textures") < line.index("fog")


def test_a_frame_drawn_with_shaders_is_refused(work):
    cap = _program(work, "shader", SHADER)
    out = work / "shader.json"
    r = tc.import_trace(cap.trace, out)
    dump = subprocess.run(["apitrace", "dump", "--grep=glUseProgram", str(cap.trace)], capture_output=True, text=True)
    use = int([l for l in dump.stdout.splitlines() if "glUseProgram" in l][0].split()[0])
    _refused(r, out, f"glUseProgram at call {use}")


def test_a_frame_drawn_with_an_assembly_program_is_refused(work):
    cap = _program(work, "arbfp", ARB_PROGRAM)
    out = work / "arbfp.json"
    r = tc.import_trace(cap.trace, out)
    dump = subprocess.run(["apitrace", "dump", "--grep=glEnable", str(cap.trace)], capture_output=True, text=True)
    enable = int([l for l in dump.stdout.splitlines() if "GL_FRAGMENT_PROGRAM_ARB" in l][0].split()[0])
    _refused(r, out, f"glEnable(GL_FRAGMENT_PROGRAM_ARB) at call {enable}")


def test_truncated_trace(extras, work):
    cut = work / "cut.trace"
    data = extras.trace.read_bytes()
    cut.write_bytes(data[: len(data) * 2 // 3])
    out = work / "cut.json"
    _refused(tc.import_trace(cut, out), out, "truncated")


def test_frame_past_the_end(extras, work):
    out = work / "past.json"
    _refused(tc.import_trace(extras.trace, out, "--frame", "7"), out, "--frame 7", "frame")


def test_trace_without_gl(work):
    cap = _program(work, "nogl", NO_GL, libs=("-lGL",))
    out = work / "nogl.json"
    _refused(tc.import_trace(cap.trace, out), out, "no GL calls")


def test_not_a_trace_and_missing_file(work):
    junk = work / "junk.trace"
    junk.write_bytes(b"this is not a trace\n" * 10)
    out = work / "junk.json"
    _refused(tc.import_trace(junk, out), out)
    _refused(tc.import_trace(work / "missing.trace", out), out, "no such file")


def test_unreadable_blob(extras, work, monkeypatch):
    """A blob apitrace cannot write (its folder is not writable) is an error naming the call."""
    from gl_lighting.core.trace import TraceError, dump, importer

    real = dump.Blobs.read

    def unreadable(self, call, blob):
        import shutil
        shutil.rmtree(self.dir, ignore_errors=True)  # the files apitrace wrote are gone
        return real(self, call, blob)

    monkeypatch.setattr(dump.Blobs, "read", unreadable)
    out = work / "blob.json"
    with pytest.raises(TraceError, match=r"call \d+ gl\w+Pointer: cannot read its blob"):
        importer.import_to_file(extras.trace, out)
    assert not out.exists()


def test_out_is_a_folder(extras, work):
    folder = work / "a_folder.json"
    folder.mkdir(exist_ok=True)
    r = tc.import_trace(extras.trace, folder)
    assert r.returncode == 2 and "is a folder" in r.stderr, r.stderr
    assert folder.is_dir() and not list(folder.iterdir())
