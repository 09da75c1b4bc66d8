"""Colour management on the artist's path (issue 10, defect 3; the repro colour_management.py):
GL's colours are display values, so whatever Blender shows or saves must hold those numbers.

Every test starts from the FACTORY startup file (AgX view, dither 1, EEVEE, the 'World') and
looks at the result in the same session. Blender's own F12 path is used (render.render with
write_still to an 8-bit PNG), read back with Pillow, not with Blender, and compared with
hand-computed values or with the project's independent reference (core render of the scene
exported from Blender, written by core.imageio as `python -m gl_lighting render` does)."""
from types import SimpleNamespace

import numpy as np
import pytest

from blender_helpers import require_bpy, scene_dict
from test_addon_ui import draw, light_context, material_context

bpy = require_bpy()
Image = pytest.importorskip("PIL.Image", reason="Pillow reads the PNGs Blender writes (independently of Blender)")

from gl_lighting.blender.editing.panels import colour_status, property_tabs as ui_props  # noqa: E402
from gl_lighting.blender.scene_io import exporter, importer, settings_backup  # noqa: E402
from gl_lighting.core import imageio, render, scene as sc  # noqa: E402


@pytest.fixture(autouse=True)
def factory(addon):
    bpy.ops.wm.read_homefile(use_factory_startup=True)
    yield addon


def srgb_encode(v):
    """IEC 61966-2-1's encoding, the Standard view transform's: what Blender writes for v."""
    v = np.asarray(v, np.float64)
    return np.where(v <= 0.0031308, 12.92 * v, 1.055 * v ** (1 / 2.4) - 0.055)


def emission_scene(colour):
    """A quad filling the view whose GL colour is exactly `colour`: lighting on, no light, no
    global ambient, so GL's §2.14.1 sum is the material's emission alone."""
    return scene_dict(viewport=[16, 16], projection={"ortho": [-0.5, 0.5, -0.5, 0.5, 1.0, 10.0]},
                      view=[{"look_at": {"eye": [0, 0, 5], "center": [0, 0, 0], "up": [0, 1, 0]}}],
                      light_model={"ambient": [0, 0, 0, 1]}, lights=[],
                      materials={"m": {"front": {"ambient": [0, 0, 0, 1], "diffuse": [0, 0, 0, 1],
                                                 "specular": [0, 0, 0, 1], "emission": list(colour) + [1.0]}}},
                      objects=[{"name": "quad", "mesh": {"inline": {
                          "positions": [[-2, -2, 0], [2, -2, 0], [2, 2, 0], [-2, 2, 0]], "normals": [[0, 0, 1]] * 4,
                          "triangles": [[0, 1, 2], [0, 2, 3]]}}, "material": "m"}])


def import_into_factory(d):
    """The GL scene `d` imported into the factory file; the factory Cube, no GL object (the
    exported scene would not hold it), is kept out of the render."""
    built = importer.build_scene(sc.scene_from_dict(d), bpy.context.scene)
    bpy.data.objects["Cube"].hide_render = True
    return built


def f12_png(tmp_path, name="f12.png"):
    """What an artist gets from F12 and saving: Blender's own render written as an 8-bit PNG."""
    scene = bpy.context.scene
    scene.render.image_settings.file_format, scene.render.image_settings.color_depth = "PNG", "8"
    scene.render.filepath = str(tmp_path / name)
    bpy.ops.render.render(write_still=True)
    return np.asarray(Image.open(tmp_path / name).convert("RGBA"))


def setup(**options):
    assert bpy.ops.gl_lighting.setup_exact_render(**options) == {"FINISHED"}


def test_factory_file_is_what_the_fixes_are_for():
    s = bpy.context.scene
    assert s.view_settings.view_transform == "AgX" and s.render.dither_intensity == 1.0
    assert "Cube" in bpy.data.objects and s.world.name == "World"


