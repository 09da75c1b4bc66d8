"""RNA properties for the UI, with GL's hard limits, stored in the ID custom properties.

The GL data model stays what stored_state.py declares: plain ID properties on light objects,
materials and the scene, read by drivers, so a saved .blend renders without the add-on. This
module puts bpy.props in front of them for the panels: every property has get= and set= that
read and write the ID property, so there is one source of truth and nothing to synchronise.

    obj.gl_light.spot_cutoff = 30        # writes obj["gl_spot_cutoff"] = 30.0
    mat.gl_material.front_shininess      # reads mat["gl_front_shininess"]
    scene.gl_state.two_side = True       # writes scene["gl_two_side"], recompiles

GL's rules hold in the UI (the setters clamp, as Blender's own hard limits do, so nothing
invalid can be entered): shininess and spot exponent in [0, 128]; the spot cutoff is a
'Spotlight' toggle (off = GL's 180) plus a cone cutoff in [0, 90], so the one value in (90, 180)
cannot be made; attenuation factors >= 0; the light index >= 0, with 0–7 GL's own and more
flagged in the panels as beyond GL_MAX_LIGHTS. Values absent from an ID take GL's initial
state, including LIGHT0's white diffuse/specular against black for the other lights.

Structure (what the state key reads: enable, index, directional, spot on/off, attenuated or
not, shininess 0 or not, the light-model flags, the normal mode) triggers a recompile of the
scene's GL materials when it changes (live_updates.structure_changed); numbers never do, drivers carry
them. UI-only state (the remembered cone of a spot turned off, 'same as front', live updates)
lives in the property groups' own storage and is never read by a render.

Keys: the ID properties are what animates (drivers read them), so a key on a property here is
moved onto the ID property it writes (editing/animation.py); properties over string values
(separate specular, normals, shade model, method, glColorMaterial's face and mode) and UI state
are not animatable. Each RGBA colour has an `<name>_rgb` view for the panels, which hide GL's
alpha: it does not reach the renders, whose alpha is coverage.
"""
from __future__ import annotations

import math
import threading

import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, FloatVectorProperty, IntProperty, PointerProperty

from ...core import state as st
from . import apply_remove
from .. import stored_state
from ..registration import register_classes, unregister_classes

# GL's colours are display values (GL writes them to the framebuffer as they are). COLOR_GAMMA
# swatches show their numbers unconverted, so GL 0.5 is drawn as 128/255, as GL and a Raw-view
# render show it; a COLOR swatch treats them as scene-linear and sRGB-encodes them (0.5 -> 188)
GL_COLOR = "COLOR_GAMMA"
MAX_INDEX = 255  # the UI's bound; GL's own lights are 0..7, the rest are flagged beyond GL
DEFAULT_CONE = 45.0


def _clamp(value, lo=None, hi=None):
    value = float(value)
    if not math.isfinite(value):
        value = 0.0 if lo is None else lo
    if lo is not None:
        value = max(value, lo)
    if hi is not None:
        value = min(value, hi)
    return value


def _from_evaluation(idblock) -> bool:
    """A setter run by the depsgraph (an F-curve on an RNA front, evaluated on the evaluated copy
    or written back to the original from the evaluation's threads) writes nothing and never
    recompiles while Blender evaluates: the keys belong on the ID property, where
    editing/animation.py moves them before the next frame is evaluated."""
    return idblock.is_evaluated or threading.current_thread() is not threading.main_thread()


def _live():
    from . import live_updates

    return live_updates


# --- lights -----------------------------------------------------------------------------------

def light_structure(obj) -> tuple:
    r = {n: stored_state.shown_light_value(obj, n) for n in ("gl_index", "gl_enabled", "gl_directional", "gl_spot_cutoff",
                                                     "gl_constant_attenuation", "gl_linear_attenuation",
                                                     "gl_quadratic_attenuation")}
    attenuated = (r["gl_constant_attenuation"], r["gl_linear_attenuation"], r["gl_quadratic_attenuation"]) != \
        (1.0, 0.0, 0.0)
    return r["gl_index"], r["gl_enabled"], r["gl_directional"], r["gl_spot_cutoff"] != 180.0, attenuated


