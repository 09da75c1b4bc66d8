"""The parity checker: build a GL scene in Blender, compile it, render it exactly, render the
reference at the same size, compare on interior pixels, write a report and a side-by-side.

    python -m gl_lighting check SCENE.json [--engine cycles|eevee] [--method smooth|flat|pixel] [--size WxH] --out DIR
    python -m gl_lighting check FILE.blend --out DIR   # GL state read back: DIR/scene.json

DIR/report.json holds the overall and per-object errors in 8-bit units (max, mean, p99, PSNR),
timings per stage, node counts and state keys; DIR/side_by_side.png shows Blender | reference |
difference. Exit status: 0 within tolerance, 1 beyond it, 2 when the check could not run.

This module does not import bpy itself; the Blender layer (gl_lighting.blender) does, lazily.
"""
from __future__ import annotations

import json
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import reporting
from .core import allocator, compare, forked, imageio, limits, meshes, parallel, render as core_render, scene as core_scene
from .core.meshes import mesh_size
from .core.state import GLStateError


def _show(text: str) -> str:
    """An option's value as typed, cut short: a message does not echo 5000 characters back."""
    return text if len(text) <= 60 else f"{text[:57]}... ({len(text)} characters)"

# max error on interior pixels, per-pixel method: Cycles is the exact oracle (float32, samples
# moved onto pixel centres); EEVEE is visual parity (its film stores half floats, 2^-11 relative)
TOLERANCE_255 = {"cycles": 0.5, "eevee": 1.0}
HEAT_FLOOR_255 = 1e-4  # the heatmap is log-scaled from this error (black) to the tolerance (white)


class CheckError(RuntimeError):
    """The check could not run (bad arguments, no bpy, nothing to check)."""


CHECK_SCENE = "GL lighting check"  # the scene a check with reset=True builds into (the window's stays empty)

METHODS = ("smooth", "flat", "pixel")  # GL_SMOOTH (per vertex, Gouraud), GL_FLAT, per pixel (a deviation)
METHOD_ALIASES = {"vertex": "smooth", "gouraud": "smooth"}


def _method(name: str) -> str:
    name = METHOD_ALIASES.get(name, name)
    if name not in METHODS:
        raise CheckError(f"--method {_show(name)}: must be one of {', '.join(METHODS)} (vertex = smooth)")
    return name


def parse_size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise CheckError(f"--size {_show(text)}: must be WIDTHxHEIGHT, e.g. 128x128") from None
    if not (1 <= w <= 16384 and 1 <= h <= 16384):
        raise CheckError(f"--size {_show(text)}: width and height must be in [1, 16384]")
    return w, h


def check_tolerance(value) -> float:
    if value is None:
        return None
    if not (math.isfinite(value) and value > 0):
        raise CheckError(f"--tolerance = {value}: must be a finite number > 0 (the max error in 1/255)")
    return value


def _stats(a, b, mask) -> dict:
    return compare.compare(a, b, mask).to_dict()


def strict(value):
    """The report as strict JSON: a non-finite number (an identical image's PSNR, a NaN from a
    broken render) is null, never NaN or Infinity, which JSON does not have."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: strict(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [strict(v) for v in value]
    if isinstance(value, np.generic):
        return strict(value.item())
    return value


def write_report(out: Path, report: dict) -> None:
    imageio.write_atomic(out / "report.json", (json.dumps(strict(report), indent=2, allow_nan=False) + "\n").encode())


def prepare_out(out) -> Path:
    """--out as a writable directory, before any rendering: refused with the reason otherwise."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise CheckError(f"--out = {str(out)!r}: exists and is not a directory (the check writes several files there)")
    try:
        out.mkdir(parents=True, exist_ok=True)
        imageio.write_atomic(out / ".gl_lighting-write-test", b"")
        (out / ".gl_lighting-write-test").unlink()
    except OSError as e:
        raise CheckError(f"--out = {str(out)!r}: cannot be written: {e.strerror or e}") from None
    return out


def _refuse_empty_meshes(scene_path, s) -> None:
    """An object without triangles draws nothing: there is nothing of it to compare."""
    for i, obj in enumerate(s.objects):
        if mesh_size(f"objects[{i}].mesh", obj.mesh_spec, validated=True)[1] == 0:
            raise CheckError(f"objects[{i}].mesh = {obj.name!r}: has no triangles, so nothing of it is drawn to "
                             f"compare (in {scene_path}); remove it or give it triangles")