@pytest.mark.parametrize("colour", [(0.5, 0.25, 0.75), (0.6, 0.2, 0.8)])
def test_standard_png_is_the_srgb_encoding_raw_is_gl(tmp_path, colour):
    """GL 0.5 written through Standard is 188 (sRGB-encoded); through the exact setup it is the
    8-bit value nearest 255·0.5 (127.5: 127 or 128, as the interpolated colour falls either side)."""
    import_into_factory(emission_scene(colour))
    setup()
    s = bpy.context.scene
    assert s.view_settings.view_transform == "Raw" and s.render.dither_intensity == 0.0
    exact = f12_png(tmp_path, "raw.png")
    nearest = np.abs(exact[..., :3].astype(float) - np.asarray(colour) * 255)
    assert nearest.max() <= 0.5 + 1e-4 and np.all(exact[..., 3] == 255)
    if colour == (0.6, 0.2, 0.8):  # no value on a rounding boundary: exactly GL's bytes
        assert np.all(exact[..., :3] == (153, 51, 204))
    s.view_settings.view_transform = "Standard"
    std = f12_png(tmp_path, "standard.png")
    hand = srgb_encode(colour) * 255  # (0.5, 0.25, 0.75) -> 187.5, 137.0, 224.6
    assert np.abs(std[..., :3].astype(float) - hand).max() <= 1.0
    if colour[0] == 0.5:
        assert np.all(np.abs(std[..., 0].astype(int) - 188) <= 1)


def test_dithering_changes_a_flat_field_and_the_setup_turns_it_off(tmp_path):
    import_into_factory(emission_scene((0.2, 0.2, 0.2)))
    setup(keep_color_management=True)  # the factory's dither 1 is turned off regardless
    s = bpy.context.scene
    assert s.render.dither_intensity == 0.0
    s.view_settings.view_transform = "Raw"
    assert np.unique(f12_png(tmp_path, "a.png")[..., 0]).tolist() == [51]  # round(255·0.2)
    s.render.dither_intensity = 1.0
    assert len(np.unique(f12_png(tmp_path, "b.png")[..., 0])) > 1  # 50/51/52 noise


def test_f12_png_after_setup_equals_the_reference_of_the_exported_scene(tmp_path):
    """The repro colour_management.py as a test: the artist scene, Blender's own 8-bit PNG after
    Set Up Exact Render against the reference PNG of the scene exported from Blender."""
    import_into_factory(scene_dict(viewport=[64, 48]))
    setup(output="PNG")
    s = bpy.context.scene
    assert (s.render.image_settings.file_format, s.render.image_settings.color_depth) == ("PNG", "8")
    exported = exporter.export_scene(s).scene
    ref = render.render(exported, exported.shade_model)
    imageio.write_png(tmp_path / "reference.png", ref.rgba)  # what `python -m gl_lighting render` writes
    ref_png = np.asarray(Image.open(tmp_path / "reference.png").convert("RGBA"))
    exact = f12_png(tmp_path, "exact.png")
    covered = (exact[..., 3] == 255) & (ref_png[..., 3] == 255)  # the repro's mask: covered in both
    d = np.abs(exact[..., :3].astype(int) - ref_png[..., :3].astype(int))[covered]
    assert covered.sum() > 500 and d.max() <= 1 and d.mean() < 0.05, (d.max(), d.mean())
    s.view_settings.view_transform = "Standard"  # what the setup chose before
    std = f12_png(tmp_path, "standard.png")
    d_std = np.abs(std[..., :3].astype(int) - ref_png[..., :3].astype(int))[covered]
    assert d_std.max() > 20 and d_std.mean() > 10  # sRGB-encoded: visibly brighter


# --- restore and keep --------------------------------------------------------------------------

def every_setting(scene):
    """All RNA values of the scene's render, Cycles, EEVEE, view, display and output settings,
    read generically (not from the add-on's list), and the world with its fake user."""
    out = {}

    def walk(owner, prefix, depth=0):
        for p in owner.bl_rna.properties:
            if p.identifier == "rna_type" or p.is_readonly and p.type != "POINTER":
                continue
            name = f"{prefix}.{p.identifier}"
            if p.type == "POINTER":
                child = getattr(owner, p.identifier)
                if child is not None and depth < 2 and not isinstance(child, bpy.types.ID):
                    walk(child, name, depth + 1)
            elif p.type == "COLLECTION":
                continue
            else:
                v = getattr(owner, p.identifier)
                if v == "" and p.type == "ENUM":
                    continue  # no value at all (Blender: "matches no enum"), so none to restore
                out[name] = tuple(v) if hasattr(v, "__len__") and not isinstance(v, str) else v

    for attr in ("render", "cycles", "eevee", "view_settings", "display_settings"):
        walk(getattr(scene, attr), attr)
    out["world"] = scene.world.name if scene.world else None
    out["world_fake_user"] = scene.world.use_fake_user if scene.world else None
    return out


