"""Live updates: a number never rebuilds a tree (drivers carry it); a structural change recompiles
the affected materials by itself (RNA setters, and a depsgraph handler for edits made elsewhere),
once, never recursively; animated lights render right on every frame, headless."""
import math

import numpy as np
import pytest

from blender_helpers import require_bpy, scene_dict

bpy = require_bpy()

from gl_lighting.blender.editing import live_updates
from gl_lighting.blender.nodegen import compiler
from gl_lighting.blender.scene_io import exact_render, importer, space_mapping  # noqa: E402
from gl_lighting.core import compare, render, scene as sc  # noqa: E402


@pytest.fixture(autouse=True)
def registered(addon):
    yield addon


def imported(method="pixel", **changes):
    built = importer.build_scene(sc.scene_from_dict(scene_dict(**changes)), method=method)
    live_updates.refresh(built.scene)  # what the operators do: the structure just compiled is recorded
    return built


def group_of(mat):
    return mat.node_tree.nodes[compiler.MATERIAL_NODE].node_tree


def state(built):
    mat = built.materials["m"]
    g = group_of(mat)
    return g.as_pointer(), g.name, [n.name for n in g.nodes], len(bpy.data.node_groups), \
        mat.node_tree.nodes[compiler.MATERIAL_NODE].as_pointer()


def light(i):
    return bpy.data.objects[f"GL_LIGHT{i}"]


def test_numbers_never_rebuild():
    built = imported()
    before, compiles = state(built), live_updates.stats["compiles"]
    a = exact_render.render(built.scene).rgba
    l0, l1, mat = light(0), light(1), built.materials["m"]
    l0.gl_light.diffuse = (0.05, 0.6, 0.05, 1.0)
    l1.gl_light.spot_cutoff = 30.0  # still a spot
    l1.gl_light.spot_exponent = 10.0
    l1.gl_light.quadratic_attenuation = 0.2  # still attenuated
    mat.gl_material.front_shininess = 12.0  # still not 0
    mat.gl_material.front_specular = (0.1, 0.1, 0.1, 1.0)
    built.scene.gl_state.ambient = (0.3, 0.0, 0.0, 1.0)
    l1.location.x += 0.5
    built.camera.location.z += 0.3
    for _ in range(3):
        bpy.context.view_layer.update()  # the handler sees every edit
    assert state(built) == before and live_updates.stats["compiles"] == compiles
    b = exact_render.render(built.scene).rgba
    assert np.abs(b - a).max() > 0.05  # ...and the drivers carried all of it into the render


@pytest.mark.parametrize("edit, group", [
    (lambda b: setattr(light(1).gl_light, "spot", False), "GL pixel none L0d L1pa"),
    (lambda b: setattr(light(1).gl_light, "light_type", "DIRECTIONAL"), "GL pixel none L0d L1ds"),
    (lambda b: setattr(light(0).gl_light, "enabled", False), "GL pixel none L1psa"),
    (lambda b: setattr(light(1).gl_light, "index", 5), "GL pixel none L0d L5psa"),
    (lambda b: (setattr(light(1).gl_light, "linear_attenuation", 0.0),
                setattr(light(1).gl_light, "quadratic_attenuation", 0.0)), "GL pixel none L0d L1ps"),
    (lambda b: setattr(b.materials["m"].gl_material, "front_shininess", 0.0), "GL pixel none L0d L1psa s0f"),
    (lambda b: setattr(b.scene.gl_state, "two_side", True), "GL pixel none L0d L1psa 2s"),
    (lambda b: setattr(b.scene.gl_state, "local_viewer", True), "GL pixel none L0d L1psa lv"),
    (lambda b: setattr(b.scene.gl_state, "separate_specular", True), "GL pixel none L0d L1psa sep"),
    (lambda b: setattr(b.scene.gl_state, "normal_mode", "RESCALE"), "GL pixel rescale L0d L1psa"),
    (lambda b: setattr(b.scene.gl_state, "lighting", False), "GL pixel unlit"),
], ids=["spot off", "directional", "disable", "index", "unattenuated", "shininess 0", "two-sided",
        "local viewer", "separate specular", "rescale", "lighting off"])
