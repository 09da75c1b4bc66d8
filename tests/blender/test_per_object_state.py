"""Per-object GL draw state in Blender (issue 8): each object keeps the state GL drew it with, as
ID properties on the object (stored_state.OBJECT_PROPS), compiled per vertex into the object's
own tree. Renders are compared with the core's reference (each object by its own state and
shade model); unlit colours are GL's clamp of glColor, worked out by hand."""
import copy

import numpy as np
import pytest

from blender_helpers import QUAD, require_bpy, scene_dict

bpy = require_bpy()

from per_draw_supported import supported_per_draw_scene  # noqa: E402
from gl_lighting.blender import stored_state  # noqa: E402
from gl_lighting.blender.nodegen import compiler, per_vertex  # noqa: E402
from gl_lighting.blender.scene_io import exact_render, exporter, importer  # noqa: E402
from gl_lighting.core import compare, render, scene as sc  # noqa: E402
from gl_lighting.core.state import GLStateError  # noqa: E402

TOLERANCE_255 = 0.5
N_SEEDS = 40


def _render_error(s, exact_coverage=True):
    blender = exact_render.render(bpy.context.scene)
    ref = render.render(s, None)
    mask = render.comparable(ref, blender.coverage, None)
    if exact_coverage:
        assert int((blender.coverage != ref.coverage).sum()) == 0
    else:  # culled neighbours: a pixel centre on the edge to a culled triangle is GL's tie rule's
        assert not (mask & (blender.coverage != ref.coverage)).any()
    return compare.compare(blender.rgba, ref.rgba, mask), mask


@pytest.mark.parametrize("seed", range(N_SEEDS))
def test_random_per_draw_scene_matches_the_reference(seed):
    d = supported_per_draw_scene(seed)
    s = sc.scene_from_dict(d)
    built = importer.build_scene(s)
    stats, mask = _render_error(s, exact_coverage=not any(s.draw_state(o).cull_face for o in s.objects))
    assert mask.sum() > 50
    assert stats.max_error_255 <= TOLERANCE_255, (seed, stats)
    # every object that draws with a state of its own carries it, and only those
    for i, (obj, bobj) in enumerate(zip(s.objects, built.objects)):
        own = {k for k in bobj.keys() if k in stored_state.OBJECT_PROPS}
        assert bool(own) == (s.draw_state(obj) != s.base_state() and _differs(s, obj)), (i, own)


def _differs(s, obj):
    a, b = s.draw_state(obj), s.base_state()
    return any(getattr(a, f) != getattr(b, f) for f in ("lighting", "shade_model", "normal_mode", "color_material",
                                                          "light_model", "front_face", "cull_face")) or \
        [sl.light.enabled for sl in a.lights] != [sl.light.enabled for sl in b.lights]


def test_the_random_scenes_exercise_mixed_states():
    """What the seeds above cover: objects of different states sharing a material, flat and
    smooth objects together, unlit objects, clockwise front faces, per-object light enables."""
    seen = set()
    for seed in range(N_SEEDS):
        s = sc.scene_from_dict(supported_per_draw_scene(seed))
        states = [s.draw_state(o) for o in s.objects]
        by_mat = {}
        for o, d in zip(s.objects, states):
            by_mat.setdefault(o.material, set()).add(repr(d))
        if any(len(v) > 1 for v in by_mat.values()):
            seen.add("shared material, different states")
        if {d.shade_model for d in states} == {"smooth", "flat"}:
            seen.add("flat and smooth")
        if any(not d.lighting for d in states):
            seen.add("unlit")
        if any(d.front_face == "cw" for d in states):
            seen.add("cw")
        if any(d.light_model.two_side for d in states) and not all(d.light_model.two_side for d in states):
            seen.add("two-sided and one-sided")
        base = [sl.light.enabled for sl in s.base_state().lights]
        if any([sl.light.enabled for sl in d.lights] != base for d in states):
            seen.add("light enables")
        if any(d.cull_face for d in states):
            seen.add("culling")
    assert seen == {"shared material, different states", "flat and smooth", "unlit", "cw",
                    "two-sided and one-sided", "light enables", "culling"}


def _two_quads(state_b, color_b=(1.0, 1.0, 1.0, 1.0)):
    d = scene_dict(version=2)
    d["objects"] = [
        {"name": "a", "mesh": copy.deepcopy(QUAD), "material": "m", "transform": [{"translate": [-1.1, 0, 0]},
                                                                                     {"scale": [0.5, 0.5, 0.5]}]},
        {"name": "b", "mesh": copy.deepcopy(QUAD), "material": "m", "transform": [{"translate": [1.1, 0, 0]},
                                                                                     {"scale": [0.5, 0.5, 0.5]}],
         "color": list(color_b), "state": state_b}]
    return d


