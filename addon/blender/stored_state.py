"""The Blender-side data model of GL state: plain ID custom properties, declared here once.

Why ID properties and not a bpy.props PropertyGroup: the generated trees read every GL number
through drivers, and a .blend must render identically without the add-on. In Blender 5.0,
properties defined with bpy.props live outside the ID-property storage (`obj["x"]` no longer
reaches them), so a driver could read them only while the add-on is registered. ID custom
properties are saved with the file and are readable by drivers with simple expressions. The
panels edit them through bpy.props whose get=/set= read and write these ID properties (editing/properties.py:
one source of truth, with GL's hard limits); the Custom Properties panels show them raw, with
the ranges set here.

Where things live:
- GL lights: on the Blender light object (`gl_index`, colours, spot, attenuation, ...). Its
  transform is the GL position and spot direction (docs/blender-mapping.md).
- GL materials: on the Blender material (`gl_front_*`, `gl_back_*`).
- The light model and other global state: on the scene (`gl_ambient`, `gl_two_side`, ...).
- The camera's eye offset (orthographic near plane <= 0): on the camera object.

Numbers may change at any time (drivers pick them up); the STRUCTURAL fields (those the state
key reads: enabled, directional, spot cutoff = 180, attenuated, shininess = 0, the light model's
flags, the normal mode) need a recompile (compiler.compile_scene) when they change; with the
add-on registered, editing/live_updates.py does it.
"""
from __future__ import annotations

from dataclasses import dataclass

import bpy

from ..core import state as st

classes = ()  # nothing to register: the data model is ID properties (see above)

GL_TAG = "gl_managed"  # what the add-on made an ID or node for; not "gl_lighting", the scene's GL_LIGHTING flag

# name: (default, description, soft_min, soft_max); arrays are RGBA or XYZ
LIGHT_PROPS = {
    "gl_index": (0, "GL light number (GL_LIGHT<i>)", 0, st.MAX_GL_LIGHTS - 1),
    "gl_enabled": (True, "glEnable(GL_LIGHT<i>)", None, None),
    "gl_ambient": ((0.0, 0.0, 0.0, 1.0), "GL_AMBIENT", None, None),
    "gl_diffuse": ((1.0, 1.0, 1.0, 1.0), "GL_DIFFUSE", None, None),
    "gl_specular": ((1.0, 1.0, 1.0, 1.0), "GL_SPECULAR", None, None),
    "gl_directional": (False, "GL_POSITION w = 0: shines along the object's -Z (from its +Z)", None, None),
    "gl_spot_direction": ((0.0, 0.0, -1.0), "GL_SPOT_DIRECTION in the object's local frame", None, None),
    "gl_spot_exponent": (0.0, "GL_SPOT_EXPONENT", 0.0, 128.0),
    "gl_spot_cutoff": (180.0, "GL_SPOT_CUTOFF in degrees: [0, 90] or 180 (no cone)", 0.0, 180.0),
    "gl_constant_attenuation": (1.0, "GL_CONSTANT_ATTENUATION", 0.0, None),
    "gl_linear_attenuation": (0.0, "GL_LINEAR_ATTENUATION", 0.0, None),
    "gl_quadratic_attenuation": (0.0, "GL_QUADRATIC_ATTENUATION", 0.0, None),
}

MATERIAL_CHANNELS = ("ambient", "diffuse", "specular", "emission")
FACES = ("front", "back")
MATERIAL_PROPS = {}
for _face in FACES:
    for _ch in MATERIAL_CHANNELS:
        MATERIAL_PROPS[f"gl_{_face}_{_ch}"] = (getattr(st.Material(), _ch), f"glMaterial({_face}, GL_{_ch.upper()})",
                                               None, None)
    MATERIAL_PROPS[f"gl_{_face}_shininess"] = (0.0, f"glMaterial({_face}, GL_SHININESS)", 0.0, 128.0)

SCENE_PROPS = {
    "gl_lighting": (True, "glEnable(GL_LIGHTING)", None, None),
    "gl_ambient": ((0.2, 0.2, 0.2, 1.0), "GL_LIGHT_MODEL_AMBIENT", None, None),
    "gl_local_viewer": (False, "GL_LIGHT_MODEL_LOCAL_VIEWER", None, None),
    "gl_two_side": (False, "GL_LIGHT_MODEL_TWO_SIDE", None, None),
    "gl_color_control": ("single", "GL_LIGHT_MODEL_COLOR_CONTROL: 'single' or 'separate_specular'", None, None),
    "gl_normal_mode": ("none", "'none', 'rescale' (GL_RESCALE_NORMAL) or 'normalize' (GL_NORMALIZE)", None, None),
    "gl_shade_model": ("smooth", "glShadeModel: 'smooth' or 'flat' (the per-pixel method ignores it)", None, None),
    "gl_color_material": (False, "glEnable(GL_COLOR_MATERIAL): the current color (the mesh's gl_color attribute) "
                          "replaces the tracked material colors", None, None),
    "gl_color_material_face": ("front_and_back", "glColorMaterial face: 'front', 'back' or 'front_and_back'",
                               None, None),
    "gl_color_material_mode": ("ambient_and_diffuse", "glColorMaterial mode: 'emission', 'ambient', 'diffuse', "
                               "'specular' or 'ambient_and_diffuse'", None, None),
    "gl_clear_color": ((0.0, 0.0, 0.0, 0.0), "glClearColor (the reference's background; renders are transparent)",
                       None, None),
}