def test_structural_change_recompiles_by_itself(edit, group):
    built = imported()
    assert group_of(built.materials["m"]).name == "GL pixel none L0d L1psa"
    compiles = live_updates.stats["compiles"]
    edit(built)
    assert group_of(built.materials["m"]).name == group
    assert live_updates.stats["compiles"] == compiles + 1
    for _ in range(3):  # the compile's own updates come back through the handler: ignored
        bpy.context.view_layer.update()
    assert live_updates.stats["compiles"] == compiles + 1


def test_recompile_matches_the_reference():
    d = scene_dict(viewport=[64, 64])
    built = imported(viewport=[64, 64])
    light(1).gl_light.spot = False
    built.scene.gl_state.two_side = True
    d["lights"][1]["spot_cutoff"] = 180.0
    d["light_model"]["two_side"] = True
    blender = exact_render.render(built.scene).rgba
    ref = render.render(sc.scene_from_dict(d), "pixel")
    mask = compare.interior_mask(ref.coverage & (blender[..., 3] > 0))
    assert mask.sum() > 300 and compare.compare(blender, ref.rgba, mask).max_error_255 < 0.02


def test_handler_catches_edits_made_outside_the_panels():
    built = imported()
    l1 = light(1)
    l1["gl_spot_cutoff"] = 180.0  # the Custom Properties panel tags the ID; a script must tag it itself
    l1.update_tag()
    bpy.context.view_layer.update()
    assert group_of(built.materials["m"]).name == "GL pixel none L0d L1pa"
    assert l1.data.type == "POINT"  # the viewport display follows
    l1["gl_spot_cutoff"] = 25.0
    l1.update_tag()
    bpy.context.view_layer.update()
    assert l1.data.type == "SPOT" and l1.data.spot_size == pytest.approx(math.radians(50.0))


def test_an_invalid_value_is_ignored_as_gl_ignores_it():
    """Typed into the Custom Properties panel, a cutoff of 95 is GL_INVALID_VALUE: GL ignores the
    call, so the previous cutoff (40) stays; the refusal is shown until a valid value is given."""
    built = imported()
    before = state(built)
    l1 = light(1)
    l1["gl_spot_cutoff"] = 95.0
    l1.update_tag()
    bpy.context.view_layer.update()
    assert state(built) == before and l1["gl_spot_cutoff"] == 40.0
    shown = live_updates.scene_message(built.scene)
    assert "objects['GL_LIGHT1'].gl_spot_cutoff = 95" in shown
    assert "must be in [0, 90] or exactly 180 (GL_INVALID_VALUE)" in shown and "stays 40" in shown
    l1.gl_light.spot_cutoff = 30.0  # a valid value clears the refusal
    l1.update_tag()
    bpy.context.view_layer.update()
    assert live_updates.scene_message(built.scene) is None and l1["gl_spot_cutoff"] == 30.0


def test_live_updates_can_be_turned_off():
    built = imported()
    built.scene.gl_state.live_update = False
    light(1).gl_light.spot = False
    assert group_of(built.materials["m"]).name == "GL pixel none L0d L1psa"  # stale until Apply
    bpy.ops.gl_lighting.apply(scope="SCENE")
    assert group_of(built.materials["m"]).name == "GL pixel none L0d L1pa"


def test_animated_light_renders_right_on_every_frame():
    """Keyframe LIGHT1's location and rotation (position and spot direction) over two frames;
    render frames 1 and 2 headless and compare each with the reference of its own GL scene."""
    a = scene_dict(viewport=[72, 72])
    b = scene_dict(viewport=[72, 72])
    b["lights"][1]["position"] = [1.5, 1.5, 2.5, 1.0]
    b["lights"][1]["spot_direction"] = [-1.0, -1.2, -2.0]
    sa, sb = sc.scene_from_dict(a), sc.scene_from_dict(b)
    built = imported(viewport=[72, 72])
    obj = light(1)
    from mathutils import Matrix

    for frame, s in ((1, sa), (2, sb)):
        lp = space_mapping.light_placement(s, space_mapping.placement(s), s.lights[1])
        obj.matrix_world = Matrix(lp.matrix_world.tolist())
        obj.keyframe_insert("location", frame=frame)
        obj.keyframe_insert("rotation_euler", frame=frame)
    _frames_match_their_scenes(built.scene, sa, sb)