def heatmap(err_255: np.ndarray, compared: np.ndarray, covered: np.ndarray, tolerance: float) -> np.ndarray:
    """'Hot' colours on a log scale: black at HEAT_FLOOR_255 or less, white at the tolerance or
    more; covered pixels left out of the comparison (silhouettes) in dark blue."""
    lo, hi = math.log10(HEAT_FLOOR_255), math.log10(tolerance)
    v = np.clip((np.log10(np.maximum(err_255, 1e-30)) - lo) / (hi - lo), 0.0, 1.0)
    rgb = np.stack([np.clip(3 * v, 0, 1), np.clip(3 * v - 1, 0, 1), np.clip(3 * v - 2, 0, 1)], axis=-1)
    rgb[~compared] = 0.0
    rgb[covered & ~compared] = (0.08, 0.08, 0.2)
    return rgb


def side_by_side(blender_rgba, ref_rgba, clear, heat) -> np.ndarray:
    b = np.clip(blender_rgba[..., :3] + np.asarray(clear[:3]) * (1.0 - blender_rgba[..., 3:4]), 0, 1)
    r = np.clip(ref_rgba[..., :3], 0, 1)
    h = b.shape[0]
    gap = np.full((h, 2, 3), 0.5)
    return np.concatenate([b, gap, r, gap, heat], axis=1)


@dataclass
class CheckResult:
    report: dict
    ok: bool

    def summary(self) -> str:
        r, o = self.report, self.report["overall"]
        groups = ", ".join(f"{name} ({g['nodes']} nodes{', from the cache' if g.get('from_cache') else ''})"
                           for name, g in r["compile"]["groups"].items())
        t = r["seconds"]
        blend = ""
        if "blend_file" in r:
            b = r["blend_file"]
            blend = (f"; the .blend itself: max {b['max_error_255']:.4f}/255 over {b['pixels']} interior pixels"
                     + (f" ({len(b['warnings'])} warning(s))" if b["warnings"] else ""))
        method = r["method"] + (" (per-pixel: a deviation from GL)" if r["method"] == "pixel" else "")
        frame = f" frame {r['frame']}" if r.get("frame") is not None else ""
        name = Path(r.get("source", r["scene"])).name
        return (f"{'ok  ' if self.ok else 'FAIL'} {name}{frame} {r['engine']} {method} "
                f"{r['size'][0]}x{r['size'][1]}: max {o['max_error_255']:.4f}/255 (tolerance {r['tolerance_255']}), "
                f"mean {o['mean_error_255']:.5f}, p99 {o['p99_error_255']:.4f}, {o['pixels']} interior pixels; "
                f"{groups}; build {t['build']:.3f} s, compile {t['compile']:.3f} s, render {t['render']:.3f} s, "
                f"reference {t['reference']:.3f} s{blend}")


