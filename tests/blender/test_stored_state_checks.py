"""GL state stored in Blender is read as untrusted as a scene file: a value typed into the Custom
Properties panel that GL would refuse changes nothing in the render (GL ignores the call, the
previous value stays), the panels show the refusal in GL's words, and a file holding such a
value is refused by Apply and by `check FILE.blend` with the path. From the factory startup file."""
from types import SimpleNamespace

import pytest

from blender_helpers import id_props, require_bpy

bpy = require_bpy()

from gl_lighting import cli  # noqa: E402
from gl_lighting.blender import stored_state  # noqa: E402
from gl_lighting.blender.editing.panels import property_tabs, sidebar, status  # noqa: E402
from gl_lighting.blender.scene_io import exact_render, exporter  # noqa: E402
from gl_lighting.core import compare, render, scene as sc, state as st  # noqa: E402
from test_addon_ui import draw  # noqa: E402  (the fake layout that checks every name against RNA)


@pytest.fixture(autouse=True)
def registered(addon):
    yield addon


def factory(method="pixel", before_apply=None):
    """The factory startup file, lit the artist's way: 'Light' made a GL spot (cutoff 8) aimed
    at the default Cube, its 'Material' given a highlight, Apply on the whole scene."""
    bpy.ops.wm.read_homefile(use_factory_startup=True)
    scene = bpy.context.scene
    scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = 64, 48, 100
    light = bpy.data.objects["Light"]
    light.location = (2.0, -2.0, 3.0)
    direction = -light.location.normalized()
    light.rotation_euler = direction.to_track_quat("-Z", "Y").to_euler()
    bpy.context.view_layer.objects.active = light
    assert bpy.ops.gl_lighting.light_make() == {"FINISHED"}
    g = light.gl_light
    g.spot, g.spot_cutoff, g.spot_exponent = True, 8.0, 2.0
    g.diffuse, g.specular = (0.8, 0.7, 0.6, 1.0), (0.6, 0.6, 0.6, 1.0)
    scene.gl_state.method = method.upper() if method == "pixel" else "VERTEX"
    if before_apply is not None:
        before_apply()
    assert bpy.ops.gl_lighting.apply(scope="SCENE") == {"FINISHED"}
    m = bpy.data.materials["Material"].gl_material
    m.front_specular, m.front_shininess = (0.7, 0.7, 0.7, 1.0), 5.0
    bpy.context.view_layer.update()
    return scene, light, bpy.data.materials["Material"]


def custom_property_edit(idb, name, value):
    """What the Custom Properties panel does: write the ID property and tag the ID."""
    idb[name] = value
    idb.update_tag()
    bpy.context.view_layer.update()


def render_against(scene, intended, method="pixel"):
    """Blender's render of the scene against the reference render of the intended GL state."""
    blender = exact_render.render(scene)
    ref = render.render(intended, method)
    mask = render.comparable(ref, blender.coverage, method)
    return compare.compare(blender.rgba, ref.rgba, mask), ref, mask


@pytest.mark.parametrize("target, name, bad, good", [
    ("Light", "gl_spot_cutoff", 95.0, 8.0),
    ("Material", "gl_front_shininess", 500.0, 5.0),
])
def test_an_invalid_value_typed_in_changes_nothing_in_the_render(target, name, bad, good):
    scene, light, mat = factory()
    intended = exporter.export_scene(scene).scene  # the valid GL state, before the bad edit
    idb = light if target == "Light" else mat
    custom_property_edit(idb, name, bad)
    assert idb[name] == good  # GL ignored the call: the previous value stays
    stats, ref, mask = render_against(scene, intended)
    assert stats.pixels > 300 and stats.max_error_255 <= 0.5
    path = "objects['Light']" if target == "Light" else "materials['Material']"
    shown = status.scene_error(scene)
    assert shown.startswith(f"{path}.{name} = {bad:g}: must be in [") and f"stays {good:g}" in shown
    # the reference of the nearest valid value to what was typed differs: the test has teeth
    d = sc.scene_to_dict(intended)
    if target == "Light":
        d["lights"][0]["spot_cutoff"] = 90.0
    else:
        d["materials"]["Material"]["front"]["shininess"] = 128.0
    other = render.render(sc.scene_from_dict(d), "pixel")
    assert compare.compare(other.rgba, ref.rgba, mask).max_error_255 > 5.0


@pytest.mark.parametrize("name, bad, rule", [
    ("gl_index", "abc", "must be a whole number >= 0"),
    ("gl_enabled", "no", "must be true or false"),
    ("gl_diffuse", "red", "must be a list of 4 numbers"),
    ("gl_linear_attenuation", [1.0, 2.0], "must be a number"),
])
def test_a_wrong_typed_light_value_is_ignored_and_shown(name, bad, rule):
    scene, light, mat = factory()
    before = id_props(light, "gl_")
    custom_property_edit(light, name, bad)
    assert id_props(light, "gl_") == before
    assert stored_state.read_light(light).enabled  # never "no" read as True: the valid value came back
    assert f"objects['Light'].{name} = " in status.scene_error(scene) and rule in status.scene_error(scene)


