"""Speed against accuracy, every method side by side in one run: `make chart`.

    .venv/bin/python tests/bench/chart.py [--quick] [--skip-eevee] [--out docs]

For each scene (the Red Book's sphere, Example 5-2, and spotlit floor, Example 5-3) at several
tessellations and resolutions, every method renders the same view:
- reference smooth / flat / pixel (numpy, this toolkit's evaluator and rasteriser);
- Mesa smooth / flat (real GL: OSMesa's fixed-function pipeline on llvmpipe, tests/mesa_gl.py);
- Cycles smooth / flat / pixel and EEVEE smooth / pixel (the add-on's node setups);
- the baseline an artist would build without the add-on: Blender's own lights (sun, point,
  spot at GL's positions, strengths calibrated so a lit white diffuse surface matches GL's
  diffuse term) and a Diffuse + Glossy BSDF (colours from the GL material, roughness from the
  shininess), the GL ambient and emission as the material's emission; Cycles.
Error is measured against what real GL shows: the reference's GL_SMOOTH image (GL_FLAT for the
flat methods), which tests/test_mesa_conformance.py checks against Mesa to 0.05/255. Time: build
(scene import), compile (node trees), render (incl. EEVEE's shader compile; file read), total
(in one process), and the whole process for one frame (total + Python start, imports and exit,
measured once per kind of method as child processes).
Writes OUT/chart-speed-accuracy.{csv,png}, OUT/chart-nodes.{csv,png} (the specialised tree
against the uber tree as lights are added: nodes, and EEVEE cold compile time) and
OUT/chart-pixel-nodes.{csv,png} (Cycles at 1920×1080 as lights are added, 1 to 8 of
bench_addon.MIXED_LIGHTS: per pixel, per vertex and a plain Emission material; the per-pixel
group's nodes, and those that run per shading point, against its render time). `--only
pixel-nodes` makes that chart alone; `--before OLD.csv` (the same run on an older commit's add-on,
PYTHONPATH on it) draws that commit's per-pixel curve beside it and keeps it as
OUT/chart-pixel-nodes-before.csv.
"""
from __future__ import annotations

import argparse
import copy
import csv
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path[:0] = [str(ROOT / "tests"), str(ROOT / "tests" / "bench")]

from common import machine_line  # noqa: E402
from gl_lighting.core import compare, render as core_render, scene as sc  # noqa: E402

PRESETS = ROOT / "presets" / "scenes"
SCENES = {  # name: (preset, how to tessellate, tessellations)
    "sphere (5-2)": ("redbook-5-2-sphere.json", "sphere", [(10, 8), (20, 16), (40, 32)]),
    "spot floor (5-3)": ("redbook-5-3-spotlight.json", "plane", [(4, 4), (8, 8), (32, 32)]),
}
WIDTHS = [128, 256, 512]
METHODS = [("reference", "smooth"), ("reference", "flat"), ("reference", "pixel"), ("mesa", "smooth"),
           ("mesa", "flat"), ("cycles", "smooth"), ("cycles", "flat"), ("cycles", "pixel"), ("eevee", "smooth"),
           ("eevee", "pixel"), ("cycles", "baseline")]
FIELDS = ["scene", "tessellation", "vertices", "triangles", "width", "height", "engine", "method", "build_s",
          "compile_s", "render_s", "total_s", "process_s", "max_error_255", "mean_error_255", "p99_error_255", "pixels",
          "non_finite"]
ERROR_FLOOR = 1e-4  # /255: the chart's log axis starts here (exact methods sit at ~1e-4..1e-2)


def tessellated(preset: str, kind: str, tess, width: int) -> sc.Scene:
    d = json.loads((PRESETS / preset).read_text())
    d = copy.deepcopy(d)
    mesh = d["objects"][0]["mesh"]
    if kind == "sphere":
        mesh["sphere"]["slices"], mesh["sphere"]["stacks"] = tess
    else:
        mesh["plane"]["divisions"] = list(tess)
    w, h = d["viewport"]
    d["viewport"] = [width, round(width * h / w)]
    return sc.scene_from_dict(d)


