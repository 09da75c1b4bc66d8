"""Speed of the Blender add-on against its aims, measured side by side in one run.

    /tmp/venv311/bin/python tests/bench/bench_addon.py [--repeats N] [--skip-eevee]

Prints ratios; asserts nothing about time (docs/benchmarks.md, "## Blender add-on", holds the
numbers of a run and the aims).

(a) The specialised lighting group against the uber group (compile_scene(build="uber"): every
    feature on, the same image), for 1 directional light and for 8 mixed lights: node count
    (aim: specialised single-light <= 1/3 of uber's) and EEVEE compile time (aim <= 1/2).
    Cold compile, measured fairly. Two caches would hide a compile: Mesa's on-disk shader
    cache ($XDG_CACHE_HOME/mesa_shader_cache: llvmpipe keeps the machine code of every GLSL
    program it compiled, keyed by its source, so a second process "compiles" in ms) and
    Blender's own ($XDG_CACHE_HOME/blender); inside a process Blender also reuses a compiled
    pass for identical code. So: one process with an empty XDG_CACHE_HOME renders a plain
    Emission material and fills a TEMPLATE cache with EEVEE's pipeline shaders (~12 s cold, the
    same for every tree, and not what is compared). Each measurement is then a fresh process
    whose XDG_CACHE_HOME is a fresh copy of that template: it renders the plain material (warm
    pipeline) 4 times, then, for each build in turn (order alternated between runs), compiles
    the GL material and renders it 4 times: compile time = first render - median of the 3 warm
    renders of the same shaders (which give the same image as the first: no placeholder was
    used). The GL shaders are in no cache. Wall and CPU (all threads) time are both printed;
    the warm renders' jitter (+-0.2 s) is why several runs are taken.
(b) Cycles render time at 1920x1080 with 8 lights: the GL material / a plain Emission material
    (constant colour, strength 1), the same scene and settings (exact_render.configure: 1
    sample, no bounces, emission sampling off on both), median of several renders, alternated,
    after a warm-up each; bpy.ops.render.render without writing a file (aim <= 1.3). The same
    for 1 directional light, and the uber group's time, for comparison.
(c) The checker on the default scene as a whole process:
    `python -m gl_lighting check presets/scenes/redbook-5-2-sphere.json --out DIR`, wall time
    (median of 3) and its stages from DIR/report.json (aim <= 5 s), interleaved with the
    reference-only `python -m gl_lighting render` of the same file: check / reference (aim <= 4).
(d) EEVEE parity on every preset at 96 px wide (max error in 1/255, tolerance 1) and the EEVEE
    check of the default scene as a process, cold (fresh XDG_CACHE_HOME) and warm.
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from common import (count_nodes, cycles_scene_with_baseline, interleaved_times, machine_line, plain_emission_material,
                    wear)

ROOT = Path(__file__).resolve().parents[2]
BUILDS = ("specialised", "uber")
PRESETS = ROOT / "presets" / "scenes"
SPHERE = PRESETS / "redbook-5-2-sphere.json"

# 8 lights of every kind the key distinguishes: d, p, psa, ds, pa, d, ps a(linear), d
MIXED_LIGHTS = [
    {"index": 0, "position": [1.0, 1.0, 1.0, 0.0], "diffuse": [0.15, 0.12, 0.1, 1.0],
     "specular": [0.1, 0.1, 0.1, 1.0]},
    {"index": 1, "position": [2.0, 1.0, 3.0, 1.0], "diffuse": [0.12, 0.1, 0.1, 1.0],
     "specular": [0.1, 0.1, 0.1, 1.0]},
    {"index": 2, "position": [-2.0, 2.0, 1.0, 1.0], "spot_direction": [2.0, -2.0, -1.0], "spot_cutoff": 45.0,
     "spot_exponent": 2.0, "constant_attenuation": 1.5, "linear_attenuation": 0.5, "quadratic_attenuation": 0.2,
     "diffuse": [0.3, 0.2, 0.1, 1.0], "specular": [0.2, 0.2, 0.2, 1.0]},
    {"index": 3, "position": [0.0, 0.0, 1.0, 0.0], "spot_direction": [0.0, 0.0, -1.0], "spot_cutoff": 60.0,
     "spot_exponent": 10.0, "diffuse": [0.1, 0.1, 0.15, 1.0], "specular": [0.1, 0.1, 0.1, 1.0]},
    {"index": 4, "position": [0.0, 3.0, 0.0, 1.0], "quadratic_attenuation": 0.1, "diffuse": [0.1, 0.15, 0.1, 1.0],
     "specular": [0.1, 0.1, 0.1, 1.0]},
    {"index": 5, "position": [-1.0, 0.0, 1.0, 0.0], "diffuse": [0.1, 0.1, 0.1, 1.0],
     "specular": [0.05, 0.05, 0.05, 1.0]},
    {"index": 6, "position": [1.0, -2.0, 2.0, 1.0], "spot_direction": [-1.0, 2.0, -2.0], "spot_cutoff": 30.0,
     "linear_attenuation": 0.3, "diffuse": [0.2, 0.1, 0.2, 1.0], "specular": [0.1, 0.1, 0.1, 1.0]},
    {"index": 7, "position": [0.0, -1.0, 1.0, 0.0], "diffuse": [0.08, 0.08, 0.08, 1.0],
     "specular": [0.05, 0.05, 0.05, 1.0]},
]


def scene_dict(lights: str, size=(96, 96)) -> dict:
    """A sphere in front of a backdrop plane that fills the frame (every pixel runs the material)."""
    sphere = json.loads(SPHERE.read_text())
    w, h = size
    return {
        "format": "gl-lighting-scene", "version": 1, "viewport": [w, h],
        "projection": {"perspective": [40.0, None, 1.0, 30.0]},
        "view": [{"look_at": {"eye": [0.0, 0.0, 6.0], "center": [0.0, 0.0, 0.0], "up": [0.0, 1.0, 0.0]}}],
        "light_model": {"ambient": [0.2, 0.2, 0.2, 1.0]},
        "lights": sphere["lights"] if lights == "1d" else MIXED_LIGHTS[:int(lights)],
        "materials": {"m": {"front": {"diffuse": [0.7, 0.6, 0.5, 1.0], "specular": [0.6, 0.6, 0.6, 1.0],
                                      "shininess": 30.0}}},
        "objects": [
            {"name": "ball", "mesh": {"sphere": {"radius": 1.5, "slices": 32, "stacks": 24}}, "material": "m"},
            {"name": "backdrop", "mesh": {"plane": {"size": [30.0, 20.0], "divisions": [4, 4]}}, "material": "m",
             "transform": [{"translate": [0.0, 0.0, -4.0]}]},
        ],
    }


# --- (a) worker: one cold EEVEE compile in a fresh process -------------------------------------

WARM_RENDERS = 3


def worker_compile(lights: str, order: list[str]) -> dict:
    """In a fresh process with an empty cache: EEVEE's start and pipeline on a plain Emission
    material, then each build in `order` compiled and rendered cold, then warm."""
    import resource

    import bpy
    import numpy as np

    from gl_lighting.blender.nodegen import compiler
    from gl_lighting.blender.scene_io import exact_render, importer
    from gl_lighting.core import scene as sc

    t_start = time.perf_counter()
    bpy.ops.wm.read_homefile(use_empty=True)
    s = sc.scene_from_dict(scene_dict(lights))
    built = importer.build_scene(s, compile=False, method="pixel")
    scene = built.scene
    plain = plain_emission_material()
    gl_mats = [o.material_slots[0].material for o in built.objects]

    def use(mats):
        for o, m in zip(built.objects, mats):
            o.material_slots[0].material = m

    def cpu():
        r = resource.getrusage(resource.RUSAGE_SELF)
        return r.ru_utime + r.ru_stime

    def rnd():
        c = cpu()
        r = exact_render.render(scene, engine="eevee")
        return r.seconds, cpu() - c, r.rgba

    use([plain] * len(built.objects))
    pipeline_first = rnd()[0]  # EEVEE's start, its pipeline shaders, the world, the Emission surface
    plain_warm = statistics.median(rnd()[0] for _ in range(WARM_RENDERS))
    res = {"lights": lights, "order": order, "pipeline_first_render": pipeline_first, "plain_warm_render": plain_warm}
    for build in order:
        use(gl_mats)
        comp = compiler.compile_scene(scene, build=build)
        first, first_cpu, first_img = rnd()
        warm = [rnd() for _ in range(WARM_RENDERS)]
        second, second_cpu = statistics.median(w[0] for w in warm), statistics.median(w[1] for w in warm)
        name, group = next(iter(comp.groups.items()))
        res[build] = {"group": name, "nodes": group["nodes"], "gl_first_render": first, "gl_warm_render": second,
                      "compile": first - second, "compile_cpu": first_cpu - second_cpu,
                      # the first render used the real shader, not a placeholder
                      "first_render_identical": all(np.array_equal(first_img, w[2]) for w in warm)}
        use([plain] * len(built.objects))
        rnd()  # back to the plain material, so the next build starts from the same state
    res["process_seconds"] = time.perf_counter() - t_start
    return res


def worker_pipeline() -> dict:
    """Fill the (fresh) cache with EEVEE's pipeline shaders: the plain Emission scene only."""
    import bpy

    from gl_lighting.blender.scene_io import exact_render, importer
    from gl_lighting.core import scene as sc

    bpy.ops.wm.read_homefile(use_empty=True)
    built = importer.build_scene(sc.scene_from_dict(scene_dict("1d")), compile=False, method="pixel")
    plain = plain_emission_material()
    for o in built.objects:
        o.material_slots[0].material = plain
    return {"pipeline_cold_render": exact_render.render(built.scene, engine="eevee").seconds}


