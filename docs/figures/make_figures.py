"""The user guide's figures (docs/user-guide.md), rendered headless: `make figures`.

    PYTHONPATH=... .venv/bin/python docs/figures/make_figures.py [--out docs/figures] [--width 384]

The bpy wheel cannot draw Blender's UI, so every figure is a render of a small scene built the
way the guide tells an artist to build it: Blender's factory startup file, the add-on's own
operators (Use as GL Light, Apply, File > Import, Set Up Exact Render), Cycles through
scene_io.exact_render (1 sample, 32-bit EXR) or Blender's own F12 path for the PNGs of the colour
management figure. Each figure function returns its images and the numbers the guide quotes,
measured against the project's reference render (gl_lighting.core), so that
tests/blender/test_user_guide.py can check them at a small size.
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
PRESETS = ROOT / "presets"
WIDTH = 384  # the guide's figures: at most 400 px wide
GAP = 4
LABEL_H = 14
BACKDROP = (0.18, 0.18, 0.18)  # transparent film shown over a dark grey, as Blender's render window does


@dataclass
class Figure:
    images: dict = field(default_factory=dict)  # label -> (H, W, 4) float or uint8 RGBA, row 0 = top
    numbers: dict = field(default_factory=dict)  # what the guide quotes, in 1/255 unless named otherwise


# --- Blender, the artist's way -----------------------------------------------------------------

def factory_file():
    """Blender's factory startup file (the Cube with its 'Material', the 'Light', the 'Camera'),
    with the add-on registered, as a new user has it after installing the extension."""
    import bpy

    if not hasattr(bpy.types.Scene, "gl_state"):  # registered once (the tests register it themselves)
        import gl_lighting

        gl_lighting.register()
    bpy.ops.wm.read_homefile(use_factory_startup=True)
    bpy.context.view_layer.update()  # what the UI has done long before the first click
    return bpy


def on(obj, op, **kw):
    """Run an operator with `obj` active and selected, as a click in its Properties tab does."""
    import bpy

    with bpy.context.temp_override(object=obj, active_object=obj, selected_objects=[obj]):
        result = op(**kw)
    if result != {"FINISHED"}:
        raise RuntimeError(f"{op.idname_py()}: {result}")


def set_size(scene, width: int, height: int) -> None:
    r = scene.render
    r.resolution_x, r.resolution_y, r.resolution_percentage = width, height, 100


def import_scene_file(bpy, path: Path, width: int):
    """File > Import > GL Lighting Scene with its camera, viewport and black world, into the
    factory file; the factory Cube (not part of the scene file) kept out of the render."""
    assert bpy.ops.import_scene.gl_lighting(filepath=str(path), set_camera=True, set_resolution=True,
                                            set_world=True) == {"FINISHED"}
    bpy.data.objects["Cube"].hide_render = True
    scene = bpy.context.scene
    w, h = scene.render.resolution_x, scene.render.resolution_y
    set_size(scene, width, round(width * h / w))
    assert bpy.ops.gl_lighting.setup_exact_render() == {"FINISHED"}
    return scene


def reference(scene_or_path, width: int | None = None, method: str = "smooth"):
    """The project's reference render (numpy, no Blender) of a scene file, at `width`."""
    from gl_lighting.core import render, scene as sc

    d = json.loads(Path(scene_or_path).read_text()) if isinstance(scene_or_path, (str, Path)) else scene_or_path
    if width is not None:
        w, h = d["viewport"]
        d = dict(d, viewport=[width, round(width * h / w)])
    return render.render(sc.scene_from_dict(d), method)


def max_error(img, ref, method="smooth") -> float:
    """Max |img − ref| in 1/255 on the interior pixels both cover, both clamped as a framebuffer is."""
    from gl_lighting.core import compare, render

    mask = render.comparable(ref, img[..., 3] > 0, method)
    return float(compare.compare(np.clip(img, 0.0, 1.0), ref.rgba, mask).max_error_255)


# --- (1) the factory cube ----------------------------------------------------------------------

def factory_cube(width: int = WIDTH) -> Figure:
    """The guide's first steps: Use as GL Light on 'Light', Apply on the Cube's 'Material', Set Up
    Exact Render, F12. Compared with the reference render of the scene exported from Blender."""
    from gl_lighting.blender.scene_io import exact_render, exporter
    from gl_lighting.core import render

    bpy = factory_file()
    scene = bpy.context.scene
    on(bpy.data.objects["Light"], bpy.ops.gl_lighting.light_make)
    on(bpy.data.objects["Cube"], bpy.ops.gl_lighting.apply, scope="ACTIVE")
    assert bpy.ops.gl_lighting.setup_exact_render() == {"FINISHED"}
    set_size(scene, width, round(width * 9 / 16))
    rgba = exact_render.render(scene).rgba
    ref = render.render(exporter.export_scene(scene).scene, "smooth")
    return Figure({"GL_LIGHT0 on the factory Cube": rgba},
                  {"vs_reference": max_error(rgba, ref), "brightest": float(rgba[..., :3].max())})