def check(scene_path, out_dir, engine: str = "cycles", method: str | None = None, size=None,
          tolerance: float | None = None, normal_source: str = "gl", allow_no_lights: bool = False,
          reset: bool = False, build: str = "specialised") -> CheckResult:
    """Check one scene file into out_dir (report.json, side_by_side.png, blender.exr).

    reset=False (the default, for scripts in a user's session): the scene is built in a scene of
    its own, removed afterwards with everything the check added; the open file is left as it was.
    reset=True: the file is replaced by an empty one first (what the command line and the batch
    workers do: their file is their own), and the scene built into a new scene of it (CHECK_SCENE;
    the window's stays empty). build="uber": compile the all-features baseline group
    instead of the specialised one (compiler.compile_scene; the benchmark's comparison)."""
    seconds = {}
    t = time.perf_counter()
    s = core_scene.load(scene_path)
    seconds["load"] = time.perf_counter() - t
    if size is not None:
        s.viewport = tuple(size)
    method = _method(method or s.shade_model)
    if engine not in TOLERANCE_255:
        raise CheckError(f"--engine {engine}: not supported (supported: {', '.join(TOLERANCE_255)})")
    tolerance = TOLERANCE_255[engine] if tolerance is None else check_tolerance(tolerance)
    if s.lighting and not s.gl_state().enabled_lights and not allow_no_lights:
        raise CheckError(f"{scene_path}: lights: no enabled GL light, so no lighting to check (the image is "
                         "emission + scene ambient only); add a light or pass --allow-no-lights")
    if not s.objects:
        raise CheckError(f"{scene_path}: objects: the scene draws nothing")
    _refuse_empty_meshes(scene_path, s)
    # Blender and the reference both hold the image: refused before Blender starts, not after minutes
    core_render.require_budget(s, "viewport" if size is None else "--size",
                               None if size is None else f"{size[0]}x{size[1]}", limits.BLENDER_BYTES_PER_PIXEL,
                               limits.BLENDER_BYTES_PER_OBJECT)
    out = prepare_out(out_dir)
    reference = _start_reference(s, method)
    try:
        t = time.perf_counter()
        try:
            # bpy's objects, made once per process, live as long as it: frozen the first time
            with parallel.without_gc(freeze="bpy" not in sys.modules):
                import bpy
        except ImportError as e:
            raise CheckError(f"the check needs Blender's Python module: pip install bpy ({e})") from None
        from .blender.scene_io import exact_render
        seconds["import_bpy"] = time.perf_counter() - t
        exact_render.require_engine(engine)  # before any work: a Blender without EGL aborts in EEVEE
        if reset:
            bpy.ops.wm.read_homefile(use_empty=True)
            # built in a scene of its own, not the window's: every operator (the render's too) first
            # evaluates the window's view layer, which would be every object's modifiers and drivers
            # evaluated once more before the render's own evaluation (1000 objects: 0.8 s of 1.7 s)
            return _check_in(bpy.data.scenes.new(CHECK_SCENE), scene_path, s, out, engine, method, size, tolerance,
                             normal_source, build, seconds, reference)
        from .blender.scene_io import scratch

        with scratch.scratch_scene() as target:
            return _check_in(target, scene_path, s, out, engine, method, size, tolerance, normal_source, build,
                             seconds, reference)
    except Exception:
        reference.abandon()  # Blender's error is the one raised; no reference left running into the next task
        raise


def _reference(s, method):
    """(per_draw, reference method, the reference Image, its seconds). Per-draw state: each object
    by its own shade model (flat edge ties left out for flat ones only)."""
    t = time.perf_counter()
    per_draw = method != "pixel" and any(s.draw_state(o) != s.base_state() for o in s.objects)
    ref_method = None if per_draw else method
    ref = core_render.render(s, ref_method).resolve()  # its masks too, here: beside Blender, not after it
    return per_draw, ref_method, ref, time.perf_counter() - t


def _reference_in_child(s, method):
    """_reference in the forked child, a process with no Blender in it: freed memory kept there
    (core/allocator.py), the parent's allocator, Blender's, left as it is."""
    allocator.keep_freed_memory()
    return _reference(s, method)


class _Reference:
    """_reference(s, method), started on a core of its own when there is one (fork() or start()),
    else run where its result is asked for."""

    def __init__(self, s, method):
        self.args, self.job = (s, method), None

    def fork(self):
        """In a child process (forked.Forked): only before bpy is imported and while no other
        thread runs (forked.can_fork)."""
        if self.job is None and parallel.cores() >= 2 and forked.can_fork():
            self.job = forked.Forked(_reference_in_child, *self.args)

    def start(self):
        """On a thread of its own."""
        if self.job is None and parallel.cores() >= 2:
            self.job = parallel.Background(_reference, *self.args)

    def wait(self):
        if self.job is not None:
            self.job.wait()

    def abandon(self):
        """The check failed before the reference was needed: a child process is ended, a thread
        (which cannot be) waited for, so that no reference runs on into a batch's next task."""
        if isinstance(self.job, forked.Forked):
            self.job.cancel()
        else:
            self.wait()

    def result(self):
        return self.job.result() if self.job is not None else _reference(*self.args)


# on a thread, the reference is worth it only where it is array work (numpy lets go of the GIL in
# its loops), where each object's mesh is big; for many small objects it is mostly Python, which a
# thread beside Blender's would only run in turns with it, paying a GIL hand-over each time
# (measured on a loaded machine: a check of 400 spheres of 82 vertices slower with the thread, of
# a 1M-vertex plane faster; docs/benchmarks.md). A child process has no such hand-overs.
THREAD_VERTICES_PER_OBJECT = 10_000


def _start_reference(s, method) -> _Reference:
    """The reference, started before Blender on a core of its own when there is one: in a forked
    child where this process may fork (the command line's check: bpy not yet imported), else on
    a thread where it is array work (THREAD_VERTICES_PER_OBJECT). It only reads the scene, and
    its result or its error arrives where the check used to compute it, after Blender's render."""
    # the shapes both sides build, built once here: a forked child shares them with this process
    meshes.warm((f"objects[{o.name}].mesh", o.mesh_spec) for o in s.objects)
    ref = _Reference(s, method)
    ref.fork()
    if ref.job is None:
        vertices = sum(mesh_size(f"objects[{i}].mesh", o.mesh_spec, validated=True)[0]
                       for i, o in enumerate(s.objects))
        if vertices >= THREAD_VERTICES_PER_OBJECT * len(s.objects):
            ref.start()
    return ref


