"""A light re-specified between draws (GL 2.1 §2.14.1: glLight(GL_POSITION / GL_SPOT_DIRECTION)
is stored in eye coordinates under the modelview of the call, so two groups of objects can see
one GL_LIGHTi in two places) and a light only some draws have, in Blender: a placement is a
second GL light object of that gl_index, which the objects drawn after the re-specification
point at (gl_light<i>_placement). Imported into the factory startup file, rendered in Cycles
and compared with the reference, which lights each object with its own resolved state; moving
or animating a placement is live; export writes it back; bad values are refused by path."""
import copy

import numpy as np
import pytest

from blender_helpers import (against_reference, rendered_before_and_after_reopening_without_the_add_on,
                             require_bpy, scene_dict)

bpy = require_bpy()

from per_draw_supported import per_draw_scene_with_lights  # noqa: E402
from gl_lighting.blender import stored_state  # noqa: E402
from gl_lighting.blender.nodegen import compiler  # noqa: E402
from gl_lighting.blender.scene_io import exact_render, exporter, importer  # noqa: E402
from gl_lighting.blender.scene_io.space_mapping import UnsupportedError  # noqa: E402
from gl_lighting.core import compare, render, scene as sc  # noqa: E402
from gl_lighting.core.state import GLStateError  # noqa: E402

TOLERANCE_255 = 0.5

MOVED_0 = {"0": {"transform": [{"rotate": [60.0, 0.0, 1.0, 0.0]}]}}
EYE_0 = {"0": {"specified_in": "eye", "position": [0.0, 0.0, 1.0, 0.0]}}
COLOURED_1 = {"1": {"diffuse": [0.1, 0.9, 0.1, 1.0]}}
SPOT_1 = {"1": {"spot_direction": [-1.0, -0.5, -2.0], "spot_cutoff": 70.0, "transform": [{"translate": [0.5, 0, 0]}]}}
AIMED_1_DIRECTIONAL = {"1": {"position": [0.0, 1.0, 1.0, 0.0]}}  # another structure: another key
ONLY_2 = {"2": {"enabled": True, "diffuse": [0.5, 0.4, 0.3, 1.0], "position": [0.0, 3.0, 1.0, 1.0]}}


def _two_balls(lights, n_placed=1):
    """The helpers' ball drawn as the top level says, then n_placed balls drawn after `lights`."""
    d = scene_dict(version=2)
    d["objects"][0]["transform"] = [{"translate": [-1.0, 0.0, 0.0]}] + d["objects"][0]["transform"]
    for k in range(n_placed):
        d["objects"].append({"name": f"placed{k}", "mesh": {"sphere": {"radius": 0.6, "slices": 12, "stacks": 8}},
                             "material": "m", "transform": [{"translate": [1.1, 0.8 - 0.9 * k, 0.6]}],
                             "state": {"lights": copy.deepcopy(lights)}})
    return d


def _render(s):
    for name in ("Cube",):  # the factory file's own mesh stays, unrendered, as a user would hide it
        if name in bpy.data.objects:
            bpy.data.objects[name].hide_render = True
    blender = exact_render.render(bpy.context.scene)
    ref = render.render(s, None)
    mask = render.comparable(ref, blender.coverage, None)
    assert int((blender.coverage != ref.coverage).sum()) == 0
    return blender, ref, mask


def _without_override(d):
    d = copy.deepcopy(d)
    for o in d["objects"]:
        o.pop("state", None)
    return sc.scene_from_dict(d)


@pytest.mark.parametrize("lights", [MOVED_0, EYE_0, COLOURED_1, SPOT_1, AIMED_1_DIRECTIONAL],
                         ids=["moved", "eye", "coloured", "spot", "directional"])
def test_a_light_re_specified_between_draws_renders_as_gl(factory_startup, lights):
    d = _two_balls(lights)
    s = sc.scene_from_dict(d)
    built = importer.build_scene(s)
    (index,) = (int(k) for k in lights)
    placement = built.objects[1][f"gl_light{index}_placement"]
    assert stored_state.is_light_placement(placement) and placement["gl_index"] == index
    assert [l.obj.name for l in stored_state.scene_lights(built.scene)] == ["GL_LIGHT0", "GL_LIGHT1"]
    assert f"gl_light{index}_placement" not in built.objects[0]
    blender, ref, mask = _render(s)
    stats = compare.compare(blender.rgba, ref.rgba, mask)
    assert mask.sum() > 1000 and stats.max_error_255 <= TOLERANCE_255, stats
    # the placement matters: lit by the top-level light alone, the placed ball would differ
    plain = render.render(_without_override(d), None)
    assert np.abs(plain.rgba - ref.rgba)[mask].max() * 255 > 5


