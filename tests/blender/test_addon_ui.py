"""The add-on's UI layer: RNA properties with GL's hard limits, stored in the ID custom properties;
GL's defaults per light index; registration; every panel's draw() in every context it polls for,
through a fake layout that checks each property, operator and icon name against Blender's RNA."""
import math
from types import SimpleNamespace

import pytest

from blender_helpers import require_bpy, scene_dict

bpy = require_bpy()

from gl_lighting.blender import stored_state
from gl_lighting.blender.editing import live_updates
from gl_lighting.blender.scene_io import importer  # noqa: E402
from gl_lighting.blender.editing.panels import property_tabs as ui_props, sidebar, status  # noqa: E402
from gl_lighting.core import scene as sc, state as st  # noqa: E402


@pytest.fixture(autouse=True)
def registered(addon):
    yield addon


def gl_light(index=0, directional=False):
    bpy.ops.gl_lighting.light_add(index=index, directional=directional)
    return bpy.context.view_layer.objects.active


# --- limits ------------------------------------------------------------------------------------

def test_light_values_are_clamped_to_gl_limits_and_stored_as_id_properties():
    obj = gl_light()
    g = obj.gl_light
    g.spot_exponent = 200.0
    assert g.spot_exponent == 128.0 and obj["gl_spot_exponent"] == 128.0
    g.spot_exponent = -3.0
    assert obj["gl_spot_exponent"] == 0.0
    for name in ("constant_attenuation", "linear_attenuation", "quadratic_attenuation"):
        setattr(g, name, -1.0)
        assert obj[f"gl_{name}"] == 0.0  # GL: >= 0
    g.linear_attenuation = 0.25
    assert obj["gl_linear_attenuation"] == 0.25
    g.index = -4
    assert obj["gl_index"] == 0
    g.diffuse = (0.2, 0.3, 0.4, 1.0)
    assert list(obj["gl_diffuse"]) == pytest.approx([0.2, 0.3, 0.4, 1.0])  # what the drivers read


def test_cutoff_is_a_spot_toggle_plus_a_cone_in_0_90():
    obj = gl_light()
    g = obj.gl_light
    assert not g.spot and obj["gl_spot_cutoff"] == 180.0  # GL's initial state: no cone
    g.spot = True
    assert obj["gl_spot_cutoff"] == 45.0 and g.spot_cutoff == 45.0
    g.spot_cutoff = 95.0  # beyond GL's [0, 90]: clamped, (90, 180) cannot be made
    assert obj["gl_spot_cutoff"] == 90.0
    g.spot_cutoff = 30.0
    g.spot = False
    assert obj["gl_spot_cutoff"] == 180.0 and g.spot_cutoff == 30.0  # the cone is remembered for the UI
    g.spot_cutoff = 20.0  # edited while off: remembered, GL stays at 180
    assert obj["gl_spot_cutoff"] == 180.0
    g.spot = True
    assert obj["gl_spot_cutoff"] == 20.0
    g.spot_cutoff = 0.0
    assert obj["gl_spot_cutoff"] == 0.0  # 0 is a valid GL cutoff
    rna = g.bl_rna.properties
    assert (rna["spot_cutoff"].hard_min, rna["spot_cutoff"].hard_max) == (0.0, 90.0)
    assert (rna["spot_exponent"].hard_min, rna["spot_exponent"].hard_max) == (0.0, 128.0)


def test_material_shininess_clamped_and_same_as_front():
    bpy.ops.mesh.primitive_plane_add()
    bpy.ops.gl_lighting.apply(scope="ACTIVE")
    mat = bpy.context.object.active_material
    gm = mat.gl_material
    gm.front_shininess = 300.0
    assert mat["gl_front_shininess"] == 128.0
    gm.back_shininess = -1.0
    assert mat["gl_back_shininess"] == 0.0
    gm.back_same_as_front = True  # copies the front to the back...
    assert mat["gl_back_shininess"] == 128.0
    gm.front_diffuse = (0.1, 0.2, 0.3, 1.0)  # ...and front edits go to both faces
    assert list(mat["gl_back_diffuse"]) == pytest.approx([0.1, 0.2, 0.3, 1.0])
    gm.back_same_as_front = False
    gm.front_diffuse = (0.5, 0.5, 0.5, 1.0)
    assert list(mat["gl_back_diffuse"]) == pytest.approx([0.1, 0.2, 0.3, 1.0])


