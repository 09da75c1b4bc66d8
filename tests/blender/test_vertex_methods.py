"""GL_SMOOTH and GL_FLAT in Blender (geometry nodes per vertex) against the reference's smooth and
flat images, which are themselves checked against Mesa (tests/test_mesa_conformance.py).

Every case of test_exactness (normal modes under uniform, non-uniform and sheared transforms,
two-sided and mirrored, local viewer, separate specular, off-centre and orthographic
projections, eye-space, moved and directional spot lights, no lights, lighting off) runs by both
methods; tolerance 0.5/255 on interior pixels, and the float32 agreement asserted tighter."""
import numpy as np
import pytest

from blender_helpers import QUAD, build_and_render, lit_fraction, require_bpy, scene_dict
from test_exactness import CASES, EXACT, ball

bpy = require_bpy()

from gl_lighting.blender import stored_state
from gl_lighting.blender.nodegen import compiler, per_vertex
from gl_lighting.blender.scene_io import exact_render  # noqa: E402
from gl_lighting.core import compare  # noqa: E402


def corner_colours(obj, name="gl_front_primary"):
    """The stored colours per face corner of the evaluated mesh (whichever domain holds them)."""
    ev = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    a = ev.attributes[name]
    values = np.zeros(len(a.data) * 4, dtype=np.float32)
    a.data.foreach_get("color", values)
    values = values.reshape(-1, 4)
    if a.domain == "POINT":
        verts = np.zeros(len(ev.loops), dtype=int)
        ev.loops.foreach_get("vertex_index", verts)
        values = values[verts]
    return values, a.domain


@pytest.mark.parametrize("method", ["smooth", "flat"])
@pytest.mark.parametrize("name", list(CASES))
def test_matches_reference(name, method):
    built, blender, ref, mask, stats = build_and_render(scene_dict(**CASES[name]), method=method)
    assert stats.pixels > 300, "too few interior pixels to mean anything"
    assert stats.max_error_255 <= 0.5
    assert stats.max_error_255 <= EXACT, stats
    if name not in ("no-lights", "two-side-mirrored") and not (method == "flat" and name.startswith("lighting-off")):
        assert lit_fraction(ref, mask) > 0.3  # flat unlit: the pure vertex colours themselves


def test_gouraud_differs_from_per_pixel_where_gl_does():
    """The point of the method: on a coarse ball the highlight of per-vertex lighting is not the
    per-pixel one (several /255 apart), and Blender reproduces the per-vertex one exactly."""
    from gl_lighting.core import render, scene as sc

    d = scene_dict(objects=ball([]))
    built, smooth, ref_smooth, mask, stats = build_and_render(d, method="smooth")
    compiler.compile_scene(built.scene, method="pixel")
    pixel = exact_render.render(built.scene)
    ref_pixel = render.render(sc.scene_from_dict(d), "pixel")
    apart = compare.compare(ref_smooth.rgba, ref_pixel.rgba, mask)
    assert stats.max_error_255 < EXACT < 2.0 < apart.max_error_255
    assert compare.compare(pixel.rgba, ref_pixel.rgba, mask).max_error_255 < EXACT


