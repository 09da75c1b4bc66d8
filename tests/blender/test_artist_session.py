"""The artist's path in the session where the scene is authored: the factory startup file, Use as
GL Light on its 'Light', Apply on the Cube's own 'Material', cameras switched and added; every
result looked at in the same session (the IDs involved were evaluated before the GL values were
written, as they always are in the UI). Expected colours are GL's equation (§2.14.1) evaluated by
hand here, and renders are compared with the core's reference render of the exported scene."""
import math

import numpy as np
import pytest

from blender_helpers import require_bpy

bpy = require_bpy()

from gl_lighting.blender import stored_state  # noqa: E402
from gl_lighting.blender.scene_io import exact_render, exporter  # noqa: E402
from gl_lighting.core import compare, render as core_render, scene as sc  # noqa: E402

TOLERANCE = 0.5  # /255, as every exact render


@pytest.fixture(autouse=True)
def registered(addon):
    yield addon


def invalid_drivers() -> list:
    out = []
    for idb in list(bpy.data.node_groups) + [m.node_tree for m in bpy.data.materials if m.node_tree]:
        ad = idb.animation_data
        for fc in (ad.drivers if ad else ()):
            if not (fc.driver.is_valid and fc.is_valid):
                out.append((idb.name, fc.data_path, fc.array_index))
    return out


def use_as_gl_light(obj):
    with bpy.context.temp_override(object=obj, active_object=obj, selected_objects=[obj]):
        assert bpy.ops.gl_lighting.light_make() == {"FINISHED"}


def apply_to(obj):
    with bpy.context.temp_override(object=obj, active_object=obj, selected_objects=[obj]):
        assert bpy.ops.gl_lighting.apply(scope="ACTIVE") == {"FINISHED"}


def factory_gl_cube():
    """Use as GL Light on the factory 'Light', Apply on the 'Cube' (its quads: lit flat, GL_QUADS'
    fourth corner, which the exporter's triangles keep): (light, cube)."""
    light, cube = bpy.data.objects["Light"], bpy.data.objects["Cube"]
    bpy.context.view_layer.update()
    use_as_gl_light(light)
    apply_to(cube)
    bpy.context.view_layer.update()
    return light, cube


def lit_corners(obj) -> np.ndarray:
    """The evaluated primary colour per face corner (the GL modifier's output)."""
    me = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    a = me.attributes["gl_front_primary"]
    v = np.empty(len(a.data) * 4, np.float32)
    a.data.foreach_get("color", v)
    v = v.reshape(-1, 4)
    if a.domain == "POINT":
        v = v[[lp.vertex_index for lp in me.loops]]
    return v


def gl_by_hand(obj, light, camera, mat) -> np.ndarray:
    """GL 2.1 §2.14.1 per face corner, one light (directional, or positional without attenuation),
    no cone, no local viewer, one-sided: c = e + a_cs·a_m + a_l·a_m + max(n·VP̂, 0)·d_l·d_m
    + (n·VP̂ ≠ 0)·max(n·ĥ, 0)^s·s_l·s_m, ĥ = VP̂ + (0, 0, 1) in eye space (the camera's +Z in
    world space), clamped to [0, 1]. Computed in world space: the view is rigid."""
    me = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    m = np.array(obj.matrix_world)
    p = np.array([tuple(me.vertices[lp.vertex_index].co) + (1.0,) for lp in me.loops]) @ m.T
    n = np.array([tuple(c.vector) for c in me.corner_normals]) @ np.linalg.inv(m[:3, :3])
    get = lambda idb, name: np.array(idb[name][:3], dtype=np.float64)  # noqa: E731
    if light["gl_directional"]:  # VP̂ = the light's +Z axis (w = 0)
        vp = np.tile(np.array(light.matrix_world.to_3x3().col[2].normalized()), (len(p), 1))
    else:
        vp = np.array(light.matrix_world.translation) - p[:, :3]
        vp /= np.linalg.norm(vp, axis=1, keepdims=True)
    eye_z = np.array(camera.matrix_world.to_3x3().col[2])
    h = vp + eye_z
    h /= np.linalg.norm(h, axis=1, keepdims=True)
    n_vp = np.einsum("ij,ij->i", n, vp)
    n_h = np.maximum(np.einsum("ij,ij->i", n, h), 0.0)
    s = float(mat["gl_front_shininess"])
    spec = np.where(n_vp > 0, n_h ** s, 0.0)[:, None]
    c = (get(mat, "gl_front_emission") + get(bpy.context.scene, "gl_ambient") * get(mat, "gl_front_ambient")
         + get(light, "gl_ambient") * get(mat, "gl_front_ambient")
         + np.maximum(n_vp, 0.0)[:, None] * get(light, "gl_diffuse") * get(mat, "gl_front_diffuse")
         + spec * get(light, "gl_specular") * get(mat, "gl_front_specular"))
    return np.clip(c, 0.0, 1.0)


