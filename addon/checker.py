"""The parity checker: build a GL scene in Blender, compile it, render it exactly, render the
reference at the same size, compare on interior pixels, write a report and a side-by-side.

    python -m gl_lighting check SCENE.json [--engine cycles] [--method pixel] [--size WxH] --out DIR

DIR/report.json holds the overall and per-object errors in 8-bit units (max, mean, p99, PSNR),
timings per stage, node counts and state keys; DIR/side_by_side.png shows Blender | reference |
difference. Exit status: 0 within tolerance, 1 beyond it, 2 when the check could not run.

This module does not import bpy itself; the Blender layer (gl_lighting.blender) does, lazily.
"""
from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .core import compare, imageio, render as core_render, scene as core_scene
from .core.state import GLStateError

TOLERANCE_255 = {"cycles": 0.5}  # max error on interior pixels, per-pixel method
HEAT_FLOOR_255 = 1e-4  # the heatmap is log-scaled from this error (black) to the tolerance (white)


class CheckError(RuntimeError):
    """The check could not run (bad arguments, no bpy, nothing to check)."""


def parse_size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise CheckError(f"--size {text}: must be WIDTHxHEIGHT, e.g. 128x128") from None
    if not (1 <= w <= 16384 and 1 <= h <= 16384):
        raise CheckError(f"--size {text}: width and height must be in [1, 16384]")
    return w, h


def _stats(a, b, mask) -> dict:
    d = compare.compare(a, b, mask).to_dict()
    if math.isinf(d["psnr"]):
        d["psnr"] = "inf"
    return d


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
        groups = ", ".join(f"{name} ({g['nodes']} nodes)" for name, g in r["compile"]["groups"].items())
        t = r["seconds"]
        return (f"{'ok  ' if self.ok else 'FAIL'} {Path(r['scene']).name} {r['engine']} {r['method']} "
                f"{r['size'][0]}x{r['size'][1]}: max {o['max_error_255']:.4f}/255 (tolerance {r['tolerance_255']}), "
                f"mean {o['mean_error_255']:.5f}, p99 {o['p99_error_255']:.4f}, {o['pixels']} interior pixels; "
                f"{groups}; build {t['build']:.3f} s, compile {t['compile']:.3f} s, render {t['render']:.3f} s, "
                f"reference {t['reference']:.3f} s")


def check(scene_path, out_dir, engine: str = "cycles", method: str | None = None, size=None,
          tolerance: float | None = None, normal_source: str = "gl", allow_no_lights: bool = False,
          reset: bool = True) -> CheckResult:
    seconds = {}
    t = time.perf_counter()
    s = core_scene.load(scene_path)
    seconds["load"] = time.perf_counter() - t
    if size is not None:
        s.viewport = tuple(size)
    method = method or s.shade_model
    if method != "pixel":
        raise CheckError(f"--method {method}: the Blender layer compiles only the per-pixel method so far; "
                         "per-pixel lighting is a labelled deviation from GL's per-vertex look, so ask for it "
                         "with --method pixel")
    if engine not in TOLERANCE_255:
        raise CheckError(f"--engine {engine}: not supported yet (supported: {', '.join(TOLERANCE_255)})")
    tolerance = TOLERANCE_255[engine] if tolerance is None else tolerance
    if s.lighting and not s.gl_state().enabled_lights and not allow_no_lights:
        raise CheckError(f"{scene_path}: lights: no enabled GL light, so no lighting to check (the image is "
                         "emission + scene ambient only); add a light or pass --allow-no-lights")
    if not s.objects:
        raise CheckError(f"{scene_path}: objects: the scene draws nothing")

    t = time.perf_counter()
    try:
        import bpy
    except ImportError as e:
        raise CheckError(f"the check needs Blender's Python module: pip install bpy ({e})") from None
    from .blender import compiler, render_exact, scene_import
    seconds["import_bpy"] = time.perf_counter() - t
    if reset:
        bpy.ops.wm.read_homefile(use_empty=True)

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    built = scene_import.build_scene(s, method=method, normal_source=normal_source, compile=False)
    seconds["build"] = built.seconds["build"]
    comp = compiler.compile_scene(built.scene, method=method, normal_source=normal_source)
    seconds["compile"] = comp.seconds
    rendered = render_exact.render(built.scene, str(out / "blender.exr"), engine=engine, keep=True)
    seconds["render"], seconds["read"] = rendered.seconds, rendered.read_seconds

    t = time.perf_counter()
    ref = core_render.render(s, method)
    seconds["reference"] = time.perf_counter() - t

    t = time.perf_counter()
    covered = ref.coverage & rendered.coverage
    mask = compare.interior_mask(covered)
    report = {
        "scene": str(scene_path), "engine": engine, "method": method, "size": list(s.viewport),
        "normal_source": normal_source, "tolerance_255": tolerance,
        "overall": _stats(rendered.rgba, ref.rgba, mask),
        "coverage": {"blender": int(rendered.coverage.sum()), "reference": int(ref.coverage.sum()),
                     "differ": int((rendered.coverage != ref.coverage).sum()), "interior": int(mask.sum())},
        "objects": {},
        "compile": comp.to_dict(),
        "camera": {k: (list(v) if isinstance(v, tuple) else v) for k, v in vars(built.camera_params).items()},
        "view_is_rigid": built.placement.view_is_rigid,
    }
    for i, obj in enumerate(s.objects):
        m = mask & (ref.object_id == i)
        mat = built.materials[obj.material]
        report["objects"][obj.name] = dict(_stats(rendered.rgba, ref.rgba, m), material=mat.name,
                                           state_key=comp.keys[mat.name].to_json(),
                                           group=mat.node_tree.nodes[compiler.MATERIAL_NODE].node_tree.name)
    seconds["compare"] = time.perf_counter() - t
    err = np.abs(rendered.rgba[..., :3].astype(np.float64) - ref.rgba[..., :3]).max(axis=-1) * 255.0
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
    (out / "report.json").write_text(json.dumps(report, indent=2) + "\n")
    return CheckResult(report, ok)


def main(args) -> int:
    """The `check` command (args from cli.py)."""
    import sys

    try:
        size = parse_size(args.size) if args.size else None
        result = check(args.scene, args.out, engine=args.engine, method=args.method, size=size,
                       tolerance=args.tolerance, normal_source=args.normal_source,
                       allow_no_lights=args.allow_no_lights)
    except (CheckError, GLStateError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except FileNotFoundError as e:
        print(f"error: {e.filename}: no such file", file=sys.stderr)
        return 2
    except RuntimeError as e:  # render_exact.RenderError and Blender's own failures
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(result.summary())
    return 0 if result.ok else 1
