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
