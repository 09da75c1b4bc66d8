"""Keyframing GL fields as an artist does, in the factory startup file, looked at in the same
session: a key on a panel field (obj.gl_light.diffuse, what hover + I inserts) animates the
lighting exactly as a key on the stored ID property does, for lights, materials and the scene's
light model, structural fields included, in the viewport (frame_set) and in an animation render.

Expected colours are GL's equation by hand (§2.14.1) for a plane at the origin (n = +Z) lit by
one GL light, with GL's initial material (ambient 0.2, diffuse 0.8, no specular, no emission)
and light model (ambient 0.2) unless a test keys them:
    c = e_m + a_cs·a_m + Σ att·spot·(a_cl·a_m + (n·L) d_cl·d_m)
"""
import math

import numpy as np
import pytest

from blender_helpers import require_bpy

bpy = require_bpy()

from gl_lighting.blender.editing import animation  # noqa: E402
from gl_lighting.blender.scene_io import exact_render  # noqa: E402

AMBIENT = 0.2 * 0.2  # the light model's ambient × the material's


@pytest.fixture(autouse=True)
def registered(addon):
    yield addon


def gl_scene(directional=True, at=(0.0, 0.0, 0.0)):
    """A GL light (Add ▸ Light ▸ GL Light) and a plane with Apply, added to the open file."""
    bpy.context.scene.cursor.location = at
    bpy.ops.gl_lighting.light_add(index=0, directional=directional)
    light = bpy.context.object
    bpy.context.scene.cursor.location = (0.0, 0.0, 0.0)
    bpy.ops.mesh.primitive_plane_add()
    plane = bpy.context.object
    bpy.ops.gl_lighting.apply(scope="ACTIVE")
    return light, plane


def lit(obj):
    """The lit colour of every vertex (per vertex, GL_SMOOTH), as evaluated now."""
    me = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    a = me.attributes["gl_front_primary"]
    v = np.empty(len(a.data) * 4, np.float32)
    a.data.foreach_get("color", v)
    return v.reshape(-1, 4)


def assert_lit(obj, rgb):
    got = lit(obj)[:, :3]  # RGB: the alpha fields are hidden, the render's alpha is coverage
    np.testing.assert_allclose(got, np.broadcast_to(rgb, got.shape), atol=1e-5)


def data_paths(idb):
    return sorted({fc.data_path for fc in animation.fcurves(idb) or ()})


# --- the repro (../shared/repro/artist/panel_keyframe.py) ---------------------------------------


@pytest.mark.parametrize("path", ["gl_light.diffuse", '["gl_diffuse"]', "gl_light.diffuse_rgb"])
def test_panel_keyframe_repro(path):
    """Keys at frame 1 (red) and 10 (blue) on the panel's field or on the custom property: at
    frame 1 the plane is lit red, whichever was keyed (before the fix the panel path stayed blue)."""
    bpy.ops.wm.read_homefile(use_empty=True)
    light, plane = gl_scene()
    for frame, rgba in ((1, (1, 0, 0, 1)), (10, (0, 0, 1, 1))):
        if path.endswith("_rgb"):
            light.gl_light.diffuse_rgb = rgba[:3]
        else:
            light.gl_light.diffuse = rgba
        light.keyframe_insert(path, frame=frame)
    bpy.context.scene.frame_set(1)
    assert_lit(plane, (AMBIENT + 0.8, AMBIENT, AMBIENT))
    bpy.context.scene.frame_set(10)
    assert_lit(plane, (AMBIENT, AMBIENT, AMBIENT + 0.8))
    assert data_paths(light) == ['["gl_diffuse"]']  # the key lives on the stored state only


# --- from the factory startup file --------------------------------------------------------------


def test_light_colour_keyed_from_the_panel(factory_startup):
    light, plane = gl_scene()
    gl = light.gl_light
    for frame, rgb in ((1, (1.0, 0.5, 0.0)), (10, (0.0, 0.25, 1.0))):
        gl.diffuse_rgb = rgb  # the Colors panel's field
        light.keyframe_insert("gl_light.diffuse_rgb", frame=frame)
    scene = bpy.context.scene
    for frame, rgb in ((10, (0.0, 0.25, 1.0)), (1, (1.0, 0.5, 0.0)), (10, (0.0, 0.25, 1.0))):
        scene.frame_set(frame)
        assert_lit(plane, [AMBIENT + 0.8 * c for c in rgb])
        assert tuple(light.data.color) == pytest.approx(rgb)  # the Blender light shows it too
    scene.frame_set(5)  # between the keys: the curve's value, whatever it is, lights the plane
    d = light["gl_diffuse"].to_list()
    assert 0.0 < d[0] < 1.0
    assert_lit(plane, [AMBIENT + 0.8 * c for c in d[:3]])
    assert data_paths(light) == ['["gl_diffuse"]']
    assert light["gl_diffuse"][3] == 1.0  # the alpha, not shown, is kept