def test_scene_values():
    s = bpy.context.scene.gl_state
    assert s.lighting and tuple(s.ambient) == pytest.approx((0.2, 0.2, 0.2, 1.0))  # GL's initial light model
    assert (s.local_viewer, s.two_side, s.separate_specular, s.normal_mode) == (False, False, False, "NONE")
    s.separate_specular = True
    s.normal_mode = "NORMALIZE"
    scene = bpy.context.scene
    assert scene["gl_color_control"] == "separate_specular" and scene["gl_normal_mode"] == "normalize"
    assert [i.identifier for i in s.bl_rna.properties["method"].enum_items] == ["VERTEX", "PIXEL"]
    assert s.method == "VERTEX" and stored_state.scene_method(scene) == "smooth"  # GL's own look unless asked
    s.shade_model = "FLAT"
    assert stored_state.scene_method(scene) == "flat"
    s.method = "PIXEL"
    assert scene["gl_method"] == "pixel" and stored_state.scene_method(scene) == "pixel"
    scene["gl_method"] = "phong"
    with pytest.raises(st.GLStateError, match=r"scene.gl_method = 'phong': must be one of"):
        stored_state.scene_method(scene)


def test_id_property_ui_data_carries_the_gl_ranges():
    obj = gl_light()
    ui = obj.id_properties_ui("gl_spot_exponent").as_dict()
    assert (ui["min"], ui["max"]) == (0.0, 128.0)
    assert obj.id_properties_ui("gl_constant_attenuation").as_dict()["min"] == 0.0
    assert obj.id_properties_ui("gl_spot_cutoff").as_dict()["max"] == 180.0


# --- GL defaults -------------------------------------------------------------------------------

def test_defaults_light0_white_others_black():
    l0, l3 = gl_light(0), gl_light(3)
    assert list(l0["gl_diffuse"]) == [1, 1, 1, 1] and list(l0["gl_specular"]) == [1, 1, 1, 1]
    assert list(l3["gl_diffuse"]) == [0, 0, 0, 1] and list(l3["gl_specular"]) == [0, 0, 0, 1]
    for o in (l0, l3):
        assert list(o["gl_ambient"]) == [0, 0, 0, 1] and o["gl_spot_cutoff"] == 180.0
        assert o["gl_spot_exponent"] == 0.0 and o["gl_constant_attenuation"] == 1.0
    assert l3.id_properties_ui("gl_diffuse").as_dict()["default"] == [0, 0, 0, 1]  # 'reset to default' is GL's
    assert l0.id_properties_ui("gl_diffuse").as_dict()["default"] == [1, 1, 1, 1]
    # a value absent from the ID reads as GL's initial value for that index
    e = bpy.data.objects.new("bare", None)
    e[stored_state.GL_TAG], e["gl_index"] = "light", 2
    assert tuple(e.gl_light.diffuse) == (0, 0, 0, 1)
    e["gl_index"] = 0
    assert tuple(e.gl_light.diffuse) == (1, 1, 1, 1)


def test_reset_and_make_gl_light():
    l2 = gl_light(2)
    l2.gl_light.diffuse = (0.3, 0.3, 0.3, 1.0)
    l2.gl_light.spot = True
    bpy.ops.gl_lighting.light_reset()
    assert list(l2["gl_diffuse"]) == [0, 0, 0, 1] and l2["gl_spot_cutoff"] == 180.0 and l2["gl_index"] == 2
    data = bpy.data.lights.new("b", "SPOT")
    data.spot_size = math.radians(50)
    obj = bpy.data.objects.new("b", data)
    bpy.context.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    bpy.ops.gl_lighting.light_make()
    assert stored_state.is_gl_light(obj) and obj["gl_index"] == 0  # the first free index
    assert obj["gl_spot_cutoff"] == pytest.approx(25.0) and list(obj["gl_diffuse"]) == [1, 1, 1, 1]


def test_index_beyond_gl_is_allowed_and_flagged():
    obj = gl_light(0)
    obj.gl_light.index = 9
    assert obj["gl_index"] == 9 and obj.gl_light.beyond_gl and status.beyond_gl(9)
    log = draw(ui_props.DATA_PT_gl_light, light_context(obj))
    assert any("beyond GL" in text for kind, text in log if kind == "label")


def test_duplicate_index_is_flagged_with_gl_words():
    a, b = gl_light(0), gl_light(1)
    b.gl_light.index = 0
    assert set(status.duplicate_indices(bpy.context.scene)[0]) == {a, b}
    assert "each GL light index may appear once" in status.scene_error(bpy.context.scene)


# --- registration ------------------------------------------------------------------------------