CAMERA_PROPS = {
    "gl_eye_offset": (0.0, "How far the GL eye lies in front of this camera (orthographic near <= 0)", None, None),
}

# scene["gl_method"]: "vertex" = GL's own (per vertex, smooth or flat by gl_shade_model), the default;
# "pixel" = lit per pixel, a labelled deviation
LIGHTING_METHODS = ("vertex", "pixel")

# mesh attributes written by the importer and read by the trees
ATTR_NORMAL = "gl_normal"            # POINT FLOAT_VECTOR: the GL normals as given (object space)
ATTR_NORMAL_UNIT = "gl_normal_unit"  # POINT FLOAT_VECTOR: n / |n M^-1| (GL_NORMALIZE's per-vertex step)
ATTR_COLOR = "gl_color"              # POINT (or CORNER) FLOAT_COLOR: the current colour (glColor) per vertex,
#                                      read by unlit trees and by GL_COLOR_MATERIAL's tracked channels
# on the mesh: where its GL normals came from. "scene" = a scene file's normals, one Blender
# vertex per GL vertex (the importer); "blender" = Blender's own corner normals, written by
# Apply (editing/apply_remove.py) as CORNER attributes, refreshed by every Apply and removed by Remove
MESH_NORMALS_PROP = "gl_normals"


# GL's hard upper limits that an ID property's UI data can hold (the cutoff's rule, [0, 90] or
# exactly 180, cannot be an interval: the RNA layer (editing/properties.py) and read_light() enforce it)
HARD_MAX = {"gl_spot_exponent": 128.0, "gl_front_shininess": 128.0, "gl_back_shininess": 128.0,
            "gl_spot_cutoff": 180.0}


def _store(idblock, props: dict, name: str, value, default=None) -> None:
    """Write one GL value with its UI data (description, GL's range, the default to reset to).

    The ID is tagged: writing an ID property from Python does not tag it, so the depsgraph's
    evaluated copy, which is what drivers read, would keep the values (or the absence of a new
    value) it had when it was last evaluated. A driver reading an absent property fails, and
    Blender then skips it for good (drivers.revive)."""
    declared, description, lo, hi = props[name]
    default = declared if default is None else default
    if isinstance(default, tuple):
        value = [float(v) for v in value]
    elif isinstance(default, bool):
        value = bool(value)
    elif isinstance(default, int):
        value = int(value)
    elif isinstance(default, float):
        value = float(value)
    idblock[name] = value
    ui = idblock.id_properties_ui(name)
    kw = {"description": description}
    if isinstance(default, tuple) or isinstance(default, float):
        kw["default"] = list(default) if isinstance(default, tuple) else default
        if lo is not None:
            kw["soft_min"] = kw["min"] = lo
        if hi is not None:
            kw["soft_max"] = hi
        if name in HARD_MAX:
            kw["max"] = HARD_MAX[name]
        if isinstance(default, tuple):
            kw["subtype"] = "COLOR" if len(default) == 4 else "XYZ"
    elif isinstance(default, int) and not isinstance(default, bool):
        kw["default"] = default
        if lo is not None:
            kw["min"] = lo
    ui.update(**kw)
    idblock.update_tag()


def _read(idblock, props: dict, name: str):
    default = props[name][0]
    value = idblock.get(name, default)
    if isinstance(default, tuple):
        return tuple(float(v) for v in value)
    if isinstance(default, bool):
        return bool(value)
    if isinstance(default, int):
        return int(value)
    if isinstance(default, float):
        return float(value)
    return str(value)


# --- lights ---------------------------------------------------------------------------------

def is_gl_light(obj) -> bool:
    return obj.get(GL_TAG) == "light"


