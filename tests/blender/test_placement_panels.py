"""The panels show a light re-specified between draws: the Object tab's GL Draw State lists the
placement an object sees each light at, and the placement's Light tab says whose placement it
is and how many objects see it, without calling it an index clash."""
import pytest

from blender_helpers import require_bpy

bpy = require_bpy()

from test_addon_ui import draw, light_context  # noqa: E402
from test_light_placements import MOVED_0, _two_balls  # noqa: E402
from gl_lighting.blender.editing.panels import draw_state_tab, property_tabs  # noqa: E402
from gl_lighting.blender.scene_io import importer  # noqa: E402
from gl_lighting.core import scene as sc  # noqa: E402


@pytest.fixture(autouse=True)
def registered(addon):
    yield addon


def _object_context(obj):
    from types import SimpleNamespace

    return SimpleNamespace(object=obj, scene=bpy.context.scene, view_layer=bpy.context.view_layer)


def test_the_panels_show_placements(factory_startup):
    built = importer.build_scene(sc.scene_from_dict(_two_balls(MOVED_0, n_placed=2)))
    first, placed = built.objects[0], built.objects[1]
    log = draw(draw_state_tab.OBJECT_PT_gl_draw_state, _object_context(placed))
    assert ("id_prop", "gl_light0_placement") in log
    assert ("id_prop", "gl_light0_placement") not in draw(draw_state_tab.OBJECT_PT_gl_draw_state,
                                                          _object_context(first))
    placement = placed["gl_light0_placement"]
    labels = [t for kind, t in draw(property_tabs.DATA_PT_gl_light, light_context(placement)) if kind == "label"]
    assert "Placement of GL_LIGHT0, seen by 2 object(s) in place of the scene's" in labels
    assert not any("each index may appear once" in t for t in labels)
    scene_light = bpy.data.objects["GL_LIGHT0"]
    labels = [t for kind, t in draw(property_tabs.DATA_PT_gl_light, light_context(scene_light)) if kind == "label"]
    assert not any("each index may appear once" in t or "Placement" in t for t in labels)


def _render_matches_export():
    from gl_lighting.blender.scene_io import exact_render, exporter
    from gl_lighting.core import compare, render

    blender = exact_render.render(bpy.context.scene)
    s = sc.scene_from_dict(exporter.export_to_dict(bpy.context.scene))
    ref = render.render(s, None)
    mask = render.comparable(ref, blender.coverage, None)
    assert mask.sum() > 1000 and compare.compare(blender.rgba, ref.rgba, mask).max_error_255 <= 0.5
    return blender.rgba, s


def test_re_specify_a_light_for_the_selected_object_and_back(factory_startup):
    """The Object tab's Re-specify GL_LIGHT0 on one of two balls: a placement only it sees;
    turned, it lights that ball alone (as GL after a glLight under another modelview); See the
    Scene's Light puts the ball back."""
    d = _two_balls({}, n_placed=1)
    d["objects"][1]["state"] = None
    built = importer.build_scene(sc.scene_from_dict(d))
    bpy.data.objects["Cube"].hide_render = True
    first, ball = built.objects
    before, _s = _render_matches_export()
    log = draw(draw_state_tab.OBJECT_PT_gl_draw_state, _object_context(ball))
    assert ("operator", "gl_lighting.light_placement_add") in log
    with bpy.context.temp_override(object=ball, active_object=ball, selected_objects=[ball]):
        assert bpy.ops.gl_lighting.light_placement_add(index=0) == {"FINISHED"}
    placement = ball["gl_light0_placement"]
    assert placement.name == "GL_LIGHT0 placement" and "gl_light0_placement" not in first
    placement.rotation_euler.rotate_axis("Y", 0.9)
    bpy.context.view_layer.update()
    turned, s = _render_matches_export()
    assert s.draw_state(s.objects[1]).lights[0].light.position != s.lights[0].light.position
    assert s.objects[0].state is None
    assert ("operator", "gl_lighting.light_placement_clear") in draw(draw_state_tab.OBJECT_PT_gl_draw_state,
                                                                     _object_context(ball))
    with bpy.context.temp_override(object=ball, active_object=ball, selected_objects=[ball]):
        assert bpy.ops.gl_lighting.light_placement_clear(index=0) == {"FINISHED"}
    bpy.context.view_layer.update()
    back, _s = _render_matches_export()
    assert abs(back - before).max() * 255 < 0.01 and abs(turned - before).max() * 255 > 5


def test_a_deleted_placement_shows_in_the_panel(factory_startup):
    built = importer.build_scene(sc.scene_from_dict(_two_balls(MOVED_0)))
    placed = built.objects[1]
    bpy.data.objects.remove(placed["gl_light0_placement"])
    labels = [t for kind, t in draw(draw_state_tab.OBJECT_PT_gl_draw_state, _object_context(placed))
              if kind == "label"]
    assert any("objects['placed0'].gl_light0_placement" in t and "must be a placement of GL_LIGHT0" in t
               for t in labels), labels