def _set_if_different(data, attr, value, tol=1e-6) -> None:
    current = getattr(data, attr)
    if hasattr(current, "__len__"):
        if any(abs(a - b) > tol for a, b in zip(current, value)):
            setattr(data, attr, value)
    elif abs(current - value) > tol * max(1.0, abs(value)):
        setattr(data, attr, value)


def blender_light_energy(kind: str, strength: float, distance: float, attenuation=(1.0, 0.0, 0.0)) -> float:
    """The Blender light's energy that lights a white diffuse surface facing it as GL's diffuse
    term does (§2.14.1: att × max(n·L, 0) × d_cl × d_cm, here n·L = 1, d_cm = 1), for non-GL
    materials and Material Preview with scene lights. Measured in Cycles (and EEVEE uses the
    same units): a sun of strength 1 gives 1/π; a point or spot light of 1 W at 1 m gives
    1/(4π²), falling off as 1/r². A positional GL light does not fall off unless attenuated, so
    the match holds at `distance` (the light's distance to the world origin, at least 1)."""
    if kind == "SUN":
        return math.pi * strength
    r = max(distance, 1.0)
    k0, k1, k2 = attenuation
    return 4.0 * math.pi ** 2 * r * r * strength / max(k0 + k1 * r + k2 * r * r, 1e-6)


def spot_blend_for(cutoff: float, exponent: float) -> float:
    """Blender's soft cone edge for GL's falloff cos^e: the edge softens from the angle where
    cos^e falls to one half (exponent 0 is GL's hard edge)."""
    if exponent <= 0.0 or cutoff <= 0.0:
        return 0.0
    half = math.degrees(math.acos(0.5 ** (1.0 / exponent)))
    return min(max(1.0 - half / cutoff, 0.0), 1.0)


def sync_light_display(obj) -> None:
    """What Blender shows of a GL light, so that Solid view, Material Preview and non-GL
    materials look like GL: SUN for directional, SPOT with a cone of 2 × cutoff and a blend from
    the exponent, else POINT; the diffuse colour, an energy matching GL's diffuse term
    (blender_light_energy), no shadows (GL has none). GL materials are emission and ignore it:
    their trees do the lighting. Only writes what differs, so it never loops with the handlers."""
    data = getattr(obj, "data", None)
    if obj.type != "LIGHT" or data is None or not stored_state.is_gl_light(obj):
        return
    try:  # a value GL refuses changes nothing, on screen either
        directional = stored_state.read_light_value(obj, "gl_directional")
        cutoff = stored_state.read_light_value(obj, "gl_spot_cutoff")
        diffuse = stored_state.read_light_value(obj, "gl_diffuse")
        exponent = stored_state.read_light_value(obj, "gl_spot_exponent")
        attenuation = tuple(stored_state.read_light_value(obj, f"gl_{k}_attenuation")
                            for k in ("constant", "linear", "quadratic"))
    except st.GLStateError:
        return
    kind = "SUN" if directional else ("SPOT" if cutoff != 180.0 else "POINT")
    if data.type != kind:
        data.type = kind
        data = obj.data
    if kind == "SPOT" and 0.0 <= cutoff <= 90.0:
        _set_if_different(data, "spot_size", apply_remove.spot_size_for(cutoff), 1e-7)
        _set_if_different(data, "spot_blend", spot_blend_for(cutoff, exponent))
    rgb = [max(c, 0.0) for c in diffuse[:3]]
    strength = max(rgb)
    _set_if_different(data, "color", [c / strength for c in rgb] if strength > 1.0 else rgb, 1e-7)
    # the colour carries the diffuse up to 1, the energy the rest
    energy = blender_light_energy(kind, max(strength, 1.0), obj.matrix_world.translation.length, attenuation)
    _set_if_different(data, "energy", energy)
    if data.use_shadow:
        data.use_shadow = False