def test_a_light_only_some_draws_have(factory_startup):
    d = _two_balls(ONLY_2)
    s = sc.scene_from_dict(d)
    built = importer.build_scene(s)
    light2 = next(l for l in stored_state.scene_lights(built.scene) if l.index == 2)
    assert not light2.enabled  # GL's initial state for an unlisted light: glLight does not enable
    assert bool(built.objects[1]["gl_light2_enabled"]) and "gl_light2_enabled" not in built.objects[0]
    blender, ref, mask = _render(s)
    stats = compare.compare(blender.rgba, ref.rgba, mask)
    assert stats.max_error_255 <= TOLERANCE_255, stats
    assert np.abs(render.render(_without_override(d), None).rgba - ref.rgba)[mask].max() * 255 > 5


def test_a_light_only_some_draws_have_seen_in_two_places(factory_startup):
    """Two draws enable GL_LIGHT2, the second after moving it: the scene light has the first's
    values (disabled), the second draw a placement."""
    d = _two_balls(ONLY_2, n_placed=2)
    d["objects"][2]["state"]["lights"]["2"]["position"] = [2.0, -2.0, 2.0, 1.0]
    s = sc.scene_from_dict(d)
    built = importer.build_scene(s)
    assert "gl_light2_placement" not in built.objects[1] and "gl_light2_placement" in built.objects[2]
    blender, ref, mask = _render(s)
    assert compare.compare(blender.rgba, ref.rgba, mask).max_error_255 <= TOLERANCE_255


def _groups():
    return sorted(g.name for g in bpy.data.node_groups if stored_state.is_own(g, "lighting"))


def _rig_nodes():
    return sum(len(g.nodes) for g in bpy.data.node_groups if stored_state.is_own(g, "rig"))


def test_nodes_depend_on_the_states_and_placements_not_on_the_objects(factory_startup):
    importer.build_scene(sc.scene_from_dict(_two_balls(MOVED_0, n_placed=1)))
    one = (_groups(), _rig_nodes())
    bpy.ops.wm.read_homefile(use_factory_startup=True)
    built = importer.build_scene(sc.scene_from_dict(_two_balls(MOVED_0, n_placed=6)))
    assert (_groups(), _rig_nodes()) == one
    assert len(built.placements) == 1  # six draws seeing the light alike share one placement
    # the placement adds its light's outputs to the rig, once: a scene without it has fewer
    bpy.ops.wm.read_homefile(use_factory_startup=True)
    importer.build_scene(sc.scene_from_dict(_two_balls({"1": {"enabled": False}}, n_placed=1)))
    assert _rig_nodes() < one[1]


def _exported_reference(scene):
    s = sc.scene_from_dict(exporter.export_to_dict(scene))
    return s, render.render(s, None)


def test_moving_and_animating_a_placement_is_live(factory_startup):
    d = _two_balls(MOVED_0)
    built = importer.build_scene(sc.scene_from_dict(d))
    bpy.data.objects["Cube"].hide_render = True
    placement = built.objects[1]["gl_light0_placement"]
    before = exact_render.render(built.scene).rgba
    groups = _groups()
    unmoved, _ref = _exported_reference(built.scene)
    placement.rotation_euler.rotate_axis("X", 0.6)  # moved: no recompile, the rig's drivers read it
    bpy.context.view_layer.update()
    moved = exact_render.render(built.scene)
    assert _groups() == groups
    s, ref = _exported_reference(built.scene)
    mask = render.comparable(ref, moved.coverage, None)
    assert compare.compare(moved.rgba, ref.rgba, mask).max_error_255 <= TOLERANCE_255
    assert np.abs(moved.rgba - before)[..., :3].max() * 255 > 5
    assert s.lights[0].light.position == pytest.approx(unmoved.lights[0].light.position)  # the scene's stays
    # animated: a key at frame 1 and another at frame 10
    built.scene.frame_set(1)
    placement.keyframe_insert("rotation_euler", frame=1)
    placement.rotation_euler.rotate_axis("Y", -0.8)
    placement.keyframe_insert("rotation_euler", frame=10)
    built.scene.frame_set(10)
    at_10 = exact_render.render(built.scene)
    _s, ref10 = _exported_reference(built.scene)
    mask = render.comparable(ref10, at_10.coverage, None)
    assert compare.compare(at_10.rgba, ref10.rgba, mask).max_error_255 <= TOLERANCE_255
    assert np.abs(at_10.rgba - moved.rgba)[..., :3].max() * 255 > 5