def test_flat_face_is_the_provoking_vertex_colour():
    """GL_FLAT shows the LAST vertex's colour (Table 2.2): a quad of two triangles whose vertex
    colours differ, unlit, so each triangle's colour is known by hand."""
    colors = [[1, 0, 0, 1], [0, 1, 0, 1], [0, 0, 1, 1], [1, 1, 1, 1]]
    d = scene_dict(lighting=False, view=[{"translate": [0.0, 0.0, -4.0]}],
                   objects=[{"name": "q", "mesh": {"inline": dict(QUAD["inline"], colors=colors)}, "material": "m"}])
    _, blender, ref, mask, stats = build_and_render(d, method="flat")
    h, w = mask.shape
    # triangle (0, 1, 2) is below the diagonal from (-1,-1) to (1,1): its last vertex is 2 (blue);
    # triangle (0, 2, 3) above it: vertex 3 (white)
    below = blender.rgba[h * 3 // 4, w * 3 // 5, :3]
    above = blender.rgba[h // 4, w * 2 // 5, :3]
    assert np.allclose(below, [0, 0, 1], atol=1e-6) and np.allclose(above, [1, 1, 1], atol=1e-6)
    assert stats.max_error_255 < EXACT


def test_quads_and_ngons_follow_gl_quads_and_gl_polygon():
    """A Blender quad is GL_QUADS (provoking vertex: the 4th), an n-gon GL_POLYGON (the 1st)."""
    scene = bpy.context.scene
    me = bpy.data.meshes.new("faces")
    me.from_pydata([(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (3, 0, 0), (4, 0, 0), (4.5, 1, 0), (3.5, 2, 0),
                    (2.5, 1, 0)], [], [(0, 1, 2, 3), (4, 5, 6, 7, 8)])
    colors = np.array([[k / 10, 0, 0, 1] for k in range(9)], dtype=np.float32)
    a = me.attributes.new("gl_color", "FLOAT_COLOR", "POINT")
    a.data.foreach_set("color", colors.ravel())
    obj = bpy.data.objects.new("faces", me)
    scene.collection.objects.link(obj)
    mat = bpy.data.materials.new("unlit")
    stored_state.ensure_material(mat)
    me.materials.append(mat)
    stored_state.ensure_scene(scene)
    stored_state.write_scene_value(scene, "gl_lighting", False)
    compiler.compile_scene(scene, method="flat")
    stored, domain = corner_colours(obj)
    per_corner = stored[:, 0]
    assert domain == "CORNER" and np.allclose(per_corner[:4], 0.3) and np.allclose(per_corner[4:], 0.4)


def test_two_materials_on_one_object_each_light_their_faces():
    """Material index selects which key's group colours which faces (one modifier per object)."""
    d = scene_dict(objects=ball([]))
    built, blender, ref, mask, stats = build_and_render(d, method="smooth")
    obj = built.objects[0]
    red = bpy.data.materials.new("second")
    from gl_lighting.core import state as st

    stored_state.write_material(red, st.MaterialPair(st.Material(diffuse=(0.9, 0.1, 0.1, 1.0), shininess=0.0),
                                              st.Material(diffuse=(0.9, 0.1, 0.1, 1.0), shininess=0.0)))
    obj.data.materials.append(red)
    n = len(obj.data.polygons)
    obj.data.polygons.foreach_set("material_index", [i % 2 for i in range(n)])
    res = compiler.compile_scene(built.scene, method="smooth")
    assert len({k.to_json() for k in res.keys.values()}) == 2  # shininess 0 is a key of its own
    mod_tree = obj.modifiers[per_vertex.MODIFIER].node_group
    assert sum(1 for nd in mod_tree.nodes if nd.bl_idname == "GeometryNodeMaterialSelection") == 2
    stored, domain = corner_colours(obj)
    assert domain == "CORNER"  # shared vertices between the two materials' faces: per corner
    ev = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    face_of = np.zeros(len(ev.loops), dtype=int)
    for p in ev.polygons:
        face_of[p.loop_start:p.loop_start + p.loop_total] = p.index
    odd = (face_of % 2) == 1
    assert stored[odd, 1].max() < stored[odd, 0].max()  # the red material's faces are red


def test_moving_a_light_updates_the_stored_colours():
    """Live: the colours follow the light through the rig's drivers (no recompile)."""
    built, blender, ref, mask, stats = build_and_render(scene_dict(objects=ball([])), method="smooth")
    obj, light = built.objects[0], built.lights[1]

    def colours():
        return corner_colours(obj)[0]

    before = colours()
    light.location.x += 1.5
    bpy.context.view_layer.update()
    after = colours()
    assert np.abs(after - before).max() > 1e-3
    res = compiler.compile_scene(built.scene, method="smooth")
    assert not res.rewired and not any(g["created"] for g in res.groups.values())


def test_switching_methods_adds_and_removes_the_modifier():
    built, *_ = build_and_render(scene_dict(objects=ball([])), method="smooth")
    obj = built.objects[0]
    assert obj.modifiers[per_vertex.MODIFIER].node_group.get(stored_state.GL_TAG) == per_vertex.MESH_TAG
    compiler.compile_scene(built.scene, method="pixel")
    assert per_vertex.MODIFIER not in obj.modifiers
    assert not any(g.get(stored_state.GL_TAG) == per_vertex.MESH_TAG for g in bpy.data.node_groups)
    compiler.compile_scene(built.scene, method="flat")
    blender = exact_render.render(built.scene)
    from gl_lighting.core import render, scene as sc

    ref = render.render(sc.scene_from_dict(scene_dict(objects=ball([]))), "flat")
    mask = render.comparable(ref, blender.coverage, "flat")
    assert compare.compare(blender.rgba, ref.rgba, mask).max_error_255 < EXACT


def test_a_user_modifier_named_like_ours_is_left_alone():
    """Ours is known by its tree, not its name: the user's keeps its name, type and place."""
    built, *_ = build_and_render(scene_dict(objects=ball([])), method="pixel")
    obj = built.objects[0]
    obj.modifiers.new(per_vertex.MODIFIER, "SUBSURF")
    compiler.compile_scene(built.scene, method="smooth")
    assert obj.modifiers[per_vertex.MODIFIER].type == "SUBSURF"
    ours = per_vertex.our_modifier(obj)
    assert ours is not None and ours.name != per_vertex.MODIFIER and obj.modifiers[-1] == ours


def test_geometry_groups_emit_only_what_the_key_needs():
    """The per-vertex groups follow the key like the per-pixel ones: no spot nodes without a
    cone, no pow with shininess 0, a back copy of each light only two-sided, GL_FLAT's
    provoking-corner lookup only for flat."""
    from gl_lighting.blender.nodegen.key import LightKey, StateKey
    from gl_lighting.blender.nodegen.builder import count_nodes

    def group(**k):
        return per_vertex.build_mesh_group(StateKey(method=k.pop("method", "smooth"), **k))

    def frames(g):
        return sorted(n.label for n in g.nodes if n.bl_idname == "NodeFrame")

    d = group(lights=(LightKey(0, directional=True),))
    assert frames(d) == ["GL_LIGHT0", "GL_SPECULAR_BOUND", "GL_SUM", "GL_VERTEX"]
    # GL_VERTEX 8 (M: Object Info + Self Object; M⁻ᵀ: Invert, Transpose; gl_normal or Blender's
    # normal: Named Attribute, Normal, Switch; n·M⁻¹: Transform Direction; no P: a directional light
    # and the infinite viewer never read it), GL_SPECULAR_BOUND 2 (64/s, 2^(64/s): GL_NORMALIZE is
    # off, equation.POW_BOUND), GL_LIGHT0 10 (n·VP̂, max, f, n·ĥ with ĥ from the rig, its Clamp to
    # [0, 2^(64/s)], pow, f·pow; a_cs + a_l, Scale d, Scale s), GL_SUM 4 (3 Multiply Add, clamp),
    # in/out 2; Math: max, f, pow, f·pow and the bound's 2
    assert sum(count_nodes(d).values()) == 8 + 2 + 10 + 4 + 2 and count_nodes(d).get("ShaderNodeMath", 0) == 6
    assert count_nodes(d, "GL_LIGHT0")["ShaderNodeClamp"] == 1
    spot = group(lights=(LightKey(0, directional=False, spot=True),))
    assert count_nodes(spot, "GL_LIGHT0")["ShaderNodeMath"] > count_nodes(d, "GL_LIGHT0")["ShaderNodeMath"]
    s0 = group(lights=(LightKey(0, directional=True),), front_shininess_zero=True)
    assert not any(n.bl_idname == "ShaderNodeMath" and n.operation == "POWER" for n in s0.nodes)
    two = group(lights=(LightKey(0, directional=True),), two_side=True)
    assert frames(two) == ["GL_LIGHT0 (back)", "GL_LIGHT0 (front)", "GL_SPECULAR_BOUND (back)",
                           "GL_SPECULAR_BOUND (front)", "GL_SUM (back)", "GL_SUM (front)", "GL_VERTEX"]
    assert [s.name for s in two.interface.items_tree if getattr(s, "in_out", "") == "OUTPUT"] == ["Front primary", "Back primary"]
    flat = group(method="flat", lights=(LightKey(0, directional=True),))
    assert "GL_FLAT" in frames(flat) and "GL_FLAT" not in frames(d)
    assert count_nodes(flat)["GeometryNodeFieldAtIndex"] == 1
    sep = group(lights=(LightKey(0, directional=True),), separate_specular=True)
    assert [s.name for s in sep.interface.items_tree if getattr(s, "in_out", "") == "OUTPUT"] == ["Front primary", "Front secondary"]


def test_lighting_runs_on_the_final_geometry():
    """A modifier the user adds after ours (a subdivision) is moved before it by the next
    compile: GL lights the vertices it draws, so the lighting is the last step."""
    built, *_ = build_and_render(scene_dict(objects=ball([])), method="smooth")
    obj = built.objects[0]
    sub = obj.modifiers.new("user subdivision", "SUBSURF")
    assert [m.name for m in obj.modifiers] == [per_vertex.MODIFIER, "user subdivision"]
    res = compiler.compile_scene(built.scene, method="smooth")
    assert [m.name for m in obj.modifiers] == ["user subdivision", per_vertex.MODIFIER] and obj.name in res.rewired
    assert sub.levels == 1  # the user's modifier itself untouched
    ev = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    assert len(ev.loops) > len(obj.data.loops) and "gl_front_primary" in ev.attributes
