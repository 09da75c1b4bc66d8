"""GL_LIGHTING off, lit per pixel, with per-vertex colours outside [0, 1] (issue 8): GL clamps
each vertex's colour before rasterisation (GL 2.1 §2.14.8), so the interpolated colour of a quad
whose corners are (1.8, -0.5, 0.3), (0, 1, 0.5) ... is the interpolation of the clamped corners,
not the clamp of the interpolation. Factory startup file, Cycles exact render, against the core
reference (and by hand at the centre of a quad), looked at in the same session."""
import copy

import numpy as np
import pytest

from blender_helpers import QUAD, require_bpy, scene_dict

bpy = require_bpy()

from gl_lighting.blender import stored_state  # noqa: E402
from gl_lighting.blender.editing import live_updates  # noqa: E402
from gl_lighting.blender.nodegen import colour_clamp, per_vertex  # noqa: E402
from gl_lighting.blender.scene_io import exact_render, exporter, importer  # noqa: E402
from gl_lighting.core import compare, render, scene as sc  # noqa: E402

OUT = [[1.8, -0.5, 0.3, 1.0], [0.0, 1.0, 0.5, 1.0], [-2.0, 0.2, 3.0, 1.0], [0.5, 0.5, 0.5, 1.0]]
IN = [[0.8, 0.1, 0.3, 1.0], [0.0, 1.0, 0.5, 1.0], [0.2, 0.2, 0.9, 1.0], [0.5, 0.5, 0.5, 1.0]]


def _scene(colours, state=None, lighting=True):
    d = scene_dict(version=2, lighting=lighting)
    d["viewport"] = [64, 64]
    d["view"] = [{"look_at": {"eye": [0.0, 0.0, 3.0], "center": [0.0, 0.0, 0.0], "up": [0.0, 1.0, 0.0]}}]
    quad = copy.deepcopy(QUAD)
    quad["inline"]["colors"] = colours
    d["objects"] = [{"name": "q", "mesh": quad, "material": "m", "state": state},
                    {"name": "lit", "mesh": copy.deepcopy(QUAD), "material": "m",
                     "transform": [{"translate": [0.0, 0.0, -1.0]}, {"scale": [3.0, 3.0, 1.0]}]}]
    return d


def _error(s):
    bpy.data.objects["Cube"].hide_render = True
    blender = exact_render.render(bpy.context.scene)
    ref = render.render(s, "pixel")
    mask = render.comparable(ref, blender.coverage, "pixel") & (ref.object_id == 0)
    assert mask.sum() > 500
    return compare.compare(blender.rgba, ref.rgba, mask).max_error_255, blender, ref


def _ours(obj):
    return per_vertex.our_modifier(obj) is not None


def test_unlit_out_of_range_colours_are_clamped_per_vertex(factory_startup):
    s = sc.scene_from_dict(_scene(OUT, state={"lighting": False}))
    importer.build_scene(s, method="pixel")
    err, blender, ref = _error(s)
    assert err <= 0.05, err
    # the centre of the quad is halfway along the diagonal 0-2 of its first triangle... and of the
    # second: (clamp(c0) + clamp(c2)) / 2 = ((1, 0, 0.3) + (0, 0.2, 1)) / 2, by hand
    assert np.abs(blender.rgba[32, 32, :3] - [0.5, 0.1, 0.65]).max() < 0.03
    assert _ours(bpy.data.objects["q"]) and not _ours(bpy.data.objects["lit"])
    # clamping the interpolated colour instead would be this far off: what the clamp is for
    late = np.clip(np.clip(np.array(OUT)[[0, 2]], -9, 9).mean(axis=0)[:3], 0, 1)
    assert np.abs(late - [0.5, 0.1, 0.65]).max() * 255 > 50


@pytest.mark.parametrize("colours, state, lighting", [
    (IN, {"lighting": False}, True),   # unlit, colours in range: the clamp after interpolation is exact
    (OUT, None, True),                 # lit: the colour feeds lighting unclamped, as GL's does
    (IN, None, False),                 # a one-state unlit scene in range
])
def test_no_modifier_where_the_colours_need_no_clamp(factory_startup, colours, state, lighting):
    s = sc.scene_from_dict(_scene(colours, state=state, lighting=lighting))
    importer.build_scene(s, method="pixel")
    assert not any(_ours(o) for o in bpy.data.objects if o.type == "MESH")
    assert not any(g.name.startswith("GL mesh") for g in bpy.data.node_groups)


def test_a_one_state_unlit_scene_out_of_range_is_clamped_too(factory_startup):
    s = sc.scene_from_dict(_scene(OUT, lighting=False))
    importer.build_scene(s, method="pixel")
    assert _ours(bpy.data.objects["q"]) and not _ours(bpy.data.objects["lit"])
    assert _error(s)[0] <= 0.05


def _set_colours(obj, colours):
    a = obj.data.attributes[stored_state.ATTR_COLOR]
    a.data.foreach_set("color", np.asarray(colours, np.float32).ravel())
    obj.data.update()


def test_an_artist_editing_the_colours_afterwards_gets_gl_result(factory_startup):
    """The clamp lives in the evaluated mesh, not in a copy written at import: the mesh keeps the
    artist's values (the export writes them unclamped), and an edit that takes a colour out of
    range adds the modifier on the live update; back in range, it goes."""
    s = sc.scene_from_dict(_scene(IN, state={"lighting": False}))
    importer.build_scene(s, method="pixel")
    q = bpy.data.objects["q"]
    assert not _ours(q)
    live_updates.refresh(bpy.context.scene, force=True)
    _set_colours(q, OUT)
    live_updates.refresh(bpy.context.scene)
    assert _ours(q)
    again = sc.scene_from_dict(exporter.export_to_dict(bpy.context.scene))
    assert np.allclose(again.objects[0].mesh().colors[:, :3], np.array(OUT)[:, :3])  # unclamped, as written
    assert _error(again)[0] <= 0.05
    edited = [[3.0, 0.4, -1.0, 1.0]] + OUT[1:]  # edited again: the modifier's clamp follows
    _set_colours(q, edited)
    live_updates.refresh(bpy.context.scene)
    assert _error(sc.scene_from_dict(exporter.export_to_dict(bpy.context.scene)))[0] <= 0.05
    _set_colours(q, IN)
    live_updates.refresh(bpy.context.scene)
    assert not _ours(q) and not colour_clamp.needs_clamp(q)
