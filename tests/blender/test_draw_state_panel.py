"""The Object tab's "GL Draw State" panel on the factory startup file: every field "As Scene"
until set, a set field is the object's own ID property, the scene recompiles live, undo puts it
back, and a saved file renders the same with the add-on unregistered and scripts off. Expected
colours are GL's equation by hand (test_artist_session.gl_by_hand) or, unlit, glColor clamped."""
import numpy as np
import pytest

from blender_helpers import require_bpy

bpy = require_bpy()

import gl_lighting  # noqa: E402
from gl_lighting.blender import stored_state  # noqa: E402
from gl_lighting.blender.editing import draw_state_props  # noqa: E402
from gl_lighting.blender.editing.panels import draw_state_tab  # noqa: E402
from gl_lighting.blender.nodegen import per_vertex  # noqa: E402
from gl_lighting.blender.scene_io import exact_render  # noqa: E402
from test_addon_ui import draw, fields  # noqa: E402
from test_artist_session import factory_gl_cube, gl_by_hand, lit_corners, render_error  # noqa: E402

TOLERANCE = 0.5


@pytest.fixture(autouse=True)
def registered(addon):
    yield addon


def _object_context(obj):
    from types import SimpleNamespace

    return SimpleNamespace(object=obj, scene=bpy.context.scene, view_layer=bpy.context.view_layer)


def _tree_groups(obj):
    tree = per_vertex.our_modifier(obj).node_group
    return sorted(n.node_tree.name for n in tree.nodes if n.bl_idname == "GeometryNodeGroup"
                  and stored_state.is_own(n.node_tree, "lighting"))


def test_panel_shows_every_field_as_scene_on_the_factory_cube(factory_startup):
    _light, cube = factory_gl_cube()
    log = draw(draw_state_tab.OBJECT_PT_gl_draw_state, _object_context(cube))
    drawn = fields(log)
    assert set(draw_state_props.FIELDS) <= set(drawn) and "own_ambient" in drawn and "light0" in drawn
    for name in draw_state_props.FIELDS + ("light0",):
        assert getattr(cube.gl_draw, name) == "SCENE", name
    assert not any(k in stored_state.OBJECT_PROPS for k in cube.keys())


def test_lighting_off_on_the_factory_cube_recompiles_live_and_shows_gl_color(factory_startup):
    light, cube = factory_gl_cube()
    mat = cube.active_material
    lit = gl_by_hand(cube, light, bpy.data.objects["Camera"], mat)
    np.testing.assert_allclose(lit_corners(cube)[:, :3], lit[:, :3], atol=1e-5)
    cube.gl_draw.lighting = "FALSE"
    assert cube["gl_lighting"] is False or cube["gl_lighting"] == 0
    bpy.context.view_layer.update()
    # unlit: glColor, which Apply leaves at GL's initial current colour (1, 1, 1, 1)
    np.testing.assert_allclose(lit_corners(cube), np.ones((len(cube.data.loops), 4)), atol=1e-6)
    assert any("unlit" in g for g in _tree_groups(cube))
    cube.gl_draw.lighting = "SCENE"
    assert "gl_lighting" not in cube
    bpy.context.view_layer.update()
    np.testing.assert_allclose(lit_corners(cube)[:, :3], lit[:, :3], atol=1e-5)


def test_flat_and_two_sided_copy_beside_the_smooth_cube_renders_as_the_reference(factory_startup):
    _light, cube = factory_gl_cube()  # quads: the flat copy's exported through GL_QUADS' vertex
    other = cube.copy()  # shares 'Material' and the mesh
    other.location = (2.5, 0.0, 0.0)
    bpy.context.collection.objects.link(other)
    bpy.context.view_layer.update()
    other.gl_draw.shade_model = "FLAT"
    other.gl_draw.two_side = "TRUE"
    other.gl_draw.normal_mode = "NORMALIZE"
    bpy.context.view_layer.update()
    assert (other["gl_shade_model"], bool(other["gl_two_side"]), other["gl_normal_mode"]) == \
        ("flat", True, "normalize")
    assert any(" flat " in g for g in _tree_groups(other)) and not any(" flat " in g for g in _tree_groups(cube))
    assert render_error(bpy.context.scene, size=(128, 72), method=None) <= TOLERANCE


