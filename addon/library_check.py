"""Checking a whole material library: every material on a standard sphere under a standard rig,
rendered by Blender and by the reference, by each chosen method and engine, in one process.

    python -m gl_lighting check --materials LIBRARY --out DIR [--rig FILE[:RIG]] [--sphere FILE[:NAME]]
                                [--method smooth,flat,pixel] [--engine cycles,eevee] [--tolerance T]

LIBRARY is a presets file of kind "materials", a folder of them (and of .mtl files), a Wavefront
.mtl file, or a .blend whose GL materials are read back (scripts off). The rig is a presets file
of kind "lights" (presets/lights/standard.json: teapots.c's light), the sphere one of kind
"spheres" (presets/spheres/standard.json). DIR/summary.json holds a result per material, method
and engine (max and mean error in 1/255 over interior pixels, their count, pass or fail);
DIR/contact_sheet.png shows each material's reference beside Blender's render, labelled with its
name and max error. Exit status as `check`: 0 all within tolerance, 1 some beyond, 2 could not run
(nothing is written when the library, the rig or the sphere is refused).

Layout: when the rig's lighting does not depend on where a sphere is (directional lights, an
infinite viewer), all spheres share one scene on a grid under an orthographic camera and are
rendered at once ("grid"); otherwise one sphere is rendered per material, its material's values
swapped in place ("swap"). docs/benchmarks.md measures both.

This module does not import bpy itself; the Blender layer does, lazily.
"""
from __future__ import annotations

import json
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import checker
from .checker import CheckError
from .core import compare, imageio, mtl, presets, render as core_render, scene as core_scene
from .core.state import GLStateError

PRESETS = Path(__file__).resolve().parent.parent / "presets"
DEFAULT_RIG = PRESETS / "lights" / "standard.json"
DEFAULT_SPHERE = PRESETS / "spheres" / "standard.json"
MARGIN = 1.1  # the camera frames [-1.1 r, 1.1 r]: the silhouette stays clear of the tile's edge
LAYOUTS = ("auto", "grid", "swap")

# the contact sheet: cells of reference | Blender, SHEET_COLUMNS a row, a label band under each
SHEET_COLUMNS = 6
PAD, GAP, LABEL_H, HEADER_H = 4, 2, 24, 16
BACKGROUND, HEADER_TEXT, PASS_TEXT, FAIL_TEXT = (40, 40, 40), (230, 230, 230), (120, 220, 120), (255, 90, 90)


@dataclass
class Library:
    path: str
    materials: dict = field(default_factory=dict)  # name -> state.MaterialPair
    origin: dict = field(default_factory=dict)  # name -> the file it came from
    files: list = field(default_factory=list)  # {"path", "title", "source", "materials", "unsupported"}


def _add(lib: Library, file: str, materials: dict) -> None:
    for name, pair in materials.items():
        if name in lib.materials:
            raise GLStateError(f"{file}: materials.{name}", name, f"is also in {lib.origin[name]}: a material "
                               "name must be unique across the library (the summary and the sheet go by name)")
        lib.materials[name] = pair
        lib.origin[name] = file


def _load_json(lib: Library, path: Path) -> None:
    try:
        f = presets.load(path)
    except GLStateError as e:
        if e.path == str(path):  # the file itself (not JSON, unreadable) is already named
            raise
        raise GLStateError(f"{path}: {e.path}", e.value, e.rule) from None
    if f.kind != "materials":
        raise GLStateError(f"{path}: kind", f.kind, "a material library holds presets files of kind 'materials'")
    lib.files.append({"path": str(path), "title": f.title, "source": f.source, "materials": len(f.materials),
                      "unsupported": []})
    _add(lib, str(path), f.materials)


def _load_mtl(lib: Library, path: Path) -> None:
    m = mtl.load(path)
    lib.files.append({"path": str(path), "title": path.stem, "source": "Wavefront .mtl",
                      "materials": len(m.materials), "unsupported": [str(u) for u in m.unsupported]})
    _add(lib, str(path), m.materials)