def render_error(scene, size=(96, 54), method="smooth") -> float:
    """Cycles against the core's reference render of the exported scene, /255 (within the mask the
    checker uses); the render must also cover exactly the reference's pixels."""
    scene.render.resolution_x, scene.render.resolution_y = size
    scene.render.resolution_percentage = 100
    rgba = exact_render.render(scene).rgba
    s = sc.scene_from_dict(exporter.export_to_dict(scene))
    ref = core_render.render(s, method)
    cov = rgba[..., 3] > 0
    assert int((cov != ref.coverage).sum()) == 0
    mask = core_render.comparable(ref, cov, method)
    assert mask.sum() > 100
    return float(compare.compare(rgba, ref.rgba, mask).max_error_255)


def factory_cube_lit():
    """The factory scene with its Light as GL_LIGHT0 and the Cube's Material applied, and a
    specular highlight so that the eye (the camera) matters."""
    light, cube = bpy.data.objects["Light"], bpy.data.objects["Cube"]
    bpy.context.view_layer.update()  # what the UI has done long before the user clicks anything
    use_as_gl_light(light)
    apply_to(cube)
    mat = cube.active_material
    mat.gl_material.front_specular = (0.6, 0.5, 0.4, 1.0)
    mat.gl_material.front_shininess = 12.0
    bpy.context.view_layer.update()
    return light, cube, mat


def test_use_as_gl_light_and_apply_on_the_factory_cube(factory_startup):
    light, cube = bpy.data.objects["Light"], bpy.data.objects["Cube"]
    bpy.context.view_layer.update()
    use_as_gl_light(light)
    apply_to(cube)
    bpy.context.view_layer.update()
    assert invalid_drivers() == []
    mat = bpy.data.materials["Material"]
    expected = gl_by_hand(cube, light, bpy.data.objects["Camera"], mat)
    assert expected[:, :3].max() > 0.5  # lit, not ambient only
    np.testing.assert_allclose(lit_corners(cube)[:, :3], expected[:, :3], atol=1e-5)
    assert render_error(bpy.context.scene) <= TOLERANCE


def test_per_pixel_on_the_factory_cube(factory_startup):
    scene = bpy.context.scene
    light, cube = bpy.data.objects["Light"], bpy.data.objects["Cube"]
    bpy.context.view_layer.update()
    scene.gl_state.method = "PIXEL"
    use_as_gl_light(light)
    apply_to(cube)
    bpy.context.view_layer.update()
    assert stored_state.scene_method(scene) == "pixel" and invalid_drivers() == []
    assert render_error(scene, method="pixel") <= TOLERANCE


def test_factory_cube_with_a_highlight_renders_as_gl(factory_startup):
    light, cube, mat = factory_cube_lit()
    assert invalid_drivers() == []
    np.testing.assert_allclose(lit_corners(cube)[:, :3], gl_by_hand(cube, light, bpy.data.objects["Camera"], mat)[:, :3],
                               atol=1e-5)
    assert render_error(bpy.context.scene) <= TOLERANCE


def new_camera(name, location, target=(0.0, 0.0, 0.0)):
    from mathutils import Vector

    cam = bpy.data.objects.new(name, bpy.data.cameras.new(name))
    bpy.context.scene.collection.objects.link(cam)
    cam.location = location
    cam.rotation_euler = (Vector(target) - Vector(location)).to_track_quat("-Z", "Y").to_euler()
    return cam