def _worker(args: list[str], cache: str) -> dict:
    env = dict(os.environ, XDG_CACHE_HOME=cache)
    p = subprocess.run([sys.executable, __file__, "--worker", *args], capture_output=True, text=True, env=env, cwd=ROOT)
    if p.returncode != 0:
        raise RuntimeError(f"worker {args} failed ({p.returncode}): {p.stderr[-2000:]}")
    return json.loads(p.stdout.strip().splitlines()[-1])


def cold_compile(lights: str, order: list[str], template: str) -> dict:
    """One measurement in a fresh process whose cache is a fresh copy of `template` (EEVEE's
    pipeline shaders only): the GL materials' shaders are in no cache."""
    with tempfile.TemporaryDirectory(prefix="gl_bench_cache_") as cache:
        shutil.copytree(template, cache, dirs_exist_ok=True)
        return _worker([lights, ",".join(order)], cache)


def bench_nodes_and_compile(repeats: int, eevee: bool) -> dict:
    import bpy

    from gl_lighting.blender.nodegen import builder, compiler
    from gl_lighting.blender.nodegen.key import LightKey, StateKey

    bpy.ops.wm.read_homefile(use_empty=True)
    keys = {"1d": StateKey(lights=(LightKey(0, directional=True),)),
            "8 mixed": StateKey(lights=(LightKey(0, True), LightKey(1), LightKey(2, False, True, True),
                                        LightKey(3, True, True), LightKey(4, False, False, True), LightKey(5, True),
                                        LightKey(6, False, True, True), LightKey(7, True)))}
    uber = sum(builder.count_nodes(compiler.build_uber_group()).values())
    res = {"nodes": {}, "compile": {}}
    print("(a) specialised vs uber lighting group")
    for name, key in keys.items():
        n = sum(builder.count_nodes(compiler.build_lighting_group(key)).values())
        res["nodes"][name] = {"key": key.name(), "specialised": n, "uber": uber}
        print(f"    nodes, {name:8s} ({key.name()}): specialised {n}, uber {uber}: ratio {n / uber:.3f}"
              + ("  (aim <= 1/3)" if name == "1d" else ""))
    if not eevee:
        return res
    with tempfile.TemporaryDirectory(prefix="gl_bench_template_") as template:
        pipeline_cold = _worker(["pipeline", "-"], template)["pipeline_cold_render"]
        res["pipeline_cold_render"] = pipeline_cold
        print(f"    EEVEE's own pipeline shaders, cold: first render {pipeline_cold:.2f} s (the same for both builds; "
              "kept in a template cache)")
        print(f"    EEVEE cold material compile: {repeats} run(s) per light set, each a fresh process with a fresh "
              "copy of the template cache, both builds per run (order alternated):")
        for lights in ("1d", "8"):
            runs = [cold_compile(lights, ["specialised", "uber"] if r % 2 == 0 else ["uber", "specialised"], template)
                    for r in range(repeats)]
            res["compile"][lights] = _report_compile(lights, runs)
    return res