# --- (2) per vertex, per pixel, GL ---------------------------------------------------------------

REDBOOK = {"sphere": "redbook-5-2-sphere.json", "floor": "redbook-5-3-spotlight.json"}


def methods(name: str, width: int) -> Figure:
    """One Red Book scene imported, rendered per vertex (the default) and per pixel (Scene tab >
    GL Lighting > Lit), beside the reference's GL_SMOOTH image (checked against Mesa's real GL)."""
    from gl_lighting.blender.scene_io import exact_render

    path = PRESETS / "scenes" / REDBOOK[name]
    bpy = factory_file()
    scene = import_scene_file(bpy, path, width)
    vertex = exact_render.render(scene).rgba
    scene.gl_state.method = "PIXEL"
    pixel = exact_render.render(scene).rgba
    ref = reference(path, width)
    return Figure({"Per Vertex (GL)": vertex, "Per Pixel": pixel, "GL (reference)": ref.rgba},
                  {"vertex_vs_gl": max_error(vertex, ref), "pixel_vs_gl": max_error(pixel, ref),
                   "reference_pixel_vs_gl": max_error(reference(path, width, "pixel").rgba, ref)})


# --- (3) the same render saved through Standard and Raw ----------------------------------------

def f12_png(bpy, path: Path) -> np.ndarray:
    """What F12 and Image > Save give: Blender's own render written as an 8-bit PNG, read back
    with Pillow (not with Blender)."""
    from PIL import Image

    scene = bpy.context.scene
    scene.render.filepath = str(path)
    bpy.ops.render.render(write_still=True)
    return np.asarray(Image.open(path).convert("RGBA"))


