"""The checker at scale (issue 14), measured side by side in one run: the whole `check` process
against the reference-only `render` process of the same scene file, as objects and vertices
are added; and Cycles at 1920x1080 per pixel and per vertex against a plain Emission material
as lights are added. Runs are interleaved and repeated; medians and spreads are printed.

    PYTHONPATH=... python tests/bench/bench_checker_scale.py [--repeat 3] [--quick] [--out docs]
        [--before PKGS]   # also run `check` with gl_lighting from PKGS (an older tree), same run

Scenes (written to a temporary folder): N spheres (10 x 8, 82 vertices each) in a grid, every
third in each of 3 draw states (the scene's, GL_FLAT, two-sided + GL_NORMALIZE), lit per vertex
by 2 lights, 256x256; one plane of V vertices; the bench_addon sphere and backdrop under L mixed
lights. Prints the ratios the issue asks for; writes OUT/chart-scaling.{csv,png}. Asserts nothing.
"""
from __future__ import annotations

import argparse
import csv
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from common import compile_bytecode, count_nodes, cycles_scene_with_baseline, interleaved_times, machine_line, wear

ROOT = Path(__file__).resolve().parents[2]
STATES = {"flat": {"shade_model": "flat"},
          "two_side_normalize": {"light_model": {"two_side": True}, "normal_mode": "normalize"}}
LIGHTS = [  # a directional light and an attenuated point light
    {"position": [1.0, 2.0, 3.0, 0.0], "ambient": [0.05, 0.05, 0.05, 1.0], "diffuse": [0.2, 0.18, 0.15, 1.0],
     "specular": [0.15, 0.15, 0.15, 1.0]},
    {"position": [-2.0, 1.0, 2.0, 1.0], "diffuse": [0.15, 0.1, 0.12, 1.0], "specular": [0.1, 0.1, 0.15, 1.0],
     "linear_attenuation": 0.2, "quadratic_attenuation": 0.05},
]
OBJECTS = [25, 100, 400, 1000]
VERTICES = [10_000, 100_000, 1_000_000]
LIGHT_COUNTS = [1, 2, 4, 8]
FIELDS = ["kind", "x", "series", "median_s", "min_s", "max_s", "runs", "nodes"]


def base(viewport=(256, 256)) -> dict:
    return {"format": "gl-lighting-scene", "version": 2, "viewport": list(viewport),
            "projection": {"perspective": [40.0, None, 1.0, 40.0]},
            "view": [{"look_at": {"eye": [0.0, 0.0, 6.0], "center": [0.0, 0.0, 0.0], "up": [0.0, 1.0, 0.0]}}],
            "light_model": {"ambient": [0.1, 0.1, 0.1, 1.0]},
            "lights": [dict(l, index=i) for i, l in enumerate(LIGHTS)],
            "materials": {"m": {"front": {"ambient": [0.3, 0.2, 0.2, 1.0], "diffuse": [0.7, 0.6, 0.5, 1.0],
                                          "specular": [0.4, 0.4, 0.4, 1.0], "shininess": 20.0}}}}


