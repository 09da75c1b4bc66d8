"""Speed of the reference against Mesa llvmpipe (OSMesa), measured side by side in one run.

    .venv/bin/python tests/bench/bench_reference.py [--runs N]     (or: make bench)

Each case times the reference and llvmpipe on the same work, interleaved (reference, Mesa,
reference, Mesa, ...) after one warm-up each, so both see the same load; the ratio is taken per
pair and its median and spread (min–max over the pairs) printed. On a shared machine the wall
ratio follows the others' load; the CPU ratio (process user + system time, every thread, so
llvmpipe's own threads too) much less, and is printed next to it. Aims (issue 14):
1. a 512² image of the 20k-triangle bench sphere, smooth: within 3× of llvmpipe;
2. the same sphere at 1920×1080 with 8 mixed lights, smooth: within 5×;
3. per-vertex lighting, 8 mixed lights, 1M vertices: within 3× of llvmpipe's vertex path (the
   vertices drawn as GL_POINTS from a VBO, all outside the view volume, so llvmpipe lights and
   clips them and rasterises nothing; its fetch, modelview and clip test are counted in).
Images go from a loaded Scene to a float image in memory on both sides. No time is asserted.
The reference runs as `python -m gl_lighting render` and a check's forked reference run it (their
allocator keeping freed memory, core/allocator.py); --library leaves the allocator as any other
process has it.
"""
from __future__ import annotations

import argparse
import ctypes
import resource
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # tests/, for mesa_gl

from common import machine_line  # noqa: E402
from gl_lighting.core import allocator  # noqa: E402
from gl_lighting.core import evaluate as ev  # noqa: E402
from gl_lighting.core import render  # noqa: E402
from gl_lighting.core.scene import scene_from_dict  # noqa: E402

MIXED = [dict(position=[1, 1, 1, 0]), dict(position=[2, 1, 3, 1]),
         dict(position=[-2, 2, 1, 1], spot_cutoff=45, spot_exponent=2, constant_attenuation=1.5,
              linear_attenuation=0.5, quadratic_attenuation=0.2),
         dict(position=[0, 0, 1, 0], spot_cutoff=60, spot_exponent=10),
         dict(position=[0, 3, 0, 1], quadratic_attenuation=0.1), dict(position=[-1, 0, 1, 0]),
         dict(position=[1, -2, 2, 1], spot_cutoff=30, linear_attenuation=0.3), dict(position=[0, -1, 1, 0])]
for i, light in enumerate(MIXED):
    light.update(diffuse=[0.3 + 0.05 * i, 0.4, 0.5 - 0.04 * i, 1], specular=[0.4, 0.4, 0.4, 1])


def sphere_scene(viewport, lights) -> dict:
    return {"format": "gl-lighting-scene", "version": 1, "viewport": list(viewport),
            "projection": {"perspective": [40.0, None, 1.0, 20.0]},
            "view": [{"look_at": {"eye": [0, 0, 4], "center": [0, 0, 0], "up": [0, 1, 0]}}],
            "light_model": {"local_viewer": True}, "lights": lights,
            "materials": {"shiny": {"front": {"specular": [1, 1, 1, 1], "shininess": 50}}},
            "objects": [{"name": "sphere", "material": "shiny",
                         "mesh": {"sphere": {"radius": 1.2, "slices": 128, "stacks": 80}}}]}


TWO_LIGHTS = [{"position": [1, 1, 1, 0]},
              {"position": [-2, 2, 1, 1], "diffuse": [0.5, 0.5, 1, 1], "specular": [1, 1, 1, 1],
               "spot_cutoff": 45, "spot_exponent": 2, "constant_attenuation": 1.5,
               "linear_attenuation": 0.5, "quadratic_attenuation": 0.2}]