def views(width: int = WIDTH // 2) -> Figure:
    """The factory cube of figure 1 saved as an 8-bit PNG after Set Up Exact Render (Output PNG:
    the Raw view) and again with the view transform set back to Standard."""
    from gl_lighting.blender.scene_io import exporter
    from gl_lighting.core import compare, imageio, render

    bpy = factory_file()
    scene = bpy.context.scene
    on(bpy.data.objects["Light"], bpy.ops.gl_lighting.light_make)
    on(bpy.data.objects["Cube"], bpy.ops.gl_lighting.apply, scope="ACTIVE")
    assert bpy.ops.gl_lighting.setup_exact_render(output="PNG") == {"FINISHED"}
    set_size(scene, width, round(width * 9 / 16))
    with tempfile.TemporaryDirectory() as tmp:
        raw = f12_png(bpy, Path(tmp) / "raw.png")
        scene.view_settings.view_transform = "Standard"
        standard = f12_png(bpy, Path(tmp) / "standard.png")
        scene.view_settings.view_transform = "AgX"  # the factory file's view
        agx = f12_png(bpy, Path(tmp) / "agx.png")
    ref = render.render(exporter.export_scene(scene).scene, "smooth")
    ref8 = imageio.to_8bit(ref.rgba)
    mask = compare.interior_mask(ref.coverage & (raw[..., 3] == 255))

    def worst(png):
        return float(np.abs(png[..., :3].astype(int) - ref8[..., :3].astype(int))[mask].max())

    def darkest(png):  # the Cube's face turned away from the light: ambient only
        return int(png[..., :3][mask].min())
    return Figure({"Raw": raw, "Standard": standard, "AgX (factory)": agx},
                  {"raw": worst(raw), "standard": worst(standard), "agx": worst(agx),
                   "darkest_raw": darkest(raw), "darkest_standard": darkest(standard)})


# --- (4) teapots.c's material table on spheres --------------------------------------------------

def teapots_scene_dict(width: int) -> dict:
    """teapots.c's light and light model (the notes of presets/materials/redbook-teapots.json)
    over its 24 materials, each on a sphere, in 6 columns of 4."""
    from gl_lighting.core import presets

    lib = presets.load(PRESETS / "materials" / "redbook-teapots.json")
    objects, materials = [], {}
    for k, (name, pair) in enumerate(lib.materials.items()):
        row, col = divmod(k, 6)
        materials[name] = presets.material_preset_dict(pair)
        objects.append({"name": name, "material": name,
                        "mesh": {"sphere": {"radius": 0.9, "slices": 24, "stacks": 16}},
                        "transform": [{"translate": [2.0 + 4.0 * col, 11.5 - 3.0 * row, 0.0]}]})
    return {"format": "gl-lighting-scene", "version": 1, "viewport": [width, round(width * 14 / 24)],
            "projection": {"ortho": [0.0, 24.0, 0.0, 14.0, -10.0, 10.0]},
            "light_model": {"ambient": [0.2, 0.2, 0.2, 1.0], "local_viewer": False},
            "normal_mode": "normalize",
            "lights": [{"index": 0, "ambient": [0, 0, 0, 1], "diffuse": [1, 1, 1, 1],
                        "position": [0.0, 3.0, 3.0, 0.0], "specified_in": "eye"}],
            "materials": materials, "objects": objects}


def teapots(width: int = WIDTH) -> Figure:
    from gl_lighting.blender.scene_io import exact_render

    d = teapots_scene_dict(width)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "teapots.json"
        path.write_text(json.dumps(d))
        bpy = factory_file()
        scene = import_scene_file(bpy, path, width)
    rgba = exact_render.render(scene).rgba
    ref = reference(d)
    return Figure({"teapots.c": rgba}, {"vs_reference": max_error(rgba, ref), "materials": len(d["objects"])},)


# --- images ----------------------------------------------------------------------------------

def to_rgb8(rgba) -> np.ndarray:
    """Over the dark backdrop (the render's alpha is coverage), 8-bit as GL's framebuffer."""
    rgba = np.asarray(rgba)
    if rgba.dtype == np.uint8:
        rgba = rgba.astype(np.float64) / 255.0
    a = np.clip(rgba[..., 3:4], 0.0, 1.0)
    rgb = np.clip(rgba[..., :3], 0.0, 1.0) * a + np.asarray(BACKDROP) * (1.0 - a)
    return np.floor(rgb * 255.0 + 0.5).astype(np.uint8)


def strip(panels: list[tuple[str, np.ndarray]], labels: bool = True):
    """Images side by side, each with its label above (Pillow's own font)."""
    from PIL import Image, ImageDraw, ImageFont

    tiles = [Image.fromarray(to_rgb8(img)) for _, img in panels]
    top = LABEL_H if labels else 0
    w = sum(t.width for t in tiles) + GAP * (len(tiles) - 1)
    h = max(t.height for t in tiles) + top
    out = Image.new("RGB", (w, h), (255, 255, 255))
    draw = ImageDraw.Draw(out)
    font = ImageFont.load_default(size=11)
    x = 0
    for (label, _), t in zip(panels, tiles):
        out.paste(t, (x, top))
        if labels:
            draw.text((x + 2, 1), label, fill=(0, 0, 0), font=font)
        x += t.width + GAP
    return out


def stack(images):
    from PIL import Image

    w = max(i.width for i in images)
    out = Image.new("RGB", (w, sum(i.height for i in images) + GAP * (len(images) - 1)), (255, 255, 255))
    y = 0
    for i in images:
        out.paste(i, (0, y))
        y += i.height + GAP
    return out


def label_teapots(img, d: dict):
    """Each material's name under its sphere (positions from the scene's ortho projection)."""
    from PIL import ImageDraw, ImageFont

    draw = ImageDraw.Draw(img)
    font = ImageFont.load_default(size=9)
    l, r, b, t = d["projection"]["ortho"][:4]
    for o in d["objects"]:
        x, y, _ = o["transform"][0]["translate"]
        px = (x - l) / (r - l) * img.width
        py = (t - (y - 1.0)) / (t - b) * img.height
        draw.text((px, py), o["name"], fill=(230, 230, 230), font=font, anchor="mt")
    return img


def save(img, path: Path) -> Path:
    img.save(path, optimize=True)
    return path


def make_all(out: Path, width: int = WIDTH) -> dict:
    """Every figure into `out`; returns the numbers measured, per figure."""
    out.mkdir(parents=True, exist_ok=True)
    numbers = {}
    f = factory_cube(width)
    save(strip(list(f.images.items()), labels=False), out / "factory-cube.png")
    numbers["factory-cube"] = f.numbers
    # multiples of 8 (the floor's 4:3 then has an even height): at odd sizes the reference
    # rasteriser leaves a few pixels uncovered where a horizontal edge runs through a row of
    # pixel centres (the sphere's equator at 125 px; reported, and the comparisons' interior
    # mask never sees them)
    third = (width - 2 * GAP) // 3 // 8 * 8
    rows = []
    for name in REDBOOK:
        f = methods(name, third)
        rows.append(strip(list(f.images.items()), labels=not rows))  # labelled once, above the sphere
        numbers[f"methods-{name}"] = f.numbers
    save(stack(rows), out / "per-vertex-per-pixel.png")
    f = views(third)
    save(strip(list(f.images.items())), out / "view-transforms.png")
    numbers["view-transforms"] = f.numbers
    f = teapots(width)
    img = strip(list(f.images.items()), labels=False)
    save(label_teapots(img, teapots_scene_dict(width)), out / "teapots.png")
    numbers["teapots"] = f.numbers
    return numbers


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, default=Path(__file__).resolve().parent)
    p.add_argument("--width", type=int, default=WIDTH)
    a = p.parse_args(argv)
    numbers = make_all(a.out, a.width)
    json.dump(numbers, sys.stdout, indent=1)
    print()
    return 0


if __name__ == "__main__":
    sys.exit(main())