def _frames_match_their_scenes(scene, sa, sb):
    """Frames 1 and 2 (which must differ) each render as the per-pixel reference of their own GL
    scene, taken out of order too: nothing may depend on the frame history."""
    errors = []
    for frame, s in ((2, sb), (1, sa), (2, sb)):
        scene.frame_set(frame)
        blender = exact_render.render(scene).rgba
        ref = render.render(s, "pixel")
        mask = compare.interior_mask(ref.coverage & (blender[..., 3] > 0))
        errors.append(compare.compare(blender, ref.rgba, mask).max_error_255)
        assert mask.sum() > 300
    assert np.abs(render.render(sa, "pixel").rgba - render.render(sb, "pixel").rgba).max() > 0.05
    assert max(errors) < 0.02, errors


def test_keyed_colours_and_camera_render_right_per_pixel():
    """Per pixel the group multiplies the material's colours into each light's (a_l·a_cm, d_l·d_cm,
    s_l·s_cm, e_cm + a_cm·a_cs: nodes of its inputs, which Cycles folds) and the eye comes from the
    camera by drivers (the directional light's ĥ folds with it): none of that is baked. Keys on
    both lights' colours, the material's, the light model's ambient and the camera's transform
    over two frames; each frame, rendered out of order, is the reference of its own GL scene."""
    a = scene_dict(viewport=[72, 72])
    b = scene_dict(viewport=[72, 72])
    b["lights"][0].update(ambient=[0.1, 0.02, 0.05, 1.0], diffuse=[0.1, 0.25, 0.2, 1.0], specular=[0.3, 0.1, 0.1, 1.0])
    b["lights"][1].update(ambient=[0.02, 0.06, 0.0, 1.0], diffuse=[0.1, 0.3, 0.2, 1.0], specular=[0.05, 0.2, 0.1, 1.0])
    b["materials"]["m"]["front"].update(ambient=[0.3, 0.5, 0.2, 1.0], diffuse=[0.5, 0.7, 0.3, 1.0],
                                        specular=[0.2, 0.4, 0.6, 1.0], emission=[0.0, 0.05, 0.1, 1.0])
    b["light_model"]["ambient"] = [0.2, 0.1, 0.05, 1.0]
    b["view"] = [{"look_at": {"eye": [2.0, 1.0, 4.5], "center": [0.0, 0.2, 0.0], "up": [0.0, 1.0, 0.0]}}]
    sa, sb = sc.scene_from_dict(a), sc.scene_from_dict(b)
    built = imported(viewport=[72, 72])
    scene, mat, cam = built.scene, built.materials["m"], built.scene.camera
    assert group_of(mat).name == "GL pixel none L0d L1psa" and "GL_PRODUCTS" in [n.label for n in group_of(mat).nodes]
    from mathutils import Matrix

    keyed = [(light(0), f"gl_{ch}", sb.lights[0]) for ch in ("ambient", "diffuse", "specular")]
    keyed += [(light(1), f"gl_{ch}", sb.lights[1]) for ch in ("ambient", "diffuse", "specular")]
    front = sb.materials["m"].front
    for frame in (1, 2):
        for obj, prop, sl in keyed:
            if frame == 2:
                obj[prop] = list(getattr(sl.light, prop[3:]))
            obj.keyframe_insert(f'["{prop}"]', frame=frame)
        for ch in ("ambient", "diffuse", "specular", "emission"):
            if frame == 2:
                mat[f"gl_front_{ch}"] = list(getattr(front, ch))
            mat.keyframe_insert(f'["gl_front_{ch}"]', frame=frame)
        if frame == 2:
            scene["gl_ambient"] = list(sb.light_model.ambient)
            pl = space_mapping.placement(sb)
            cam.matrix_world = Matrix(pl.camera_matrix(space_mapping.camera_params(sb)).tolist())
        scene.keyframe_insert('["gl_ambient"]', frame=frame)
        cam.keyframe_insert("location", frame=frame)
        cam.keyframe_insert("rotation_euler", frame=frame)
    _frames_match_their_scenes(scene, sa, sb)


