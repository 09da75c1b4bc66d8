"""Peak memory of the reference and of a check, against the per-item costs of core/limits.py.

    PYTHONPATH=... python tests/bench/memory.py [--check]

Each case runs in a fresh process and reports ru_maxrss above the process's start (the scene
loaded, nothing rendered): bytes per covered pixel (a plane filling the viewport) and per
vertex of a grid mesh (with its two triangles per vertex). docs/limits.md holds a run's numbers;
limits.py's constants are these rounded up. Asserts nothing.
"""
import json
import subprocess
import sys
from pathlib import Path

from common import machine_line

ROOT = Path(__file__).resolve().parents[2]
SPHERE = ROOT / "presets" / "scenes" / "redbook-5-2-sphere.json"

CASE = r"""
import json, resource, sys
from gl_lighting.core import render, scene
d = json.loads(sys.argv[1])
s = scene.scene_from_dict(d)
start = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
render.render(s, sys.argv[2])
print((resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - start) * 1024)
"""

CHECK = r"""
import resource, sys
from gl_lighting import cli
cli.main(["check", sys.argv[1], "--size", sys.argv[2], "--out", sys.argv[3]])
print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024)
"""


def scene(mesh, viewport):
    d = json.loads(SPHERE.read_text())
    d.update(viewport=[viewport, viewport], projection={"ortho": [-1, 1, -1, 1, -10, 10]})
    d["objects"][0]["mesh"] = mesh
    return d


def peak(d, method):
    r = subprocess.run([sys.executable, "-c", CASE, json.dumps(d), method], capture_output=True, text=True, check=True)
    return int(r.stdout.split()[-1])


def main():
    from gl_lighting.core import limits

    for method in ("smooth", "flat", "pixel"):
        n = 2048
        b = peak(scene({"plane": {"size": [2.2, 2.2], "divisions": [1, 1]}}, n), method)
        print(f"{method:6s} {n}² covered: {b / n / n:6.0f} B per pixel (limits: {limits.REFERENCE_BYTES_PER_PIXEL})")
    for kind, mesh in (("plane", {"plane": {"size": [2.2, 2.2], "divisions": [1000, 1000]}}),
                       ("sphere", {"sphere": {"radius": 1, "slices": 1000, "stacks": 1001}}),
                       ("torus", {"torus": {"inner": 0.3, "outer": 0.7, "sides": 1000, "rings": 1000}})):
        b = peak(scene(mesh, 16), "smooth")
        from gl_lighting.core.meshes import mesh_size

        v, t = mesh_size("m", mesh)
        print(f"{kind:6s} {v} vertices, {t} triangles: {b / 1e6:6.0f} MB rendered; limits estimate "
              f"{limits.mesh_bytes(v, t) / 1e6:6.0f} MB (the mesh built at load is not counted here)")
    if "--check" in sys.argv:
        import tempfile

        for size in ("256x256", "1024x1024", "2048x2048"):
            with tempfile.TemporaryDirectory() as out:
                r = subprocess.run([sys.executable, "-c", CHECK, str(SPHERE), size, out], capture_output=True, text=True)
                print(f"check {size}: peak {int(r.stdout.split()[-1]) / 1e6:.0f} MB")


if __name__ == "__main__":
    print(machine_line(), flush=True)
    main()
    print(machine_line("end"))
