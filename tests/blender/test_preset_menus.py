"""Preset menus in the GL Material and GL Light panel headers, from the factory startup file in
one session: a bundled preset applied to the Cube's own Material renders what the preset file
says (the core reference of the exported scene), to several selected objects at once, a light
preset on the factory Light; the user's own presets saved, applied and removed; a damaged
preset file refused with nothing changed; undo."""
import json
from pathlib import Path

import pytest

from blender_helpers import require_bpy
from test_addon_ui import FakeLayout, draw, light_context, material_context
from test_artist_session import apply_to, render_error, use_as_gl_light

bpy = require_bpy()

from gl_lighting.blender import stored_state  # noqa: E402
from gl_lighting.blender.editing import presets_menu  # noqa: E402
from gl_lighting.core import presets  # noqa: E402

ROOT = Path(__file__).resolve().parents[2] / "presets"
TEAPOTS = ROOT / "materials" / "redbook-teapots.json"
LIGHTS = ROOT / "lights" / "redbook.json"


@pytest.fixture(autouse=True)
def registered(addon, tmp_path, monkeypatch):
    monkeypatch.setenv("GL_LIGHTING_USER_PRESETS", str(tmp_path / "user"))
    yield addon


def apply_preset(objs, path, name, scope="ACTIVE"):
    bpy.context.view_layer.objects.active = objs[0]
    for o in bpy.context.view_layer.objects:
        o.select_set(o in objs)
    return bpy.ops.gl_lighting.preset_apply("EXEC_DEFAULT", True, path=str(path), preset=name, scope=scope)


def stored_pair(mat):
    return {face: {ch: stored_state.read_material_value(mat, f"gl_{face}_{ch}")
                   for ch in (*stored_state.MATERIAL_CHANNELS, "shininess")} for face in stored_state.FACES}


def preset_pair(path, name):
    pair = presets.load(path).materials[name]
    return {face: {ch: getattr(getattr(pair, face), ch) for ch in (*stored_state.MATERIAL_CHANNELS, "shininess")}
            for face in stored_state.FACES}


def same(a, b, tol=1e-6):
    """Stored values are float32: equal within their precision."""
    for face in a:
        for ch, v in a[face].items():
            w = b[face][ch]
            vs, ws = (v, w) if isinstance(v, tuple) else ((v,), (w,))
            assert all(abs(x - y) <= tol * max(1.0, abs(y)) for x, y in zip(vs, ws)), (face, ch, v, w)


def test_a_bundled_material_preset_on_the_factory_cube_renders_as_the_file_says(factory_startup):
    cube, light = bpy.data.objects["Cube"], bpy.data.objects["Light"]
    use_as_gl_light(light)
    assert apply_preset([cube], TEAPOTS, "ruby") == {"FINISHED"}
    mat = cube.active_material
    assert mat.name == "Material" and stored_state.is_gl_material(mat)  # the user's own material, made GL
    same(stored_pair(mat), preset_pair(TEAPOTS, "ruby"))
    assert render_error(bpy.context.scene) <= 0.5


def test_a_preset_on_every_selected_object(factory_startup):
    cube = bpy.data.objects["Cube"]
    use_as_gl_light(bpy.data.objects["Light"])
    bpy.ops.mesh.primitive_uv_sphere_add(location=(3, 0, 0))
    ball = bpy.context.object  # no material yet: it gets one
    assert apply_preset([cube, ball], TEAPOTS, "gold", scope="SELECTED") == {"FINISHED"}
    for o in (cube, ball):
        same(stored_pair(o.active_material), preset_pair(TEAPOTS, "gold"))
    assert apply_preset([ball], TEAPOTS, "jade") == {"FINISHED"}  # ACTIVE: the ball's only
    same(stored_pair(ball.active_material), preset_pair(TEAPOTS, "jade"))
    same(stored_pair(cube.active_material), preset_pair(TEAPOTS, "gold"))


def test_a_light_preset_keeps_the_light_where_it_is(factory_startup):
    light = bpy.data.objects["Light"]
    use_as_gl_light(light)
    where = light.matrix_world.copy()
    assert apply_preset([light], LIGHTS, "Example 5-3 spotlight") == {"FINISHED"}
    # Example 5-3: cutoff 45, exponent 2, attenuation 1.5 + 0.5 d + 0.2 d^2, ambient 0.2
    assert stored_state.read_light_value(light, "gl_spot_cutoff") == 45.0
    assert stored_state.read_light_value(light, "gl_spot_exponent") == 2.0
    assert [stored_state.read_light_value(light, f"gl_{k}_attenuation") for k in ("constant", "linear", "quadratic")] \
        == pytest.approx([1.5, 0.5, 0.2])
    assert stored_state.read_light_value(light, "gl_ambient")[:3] == pytest.approx((0.2, 0.2, 0.2))
    assert light.data.type == "SPOT" and light.matrix_world == where
    assert stored_state.read_light_value(light, "gl_index") == 0  # its own GL_LIGHTi


