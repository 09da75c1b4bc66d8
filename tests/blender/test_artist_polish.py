"""The artist's path from the factory startup file, the details a first session trips over:
Apply takes the colour the Principled BSDF's Base Color showed as the GL diffuse, Use as GL Light says what it
changed on the Blender light, Set Up Exact Render is in sight, the Material tab speaks plainly,
and a refused Custom Properties value stops being reported once it is corrected. Every result
looked at in the same session."""
import math
import time

import numpy as np
import pytest

from blender_helpers import require_bpy
from test_artist_session import apply_to, gl_by_hand, lit_corners, render_error, use_as_gl_light

bpy = require_bpy()

from gl_lighting.blender.editing import live_updates  # noqa: E402


@pytest.fixture(autouse=True)
def registered(addon):
    yield addon


def principled(mat):
    return next(n for n in mat.node_tree.nodes if n.bl_idname == "ShaderNodeBsdfPrincipled")


# Base Color is scene-linear; its swatch shows the sRGB encoding (IEC 61966-2-1: 12.92·c below
# 0.0031308, else 1.055·c^(1/2.4) - 0.055), which is the display value GL keeps. By hand:
# 0.8 -> 1.055·0.8^(1/2.4) - 0.055 = 0.906332; 0.6 -> 0.797738; 0.25 -> 0.537099;
# 0.002 (below the threshold) -> 12.92·0.002 = 0.02584
FACTORY_DIFFUSE = (0.906332, 0.906332, 0.906332, 1.0)


def test_apply_takes_the_base_color_as_gl_diffuse(factory_startup, capsys):
    light, cube = bpy.data.objects["Light"], bpy.data.objects["Cube"]
    mat = cube.active_material
    bsdf = principled(mat)
    assert tuple(bsdf.inputs["Base Color"].default_value) == pytest.approx((0.8, 0.8, 0.8, 1.0))  # the factory's
    bsdf.inputs["Base Color"].default_value = (0.6, 0.25, 0.002, 1.0)
    bsdf.inputs["Alpha"].default_value = 0.75  # not a colour: kept as it is
    bpy.context.view_layer.update()
    use_as_gl_light(light)
    capsys.readouterr()
    apply_to(cube)
    out = capsys.readouterr().out
    assert "GL Diffuse from the Principled BSDF's Base Color, as its swatch showed it" in out
    assert "0.8 becomes 0.906): 'Material'" in out
    bpy.context.view_layer.update()
    for face in ("front", "back"):
        assert tuple(mat[f"gl_{face}_diffuse"]) == pytest.approx((0.797738, 0.537099, 0.02584, 0.75), abs=1e-6)
        assert tuple(mat[f"gl_{face}_ambient"]) == pytest.approx((0.2, 0.2, 0.2, 1.0))  # GL's initial
    # the lit colours are GL's equation with that diffuse: at a corner facing the light,
    # 0.2 x 0.2 (scene ambient) + (n.L) x 0.797738 in red, computed by hand in gl_by_hand
    np.testing.assert_allclose(lit_corners(cube)[:, :3], gl_by_hand(cube, light, bpy.data.objects["Camera"], mat)[:, :3],
                               atol=1e-5)
    assert lit_corners(cube)[:, 0].max() > 0.04 + 0.797738 * 0.5
    # the user's nodes are kept aside as before, the Principled BSDF with its colour
    assert tuple(principled(mat).inputs["Base Color"].default_value) == pytest.approx((0.6, 0.25, 0.002, 1.0))
    # only the first time: a later Apply keeps the GL diffuse the artist has since set
    mat.gl_material.front_diffuse = (0.1, 0.2, 0.3, 1.0)
    principled(mat).inputs["Base Color"].default_value = (1.0, 1.0, 0.0, 1.0)
    apply_to(cube)
    assert "Base Color" not in capsys.readouterr().out
    assert tuple(mat["gl_front_diffuse"]) == pytest.approx((0.1, 0.2, 0.3, 1.0), abs=1e-7)
    assert render_error(bpy.context.scene) <= 0.5