def _stats(img: np.ndarray, truth, method: str, same: np.ndarray | None = None) -> dict:
    """Errors as shown on screen: every image clamped to [0, 1] (GL's framebuffer; a Blender
    render viewed with the Standard transform), on the interior pixels both cover."""
    non_finite = int((~np.isfinite(img)).sum())
    mask = core_render.comparable(truth, img[..., 3] > 0, method)
    if same is not None:  # Mesa: pixels both rasterisers drew from the same triangle (tie rules differ)
        mask &= same
    s = compare.compare(np.clip(img, 0.0, 1.0), truth.rgba, mask)
    return {"max_error_255": s.max_error_255, "mean_error_255": s.mean_error_255, "p99_error_255": s.p99_error_255,
            "pixels": s.pixels, "non_finite": non_finite}


# --- the artist's baseline: Blender lights and BSDFs ------------------------------------------

def _calibration() -> tuple[float, float]:
    """Cycles' value of a white Diffuse BSDF facing a sun of strength 1, and facing a point light
    of power 1 W at distance 1 (measured, so no unit convention is assumed)."""
    return _white_value("SUN"), _white_value("POINT")


def _white_value(kind: str) -> float:
    import bpy

    from gl_lighting.blender import stored_state
    from gl_lighting.blender.scene_io import exact_render

    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    bpy.ops.mesh.primitive_plane_add(size=2.0)
    plane = bpy.context.object
    mat = bpy.data.materials.new("white")
    nt = stored_state.node_tree(mat)
    nt.nodes.clear()
    diffuse, out = nt.nodes.new("ShaderNodeBsdfDiffuse"), nt.nodes.new("ShaderNodeOutputMaterial")
    diffuse.inputs["Color"].default_value = (1.0, 1.0, 1.0, 1.0)
    nt.links.new(diffuse.outputs[0], out.inputs["Surface"])
    plane.data.materials.append(mat)
    light = bpy.data.objects.new("light", bpy.data.lights.new("light", kind))
    light.data.energy = 1.0
    if kind == "SUN":
        light.data.angle = 0.0
    else:
        light.data.shadow_soft_size = 0.0
        light.location = (0.0, 0.0, 1.0)
    scene.collection.objects.link(light)
    cam = bpy.data.objects.new("cam", bpy.data.cameras.new("cam"))
    cam.location = (0.0, 0.0, 3.0)
    scene.collection.objects.link(cam)
    scene.camera = cam
    scene.render.resolution_x = scene.render.resolution_y = 8
    rgba = exact_render.render(scene).rgba
    return float(np.median(rgba[..., 0][rgba[..., 3] > 0]))


def make_baseline(built, s: sc.Scene, calibration: tuple[float, float]) -> None:
    """Replace the GL setup by what an artist would build by hand (module docstring)."""
    import bpy

    from gl_lighting.blender.nodegen import per_vertex

    for obj in built.objects:
        per_vertex.remove_modifier(obj)
    for gl_name, mat in built.materials.items():
        front = s.material_pair(gl_name).front
        nt = mat.node_tree
        nt.nodes.clear()
        diffuse = nt.nodes.new("ShaderNodeBsdfDiffuse")
        diffuse.inputs["Color"].default_value = tuple(front.diffuse[:3]) + (1.0,)
        glossy = nt.nodes.new("ShaderNodeBsdfAnisotropic" if not hasattr(bpy.types, "ShaderNodeBsdfGlossy")
                              else "ShaderNodeBsdfGlossy")
        glossy.inputs["Color"].default_value = tuple(front.specular[:3]) + (1.0,)
        glossy.inputs["Roughness"].default_value = (2.0 / (front.shininess + 2.0)) ** 0.25
        ambient = np.array(s.light_model.ambient[:3]) + sum(np.array(sl.light.ambient[:3]) for sl in s.lights
                                                            if sl.light.enabled)
        glow = np.array(front.emission[:3]) + np.array(front.ambient[:3]) * ambient
        emission = nt.nodes.new("ShaderNodeEmission")
        emission.inputs["Color"].default_value = tuple(np.clip(glow, 0, None)) + (1.0,)
        add1, add2 = nt.nodes.new("ShaderNodeAddShader"), nt.nodes.new("ShaderNodeAddShader")
        out = nt.nodes.new("ShaderNodeOutputMaterial")
        nt.links.new(diffuse.outputs[0], add1.inputs[0])
        nt.links.new(glossy.outputs[0], add1.inputs[1])
        nt.links.new(add1.outputs[0], add2.inputs[0])
        nt.links.new(emission.outputs[0], add2.inputs[1])
        nt.links.new(add2.outputs[0], out.inputs["Surface"])
    centre = np.mean([np.array(o.matrix_world.translation) for o in built.objects], axis=0)
    for obj in built.lights:
        light = obj.data
        gl = next(sl.light for sl in s.lights if f"GL_LIGHT{sl.light.index}" == obj.name)
        colour = np.array(gl.diffuse[:3])
        strength = float(colour.max()) if colour.max() > 0 else 0.0
        light.color = tuple(colour / strength) if strength > 0 else (1.0, 1.0, 1.0)
        if light.type == "SUN":
            light.energy = strength / calibration[0]
            light.angle = 0.0
        else:  # a point light falls off as 1/r²: GL's unattenuated strength at the objects' centre
            r = float(np.linalg.norm(np.array(obj.matrix_world.translation) - centre))
            light.energy = strength / calibration[1] * r * r
            light.shadow_soft_size = 0.0
            if light.type == "SPOT":
                light.spot_blend = min(1.0, gl.spot_exponent / 32.0)