def _report_compile(lights: str, runs: list[dict]) -> dict:
    med = {b: {k: statistics.median(run[b][k] for run in runs)
               for k in ("compile", "compile_cpu", "gl_first_render", "gl_warm_render")} for b in BUILDS}
    identical = all(run[b]["first_render_identical"] for run in runs for b in BUILDS)
    sp, ub = med["specialised"], med["uber"]
    label = "1 directional" if lights == "1d" else "8 mixed"
    print(f"    {label:13s}: compile specialised {sp['compile']:.2f} s, uber {ub['compile']:.2f} s: "
          f"ratio {sp['compile'] / ub['compile']:.3f}" + ("  (aim <= 1/2)" if lights == "1d" else ""))
    print("                   per run: specialised " + ", ".join(f"{run['specialised']['compile']:.2f}" for run in runs)
          + "; uber " + ", ".join(f"{run['uber']['compile']:.2f}" for run in runs) + " s")
    print(f"                   CPU time: specialised {sp['compile_cpu']:.2f} s, uber {ub['compile_cpu']:.2f} s: "
          f"ratio {sp['compile_cpu'] / ub['compile_cpu']:.3f}")
    print(f"                   first GL render {sp['gl_first_render']:.2f} / {ub['gl_first_render']:.2f} s, "
          f"warm {sp['gl_warm_render']:.2f} / {ub['gl_warm_render']:.2f} s; "
          f"first renders identical to the warm ones: {identical}")
    return {"median": med, "runs": runs, "first_render_identical": identical}