def check_lit_by(cube, light, mat, camera):
    bpy.context.view_layer.update()
    assert invalid_drivers() == []
    np.testing.assert_allclose(lit_corners(cube)[:, :3], gl_by_hand(cube, light, camera, mat)[:, :3], atol=1e-5)
    assert render_error(bpy.context.scene) <= TOLERANCE


def test_switching_the_active_camera_and_back(factory_startup):
    light, cube, mat = factory_cube_lit()
    scene, first = bpy.context.scene, bpy.data.objects["Camera"]
    other = new_camera("Camera.001", (-6.0, -5.0, 3.0))
    scene.camera = other
    check_lit_by(cube, light, mat, other)
    scene.camera = first
    check_lit_by(cube, light, mat, first)


def test_switching_cameras_per_pixel(factory_startup):
    """Per pixel the eye comes from the scene camera by drivers (so that Cycles folds a directional
    light's half vector): switching the active camera, and back, must move the highlight with it
    in the same session, as the reference of the exported scene says."""
    scene = bpy.context.scene
    scene.gl_state.method = "PIXEL"
    light, cube, mat = factory_cube_lit()
    first = bpy.data.objects["Camera"]
    errors = []
    looks = []
    for camera in (new_camera("Camera.001", (-6.0, -5.0, 3.0)), first):
        scene.camera = camera
        bpy.context.view_layer.update()
        assert invalid_drivers() == []
        errors.append(render_error(scene, method="pixel"))
        looks.append(core_render.render(sc.scene_from_dict(exporter.export_to_dict(scene)), "pixel").rgba)
    assert max(errors) <= TOLERANCE, errors
    assert looks[0].shape == looks[1].shape and np.abs(looks[0] - looks[1]).max() > 0.05  # the views differ


def test_adding_a_camera_after_apply(factory_startup):
    light, cube, mat = factory_cube_lit()
    scene, first = bpy.context.scene, bpy.data.objects["Camera"]
    bpy.ops.object.camera_add(location=(5.0, 6.0, 4.0), rotation=(math.radians(60), 0.0, math.radians(140)))
    added = bpy.context.object
    check_lit_by(cube, light, mat, first)  # added, not active: nothing changes
    scene.camera = added
    check_lit_by(cube, light, mat, added)


def test_camera_switch_repro_from_the_factory_file(factory_startup):
    """camera_switch.py as written: a directional GL light added, a sphere given a GL material by
    Apply, then a camera added at the origin and made active, then the first camera again."""
    scene = bpy.context.scene
    assert bpy.ops.gl_lighting.light_add(index=0, directional=True) == {"FINISHED"}
    light = bpy.context.object
    bpy.ops.mesh.primitive_uv_sphere_add(location=(0, 0, 2))
    sphere = bpy.context.object
    assert bpy.ops.gl_lighting.apply(scope="ACTIVE") == {"FINISHED"}
    mat = sphere.active_material
    links = len(sphere.modifiers[0].node_group.links)
    for camera in (new_camera("Camera.001", (0.0, 0.0, 0.0), target=(0.0, 0.0, -1.0)), bpy.data.objects["Camera"]):
        scene.camera = camera
        bpy.context.view_layer.update()
        assert invalid_drivers() == [] and len(sphere.modifiers[0].node_group.links) == links
        expected = gl_by_hand(sphere, light, camera, mat)
        assert expected[:, :3].max() > 0.5
        np.testing.assert_allclose(lit_corners(sphere)[:, :3], expected[:, :3], atol=1e-5)


def test_apply_on_a_material_already_evaluated_in_an_empty_file():
    """repro_same_session.py: the material, a mesh and a GL light exist and have been evaluated
    (as they always have in the UI) before Apply writes the material's GL values."""
    from gl_lighting.blender.editing import apply_remove
    from gl_lighting.core import state as st

    scene = bpy.context.scene
    cam = new_camera("cam", (0.0, -6.0, 2.0))
    scene.camera = cam
    mat = bpy.data.materials.new("m")
    bpy.ops.mesh.primitive_uv_sphere_add(segments=12, ring_count=6)
    bpy.context.object.data.materials.append(mat)
    light = bpy.data.objects.new("GL_LIGHT0", bpy.data.lights.new("L", "POINT"))
    scene.collection.objects.link(light)
    stored_state.write_light(light, st.Light.default(0), False, (0, 0, -1))
    light.location = (1, -3, 2)
    bpy.context.view_layer.update()
    apply_remove.apply(scene, [mat])
    bpy.context.view_layer.update()
    assert invalid_drivers() == []
    assert render_error(scene, size=(64, 64)) <= TOLERANCE