def test_material_keyed_from_the_panel(factory_startup):
    light, plane = gl_scene()
    mat = plane.active_material
    gm = mat.gl_material
    gm.back_same_as_front = True
    for frame, rgb, shininess in ((1, (0.5, 0.5, 0.0), 10.0), (10, (0.0, 0.25, 0.5), 20.0)):
        gm.front_diffuse_rgb = rgb
        gm.front_shininess = shininess
        mat.keyframe_insert("gl_material.front_diffuse_rgb", frame=frame)
        mat.keyframe_insert("gl_material.front_shininess", frame=frame)
    scene = bpy.context.scene
    for frame, rgb, shininess in ((1, (0.5, 0.5, 0.0), 10.0), (10, (0.0, 0.25, 0.5), 20.0)):
        scene.frame_set(frame)
        assert_lit(plane, [AMBIENT + c for c in rgb])  # white LIGHT0: d_cl·d_m = d_m
        assert mat["gl_front_shininess"] == pytest.approx(shininess)
        assert mat["gl_back_shininess"] == pytest.approx(shininess)  # 'Same as Front' keys the back
        assert tuple(mat.diffuse_color)[:3] == pytest.approx(rgb)  # the viewport colour follows
    assert data_paths(mat) == ['["gl_back_diffuse"]', '["gl_back_shininess"]', '["gl_front_diffuse"]',
                               '["gl_front_shininess"]']
    mat["gl_front_emission"] = [0.1, 0.0, 0.0, 1.0]  # keyed on the stored value (the decorator's path)
    mat.keyframe_insert('["gl_front_emission"]', frame=1)
    mat["gl_front_emission"] = [0.0, 0.0, 0.0, 1.0]
    mat.keyframe_insert('["gl_front_emission"]', frame=10)
    scene.frame_set(1)
    assert mat["gl_back_emission"].to_list() == pytest.approx([0.1, 0.0, 0.0, 1.0])  # the back follows
    assert_lit(plane, [AMBIENT + 0.5 + 0.1, AMBIENT + 0.5, AMBIENT])
    scene.frame_set(10)
    assert mat["gl_back_emission"].to_list() == pytest.approx([0.0, 0.0, 0.0, 1.0])


@pytest.mark.parametrize("path", ["gl_state.ambient_rgb", "gl_state.ambient"])
def test_light_model_keyed_from_the_panel(factory_startup, path):
    light, plane = gl_scene()
    scene = bpy.context.scene
    for frame, a in ((1, 0.0), (10, 0.5)):
        scene.gl_state.ambient = (a, a, a, 1.0)
        scene.keyframe_insert(path, frame=frame)
    for frame, a in ((10, 0.5), (1, 0.0)):
        scene.frame_set(frame)
        assert_lit(plane, [a * 0.2 + 0.8] * 3)
    assert data_paths(scene) == ['["gl_ambient"]']


def test_structural_fields_keyed_from_the_panel(factory_startup):
    """glEnable(GL_LIGHT0) and the spotlight toggle keyed: each frame recompiles to its structure.
    Light at (0, 0, 1) over the plane's corners (±1, ±1, 0): n·L = 1/√3; a 45° spot leaves them
    outside the cone (54.7° off its axis)."""
    light, plane = gl_scene(directional=False, at=(0.0, 0.0, 1.0))
    gl = light.gl_light
    gl.spot = False
    light.keyframe_insert("gl_light.spot", frame=1)
    gl.spot = True  # the cone comes back at 45°
    light.keyframe_insert("gl_light.spot", frame=10)
    gl.enabled = True
    light.keyframe_insert("gl_light.enabled", frame=1)
    light.keyframe_insert("gl_light.enabled", frame=10)
    gl.enabled = False
    light.keyframe_insert("gl_light.enabled", frame=20)
    scene = bpy.context.scene
    unspotted = AMBIENT + 0.8 / math.sqrt(3.0)
    for frame, rgb, cutoff in ((1, unspotted, 180.0), (9, unspotted, 180.0), (10, AMBIENT, 45.0),
                               (20, AMBIENT, 45.0), (1, unspotted, 180.0)):
        scene.frame_set(frame)
        assert light["gl_spot_cutoff"] == cutoff  # held, never swept through (90, 180)
        assert light.data.type == ("POINT" if cutoff == 180.0 else "SPOT")
        assert_lit(plane, [rgb] * 3)
    scene.frame_set(20)
    assert not light["gl_enabled"]
    assert data_paths(light) == ['["gl_enabled"]', '["gl_spot_cutoff"]']


