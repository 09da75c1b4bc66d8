"""Scene dicts and a render-and-compare helper shared by the Blender tests."""
import copy

import numpy as np
import pytest

from gl_lighting.core import compare, render, scene as sc

BPY_MISSING = ("bpy (Blender as a Python module) is not importable; install the bpy wheel "
               "(pip install bpy) to run tests/blender")



def require_bpy():
    """bpy, or skip the calling test module (at import) with the reason and the import error."""
    try:
        import bpy
    except ImportError as e:  # not installed, or installed but unable to load (missing system libraries)
        pytest.skip(f"{BPY_MISSING} ({type(e).__name__}: {e})", allow_module_level=True)
    return bpy


QUAD = {"inline": {"positions": [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]],
                   "normals": [[0, 0, 1]] * 4, "triangles": [[0, 1, 2], [0, 2, 3]]}}

# two lights of every kind the key distinguishes, colours kept below saturation
BASE = {
    "format": "gl-lighting-scene", "version": 1, "viewport": [96, 96],
    "projection": {"perspective": [40.0, None, 1.0, 20.0]},
    "view": [{"look_at": {"eye": [1.0, 2.0, 5.0], "center": [0.0, 0.0, 0.0], "up": [0.0, 1.0, 0.0]}}],
    "light_model": {"ambient": [0.1, 0.1, 0.1, 1.0]},
    "lights": [
        {"index": 0, "position": [1.0, 2.0, 3.0, 0.0], "ambient": [0.05, 0.05, 0.05, 1.0],
         "diffuse": [0.2, 0.18, 0.15, 1.0], "specular": [0.15, 0.15, 0.15, 1.0]},
        {"index": 1, "position": [-2.0, 1.0, 2.0, 1.0], "diffuse": [0.3, 0.15, 0.12, 1.0],
         "specular": [0.15, 0.15, 0.25, 1.0], "spot_direction": [2.0, -1.0, -2.0], "spot_cutoff": 40.0,
         "spot_exponent": 3.0, "linear_attenuation": 0.2, "quadratic_attenuation": 0.05},
    ],
    "materials": {"m": {"front": {"diffuse": [0.7, 0.6, 0.5, 1.0], "specular": [0.6, 0.6, 0.6, 1.0],
                                  "shininess": 30.0, "emission": [0.05, 0.0, 0.0, 1.0]},
                        "back": {"diffuse": [0.2, 0.7, 0.2, 1.0], "specular": [0.5, 0.5, 0.5, 1.0],
                                 "shininess": 5.0}}},
    "objects": [{"name": "ball", "mesh": {"sphere": {"radius": 1.0, "slices": 12, "stacks": 8}},
                 "material": "m", "transform": [{"rotate": [30.0, 1.0, 1.0, 0.0]}, {"scale": [1.5, 0.6, 1.0]}]}],
}


def scene_dict(**changes):
    d = copy.deepcopy(BASE)
    d.update(copy.deepcopy(changes))
    return d


def build_and_render(d, size=None, method="pixel", engine="cycles"):
    """Import, compile and render in Blender; the reference render by the same method; interior
    stats (flat: without pixels on triangle edges, where the tie rule picks the colour)."""
    import bpy

    from gl_lighting.blender.scene_io import exact_render, importer

    s = sc.scene_from_dict(d)
    if size:
        s.viewport = size
    built = importer.build_scene(s, method=method)
    blender = exact_render.render(bpy.context.scene, engine=engine)
    ref = render.render(s, method)
    mask = render.comparable(ref, blender.coverage, method)
    return built, blender, ref, mask, compare.compare(blender.rgba, ref.rgba, mask)


def lit_fraction(ref, mask):
    """Share of compared pixels strictly inside (0, 1) in every channel: the test is not all clamped."""
    rgb = ref.rgba[..., :3][mask]
    return float(np.mean(np.all((rgb > 0) & (rgb < 1), axis=1)))


