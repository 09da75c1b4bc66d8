"""What the operators tell the user: Apply in a scene without a GL light warns and can add one
(GL's initial GL_LIGHT0, from the viewer), every operator that does nothing says why, and a long
recompile leaves a status message. Reports are read where Blender prints them (stdout)."""
import numpy as np
import pytest

from blender_helpers import require_bpy

bpy = require_bpy()

from gl_lighting.blender import stored_state  # noqa: E402
from gl_lighting.blender.editing import live_updates, progress  # noqa: E402
from gl_lighting.blender.scene_io import importer  # noqa: E402
from gl_lighting.core import scene as sc  # noqa: E402
from blender_helpers import scene_dict  # noqa: E402
from test_artist_session import TOLERANCE, apply_to, invalid_drivers, render_error  # noqa: E402


@pytest.fixture(autouse=True)
def registered(addon):
    yield addon


def on(obj, op, **kw):
    with bpy.context.temp_override(object=obj, active_object=obj, selected_objects=[obj]):
        return op(**kw)


def test_apply_without_a_gl_light_warns(factory_startup, capfd):
    cube = bpy.data.objects["Cube"]
    capfd.readouterr()
    apply_to(cube)
    out = capfd.readouterr().out
    assert "no GL light in the scene" in out and "Add GL_LIGHT0" in out
    assert not any(stored_state.is_gl_light(o) for o in bpy.data.objects)


def test_apply_can_add_gl_light0_from_the_viewer(factory_startup):
    cube, camera = bpy.data.objects["Cube"], bpy.data.objects["Camera"]
    bpy.context.view_layer.update()
    assert on(cube, bpy.ops.gl_lighting.apply, scope="ACTIVE", add_light=True) == {"FINISHED"}
    lights = [o for o in bpy.data.objects if stored_state.is_gl_light(o)]
    assert len(lights) == 1 and lights[0]["gl_index"] == 0 and lights[0]["gl_directional"]
    # GL's initial GL_LIGHT0 is (0, 0, 1, 0) in eye space: its +Z is the camera's
    np.testing.assert_allclose(np.array(lights[0].matrix_world.to_3x3().col[2]),
                               np.array(camera.matrix_world.to_3x3().col[2]), atol=1e-6)
    assert bpy.context.view_layer.objects.active == cube  # Apply's own selection is kept
    bpy.context.view_layer.update()
    assert invalid_drivers() == []
    assert render_error(bpy.context.scene) <= TOLERANCE


def test_apply_with_the_added_light_is_one_undo_step(factory_startup):
    cube = bpy.data.objects["Cube"]
    bpy.ops.ed.undo_push(message="before Apply")
    with bpy.context.temp_override(object=cube, active_object=cube, selected_objects=[cube]):
        assert bpy.ops.gl_lighting.apply("EXEC_DEFAULT", True, scope="ACTIVE", add_light=True) == {"FINISHED"}
    assert "GL_LIGHT0" in bpy.data.objects
    bpy.ops.ed.undo()
    assert "GL_LIGHT0" not in bpy.context.scene.objects
    assert not stored_state.is_gl_material(bpy.data.materials["Material"])


def test_apply_again_says_it_is_up_to_date(factory_startup, capfd):
    cube = bpy.data.objects["Cube"]
    on(bpy.data.objects["Light"], bpy.ops.gl_lighting.light_make)
    apply_to(cube)
    capfd.readouterr()
    apply_to(cube)
    assert "up to date: nothing to rebuild" in capfd.readouterr().out


def test_operators_that_do_nothing_say_why(factory_startup, capfd):
    light = bpy.data.objects["Light"]
    capfd.readouterr()
    assert bpy.ops.gl_lighting.compile() == {"CANCELLED"}
    assert "no GL material in the scene" in capfd.readouterr().out
    assert on(light, bpy.ops.gl_lighting.light_make) == {"FINISHED"}
    assert on(light, bpy.ops.gl_lighting.light_make) == {"CANCELLED"}
    assert "'Light' is GL_LIGHT0 already" in capfd.readouterr().out
    assert on(bpy.data.objects["Cube"], bpy.ops.gl_lighting.remove, scope="ACTIVE") == {"CANCELLED"}
    assert "nothing to remove" in capfd.readouterr().out
    with pytest.raises(RuntimeError, match="no material to apply"):  # an error report raises in Python
        on(bpy.data.objects["Camera"], bpy.ops.gl_lighting.apply, scope="ACTIVE")


def test_a_long_recompile_leaves_a_status_message(monkeypatch):
    monkeypatch.setattr(progress, "SHOW_PROGRESS", 0.0)
    monkeypatch.setattr(progress, "LONG", 0.0)  # every compile counts as long here
    built = importer.build_scene(sc.scene_from_dict(scene_dict()), method="smooth")
    live_updates.refresh(built.scene)
    progress.last_message.pop(built.scene.name, None)
    bpy.data.objects["GL_LIGHT1"].gl_light.spot = False
    message = progress.last_message[built.scene.name]
    assert message.startswith("GL Lighting: 1 material(s) recompiled in ")


def test_apply_with_every_gl_light_disabled_says_so(factory_startup, capfd):
    light, cube = bpy.data.objects["Light"], bpy.data.objects["Cube"]
    on(light, bpy.ops.gl_lighting.light_make)
    light.gl_light.enabled = False
    capfd.readouterr()
    assert on(cube, bpy.ops.gl_lighting.apply, scope="ACTIVE", add_light=True) == {"FINISHED"}
    assert "every GL light is disabled" in capfd.readouterr().out
    assert [o.name for o in bpy.data.objects if stored_state.is_gl_light(o)] == ["Light"]  # none added
