"""The asset library: dist/gl_lighting_assets.blend, generated from presets/materials.

    python tools/build_assets.py [--out dist] [--preview 128]      (make assets)

Every material of every presets file of kind "materials" becomes a GL material (its glMaterial
values as ID properties, stored_state.write_material), marked as an asset in a catalog per
presets file (blender_assets.cats.txt, written next to the .blend, names them), with the file's
title and source as its description. Its preview is the add-on's own exact render: the whole
library is checked first (library_check, per vertex, Cycles, the standard rig on the standard
sphere at the preview's size), and each material's Blender tile of that check becomes its
preview, as display values (the GL colours, unconverted); the build fails if any material is
beyond tolerance.

The materials hold their state and no nodes: an asset appended into a scene that has a GL light
is compiled there, against that scene's rig, by the live handler (a mesh given a GL material is
a structural change: editing/live_updates.py), which also gives the object its per-vertex
modifier. Nodes compiled here would point at this file's rig, lights and camera and drag them
along into the artist's file.
"""
from __future__ import annotations

import json
import time
import uuid
from dataclasses import replace
from pathlib import Path

import numpy as np

from . import library_check
from .checker import CheckError
from .core import presets

BLEND_NAME = "gl_lighting_assets.blend"
CATALOGS = "blender_assets.cats.txt"
CATALOG_ROOT = "GL lighting"
TAG = "GL lighting"
ICON = 32  # Blender's small preview (list views)


def catalog_id(stem: str) -> str:
    """A catalog's UUID, the same every build (the artist's assets keep their catalog)."""
    return str(uuid.uuid5(uuid.NAMESPACE_URL, f"https://gl-lighting/asset-catalogs/{stem}"))


def catalogs_text(files: list[tuple[str, str]]) -> str:
    """blender_assets.cats.txt: 'UUID:catalog/path:simple name' a line after 'VERSION 1'."""
    lines = ["# Asset catalogs of the GL lighting asset library, written by tools/build_assets.py.",
             "# Blender reads this file; edits made in Blender are kept in it.", "", "VERSION 1", ""]
    for stem, _title in files:
        path = f"{CATALOG_ROOT}/{stem}"
        lines.append(f"{catalog_id(stem)}:{path}:{path.replace('/', '-')}")
    return "\n".join(lines) + "\n"


def _set_preview(mat, rgba: np.ndarray) -> None:
    """rgba (h, w, 4), row 0 = top, display values: the preview's image and its icon (nearest
    samples), stored as 8-bit RGBA as Blender keeps previews, rows from the bottom."""
    def packed(img):
        b = np.floor(np.clip(img, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)[::-1]
        return np.ascontiguousarray(b).view(np.int32).ravel()

    # premultiplied by coverage: the sphere's silhouette over a transparent background
    img = np.concatenate([rgba[..., :3] * rgba[..., 3:4], rgba[..., 3:4]], axis=-1)
    h, w = img.shape[:2]
    prev = mat.preview_ensure()
    prev.image_size = (w, h)
    prev.image_pixels.foreach_set(packed(img))
    ys = (np.arange(ICON) * h) // ICON
    xs = (np.arange(ICON) * w) // ICON
    prev.icon_size = (ICON, ICON)
    prev.icon_pixels.foreach_set(packed(img[ys][:, xs]))


def build(out_dir="dist", preview: int = 128, library=None) -> dict:
    """Write OUT/gl_lighting_assets.blend and OUT/blender_assets.cats.txt; returns a summary."""
    import bpy

    from .blender import stored_state
    from .blender.scene_io import exact_render

    t0 = time.perf_counter()
    library = Path(library or library_check.PRESETS / "materials")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    sphere = replace(presets.load(library_check.DEFAULT_SPHERE).spheres["standard"], tile=(preview, preview))
    previews_dir = out / "asset-previews"
    summary, ok = library_check.check_library(library, previews_dir, sphere=sphere)
    if not ok:
        w = summary["worst"]
        raise CheckError(f"the previews' check failed: {w['material']} is {w['max_error_255']:.4f}/255 from the "
                         f"reference (see {summary['contact_sheet']})")
    cols, _ = summary["grid"]
    image = exact_render.read_exr(str(previews_dir / "blender-smooth-cycles.exr"))
    lib = library_check.load_library(library)
    stems = {f["path"]: Path(f["path"]).stem for f in lib.files}
    titles = {f["path"]: f["title"] for f in lib.files}
    sources = {f["path"]: f["source"] for f in lib.files}
    check_seconds = time.perf_counter() - t0

    bpy.ops.wm.read_homefile(use_empty=True)
    for k, (name, pair) in enumerate(lib.materials.items()):
        mat = bpy.data.materials.new(name)
        stored_state.node_tree(mat).nodes.clear()  # compiled where it is used (see the module's docstring)
        stored_state.write_material(mat, pair)
        mat.asset_mark()
        origin = lib.origin[name]
        mat.asset_data.catalog_id = catalog_id(stems[origin])
        mat.asset_data.description = f"GL material from {titles[origin]} ({sources[origin]})"
        mat.asset_data.tags.new(TAG, skip_if_exists=True)
        _set_preview(mat, library_check.tile(image, k, cols, (preview, preview)))
    blend = out / BLEND_NAME
    with exact_render._quiet():
        bpy.ops.wm.save_as_mainfile(filepath=str(blend), compress=True)
    files = list(dict.fromkeys((stems[f["path"]], titles[f["path"]]) for f in lib.files))
    (out / CATALOGS).write_text(catalogs_text(files), encoding="utf-8")
    bpy.ops.wm.read_homefile(use_empty=True)
    result = {"blend": str(blend), "catalogs": str(out / CATALOGS), "materials": len(lib.materials),
              "files": [stem for stem, _ in files], "preview": preview,
              "worst_max_error_255": summary["worst"]["max_error_255"],
              "contact_sheet": summary["contact_sheet"],
              "seconds": {"check": check_seconds, "total": time.perf_counter() - t0}}
    (out / "gl_lighting_assets.json").write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")
    return result
