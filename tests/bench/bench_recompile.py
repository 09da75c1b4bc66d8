"""A structural edit in a big scene: a spot light toggled in a scene of 150 GL materials (one per
object), timed in the code of two git revisions side by side.

    <venv>/bin/python tests/bench/bench_recompile.py [--before REV] [--repeats N] [--methods smooth,pixel]

REV (default HEAD~1; pass the revision to compare with) is exported with `git archive` to a
temporary folder; each revision runs in its own fresh process (PYTHONPATH pointing at that code),
the working tree's code is "after". Each worker imports the scene, registers the add-on, records
the compiled structure (live_updates.refresh), then toggles `gl_light.spot` of GL_LIGHT1 off and on
through the RNA setter, as the panel does (the live update recompiles), N times each, and reports
the median wall seconds of each direction and the median CPU seconds of a toggle (steadier on a
busy machine); then the active camera switched back and forth (a rig rebuild, wall seconds). Asserts nothing about time.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from io import BytesIO
from pathlib import Path

from common import machine_line

ROOT = Path(__file__).resolve().parents[2]
MATERIALS = 150


def scene_dict(n: int = MATERIALS) -> dict:
    side = int(n ** 0.5 + 0.999)
    objects, materials = [], {}
    for i in range(n):
        materials[f"m{i}"] = {"front": {"diffuse": [0.3 + 0.004 * i, 0.5, 0.6, 1.0], "specular": [0.4, 0.4, 0.4, 1.0],
                                        "shininess": 10.0 + i % 50}}
        objects.append({"name": f"ball{i}", "mesh": {"sphere": {"radius": 0.4, "slices": 12, "stacks": 8}},
                        "material": f"m{i}",
                        "transform": [{"translate": [(i % side - side / 2) * 1.0, (i // side - side / 2) * 1.0, -8.0]}]})
    return {"format": "gl-lighting-scene", "version": 1, "viewport": [64, 64],
            "projection": {"perspective": [60.0, None, 1.0, 40.0]},
            "view": [{"look_at": {"eye": [0.0, 0.0, 5.0], "center": [0.0, 0.0, -8.0], "up": [0.0, 1.0, 0.0]}}],
            "light_model": {"ambient": [0.1, 0.1, 0.1, 1.0]},
            "lights": [{"index": 0, "position": [1.0, 2.0, 3.0, 0.0], "diffuse": [0.4, 0.4, 0.4, 1.0]},
                       {"index": 1, "position": [0.0, 0.0, 2.0, 1.0], "spot_direction": [0.0, 0.0, -1.0],
                        "spot_cutoff": 40.0, "diffuse": [0.5, 0.4, 0.3, 1.0]}],
            "materials": materials, "objects": objects}


def worker(method: str, repeats: int) -> dict:
    import bpy

    import gl_lighting
    from gl_lighting.blender.editing import live_updates
    from gl_lighting.blender.scene_io import importer
    from gl_lighting.core import scene as sc

    bpy.ops.wm.read_homefile(use_empty=True)
    gl_lighting.register()
    t0 = time.perf_counter()
    built = importer.build_scene(sc.scene_from_dict(scene_dict()), method=method)
    imported = time.perf_counter() - t0
    live_updates.refresh(built.scene)
    light = bpy.data.objects["GL_LIGHT1"]
    off, on, cpu = [], [], []
    compiles = live_updates.stats["compiles"]
    for _ in range(repeats):
        for want, times in ((False, off), (True, on)):
            t, c = time.perf_counter(), time.process_time()
            light.gl_light.spot = want
            times.append(time.perf_counter() - t)
            cpu.append(time.process_time() - c)
    assert live_updates.stats["compiles"] == compiles + 2 * repeats, "every toggle recompiles once"
    cameras = [built.camera, bpy.data.objects.new("other", bpy.data.cameras.new("other"))]
    built.scene.collection.objects.link(cameras[1])
    switch = []
    for k in range(2 * repeats):
        t = time.perf_counter()
        built.scene.camera = cameras[(k + 1) % 2]
        bpy.context.view_layer.update()  # the handler sees the new camera and recompiles
        switch.append(time.perf_counter() - t)
    return {"method": method, "import_seconds": imported, "spot_off": statistics.median(off),
            "spot_on": statistics.median(on), "cpu": statistics.median(cpu), "camera": statistics.median(switch), "node_groups": len(bpy.data.node_groups)}


def export_revision(rev: str, into: str) -> str:
    data = subprocess.run(["git", "archive", rev, "addon"], cwd=ROOT, capture_output=True, check=True).stdout
    with tarfile.open(fileobj=BytesIO(data)) as tar:
        tar.extractall(into, filter="data")
    pkgs = Path(into) / "pkgs"
    pkgs.mkdir()
    (pkgs / "gl_lighting").symlink_to(Path(into) / "addon")
    return str(pkgs)


def run(pythonpath: str, method: str, repeats: int) -> dict:
    env = dict(os.environ, PYTHONPATH=pythonpath)
    p = subprocess.run([sys.executable, __file__, "--worker", method, str(repeats)], capture_output=True, text=True,
                       env=env, cwd=ROOT)
    if p.returncode != 0:
        raise RuntimeError(f"worker {method} failed ({p.returncode}): {p.stderr[-2000:]}")
    return json.loads(p.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--before", default="HEAD~1", help="git revision to compare with (default HEAD~1)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--methods", default="smooth,pixel")
    ap.add_argument("--worker", nargs=2, help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.worker:
        print(json.dumps(worker(a.worker[0], int(a.worker[1]))))
        return 0
    print(machine_line(), flush=True)
    after = str(ROOT / "addon")
    with tempfile.TemporaryDirectory(prefix="gl_bench_rev_") as tmp:
        before = export_revision(a.before, tmp)
        with tempfile.TemporaryDirectory(prefix="gl_bench_now_") as now:
            (Path(now) / "gl_lighting").symlink_to(after)
            print(f"{MATERIALS} GL materials, spot of GL_LIGHT1 toggled through the RNA setter (median of {a.repeats})")
            print(f"{'method':8} {'revision':>14} {'spot off s':>11} {'spot on s':>10} {'CPU s':>7} {'camera s':>9} {'import s':>9}")
            for method in a.methods.split(","):
                for label, path in ((a.before, before), ("working tree", now)):
                    r = run(path, method, a.repeats)
                    print(f"{method:8} {label:>14} {r['spot_off']:11.3f} {r['spot_on']:10.3f} {r['cpu']:7.3f} "
                          f"{r['camera']:9.3f} {r['import_seconds']:9.2f}")
    print(machine_line("end"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