def sync_material_display(mat) -> None:
    """The material's viewport colour (Solid view, Blender's diffuse_color) is its GL front
    diffuse, clamped to [0, 1] as GL clamps the lit colour."""
    if not stored_state.is_gl_material(mat):
        return
    try:  # a value GL refuses changes nothing, on screen either
        diffuse = stored_state.read_material_value(mat, "gl_front_diffuse")
    except st.GLStateError:
        return
    colour = [min(max(c, 0.0), 1.0) for c in diffuse]
    _set_if_different(mat, "diffuse_color", colour, 1e-7)


def _write_light(self, name, value, structural=False, display=False):
    obj = self.id_data
    if _from_evaluation(obj):
        return
    before = light_structure(obj) if structural else None
    stored_state.write_light_value(obj, name, value)
    if display:
        sync_light_display(obj)
    if structural and light_structure(obj) != before:
        _live().structure_changed(obj)


def _light_float(name, lo=None, hi=None, structural=False, display=False):
    def get(self):
        return float(stored_state.shown_light_value(self.id_data, name))

    def set(self, value):
        _write_light(self, name, _clamp(value, lo, hi), structural, display)
    return get, set


def _light_vector(name, size, display=False):
    def get(self):
        return tuple(stored_state.shown_light_value(self.id_data, name))[:size]

    def set(self, value):
        v = [_clamp(x) for x in value]
        _write_light(self, name, v, display=display)
    return get, set


def _get_index(self):
    return int(stored_state.shown_light_value(self.id_data, "gl_index"))


def _set_index(self, value):
    _write_light(self, "gl_index", int(min(max(int(value), 0), MAX_INDEX)), structural=True)


def _get_enabled(self):
    return bool(stored_state.shown_light_value(self.id_data, "gl_enabled"))


def _set_enabled(self, value):
    _write_light(self, "gl_enabled", bool(value), structural=True)


def _get_type(self):
    return 1 if stored_state.shown_light_value(self.id_data, "gl_directional") else 0


def _set_type(self, value):
    _write_light(self, "gl_directional", int(value) == 1, structural=True, display=True)


def _get_spot(self):
    return stored_state.shown_light_value(self.id_data, "gl_spot_cutoff") != 180.0


def _set_spot(self, value):
    obj = self.id_data
    if _from_evaluation(obj):
        return
    current = stored_state.shown_light_value(obj, "gl_spot_cutoff")
    if bool(value) == (current != 180.0):
        return
    if value:
        cone = self.cone_memory if self.cone_remembered else DEFAULT_CONE
        _write_light(self, "gl_spot_cutoff", cone, structural=True, display=True)
    else:
        self.cone_memory, self.cone_remembered = current, True
        _write_light(self, "gl_spot_cutoff", 180.0, structural=True, display=True)


def _get_cutoff(self):
    c = stored_state.shown_light_value(self.id_data, "gl_spot_cutoff")
    if c == 180.0:  # no cone: show the one that comes back when the spot is turned on
        return self.cone_memory if self.cone_remembered else DEFAULT_CONE
    return min(max(c, 0.0), 90.0)


def _set_cutoff(self, value):
    if _from_evaluation(self.id_data):
        return
    value = _clamp(value, 0.0, 90.0)
    if stored_state.shown_light_value(self.id_data, "gl_spot_cutoff") == 180.0:
        self.cone_memory, self.cone_remembered = value, True  # the spot is off: remembered for later
        return
    _write_light(self, "gl_spot_cutoff", value, display=True)