def test_save_apply_and_remove_a_preset_of_ones_own(factory_startup):
    cube = bpy.data.objects["Cube"]
    use_as_gl_light(bpy.data.objects["Light"])
    apply_to(cube)
    mat = cube.active_material
    mat.gl_material.front_diffuse = (0.1, 0.6, 0.3, 1.0)
    mat.gl_material.front_shininess = 12.5
    with bpy.context.temp_override(object=cube, active_object=cube, selected_objects=[cube]):
        assert bpy.ops.gl_lighting.preset_save(kind="materials", preset="my green") == {"FINISHED"}
    user = presets_menu.user_dir() / presets_menu.USER_FILE["materials"]
    lib = presets.load(user)  # a presets file like the bundled ones
    assert lib.materials["my green"].front.diffuse == pytest.approx((0.1, 0.6, 0.3, 1.0))
    assert lib.materials["my green"].front.shininess == 12.5
    assert any(path == str(user) for path, _, _ in presets_menu.libraries("materials"))
    bpy.ops.mesh.primitive_uv_sphere_add(location=(3, 0, 0))
    ball = bpy.context.object
    assert apply_preset([ball], user, "my green") == {"FINISHED"}
    same(stored_pair(ball.active_material), stored_pair(mat))
    assert bpy.ops.gl_lighting.preset_remove(kind="materials", preset="my green") == {"FINISHED"}
    assert "my green" not in presets.load(user).materials
    assert bpy.ops.gl_lighting.preset_remove(kind="materials", preset="ruby") == {"CANCELLED"}  # bundled stay


def test_a_damaged_preset_file_is_refused_and_nothing_changes(factory_startup, tmp_path):
    cube = bpy.data.objects["Cube"]
    bad = json.loads(TEAPOTS.read_text())
    bad["materials"]["ruby"]["front"]["shininess"] = 300
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(bad))
    before = dict(cube.active_material.items())
    with pytest.raises(RuntimeError, match=r"materials\.ruby\.front\.shininess = 300: must be in \[0, 128\]"):
        apply_preset([cube], path, "ruby")
    assert dict(cube.active_material.items()) == before


def test_undo_gives_the_material_back(factory_startup):
    cube = bpy.data.objects["Cube"]
    use_as_gl_light(bpy.data.objects["Light"])
    apply_to(cube)
    bpy.ops.ed.undo_push(message="before the preset")
    before = stored_pair(cube.active_material)
    assert apply_preset([cube], TEAPOTS, "chrome") == {"FINISHED"}
    bpy.ops.ed.undo()
    same(stored_pair(bpy.data.objects["Cube"].active_material), before)


def test_panel_headers_carry_the_preset_menus(factory_startup):
    from gl_lighting.blender.editing.panels import property_tabs

    cube, light = bpy.data.objects["Cube"], bpy.data.objects["Light"]
    use_as_gl_light(light)
    apply_to(cube)
    for panel, ctx, menu in ((property_tabs.MATERIAL_PT_gl_material, material_context(cube),
                              "GL_LIGHTING_MT_material_presets"),
                             (property_tabs.DATA_PT_gl_light, light_context(light), "GL_LIGHTING_MT_light_presets")):
        log = []

        class Header(FakeLayout):
            def menu(self, idname, text="", icon="NONE", **kwargs):
                assert hasattr(bpy.types, idname)
                self.log.append(("menu", idname))

        fake = type("P", (), {"layout": Header(log)})()
        panel.draw_header_preset(fake, ctx)
        assert ("menu", menu) in log
        draw(panel, ctx)  # the panel itself still draws


def test_the_menus_list_every_bundled_preset(factory_startup):
    log = []

    class Menu(FakeLayout):
        def menu(self, idname, text="", icon="NONE", **kwargs):
            self.log.append(("menu", idname))

    presets_menu._draw_library(Menu(log), "materials")
    labels = [name for kind, name in log if kind == "label"]
    assert "The Red Book's teapots.c material table" in labels and "The Red Book's material.c spheres" in labels
    assert "The SIGGRAPH OpenGL course notes' polished metals and pewter" in labels
    assert sum(1 for kind, name in log if kind == "operator" and name == "gl_lighting.preset_apply") == 24 + 12 + 5
