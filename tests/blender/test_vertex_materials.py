"""glMaterial per vertex in Blender (a scene file's inline `materials`, core/meshes.py): the mesh
carries each changed face and channel as a POINT attribute (gl_vertex_<face>_<channel>), and the
object's GL tree feeds its group's material input from it instead of the material's constant.
Imported into the factory startup file, rendered in Cycles against the reference (which lights
every vertex with its own glMaterial) and against Mesa; exported back; refused per pixel and
for attributes of the wrong kind; a scene without them keeps its nodes."""
import copy

import numpy as np
import pytest

from blender_helpers import (QUAD, against_reference, rendered_before_and_after_reopening_without_the_add_on,
                             require_bpy, scene_dict)

bpy = require_bpy()

from per_draw_supported import full_per_draw_scene  # noqa: E402
from test_per_draw_mesa import compare_with_mesa  # noqa: E402
from gl_lighting.blender import stored_state  # noqa: E402
from gl_lighting.blender.nodegen import compiler  # noqa: E402
from gl_lighting.blender.scene_io import exact_render, exporter, importer  # noqa: E402
from gl_lighting.core import compare, render, scene as sc  # noqa: E402
from gl_lighting.core.state import GLStateError  # noqa: E402

TOLERANCE_255 = 0.5

DIFFUSE = [[0.9, 0.1, 0.1, 1.0], [0.1, 0.9, 0.1, 1.0], [0.1, 0.1, 0.9, 1.0], [0.9, 0.9, 0.1, 1.0]]


def _quad_scene(materials, material_shininess=30.0, shade_model="smooth"):
    d = scene_dict(version=2, shade_model=shade_model)
    d["materials"]["m"]["front"]["shininess"] = material_shininess
    quad = copy.deepcopy(QUAD)
    quad["inline"]["materials"] = materials
    d["objects"] = [{"name": "quad", "mesh": quad, "material": "m", "transform": [{"rotate": [-20.0, 1.0, 0.0, 0.0]}]},
                    {"name": "ball", "mesh": {"sphere": {"radius": 0.5, "slices": 12, "stacks": 8}}, "material": "m",
                     "transform": [{"translate": [1.4, 0.8, 0.5]}]}]
    return d


def _check(s):
    bpy.data.objects["Cube"].hide_render = True
    blender = exact_render.render(bpy.context.scene)
    ref = render.render(s, None)
    mask = render.comparable(ref, blender.coverage, None)
    assert int((blender.coverage != ref.coverage).sum()) == 0
    stats = compare.compare(blender.rgba, ref.rgba, mask)
    assert mask.sum() > 1000 and stats.max_error_255 <= TOLERANCE_255, stats
    return blender, ref, mask


def _stripped(d):
    d = copy.deepcopy(d)
    for o in d["objects"]:
        o["mesh"].get("inline", {}).pop("materials", None)
    return sc.scene_from_dict(d)


@pytest.mark.parametrize("materials, shininess, shade_model", [
    ({"front": {"diffuse": DIFFUSE}}, 30.0, "smooth"),
    ({"front": {"diffuse": DIFFUSE}}, 30.0, "flat"),
    ({"front": {"shininess": [1.0, 8.0, 60.0, 120.0], "specular": DIFFUSE}}, 0.0, "smooth"),  # the constant is 0
    ({"front": {"emission": [[0.3, 0.0, 0.0, 1.0]] * 2 + [[0.0, 0.0, 0.3, 1.0]] * 2},
      "back": {"ambient": DIFFUSE}}, 30.0, "smooth"),
], ids=["diffuse", "diffuse-flat", "shininess-over-zero", "emission-and-back"])
def test_glmaterial_per_vertex_renders_as_gl(factory_startup, materials, shininess, shade_model):
    d = _quad_scene(materials, shininess, shade_model)
    s = sc.scene_from_dict(d)
    built = importer.build_scene(s)
    quad, ball = built.objects
    assert set(stored_state.vertex_materials(quad)) == {f"gl_{f}_{c}" for f, chans in materials.items() for c in chans}
    assert stored_state.vertex_materials(ball) == {}
    blender, ref, mask = _check(s)
    plain = render.render(_stripped(d), None)
    if "back" not in materials:  # back values show only two-sided: this one is one-sided
        assert np.abs(plain.rgba - ref.rgba)[mask].max() * 255 > 5  # the per-vertex values matter


def test_the_colour_material_wins_over_the_per_vertex_value(factory_startup):
    d = _quad_scene({"front": {"diffuse": DIFFUSE, "specular": DIFFUSE}})
    d["color_material"] = {"face": "front", "mode": "diffuse"}
    d["objects"][0]["color"] = [0.2, 0.5, 0.8, 1.0]
    s = sc.scene_from_dict(d)
    importer.build_scene(s)
    _check(s)