def _check_in(target, scene_path, s, out, engine, method, size, tolerance, normal_source, build, seconds,
              reference):
    """check()'s Blender part, building into the Blender scene `target`."""
    from .blender.nodegen import builder, compiler
    from .blender.scene_io import exact_render, importer

    # the sampler's offset is measured (once per process) before the scene is built: each render
    # operator first evaluates the open view layer, which would otherwise hold every object
    exact_render.sample_offset(engine)
    built = importer.build_scene(s, target, method=method, normal_source=normal_source, compile=False)
    seconds["build"] = built.seconds["build"]
    with builder.without_layout():  # the check's file is not opened: no node locations, labels, frames
        # objects of one draw state share one modifier tree where it reads nothing of its object
        comp = compiler.compile_scene(built.scene, method=method, normal_source=normal_source, build=build,
                                      share_trees=True)
    seconds["compile"] = comp.seconds
    rendered = exact_render.render(built.scene, str(out / "blender.exr"), engine=engine, keep=True, viewport=False)
    seconds["render"], seconds["read"] = rendered.seconds, rendered.read_seconds

    t = time.perf_counter()
    per_draw, ref_method, ref, seconds["reference"] = reference.result()
    seconds["reference_wait"] = time.perf_counter() - t  # what the reference added after Blender's render

    t = time.perf_counter()
    covered = ref.coverage & rendered.coverage
    mask = core_render.comparable(ref, rendered.coverage, ref_method)
    overall, per_object, err = compare.compare_all(rendered.rgba, ref.rgba, mask, ref.object_id, len(s.objects))
    left_out = core_render.excluded(ref, rendered.coverage, ref_method)  # by rule: flat edges, face seams
    report = {
        "scene": reporting.relative(scene_path, out), "engine": engine, "method": method, "size": list(s.viewport),
        "normal_source": normal_source, "build": build, "tolerance_255": tolerance,
        "overall": overall.to_dict(),
        "coverage": {"blender": int(rendered.coverage.sum()), "reference": int(ref.coverage.sum()),
                     "differ": int((rendered.coverage != ref.coverage).sum()), "interior": int(mask.sum()),
                     "edge_ties_excluded": int(left_out["flat_edge"].sum()),
                     "seam_ties_excluded": int(left_out["face_seam"].sum())},
        "objects": {},
        "compile": comp.to_dict(),
        "camera": {k: (list(v) if isinstance(v, tuple) else v) for k, v in vars(built.camera_params).items()},
        "view_is_rigid": built.placement.view_is_rigid,
    }
    of_material = {}  # name -> (state key, group): read once per material, not once per object
    for i, obj in enumerate(s.objects):
        mat = built.materials[obj.material]
        if mat.name not in of_material:
            of_material[mat.name] = (comp.keys[mat.name].to_json(),
                                     mat.node_tree.nodes[compiler.MATERIAL_NODE].node_tree.name)
        key, group = of_material[mat.name]
        report["objects"][obj.name] = dict(per_object[i].to_dict(), material=mat.name, state_key=key, group=group)
        if per_draw:
            d = s.draw_state(obj)
            report["objects"][obj.name]["draw_state"] = {
                "shade_model": d.shade_model, "lighting": d.lighting, "normal_mode": d.normal_mode,
                "two_side": d.light_model.two_side, "local_viewer": d.light_model.local_viewer,
                "color_control": d.light_model.color_control, "front_face": d.front_face,
                "color_material": [d.color_material.face, d.color_material.mode] if d.color_material.enabled else None,
                "lights": [sl.light.index for sl in d.lights if sl.light.enabled]}
    seconds["compare"] = time.perf_counter() - t
    t = time.perf_counter()
    imageio.write_png(out / "side_by_side.png",
                      side_by_side(rendered.rgba, ref.rgba, s.clear_color, heatmap(err, mask, covered | ref.coverage,
                                                                                  tolerance)))
    seconds["write"] = time.perf_counter() - t
    report["seconds"] = seconds
    report["heatmap"] = (f"right panel: max |Blender - reference| over RGB, log scale from {HEAT_FLOOR_255}/255 "
                         f"(black) to the tolerance {tolerance}/255 (white); dark blue = not compared")
    ok = report["overall"]["max_error_255"] <= tolerance and report["overall"]["pixels"] > 0
    report["ok"] = ok
    report["files"] = {"blender": "blender.exr", "side_by_side": "side_by_side.png"}
    reporting.stamp(report, out, {"scene": scene_path})
    write_report(out, report)
    if report["overall"]["pixels"] == 0:  # not a failed comparison: no comparison at all
        where = ("--size", f"{s.viewport[0]}x{s.viewport[1]}") if size is not None else ("viewport", list(s.viewport))
        raise CheckError(f"{where[0]} = {where[1]!r}: no interior pixel to compare (Blender covers "
                         f"{report['coverage']['blender']} pixels, the reference {report['coverage']['reference']}; "
                         "a pixel is compared where its 3x3 neighbourhood is covered in both): bring the objects "
                         f"into view or enlarge the image (report: {out / 'report.json'})")
    return CheckResult(report, ok)


