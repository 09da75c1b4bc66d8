"""Real legacy programs through real GL: build a C program with gcc and freeglut, run it on
Mesa (LIBGL_ALWAYS_SOFTWARE=1: llvmpipe) under Xvfb, capture it with `apitrace trace`, and read
back the frame it drew (trace_programs/readback.h, compiled in with -include, reads the colour
buffer at the program's own glutSwapBuffers / glFlush / glFinish).

Missing tools -> `ToolsUnavailable`, which the tests turn into a skip naming the packages
(`make test` installs them: the Makefile's `tracing` target).
"""
from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

PROGRAMS = Path(__file__).resolve().parent / "trace_programs"
READBACK = PROGRAMS / "readback.h"
INSTALL_HINT = "install apitrace, xvfb and freeglut3-dev (Debian/Ubuntu: make tracing)"


class ToolsUnavailable(RuntimeError):
    pass


def check_tools() -> None:
    missing = [t for t in ("gcc", "apitrace", "xvfb-run") if not shutil.which(t)]
    if not Path("/usr/include/GL/freeglut.h").exists() and not Path("/usr/include/GL/glut.h").exists():
        missing.append("freeglut3-dev")
    if missing:
        raise ToolsUnavailable(f"{', '.join(missing)} missing: {INSTALL_HINT}")


def build(source: Path, out_dir: Path, readback: bool = True) -> Path:
    exe = out_dir / source.stem
    cmd = ["gcc", "-O1", "-w", *(["-include", str(READBACK)] if readback else []), str(source), "-o", str(exe),
           "-lglut", "-lGLU", "-lGL", "-lm"]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"gcc failed for {source.name}:\n{r.stderr}")
    return exe


@dataclass
class Capture:
    trace: Path
    image: np.ndarray | None  # (H, W, 4) float32 in [0, 1], row 0 = top; None without readback


def capture(exe: Path, out_dir: Path, timeout: float = 60, args=()) -> Capture:
    """Run `exe` under Xvfb on Mesa's software rasteriser, traced by apitrace."""
    trace = out_dir / (exe.name + ".trace")
    image_file = out_dir / (exe.name + ".rgba")
    for p in (trace, image_file):
        if p.exists():
            p.unlink()
    env = dict(os.environ, LIBGL_ALWAYS_SOFTWARE="1", GL_READBACK=str(image_file))
    env.pop("DISPLAY", None)
    cmd = ["xvfb-run", "-a", "-s", "-screen 0 1024x768x24", "apitrace", "trace", "-o", str(trace), str(exe), *args]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env, cwd=out_dir,
                            start_new_session=True)
    try:
        proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        # a program that never exits (glutMainLoop without the readback): stop the whole group it
        # started (xvfb-run, Xvfb, apitrace, the program); apitrace flushes the trace on SIGTERM
        os.killpg(proc.pid, signal.SIGTERM)
        proc.communicate()
    if not trace.exists():
        raise RuntimeError(f"apitrace wrote no trace for {exe.name}")
    return Capture(trace, read_readback(image_file) if image_file.exists() else None)


def read_readback(path: Path) -> np.ndarray:
    data = path.read_bytes()
    header, _, pixels = data.partition(b"\n")
    kind, w, h = header.split()
    assert kind == b"RGBA8"
    w, h = int(w), int(h)
    img = np.frombuffer(pixels, dtype=np.uint8, count=w * h * 4).reshape(h, w, 4)
    return (img[::-1].astype(np.float32) / 255.0)  # GL's bottom row first -> row 0 = top


def import_trace(trace: Path, out: Path, *extra) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "gl_lighting", "import-trace", str(trace), "--out", str(out),
                           *map(str, extra)], capture_output=True, text=True)


@dataclass
class Comparison:
    stats: object  # compare.Stats over `mask`
    ref: object  # the reference render.Image
    mask: np.ndarray
    flat_ties: int  # flat-shaded pixels GL gave to the neighbouring triangle (left out of `mask`)
    coverage_mismatch: int  # interior pixels one image covers and the other does not


def compare_with_gl(scene_path, gl_image: np.ndarray, image: np.ndarray | None = None) -> Comparison:
    """The reference render of the imported scene (or `image`, another render of it: Blender's,
    (H, W, 4) with alpha = coverage) against the frame GL drew, rounded to 8 bits, on the
    interior pixels (render.comparable: compare.interior_mask minus flat-shaded pixel centres on
    an edge). A flat-shaded pixel whose centre lies within float32 precision of an edge may go
    to either triangle; one that is off by more than 1/255 but equals (within 1/255) the flat
    colour of an adjacent triangle of its 3x3 neighbourhood is that tie, and is counted instead
    of compared. `scene_path`: a scene file, or the Scene itself."""
    from gl_lighting.core import compare, imageio, render, scene

    s = scene_path if isinstance(scene_path, scene.Scene) else scene.load(scene_path)
    ref = render.render(s)
    ref8 = imageio.to_8bit(ref.rgba)[..., :3].astype(np.int64)
    img8 = ref8 if image is None else imageio.to_8bit(image)[..., :3].astype(np.int64)
    coverage = ref.coverage if image is None else ref.coverage & (image[..., 3] > 0)
    gl8 = np.round(gl_image[..., :3] * 255.0).astype(np.int64)
    clear8 = np.round(np.asarray(s.clear_color[:3]) * 255.0).astype(np.int64)
    gl_cov = np.any(gl8 != clear8, axis=2) | ref.coverage  # an object drawn in the clear colour still covers
    mask = render.comparable(ref, coverage)
    flat = np.array([m == "flat" for m in ref.methods] + [False])[ref.object_id]
    err = np.abs(img8 - gl8).max(axis=2)
    ties = 0
    h, w = err.shape
    for y, x in np.argwhere(mask & flat & (err > 1)):
        for dy in (-1, 0, 1):
            for dx in (-1, 0, 1):
                yy, xx = y + dy, x + dx
                if (0 <= yy < h and 0 <= xx < w and ref.triangle[yy, xx] != ref.triangle[y, x]
                        and ref.triangle[yy, xx] >= 0 and np.abs(ref8[yy, xx] - gl8[y, x]).max() <= 1):
                    mask[y, x] = False
            if not mask[y, x]:
                break
        ties += not mask[y, x]
    interior = compare.interior_mask(coverage)
    stats = compare.compare(img8 / 255.0, gl8 / 255.0, mask)
    return Comparison(stats, ref, mask, ties, int((interior & ~gl_cov).sum()))


def gl_state(trace: Path, call_no: int, timeout: float = 120) -> dict:
    """Real GL's whole state at a call: `glretrace -D CALL` replaying the trace on Mesa under
    Xvfb (its JSON "parameters": lights in eye space, materials, matrices, enables)."""
    import json

    env = dict(os.environ, LIBGL_ALWAYS_SOFTWARE="1")
    env.pop("DISPLAY", None)
    r = subprocess.run(["xvfb-run", "-a", "-s", "-screen 0 1024x768x24", "glretrace", "-D", str(call_no), str(trace)],
                       capture_output=True, text=True, env=env, timeout=timeout)
    if r.returncode != 0 or not r.stdout.strip():
        raise RuntimeError(f"glretrace -D {call_no} failed: {r.stderr[-500:]}")
    return json.loads(r.stdout, strict=False)["parameters"]  # strict=False: raw newlines in shader strings
