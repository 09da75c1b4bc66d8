"""Per-object draw state lit per pixel (issue 8; the labelled deviation, docs/blender-mapping.md
"Per-object draw state per pixel"): a material worn by objects of different draw states holds
one lighting group node per distinct (key, placements, own ambient) and selects the object's by
its gl_pixel_state, read by an Attribute node of type Object. Imported into the factory startup
file and rendered in Cycles (1 sample, exact), compared with the core reference lit per pixel,
each object by its own resolved state."""
import copy
import json

import numpy as np
import pytest

from blender_helpers import QUAD, rendered_before_and_after_reopening_without_the_add_on, require_bpy, scene_dict

bpy = require_bpy()

from per_draw_supported import full_per_draw_scene  # noqa: E402
from gl_lighting.blender import stored_state  # noqa: E402
from gl_lighting.blender.editing import apply_remove  # noqa: E402
from gl_lighting.blender.nodegen import compiler, pixel_variants  # noqa: E402
from gl_lighting.blender.scene_io import exact_render, exporter, importer  # noqa: E402
from gl_lighting.core import compare, render, scene as sc  # noqa: E402
from gl_lighting.core.state import GLStateError  # noqa: E402

TOLERANCE_255 = 0.5
N_SEEDS = 40  # issue 8: at least 40 random per-draw scenes through Blender, every method


def _render_error(s):
    if "Cube" in bpy.data.objects:  # the factory file's own mesh stays, unrendered, as a user would hide it
        bpy.data.objects["Cube"].hide_render = True
    blender = exact_render.render(bpy.context.scene)
    ref = render.render(s, "pixel")
    mask = render.comparable(ref, blender.coverage, "pixel")
    assert int((blender.coverage != ref.coverage).sum()) == 0
    return compare.compare(blender.rgba, ref.rgba, mask), mask, blender


@pytest.mark.parametrize("seed", range(N_SEEDS))
def test_random_per_draw_scenes_lit_per_pixel_match_the_reference(factory_startup, seed):
    s = sc.scene_from_dict(full_per_draw_scene(seed))
    importer.build_scene(s, method="pixel")
    stats, mask, _ = _render_error(s)
    assert mask.sum() > 50
    assert stats.max_error_255 <= TOLERANCE_255, (seed, stats)


def test_the_random_scenes_exercise_materials_of_several_states_and_placements():
    """What the seeds above cover, from the scene files alone: a material worn in several states,
    lighting off beside lit, placements, clockwise fronts, an object's own ambient, culling,
    glMaterial per vertex."""
    seen = set()
    for seed in range(N_SEEDS):
        s = sc.scene_from_dict(full_per_draw_scene(seed))
        by_mat = {}
        for o in s.objects:
            d = s.draw_state(o)
            by_mat.setdefault(o.material, set()).add(repr(d))
            seen.add("unlit") if not d.lighting else None
            seen.add("cull") if d.cull_face else None
            seen.add("glMaterial per vertex") if o.mesh().vertex_materials else None
            seen.add("cw") if d.front_face == "cw" and d.light_model.two_side and d.lighting else None
            seen.add("ambient") if d.light_model.ambient != s.base_state().light_model.ambient else None
            seen.add("placement") if [repr(sl) for sl in d.lights if sl.light.enabled] != [
                repr(sl) for sl in s.base_state().lights if sl.light.enabled] else None
        if any(len(v) > 1 for v in by_mat.values()):
            seen.add("shared")
    assert seen >= {"shared", "unlit", "cw", "ambient", "placement", "cull", "glMaterial per vertex"}, seen