def test_lighting_off_shows_the_current_colour_clamped():
    """glDisable(GL_LIGHTING) for one draw: its pixels are glColor clamped to [0, 1] (GL 2.1
    §2.14.8), here (1.5, -0.2, 0.4) -> (1, 0, 0.4); the other object, same material, stays lit."""
    d = _two_quads({"lighting": False}, color_b=(1.5, -0.2, 0.4, 1.0))
    s = sc.scene_from_dict(d)
    built = importer.build_scene(s)
    assert built.objects[1]["gl_lighting"] is False or built.objects[1]["gl_lighting"] == 0
    blender = exact_render.render(bpy.context.scene)
    ref = render.render(s, None)
    mask = render.comparable(ref, blender.coverage, None)
    b_pixels = blender.rgba[mask & (ref.object_id == 1)]
    assert len(b_pixels) > 50
    np.testing.assert_allclose(b_pixels[:, :3], np.tile([1.0, 0.0, 0.4], (len(b_pixels), 1)), atol=0.5 / 255)
    a_pixels = blender.rgba[mask & (ref.object_id == 0)]
    assert len(a_pixels) > 50 and np.ptp(a_pixels[:, 0]) > 0.0  # lit: not one constant colour
    assert compare.compare(blender.rgba, ref.rgba, mask).max_error_255 <= TOLERANCE_255


def test_object_state_round_trips_through_export():
    s = sc.scene_from_dict(supported_per_draw_scene(3))
    importer.build_scene(s)
    d = exporter.export_to_dict(bpy.context.scene)
    back = sc.scene_from_dict(d)
    assert len(back.objects) == len(s.objects)
    for a, b in zip(s.objects, back.objects):
        da, db = s.draw_state(a), back.draw_state(b)
        for f in ("lighting", "shade_model", "normal_mode", "color_material", "light_model", "front_face", "cull_face"):
            assert getattr(da, f) == getattr(db, f), (a.name, f)
        assert [(sl.light.index, sl.light.enabled) for sl in da.lights] == \
            [(sl.light.index, sl.light.enabled) for sl in db.lights]
    # and imported again, the exported file renders as the original's reference
    bpy.ops.wm.read_homefile(use_empty=True)
    importer.build_scene(back)
    stats, _ = _render_error(s)
    assert stats.max_error_255 <= TOLERANCE_255


def test_export_names_shared_states_once():
    d = _two_quads({"shade_model": "flat"})
    d["objects"].append(dict(copy.deepcopy(d["objects"][1]), name="c", transform=[{"translate": [0, 1.1, 0]},
                                                                                   {"scale": [0.4, 0.4, 0.4]}]))
    importer.build_scene(sc.scene_from_dict(d))
    out = exporter.export_to_dict(bpy.context.scene)
    assert out["states"] == {"s0": {"shade_model": "flat"}}
    assert [o["state"] for o in out["objects"]] == [None, "s0", "s0"]


def test_an_invalid_object_value_is_refused_naming_it_and_nothing_changes():
    importer.build_scene(sc.scene_from_dict(_two_quads({"shade_model": "flat"})))
    b = bpy.data.objects["b"]
    tree = per_vertex.our_modifier(b).node_group
    before = tree[per_vertex.MESH_KEY_PROP]
    b["gl_shade_model"] = "faceted"
    with pytest.raises(GLStateError) as e:
        compiler.compile_scene(bpy.context.scene)
    msg = str(e.value)
    assert "objects['b'].gl_shade_model" in msg and "faceted" in msg and "'smooth'" in msg and "'flat'" in msg
    assert per_vertex.our_modifier(b).node_group[per_vertex.MESH_KEY_PROP] == before
    b["gl_light7_enabled"] = True
    b["gl_shade_model"] = "flat"
    with pytest.raises(GLStateError) as e:
        compiler.compile_scene(bpy.context.scene)
    assert "gl_light7_enabled" in str(e.value) and "GL_LIGHT7" in str(e.value)


@pytest.mark.parametrize("state, transform, drawn", [
    ({"cull_face": "back"}, [], True),               # the quad faces the eye: counter-clockwise, front
    ({"cull_face": "front"}, [], False),
    ({"cull_face": "back", "front_face": "cw"}, [], False),  # counter-clockwise is now the back
    ({"cull_face": "front"}, [{"scale": [-1.0, 1.0, 1.0]}], True),  # mirrored: clockwise in the window
    ({"cull_face": "front_and_back"}, [], False),
])
def test_culling_per_object_by_hand(state, transform, drawn):
    """GL_CULL_FACE per draw: quad 'b' (normal +z, seen from the eye at z = 5) is counter-clockwise
    in the window unless mirrored; what GL culls is not drawn at all, and 'a' always is."""
    d = _two_quads(state)
    d["objects"][1]["transform"] += transform
    s = sc.scene_from_dict(d)
    importer.build_scene(s)
    blender = exact_render.render(bpy.context.scene)
    ref = render.render(s, None)
    b_pixels = int((blender.coverage & (ref.object_id != 0) & (blender.coverage)).sum())
    a_pixels = int((blender.coverage & (ref.object_id == 0)).sum())
    assert a_pixels > 200
    assert (b_pixels > 200) == drawn and (drawn or b_pixels == 0), b_pixels
    assert int((blender.coverage != ref.coverage).sum()) == 0
    stats, _ = _render_error(s)
    assert stats.max_error_255 <= TOLERANCE_255