# --- one run per method -------------------------------------------------------------------------

def run_blender(s: sc.Scene, engine: str, method: str, calibration) -> tuple[np.ndarray, dict]:
    import bpy

    from gl_lighting.blender.nodegen import compiler
    from gl_lighting.blender.scene_io import exact_render, importer

    bpy.ops.wm.read_homefile(use_empty=True)
    t0 = time.perf_counter()
    built = importer.build_scene(s, method="smooth" if method == "baseline" else method, compile=False)
    t1 = time.perf_counter()
    if method == "baseline":
        make_baseline(built, s, calibration)
    else:
        compiler.compile_scene(built.scene, method=method)
    t2 = time.perf_counter()
    r = exact_render.render(built.scene, engine=engine)
    t3 = time.perf_counter()
    return r.rgba, {"build_s": t1 - t0, "compile_s": t2 - t1, "render_s": t3 - t2, "total_s": t3 - t0}


def run_one(engine: str, method: str, s: sc.Scene, gl, calibration):
    if engine == "reference":
        t0 = time.perf_counter()
        img = core_render.render(s, method).rgba
        t = time.perf_counter() - t0
        return img, {"build_s": 0.0, "compile_s": 0.0, "render_s": t, "total_s": t}, None
    if engine == "mesa":
        t0 = time.perf_counter()
        img = gl.render(s, method)
        t = time.perf_counter() - t0
        return img, {"build_s": 0.0, "compile_s": 0.0, "render_s": t, "total_s": t}, gl.triangle_ids(s)
    return (*run_blender(s, engine, method, calibration), None)


STARTUP = {  # what a process needs before its first frame, per kind of method
    "reference": "import gl_lighting.core.render",
    "mesa": "import sys; sys.path.insert(0, 'tests'); import mesa_gl; mesa_gl.context()",
    "blender": "import bpy; import gl_lighting.blender.nodegen.compiler",
}


def startup_seconds(runs: int = 3) -> dict:
    """Python start, imports and exit, per kind, measured as child processes (median)."""
    import statistics
    import subprocess

    out = {}
    for kind, code in STARTUP.items():
        times = []
        for _ in range(runs):
            t = time.perf_counter()
            subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT, capture_output=True)
            times.append(time.perf_counter() - t)
        out[kind] = statistics.median(times)
    return out


def speed_accuracy(quick: bool, eevee: bool) -> list[dict]:
    import mesa_gl
    from test_mesa_conformance import _our_triangles

    gl = mesa_gl.context()
    startup = startup_seconds()
    print("process start-up: " + ", ".join(f"{k} {v:.2f} s" for k, v in startup.items()), flush=True)
    calibration = _calibration()
    scenes = {k: v for k, v in SCENES.items()}
    widths = WIDTHS
    if quick:
        scenes = {k: (p, kind, t[:1]) for k, (p, kind, t) in list(SCENES.items())[:1]}
        widths = WIDTHS[:1]
    methods = [m for m in METHODS if eevee or m[0] != "eevee"]
    if eevee:  # EEVEE's own pipeline shaders compile once per process: not a cost of any method
        run_blender(tessellated(*next(iter(scenes.values()))[:2], (6, 4), 32), "eevee", "smooth", calibration)
    rows = []
    for name, (preset, kind, tessellations) in scenes.items():
        for tess in tessellations:
            for width in widths:
                s = tessellated(preset, kind, tess, width)
                mesh = s.objects[0].mesh()
                truth = {m: core_render.render(s, m) for m in ("smooth", "flat")}
                our_tri = _our_triangles(s)[0]
                for engine, method in methods:
                    img, times, mesa_tri = run_one(engine, method, s, gl, calibration)
                    row = {"scene": name, "tessellation": "x".join(map(str, tess)), "vertices": len(mesh.positions),
                           "triangles": len(mesh.triangles), "width": s.viewport[0], "height": s.viewport[1],
                           "engine": engine, "method": method, **times,
                           "process_s": times["total_s"] + startup[engine if engine in startup else "blender"],
                           **_stats(img, truth["flat" if method == "flat" else "smooth"], method,
                                    None if mesa_tri is None else mesa_tri == our_tri)}
                    rows.append(row)
                    print(f"{name:17s} {row['tessellation']:6s} {width:4d}px {engine:9s} {method:8s} "
                          f"total {row['total_s']:7.3f} s  max {row['max_error_255']:9.4f}/255  "
                          f"mean {row['mean_error_255']:8.4f}", flush=True)
    return rows