class VertexPath:
    """n random vertices lit by llvmpipe (GL_POINTS from a VBO, projected outside the view) and
    by the reference (light_vertices on the same eye-space data), 8 mixed lights."""

    def __init__(self, gl, n=1_000_000):
        rng = np.random.default_rng(7)
        self.pos = rng.normal(size=(n, 3)) - [0, 0, 5]
        self.normal = ev._normalise(rng.normal(size=(n, 3)))
        self.n = n
        self.scene = scene_from_dict(sphere_scene((64, 64), MIXED))
        self.lights = render.eye_lights(self.scene)
        self.mat = render.materials(self.scene, self.scene.objects[0], None)[0]
        if gl is not None:
            self._upload(gl)

    def reference(self):
        ev.light_vertices(self.pos, self.normal, self.lights, self.scene.light_model, self.mat)

    def _upload(self, gl):
        import mesa_gl
        GL = mesa_gl.GL
        self.gl, self.GL = gl, GL
        data = np.ascontiguousarray(np.hstack([self.pos, self.normal]), dtype=np.float32)
        self.vbo = GL.glGenBuffers(1)
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, self.vbo)
        GL.glBufferData(GL.GL_ARRAY_BUFFER, data.nbytes, data, GL.GL_STATIC_DRAW)
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, 0)

    def mesa(self):
        gl, GL = self.gl, self.GL
        gl._make_current(64, 64)
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, 0)
        GL.glUseProgram(0)
        gl._common_state(self.scene, "smooth", True)
        gl._object_state(self.scene, self.scene.objects[0])
        GL.glLoadIdentity()  # the data is in eye space already
        GL.glMatrixMode(GL.GL_PROJECTION)
        GL.glLoadMatrixd(np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [3, 0, 0, 1]], float))  # x = 3w
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, self.vbo)
        GL.glDisableClientState(GL.GL_COLOR_ARRAY)
        GL.glEnableClientState(GL.GL_VERTEX_ARRAY)
        GL.glEnableClientState(GL.GL_NORMAL_ARRAY)
        GL.glVertexPointer(3, GL.GL_FLOAT, 24, ctypes.c_void_p(0))
        GL.glNormalPointer(GL.GL_FLOAT, 24, ctypes.c_void_p(12))
        GL.glDrawArrays(GL.GL_POINTS, 0, self.n)
        GL.glFinish()
        GL.glDisableClientState(GL.GL_NORMAL_ARRAY)
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, 0)


def _cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def side_by_side(ref, mesa, runs):
    """(reference times, Mesa times, reference CPU times, Mesa CPU times), interleaved after
    one warm-up each."""
    ref(), mesa and mesa()
    tr, tm, cr, cm = [], [], [], []
    for _ in range(runs):
        for fn, out, cpu in ((ref, tr, cr), (mesa, tm, cm)):
            if fn is None:
                continue
            c, t = _cpu(), time.perf_counter()
            fn()
            out.append(time.perf_counter() - t)
            cpu.append(_cpu() - c)
    return tr, tm, cr, cm


def spread(xs, scale=1.0, fmt="{:.1f}"):
    med, lo, hi = (fmt.format(v * scale) for v in (statistics.median(xs), min(xs), max(xs)))
    return f"{med} ({lo}–{hi})"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--library", action="store_true",
                    help="leave the allocator as a foreign process has it (default: as python -m gl_lighting render "
                         "sets it, core/allocator.py: freed memory kept for reuse)")
    args = ap.parse_args()
    if not args.library:
        allocator.keep_freed_memory()
    print(machine_line(), flush=True)
    try:
        import mesa_gl
        gl = mesa_gl.context()
        print(f"Mesa: {gl.renderer}")
    except Exception as e:  # no OSMesa here: say so, keep the reference numbers
        gl = None
        print(f"Mesa unavailable ({e}): reference times only")

    vp = VertexPath(gl)
    cases = [("512x512 sphere, 2 lights, smooth", 3.0, scene_from_dict(sphere_scene((512, 512), TWO_LIGHTS))),
             ("1920x1080 sphere, 8 mixed lights, smooth", 5.0, scene_from_dict(sphere_scene((1920, 1080), MIXED))),
             (f"per-vertex lighting, {vp.n:,} vertices, 8 mixed lights", 3.0, None)]
    print(f"median (min–max) over {args.runs} interleaved pairs; ratio = reference / llvmpipe per pair")
    for label, aim, scene in cases:
        if scene is None:
            ref, mesa = vp.reference, (vp.mesa if gl else None)
        else:
            ref = lambda s=scene: render.render(s, "smooth")  # noqa: E731
            mesa = (lambda s=scene: gl.render(s, "smooth")) if gl else None
        tr, tm, cr, cm = side_by_side(ref, mesa, args.runs)
        line = f"  {label:52s} reference {spread(tr, 1e3)} ms"
        if tm:
            ratios = [a / b for a, b in zip(tr, tm)]
            line += f"   llvmpipe {spread(tm, 1e3)} ms   ratio {spread(ratios, fmt='{:.2f}')}x (aim {aim:g}x)"
        line += f"\n  {'':52s} CPU: reference {spread(cr, 1e3)} ms"
        if cm:
            line += (f"   llvmpipe {spread(cm, 1e3)} ms   ratio "
                     f"{spread([a / b for a, b in zip(cr, cm)], fmt='{:.2f}')}x")
        if scene is None:
            rates = [vp.n * len(vp.lights) / t / 1e6 for t in tr]
            line += f"\n  {'':52s} reference {spread(rates)} M vertex·lights/s"
            if tm:
                line += f", llvmpipe {spread([vp.n * len(vp.lights) / t / 1e6 for t in tm])} M"
        print(line, flush=True)
    print(machine_line("end"))


if __name__ == "__main__":
    main()