def test_export_writes_the_values_per_vertex_and_reimports_them(factory_startup):
    d = _quad_scene({"front": {"diffuse": DIFFUSE, "shininess": [2.0, 4.0, 8.0, 16.0]}})
    s = sc.scene_from_dict(d)
    importer.build_scene(s)
    out = exporter.export_to_dict(bpy.context.scene)
    quad = next(o for o in out["objects"] if o["name"] == "quad")
    got = quad["mesh"]["inline"]["materials"]["front"]
    assert np.allclose(got["diffuse"], DIFFUSE, atol=1e-7) and np.allclose(got["shininess"], [2, 4, 8, 16])
    ball = next(o for o in out["objects"] if o["name"] == "ball")
    assert "materials" not in ball["mesh"]["inline"]
    again = sc.scene_from_dict(out)
    assert np.abs(render.render(again, None).rgba - render.render(s, None).rgba).max() * 255 < 0.01
    bpy.ops.wm.read_homefile(use_factory_startup=True)
    importer.build_scene(again)
    _check(again)


def test_one_state_scenes_keep_their_nodes(factory_startup):
    """A mesh without per-vertex values takes the one-state path: no tree node reads them."""
    d = _quad_scene({"front": {"diffuse": DIFFUSE}})
    d["objects"][0]["mesh"]["inline"].pop("materials")
    importer.build_scene(sc.scene_from_dict(d))
    for o in bpy.data.objects:
        for m in o.modifiers:
            if m.type == "NODES" and m.node_group is not None:
                assert not any(n.name.startswith("vertex gl_") for n in m.node_group.nodes)


def test_a_wrong_kind_of_attribute_is_refused_by_name_and_nothing_is_written(factory_startup):
    built = importer.build_scene(sc.scene_from_dict(_quad_scene({"front": {"diffuse": DIFFUSE}})))
    me = built.objects[1].data
    me.attributes.new("gl_vertex_front_shininess", "FLOAT_COLOR", "POINT")
    before = {g.name: len(g.nodes) for g in bpy.data.node_groups}
    with pytest.raises(GLStateError) as e:
        compiler.compile_scene(built.scene)
    assert e.value.path == f"meshes[{me.name!r}].attributes['gl_vertex_front_shininess'].data_type"
    assert "must be FLOAT" in str(e.value)
    assert before == {g.name: len(g.nodes) for g in bpy.data.node_groups}


def test_a_saved_file_renders_the_same_without_the_add_on(factory_startup, tmp_path):
    before, after = rendered_before_and_after_reopening_without_the_add_on(
        tmp_path, lambda: importer.build_scene(sc.scene_from_dict(_quad_scene({"front": {"diffuse": DIFFUSE}}))))
    assert np.array_equal(after, before)


SEEDS = [seed for seed in range(80)
         if any("materials" in o["mesh"].get("inline", {}) for o in full_per_draw_scene(seed)["objects"])][:20]


@pytest.mark.parametrize("seed", SEEDS)
def test_random_per_draw_scenes_with_vertex_materials_match_the_reference(seed):
    mask, stats = against_reference(sc.scene_from_dict(full_per_draw_scene(seed)))
    assert mask.sum() > 50 and stats.max_error_255 <= TOLERANCE_255, (seed, stats)


@pytest.mark.parametrize("seed", SEEDS)
def test_random_per_draw_scenes_with_vertex_materials_match_mesa(gl, seed):
    compare_with_mesa(gl, seed, sc.scene_from_dict(full_per_draw_scene(seed)))


def test_per_pixel_a_material_per_vertex_is_applied_after_the_sums(factory_startup):
    """Per pixel a one-sided key multiplies its constant material into each light's colours
    (GL_PRODUCTS, equation.premultiplies); glMaterial per vertex varies per pixel, so that draw
    state's group (key field vertex_material, " vm") keeps the material after the sums, while the
    ball wearing the same material keeps the products; both render as the reference's per pixel."""
    s = sc.scene_from_dict(_quad_scene({"front": {"diffuse": DIFFUSE}}))
    built = importer.build_scene(s, method="pixel")
    mat = built.objects[0].material_slots[0].material
    groups = {n.node_tree.name: n.node_tree for n in mat.node_tree.nodes if n.bl_idname == "ShaderNodeGroup"
              and "gl_state_key" in n.node_tree}
    assert sorted(groups) == ["GL pixel none L0d L1psa", "GL pixel none L0d L1psa vm"]
    frames = {name: {n.label for n in g.nodes if n.bl_idname == "NodeFrame"} for name, g in groups.items()}
    assert "GL_PRODUCTS" in frames["GL pixel none L0d L1psa"]
    assert "GL_PRODUCTS" not in frames["GL pixel none L0d L1psa vm"]
    bpy.data.objects["Cube"].hide_render = True
    blender = exact_render.render(bpy.context.scene)
    ref = render.render(s, "pixel")
    mask = compare.interior_mask(ref.coverage & (blender.rgba[..., 3] > 0))
    stats = compare.compare(blender.rgba, ref.rgba, mask)
    assert mask.sum() > 1000 and stats.max_error_255 <= 0.02, stats