def test_a_light_switched_off_for_one_object(factory_startup):
    light, cube = factory_gl_cube()
    cube.gl_draw.light0 = "FALSE"
    bpy.context.view_layer.update()
    assert cube["gl_light0_enabled"] in (False, 0)
    # no light: emission + scene ambient x material ambient (GL 2.1 §2.14.1), by hand
    mat = cube.active_material
    e = np.array(mat["gl_front_emission"][:3])
    a = np.array(bpy.context.scene["gl_ambient"][:3]) * np.array(mat["gl_front_ambient"][:3])
    np.testing.assert_allclose(lit_corners(cube)[:, :3], np.tile(np.clip(e + a, 0, 1), (len(cube.data.loops), 1)),
                               atol=1e-6)
    assert render_error(bpy.context.scene, method=None) <= TOLERANCE


def test_an_edit_undoes(factory_startup):
    _light, cube = factory_gl_cube()
    bpy.ops.ed.undo_push(message="before")
    cube.gl_draw.shade_model = "FLAT"
    bpy.ops.ed.undo_push(message="flat")
    bpy.context.view_layer.update()
    assert bpy.data.objects["Cube"]["gl_shade_model"] == "flat"
    bpy.ops.ed.undo()
    cube = bpy.data.objects["Cube"]
    assert "gl_shade_model" not in cube and cube.gl_draw.shade_model == "SCENE"
    assert not any(" flat " in g for g in _tree_groups(cube))


def test_saved_file_with_object_states_renders_the_same_without_the_add_on(factory_startup, tmp_path):
    _light, cube = factory_gl_cube()
    other = cube.copy()
    other.location = (2.5, 0.0, 0.0)
    bpy.context.collection.objects.link(other)
    other.gl_draw.shade_model = "FLAT"
    other.gl_draw.own_ambient = True
    other.gl_draw.ambient = (0.6, 0.1, 0.1, 1.0)
    cube.gl_draw.lighting = "FALSE"
    bpy.context.view_layer.update()
    scene = bpy.context.scene
    scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = 96, 54, 100
    assert render_error(scene, method=None) <= TOLERANCE
    before = exact_render.render(scene).rgba
    other_name = other.name
    path = str(tmp_path / "states.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    gl_lighting.unregister()
    try:
        bpy.ops.wm.read_homefile(use_empty=True)
        bpy.ops.wm.open_mainfile(filepath=path, load_ui=False, use_scripts=False)
        after = exact_render.render(bpy.context.scene).rgba
        assert np.array_equal(after, before) and (after[..., 3] > 0).sum() > 500
        # the object's own ambient is live through its driver, add-on or not
        bpy.data.objects[other_name]["gl_ambient"] = [0.0, 0.0, 0.0, 1.0]
        bpy.data.objects[other_name].update_tag()
        assert np.abs(exact_render.render(bpy.context.scene).rgba - before).max() > 0.01
    finally:
        gl_lighting.register()


def test_culling_front_faces_of_the_factory_cube_shows_its_inside(factory_startup):
    """glCullFace(GL_FRONT) on the Cube: the faces toward the camera go (the tree deletes them),
    the inside of the far faces shows, lit one-sided with the front material, as the reference."""
    _light, cube = factory_gl_cube()
    scene = bpy.context.scene
    lit_before = lit_corners(cube)
    cube.gl_draw.cull_face = "FRONT"
    bpy.context.view_layer.update()
    assert cube["gl_cull_face"] == "front"
    me = cube.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    assert 0 < len(me.polygons) < len(cube.data.polygons) and len(lit_before) == len(cube.data.loops)
    assert render_error(scene, method=None) <= TOLERANCE
    cube.gl_draw.cull_face = "SCENE"
    bpy.context.view_layer.update()
    assert len(cube.evaluated_get(bpy.context.evaluated_depsgraph_get()).data.polygons) == len(cube.data.polygons)


def test_an_invalid_value_typed_in_custom_properties_is_ignored_as_gl_ignores_it(factory_startup):
    """glShadeModel(GL_FACETED) is GL_INVALID_ENUM and changes nothing: typed into the Custom
    Properties panel, the last valid value is written back and the refusal is shown."""
    from gl_lighting.blender.editing import live_updates

    _light, cube = factory_gl_cube()
    cube.gl_draw.shade_model = "FLAT"
    bpy.context.view_layer.update()
    cube["gl_shade_model"] = "faceted"
    cube.update_tag()
    bpy.context.view_layer.update()
    assert cube["gl_shade_model"] == "flat"
    message = live_updates.scene_message(bpy.context.scene)
    assert message and "objects['Cube'].gl_shade_model" in message and "faceted" in message