def nodes_by_lights(eevee: bool, repeats: int = 1) -> list[dict]:
    """Specialised vs uber as lights are added: node count, and EEVEE's cold compile."""
    import tempfile

    import bpy
    import bench_addon

    from gl_lighting.blender.nodegen import builder, compiler
    from gl_lighting.blender.nodegen.key import LightKey, StateKey

    bpy.ops.wm.read_homefile(use_empty=True)
    kinds = [LightKey(0, True), LightKey(1), LightKey(2, False, True, True), LightKey(3, True, True),
             LightKey(4, False, False, True), LightKey(5, True), LightKey(6, False, True, True), LightKey(7, True)]
    uber = sum(builder.count_nodes(compiler.build_uber_group()).values())
    rows = []
    for k in range(1, 9):
        key = StateKey(lights=tuple(kinds[:k]))
        n = sum(builder.count_nodes(compiler.build_lighting_group(key)).values())
        rows.append({"lights": k, "key": key.name(), "specialised_nodes": n, "uber_nodes": uber,
                     "specialised_compile_s": "", "uber_compile_s": ""})
    if eevee:
        with tempfile.TemporaryDirectory(prefix="gl_chart_template_") as template:
            bench_addon._worker(["pipeline", "-"], template)
            for row in rows:
                if row["lights"] not in (1, 2, 4, 8):
                    continue
                runs = [bench_addon.cold_compile(str(row["lights"]), ["specialised", "uber"] if r % 2 == 0
                                                 else ["uber", "specialised"], template) for r in range(repeats)]
                for b in ("specialised", "uber"):
                    row[f"{b}_compile_s"] = float(np.median([run[b]["compile"] for run in runs]))
                print(f"{row['lights']} light(s): nodes {row['specialised_nodes']} vs {row['uber_nodes']}, EEVEE "
                      f"compile {row['specialised_compile_s']:.2f} vs {row['uber_compile_s']:.2f} s", flush=True)
    return rows


# --- charts -------------------------------------------------------------------------------------

MARKERS = {("reference", "smooth"): "o", ("reference", "flat"): "s", ("reference", "pixel"): "D",
           ("mesa", "smooth"): "*", ("mesa", "flat"): "P", ("cycles", "smooth"): "^", ("cycles", "flat"): "v",
           ("cycles", "pixel"): "<", ("eevee", "smooth"): ">", ("eevee", "pixel"): "d",
           ("cycles", "baseline"): "X"}