class GLLightSettings(bpy.types.PropertyGroup):
    """GL_LIGHT<i> state of a light object (stored in its custom properties gl_*)"""

    index: IntProperty(name="Index", description="GL_LIGHT<i>: GL has lights 0–7 (GL_MAX_LIGHTS = 8); higher "
                                                  "numbers are beyond GL", min=0, max=MAX_INDEX, soft_max=7,
                       get=_get_index, set=_set_index, options=set())
    enabled: BoolProperty(name="Enabled", description="glEnable(GL_LIGHT<i>)", get=_get_enabled, set=_set_enabled)
    ambient: FloatVectorProperty(name="Ambient", description="GL_AMBIENT", size=4, subtype=GL_COLOR,
                                 soft_min=0.0, soft_max=1.0, get=_light_vector("gl_ambient", 4)[0],
                                 set=_light_vector("gl_ambient", 4)[1])
    diffuse: FloatVectorProperty(name="Diffuse", description="GL_DIFFUSE (GL's initial value: white for LIGHT0, "
                                                             "black for the others)", size=4, subtype=GL_COLOR,
                                 soft_min=0.0, soft_max=1.0, get=_light_vector("gl_diffuse", 4)[0],
                                 set=_light_vector("gl_diffuse", 4, display=True)[1])
    specular: FloatVectorProperty(name="Specular", description="GL_SPECULAR (GL's initial value: white for LIGHT0, "
                                                               "black for the others)", size=4, subtype=GL_COLOR,
                                  soft_min=0.0, soft_max=1.0, get=_light_vector("gl_specular", 4)[0],
                                  set=_light_vector("gl_specular", 4)[1])
    light_type: EnumProperty(name="Type", description="GL_POSITION's w", items=(
        ("POSITIONAL", "Positional", "w = 1: the light sits at the object's location", "LIGHT_POINT", 0),
        ("DIRECTIONAL", "Directional", "w = 0: infinitely far along the object's +Z axis, shining along −Z",
         "LIGHT_SUN", 1)), get=_get_type, set=_set_type)
    spot: BoolProperty(name="Spotlight", description="A cone (GL_SPOT_CUTOFF in [0, 90]); off = GL's 180, no cone",
                       get=_get_spot, set=_set_spot)
    spot_cutoff: FloatProperty(name="Cutoff", description="GL_SPOT_CUTOFF: the cone's half angle, [0, 90] degrees",
                               min=0.0, max=90.0, precision=3, get=_get_cutoff, set=_set_cutoff)
    spot_exponent: FloatProperty(name="Exponent", description="GL_SPOT_EXPONENT, [0, 128]", min=0.0, max=128.0,
                                 get=_light_float("gl_spot_exponent", 0.0, 128.0)[0],
                                 set=_light_float("gl_spot_exponent", 0.0, 128.0, display=True)[1])
    spot_direction: FloatVectorProperty(name="Direction", description="GL_SPOT_DIRECTION in the object's local "
                                                                      "frame (default −Z)", size=3, subtype="XYZ",
                                        get=_light_vector("gl_spot_direction", 3)[0],
                                        set=_light_vector("gl_spot_direction", 3)[1])
    constant_attenuation: FloatProperty(name="Constant", description="GL_CONSTANT_ATTENUATION k0 >= 0", min=0.0,
                                        soft_max=10.0, get=_light_float("gl_constant_attenuation", 0.0)[0],
                                        set=_light_float("gl_constant_attenuation", 0.0, structural=True, display=True)[1])
    linear_attenuation: FloatProperty(name="Linear", description="GL_LINEAR_ATTENUATION k1 >= 0", min=0.0,
                                      soft_max=10.0, get=_light_float("gl_linear_attenuation", 0.0)[0],
                                      set=_light_float("gl_linear_attenuation", 0.0, structural=True, display=True)[1])
    quadratic_attenuation: FloatProperty(name="Quadratic", description="GL_QUADRATIC_ATTENUATION k2 >= 0", min=0.0,
                                         soft_max=10.0, get=_light_float("gl_quadratic_attenuation", 0.0)[0],
                                         set=_light_float("gl_quadratic_attenuation", 0.0, structural=True, display=True)[1])
    # UI state only (this group's own storage; never read by a render)
    cone_memory: FloatProperty(name="Remembered cutoff", min=0.0, max=90.0, default=DEFAULT_CONE,
                               options={"HIDDEN"})
    cone_remembered: BoolProperty(default=False, options={"HIDDEN"})

    @property
    def is_gl(self) -> bool:
        return stored_state.is_gl_light(self.id_data)

    @property
    def beyond_gl(self) -> bool:
        return self.index >= st.MAX_GL_LIGHTS