# --- (b) Cycles 1080p: GL material vs plain Emission ------------------------------------------

def bench_cycles_1080p(runs: int) -> dict:
    import bpy

    from gl_lighting.blender.nodegen import compiler
    from gl_lighting.blender.scene_io import exact_render

    print(f"(b) Cycles 1920x1080 (sphere + backdrop: every pixel shaded), median of {runs} renders, alternated:")
    out = {}
    for lights in ("8", "1d"):
        built, plain, gl = cycles_scene_with_baseline(scene_dict(lights, size=(1920, 1080)))
        scene = built.scene
        nodes_of = {}

        def use(mode):
            wear(built.objects, plain if mode == "plain" else gl, gl_modifier=mode != "plain")
            if mode == "smooth":  # GL's per-vertex look: the equation in the modifier, 2 nodes per pixel
                compiler.compile_scene(scene, method="smooth")
            elif mode != "plain":
                compiler.compile_scene(scene, method="pixel", build=mode)  # rewires only when the build changes
            if mode != "plain":
                g = gl.node_tree.nodes["GL lighting"].node_tree
                nodes_of[mode] = (g.name, count_nodes(g))

        def rnd():
            with exact_render._quiet():
                bpy.ops.render.render(write_still=False, scene=scene.name)

        times = interleaved_times(("specialised", "plain", "uber", "smooth"), use, rnd, runs)
        med = {k: statistics.median(v) for k, v in times.items()}
        ratio = med["specialised"] / med["plain"]
        label = "8 lights" if lights == "8" else "1 directional light"
        print(f"    {label}: GL material ({nodes_of['specialised'][0]}, {nodes_of['specialised'][1]} nodes) "
              f"{med['specialised']:.3f} s, plain Emission {med['plain']:.3f} s: ratio {ratio:.2f}"
              + ("  (aim <= 1.3)" if lights == "8" else ""))
        print(f"        per vertex (smooth: {nodes_of['smooth'][0]}, {nodes_of['smooth'][1]} nodes per pixel, the "
              f"equation in the modifier) {med['smooth']:.3f} s: ratio {med['smooth'] / med['plain']:.2f}"
              + ("  (aim <= 1.3)" if lights == "8" else ""))
        print(f"        uber group ({nodes_of['uber'][1]} nodes) {med['uber']:.3f} s: ratio to plain "
              f"{med['uber'] / med['plain']:.2f}; per run: GL " + ", ".join(f"{t:.2f}" for t in times["specialised"])
              + "; plain " + ", ".join(f"{t:.2f}" for t in times["plain"]))
        out[lights] = {"median": med, "runs": times, "ratio": ratio, "smooth_ratio": med["smooth"] / med["plain"],
                       "groups": nodes_of}
    return out