def plot_speed_accuracy(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    scenes = list(dict.fromkeys(r["scene"] for r in rows))
    fig, axes = plt.subplots(1, len(scenes), figsize=(7 * len(scenes), 5.5), squeeze=False)
    cmap = plt.get_cmap("tab10")
    for ax, scene in zip(axes[0], scenes):
        for i, (m, marker) in enumerate(MARKERS.items()):
            pts = [r for r in rows if r["scene"] == scene and (r["engine"], r["method"]) == m]
            if not pts:
                continue
            ax.scatter([r["total_s"] for r in pts], [max(r["max_error_255"], ERROR_FLOOR) for r in pts],
                       s=[12 + 40 * (r["width"] / 512) for r in pts], marker=marker, color=cmap(i % 10),
                       label=f"{m[0]} {m[1]}", alpha=0.8)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.axhline(0.5, color="grey", lw=0.8, ls="--")
        ax.text(ax.get_xlim()[0], 0.55, " 0.5/255 (Cycles tolerance)", fontsize=7, color="grey")
        ax.axhline(1.0, color="grey", lw=0.8, ls=":")
        ax.set_xlabel("time per frame, whole method (s, log)")
        ax.set_ylabel(f"max error vs real GL's image (1/255, log; floor {ERROR_FLOOR})")
        ax.set_title(f"{scene}: tessellations × {'/'.join(map(str, sorted({r['width'] for r in rows})))} px")
        ax.grid(True, which="both", alpha=0.2)
    axes[0][-1].legend(fontsize=7, loc="center left", bbox_to_anchor=(1.0, 0.5))
    fig.suptitle("Speed against accuracy (marker size = resolution)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_nodes(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
    k = [r["lights"] for r in rows]
    a.plot(k, [r["specialised_nodes"] for r in rows], "o-", label="specialised (per state key)")
    a.plot(k, [r["uber_nodes"] for r in rows], "s--", label="uber (every feature on)")
    a.set_xlabel("GL lights (mixed kinds)")
    a.set_ylabel("nodes in the lighting group")
    a.legend()
    a.grid(alpha=0.3)
    timed = [r for r in rows if r["specialised_compile_s"] != ""]
    if timed:
        b.plot([r["lights"] for r in timed], [r["specialised_compile_s"] for r in timed], "o-", label="specialised")
        b.plot([r["lights"] for r in timed], [r["uber_compile_s"] for r in timed], "s--", label="uber")
        b.set_ylabel("EEVEE cold compile (s)")
        b.legend()
    else:
        b.text(0.5, 0.5, "EEVEE not measured (--skip-eevee)", ha="center", transform=b.transAxes)
    b.set_xlabel("GL lights (mixed kinds)")
    b.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_pixel_nodes(rows: list[dict], path: Path, before: list[dict] | None = None) -> None:
    """Left: Cycles 1080p render time as lights are added, per method (the bar: min to max over
    the runs). Right: the group's nodes, and those of them that run per shading point, against the
    render time ÷ plain Emission. before: rows of an older commit's run (its per-pixel curve)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    styles = {"pixel": ("o-", "per pixel (lighting group)"), "smooth": ("^-", "per vertex (GL_SMOOTH)"),
              "plain": ("s--", "plain Emission")}
    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.5))
    for method, (style, label) in styles.items():
        pts = sorted((r for r in rows if r["method"] == method), key=lambda r: r["lights"])
        if not pts:
            continue
        k = [r["lights"] for r in pts]
        med = np.array([r["median_s"] for r in pts])
        a.errorbar(k, med, yerr=[med - [r["min_s"] for r in pts], [r["max_s"] for r in pts] - med], fmt=style,
                   capsize=3, label=label)
    if before:
        pts = sorted((r for r in before if r["method"] == "pixel"), key=lambda r: r["lights"])
        med = np.array([r["median_s"] for r in pts])
        a.errorbar([r["lights"] for r in pts], med, yerr=[med - [r["min_s"] for r in pts],
                                                            [r["max_s"] for r in pts] - med],
                   fmt="o:", color="grey", capsize=3, label="per pixel, before (its own run)")
    a.set_xlabel("GL lights (mixed kinds, bench_addon.MIXED_LIGHTS)")
    a.set_ylabel("Cycles render, 1920×1080, 1 sample (s)")
    a.set_ylim(bottom=0)
    a.legend()
    a.grid(alpha=0.3)
    # right: ÷ the plain material of the same light count, rendered in turn in the same process (a
    # ratio taken side by side holds on a shared machine, where the absolute times do not)
    series = [(rows, "pixel", "nodes", "o-", None, "per pixel: group nodes (label: lights)"),
              (rows, "pixel", "per_point", "D-", None, "per pixel: nodes run per shading point"),
              (rows, "smooth", "nodes", "^", None, "per vertex")]
    if before:
        series += [(before, "pixel", "nodes", "o:", "grey", "per pixel before: group nodes"),
                   (before, "pixel", "per_point", "D:", "grey", "per pixel before: per shading point")]
    for data, method, count, style, colour, label in series:
        plain = {r["lights"]: r["median_s"] for r in data if r["method"] == "plain"}
        pts = sorted((r for r in data if r["method"] == method and r["lights"] in plain
                      and r.get(count, "") not in ("", None)), key=lambda r: r["lights"])
        if not pts:
            continue
        b.plot([r[count] for r in pts], [r["median_s"] / plain[r["lights"]] for r in pts], style, color=colour,
               label=label)
        if method == "pixel" and count == "nodes" and data is rows:
            for r in pts:
                b.annotate(f"{r['lights']}", (r["nodes"], r["median_s"] / plain[r["lights"]]),
                           textcoords="offset points", xytext=(4, -10), fontsize=8)
    plain = {r["lights"]: r["median_s"] for r in rows if r["method"] == "plain"}
    if plain:
        b.axhline(1.0, color="grey", ls="--", lw=0.8, label="plain Emission")
        b.set_xlabel("nodes: the material's group (per vertex: its shade group); per point: group + rig")
        b.set_ylabel("render time ÷ plain Emission (same run)")
        b.set_xlim(left=0)
        b.set_ylim(bottom=0)
        b.legend()
        b.grid(alpha=0.3)
    fig.suptitle("Per pixel against per vertex and plain Emission: nodes and Cycles render time")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def pixel_nodes(out: Path, runs: int = 3, quick: bool = False, before: Path | None = None) -> None:
    """quick: 1 and 8 lights at 192×108, one render each (a smoke run, not a measurement).
    before: a chart-pixel-nodes.csv of an older commit (this function run with PYTHONPATH on its
    add-on), drawn beside this run's and copied as chart-pixel-nodes-before.csv."""
    import bench_addon

    size = (192, 108) if quick else (1920, 1080)
    print(f"Cycles {size[0]}x{size[1]} as lights are added (per pixel, per vertex, plain Emission):", flush=True)
    rows = bench_addon.cycles_by_lights(1 if quick else runs, (1, 8) if quick else range(1, 9), size)
    write_csv(rows, out / "chart-pixel-nodes.csv", list(rows[0]))
    old = read_csv(before) if before is not None else None
    if old is not None and before.resolve() != (out / "chart-pixel-nodes-before.csv").resolve():
        write_csv(old, out / "chart-pixel-nodes-before.csv", list(old[0]))
    plot_pixel_nodes(rows, out / "chart-pixel-nodes.png", old)
    print(f"wrote {out / 'chart-pixel-nodes.png'} (+ .csv)")


def read_csv(path: Path) -> list[dict]:
    """Rows of write_csv, numbers back as numbers ("" stays "")."""
    def value(v: str):
        try:
            return int(v)
        except ValueError:
            try:
                return float(v)
            except ValueError:
                return v
    with open(path, newline="") as f:
        return [{k: value(v) for k, v in r.items()} for r in csv.DictReader(f)]


def write_csv(rows: list[dict], path: Path, fields) -> None:
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields)
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--quick", action="store_true", help="one scene, one tessellation, one resolution")
    p.add_argument("--skip-eevee", action="store_true", help="no EEVEE runs (no EGL, or to save time)")
    p.add_argument("--out", type=Path, default=ROOT / "docs")
    p.add_argument("--only", choices=("pixel-nodes",), help="make one chart alone")
    p.add_argument("--runs", type=int, default=3, help="Cycles renders per method and light count (pixel-nodes)")
    p.add_argument("--before", type=Path, help="pixel-nodes: an older commit's chart-pixel-nodes.csv to draw beside")
    args = p.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    if args.only == "pixel-nodes":
        pixel_nodes(args.out, args.runs, before=args.before)
        return 0
    eevee = not args.skip_eevee
    rows = speed_accuracy(args.quick, eevee)
    write_csv(rows, args.out / "chart-speed-accuracy.csv", FIELDS)
    plot_speed_accuracy(rows, args.out / "chart-speed-accuracy.png")
    node_rows = nodes_by_lights(eevee and not args.quick, repeats=3)
    write_csv(node_rows, args.out / "chart-nodes.csv", list(node_rows[0]))
    plot_nodes(node_rows, args.out / "chart-nodes.png")
    print(f"wrote {args.out / 'chart-speed-accuracy.png'} (+ .csv) and {args.out / 'chart-nodes.png'} (+ .csv)")
    pixel_nodes(args.out, args.runs, args.quick)
    return 0


if __name__ == "__main__":
    print(machine_line(), flush=True)
    status = main()
    print(machine_line("end"))
    sys.exit(status)