def test_strings_cannot_be_keyed_and_say_so(factory_startup):
    for path in ("gl_state.separate_specular", "gl_state.normal_mode", "gl_state.color_material_mode"):
        with pytest.raises(TypeError, match="not animatable"):
            bpy.context.scene.keyframe_insert(path, frame=1)


def test_animation_render_of_keys_from_the_panel(factory_startup, tmp_path):
    """render(animation=True), as `blender -b file -a` runs it: frame 1 red LIGHT0 and a green
    LIGHT1 enabled; frame 2 LIGHT0 blue and LIGHT1 disabled (a recompile mid-render)."""
    scene = bpy.context.scene
    bpy.data.objects["Cube"].hide_render = True
    light, plane = gl_scene()
    bpy.ops.gl_lighting.light_add(index=1, directional=True)
    other = bpy.context.object
    other.gl_light.diffuse_rgb = (0.0, 1.0, 0.0)
    for frame, rgb, on in ((1, (1.0, 0.0, 0.0), True), (2, (0.0, 0.0, 1.0), False)):
        light.gl_light.diffuse_rgb = rgb
        light.keyframe_insert("gl_light.diffuse_rgb", frame=frame)
        other.gl_light.enabled = on
        other.keyframe_insert("gl_light.enabled", frame=frame)
    scene.frame_start, scene.frame_end = 1, 2
    scene.frame_set(1)
    exact_render.configure(scene, "cycles")
    scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = 48, 27, 100
    scene.render.filepath = str(tmp_path / "frame_")
    with exact_render._quiet():
        bpy.ops.render.render(animation=True, scene=scene.name)
    for frame, rgb in ((1, (AMBIENT + 0.8, AMBIENT + 0.8, AMBIENT)), (2, (AMBIENT, AMBIENT, AMBIENT + 0.8))):
        px = exact_render.read_exr(str(tmp_path / f"frame_{frame:04d}.exr"))
        inside = px[..., 3] > 0.999
        assert inside.sum() > 50, frame
        np.testing.assert_allclose(px[inside][:, :3], np.broadcast_to(rgb, px[inside][:, :3].shape), atol=1e-4)