def light_defaults(index: int) -> dict:
    """GL's initial values of GL_LIGHT<index> as ID property values (GL 2.1 Table 2.10): only
    LIGHT0 has a white diffuse and specular colour; the others start black."""
    light = st.Light.default(index)
    return {"gl_index": index, "gl_enabled": True, "gl_ambient": light.ambient, "gl_diffuse": light.diffuse,
            "gl_specular": light.specular, "gl_directional": light.directional,
            "gl_spot_direction": light.spot_direction, "gl_spot_exponent": light.spot_exponent,
            "gl_spot_cutoff": light.spot_cutoff, "gl_constant_attenuation": light.constant_attenuation,
            "gl_linear_attenuation": light.linear_attenuation,
            "gl_quadratic_attenuation": light.quadratic_attenuation}


def write_light_value(obj, name: str, value) -> None:
    """One light value, with the UI data's default for the light's own index."""
    index = int(obj.get("gl_index", 0)) if name != "gl_index" else int(value)
    _store(obj, LIGHT_PROPS, name, value, default=light_defaults(max(index, 0)).get(name))


def write_light(obj, light: st.Light, directional: bool, spot_direction_local) -> None:
    """Store a GL light's parameters on a Blender object (its transform is set by the caller)."""
    obj[GL_TAG] = "light"
    values = {
        "gl_index": light.index, "gl_enabled": light.enabled, "gl_ambient": light.ambient,
        "gl_diffuse": light.diffuse, "gl_specular": light.specular, "gl_directional": directional,
        "gl_spot_direction": spot_direction_local, "gl_spot_exponent": light.spot_exponent,
        "gl_spot_cutoff": light.spot_cutoff, "gl_constant_attenuation": light.constant_attenuation,
        "gl_linear_attenuation": light.linear_attenuation, "gl_quadratic_attenuation": light.quadratic_attenuation,
    }
    defaults = light_defaults(light.index)
    for name, value in values.items():
        _store(obj, LIGHT_PROPS, name, value, default=defaults[name])


def read_light_value(obj, name: str):
    """One light value as stored, or GL's initial value for the light's index when absent."""
    if name in obj:
        return _read(obj, LIGHT_PROPS, name)
    index = max(int(obj.get("gl_index", 0)), 0)
    value = light_defaults(index)[name]
    return tuple(float(v) for v in value) if isinstance(value, tuple) else value


@dataclass(frozen=True)
class LightData:
    """What the compiler needs to know about one GL light object (structure, not numbers)."""

    obj: object
    index: int
    enabled: bool
    directional: bool
    spot: bool
    attenuated: bool


def read_light(obj) -> LightData:
    path = f"objects[{obj.name!r}]"
    r = {name: _read(obj, LIGHT_PROPS, name) for name in LIGHT_PROPS}
    index = r["gl_index"]
    if index < 0:
        raise st.GLStateError(f"{path}.gl_index", index, "must be >= 0")
    st.check_cutoff(f"{path}.gl_spot_cutoff", r["gl_spot_cutoff"])
    st.check_range(f"{path}.gl_spot_exponent", r["gl_spot_exponent"], 0, 128)
    for k in ("gl_constant_attenuation", "gl_linear_attenuation", "gl_quadratic_attenuation"):
        st.check_attenuation(f"{path}.{k}", r[k])
    attenuated = (r["gl_constant_attenuation"], r["gl_linear_attenuation"], r["gl_quadratic_attenuation"]) != (1.0, 0.0, 0.0)
    return LightData(obj, index, r["gl_enabled"], r["gl_directional"], r["gl_spot_cutoff"] != 180.0, attenuated)


def scene_lights(scene) -> list[LightData]:
    """The scene's GL light objects, by GL index; an index used twice is an error."""
    lights = sorted((read_light(o) for o in scene.objects if is_gl_light(o)), key=lambda l: l.index)
    for a, b in zip(lights, lights[1:]):
        if a.index == b.index:
            raise st.GLStateError(f"objects[{b.obj.name!r}].gl_index", b.index,
                                  f"GL_LIGHT{b.index} is also {a.obj.name!r}; each GL light index may appear once")
    return lights


# --- materials -------------------------------------------------------------------------------

def is_gl_material(mat) -> bool:
    return mat is not None and mat.get(GL_TAG) == "material"


def write_material(mat, pair: st.MaterialPair) -> None:
    mat[GL_TAG] = "material"
    for face in FACES:
        m = getattr(pair, face)
        for ch in MATERIAL_CHANNELS:
            _store(mat, MATERIAL_PROPS, f"gl_{face}_{ch}", getattr(m, ch))
        _store(mat, MATERIAL_PROPS, f"gl_{face}_shininess", m.shininess)


def read_material_value(mat, name: str):
    return _read(mat, MATERIAL_PROPS, name)


def write_material_value(mat, name: str, value) -> None:
    _store(mat, MATERIAL_PROPS, name, value)