def _quads(states):
    d = scene_dict(version=2)
    d["viewport"] = [160, 160]
    d["objects"] = [{"name": f"o{k}", "mesh": copy.deepcopy(QUAD), "material": "m", "state": st,
                     "color": [0.2, 0.7, 0.4, 1.0],
                     "transform": [{"translate": [(k % 6) * 0.45 - 1.1, (k // 6) * 0.45 - 1.1, 0]},
                                   {"rotate": [25.0 * (k % 3) - 20.0, 1.0, 0.3, 0.0]}, {"scale": [0.2, 0.2, 0.2]}]}
                    for k, st in enumerate(states)]
    return d


STATES = [None, {"light_model": {"two_side": True}, "front_face": "cw"}, {"lighting": False},
          {"normal_mode": "normalize", "light_model": {"ambient": [0.6, 0.1, 0.1, 1.0]}}, {"cull_face": "front"}]


def _material_nodes():
    return len(bpy.data.materials["m"].node_tree.nodes)


def _lighting_groups():
    return sorted(g.name for g in bpy.data.node_groups if stored_state.is_own(g, "lighting"))


@pytest.mark.parametrize("n", [5, 25])
def test_each_state_renders_as_gl_and_nodes_grow_with_the_states_not_the_objects(factory_startup, n):
    states = [STATES[k % 5] for k in range(n)]
    s = sc.scene_from_dict(_quads(states))
    importer.build_scene(s, method="pixel")
    stats, mask, blender = _render_error(s)
    assert mask.sum() > 100 and stats.max_error_255 <= TOLERANCE_255, stats
    mat = bpy.data.materials["m"]
    assert len(json.loads(mat[pixel_variants.VARIANTS_PROP])) == 5
    # 5 group nodes + rig + state + ambient + 4 × (Compare + Mix + culled Mix) + Transparent and
    # Mix Shader (culling) + Emission + Output, however many objects
    assert _material_nodes() == 5 + 1 + 1 + 1 + 4 * 3 + 2 + 2
    assert len(_lighting_groups()) == 5
    assert sorted({o["gl_pixel_state"] for o in bpy.data.objects if "gl_pixel_state" in o}) == [0, 1, 2, 3, 4]
    ref = render.render(s, "pixel")
    for k in range(4):  # every state really shows in the image
        assert (mask & (ref.object_id == k)).sum() > 5
    assert (ref.object_id == 4).sum() == 0  # the culled quad faces the camera: nothing of it


def test_a_one_state_scene_lit_per_pixel_is_as_before(factory_startup):
    importer.build_scene(sc.scene_from_dict(_quads([None, None])), method="pixel")
    assert _material_nodes() == 4 and pixel_variants.VARIANTS_PROP not in bpy.data.materials["m"]
    assert not any("gl_pixel_state" in o for o in bpy.data.objects)


def test_a_state_shared_by_every_object_needs_no_selection(factory_startup):
    s = sc.scene_from_dict(_quads([{"normal_mode": "normalize"}] * 3))
    importer.build_scene(s, method="pixel")
    assert _material_nodes() == 4 and not any("gl_pixel_state" in o for o in bpy.data.objects)
    stats, _, _ = _render_error(s)
    assert stats.max_error_255 <= TOLERANCE_255


@pytest.mark.parametrize("cull, front_face, shown", [
    ("back", "ccw", "near"), ("front", "ccw", "far"), ("front", "cw", "near"), ("front_and_back", "ccw", "far")])
def test_a_culled_face_writes_nothing_and_what_is_behind_shows(factory_startup, cull, front_face, shown):
    """A near quad facing the camera (counter-clockwise in the window) over a far one: culled,
    it writes neither colour nor depth (GL 2.1 §2.14.1 / §3.5.1), so the far quad shows through."""
    d = _quads([{"cull_face": cull, "front_face": front_face}, {"lighting": False}])
    d["objects"][0]["transform"] = [{"translate": [0.0, 0.0, 1.0]}, {"scale": [0.5, 0.5, 0.5]}]
    d["objects"][1]["transform"] = [{"translate": [0.0, 0.0, -1.0]}, {"scale": [0.9, 0.9, 0.9]}]
    s = sc.scene_from_dict(d)
    importer.build_scene(s, method="pixel")
    stats, mask, blender = _render_error(s)
    assert stats.max_error_255 <= TOLERANCE_255, stats
    ref = render.render(s, "pixel")
    centre = ref.object_id[80, 80]
    assert centre == (0 if shown == "near" else 1)
    assert (mask & (ref.object_id == 1)).sum() > 100


def test_transparent_bounces_are_raised_only_as_needed(factory_startup):
    """Five culled quads stacked before an unlit one: a camera ray crosses five transparent faces
    (exact_render.transparent_layers counts two per culling object); a scene's higher setting is
    kept, and per vertex nothing changes."""
    d = _quads([{"cull_face": "back", "front_face": "cw"}] * 5 + [{"lighting": False}])
    for k, o in enumerate(d["objects"]):
        o["transform"] = [{"translate": [0.0, 0.0, 1.0 - 0.3 * k]}, {"scale": [0.6, 0.6, 0.6]}]
    s = sc.scene_from_dict(d)
    importer.build_scene(s, method="pixel")
    bpy.context.scene.cycles.transparent_max_bounces = 2
    stats, mask, blender = _render_error(s)
    assert bpy.context.scene.cycles.transparent_max_bounces == 10
    assert stats.max_error_255 <= TOLERANCE_255 and (mask & (render.render(s, "pixel").object_id == 5)).sum() > 100
    bpy.context.scene.cycles.transparent_max_bounces = 64
    exact_render.render(bpy.context.scene)
    assert bpy.context.scene.cycles.transparent_max_bounces == 64


def test_export_and_reimport_keep_each_state(factory_startup):
    s = sc.scene_from_dict(_quads(STATES))
    importer.build_scene(s, method="pixel")
    bpy.data.objects["Cube"].hide_render = True
    first = exact_render.render(bpy.context.scene).rgba
    again = sc.scene_from_dict(exporter.export_to_dict(bpy.context.scene))
    assert [again.draw_state(o).light_model for o in again.objects] == [s.draw_state(o).light_model
                                                                       for o in s.objects]
    assert [(again.draw_state(o).lighting, again.draw_state(o).normal_mode, again.draw_state(o).front_face)
            for o in again.objects] == [(s.draw_state(o).lighting, s.draw_state(o).normal_mode,
                                         s.draw_state(o).front_face) for o in s.objects]
    bpy.ops.wm.read_homefile(use_factory_startup=True)
    importer.build_scene(again, method="pixel")
    bpy.data.objects["Cube"].hide_render = True
    assert np.abs(exact_render.render(bpy.context.scene).rgba - first).max() * 255 < 0.05


def test_a_saved_file_renders_the_same_without_the_add_on(factory_startup, tmp_path):
    before, after = rendered_before_and_after_reopening_without_the_add_on(
        tmp_path, lambda: importer.build_scene(sc.scene_from_dict(_quads(STATES)), method="pixel"))
    assert np.array_equal(after, before) and (after[..., 3] > 0).sum() > 100
    bpy.data.objects["o3"]["gl_ambient"] = [0.0, 0.0, 0.9, 1.0]  # the Attribute node reads it, no add-on
    bpy.data.objects["o3"].update_tag()
    assert np.abs(exact_render.render(bpy.context.scene).rgba - before).max() > 0.01


def _snapshot():
    return ({g.name: len(g.nodes) for g in bpy.data.node_groups},
            {m.name: sorted(n.name for n in m.node_tree.nodes) for m in bpy.data.materials if m.node_tree},
            {o.name: {k: _plain(o[k]) for k in o.keys() if k.startswith("gl_")} for o in bpy.data.objects})


def _plain(v):
    return v.to_list() if hasattr(v, "to_list") else v.name if hasattr(v, "name") else v


@pytest.mark.parametrize("name, value, rule", [
    ("gl_normal_mode", "norm", "must be one of 'none', 'rescale', 'normalize'"),
    ("gl_two_side", "yes", "must be true or false"),
    ("gl_light7_enabled", True, "the scene has no GL_LIGHT7"),
])
def test_a_bad_object_state_is_refused_by_path_and_nothing_is_written(factory_startup, name, value, rule):
    importer.build_scene(sc.scene_from_dict(_quads(STATES)), method="pixel")
    obj = bpy.data.objects["o1"]
    obj[name] = value
    before = _snapshot()
    with pytest.raises(GLStateError) as e:
        compiler.compile_scene(bpy.context.scene)
    assert e.value.path == f"objects['o1'].{name}" and rule in str(e.value), str(e.value)
    assert _snapshot() == before


def test_per_vertex_material_per_pixel_is_interpolated_as_gl(factory_startup):
    """Two quads of one material, one with glMaterial per vertex (its corners' diffuse and
    shininess): its group node reads the mesh attributes, the other's the material's drivers;
    both as the reference, which interpolates the values per fragment; the values show."""
    d = _quads([None, None])
    d["normal_mode"] = "normalize"  # the quads are scaled: unit normals keep the colours below saturation
    d["objects"][1]["mesh"] = copy.deepcopy(QUAD)
    d["objects"][1]["mesh"]["inline"]["materials"] = {"front": {
        "diffuse": [[0.9, 0.1, 0.1, 1.0], [0.1, 0.9, 0.1, 1.0], [0.1, 0.1, 0.9, 1.0], [0.9, 0.9, 0.1, 1.0]],
        "shininess": [1.0, 10.0, 40.0, 60.0]}}
    s = sc.scene_from_dict(d)
    importer.build_scene(s, method="pixel")
    stats, mask, _ = _render_error(s)
    assert stats.max_error_255 <= TOLERANCE_255, stats
    plain = copy.deepcopy(d)
    del plain["objects"][1]["mesh"]["inline"]["materials"]
    ref, without = render.render(s, "pixel"), render.render(sc.scene_from_dict(plain), "pixel")
    mine = mask & (ref.object_id == 1)
    assert mine.sum() > 50 and np.abs(ref.rgba - without.rgba)[mine][:, :3].max() * 255 > 20
    names = sorted(n.attribute_name for n in bpy.data.materials["m"].node_tree.nodes
                   if n.bl_idname == "ShaderNodeAttribute" and n.attribute_type == "GEOMETRY")
    assert names == ["gl_vertex_front_diffuse", "gl_vertex_front_shininess"]


def test_remove_gives_the_user_material_back_and_clears_the_state_numbers(factory_startup):
    mat = bpy.data.materials["Material"]  # the factory Cube's, with its Principled BSDF
    user = sorted(n.name for n in mat.node_tree.nodes)
    importer.build_scene(sc.scene_from_dict(_quads(STATES)), method="pixel")
    for o in bpy.data.objects:
        if o.type == "MESH" and o.name.startswith("o"):
            o.material_slots[0].material = mat
    stored_state.write_material(mat, stored_state.read_material(bpy.data.materials["m"]))
    compiler.compile_scene(bpy.context.scene)
    assert pixel_variants.VARIANTS_PROP in mat and "GL lighting 3" in mat.node_tree.nodes
    assert user[0] in mat.node_tree.nodes  # kept aside, not deleted
    apply_remove.remove(bpy.context.scene, [mat])
    assert sorted(n.name for n in mat.node_tree.nodes) == user
    assert pixel_variants.VARIANTS_PROP not in mat
    assert not any("gl_pixel_state" in o for o in bpy.data.objects if o.material_slots
                   and o.material_slots[0].material == mat)


def test_a_state_set_in_the_ui_then_undone(factory_startup, addon):
    importer.build_scene(sc.scene_from_dict(_quads([None, None])), method="pixel")
    bpy.ops.ed.undo_push(message="imported")
    before = _snapshot()
    bpy.data.objects["o1"]["gl_lighting"] = False
    assert bpy.ops.gl_lighting.compile() == {"FINISHED"}
    assert pixel_variants.VARIANTS_PROP in bpy.data.materials["m"] and _material_nodes() > 4
    bpy.ops.ed.undo_push(message="unlit o1")
    bpy.ops.ed.undo()
    assert _snapshot() == before and _material_nodes() == 4


def test_switching_the_method_rewires_and_clears_the_state_numbers(factory_startup):
    s = sc.scene_from_dict(_quads(STATES))
    built = importer.build_scene(s, method="pixel")
    scene = built.scene
    scene["gl_method"] = "vertex"
    compiler.compile_scene(scene)
    assert pixel_variants.VARIANTS_PROP not in bpy.data.materials["m"] and _material_nodes() == 3  # the shade group
    assert not any("gl_pixel_state" in o for o in bpy.data.objects)
    scene["gl_method"] = "pixel"
    compiler.compile_scene(scene)
    assert len(json.loads(bpy.data.materials["m"][pixel_variants.VARIANTS_PROP])) == 5
    stats, mask, _ = _render_error(s)
    assert mask.sum() > 100 and stats.max_error_255 <= TOLERANCE_255, stats