def users_own_settings(scene):
    v = scene.view_settings
    scene.display_settings.display_device = "Display P3"
    v.view_transform = "AgX"
    v.look = "AgX - Punchy"
    v.exposure, v.gamma = 0.5, 1.2
    v.use_curve_mapping = True
    if hasattr(v, "use_white_balance"):
        v.use_white_balance = True
    scene.render.dither_intensity = 0.7
    scene.render.resolution_percentage = 50
    scene.render.image_settings.color_depth = "16"
    scene.render.image_settings.color_management = "OVERRIDE"  # files saved with their own view
    scene.cycles.samples = 77


def test_restore_brings_back_every_previous_setting_exactly():
    scene = bpy.context.scene
    users_own_settings(scene)
    before = every_setting(scene)
    setup()
    after = every_setting(scene)
    changed = {k for k in before if before[k] != after[k]}
    assert {"render.engine", "view_settings.view_transform", "view_settings.look", "display_settings.display_device",
            "render.dither_intensity", "cycles.samples", "world"} <= changed
    listed = {path for path, *_ in settings_backup.stored(scene)}
    assert changed - {"world_fake_user"} <= listed  # every change is listed (and kept)
    assert bpy.ops.gl_lighting.restore_render_settings() == {"FINISHED"}
    restored = every_setting(scene)
    assert {k: (before[k], restored[k]) for k in before if before[k] != restored[k]} == {}
    assert settings_backup.KEY not in scene and not bpy.ops.gl_lighting.restore_render_settings.poll()


def test_a_second_setup_keeps_the_first_backup_and_it_survives_undo():
    scene = bpy.context.scene
    users_own_settings(scene)
    before = every_setting(scene)
    bpy.ops.ed.undo_push(message="user's settings")
    assert bpy.ops.gl_lighting.setup_exact_render("EXEC_DEFAULT", True) == {"FINISHED"}
    assert bpy.ops.gl_lighting.setup_exact_render("EXEC_DEFAULT", True, output="PNG") == {"FINISHED"}
    bpy.ops.ed.undo()
    bpy.ops.ed.redo()
    scene = bpy.context.scene
    assert settings_backup.KEY in scene
    assert bpy.ops.gl_lighting.restore_render_settings("EXEC_DEFAULT", True) == {"FINISHED"}
    restored = every_setting(scene)
    assert {k: (before[k], restored[k]) for k in before if before[k] != restored[k]} == {}