def tree_snapshot(tree):
    """A node tree as comparable data: nodes (type, parent, location), links (with sockets and
    mute state), the active Material Output, drivers (path, expression, variables); None for no
    tree (a new material before Blender 5.0)."""
    if tree is None:
        return None
    nodes = {n.name: (n.bl_idname, n.parent.name if n.parent else None,
                      tuple(round(v, 3) for v in n.location_absolute), n.label) for n in tree.nodes}
    links = [(l.from_node.name, l.from_socket.identifier, l.to_node.name, l.to_socket.identifier, l.is_muted)
             for l in tree.links]
    active = [n.name for n in tree.nodes if n.bl_idname == "ShaderNodeOutputMaterial" and n.is_active_output]
    drivers = []
    if tree.animation_data:
        for fc in tree.animation_data.drivers:
            d = fc.driver
            drivers.append((fc.data_path, fc.array_index, d.expression,
                            tuple((v.name, v.type, v.targets[0].id.name if v.targets[0].id else None,
                                   v.targets[0].data_path, v.targets[0].transform_type) for v in d.variables)))
    return {"nodes": nodes, "links": sorted(links), "active_output": active, "drivers": sorted(drivers)}


def id_props(idb, prefix: str = "") -> dict:
    """An ID's custom properties (those starting with `prefix`) as plain Python values."""
    def plain(v):
        return v.to_list() if hasattr(v, "to_list") else v.to_dict() if hasattr(v, "to_dict") else v
    return {k: plain(idb[k]) for k in idb.keys() if k.startswith(prefix)}


def against_reference(s, method=None):
    """Import the scene (each object by its own method when None), render it exactly, and compare
    with the reference over the comparable pixels, where coverage must agree; the figures."""
    import bpy

    from gl_lighting.blender.scene_io import exact_render, importer

    importer.build_scene(s, **({} if method is None else {"method": method}))
    _, mask, stats = versus_reference(exact_render.render(bpy.context.scene), s, method)
    return mask, stats


def camera_moved_and_exported(camera, dx: float, turn: float):
    """Render, move the camera by dx along x and turn it by `turn` radians about its Y, render
    again: (before, moved, the scene exported from Blender after the move)."""
    import bpy

    from gl_lighting.blender.scene_io import exact_render, exporter
    from gl_lighting.core import scene as sc

    before = exact_render.render(bpy.context.scene)
    camera.location.x += dx
    camera.rotation_euler.rotate_axis("Y", turn)
    bpy.context.view_layer.update()
    moved = exact_render.render(bpy.context.scene)
    return before, moved, sc.scene_from_dict(exporter.export_to_dict(bpy.context.scene))


def versus_reference(blender, s, method=None):
    """A Blender render (exact_render.Image) against the reference of the scene `s` over the
    comparable pixels, where coverage must agree: (reference image, mask, figures)."""
    ref = render.render(s, method)
    mask = render.comparable(ref, blender.coverage, method)
    assert not (mask & (blender.coverage != ref.coverage)).any()
    return ref, mask, compare.compare(blender.rgba, ref.rgba, mask)


def rendered_before_and_after_reopening_without_the_add_on(tmp_path, build):
    """build() with the add-on registered (the factory Cube hidden), rendered, saved; then the
    file reopened with the add-on unregistered and rendered again: (before, after) RGBA."""
    import bpy

    import gl_lighting
    from gl_lighting.blender.scene_io import exact_render

    gl_lighting.register()
    try:
        build()
        bpy.data.objects["Cube"].hide_render = True
        before = exact_render.render(bpy.context.scene).rgba
        path = str(tmp_path / "without-add-on.blend")
        bpy.ops.wm.save_as_mainfile(filepath=path)
    finally:
        gl_lighting.unregister()
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.wm.open_mainfile(filepath=path, load_ui=False, use_scripts=False)
    return before, exact_render.render(bpy.context.scene).rgba