def _load_blend(lib: Library, path: Path) -> None:
    """The GL materials of a .blend, read back as the exporter reads them (scripts off); the file
    is closed again (an empty one is opened) before the check builds its scene."""
    try:
        import bpy
    except ImportError as e:
        raise CheckError(f"reading a .blend library needs Blender's Python module: pip install bpy ({e})") from None
    from .blender import stored_state
    from .blender.scene_io import exact_render

    with exact_render._quiet():
        try:
            bpy.ops.wm.open_mainfile(filepath=str(path), load_ui=False, use_scripts=False)
        except RuntimeError as e:
            raise CheckError(f"{path} = 'the file': Blender cannot open it: {checker.one_line(e)}") from None
    try:
        found = {}
        for mat in sorted(bpy.data.materials, key=lambda m: m.name):
            if mat.library is None and stored_state.is_gl_material(mat):
                errors = stored_state.stored_errors(mat)
                if errors:
                    raise GLStateError(f"{path}: materials[{mat.name!r}].{errors[0].path}", errors[0].value,
                                       errors[0].rule)
                found[mat.name] = stored_state.read_material(mat)
    finally:
        bpy.ops.wm.read_homefile(use_empty=True)
    lib.files.append({"path": str(path), "title": path.stem, "source": "GL materials of a .blend",
                      "materials": len(found), "unsupported": []})
    _add(lib, str(path), found)


def load_library(path) -> Library:
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(2, "no such file", str(path))
    lib = Library(str(path))
    if path.is_dir():
        entries = sorted(p for p in path.iterdir() if p.suffix.lower() in (".json", ".mtl") and p.is_file())
        if not entries:
            raise CheckError(f"--materials = {str(path)!r}: the folder holds no presets file (.json) or .mtl file")
        for p in entries:
            (_load_mtl if p.suffix.lower() == ".mtl" else _load_json)(lib, p)
    elif path.suffix.lower() == ".mtl":
        _load_mtl(lib, path)
    elif path.suffix.lower() == ".blend":
        _load_blend(lib, path)
    elif path.suffix.lower() == ".json":
        _load_json(lib, path)
    else:
        raise CheckError(f"--materials = {str(path)!r}: must be a presets file (.json), a folder of them, "
                         "a .mtl file or a .blend")
    if not lib.materials:
        raise CheckError(f"--materials = {str(path)!r}: holds no material to check")
    return lib


def _pick(option: str, text, default: Path, kind: str, attr: str):
    """FILE or FILE:NAME (a ':' inside an existing file's name is part of the name)."""
    text = str(default) if text is None else str(text)
    path, name = Path(text), None
    if not path.is_file() and ":" in text:
        head, _, name = text.rpartition(":")
        path = Path(head)
    if not path.is_file():
        raise CheckError(f"{option} = {text!r}: no such presets file")
    try:
        f = presets.load(path)
    except GLStateError as e:
        raise GLStateError(f"{option} {path}: {e.path}", e.value, e.rule) from None
    if f.kind != kind:
        raise CheckError(f"{option} = {text!r}: kind {f.kind!r}: must be a presets file of kind {kind!r}")
    items = getattr(f, attr)
    name = name or next(iter(items))
    if name not in items:
        raise CheckError(f"{option} = {text!r}: no {attr[:-1]} {name!r} (the file has: {', '.join(items)})")
    return path, f, items[name]


def _list(option: str, text, allowed, aliases=None) -> list[str]:
    items = [aliases.get(t, t) if aliases else t for t in (t.strip() for t in str(text).split(",")) if t]
    bad = [t for t in items if t not in allowed]
    if bad or not items:
        raise CheckError(f"{option} {checker._show(str(text))}: must be one or more of {', '.join(allowed)}, "
                         "separated by commas")
    return list(dict.fromkeys(items))


# --- the scene --------------------------------------------------------------------------------

def position_independent(rig: presets.LightRig) -> bool:
    """Whether every sphere on a grid is lit as one at the origin: directional lights only (no
    attenuation, no cone position) and an infinite viewer (GL 2.1 §2.14.1: VP and the half
    vector then do not depend on the vertex's position)."""
    model = rig.light_model or {}
    return all(sl.light.position[3] == 0.0 for sl in rig.lights) and not model.get("local_viewer", False)