# --- materials --------------------------------------------------------------------------------

def material_structure(mat) -> tuple:
    return tuple(stored_state.shown_material_value(mat, f"gl_{f}_shininess") == 0.0 for f in stored_state.FACES)


def _write_material(self, face, channel, value):
    mat = self.id_data
    if _from_evaluation(mat):
        return
    before = material_structure(mat)
    faces = ("front", "back") if face == "front" and self.back_same_as_front else (face,)
    for f in faces:
        stored_state.write_material_value(mat, f"gl_{f}_{channel}", value)
    sync_material_display(mat)
    if material_structure(mat) != before:
        _live().structure_changed(mat)


def _material_prop(face, channel):
    name = f"gl_{face}_{channel}"
    if channel == "shininess":
        def get(self):
            return float(stored_state.shown_material_value(self.id_data, name))

        def set(self, value):
            _write_material(self, face, channel, _clamp(value, 0.0, 128.0))
        return FloatProperty(name="Shininess", description=f"glMaterial({face}, GL_SHININESS), [0, 128]",
                             min=0.0, max=128.0, get=get, set=set)

    def get(self):
        return tuple(stored_state.shown_material_value(self.id_data, name))

    def set(self, value):
        _write_material(self, face, channel, [_clamp(v) for v in value])
    return FloatVectorProperty(name=channel.capitalize(), description=f"glMaterial({face}, GL_{channel.upper()})",
                               size=4, subtype=GL_COLOR, soft_min=0.0, soft_max=1.0, get=get, set=set)


def _same_as_front_update(self, context):
    if self.back_same_as_front:
        mat = self.id_data
        before = material_structure(mat)
        for ch in stored_state.MATERIAL_CHANNELS + ("shininess",):
            stored_state.write_material_value(mat, f"gl_back_{ch}", stored_state.shown_material_value(mat, f"gl_front_{ch}"))
        if material_structure(mat) != before:
            _live().structure_changed(mat)


_material_annotations = {f"{face}_{ch}": _material_prop(face, ch)
                         for face in stored_state.FACES for ch in stored_state.MATERIAL_CHANNELS + ("shininess",)}
_material_annotations["back_same_as_front"] = BoolProperty(
    name="Same as Front", description="glMaterial(GL_FRONT_AND_BACK, ...): editing the front sets the back too",
    default=False, update=_same_as_front_update, options=set())

GLMaterialSettings = type("GLMaterialSettings", (bpy.types.PropertyGroup,), {
    "__doc__": "glMaterial state of a material (stored in its custom properties gl_front_* / gl_back_*)",
    "__annotations__": _material_annotations,
    "is_gl": property(lambda self: stored_state.is_gl_material(self.id_data)),
})


# --- the scene --------------------------------------------------------------------------------

def scene_structure(scene) -> tuple:
    return tuple(stored_state.shown_scene_value(scene, n) for n in ("gl_lighting", "gl_local_viewer", "gl_two_side",
                                                            "gl_color_control", "gl_normal_mode",
                                                            "gl_color_material", "gl_color_material_face",
                                                            "gl_color_material_mode")) + \
        (stored_state.shown_scene_method(scene),)


def _write_scene(self, name, value, structural=True):
    scene = self.id_data
    if _from_evaluation(scene):
        return
    before = scene_structure(scene) if structural else None
    stored_state.write_scene_value(scene, name, value)
    if structural and scene_structure(scene) != before:
        _live().structure_changed(scene)


def _scene_bool(name):
    def get(self):
        return bool(stored_state.shown_scene_value(self.id_data, name))

    def set(self, value):
        _write_scene(self, name, bool(value))
    return get, set


def _scene_colour(name):
    def get(self):
        return tuple(stored_state.shown_scene_value(self.id_data, name))

    def set(self, value):
        _write_scene(self, name, [_clamp(v) for v in value], structural=False)
    return get, set


def _scene_enum(name, values):
    def get(self):
        v = stored_state.shown_scene_value(self.id_data, name)
        return values.index(v) if v in values else 0

    def set(self, value):
        _write_scene(self, name, values[int(value)])
    return get, set