def test_a_driver_invalid_from_a_missing_value_recovers_on_apply(factory_startup):
    """A GL value deleted in the Custom Properties panel makes its drivers fail (and Blender
    then skips them for good); once the value is back (Reset to GL Defaults), Apply revives them."""
    light, cube, mat = factory_cube_lit()
    del light["gl_diffuse"]
    light.update_tag()  # as the Custom Properties panel does
    bpy.context.view_layer.update()
    assert invalid_drivers() != []
    with bpy.context.temp_override(object=light, active_object=light, selected_objects=[light]):
        assert bpy.ops.gl_lighting.light_reset() == {"FINISHED"}
    apply_to(cube)
    check_lit_by(cube, light, mat, bpy.data.objects["Camera"])


@pytest.mark.parametrize("method", ["smooth", "pixel"])
def test_structure_edits_stay_exact(method):
    """A structural edit retargets the materials' and objects' trees in place (or rebuilds them
    when their nodes must change): after each, every driver is valid and the render is GL's."""
    from blender_helpers import scene_dict
    from gl_lighting.blender.editing import live_updates
    from gl_lighting.blender.scene_io import importer

    d = scene_dict()
    d["materials"]["n"] = {"front": {"diffuse": [0.3, 0.5, 0.6, 1.0], "specular": [0.5, 0.4, 0.3, 1.0],
                                     "shininess": 8.0}}
    d["objects"].append({"name": "box", "mesh": {"sphere": {"radius": 0.6, "slices": 10, "stacks": 6}},
                         "material": "n", "transform": [{"translate": [1.2, -0.8, 0.5]}]})
    built = importer.build_scene(sc.scene_from_dict(d), method=method)
    scene = built.scene
    live_updates.refresh(scene)
    l0, l1 = bpy.data.objects["GL_LIGHT0"], bpy.data.objects["GL_LIGHT1"]
    edits = [lambda: setattr(l1.gl_light, "spot", False),
             lambda: setattr(l1.gl_light, "spot", True),
             lambda: setattr(l1.gl_light, "light_type", "DIRECTIONAL"),
             lambda: setattr(l0.gl_light, "enabled", False),
             lambda: setattr(l0.gl_light, "enabled", True),
             lambda: setattr(built.materials["n"].gl_material, "front_shininess", 0.0),  # its inputs change
             lambda: (stored_state.write_scene_value(scene, "gl_color_material", True),  # so do everyone's
                      live_updates.refresh(scene)),
             lambda: setattr(scene.gl_state, "two_side", True)]  # its stores change: rebuilt
    for edit in edits:
        edit()
        bpy.context.view_layer.update()
        assert invalid_drivers() == []
        assert render_error(scene, size=(96, 96), method=method) <= TOLERANCE


def test_a_retargeted_material_keeps_the_users_links_per_pixel():
    from blender_helpers import scene_dict
    from gl_lighting.blender.editing import live_updates
    from gl_lighting.blender.nodegen import compiler
    from gl_lighting.blender.scene_io import importer

    built = importer.build_scene(sc.scene_from_dict(scene_dict()), method="pixel")
    live_updates.refresh(built.scene)
    nt = built.materials["m"].node_tree
    gl = nt.nodes[compiler.MATERIAL_NODE]
    mix = nt.nodes.new("ShaderNodeMixRGB")
    value = nt.nodes.new("ShaderNodeRGB")
    nt.links.new(gl.outputs["Color"], mix.inputs[1])
    nt.links.new(value.outputs[0], gl.inputs["Front emission"])
    bpy.data.objects["GL_LIGHT1"].gl_light.spot = False
    gl = nt.nodes[compiler.MATERIAL_NODE]
    assert gl.node_tree.name == "GL pixel none L0d L1pa"
    assert any(l.from_node == gl and l.to_node == mix for l in nt.links)
    assert any(l.from_node == value and l.to_node == gl and l.to_socket.name == "Front emission" for l in nt.links)
    assert invalid_drivers() == []