def grid_shape(n: int) -> tuple[int, int]:
    cols = math.ceil(math.sqrt(n))
    return cols, math.ceil(n / cols)


def scene_dict(rig_raw: dict, sphere: presets.Sphere, materials: dict, cols: int = 1, rows: int = 1) -> dict:
    """A scene file: the spheres on a cols x rows grid centred on the eye's axis, one tile each,
    in row-major order, under glOrtho framing each tile at MARGIN times the radius (one sphere:
    at the origin, as the rig's lights expect the object)."""
    w, h = sphere.tile
    mx = MARGIN * sphere.radius * max(1.0, w / h)
    my = MARGIN * sphere.radius * max(1.0, h / w)
    depth = 2.0 * sphere.radius + 1.0
    model = {"ambient": [0.2, 0.2, 0.2, 1.0]}
    model.update(rig_raw.get("light_model") or {})
    objects = []
    for k, name in enumerate(materials):
        row, col = divmod(k, cols)
        objects.append({"name": f"sphere {k}", "material": name, "mesh": sphere.mesh_spec(),
                        "transform": [{"translate": [(2 * col + 1 - cols) * mx, (rows - 2 * row - 1) * my, 0.0]}]})
    return {"format": "gl-lighting-scene", "version": 2, "viewport": [cols * w, rows * h],
            "projection": {"ortho": [-mx * cols, mx * cols, -my * rows, my * rows, -depth, depth]},
            "light_model": model, "normal_mode": "normalize", "lights": rig_raw["lights"],
            "materials": {name: presets.material_preset_dict(pair) for name, pair in materials.items()},
            "objects": objects}


def tile(image: np.ndarray, k: int, cols: int, size) -> np.ndarray:
    w, h = size
    row, col = divmod(k, cols)
    return image[row * h:(row + 1) * h, col * w:(col + 1) * w]


# --- running ----------------------------------------------------------------------------------

@dataclass
class Rendered:
    """One method and engine: a reference and a Blender image per material (tiles)."""
    method: str
    engine: str
    reference: dict = field(default_factory=dict)  # name -> (h, w, 4)
    blender: dict = field(default_factory=dict)
    stats: dict = field(default_factory=dict)  # name -> compare.Stats


def _build(s, method: str):
    import bpy

    from .blender.nodegen import compiler
    from .blender.scene_io import importer

    bpy.ops.wm.read_homefile(use_empty=True)
    built = importer.build_scene(s, method=method, compile=False)
    compiler.compile_scene(built.scene, method=method)
    return built


def _grid(s, names, sphere, cols, method, engines, out: Path, seconds: dict) -> list[Rendered]:
    from .blender.scene_io import exact_render

    t = time.perf_counter()
    built = _build(s, method)
    seconds["build_compile"] += time.perf_counter() - t
    t = time.perf_counter()
    ref = core_render.render(s, method)
    seconds["reference"] += time.perf_counter() - t
    results = []
    for engine in engines:
        rendered = exact_render.render(built.scene, str(out / f"blender-{method}-{engine}.exr"), engine=engine,
                                       keep=True)
        seconds["render"] += rendered.seconds + rendered.read_seconds
        t = time.perf_counter()
        mask = core_render.comparable(ref, rendered.coverage, method)
        r = Rendered(method, engine)
        for k, name in enumerate(names):  # a sphere stays inside its tile (MARGIN): compared there
            r.reference[name] = tile(ref.rgba, k, cols, sphere.tile)
            r.blender[name] = tile(rendered.rgba, k, cols, sphere.tile)
            r.stats[name] = compare.compare(r.blender[name], r.reference[name],
                                            tile(mask & (ref.object_id == k), k, cols, sphere.tile))
        seconds["compare"] += time.perf_counter() - t
        results.append(r)
    return results