def _get_separate(self):
    return stored_state.shown_scene_value(self.id_data, "gl_color_control") == "separate_specular"


def _set_separate(self, value):
    _write_scene(self, "gl_color_control", "separate_specular" if value else "single")


def _get_method(self):
    return 1 if stored_state.shown_scene_method(self.id_data) == "pixel" else 0


def _set_method(self, value):
    scene = self.id_data
    if scene.get("gl_method") != stored_state.LIGHTING_METHODS[value]:
        scene["gl_method"] = stored_state.LIGHTING_METHODS[value]
        _live().structure_changed(scene)


class GLSceneSettings(bpy.types.PropertyGroup):
    """Global GL state of a scene (stored in its custom properties gl_*)"""

    lighting: BoolProperty(name="GL_LIGHTING", description="glEnable(GL_LIGHTING); off, objects show their "
                                                           "current color", get=_scene_bool("gl_lighting")[0],
                           set=_scene_bool("gl_lighting")[1])
    ambient: FloatVectorProperty(name="Global Ambient", description="GL_LIGHT_MODEL_AMBIENT", size=4,
                                 subtype=GL_COLOR, soft_min=0.0, soft_max=1.0, get=_scene_colour("gl_ambient")[0],
                                 set=_scene_colour("gl_ambient")[1])
    local_viewer: BoolProperty(name="Local Viewer", description="GL_LIGHT_MODEL_LOCAL_VIEWER: the eye at the "
                                                                "camera, not infinitely far along +Z",
                               get=_scene_bool("gl_local_viewer")[0], set=_scene_bool("gl_local_viewer")[1])
    two_side: BoolProperty(name="Two-Sided", description="GL_LIGHT_MODEL_TWO_SIDE: back faces use the back "
                                                         "material and −n", get=_scene_bool("gl_two_side")[0],
                           set=_scene_bool("gl_two_side")[1])
    separate_specular: BoolProperty(name="Separate Specular", description="GL_LIGHT_MODEL_COLOR_CONTROL = "
                                    "GL_SEPARATE_SPECULAR_COLOR", get=_get_separate, set=_set_separate,
                                    options=set())
    normal_mode: EnumProperty(name="Normals", description="What GL does to normals after the modelview", items=(
        ("NONE", "As Given", "Neither GL_NORMALIZE nor GL_RESCALE_NORMAL", 0),
        ("RESCALE", "GL_RESCALE_NORMAL", "Rescale by the modelview's uniform scale", 1),
        ("NORMALIZE", "GL_NORMALIZE", "Normalize every eye normal", 2)),
        get=_scene_enum("gl_normal_mode", st.NORMAL_MODES)[0], set=_scene_enum("gl_normal_mode", st.NORMAL_MODES)[1],
        options=set())
    shade_model: EnumProperty(name="Shade Model", description="glShadeModel: GL state, saved with the scene; the "
                                                              "per-pixel method does not use it", items=(
        ("SMOOTH", "GL_SMOOTH", "Gouraud: light per vertex, interpolate colors", 0),
        ("FLAT", "GL_FLAT", "The provoking vertex's color over each triangle", 1)),
        get=_scene_enum("gl_shade_model", st.SHADE_MODELS)[0], set=_scene_enum("gl_shade_model", st.SHADE_MODELS)[1],
        options=set())
    method: EnumProperty(name="Lit", description="Where the GL equation is evaluated", items=(
        ("VERTEX", "Per Vertex (GL)", "GL's own: each vertex lit, colors interpolated (GL_SMOOTH) or the "
                                      "provoking vertex's (GL_FLAT), in a Geometry Nodes modifier", 0),
        ("PIXEL", "Per Pixel (deviation)", "Every pixel lit with the interpolated normal: NOT what GL does "
                                           "(smoother highlights, rounder spot edges)", 1)),
        get=_get_method, set=_set_method, options=set())
    clear_color: FloatVectorProperty(name="Clear Color", description="glClearColor (renders are transparent; "
                                                                      "the reference shows it)", size=4,
                                     subtype=GL_COLOR, soft_min=0.0, soft_max=1.0,
                                     get=_scene_colour("gl_clear_color")[0], set=_scene_colour("gl_clear_color")[1])
    color_material: BoolProperty(name="Color Material", description="glEnable(GL_COLOR_MATERIAL): the current "
                                 "color (the mesh's gl_color attribute) replaces the tracked material colors",
                                 get=_scene_bool("gl_color_material")[0], set=_scene_bool("gl_color_material")[1])
    color_material_face: EnumProperty(name="Face", description="glColorMaterial's face", items=(
        ("FRONT", "Front", "GL_FRONT", 0), ("BACK", "Back", "GL_BACK", 1),
        ("FRONT_AND_BACK", "Front and Back", "GL_FRONT_AND_BACK", 2)),
        get=_scene_enum("gl_color_material_face", st.FACES)[0],
        set=_scene_enum("gl_color_material_face", st.FACES)[1], options=set())
    color_material_mode: EnumProperty(name="Mode", description="glColorMaterial's mode: the material colors that "
                                                               "track the current color", items=(
        ("EMISSION", "Emission", "GL_EMISSION", 0), ("AMBIENT", "Ambient", "GL_AMBIENT", 1),
        ("DIFFUSE", "Diffuse", "GL_DIFFUSE", 2), ("SPECULAR", "Specular", "GL_SPECULAR", 3),
        ("AMBIENT_AND_DIFFUSE", "Ambient and Diffuse", "GL_AMBIENT_AND_DIFFUSE", 4)),
        get=_scene_enum("gl_color_material_mode", st.COLOR_MATERIAL_MODES)[0],
        set=_scene_enum("gl_color_material_mode", st.COLOR_MATERIAL_MODES)[1], options=set())
    # UI state only
    live_update: BoolProperty(name="Live Updates", description="Recompile GL materials when the state's structure "
                                                               "changes (numbers never need it)", default=True,
                              options=set())