def check_blend(blend_path, out_dir, engine: str = "cycles", method: str | None = None, size=None,
                tolerance: float | None = None, allow_no_lights: bool = False, frame: int | None = None,
                replace_file: bool = False) -> CheckResult:
    """Check a .blend authored in the panels: read its GL state back (exporter) into
    DIR/scene.json and check that like a scene file (a fresh import, compile, render, compare);
    then render the .blend itself, as saved, and compare it with the same reference
    (report["blend_file"]). Both must be within tolerance.

    frame: the scene is set to that frame first (scene.frame_set), so keys on the GL fields and
    on the objects' transforms are evaluated there: scene.json is the scene exported at that
    frame, and the .blend is rendered at that frame through its drivers. None: the frame it was
    saved at.

    Blender holds one open file, and this opens `blend_path` in its place: refused unless
    replace_file=True (the command line and the batch workers pass it; their file is their own),
    so a script in a user's session never loses the user's file by calling it."""
    blend_path = Path(blend_path)
    if not replace_file:
        raise CheckError(f"check_blend({str(blend_path)!r}): opens the .blend in place of the open file, which "
                         "would be lost; pass replace_file=True to allow it (or run `check` from the command line)")
    if engine not in TOLERANCE_255:
        raise CheckError(f"--engine {engine}: not supported (supported: {', '.join(TOLERANCE_255)})")
    if not blend_path.exists():
        raise FileNotFoundError(2, "no such file", str(blend_path))
    if not blend_path.is_file():  # a directory or a FIFO (which Blender would wait on)
        raise CheckError(f"{blend_path} = {'a directory' if blend_path.is_dir() else 'not a regular file'!r}: "
                         "must be a .blend file")
    try:
        import bpy
    except ImportError as e:
        raise CheckError(f"the check needs Blender's Python module: pip install bpy ({e})") from None
    from .blender import stored_state
    from .blender.nodegen import compiler
    from .blender.scene_io import exact_render, exporter

    exact_render.require_engine(engine)
    tolerance = check_tolerance(tolerance)
    out = prepare_out(out_dir)
    t = time.perf_counter()
    with exact_render._quiet():  # Blender logs "Read blend: ..." on stdout
        # scripts off whatever the user's Auto Run says: a GL .blend needs none (its drivers are simple
        # expressions), and a file's text blocks and scripted drivers must not run because it was checked
        try:
            bpy.ops.wm.open_mainfile(filepath=str(blend_path), load_ui=False, use_scripts=False)
        except RuntimeError as e:  # not a .blend, truncated, from a newer Blender
            raise CheckError(f"{blend_path} = 'the file': Blender cannot open it: {one_line(e)}") from None
    scene = bpy.context.scene
    if frame is not None:
        scene.frame_set(frame)  # animation then drivers evaluated, animated values written back to the data
    if size is not None:
        scene.render.resolution_x, scene.render.resolution_y = size
        scene.render.resolution_percentage = 100
    method = _method(method or stored_state.scene_method(scene))  # by default the method the file compiles
    # flat faces written through GL's provoking vertex (quads: GL_QUADS', n-gons: GL_POLYGON's)
    exported = exporter.export_scene(scene, method=method)
    scene_json = out / "scene.json"
    core_scene.save(exported.scene, scene_json)
    export_seconds = time.perf_counter() - t
    s = core_scene.load(scene_json)  # what was written is a valid scene file
    if not s.objects:
        raise CheckError(f"{blend_path}: objects: no object with a GL material (Apply GL lighting first)"
                         + (f"; {'; '.join(exported.warnings)}" if exported.warnings else ""))
    _refuse_empty_meshes(blend_path, s)
    core_render.require_budget(s, "--size" if size else "render resolution",
                               f"{s.viewport[0]}x{s.viewport[1]}", limits.BLENDER_BYTES_PER_PIXEL,
                               limits.BLENDER_BYTES_PER_OBJECT)

    # the .blend as saved: its own trees (brought up to date if its structure changed), rendered
    comp = compiler.compile_scene(scene, method=method)
    rendered = exact_render.render(scene, str(out / "blend_file.exr"), engine=engine, keep=True)
    _, ref_method, ref, _ = _reference(s, method)  # per-draw state as _check_in compares the scene file
    mask = core_render.comparable(ref, rendered.coverage, ref_method)
    tol = TOLERANCE_255[engine] if tolerance is None else tolerance
    blend_stats = _stats(rendered.rgba, ref.rgba, mask)
    blend_report = dict(blend_stats, path=str(blend_path), scene=scene.name, frame=scene.frame_current,
                        warnings=exported.warnings,
                        rewired_on_load=comp.rewired, render_seconds=rendered.seconds, export_seconds=export_seconds,
                        coverage={"blender": int(rendered.coverage.sum()), "reference": int(ref.coverage.sum()),
                                  "differ": int((rendered.coverage != ref.coverage).sum())},
                        ok=blend_stats["max_error_255"] <= tol and blend_stats["pixels"] > 0)

    result = check(scene_json, out, engine=engine, method=method, tolerance=tolerance,
                   allow_no_lights=allow_no_lights, reset=True)
    result.report["source"] = reporting.relative(blend_path, out)
    blend_report["path"] = reporting.relative(blend_path, out)
    result.report["inputs"]["blend"] = {"path": blend_report["path"], "sha256": reporting.sha256_file(blend_path)}
    result.report["files"]["blend_file"] = "blend_file.exr"
    result.report["blend_file"] = blend_report
    if frame is not None:
        result.report["frame"] = frame
    result.ok = result.ok and blend_report["ok"]
    result.report["ok"] = result.ok
    write_report(out, result.report)
    return result