def _swap(rig_raw, sphere, lib, method, engines, seconds: dict) -> list[Rendered]:
    """One sphere; each material's values written on its one material in turn (a structural
    change, e.g. shininess 0, is recompiled by compile_scene; values go through drivers)."""
    from .blender import stored_state
    from .blender.nodegen import compiler
    from .blender.scene_io import exact_render

    names = list(lib.materials)
    first = {names[0]: lib.materials[names[0]]}
    t = time.perf_counter()
    built = _build(core_scene.scene_from_dict(scene_dict(rig_raw, sphere, first)), method)
    mat = built.materials[names[0]]
    seconds["build_compile"] += time.perf_counter() - t
    results = {e: Rendered(method, e) for e in engines}
    for name in names:
        s = core_scene.scene_from_dict(scene_dict(rig_raw, sphere, {name: lib.materials[name]}))
        t = time.perf_counter()
        stored_state.write_material(mat, lib.materials[name])
        compiler.compile_scene(built.scene, method=method)
        seconds["build_compile"] += time.perf_counter() - t
        t = time.perf_counter()
        ref = core_render.render(s, method)
        seconds["reference"] += time.perf_counter() - t
        for engine in engines:
            rendered = exact_render.render(built.scene, engine=engine)
            seconds["render"] += rendered.seconds + rendered.read_seconds
            t = time.perf_counter()
            mask = core_render.comparable(ref, rendered.coverage, method)
            r = results[engine]
            r.stats[name] = compare.compare(rendered.rgba, ref.rgba, mask)
            r.reference[name], r.blender[name] = ref.rgba, rendered.rgba
            seconds["compare"] += time.perf_counter() - t
    return list(results.values())


def check_library(library, out_dir, methods=("smooth",), engines=("cycles",), rig=None, sphere=None,
                  tolerance: float | None = None, layout: str = "auto") -> tuple[dict, bool]:
    """Returns (summary, ok); writes DIR/summary.json and DIR/contact_sheet.png. Everything the
    arguments name is read and validated before anything is written or rendered."""
    t_start = time.perf_counter()
    methods = _list("--method", ",".join(methods) if not isinstance(methods, str) else methods,
                    checker.METHODS, checker.METHOD_ALIASES)
    engines = _list("--engine", ",".join(engines) if not isinstance(engines, str) else engines,
                    tuple(checker.TOLERANCE_255))
    tolerance = checker.check_tolerance(tolerance)
    if layout not in LAYOUTS:
        raise CheckError(f"layout = {layout!r}: must be one of {', '.join(LAYOUTS)}")
    rig_path, rig_file, rig_entry = _pick("--rig", rig, DEFAULT_RIG, "lights", "rigs")
    if isinstance(sphere, presets.Sphere):  # given by a caller (the asset build's preview size)
        sphere_path, sph = f"(given: {sphere.name})", sphere
    else:
        sphere_path, _, sph = _pick("--sphere", sphere, DEFAULT_SPHERE, "spheres", "spheres")
    rig_raw = rig_file.raw["rigs"][rig_entry.name]
    t = time.perf_counter()
    is_blend = Path(library).suffix.lower() == ".blend"
    lib = None if is_blend else load_library(library)  # refused, if it is, whether or not bpy is here
    load_seconds = time.perf_counter() - t
    t = time.perf_counter()
    try:
        import bpy  # noqa: F401
    except ImportError as e:
        raise CheckError(f"the check needs Blender's Python module: pip install bpy ({e})") from None
    from .blender.scene_io import exact_render

    import_seconds = time.perf_counter() - t
    for engine in engines:
        exact_render.require_engine(engine)
    if is_blend:  # read with Blender
        t = time.perf_counter()
        lib = load_library(library)
        load_seconds = time.perf_counter() - t
    names = list(lib.materials)
    if layout == "auto":
        layout = "grid" if position_independent(rig_entry) else "swap"
    elif layout == "grid" and not position_independent(rig_entry):
        raise CheckError(f"--rig {rig_path}:{rig_entry.name}: has positional lights or a local viewer, so spheres "
                         "on a grid are lit differently; use the swap layout")
    cols, rows = grid_shape(len(names)) if layout == "grid" else (1, 1)
    grid_scene = core_scene.scene_from_dict(scene_dict(rig_raw, sph, lib.materials, cols, rows))
    # Blender and the reference both hold the image: refused before Blender starts
    core_render.require_budget(grid_scene, "--sphere", f"{sph.name} ({sph.tile[0]}x{sph.tile[1]} a tile)",
                               checker.limits.BLENDER_BYTES_PER_PIXEL, checker.limits.BLENDER_BYTES_PER_OBJECT)
    out = checker.prepare_out(out_dir)

    seconds = {"import_bpy": import_seconds, "load": load_seconds, "build_compile": 0.0, "reference": 0.0, "render": 0.0, "compare": 0.0}
    runs: list[Rendered] = []
    for method in methods:
        if layout == "grid":
            runs += _grid(grid_scene, names, sph, cols, method, engines, out, seconds)
        else:
            runs += _swap(rig_raw, sph, lib, method, engines, seconds)

    results = []
    for r in runs:
        tol = checker.TOLERANCE_255[r.engine] if tolerance is None else tolerance
        for name in names:
            st = r.stats[name]
            results.append({"material": name, "library": lib.origin[name], "method": r.method, "engine": r.engine,
                            "max_error_255": st.max_error_255, "mean_error_255": st.mean_error_255,
                            "pixels": st.pixels, "tolerance_255": tol,
                            "ok": bool(st.pixels > 0 and st.max_error_255 <= tol)})
    t = time.perf_counter()
    sheet = out / "contact_sheet.png"
    labelled = write_contact_sheet(sheet, runs, names, sph.tile, results)
    seconds["contact_sheet"] = time.perf_counter() - t
    beyond = [r for r in results if not r["ok"]]
    seconds["total"] = time.perf_counter() - t_start
    summary = {
        "kind": "library",  # not a check report (docs/report.schema.json): docs/libraries.md describes it
        "library": lib.path, "files": lib.files, "materials": names,
        "rig": {"file": str(rig_path), "name": rig_entry.name, "description": rig_entry.description},
        "sphere": {"file": str(sphere_path), "name": sph.name, "radius": sph.radius, "slices": sph.slices,
                   "stacks": sph.stacks, "tile": list(sph.tile)},
        "methods": methods, "engines": engines, "layout": layout, "grid": [cols, rows],
        "counts": {"materials": len(names), "results": len(results), "within": len(results) - len(beyond),
                   "beyond": len(beyond)},
        "worst": max(results, key=lambda r: r["max_error_255"]) if results else None,
        "results": results, "contact_sheet": str(sheet), "labelled": labelled, "seconds": seconds,
        "ok": not beyond,
    }
    imageio.write_atomic(out / "summary.json", (json.dumps(checker.strict(summary), indent=2, allow_nan=False)
                                                + "\n").encode())
    return summary, not beyond