def test_export_writes_the_placement_and_reimports_it(factory_startup):
    d = _two_balls(SPOT_1, n_placed=2)
    s = sc.scene_from_dict(d)
    importer.build_scene(s)
    bpy.data.objects["Cube"].hide_render = True
    first = exact_render.render(bpy.context.scene).rgba
    out = exporter.export_to_dict(bpy.context.scene)
    states = [o.get("state") for o in out["objects"]]
    assert states[0] is None and states[1] == states[2] and len(out["states"]) == 1  # shared, named
    entry = out["states"][states[1]]["lights"]["1"]
    assert entry["spot_cutoff"] == 70.0 and entry["specified_in"] == "world" and entry["transform"] == []
    again = sc.scene_from_dict(out)
    assert render.render(again, None).rgba == pytest.approx(render.render(s, None).rgba, abs=1e-4)
    bpy.ops.wm.read_homefile(use_factory_startup=True)
    built = importer.build_scene(again)
    assert len(built.placements) == 1
    bpy.data.objects["Cube"].hide_render = True
    assert np.abs(exact_render.render(bpy.context.scene).rgba - first).max() * 255 < 0.05


def test_a_saved_file_renders_the_same_without_the_add_on(factory_startup, tmp_path):
    before, after = rendered_before_and_after_reopening_without_the_add_on(
        tmp_path, lambda: importer.build_scene(sc.scene_from_dict(_two_balls(MOVED_0))))
    assert np.array_equal(after, before)
    placement = bpy.data.objects["placed0"]["gl_light0_placement"]
    placement.rotation_euler.rotate_axis("X", 0.6)  # still live without the add-on: the rig's drivers read it
    bpy.context.view_layer.update()
    assert np.abs(exact_render.render(bpy.context.scene).rgba - before).max() > 0.01


def _snapshot():
    return {g.name: len(g.nodes) for g in bpy.data.node_groups}, {
        m.name: len(m.node_tree.nodes) for m in bpy.data.materials if m.node_tree}, {
        o.name: [(m.name, m.node_group and m.node_group.name) for m in o.modifiers] for o in bpy.data.objects}


@pytest.mark.parametrize("bad, message", [
    (lambda: bpy.data.objects["Cube"], "must be a placement of GL_LIGHT0"),
    (lambda: bpy.data.objects["GL_LIGHT0"], "must be a placement of GL_LIGHT0"),
    (lambda: "GL_LIGHT0 placement", "must be a placement of GL_LIGHT0"),
    (lambda: bpy.data.objects["GL_LIGHT1 placement"], "is a placement of GL_LIGHT1, not of GL_LIGHT0"),
])
def test_a_bad_placement_is_refused_by_path_and_nothing_is_written(factory_startup, bad, message):
    d = _two_balls(MOVED_0)
    d["objects"].append(copy.deepcopy(d["objects"][1]))
    d["objects"][2].update(name="placed1", state={"lights": COLOURED_1})
    built = importer.build_scene(sc.scene_from_dict(d))
    before = _snapshot()
    built.objects[1]["gl_light0_placement"] = bad()
    with pytest.raises(GLStateError) as e:
        compiler.compile_scene(built.scene)
    assert e.value.path == "objects['placed0'].gl_light0_placement" and message in str(e.value)
    assert _snapshot() == before


def test_a_deleted_placement_is_refused_by_path(factory_startup):
    built = importer.build_scene(sc.scene_from_dict(_two_balls(MOVED_0)))
    bpy.data.objects.remove(built.objects[1]["gl_light0_placement"])
    with pytest.raises(GLStateError) as e:
        compiler.compile_scene(built.scene)
    assert e.value.path == "objects['placed0'].gl_light0_placement"