def test_the_factory_base_color_shows_the_same_after_apply(factory_startup):
    """The factory Base Color, 0.8 scene-linear, shows as 0.906 in its swatch: the GL Diffuse is
    0.906, and its swatch (COLOR_GAMMA: the numbers unconverted) shows 0.906 too."""
    light, cube = bpy.data.objects["Light"], bpy.data.objects["Cube"]
    bpy.context.view_layer.update()
    use_as_gl_light(light)
    apply_to(cube)
    mat = cube.active_material
    assert tuple(mat["gl_front_diffuse"]) == pytest.approx(FACTORY_DIFFUSE, abs=1e-6)
    assert tuple(mat["gl_back_diffuse"]) == pytest.approx(FACTORY_DIFFUSE, abs=1e-6)
    # what the two swatches draw: Base Color is a COLOR (scene-linear, sRGB-encoded on screen),
    # the GL Diffuse a COLOR_GAMMA (display values as they are)
    assert principled(mat).inputs["Base Color"].bl_rna.properties["default_value"].subtype == "COLOR"
    assert mat.gl_material.bl_rna.properties["front_diffuse"].subtype == "COLOR_GAMMA"
    assert tuple(mat.gl_material.front_diffuse) == pytest.approx(FACTORY_DIFFUSE, abs=1e-6)
    assert tuple(mat.gl_material.front_diffuse_rgb) == pytest.approx(FACTORY_DIFFUSE[:3], abs=1e-6)
    assert mat.gl_material.bl_rna.properties["front_diffuse_rgb"].subtype == "COLOR_GAMMA"


def test_a_textured_base_color_leaves_gl_initial_diffuse(factory_startup):
    light, cube = bpy.data.objects["Light"], bpy.data.objects["Cube"]
    mat = cube.active_material
    tex = mat.node_tree.nodes.new("ShaderNodeTexChecker")
    mat.node_tree.links.new(tex.outputs["Color"], principled(mat).inputs["Base Color"])
    principled(mat).inputs["Base Color"].default_value = (1.0, 0.0, 0.0, 1.0)
    bpy.context.view_layer.update()
    use_as_gl_light(light)
    apply_to(cube)
    assert tuple(mat["gl_front_diffuse"]) == pytest.approx((0.8, 0.8, 0.8, 1.0), abs=1e-7)


def _type_in_custom_properties(idb, name, value):
    """What the Custom Properties panel does: the value, then an update of the ID."""
    idb[name] = value
    idb.update_tag()
    bpy.context.view_layer.update()


def test_a_refused_value_stops_being_reported_once_corrected(factory_startup):
    """A cutoff of 95 typed into Custom Properties is GL_INVALID_VALUE: GL ignores it and the
    factory light stays a point light (cutoff 180); the refusal is reported. The artist types 180:
    that is the correction, and the report goes, although 180 is also the value written back."""
    light = bpy.data.objects["Light"]
    bpy.context.view_layer.update()
    use_as_gl_light(light)
    bpy.context.view_layer.update()
    _type_in_custom_properties(light, "gl_spot_cutoff", 95.0)
    assert light["gl_spot_cutoff"] == 180.0
    for _ in range(3):  # idle updates keep it shown
        message = live_updates.scene_message(bpy.context.scene)
        assert message and "objects['Light'].gl_spot_cutoff = 95" in message and "stays 180" in message
        bpy.context.view_layer.update()
    light.update_tag()  # the write-back's own update, at once, as the UI may deliver it: not a correction
    bpy.context.view_layer.update()
    assert live_updates.scene_message(bpy.context.scene) is not None
    time.sleep(live_updates.ECHO_SECONDS + 0.05)  # an artist takes longer than that to type a value
    _type_in_custom_properties(light, "gl_spot_cutoff", 180.0)
    assert live_updates.scene_message(bpy.context.scene) is None
    # and through the panel, a different valid value, as before
    _type_in_custom_properties(light, "gl_spot_cutoff", -3.0)
    assert live_updates.scene_message(bpy.context.scene) is not None
    light.gl_light.spot = True
    bpy.context.view_layer.update()
    assert live_updates.scene_message(bpy.context.scene) is None and light.data.type == "SPOT"