@pytest.mark.parametrize("method", ["pixel", "smooth"])
def test_keyframed_structure_recompiles_per_frame(method):
    """A keyframed structural value (LIGHT1's gl_enabled: on at frame 1, off at frame 2) takes
    a recompile, which the frame-change handler makes: each frame matches its own GL scene."""
    on = scene_dict(viewport=[64, 64])
    off = scene_dict(viewport=[64, 64])
    off["lights"][1]["enabled"] = False
    built = imported(method=method, viewport=[64, 64])
    obj = light(1)
    for frame, value in ((1, True), (2, False)):
        obj["gl_enabled"] = value
        obj.keyframe_insert('["gl_enabled"]', frame=frame)
    for fc in obj.animation_data.action.fcurves if hasattr(obj.animation_data.action, "fcurves") else ():
        for k in fc.keyframe_points:
            k.interpolation = "CONSTANT"
    scene = built.scene
    errors = []
    for frame, d in ((2, off), (1, on), (2, off)):
        scene.frame_set(frame)
        assert bool(obj["gl_enabled"]) == (frame == 1)
        blender = exact_render.render(scene).rgba
        ref = render.render(sc.scene_from_dict(d), method)
        mask = compare.interior_mask(ref.coverage & (blender[..., 3] > 0))
        assert mask.sum() > 300
        errors.append(compare.compare(blender, ref.rgba, mask).max_error_255)
    assert np.abs(render.render(sc.scene_from_dict(on), method).rgba
                  - render.render(sc.scene_from_dict(off), method).rgba).max() > 0.05  # the frames differ
    assert max(errors) < 0.02, errors


def test_keyframed_structure_in_an_animation_render(tmp_path):
    """The same through Blender's own animation render (render.render(animation=True), as
    `blender -b file -a` runs it), where only the frame-change handler sees the new frame."""
    on = scene_dict(viewport=[48, 48])
    off = scene_dict(viewport=[48, 48])
    off["lights"][1]["enabled"] = False
    built = imported(method="smooth", viewport=[48, 48])
    obj = light(1)
    for frame, value in ((1, True), (2, False)):
        obj["gl_enabled"] = value
        obj.keyframe_insert('["gl_enabled"]', frame=frame)
    scene = built.scene
    scene.frame_set(1)
    scene.frame_start, scene.frame_end = 1, 2
    exact_render.configure(scene, "cycles")
    cam = scene.camera.data
    dx, dy = exact_render._shift_correction(scene, exact_render.sample_offset("cycles"))
    cam.shift_x, cam.shift_y = cam.shift_x + dx, cam.shift_y + dy
    scene.render.filepath = str(tmp_path / "frame_")
    with exact_render._quiet():
        bpy.ops.render.render(animation=True, scene=scene.name)
    for frame, d in ((1, on), (2, off)):
        blender = exact_render.read_exr(str(tmp_path / f"frame_{frame:04d}.exr"))
        ref = render.render(sc.scene_from_dict(d), "smooth")
        mask = compare.interior_mask(ref.coverage & (blender[..., 3] > 0))
        assert mask.sum() > 200
        assert compare.compare(blender, ref.rgba, mask).max_error_255 < 0.02, frame


def test_a_new_object_with_a_gl_material_is_lit_per_vertex_by_itself():
    """Per vertex each mesh needs its modifier: an object created afterwards and given a GL
    material gets one from the live handler, and a mesh that never went through import or Apply
    (no gl_normal) is lit with its own corner normals, which is what the scene read back from
    the file holds (exporter): the render matches the reference of that scene."""
    from gl_lighting.blender.scene_io import exporter

    built = imported(method="smooth")
    bpy.ops.mesh.primitive_cube_add(size=0.8, location=(1.4, 0.3, 0.6))
    cube = bpy.context.object
    cube.data.materials.append(built.materials["m"])
    bpy.context.view_layer.update()  # the depsgraph handler runs
    assert [m.name for m in cube.modifiers] == ["GL lighting"]
    assert props_attr_domain(cube) == "CORNER"  # Blender's corner normals: the cube's faces stay flat
    s = exporter.export_scene(built.scene).scene
    assert len(s.objects) == 2
    blender = exact_render.render(built.scene).rgba
    ref = render.render(s, "smooth")
    cube_index = next(i for i, o in enumerate(s.objects) if o.name.startswith(cube.name))
    cube_px = compare.interior_mask(ref.coverage & (blender[..., 3] > 0)) & (ref.object_id == cube_index)
    assert cube_px.sum() > 100
    assert compare.compare(blender, ref.rgba, cube_px).max_error_255 < 0.02


def props_attr_domain(obj):
    ev = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    return ev.attributes["gl_front_primary"].domain