def _per_point(material_tree, group):
    """The nodes of the material's group and rig that run per shading point (builder.per_point_nodes;
    "" for an add-on without it, e.g. an older commit's)."""
    from gl_lighting.blender.nodegen import builder, user_nodes

    if not hasattr(builder, "per_point_nodes"):
        return ""
    rig = material_tree.nodes.get(user_nodes.RIG_NODE)
    return builder.per_point_nodes(group) + (builder.per_point_nodes(rig.node_tree) if rig is not None else 0)


def cycles_by_lights(runs: int = 3, counts=range(1, 9), size=(1920, 1080), methods=("pixel", "smooth", "plain")
                     ) -> list[dict]:
    """(b) as lights are added (the first k of MIXED_LIGHTS): per pixel, per vertex (smooth) and a
    plain Emission material, rendered in turn after a warm-up each, `runs` times; one row per
    light count and method with its nodes (per pixel: the lighting group's; per vertex: the shade
    group's, what runs per pixel; plain: 0, the Emission alone) and the render times (s). For
    docs/chart-pixel-nodes.png (chart.py)."""
    import bpy

    from gl_lighting.blender.nodegen import compiler, per_vertex
    from gl_lighting.blender.scene_io import exact_render, importer
    from gl_lighting.core import scene as sc

    rows = []
    for k in counts:
        bpy.ops.wm.read_homefile(use_empty=True)
        built = importer.build_scene(sc.scene_from_dict(scene_dict(str(k), size=size)), method="pixel")
        scene = built.scene
        exact_render.configure(scene, "cycles")
        plain = plain_emission_material()
        plain.cycles.emission_sampling = "NONE"  # as on the GL materials
        gl = built.objects[0].material_slots[0].material

        def use(mode):
            for o in built.objects:
                o.material_slots[0].material = plain if mode == "plain" else gl
            if mode == "plain":
                for o in built.objects:
                    per_vertex.remove_modifier(o)
            else:
                compiler.compile_scene(scene, method=mode)

        def rnd():
            with exact_render._quiet():
                bpy.ops.render.render(write_still=False, scene=scene.name)

        nodes, per_point = {}, {}
        for mode in methods:
            if mode != "plain":
                use(mode)
                g = gl.node_tree.nodes["GL lighting"].node_tree
                nodes[mode] = (g.name, len([n for n in g.nodes if n.bl_idname != "NodeFrame"]))
                per_point[mode] = _per_point(gl.node_tree, g)
        times = interleaved_times(methods, use, rnd, runs)  # with its warm-up: shaders, kernels, attributes
        for mode in methods:
            group, n = nodes.get(mode, ("Emission", 0))
            rows.append({"lights": k, "method": mode, "group": group, "nodes": n, "per_point": per_point.get(mode, 0),
                         "median_s": statistics.median(times[mode]), "min_s": min(times[mode]),
                         "max_s": max(times[mode]), "runs": len(times[mode])})
        med = {r["method"]: r["median_s"] for r in rows if r["lights"] == k}
        print(f"    {k} light(s): " + ", ".join(f"{m} {med[m]:.3f} s ({nodes.get(m, ('', 0))[1]} nodes)"
                                           for m in methods)
              + (f"; per pixel / plain {med['pixel'] / med['plain']:.2f}" if "plain" in med and "pixel" in med
                 else ""), flush=True)
    return rows


# --- (c) the checker as a process ------------------------------------------------------------

def check_process(args: list[str], env=None) -> tuple[float, dict, str]:
    with tempfile.TemporaryDirectory(prefix="gl_bench_check_") as out:
        t = time.perf_counter()
        p = subprocess.run([sys.executable, "-m", "gl_lighting", "check", *args, "--out", out], capture_output=True,
                           text=True, cwd=ROOT, env=env)
        wall = time.perf_counter() - t
        if p.returncode != 0:
            raise RuntimeError(f"check {' '.join(args)} exited {p.returncode}: {p.stderr[-2000:]}")
        report = json.loads((Path(out) / "report.json").read_text())
    return wall, report, p.stdout.strip()