def test_the_backup_survives_save_and_reopen(tmp_path):
    """Looked at first in the authoring session, then saved: Restore works in the reopened file."""
    scene = bpy.context.scene
    users_own_settings(scene)
    before = every_setting(scene)
    setup()
    assert scene.view_settings.view_transform == "Raw" and scene.world.name != "World"
    path = str(tmp_path / "exact.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.open_mainfile(filepath=path, load_ui=False)
    scene = bpy.context.scene
    assert bpy.ops.gl_lighting.restore_render_settings() == {"FINISHED"}
    restored = every_setting(scene)
    assert {k: (before[k], restored[k]) for k in before if before[k] != restored[k]} == {}


def test_keep_color_management_keeps_the_users_choice():
    scene = bpy.context.scene
    users_own_settings(scene)
    v = scene.view_settings
    mine = (scene.display_settings.display_device, v.view_transform, v.look, v.exposure, v.gamma, v.use_curve_mapping)
    setup(keep_color_management=True)
    assert (scene.display_settings.display_device, v.view_transform, v.look, v.exposure, v.gamma,
            v.use_curve_mapping) == mine
    assert scene.render.engine == "CYCLES" and scene.cycles.samples == 1 and scene.render.dither_intensity == 0
    assert scene.render.image_settings.color_management == "FOLLOW_SCENE"  # saved files show what the view shows


def test_the_setup_lists_what_it_changes_in_the_panel():
    scene = bpy.context.scene
    ctx = SimpleNamespace(scene=scene, object=None, view_layer=bpy.context.view_layer)
    assert ("operator", "gl_lighting.restore_render_settings") not in draw(ui_props.SCENE_PT_gl_render, ctx)
    setup()
    log = draw(ui_props.SCENE_PT_gl_render, ctx)
    labels = [t for k, t in log if k == "label"]
    assert "View Transform: AgX" in labels and "Dither: 1" in labels and "World: World" in labels
    assert "Render Samples: 4096" in labels and "Pixel Filter: Blackman-Harris" in labels
    assert any(t.startswith("Render Engine: ") and "EEVEE" in t for t in labels), labels  # 4.2-4.5: EEVEE Next
    assert ("operator", "gl_lighting.restore_render_settings") in log


# --- the panels' warning -----------------------------------------------------------------------

def warned(log):
    return colour_status.WARNING_TITLE in [t for k, t in log if k == "label"]


def test_panels_warn_while_colour_management_changes_gl_and_the_fix_clears_it():
    bpy.ops.gl_lighting.light_add(index=0)
    light = bpy.context.view_layer.objects.active
    bpy.ops.mesh.primitive_plane_add()
    bpy.ops.gl_lighting.apply(scope="ACTIVE")
    plane = bpy.context.object
    scene = bpy.context.scene
    panels = ((ui_props.SCENE_PT_gl_lighting, SimpleNamespace(scene=scene, object=None,
                                                               view_layer=bpy.context.view_layer)),
              (ui_props.DATA_PT_gl_light, light_context(light)),
              (ui_props.MATERIAL_PT_gl_material, material_context(plane)))
    for panel, ctx in panels:  # factory: AgX and dither 1
        log = draw(panel, ctx)
        assert warned(log) and ("operator", "gl_lighting.fix_color_management") in log, panel.__name__
        assert any("View Transform AgX" in t for k, t in log if k == "label")
    assert bpy.ops.gl_lighting.fix_color_management() == {"FINISHED"}
    v = scene.view_settings
    assert (v.view_transform, v.look, v.exposure, v.gamma, scene.render.dither_intensity) == ("Raw", "None", 0, 1, 0)
    for panel, ctx in panels:
        assert not warned(draw(panel, ctx)), panel.__name__
    for change, words in ((lambda: setattr(v, "view_transform", "Standard"), "View Transform Standard"),
                          (lambda: (setattr(v, "view_transform", "AgX"), setattr(v, "look", "AgX - Punchy")),
                           "Look AgX - Punchy"),
                          (lambda: setattr(v, "exposure", 0.5), "Exposure 0.5"),
                          (lambda: setattr(v, "gamma", 2.0), "Gamma 2"),
                          (lambda: setattr(v, "use_curve_mapping", True), "Curves On"),
                          (lambda: setattr(scene.render, "dither_intensity", 1.0), "Dither 1"),
                          (lambda: setattr(scene.render.image_settings, "color_management", "OVERRIDE"),
                           "Output Color Management Override"),
                          (lambda: setattr(scene.display_settings, "display_device", "Display P3"),
                           "Display Device Display P3")):
        bpy.ops.gl_lighting.fix_color_management()
        change()
        for panel, ctx in panels:
            log = draw(panel, ctx)
            assert warned(log) and any(words in t for k, t in log if k == "label"), (panel.__name__, words)
    v.view_transform = "Standard"  # the Scene tab says why, the Light and Material tabs only what
    log = draw(*panels[0])
    assert any("sRGB-encodes GL's values (0.5 shows as 188/255)" in t for k, t in log if k == "label")
    assert not any("sRGB-encodes" in t for k, t in draw(*panels[1]) if k == "label")
    bpy.ops.gl_lighting.restore_render_settings()  # the fix is restorable too: the factory's AgX again
    assert v.view_transform == "AgX" and scene.render.dither_intensity == 1.0


# --- swatches ------------------------------------------------------------------------------------

def test_colour_swatches_show_gl_values_as_display_values():
    """A COLOR_GAMMA swatch draws its numbers as they are (GL 0.5 as 128, as GL and the Raw render
    show it); a COLOR swatch would sRGB-encode them as scene-linear (0.5 as 188)."""
    bpy.ops.gl_lighting.light_add(index=0)
    light = bpy.context.view_layer.objects.active
    bpy.ops.mesh.primitive_plane_add()
    bpy.ops.gl_lighting.apply(scope="ACTIVE")
    mat = bpy.context.object.active_material
    groups = ((light.gl_light, ("ambient", "diffuse", "specular")),
              (mat.gl_material, [f"{f}_{c}" for f in ("front", "back")
                                 for c in ("ambient", "diffuse", "specular", "emission")]),
              (bpy.context.scene.gl_state, ("ambient", "clear_color")))
    for group, names in groups:
        for name in names:
            assert group.bl_rna.properties[name].subtype == "COLOR_GAMMA", name
    light.gl_light.diffuse = (0.5, 0.25, 0.75, 1.0)  # the value shown is the value stored
    assert list(light["gl_diffuse"]) == pytest.approx([0.5, 0.25, 0.75, 1.0])
