"""Speed of the reference against its aims, measured side by side in one run.

    .venv/bin/python tests/bench/bench_reference.py        (or: make bench)

1. Per-vertex lighting throughput in vertex·lights per second (aim: ≥ 20 M).
2. Whole-image time at 512×512 for a scene of ≥ 20k triangles, next to Mesa llvmpipe's time for
   the same scene (aim: within 5×). Both go from a loaded Scene to a float image in memory.
Timings are the median of several runs after one warm-up.
"""
from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # tests/, for mesa_gl

from gl_lighting.core import evaluate as ev  # noqa: E402
from gl_lighting.core import render, state as st  # noqa: E402
from gl_lighting.core.scene import scene_from_dict  # noqa: E402

RUNS = 7


def median_time(fn, runs=RUNS) -> float:
    fn()
    times = []
    for _ in range(runs):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def mixed_lights(k: int) -> list[ev.EyeLight]:
    kinds = [dict(position=(1, 1, 1, 0)), dict(position=(2, 1, 3, 1)),
             dict(position=(-2, 2, 1, 1), spot_cutoff=45, spot_exponent=2, constant_attenuation=1.5,
                  linear_attenuation=0.5, quadratic_attenuation=0.2),
             dict(position=(0, 0, 1, 0), spot_cutoff=60, spot_exponent=10),
             dict(position=(0, 3, 0, 1), quadratic_attenuation=0.1), dict(position=(-1, 0, 1, 0)),
             dict(position=(1, -2, 2, 1), spot_cutoff=30, linear_attenuation=0.3), dict(position=(0, -1, 1, 0))]
    return [ev.eye_light(st.Light(**kinds[i % len(kinds)]), np.eye(4)) for i in range(k)]


def vertex_throughput():
    rng = np.random.default_rng(7)
    n = 1_000_000
    pos = rng.normal(size=(n, 3)) - [0, 0, 5]
    normal = ev._normalise(rng.normal(size=(n, 3)))
    mat = ev.face_material(st.Material(specular=(1, 1, 1, 1), shininess=30), "front", st.ColorMaterial())
    print(f"per-vertex lighting, {n:,} vertices (aim >= 20 M vertex·lights/s)")
    rows = []
    for label, lights, model in [
        ("1 directional light", [ev.eye_light(st.Light(position=(1, 1, 1, 0)), np.eye(4))], st.LightModel()),
        ("8 mixed lights", mixed_lights(8), st.LightModel()),
        ("8 mixed lights, local viewer", mixed_lights(8), st.LightModel(local_viewer=True)),
    ]:
        t = median_time(lambda: ev.light_vertices(pos, normal, lights, model, mat), runs=5)
        rate = n * len(lights) / t
        rows.append((label, rate))
        print(f"  {label:32s} {t * 1e3:8.1f} ms   {rate / 1e6:6.1f} M vertex·lights/s   {rate / 20e6:5.2f}x the aim")
    return rows


def big_scene() -> dict:
    return {"format": "gl-lighting-scene", "version": 1, "viewport": [512, 512],
            "projection": {"perspective": [40.0, None, 1.0, 20.0]},
            "view": [{"look_at": {"eye": [0, 0, 4], "center": [0, 0, 0], "up": [0, 1, 0]}}],
            "light_model": {"local_viewer": True},
            "lights": [{"position": [1, 1, 1, 0]},
                       {"position": [-2, 2, 1, 1], "diffuse": [0.5, 0.5, 1, 1], "specular": [1, 1, 1, 1],
                        "spot_cutoff": 45, "spot_exponent": 2, "constant_attenuation": 1.5,
                        "linear_attenuation": 0.5, "quadratic_attenuation": 0.2}],
            "materials": {"shiny": {"front": {"specular": [1, 1, 1, 1], "shininess": 50}}},
            "objects": [{"name": "sphere", "material": "shiny",
                         "mesh": {"sphere": {"radius": 1.2, "slices": 128, "stacks": 80}}}]}


def image_times():
    s = scene_from_dict(big_scene())
    tris = len(s.objects[0].mesh().triangles)
    print(f"\nwhole image, 512x512, sphere of {tris:,} triangles, 2 lights (aim: reference within 5x of llvmpipe)")
    ref = {m: median_time(lambda m=m: render.render(s, m)) for m in ("smooth", "flat", "pixel")}
    try:
        import mesa_gl

        gl = mesa_gl.context()
        mesa = median_time(lambda: gl.render(s))
        renderer = gl.renderer
    except Exception as e:  # no OSMesa here: say so, keep the reference numbers
        mesa, renderer = None, f"unavailable ({e})"
    print(f"  Mesa ({renderer}): " + (f"{mesa * 1e3:.1f} ms" if mesa else ""))
    for m, t in ref.items():
        ratio = f"   {t / mesa:5.2f}x llvmpipe" if mesa else ""
        print(f"  reference {m:6s} {t * 1e3:8.1f} ms{ratio}")
    return ref, mesa


if __name__ == "__main__":
    vertex_throughput()
    image_times()