def objects_scene(n: int) -> dict:
    """n spheres in a grid filling the view, every third in each of the 3 states."""
    d = base()
    d["states"] = STATES
    side = math.ceil(math.sqrt(n))
    step = 4.0 / side
    names = [None, "flat", "two_side_normalize"]
    d["objects"] = [
        {"name": f"o{i}", "material": "m", "mesh": {"sphere": {"radius": 0.42 * step, "slices": 10, "stacks": 8}},
         **({"state": names[i % 3]} if names[i % 3] else {}),
         "transform": [{"translate": [(i % side + 0.5) * step - 2.0, (i // side + 0.5) * step - 2.0, 0.0]}]}
        for i in range(n)]
    return d


def vertices_scene(vertices: int) -> dict:
    """One plane of about `vertices` vertices filling most of the view."""
    k = max(1, round(math.sqrt(vertices)) - 1)
    d = base()
    d["objects"] = [{"name": "plane", "material": "m",
                     "mesh": {"plane": {"size": [3.6, 3.6], "divisions": [k, k]}}}]
    return d


# --- whole processes -----------------------------------------------------------------------

def _env(pkgs: str, cache: str | None = None) -> dict:
    return dict(os.environ, PYTHONPATH=pkgs, **({"GL_LIGHTING_CACHE": cache} if cache else {}))


def timed(args: list[str], pkgs: str, cache: str | None = None) -> float:
    t = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "gl_lighting", *args], env=_env(pkgs, cache), capture_output=True,
                       text=True)
    dt = time.perf_counter() - t
    if p.returncode != 0:
        raise SystemExit(f"gl_lighting {' '.join(args)} failed ({p.returncode}):\n{p.stdout}\n{p.stderr}")
    return dt


def bench_processes(kind: str, sizes, make, folder: Path, repeat: int, pkgs: str, before: str | None) -> list[dict]:
    """check and render of each scene, interleaved; each check's stage seconds from its report.
    "check" finds its state-key groups in the disk cache (blender/nodegen/group_cache.py: a folder
    of this run's own, filled by one check of each scene before the timed runs), as every check
    after a scene's first does; "check (cold cache)" builds them (GL_LIGHTING_CACHE=off), as the
    first does."""
    files = {}
    cache = str(folder / "group-cache")
    for x in sizes:
        files[x] = folder / f"{kind}{x}.json"
        files[x].write_text(json.dumps(make(x)))
        timed(["check", str(files[x]), "--out", str(folder / "fill")], pkgs, cache)
    series = ["check", "check (cold cache)", "reference render"] + (["check (before)"] if before else [])
    times = {(x, s): [] for x in sizes for s in series}
    stages = {x: [] for x in sizes}

    def run(x, series_name):
        out = folder / f"out-{kind}{x}"
        if series_name == "reference render":
            return timed(["render", str(files[x]), "--out", str(folder / "r.npy")], pkgs)
        if series_name == "check (before)":
            return timed(["check", str(files[x]), "--out", str(out) + "-b"], before)
        where = cache if series_name == "check" else "off"
        dt = timed(["check", str(files[x]), "--out", str(out)], pkgs, where)
        if where == cache:
            stages[x].append(json.loads((out / files[x].stem / "report.json").read_text()
                                        if (out / files[x].stem).is_dir() else (out / "report.json").read_text())
                                 ["seconds"])
        return dt

    for r in range(repeat):
        for x in sizes:
            # one untimed render of the scene first, and the series in a new order each round: on the
            # VM these are measured on, memory a process has just freed is cheaper to touch again than
            # memory the host took back (a 1M-vertex check after a 100k-vertex render: median 2.26 s,
            # after a 1M one 2.14 s, 5 pairs), so no series may always follow another of its scene
            timed(["render", str(files[x]), "--out", str(folder / "warm.npy")], pkgs)
            for series_name in series[r % len(series):] + series[:r % len(series)]:
                times[(x, series_name)].append(run(x, series_name))
    rows = []
    for (x, s), v in times.items():
        rows.append({"kind": kind, "x": x, "series": s, "median_s": statistics.median(v), "min_s": min(v),
                     "max_s": max(v), "runs": len(v), "nodes": ""})
    for x in sizes:
        for stage in ("build", "compile", "render", "reference", "compare"):
            v = [st[stage] for st in stages[x]]
            rows.append({"kind": kind, "x": x, "series": f"check: {stage}", "median_s": statistics.median(v),
                         "min_s": min(v), "max_s": max(v), "runs": len(v), "nodes": ""})
    return rows


def _med(rows, kind, x, series) -> float:
    return next(r["median_s"] for r in rows if r["kind"] == kind and r["x"] == x and r["series"] == series)


def _spread(rows, kind, x, series) -> str:
    r = next(r for r in rows if r["kind"] == kind and r["x"] == x and r["series"] == series)
    return f"{r['median_s']:.2f} s [{r['min_s']:.2f}-{r['max_s']:.2f}]"


# --- Cycles 1080p as lights are added (a worker process: one bpy) ----------------------------

def lights_worker(counts, runs: int) -> list[dict]:
    import bpy

    from bench_addon import scene_dict

    from gl_lighting.blender.nodegen import compiler
    from gl_lighting.blender.scene_io import exact_render

    rows = []
    for lights in counts:
        built, plain, gl = cycles_scene_with_baseline(scene_dict(str(lights), size=(1920, 1080)))
        scene = built.scene
        nodes = {}

        def use(mode):
            wear(built.objects, plain if mode == "plain Emission" else gl, gl_modifier=mode != "plain Emission")
            if mode != "plain Emission":
                compiler.compile_scene(scene, method="pixel" if mode == "per pixel" else "smooth")
                g = gl.node_tree.nodes[compiler.MATERIAL_NODE].node_tree
                nodes[mode] = count_nodes(g)

        def rnd():
            with exact_render._quiet():
                bpy.ops.render.render(write_still=False, scene=scene.name)

        times = interleaved_times(("per pixel", "plain Emission", "per vertex"), use, rnd, runs)
        for mode, v in times.items():
            rows.append({"kind": "lights", "x": lights, "series": f"Cycles 1080p: {mode}",
                         "median_s": statistics.median(v), "min_s": min(v), "max_s": max(v), "runs": len(v),
                         "nodes": nodes.get(mode, 2)})
    return rows


def bench_lights(counts, runs: int, pkgs: str) -> list[dict]:
    p = subprocess.run([sys.executable, __file__, "--lights-worker", json.dumps([counts, runs])], env=_env(pkgs),
                       capture_output=True, text=True)
    if p.returncode != 0:
        raise SystemExit(f"lights worker failed:\n{p.stdout}\n{p.stderr}")
    return json.loads(p.stdout.strip().splitlines()[-1])


# --- the chart ----------------------------------------------------------------------------

def chart(rows, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.6))
    panels = [("objects", "objects (82-vertex spheres, 3 shared states)",
               ["check", "check (before)", "reference render", "check: compile", "check: compare"]),
              ("vertices", "vertices (one plane)", ["check", "check (before)", "reference render", "check: build"]),
              ("lights", "lights (per pixel 1920x1080: nodes in brackets)",
               ["Cycles 1080p: per pixel", "Cycles 1080p: per vertex", "Cycles 1080p: plain Emission"])]
    for ax, (kind, xlabel, series) in zip(axes, panels):
        for s in series:
            pts = sorted((r["x"], r["median_s"], r["min_s"], r["max_s"], r["nodes"]) for r in rows
                         if r["kind"] == kind and r["series"] == s)
            if not pts:
                continue
            xs, ys = [p[0] for p in pts], [p[1] for p in pts]
            err = [[p[1] - p[2] for p in pts], [p[3] - p[1] for p in pts]]
            ax.errorbar(xs, ys, yerr=err, marker="o", capsize=3, label=s.replace("Cycles 1080p: ", ""))
            if s == "Cycles 1080p: per pixel":
                for x, y, *_, n in pts:
                    ax.annotate(f"({n})", (x, y), textcoords="offset points", xytext=(4, 4), fontsize=8)
        ax.set_xscale("log", base=2 if kind == "lights" else 10)
        ax.set_yscale("log")
        ax.set_xlabel(xlabel)
        ax.set_ylabel("seconds (median; bars: min-max)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].set_title("whole processes, per object")
    axes[1].set_title("whole processes, per vertex")
    axes[2].set_title("one Cycles render")
    fig.suptitle("Checker scaling (tests/bench/bench_checker_scale.py)")
    fig.tight_layout()
    fig.savefig(out / "chart-scaling.png", dpi=100)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help="fewer sizes, 1 repeat")
    ap.add_argument("--out", type=Path, default=ROOT / "docs")
    ap.add_argument("--before", default=None, metavar="PKGS", help="a PYTHONPATH whose gl_lighting is an older tree")
    ap.add_argument("--skip-lights", action="store_true")
    ap.add_argument("--objects", type=int, nargs="*", default=None, help=f"object counts (default {OBJECTS})")
    ap.add_argument("--vertices", type=int, nargs="*", default=None, help=f"vertex counts (default {VERTICES})")
    ap.add_argument("--lights-worker", default=None, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.lights_worker:
        counts, runs = json.loads(args.lights_worker)
        print(json.dumps(lights_worker(counts, runs)))
        return
    pkgs = os.environ.get("PYTHONPATH", "")
    objects, vertices, light_counts = (OBJECTS, VERTICES, LIGHT_COUNTS) if not args.quick else \
        ([25, 100], [10_000], [1, 8])
    objects = objects if args.objects is None else args.objects
    vertices = vertices if args.vertices is None else args.vertices
    repeat = 1 if args.quick else args.repeat
    print(f"{machine_line()}; repeat {repeat}", flush=True)
    for tree in compile_bytecode(os.pathsep.join([pkgs, args.before or ""])):
        print(f"bytecode written for {tree}", flush=True)
    rows = []
    with tempfile.TemporaryDirectory(prefix="bench_checker_scale_") as tmp:
        rows += bench_processes("objects", objects, objects_scene, Path(tmp), repeat, pkgs, args.before)
        rows += bench_processes("vertices", vertices, vertices_scene, Path(tmp), repeat, pkgs, args.before)
    if not args.skip_lights:
        rows += bench_lights(light_counts, repeat, pkgs)
    print(machine_line("end"))
    for kind, sizes in (("objects", objects), ("vertices", vertices)):
        for x in sizes:
            c, r = _med(rows, kind, x, "check"), _med(rows, kind, x, "reference render")
            extra = f"; cold cache {_spread(rows, kind, x, 'check (cold cache)')}"
            if args.before:
                extra += f"; before {_spread(rows, kind, x, 'check (before)')}"
            print(f"{kind} {x}: check {_spread(rows, kind, x, 'check')} (compile "
                  f"{_spread(rows, kind, x, 'check: compile')}, build {_spread(rows, kind, x, 'check: build')}), "
                  f"reference render {_spread(rows, kind, x, 'reference render')}: check / reference {c / r:.2f}"
                  + extra)
    if 100 in objects and 400 in objects:
        ratio = _med(rows, "objects", 400, "check") / _med(rows, "objects", 100, "check")
        print(f"check 400 objects / 100 objects: {ratio:.2f} (aim <= 4.4)")
        if args.before:
            b = _med(rows, "objects", 400, "check (before)") / _med(rows, "objects", 100, "check (before)")
            print(f"    before: {b:.2f}")
    def ratios(kind, x):
        r = _med(rows, kind, x, "reference render")
        return (f"{_med(rows, kind, x, 'check') / r:.2f} (cold cache: "
                f"{_med(rows, kind, x, 'check (cold cache)') / r:.2f})")
    for x in objects:
        print(f"check / reference render at {x} objects: {ratios('objects', x)} (aim <= 4)")
    if 1_000_000 in vertices:
        print(f"check / reference render at 1M vertices: {ratios('vertices', 1_000_000)} (aim <= 2)")
    for x in light_counts if not args.skip_lights else []:
        pp, pl = _med(rows, "lights", x, "Cycles 1080p: per pixel"), _med(rows, "lights", x, "Cycles 1080p: plain Emission")
        pv = _med(rows, "lights", x, "Cycles 1080p: per vertex")
        n = next(r["nodes"] for r in rows if r["kind"] == "lights" and r["x"] == x and r["series"].endswith("per pixel"))
        print(f"{x} lights at 1080p: per pixel ({n} nodes) {pp:.3f} s, per vertex {pv:.3f} s, plain Emission "
              f"{pl:.3f} s: per pixel / plain {pp / pl:.2f}, per vertex / plain {pv / pl:.2f}")
    args.out.mkdir(parents=True, exist_ok=True)
    if args.quick or args.objects is not None or args.vertices is not None or args.skip_lights:
        print("a partial run: the chart and its csv are left as they are")
        return
    with open(args.out / "chart-scaling.csv", "w", newline="") as f:
        w = csv.DictWriter(f, FIELDS)
        w.writeheader()
        w.writerows({k: (f"{v:.4f}" if isinstance(v, float) else v) for k, v in r.items()} for r in rows)
    chart(rows, args.out)
    print(f"wrote {args.out / 'chart-scaling.csv'} and {args.out / 'chart-scaling.png'}")


if __name__ == "__main__":
    main()