# --- the contact sheet ------------------------------------------------------------------------

def sheet_size(n: int, blocks: int, tile_size) -> tuple[int, int]:
    """(width, height) of the contact sheet for n materials checked by `blocks` method/engine pairs."""
    w, h = tile_size
    cols = min(n, SHEET_COLUMNS)
    rows = math.ceil(n / cols)
    return PAD + cols * (2 * w + GAP + PAD), blocks * (HEADER_H + rows * (h + LABEL_H + PAD)) + PAD


def _on_black(rgba: np.ndarray) -> np.ndarray:
    """GL's clear colour (black) under the image; as 8-bit display values."""
    return imageio.to_8bit(np.clip(rgba[..., :3] * rgba[..., 3:4], 0.0, 1.0)
                           if rgba.shape[-1] == 4 else np.clip(rgba, 0.0, 1.0))


def _fit(draw, font, text: str, width: int) -> str:
    if draw.textlength(text, font=font) <= width:
        return text
    while text and draw.textlength(text + "…", font=font) > width:
        text = text[:-1]
    return text + "…"


def write_contact_sheet(path: Path, runs: list[Rendered], names: list[str], tile_size, results) -> bool:
    """Blocks of cells, one block per method and engine: each cell the reference (left) beside
    Blender (right), the material's name and its max error under it (green within tolerance,
    red beyond). Labels are drawn with Pillow when it is installed (matplotlib brings it);
    without it the sheet has the images only (returns False)."""
    w, h = tile_size
    width, height = sheet_size(len(names), len(runs), tile_size)
    sheet = np.zeros((height, width, 3), np.uint8)
    sheet[:] = BACKGROUND
    by = {(r["material"], r["method"], r["engine"]): r for r in results}
    cols = min(len(names), SHEET_COLUMNS)
    rows = math.ceil(len(names) / cols)
    labels = []  # (x, y, text, colour, width available)
    y0 = 0
    for run in runs:
        labels.append((PAD, y0 + 2, f"{run.method} · {run.engine}: reference | Blender", HEADER_TEXT,
                       width - 2 * PAD))
        for k, name in enumerate(names):
            row, col = divmod(k, cols)
            x = PAD + col * (2 * w + GAP + PAD)
            y = y0 + HEADER_H + row * (h + LABEL_H + PAD)
            sheet[y:y + h, x:x + w] = _on_black(run.reference[name])
            sheet[y:y + h, x + w + GAP:x + 2 * w + GAP] = _on_black(run.blender[name])
            res = by[(name, run.method, run.engine)]
            labels.append((x, y + h + 1, name, HEADER_TEXT, 2 * w + GAP))
            labels.append((x, y + h + 12, f"max {res['max_error_255']:.3f}/255", PASS_TEXT if res["ok"] else FAIL_TEXT,
                           2 * w + GAP))
        y0 += HEADER_H + rows * (h + LABEL_H + PAD)
    try:
        from PIL import Image, ImageDraw, ImageFont
    except ImportError:
        imageio.write_png(path, sheet)
        return False
    img = Image.fromarray(sheet)
    draw = ImageDraw.Draw(img)
    font = ImageFont.load_default()
    for x, y, text, colour, room in labels:
        draw.text((x, y), _fit(draw, font, text, room), fill=colour, font=font)
    imageio.write_png(path, np.asarray(img))
    return True


