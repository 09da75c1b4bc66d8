"""RNA front of an object's own GL draw state (stored_state.OBJECT_PROPS), for the Object tab.

Every field starts "As Scene": no ID property, the object draws with the scene's value. Picking
a value writes the ID property (the one source of truth, read by the compiler, the exporter and
`check`); picking "As Scene" again deletes it. Choices are enums, so nothing outside GL's values
can be entered; every change of a field is structural (it changes the object's state keys or
its tree's stores) and recompiles the object's scenes, except the ambient colour, which drivers
carry. The Properties editor pushes an undo step for each edit, as for any property.

    obj.gl_draw.shade_model = "FLAT"      # obj["gl_shade_model"] = "flat", recompiles
    obj.gl_draw.lighting = "SCENE"        # del obj["gl_lighting"]
"""
import bpy
from bpy.props import BoolProperty, EnumProperty, FloatVectorProperty

from ...core import state as st
from .. import stored_state
from ..registration import register_classes, unregister_classes

SCENE = ("SCENE", "As Scene", "The scene's value (no property on this object)")


def _live():
    from . import live_updates

    return live_updates


def _write(obj, name: str, value) -> None:
    if obj.is_evaluated:
        return
    before = repr(stored_state.read_object_state(obj)) if _valid(obj) else None
    stored_state.write_object_value(obj, name, value)
    if before is None or repr(stored_state.read_object_state(obj)) != before:
        _live().structure_changed(obj)


def _valid(obj) -> bool:
    try:
        stored_state.read_object_state(obj)
        return True
    except st.GLStateError:
        return False


def _choice(name: str, values: tuple, labels: tuple):
    """An enum over a stored string (or bool) value: item 0 is As Scene."""
    items = [SCENE] + [(str(v).upper(), label, f"{name} = {v!r}") for v, label in zip(values, labels)]

    def getter(self):
        obj = self.id_data
        if name not in obj:
            return 0
        try:
            v = stored_state.check_value("", name, stored_state.OBJECT_PROPS[name][0], obj[name])
        except st.GLStateError:
            return 0
        return values.index(v) + 1 if v in values else 0

    def setter(self, index):
        _write(self.id_data, name, None if index == 0 else values[index - 1])
    return EnumProperty(name=name, items=[(i, l, d, n) for n, (i, l, d) in enumerate(items)], get=getter,
                        set=setter, options=set())


_ON_OFF = ((True, False), ("On", "Off"))


def _ambient_get(self):
    obj = self.id_data
    try:
        return tuple(stored_state.read_object_state(obj).get("gl_ambient", stored_state.OBJECT_PROPS["gl_ambient"][0]))
    except st.GLStateError:
        return stored_state.OBJECT_PROPS["gl_ambient"][0]


def _ambient_set(self, value):
    obj = self.id_data
    if obj.is_evaluated:
        return
    had = "gl_ambient" in obj
    stored_state.write_object_value(obj, "gl_ambient", [float(v) for v in value])
    if not had:
        _live().structure_changed(obj)


def _own_ambient_get(self):
    return "gl_ambient" in self.id_data


def _own_ambient_set(self, on):
    obj = self.id_data
    if bool(on) == ("gl_ambient" in obj):
        return
    scene_value = stored_state.shown_scene_value(bpy.context.scene, "gl_ambient") if bpy.context.scene else None
    _write(obj, "gl_ambient", list(scene_value or stored_state.OBJECT_PROPS["gl_ambient"][0]) if on else None)


class GLDrawSettings(bpy.types.PropertyGroup):
    """The GL state this object is drawn with, field by field 'As Scene' or its own"""

    lighting: _choice("gl_lighting", *_ON_OFF)
    shade_model: _choice("gl_shade_model", st.SHADE_MODELS, ("GL_SMOOTH", "GL_FLAT"))
    normal_mode: _choice("gl_normal_mode", st.NORMAL_MODES, ("As Given", "GL_RESCALE_NORMAL", "GL_NORMALIZE"))
    color_material: _choice("gl_color_material", *_ON_OFF)
    color_material_face: _choice("gl_color_material_face", st.FACES, ("Front", "Back", "Front and Back"))
    color_material_mode: _choice("gl_color_material_mode", st.COLOR_MATERIAL_MODES,
                                 ("Emission", "Ambient", "Diffuse", "Specular", "Ambient and Diffuse"))
    two_side: _choice("gl_two_side", *_ON_OFF)
    local_viewer: _choice("gl_local_viewer", *_ON_OFF)
    color_control: _choice("gl_color_control", st.COLOR_CONTROLS, ("Single Color", "Separate Specular"))
    own_ambient: BoolProperty(name="Own Ambient", description="GL_LIGHT_MODEL_AMBIENT of this object's draw, "
                              "not the scene's", get=_own_ambient_get, set=_own_ambient_set, options=set())
    ambient: FloatVectorProperty(name="Ambient", description="GL_LIGHT_MODEL_AMBIENT for this object's draw", size=4,
                                 subtype="COLOR_GAMMA", soft_min=0.0, soft_max=1.0, get=_ambient_get,
                                 set=_ambient_set)
    front_face: _choice("gl_front_face", ("ccw", "cw"), ("GL_CCW", "GL_CW"))
    cull_face: _choice("gl_cull_face", stored_state.CULL_CHOICES, ("Disabled", "GL_FRONT", "GL_BACK",
                                                                    "GL_FRONT_AND_BACK"))


for _i in range(st.MAX_GL_LIGHTS):
    GLDrawSettings.__annotations__[f"light{_i}"] = _choice(f"gl_light{_i}_enabled", *_ON_OFF)

FIELDS = ("lighting", "shade_model", "normal_mode", "two_side", "local_viewer", "color_control", "color_material",
          "color_material_face", "color_material_mode", "front_face", "cull_face")

classes = (GLDrawSettings,)


def register():
    register_classes(classes)
    bpy.types.Object.gl_draw = bpy.props.PointerProperty(type=GLDrawSettings, name="GL Draw State",
                                                         description=GLDrawSettings.__doc__)


def unregister():
    if hasattr(bpy.types.Object, "gl_draw"):
        del bpy.types.Object.gl_draw
    unregister_classes(classes)