def test_every_module_registers_its_classes():
    from gl_lighting.blender.editing import file_operators, light_operators, operators, properties, render_operators

    ops = operators.classes + light_operators.classes + render_operators.classes + file_operators.classes
    for cls in properties.classes + ops + ui_props.classes + sidebar.classes:
        assert cls.is_registered, cls
    for op in ops:
        if issubclass(op, bpy.types.Operator):  # (the file handler is no operator)
            assert {"REGISTER", "UNDO"} <= op.bl_options, op.bl_idname
    assert bpy.app.handlers.depsgraph_update_post.count(live_updates.on_depsgraph_update) == 1
    assert hasattr(bpy.types.Object, "gl_light") and hasattr(bpy.types.Scene, "gl_state")


def test_register_never_swallows_errors(monkeypatch):
    import gl_lighting
    from gl_lighting.blender.editing import panels

    gl_lighting.unregister()
    try:
        def boom():
            raise RuntimeError("ui exploded")
        monkeypatch.setattr(panels, "register", boom)
        with pytest.raises(RuntimeError, match="ui exploded"):
            gl_lighting.register()
        assert not hasattr(bpy.types.Object, "gl_light")  # rolled back, not half-registered
        assert not hasattr(bpy.types, "GL_LIGHTING_OT_apply")
    finally:
        monkeypatch.undo()
        gl_lighting.register()