def reference_process(scene: Path) -> float:
    """The reference-only process of the same scene: `python -m gl_lighting render`."""
    with tempfile.TemporaryDirectory(prefix="gl_bench_render_") as out:
        t = time.perf_counter()
        p = subprocess.run([sys.executable, "-m", "gl_lighting", "render", str(scene), "--out",
                            str(Path(out) / "r.npy")], capture_output=True, text=True, cwd=ROOT)
        wall = time.perf_counter() - t
        if p.returncode != 0:
            raise RuntimeError(f"render {scene} exited {p.returncode}: {p.stderr[-2000:]}")
    return wall


def bench_checker(runs: int = 3) -> dict:
    """The check and the reference-only render of the default scene, interleaved, `runs` each."""
    args = [str(SPHERE.relative_to(ROOT))]  # the scene's own method: GL_SMOOTH, per vertex
    results, refs = [], []
    for _ in range(runs):
        results.append(check_process(args))
        refs.append(reference_process(SPHERE))
    walls = [w for w, _, _ in results]
    i = walls.index(statistics.median(walls))
    wall, report, line = results[i]
    stages = report["seconds"]
    # the reference runs on a thread beside Blender (checker._start_reference): only what it
    # added after Blender's render (reference_wait) is time of its own
    serial = {k: v for k, v in stages.items() if k != "reference"}
    other = wall - sum(serial.values())
    ref = statistics.median(refs)
    print(f"(c) python -m gl_lighting check {' '.join(args)} --out DIR  ({report['size'][0]}x{report['size'][1]}, "
          f"median of {runs}): {wall:.2f} s [{min(walls):.2f}-{max(walls):.2f}]  (aim <= 5 s); reference-only "
          f"process {ref:.2f} s [{min(refs):.2f}-{max(refs):.2f}]: check / reference {wall / ref:.2f} (aim <= 4)")
    print("    " + ", ".join(f"{k} {v:.3f}" for k, v in stages.items())
          + f"; python start + imports + exit {other:.3f} s (the reference on its own thread: not in the sum)")
    print(f"    {line}")
    return {"wall": wall, "walls": walls, "stages": stages, "other": other, "summary": line, "reference": ref,
            "reference_walls": refs}


# --- (e) the per-vertex modifier's cost per frame -------------------------------------------------

def bench_modifier(runs: int = 5) -> dict:
    """The GL modifier re-evaluated (what every frame of an animation pays), on a sphere of
    256×128 (32 514 vertices, lit per vertex: an imported scene's inputs are per vertex) with 1
    and with 8 lights, in vertex·lights per second, next to the reference evaluator lighting the
    same vertices (numpy float64) in one run."""
    import bpy

    from gl_lighting.blender.scene_io import importer
    from gl_lighting.core import evaluate as ev, render as core_render, scene as sc

    print(f"(e) the per-vertex modifier re-evaluated, sphere 256x128, median of {runs}:")
    out = {}
    for lights in ("1d", "8"):
        bpy.ops.wm.read_homefile(use_empty=True)
        d = scene_dict(lights)
        d["objects"] = [{"name": "ball", "mesh": {"sphere": {"radius": 1.5, "slices": 256, "stacks": 128}},
                         "material": "m"}]
        s = sc.scene_from_dict(d)
        built = importer.build_scene(s, method="smooth")
        obj = built.objects[0]
        domain = obj.modifiers["GL lighting"].node_group.get("gl_mesh_key", "")
        domain = "POINT" if '"domain": "POINT"' in domain else "CORNER"
        corners = len(obj.data.vertices) if domain == "POINT" else len(obj.data.loops)
        n_lights = len(s.gl_state().enabled_lights)
        times = []
        for _ in range(runs + 1):
            obj.update_tag()
            t = time.perf_counter()
            bpy.context.view_layer.update()
            times.append(time.perf_counter() - t)
        gn = statistics.median(times[1:])
        eye = core_render.eye_lights(s)
        o = s.objects[0]
        mesh = o.mesh()
        mv = s.object_modelview(o)
        pos, normal = ev.eye_positions(mesh.positions, mv), ev.eye_normals(mesh.normals, mv, s.normal_mode)
        front, _ = core_render.materials(s, o, core_render.object_colors(o, mesh))
        ref = []
        for _ in range(runs + 1):  # the lighting alone, as the modifier's time is
            t = time.perf_counter()
            ev.light_vertices(pos, normal, eye, s.light_model, front)
            ref.append(time.perf_counter() - t)
        rt = statistics.median(ref[1:])
        verts = len(mesh.positions)
        label = "8 lights" if lights == "8" else "1 directional"
        print(f"    {label}: modifier {gn * 1e3:.1f} ms for {corners} {domain.lower()}s = "
              f"{corners * n_lights / gn / 1e6:.1f} M lit·lights/s; reference {rt * 1e3:.1f} ms for {verts} vertices = "
              f"{verts * n_lights / rt / 1e6:.1f} M vertex·lights/s")
        out[lights] = {"modifier_s": gn, "lit": corners, "domain": domain, "reference_s": rt, "vertices": verts,
                       "lights": n_lights}
    return out