def test_keys_survive_without_the_add_on(factory_startup, tmp_path, addon):
    """Looked at first, in the session; then saved, and read back with the add-on unregistered
    and scripts off: the keys are on ID properties the drivers read, so frame 1 is still red."""
    light, plane = gl_scene()
    for frame, rgb in ((1, (1.0, 0.0, 0.0)), (10, (0.0, 0.0, 1.0))):
        light.gl_light.diffuse_rgb = rgb
        light.keyframe_insert("gl_light.diffuse_rgb", frame=frame)
    bpy.context.scene.frame_set(1)
    assert_lit(plane, (AMBIENT + 0.8, AMBIENT, AMBIENT))
    path = str(tmp_path / "keyed.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    addon.unregister()
    try:
        bpy.ops.wm.open_mainfile(filepath=path, load_ui=False, use_scripts=False)
        assert not hasattr(bpy.types.Object, "gl_light")
        scene = bpy.context.scene
        scene.frame_set(10)
        scene.frame_set(1)
        assert_lit(bpy.data.objects["Plane"], (AMBIENT + 0.8, AMBIENT, AMBIENT))
        scene.frame_set(10)
        assert_lit(bpy.data.objects["Plane"], (AMBIENT, AMBIENT, AMBIENT + 0.8))
    finally:
        addon.register()


def test_factory_cube_and_light_keyed_from_the_panel(factory_startup):
    """The artist's own path: Use as GL Light on the factory 'Light', Apply on the 'Cube''s
    'Material', keys on the light's color from the panel. Each corner (flat cube: Blender's
    corner normals are the face normals n) is lit 0.04 + d_m·max(n·L, 0)·d_cl, L towards the
    light (GL_LIGHT0 positional, not attenuated, no specular material), d_m the factory Base
    Color 0.8 as its swatch shows it: sRGB-encoded by hand, 1.055·0.8^(1/2.4) − 0.055 = 0.906332."""
    light, cube = bpy.data.objects["Light"], bpy.data.objects["Cube"]
    bpy.context.view_layer.objects.active = light
    bpy.ops.gl_lighting.light_make()
    bpy.context.view_layer.objects.active = cube
    bpy.ops.gl_lighting.apply(scope="ACTIVE")
    for frame, rgb in ((1, (1.0, 0.0, 0.0)), (10, (0.0, 0.0, 1.0))):
        light.gl_light.diffuse_rgb = rgb
        light.keyframe_insert("gl_light.diffuse_rgb", frame=frame)
    me = cube.data
    p = np.array(light.matrix_world.translation)
    n_dot_l = []
    for poly in me.polygons:
        for li in poly.loop_indices:
            v = np.array(me.vertices[me.loops[li].vertex_index].co)
            n_dot_l.append(max(float(np.dot(poly.normal, (p - v) / np.linalg.norm(p - v))), 0.0))
    n_dot_l = np.array(n_dot_l)[:, None]
    scene = bpy.context.scene
    for frame, rgb in ((1, (1.0, 0.0, 0.0)), (10, (0.0, 0.0, 1.0)), (1, (1.0, 0.0, 0.0))):
        scene.frame_set(frame)
        got = lit(cube)[:, :3]
        assert got.shape == (len(me.loops), 3)  # one colour per corner
        np.testing.assert_allclose(got, AMBIENT + 0.906332 * n_dot_l * np.array(rgb), atol=1e-5)


def test_a_key_on_a_front_with_nothing_stored_yet_creates_the_stored_value(factory_startup):
    scene = bpy.context.scene
    assert "gl_clear_color" not in scene
    scene.gl_state.clear_color = (0.25, 0.5, 0.75, 1.0)  # the setter stores it...
    del scene["gl_clear_color"]  # ...as a file from before would not have it
    scene.keyframe_insert("gl_state.clear_color", frame=3)
    scene.frame_set(3)
    assert data_paths(scene) == ['["gl_clear_color"]']
    assert scene["gl_clear_color"].to_list() == pytest.approx([0.0, 0.0, 0.0, 0.0])  # GL's initial glClearColor


def test_a_key_moves_at_the_next_update_as_after_hover_i(factory_startup):
    """In the UI hover + I is followed by a depsgraph update, not a frame change: the decorator
    (drawn for the stored value) shows the key at once."""
    light, plane = gl_scene()
    bpy.context.view_layer.update()
    light.keyframe_insert("gl_light.diffuse_rgb", frame=1)
    light.keyframe_insert("gl_light.spot_exponent", frame=1)
    bpy.context.view_layer.update()
    assert data_paths(light) == ['["gl_diffuse"]', '["gl_spot_exponent"]']
    fc = animation.find_fcurve(light, '["gl_diffuse"]', 2)
    assert [tuple(k.co) for k in fc.keyframe_points] == [(1.0, 1.0)]  # LIGHT0's white, as keyed


def test_light_type_and_cone_keyed_from_the_panel(factory_startup):
    """Positional at (0, 0, 1) → directional along −Z (n·L from 1/√3 to 1); then a spot whose cone
    widens from 30° to 60° past the corners (54.7° off its axis; exponent 0, so 1 inside)."""
    light, plane = gl_scene(directional=False, at=(0.0, 0.0, 1.0))
    gl = light.gl_light
    scene = bpy.context.scene
    gl.light_type = "POSITIONAL"
    light.keyframe_insert("gl_light.light_type", frame=1)
    gl.light_type = "DIRECTIONAL"
    light.keyframe_insert("gl_light.light_type", frame=10)
    scene.frame_set(1)
    assert_lit(plane, [AMBIENT + 0.8 / math.sqrt(3.0)] * 3)
    scene.frame_set(10)
    assert light.data.type == "SUN"
    assert_lit(plane, [AMBIENT + 0.8] * 3)

    fc = animation.find_fcurve(light, '["gl_directional"]', 0)
    animation.fcurves(light).remove(fc)
    light["gl_directional"] = False
    gl.spot = True
    for frame, cone in ((20, 30.0), (30, 60.0)):
        gl.spot_cutoff = cone
        light.keyframe_insert("gl_light.spot_cutoff", frame=frame)
    for frame, rgb in ((20, AMBIENT), (30, AMBIENT + 0.8 / math.sqrt(3.0)), (20, AMBIENT)):
        scene.frame_set(frame)
        assert_lit(plane, [rgb] * 3)
    assert light.data.type == "SPOT" and math.degrees(light.data.spot_size) == pytest.approx(60.0, abs=1e-4)