def node_tree(idblock):
    """The material's or world's node tree, in use. Before Blender 5.0 a new material or world
    has none (and a user's may have nodes switched off) until use_nodes is set; from 5.0 nodes
    are always on and use_nodes is deprecated."""
    if bpy.app.version < (5, 0, 0) and (idblock.node_tree is None or not idblock.use_nodes):
        idblock.use_nodes = True
    return idblock.node_tree


def ensure_material(mat) -> None:
    """Make `mat` a GL material, writing GL's initial material (glMaterial defaults) for every
    value it does not hold yet; values already there are kept."""
    mat[GL_TAG] = "material"
    for name in MATERIAL_PROPS:
        _store(mat, MATERIAL_PROPS, name, _read(mat, MATERIAL_PROPS, name))


def material_shininess(mat, face: str) -> float:
    value = _read(mat, MATERIAL_PROPS, f"gl_{face}_shininess")
    return st.check_range(f"materials[{mat.name!r}].gl_{face}_shininess", value, 0, 128)


# --- scene -------------------------------------------------------------------------------------

def write_scene(scene, gl_scene) -> None:
    """The light model and global GL state of a core Scene, on a Blender scene."""
    scene[GL_TAG] = "scene"
    lm = gl_scene.light_model
    values = {"gl_lighting": gl_scene.lighting, "gl_ambient": lm.ambient, "gl_local_viewer": lm.local_viewer,
              "gl_two_side": lm.two_side, "gl_color_control": lm.color_control,
              "gl_normal_mode": gl_scene.normal_mode, "gl_shade_model": gl_scene.shade_model,
              "gl_clear_color": gl_scene.clear_color, "gl_color_material": gl_scene.color_material.enabled,
              "gl_color_material_face": gl_scene.color_material.face,
              "gl_color_material_mode": gl_scene.color_material.mode}
    for name, value in values.items():
        _store(scene, SCENE_PROPS, name, value)


@dataclass(frozen=True)
class SceneSettings:
    lighting: bool
    local_viewer: bool
    two_side: bool
    separate_specular: bool
    normal_mode: str
    color_material: st.ColorMaterial = st.ColorMaterial()


def read_scene(scene) -> SceneSettings:
    r = {name: _read(scene, SCENE_PROPS, name) for name in SCENE_PROPS}
    st.check_choice("scene.gl_color_control", r["gl_color_control"], st.COLOR_CONTROLS)
    st.check_choice("scene.gl_normal_mode", r["gl_normal_mode"], st.NORMAL_MODES)
    st.check_choice("scene.gl_color_material_face", r["gl_color_material_face"], st.FACES)
    st.check_choice("scene.gl_color_material_mode", r["gl_color_material_mode"], st.COLOR_MATERIAL_MODES)
    cm = st.ColorMaterial(r["gl_color_material"], r["gl_color_material_face"], r["gl_color_material_mode"])
    return SceneSettings(r["gl_lighting"], r["gl_local_viewer"], r["gl_two_side"],
                         r["gl_color_control"] == "separate_specular", r["gl_normal_mode"], cm)


def read_scene_value(scene, name: str):
    return _read(scene, SCENE_PROPS, name)


def write_scene_value(scene, name: str, value) -> None:
    _store(scene, SCENE_PROPS, name, value)


def ensure_scene(scene) -> None:
    """Every scene value the rig's drivers read, at GL's initial state unless already set."""
    for name in SCENE_PROPS:
        if name not in scene:
            _store(scene, SCENE_PROPS, name, _read(scene, SCENE_PROPS, name))


def scene_method(scene) -> str:
    """How the scene is compiled: "smooth" or "flat" (GL's own per-vertex lighting, by the scene's
    glShadeModel) unless scene["gl_method"] asks for "pixel" (a labelled deviation)."""
    method = str(scene.get("gl_method", "vertex"))
    st.check_choice("scene.gl_method", method, LIGHTING_METHODS)
    if method == "pixel":
        return "pixel"
    return st.check_choice("scene.gl_shade_model", str(_read(scene, SCENE_PROPS, "gl_shade_model")), st.SHADE_MODELS)


def write_method(scene, method: str) -> None:
    """Compile `method` ("smooth", "flat" or "pixel") from now on: glShadeModel for the first two."""
    st.check_choice("method", method, ("smooth", "flat", "pixel"))
    scene["gl_method"] = "pixel" if method == "pixel" else "vertex"
    scene.update_tag()
    if method != "pixel":
        _store(scene, SCENE_PROPS, "gl_shade_model", method)


def write_camera(obj, eye_offset: float) -> None:
    obj[GL_TAG] = "camera"
    _store(obj, CAMERA_PROPS, "gl_eye_offset", eye_offset)


def register():
    pass


def unregister():
    pass