def _add_rgb_views(cls) -> None:
    """`<colour>_rgb` beside every RGBA property: what the panels draw. GL's alpha of a lit
    colour is the material's diffuse alpha (§2.14.1), but the renders' alpha is coverage, so an
    alpha field would change nothing: the panels hide it, the RGBA properties keep it for scripts
    and scene files. The view reads and writes through the RGBA property (same limits, same
    'same as front'), keeping the stored alpha."""
    for name, prop in list(cls.__annotations__.items()):
        if isinstance(prop, str):  # `from __future__ import annotations`: Blender evaluates them so too
            prop = eval(prop, globals())
        kw = getattr(prop, "keywords", {})
        if getattr(prop, "function", None) is not FloatVectorProperty or kw.get("size") != 4:
            continue
        view = {k: v for k, v in kw.items() if k not in ("size", "get", "set", "default")}
        cls.__annotations__[f"{name}_rgb"] = FloatVectorProperty(size=3, **_rgb_of(kw["get"], kw["set"]), **view)


def _rgb_of(get4, set4) -> dict:
    def get(self):
        return tuple(get4(self))[:3]

    def set(self, value):
        set4(self, list(value)[:3] + [tuple(get4(self))[3]])
    return {"get": get, "set": set}


for _cls in (GLLightSettings, GLMaterialSettings, GLSceneSettings):
    _add_rgb_views(_cls)


classes = (GLLightSettings, GLMaterialSettings, GLSceneSettings)

POINTERS = ((bpy.types.Object, "gl_light", GLLightSettings), (bpy.types.Material, "gl_material", GLMaterialSettings),
            (bpy.types.Scene, "gl_state", GLSceneSettings))


def register():
    register_classes(classes)
    for owner, attr, cls in POINTERS:
        setattr(owner, attr, PointerProperty(type=cls, name="GL", description=cls.__doc__))


def unregister():
    for owner, attr, _ in reversed(POINTERS):
        if hasattr(owner, attr):
            delattr(owner, attr)
    unregister_classes(classes)