def test_culling_per_pixel_set_after_the_import_hides_the_face():
    """b's quad faces the camera (counter-clockwise): culling its front face per pixel leaves
    nothing there (Transparent BSDF; coverage 0 as in the reference), a itself stays."""
    d = _two_quads(None)
    importer.build_scene(sc.scene_from_dict(d), method="pixel")
    bpy.data.objects["b"]["gl_cull_face"] = "front"
    compiler.compile_scene(bpy.context.scene)
    d["objects"][1]["state"] = {"cull_face": "front"}
    s = sc.scene_from_dict(d)
    blender = exact_render.render(bpy.context.scene)
    ref = render.render(s, "pixel")
    assert int((blender.coverage != ref.coverage).sum()) == 0
    assert (ref.object_id == 1).sum() == 0 and (ref.object_id == 0).sum() > 50
    mask = render.comparable(ref, blender.coverage, "pixel")
    assert compare.compare(blender.rgba, ref.rgba, mask).max_error_255 <= TOLERANCE_255


def test_per_pixel_an_object_state_set_after_the_import_is_compiled():
    """Lit per pixel, b's own two-sided lighting: the material selects b's group by its
    gl_pixel_state (test_pixel_draw_states.py), and the render is the reference's."""
    d = _two_quads(None)
    importer.build_scene(sc.scene_from_dict(d), method="pixel")
    bpy.data.objects["b"]["gl_two_side"] = True
    compiler.compile_scene(bpy.context.scene)
    d["objects"][1]["state"] = {"light_model": {"two_side": True}}
    s = sc.scene_from_dict(d)
    blender = exact_render.render(bpy.context.scene)
    ref = render.render(s, "pixel")
    mask = render.comparable(ref, blender.coverage, "pixel")
    assert (mask & (ref.object_id == 1)).sum() > 50
    assert compare.compare(blender.rgba, ref.rgba, mask).max_error_255 <= TOLERANCE_255


def _gl_groups():
    return sorted(g.name for g in bpy.data.node_groups if stored_state.is_own(g, "lighting"))


@pytest.mark.parametrize("n", [10, 40])
def test_groups_depend_on_the_distinct_states_not_on_the_objects(n):
    """n objects of one material in 3 states (smooth, flat, unlit): 3 geometry groups (one per
    key) and 1 shade group (the material's, shared), however many objects."""
    states = [None, {"shade_model": "flat"}, {"lighting": False}]
    d = scene_dict(version=2)
    d["objects"] = [{"name": f"o{k}", "mesh": copy.deepcopy(QUAD), "material": "m", "state": states[k % 3],
                     "transform": [{"translate": [(k % 8) * 0.3 - 1.0, (k // 8) * 0.3 - 1.0, 0]},
                                   {"scale": [0.1, 0.1, 0.1]}]} for k in range(n)]
    importer.build_scene(sc.scene_from_dict(d))
    groups = _gl_groups()
    mesh = [g for g in groups if g.startswith("GL mesh ")]
    shade = [g for g in groups if g.endswith(" shade")]
    assert len(mesh) == 3 and len(shade) == 1, groups
    assert any(" flat " in g for g in mesh) and any("unlit" in g for g in mesh)


def test_check_compares_each_object_by_its_own_state(tmp_path):
    """`python -m gl_lighting check` of a per-draw scene: the reference lights and rasterises each
    object with its own state; the report lists each object's state."""
    import json

    from gl_lighting import checker

    d = _two_quads({"shade_model": "flat", "light_model": {"two_side": True}})
    path = tmp_path / "per_draw.json"
    path.write_text(json.dumps(d))
    res = checker.check(str(path), str(tmp_path / "out"))
    assert res.ok, res.report["overall"]
    objects = res.report["objects"]
    assert objects["a"]["draw_state"]["shade_model"] == "smooth" and not objects["a"]["draw_state"]["two_side"]
    assert objects["b"]["draw_state"]["shade_model"] == "flat" and objects["b"]["draw_state"]["two_side"]
    assert objects["a"]["pixels"] > 50 and objects["b"]["pixels"] > 50
    assert res.report["overall"]["max_error_255"] <= TOLERANCE_255


@pytest.mark.parametrize("seed", range(5))
def test_random_per_draw_scene_in_eevee(seed):
    """EEVEE, the second engine, within its own tolerance (1/255)."""
    s = sc.scene_from_dict(supported_per_draw_scene(seed))
    importer.build_scene(s)
    e = exact_render.render(bpy.context.scene, engine="eevee")
    ref = render.render(s, None)
    stats = compare.compare(e.rgba, ref.rgba, render.comparable(ref, e.coverage, None))
    assert stats.max_error_255 <= 1.0, (seed, stats)