def test_values_survive_a_save_without_the_add_on(tmp_path):
    import gl_lighting

    obj = gl_light(1)
    obj.gl_light.spot = True
    obj.gl_light.spot_cutoff = 33.0
    path = str(tmp_path / "ui.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    gl_lighting.unregister()
    try:
        bpy.ops.wm.open_mainfile(filepath=path, load_ui=False, use_scripts=False)
        o = bpy.data.objects["GL_LIGHT1"]
        assert o["gl_spot_cutoff"] == 33.0 and not hasattr(o, "gl_light")
    finally:
        gl_lighting.register()


# --- panels, drawn through a fake layout -------------------------------------------------------

ICONS = {i.identifier for i in bpy.types.UILayout.bl_rna.functions["label"].parameters["icon"].enum_items}


class FakeOperatorProps:
    def __init__(self, idname):
        mod, name = idname.split(".")
        self._rna = getattr(getattr(bpy.ops, mod), name).get_rna_type()

    def __setattr__(self, key, value):
        if key != "_rna":
            assert key in self._rna.properties, f"{self._rna.identifier} has no property {key!r}"
        object.__setattr__(self, key, value)


class FakeLayout:
    """Records what a draw() puts in the layout and checks every name against RNA."""

    def __init__(self, log):
        self.log = log
        self.active = self.enabled = True
        self.alert = False
        self.use_property_split = self.use_property_decorate = False
        self.alignment = "EXPAND"
        self.scale_y = 1.0

    def _child(self, *args, **kwargs):
        return FakeLayout(self.log)

    row = column = box = split = grid_flow = column_flow = _child

    def prop(self, data, name, **kwargs):
        assert kwargs.get("icon", "NONE") in ICONS
        if name.startswith('["'):  # the stored ID property itself: hover + I keys what renders
            assert name[2:-2] in data.keys(), f"{data.name} has no ID property {name}"
            self.log.append(("id_prop", name[2:-2]))
            return
        assert name in data.bl_rna.properties, f"{data.bl_rna.identifier} has no property {name!r}"
        getattr(data, name)  # runs the getter
        self.log.append(("prop", name))
        if data.bl_rna.properties[name].is_animatable:
            self.log.append(("animatable", name))

    def prop_decorator(self, data, name, index=-1):
        if name.startswith('["'):  # decorators show the stored state
            assert name[2:-2] in data.keys(), name
            self.log.append(("decorator", name[2:-2]))
        else:  # or, while nothing is stored yet, the front's own (its key moves onto the stored state)
            assert data.bl_rna.properties[name].is_animatable, name
            self.log.append(("decorator", name))

    def prop_enum(self, data, name, value, **kwargs):
        items = [i.identifier for i in data.bl_rna.properties[name].enum_items]
        assert value in items
        self.log.append(("prop_enum", f"{name}={value}"))

    def label(self, text="", icon="NONE", **kwargs):
        assert icon in ICONS, icon
        self.log.append(("label", text))

    def operator(self, idname, text="", icon="NONE", **kwargs):
        assert icon in ICONS, icon
        self.log.append(("operator", idname))
        return FakeOperatorProps(idname)

    def separator(self, **kwargs):
        pass


def draw(panel, context, header=False):
    log = []
    fake = SimpleNamespace(layout=FakeLayout(log))
    assert not hasattr(panel, "poll") or panel.poll(context), panel.__name__
    if header and hasattr(panel, "draw_header"):
        panel.draw_header(fake, context)
    start = len(log)
    panel.draw(fake, context)
    body = log[start:]
    for i, (kind, name) in enumerate(body):  # in the body, a keyable RNA front has the stored decorator
        if kind == "animatable":
            assert i + 1 < len(body) and body[i + 1][0] == "decorator", f"{panel.__name__}.{name}: no decorator"
    return [entry for entry in log if entry[0] != "animatable"]


def fields(log):
    """What the panel draws, in order: RNA fronts by name, stored ID properties by theirs."""
    return [name for kind, name in log if kind in ("prop", "id_prop")]


def decorated(log):
    return [name for kind, name in log if kind in ("id_prop", "decorator")]


def light_context(obj):
    return SimpleNamespace(object=obj, light=obj.data, material=None, scene=bpy.context.scene,
                           view_layer=bpy.context.view_layer)


def material_context(obj):
    return SimpleNamespace(object=obj, light=None, material=obj.active_material, scene=bpy.context.scene,
                           view_layer=bpy.context.view_layer)


def test_light_panels_draw_for_gl_and_plain_lights():
    plain = bpy.data.objects.new("plain", bpy.data.lights.new("plain", "POINT"))
    bpy.context.collection.objects.link(plain)
    log = draw(ui_props.DATA_PT_gl_light, light_context(plain))
    assert ("operator", "gl_lighting.light_make") in log
    for sub in (ui_props.DATA_PT_gl_light_colors, ui_props.DATA_PT_gl_light_spot,
                ui_props.DATA_PT_gl_light_attenuation):
        assert not sub.poll(light_context(plain))  # sub-panels only for GL lights
    for directional in (False, True):
        obj = gl_light(1 if directional else 0, directional=directional)
        obj.gl_light.spot = not directional
        ctx = light_context(obj)
        main = draw(ui_props.DATA_PT_gl_light, ctx, header=True)
        assert fields(main)[:3] == ["gl_enabled", "index", "light_type"]
        assert decorated(main) == ["gl_enabled", "gl_directional"]
        colors = draw(ui_props.DATA_PT_gl_light_colors, ctx)
        assert fields(colors) == ["ambient_rgb", "diffuse_rgb", "specular_rgb"]  # GL's alpha does not render
        assert decorated(colors) == ["gl_ambient", "gl_diffuse", "gl_specular"]
        spot = draw(ui_props.DATA_PT_gl_light_spot, ctx, header=True)
        assert fields(spot) == ["spot", "spot_cutoff", "gl_spot_exponent", "gl_spot_direction"]
        assert decorated(spot) == ["gl_spot_cutoff", "gl_spot_exponent", "gl_spot_direction"]
        att = draw(ui_props.DATA_PT_gl_light_attenuation, ctx)
        assert fields(att) == ["gl_constant_attenuation", "gl_linear_attenuation", "gl_quadratic_attenuation"]
        assert any("ignores attenuation" in t for k, t in att if k == "label") == directional
    assert not ui_props.DATA_PT_gl_light.poll(SimpleNamespace(object=None, light=None))


def test_material_panels_draw_before_and_after_apply():
    bpy.ops.mesh.primitive_plane_add()
    obj = bpy.context.object
    obj.data.materials.append(bpy.data.materials.new("user"))
    log = draw(ui_props.MATERIAL_PT_gl_material, material_context(obj))
    assert ("operator", "gl_lighting.apply") in log
    assert not ui_props.MATERIAL_PT_gl_front.poll(material_context(obj))
    bpy.ops.gl_lighting.apply(scope="ACTIVE")
    ctx = material_context(obj)
    log = draw(ui_props.MATERIAL_PT_gl_material, ctx)
    labels = [t for k, t in log if k == "label"]
    assert status.UP_TO_DATE in labels and not any("State key" in t for t in labels)  # plain words up top
    assert "DEFAULT_CLOSED" in ui_props.MATERIAL_PT_gl_compiled.bl_options  # the key, for the curious
    log = draw(ui_props.MATERIAL_PT_gl_compiled, ctx)
    assert any(t.startswith("State key: GL smooth none nolight") for k, t in log if k == "label")
    front = draw(ui_props.MATERIAL_PT_gl_front, ctx)
    assert fields(front) == ["front_ambient_rgb", "front_diffuse_rgb", "front_specular_rgb", "front_emission_rgb",
                             "front_shininess"]
    assert decorated(front) == ["gl_front_ambient", "gl_front_diffuse", "gl_front_specular", "gl_front_emission",
                                "gl_front_shininess"]
    back = draw(ui_props.MATERIAL_PT_gl_back, ctx)
    assert fields(back) == ["back_same_as_front", "back_ambient_rgb", "back_diffuse_rgb", "back_specular_rgb",
                            "back_emission_rgb", "back_shininess"]
    assert decorated(back) == ["gl_back_ambient", "gl_back_diffuse", "gl_back_specular", "gl_back_emission",
                               "gl_back_shininess"]
    bpy.context.scene.gl_state.two_side = True
    gl_light(0, directional=True)  # the key changes
    log = draw(ui_props.MATERIAL_PT_gl_material, ctx)
    log = draw(ui_props.MATERIAL_PT_gl_compiled, ctx)
    assert any(t.startswith("State key: GL smooth none L0d 2s") for k, t in log if k == "label")


def test_scene_panels_label_per_pixel_only_when_chosen():
    ctx = SimpleNamespace(scene=bpy.context.scene, object=None, view_layer=bpy.context.view_layer)
    log = draw(ui_props.SCENE_PT_gl_lighting, ctx, header=True)
    assert status.PER_PIXEL_NOTE not in [t for k, t in log if k == "label"]  # GL's per-vertex look by default
    bpy.context.scene.gl_state.method = "PIXEL"
    log = draw(ui_props.SCENE_PT_gl_lighting, ctx, header=True)
    assert status.PER_PIXEL_NOTE in [t for k, t in log if k == "label"]
    assert fields(log)[:4] == ["lighting", "method", "shade_model", "normal_mode"]  # no GL state stored yet
    stored_state.ensure_scene(bpy.context.scene)  # as Apply and import do
    log = draw(ui_props.SCENE_PT_gl_lighting, ctx, header=True)
    assert fields(log)[:4] == ["gl_lighting", "method", "shade_model", "normal_mode"]
    model = draw(ui_props.SCENE_PT_gl_light_model, ctx)
    assert fields(model) == ["ambient_rgb", "gl_local_viewer", "gl_two_side", "separate_specular"]
    assert decorated(model) == ["gl_ambient", "gl_local_viewer", "gl_two_side"]
    cm = draw(ui_props.SCENE_PT_gl_color_material, ctx, header=True)
    assert fields(cm) == ["gl_color_material", "color_material_face", "color_material_mode"]
    assert ("operator", "gl_lighting.setup_exact_render") in draw(ui_props.SCENE_PT_gl_render, ctx)
    assert "DEFAULT_CLOSED" not in getattr(ui_props.SCENE_PT_gl_render, "bl_options", set())  # in sight


def test_viewport_sidebar_lists_lights_0_to_7_and_the_keys():
    built = importer.build_scene(sc.scene_from_dict(scene_dict()), method="pixel")
    ctx = SimpleNamespace(scene=built.scene, object=built.objects[0], view_layer=bpy.context.view_layer)
    assert sidebar.VIEW3D_PT_gl_lights.bl_category == "GL" and sidebar.VIEW3D_PT_gl_lights.bl_region_type == "UI"
    log = draw(sidebar.VIEW3D_PT_gl_lights, ctx)
    labels = [t for k, t in log if k == "label"]
    assert [t.split()[0] for t in labels][:8] == [f"GL_LIGHT{i}" for i in range(8)]
    assert "GL_LIGHT0  GL_LIGHT0  (directional)" in labels and "GL_LIGHT1  GL_LIGHT1  (positional, spot 40°)" in labels
    assert fields(log) == ["gl_enabled", "gl_enabled"] and log.count(("operator", "gl_lighting.light_add")) == 6
    keys = [t for k, t in draw(sidebar.VIEW3D_PT_gl_state, ctx) if k == "label"]
    assert "m: GL pixel none L0d L1psa" in keys and "1 state key(s), 1 GL material(s)" in keys
    assert "GL_LIGHTING on, per pixel (a deviation)" in keys
    built.scene.gl_state.method = "VERTEX"
    keys = [t for k, t in draw(sidebar.VIEW3D_PT_gl_state, ctx) if k == "label"]
    assert "GL_LIGHTING on, per vertex (GL_SMOOTH)" in keys and "m: GL smooth none L0d L1psa" in keys
    built.scene.gl_state.method = "PIXEL"
    bpy.data.objects["GL_LIGHT1"]["gl_spot_cutoff"] = 95.0  # typed into the Custom Properties panel
    keys = [t for k, t in draw(sidebar.VIEW3D_PT_gl_state, ctx) if k == "label"]
    assert any("gl_spot_cutoff = 95: must be in [0, 90] or exactly 180 (GL_INVALID_VALUE)" in t for t in keys)