def panels(scene, light, cube):
    lc = SimpleNamespace(object=light, light=light.data, material=None, scene=scene, view_layer=bpy.context.view_layer)
    mc = SimpleNamespace(object=cube, light=None, material=cube.active_material, scene=scene,
                         view_layer=bpy.context.view_layer)
    sc_ = SimpleNamespace(scene=scene, object=cube, view_layer=bpy.context.view_layer)
    logs = []
    for panel, ctx in ((property_tabs.DATA_PT_gl_light, lc), (property_tabs.DATA_PT_gl_light_colors, lc),
                       (property_tabs.DATA_PT_gl_light_spot, lc), (property_tabs.DATA_PT_gl_light_attenuation, lc),
                       (property_tabs.MATERIAL_PT_gl_material, mc), (property_tabs.MATERIAL_PT_gl_front, mc),
                       (property_tabs.MATERIAL_PT_gl_back, mc), (property_tabs.SCENE_PT_gl_lighting, sc_),
                       (property_tabs.SCENE_PT_gl_light_model, sc_), (property_tabs.SCENE_PT_gl_render, sc_),
                       (sidebar.VIEW3D_PT_gl_lights, sc_), (sidebar.VIEW3D_PT_gl_state, sc_)):
        logs += draw(panel, ctx, header=True)
    return [t for k, t in logs if k == "label"]


SAVED_BAD = [
    ("Light", "gl_index", "abc", "objects['Light'].gl_index = 'abc': must be a whole number >= 0"),
    ("Light", "gl_enabled", "no", "objects['Light'].gl_enabled = 'no': must be true or false"),
    ("Light", "gl_spot_cutoff", 95.0, "objects['Light'].gl_spot_cutoff = 95"),
    ("Material", "gl_front_shininess", 500.0, "materials['Material'].gl_front_shininess = 500"),
    ("Material", "gl_front_diffuse", "grey", "materials['Material'].gl_front_diffuse = 'grey': must be a list of 4"),
    ("Scene", "gl_normal_mode", 2, "scene.gl_normal_mode = 2: must be a string"),
    ("Scene", "gl_two_side", 0.5, "scene.gl_two_side = 0.5: must be true or false"),
]


def saved_with(tmp_path, target, name, bad):
    """The factory scene, lit, then the bad value written by a session without the add-on and
    saved: opened here, no valid value of this session exists to go back to."""
    import gl_lighting

    factory()
    gl_lighting.unregister()
    try:
        idb = {"Light": bpy.data.objects["Light"], "Material": bpy.data.materials["Material"],
               "Scene": bpy.context.scene}[target]
        idb[name] = bad
        path = tmp_path / "bad.blend"
        bpy.ops.wm.save_as_mainfile(filepath=str(path))
    finally:
        gl_lighting.register()
    bpy.ops.wm.open_mainfile(filepath=str(path), load_ui=False)
    return path


@pytest.mark.parametrize("target, name, bad, message", SAVED_BAD, ids=[f"{t}.{n}" for t, n, _, _ in SAVED_BAD])
def test_a_file_holding_a_bad_value_is_refused_everywhere_with_the_path(tmp_path, capsys, target, name, bad,
                                                                         message):
    path = saved_with(tmp_path, target, name, bad)
    scene = bpy.context.scene
    light, cube = bpy.data.objects["Light"], bpy.data.objects["Cube"]
    bpy.context.view_layer.update()  # the live handler sees it (and has nothing to go back to)
    labels = panels(scene, light, cube)  # every panel draws, none raises, the error is shown
    assert any(message in t for t in labels), labels
    with pytest.raises(RuntimeError, match="Error: " + message.replace("[", r"\[").replace("]", r"\]")) as e:
        bpy.ops.gl_lighting.apply(scope="SCENE")
    assert "Traceback" not in str(e.value)
    assert cli.main(["check", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: " + message), err


def test_an_integer_toggle_is_a_toggle():
    """The Custom Properties panel may hold a toggle as 0 / 1: GL's false / true, nothing else."""
    scene, light, mat = factory()
    light["gl_enabled"] = 0
    assert stored_state.read_light(light).enabled is False
    light["gl_enabled"] = 2
    with pytest.raises(st.GLStateError, match=r"objects\['Light'\].gl_enabled = 2: must be true or false"):
        stored_state.read_light(light)


@pytest.mark.parametrize("name, bad, rule", [
    ("gl_method", "phong", "must be one of 'vertex', 'pixel'"),
    ("gl_normal_mode", "normalise", "must be one of 'none', 'rescale', 'normalize'"),
    ("gl_two_side", "yes", "must be true or false"),
    ("gl_ambient", [0.1, 0.2], "must be a list of 4 numbers"),
])
def test_a_bad_scene_value_typed_in_is_ignored_and_shown(name, bad, rule):
    scene, light, mat = factory()
    before = id_props(scene, "gl_")
    custom_property_edit(scene, name, bad)
    assert id_props(scene, "gl_") == before
    shown = status.scene_error(scene)
    assert shown.startswith(f"scene.{name} = ") and rule in shown, shown


def test_a_users_attribute_of_a_gl_name_and_another_kind_is_refused_by_name(tmp_path, capsys):
    scene, light, mat = factory(method="vertex")
    me = bpy.data.objects["Cube"].data
    me.attributes.remove(me.attributes["gl_color"])
    me.attributes.new("gl_color", "FLOAT", "POINT")  # the user's own, by chance of the same name
    message = "meshes['Cube'].attributes['gl_color'].data_type = 'FLOAT': must be FLOAT_COLOR or BYTE_COLOR"
    with pytest.raises(RuntimeError, match=message.replace("[", r"\[").replace("]", r"\]")):
        bpy.ops.gl_lighting.apply(scope="SCENE")
    path = tmp_path / "attr.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    capsys.readouterr()
    assert cli.main(["check", str(path), "--out", str(tmp_path / "out")]) == 2
    assert capsys.readouterr().err.startswith("error: " + message)