# --- the command ------------------------------------------------------------------------------

def main(args) -> int:
    """`check --materials LIBRARY` (args from cli.py)."""
    if args.scene:
        print("error: check: give scene files or --materials LIBRARY, not both", file=sys.stderr)
        return 2
    if args.size or args.normal_source != "gl" or args.allow_no_lights or getattr(args, "frames", None):
        print("error: check --materials: --size, --frames, --normal-source and --allow-no-lights do not apply "
              "(the tile size is the sphere's: --sphere)", file=sys.stderr)
        return 2
    try:
        summary, ok = check_library(args.materials, args.out, methods=args.method or "smooth",
                                    engines=args.engine or "cycles", rig=args.rig, sphere=args.sphere, tolerance=args.tolerance)
    except (CheckError, GLStateError) as e:
        print(f"error: {checker.one_line(e)}", file=sys.stderr)
        return 2
    except FileNotFoundError as e:
        print(f"error: {e.filename}: no such file", file=sys.stderr)
        return 2
    except OSError as e:
        print(f"error: --out = {str(args.out)!r}: cannot be written: {e.strerror or e}", file=sys.stderr)
        return 2
    except RuntimeError as e:
        print(f"error: {checker.one_line(e)}", file=sys.stderr)
        return 2
    print(summary_line(summary))
    return 0 if ok else 1


def demo(out: Path) -> bool:
    """`demo`'s second part: the bundled teapots table on the small sphere, per vertex, by Cycles."""
    summary, ok = check_library(PRESETS / "materials" / "redbook-teapots.json", out,
                                sphere=f"{DEFAULT_SPHERE}:small")
    print(summary_line(summary))
    return ok


def summary_line(summary: dict) -> str:
    c, worst = summary["counts"], summary["worst"]
    return (f"{'ok  ' if summary['ok'] else 'FAIL'} {Path(summary['library']).name}: {c['materials']} materials x "
            f"{', '.join(summary['methods'])} x {', '.join(summary['engines'])}: {c['within']} within tolerance, "
            f"{c['beyond']} beyond; worst {worst['material']} ({worst['method']}, {worst['engine']}) "
            f"max {worst['max_error_255']:.4f}/255; {summary['seconds']['total']:.1f} s\n"
            f"summary: {Path(summary['contact_sheet']).parent / 'summary.json'}\n"
            f"contact sheet (reference | Blender): {summary['contact_sheet']}")