def test_use_as_gl_light_says_what_it_changed_on_the_factory_light(factory_startup, capsys):
    """The factory Light is a 1000 W point light with shadows, 7.24 m from the origin. As
    GL_LIGHT0 (white diffuse 1, no attenuation) it is lit by the GL trees, and the Blender light
    is set to show GL's diffuse term to non-GL materials: a point light of P watts lights a white
    surface facing it at r metres with P / (4 π² r²) (measured in Cycles), so P = 4 π² r², and
    no shadows. The operator reports both changes."""
    light = bpy.data.objects["Light"]
    bpy.context.view_layer.update()
    r = light.matrix_world.translation.length
    assert (light.data.type, light.data.energy, light.data.use_shadow) == ("POINT", 1000.0, True)
    assert r == pytest.approx(7.2445, abs=1e-4)
    capsys.readouterr()
    with bpy.context.temp_override(object=light, active_object=light, selected_objects=[light]):
        assert bpy.ops.gl_lighting.light_make() == {"FINISHED"}
    power = 4.0 * math.pi ** 2 * r * r
    assert light.data.energy == pytest.approx(power, rel=1e-6) and light.data.use_shadow is False
    assert light.data.type == "POINT" and tuple(light.data.color) == (1.0, 1.0, 1.0)
    report = capsys.readouterr().out  # the operator's INFO report, as the status bar shows it
    assert "'Light' is GL_LIGHT0" in report
    assert f"power 1000 W → {power:g} W" in report and "shadow on → off" in report and "type" not in report


def _panel_text(panel, ctx):
    from test_addon_ui import draw

    return draw(panel, ctx)


def test_the_factory_session_finds_set_up_exact_render_and_plain_words(factory_startup):
    from types import SimpleNamespace

    from gl_lighting.blender.editing.panels import property_tabs as tabs, status

    light, cube = bpy.data.objects["Light"], bpy.data.objects["Cube"]
    bpy.context.view_layer.update()
    use_as_gl_light(light)
    apply_to(cube)
    ctx = SimpleNamespace(object=cube, light=None, material=cube.active_material, scene=bpy.context.scene,
                          view_layer=bpy.context.view_layer)
    log = _panel_text(tabs.MATERIAL_PT_gl_material, ctx)
    labels = [t for k, t in log if k == "label"]
    assert status.UP_TO_DATE in labels and not any("State key" in t or "state" in t.lower() for t in labels)
    # the factory file's AgX view changes GL's look: the warning offers the whole exact render
    # setup right there, in the Material tab as in the Scene tab
    assert ("operator", "gl_lighting.setup_exact_render") in log
    scene_log = _panel_text(tabs.SCENE_PT_gl_lighting, ctx)
    assert ("operator", "gl_lighting.setup_exact_render") in scene_log
    assert bpy.ops.gl_lighting.setup_exact_render() == {"FINISHED"}
    log = _panel_text(tabs.MATERIAL_PT_gl_material, ctx)
    assert ("operator", "gl_lighting.setup_exact_render") not in log  # nothing left to warn about
    # stale, with live updates off: plain words, the key in the closed sub-panel
    bpy.context.scene.gl_state.live_update = False
    cube.active_material.gl_material.front_shininess = 12.0
    labels = [t for k, t in _panel_text(tabs.MATERIAL_PT_gl_material, ctx) if k == "label"]
    assert status.STALE in labels
    details = [t for k, t in _panel_text(tabs.MATERIAL_PT_gl_compiled, ctx) if k == "label"]
    assert details[0].startswith("State key: GL smooth none L0p") and details[1].startswith("Compiled for: GL ")
    assert details[0][len("State key: "):] != details[1][len("Compiled for: "):]