@pytest.mark.parametrize("lights", [MOVED_0, SPOT_1, AIMED_1_DIRECTIONAL], ids=["moved", "spot", "directional"])
def test_placements_lit_per_pixel_render_as_gl(factory_startup, lights):
    """Per pixel the material's group node of the placed balls reads the placement's rig outputs."""
    s = sc.scene_from_dict(_two_balls(lights, n_placed=2))
    importer.build_scene(s, method="pixel")
    bpy.data.objects["Cube"].hide_render = True
    blender = exact_render.render(bpy.context.scene)
    ref = render.render(s, "pixel")
    mask = render.comparable(ref, blender.coverage, "pixel")
    assert compare.compare(blender.rgba, ref.rgba, mask).max_error_255 <= TOLERANCE_255
    unplaced = render.render(_without_override(_two_balls(lights, n_placed=2)), "pixel")
    placed = mask & (ref.object_id > 0)
    assert np.abs(unplaced.rgba - ref.rgba)[placed][:, :3].max() * 255 > 5  # the placement shows


def test_a_draw_light_under_a_singular_modelview_is_refused_by_path(factory_startup):
    d = _two_balls({"0": {"transform": [{"scale": [0.0, 0.0, 0.0]}], "position": [1.0, 1.0, 1.0, 0.0]}})
    before = {k: len(getattr(bpy.data, k)) for k in ("objects", "meshes", "materials", "lights")}
    with pytest.raises(UnsupportedError) as e:
        importer.build_scene(sc.scene_from_dict(d))
    assert e.value.path == "objects[1].state.lights.0.transform"
    assert before == {k: len(getattr(bpy.data, k)) for k in before}


N_SEEDS = 40


@pytest.mark.parametrize("seed", range(N_SEEDS))
def test_random_per_draw_scenes_with_light_overrides_match_the_reference(seed):
    mask, stats = against_reference(sc.scene_from_dict(per_draw_scene_with_lights(seed)))
    assert mask.sum() > 50 and stats.max_error_255 <= TOLERANCE_255, (seed, stats)


def test_the_random_scenes_exercise_placements_and_draw_only_lights():
    placed = only = 0
    for seed in range(N_SEEDS):
        s = sc.scene_from_dict(per_draw_scene_with_lights(seed))
        top = {sl.light.index: sl for sl in s.lights}
        for o in s.objects:
            for sl in s.draw_state(o).lights:
                t = top.get(sl.light.index)
                only += t is None and sl.light.enabled
                placed += t is not None and sl.light.enabled and (sl.transform, sl.specified_in, sl.light.diffuse) != (
                    t.transform, t.specified_in, t.light.diffuse)
    assert placed >= 10 and only >= 5, (placed, only)


def test_a_placement_switched_off_switches_its_draws_off(factory_startup):
    """The placement's own enable (its Light tab header) is the enable of the draws seeing it,
    unless an object has its own: rendered, and exported as each draw's `enabled`."""
    built = importer.build_scene(sc.scene_from_dict(_two_balls(MOVED_0, n_placed=2)))
    bpy.data.objects["Cube"].hide_render = True
    placement = built.objects[1]["gl_light0_placement"]
    built.objects[2]["gl_light0_enabled"] = True
    stored_state.write_light_value(placement, "gl_enabled", False)
    compiler.compile_scene(built.scene)
    out = exporter.export_to_dict(built.scene)
    states = [out["states"][o["state"]] if isinstance(o.get("state"), str) else o.get("state") for o in out["objects"]]
    assert states[0] is None
    assert states[1]["lights"]["0"]["enabled"] is False and states[2]["lights"]["0"]["enabled"] is True
    s = sc.scene_from_dict(out)
    blender, ref, mask = _render(s)
    assert compare.compare(blender.rgba, ref.rgba, mask).max_error_255 <= TOLERANCE_255


def test_a_remapped_light_keeps_its_placements(factory_startup):
    """Imported beside a file's own GL_LIGHT0 and GL_LIGHT1 with Next Free Index: the file's
    GL_LIGHT0 becomes GL_LIGHT2, its placement too, and the object points at it by that index."""
    from gl_lighting.blender.scene_io.import_plan import ImportOptions

    importer.build_scene(sc.scene_from_dict(scene_dict()))
    d = _two_balls(MOVED_0)
    built = importer.build_scene(sc.scene_from_dict(d), options=ImportOptions(light_clash="REMAP"))
    assert built.remapped == {0: 2, 1: 3}
    placed = built.objects[1]
    assert "gl_light0_placement" not in placed and placed["gl_light2_placement"]["gl_index"] == 2
    assert [l.index for l in stored_state.scene_lights(built.scene)] == [0, 1, 2, 3]