def main(args) -> int:
    """The `check` command (args from cli.py): batch.runner runs its tasks."""
    from .batch import runner

    return runner.main(args)


def one_line(e) -> str:
    """Blender's messages span lines ("Error: ...\n"); a refusal is one line."""
    return "; ".join(line.strip() for line in str(e).splitlines() if line.strip())


def report_dir_name(path) -> str:
    """A scene's folder under --out: its file name's stem, kept a single plain name inside --out
    ('..json' has the stem '.', '...json' the stem '..', which would write into --out's parent)."""
    stem = Path(path).stem
    if stem.strip(".") == "":
        stem = "_" + Path(path).name.replace(".", "_")
    return stem


def check_task(task) -> tuple[int, str, dict | None]:
    """One batch task (batch.tasks.Task) in this process's Blender, its file replaced by an empty
    one: (exit code, the line to show, the report or None)."""
    path, out = task.input, Path(task.out)
    try:
        if Path(path).suffix.lower() == ".blend":
            if task.normal_source != "gl":
                raise CheckError("--normal-source: a .blend is checked with the normals its trees use (gl)")
            result = check_blend(path, out, engine=task.engine, method=task.method, size=task.size,
                                 tolerance=task.tolerance, allow_no_lights=task.allow_no_lights,
                                 frame=getattr(task, "frame", None), replace_file=True)
        else:
            result = check(path, out, engine=task.engine, method=task.method, size=task.size,
                           tolerance=task.tolerance, normal_source=task.normal_source,
                           allow_no_lights=task.allow_no_lights, reset=True)
    except (CheckError, GLStateError) as e:
        return 2, f"error: {one_line(e)}", None
    except FileNotFoundError as e:
        return 2, f"error: {e.filename}: no such file", None
    except OSError as e:  # --out filling up, or a file-size limit, mid-check
        return 2, f"error: --out = {str(out)!r}: cannot be written: {e.strerror or e}", None
    except RuntimeError as e:  # exact_render.RenderError and Blender's own failures
        if isinstance(e, RecursionError):
            raise
        return 2, f"error: {one_line(e)}", None
    return (0 if result.ok else 1), result.summary(), result.report
