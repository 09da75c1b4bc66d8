"""The add-on's ownership tag must not collide with any GL field it stores on the same ID."""
from blender_helpers import require_bpy

bpy = require_bpy()

from gl_lighting.blender import stored_state  # noqa: E402
from gl_lighting.core import scene as sc  # noqa: E402


def test_the_tag_is_not_a_gl_field():
    names = set(stored_state.LIGHT_PROPS) | set(stored_state.MATERIAL_PROPS) | set(stored_state.SCENE_PROPS)
    assert stored_state.GL_TAG not in names


def test_write_scene_keeps_the_lighting_flag_and_the_tag():
    scene = bpy.context.scene
    stored_state.write_scene(scene, sc.scene_from_dict({"format": "gl-lighting-scene", "version": 1, "lighting": False}))
    assert scene["gl_lighting"] is False or scene["gl_lighting"] == 0
    assert scene[stored_state.GL_TAG] == "scene"
    assert stored_state.read_scene(scene).lighting is False