# --- (d) EEVEE parity on the presets, and the EEVEE check cold and warm ------------------------

def bench_eevee_presets() -> dict:
    import bpy  # noqa: F401

    from gl_lighting import checker

    print("(d) EEVEE per pixel on the presets, 96 px wide (tolerance 1/255)")
    rows = {}
    with tempfile.TemporaryDirectory(prefix="gl_bench_eevee_") as out:
        for p in sorted(PRESETS.glob("*.json")):
            w, h = json.loads(p.read_text()).get("viewport", [256, 256])
            size = (96, round(96 * h / w))
            r = checker.check(p, Path(out) / p.stem, engine="eevee", method="pixel", size=size)
            o = r.report["overall"]
            rows[p.stem] = {"max": o["max_error_255"], "mean": o["mean_error_255"], "ok": r.ok,
                            "render": r.report["seconds"]["render"], "size": list(size)}
            print(f"    {p.stem:34s} max {o['max_error_255']:.4f}  mean {o['mean_error_255']:.4f}  "
                  f"render {r.report['seconds']['render']:.2f} s  {'ok' if r.ok else 'FAIL'}")
    args = [str(SPHERE.relative_to(ROOT)), "--engine", "eevee", "--method", "pixel", "--size", "96x96"]
    with tempfile.TemporaryDirectory(prefix="gl_bench_cache_") as cache:
        env = dict(os.environ, XDG_CACHE_HOME=cache)
        cold, cold_report, _ = check_process(args, env)
        warm, warm_report, _ = check_process(args, env)
    print(f"    python -m gl_lighting check {' '.join(args)} --out DIR: cold cache {cold:.2f} s "
          f"(render {cold_report['seconds']['render']:.2f} s), warm {warm:.2f} s "
          f"(render {warm_report['seconds']['render']:.2f} s)")
    return {"presets": rows, "process_cold": cold, "process_warm": warm,
            "render_cold": cold_report["seconds"]["render"], "render_warm": warm_report["seconds"]["render"]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=6, help="cold EEVEE processes per light set (a)")
    ap.add_argument("--runs", type=int, default=5, help="Cycles renders per material (b)")
    ap.add_argument("--skip-eevee", action="store_true", help="leave out the EEVEE parts of (a) and (d)")
    ap.add_argument("--json", type=Path, default=None, help="also write every number to this file")
    ap.add_argument("--only", default="abcde", help="which parts to run, e.g. --only b (default: abcde)")
    ap.add_argument("--worker", nargs=2, metavar=("LIGHTS", "ORDER"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        lights, order = args.worker
        print(json.dumps(worker_pipeline() if lights == "pipeline" else worker_compile(lights, order.split(","))))
        return 0
    import bpy

    from gl_lighting.blender.scene_io import exact_render

    eevee = not args.skip_eevee
    if eevee:
        ok, detail = exact_render.egl_status()
        if not ok:
            print(f"EEVEE cannot start here ({detail}): its parts are left out")
            eevee = False
    print(machine_line(), flush=True)
    results = {"blender": bpy.app.version_string, "cpus": os.cpu_count()}
    if "a" in args.only:
        results["a"] = bench_nodes_and_compile(args.repeats, eevee)
    if "b" in args.only:
        results["b"] = bench_cycles_1080p(args.runs)
    if "c" in args.only:
        results["c"] = bench_checker()
    if eevee and "d" in args.only:
        results["d"] = bench_eevee_presets()
    if "e" in args.only:
        results["e"] = bench_modifier()
    if args.json:
        args.json.write_text(json.dumps(results, indent=2) + "\n")
    print(machine_line("end"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
