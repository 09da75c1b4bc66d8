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

from dataclasses import dataclass, field

import bpy

from ..core import state as st

classes = ()  # nothing to register: the data model is ID properties (see above)

GL_TAG = "gl_managed"  # what the add-on made an ID or node for; not "gl_lighting", the scene's GL_LIGHTING flag
OWN_NAME = "gl_own_name"  # the name the add-on gave a node group it made


def tag_own(idblock, tag: str) -> None:
    """Tag a node group the add-on made, with its name: a copy the user makes (Duplicate copies
    custom properties, and the copy gets a new name) is then the user's, never reused or deleted."""
    idblock[GL_TAG] = tag
    idblock[OWN_NAME] = idblock.name


def is_own(idblock, tag: str | None = None) -> bool:
    """Made by the add-on (and not a user's copy of it); groups from before the name was kept count."""
    return (tag is None or idblock.get(GL_TAG) == tag) and idblock.get(OWN_NAME, idblock.name) == idblock.name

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

# Per-object draw state (a scene file's per-draw state override, docs/scene-format.md): on a mesh
# object, each property present replaces the scene's value for that object's draw; an absent one
# is "as the scene". Light enables are per GL light number (gl_light<i>_enabled).
OBJECT_PROPS = {
    "gl_lighting": (True, "glEnable(GL_LIGHTING) for this object's draw", None, None),
    "gl_shade_model": ("smooth", "glShadeModel for this object's draw: 'smooth' or 'flat'", None, None),
    "gl_normal_mode": ("none", "this draw's 'none', 'rescale' (GL_RESCALE_NORMAL) or 'normalize' (GL_NORMALIZE)",
                       None, None),
    "gl_color_material": (False, "glEnable(GL_COLOR_MATERIAL) for this object's draw", None, None),
    "gl_color_material_face": ("front_and_back", "this draw's glColorMaterial face", None, None),
    "gl_color_material_mode": ("ambient_and_diffuse", "this draw's glColorMaterial mode", None, None),
    "gl_two_side": (False, "GL_LIGHT_MODEL_TWO_SIDE for this object's draw", None, None),
    "gl_local_viewer": (False, "GL_LIGHT_MODEL_LOCAL_VIEWER for this object's draw", None, None),
    "gl_color_control": ("single", "this draw's GL_LIGHT_MODEL_COLOR_CONTROL", None, None),
    "gl_ambient": ((0.2, 0.2, 0.2, 1.0), "GL_LIGHT_MODEL_AMBIENT for this object's draw", None, None),
    "gl_front_face": ("ccw", "glFrontFace for this object's draw: 'ccw' or 'cw'", None, None),
    "gl_cull_face": ("none", "GL_CULL_FACE / glCullFace for this object's draw: 'none', 'front', 'back' or "
                     "'front_and_back'", None, None),
}
for _i in range(st.MAX_GL_LIGHTS):
    OBJECT_PROPS[f"gl_light{_i}_enabled"] = (True, f"glEnable(GL_LIGHT{_i}) for this object's draw", None, None)
CULL_CHOICES = ("none", "front", "back", "front_and_back")

# scene["gl_method"] has no UI data of its own (the Lit menu shows it); checked like the rest
SCENE_AND_METHOD = dict(SCENE_PROPS, gl_method=("vertex", "How the scene is lit: 'vertex' or 'pixel'", None, None))

CAMERA_PROPS = {
    "gl_eye_offset": (0.0, "How far the GL eye lies in front of this camera (orthographic near <= 0)", None, None),
    # written only for projections that are no glFrustum/glOrtho (space_mapping.projection_camera);
    # when present they replace gl_eye_offset's (0, 0, -offset) and (0, 0, 1)
    "gl_eye_position": ((0.0, 0.0, 0.0), "The GL eye (eye space's origin, the local viewer) in this camera's "
                        "own frame", None, None),
    "gl_eye_axis": ((0.0, 0.0, 1.0), "GL eye space's +Z (the infinite viewer) in this camera's own frame",
                    None, None),
    # written only when the projection's near/far planes are oblique to the view and cut an object:
    # the trees make a point with |z_clip| > w_clip transparent (GL clipped it away)
    "gl_clip_z": ((0.0, 0.0, 0.0, 0.0), "The projection's z row, acting on points in this camera's own frame",
                  None, None),
    "gl_clip_w": ((0.0, 0.0, -1.0, 0.0), "The projection's w row, acting on points in this camera's own frame",
                  None, None),
    # written only for a skewed projection: the objects' geometry is sheared by x += gl_shear·y in
    # this camera's frame after GL's lighting (nodegen/shear.py), which sees it unsheared
    "gl_shear": (0.0, "The projection's skew: x += shear·y in this camera's own frame", None, None),
}

# scene["gl_method"]: "vertex" = GL's own (per vertex, smooth or flat by gl_shade_model), the default;
# "pixel" = lit per pixel, a labelled deviation
LIGHTING_METHODS = ("vertex", "pixel")

# mesh attributes written by the importer and read by the trees
ATTR_NORMAL = "gl_normal"            # POINT FLOAT_VECTOR: the GL normals as given (object space)
ATTR_NORMAL_UNIT = "gl_normal_unit"  # POINT FLOAT_VECTOR: n / |n M^-1| (GL_NORMALIZE's per-vertex step)
ATTR_POSITION = "gl_position"        # POINT FLOAT_VECTOR: a skewed projection's vertex before the shear (nodegen/shear.py)
ATTR_COLOR = "gl_color"              # POINT (or CORNER) FLOAT_COLOR: the current colour (glColor) per vertex,
#                                      read by unlit trees and by GL_COLOR_MATERIAL's tracked channels
ATTR_COLOR_GIVEN = "gl_color_given"  # gl_color as given, beside its per-vertex clamp (nodegen/colour_clamp.py):
#                                      only in an evaluated mesh, read by the exporter
# per-vertex glMaterial (a scene file's inline `materials`, core/meshes.py): POINT (or CORNER)
# attributes, one per face and channel the mesh changes per vertex, read by the object's GL tree in
# place of the material's constant (FLOAT_COLOR, or FLOAT for the shininess)
VERTEX_MATERIAL_CHANNELS = ("ambient", "diffuse", "specular", "emission", "shininess")


def vertex_material_attribute(face: str, channel: str) -> str:
    return f"gl_vertex_{face}_{channel}"


def vertex_materials(obj) -> dict:
    """{material property (gl_front_diffuse ...): attribute name} of the per-vertex glMaterial
    values the object's mesh carries; an attribute of the wrong kind is refused by name."""
    out = {}
    me = getattr(obj, "data", None)
    attrs = getattr(me, "attributes", None)
    if attrs is None:
        return out
    for face in FACES:
        for ch in VERTEX_MATERIAL_CHANNELS:
            name = vertex_material_attribute(face, ch)
            a = attrs.get(name)
            if a is None:
                continue
            want = "FLOAT" if ch == "shininess" else "FLOAT_COLOR"
            path = f"meshes[{me.name!r}].attributes[{name!r}]"
            if a.data_type != want:
                raise st.GLStateError(f"{path}.data_type", a.data_type, f"must be {want} (glMaterial per vertex)")
            if a.domain not in ("POINT", "CORNER"):
                raise st.GLStateError(f"{path}.domain", a.domain, "must be POINT or CORNER")
            out[f"gl_{face}_{ch}"] = name
    return out


# on the mesh: where its GL normals came from. "scene" = a scene file's normals, one Blender
# vertex per GL vertex (the importer); "blender" = Blender's own corner normals, written by
# Apply (editing/apply_remove.py) as CORNER attributes, refreshed by every Apply and removed by Remove
MESH_NORMALS_PROP = "gl_normals"


# what the trees and the exporter can read, per attribute: data types and domains
_ATTRIBUTE_RULES = {ATTR_NORMAL: (("FLOAT_VECTOR",), ("POINT", "CORNER")),
                    ATTR_NORMAL_UNIT: (("FLOAT_VECTOR",), ("POINT", "CORNER")),
                    ATTR_COLOR: (("FLOAT_COLOR", "BYTE_COLOR"), ("POINT", "CORNER"))}


def check_mesh_attributes(obj) -> None:
    """The GL attributes of a mesh object's mesh are of a kind the trees and the exporter read
    (a user's own attribute of the same name, say a FLOAT gl_color, is refused by name)."""
    me = obj.data
    for name, (types, domains) in _ATTRIBUTE_RULES.items():
        a = me.attributes.get(name)
        if a is None:
            continue
        path = f"meshes[{me.name!r}].attributes[{name!r}]"
        if a.data_type not in types:
            raise st.GLStateError(f"{path}.data_type", a.data_type, "must be " + " or ".join(types)
                                  + " (rename your attribute: the GL trees read this name)")
        if a.domain not in domains:
            raise st.GLStateError(f"{path}.domain", a.domain, "must be " + " or ".join(domains))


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


# GL's rule for each ranged number (the rest need only be finite), and each enumerated value's choices
_RANGES = {"gl_spot_exponent": (0.0, 128.0), "gl_front_shininess": (0.0, 128.0), "gl_back_shininess": (0.0, 128.0)}
_CHOICES = {"gl_color_control": st.COLOR_CONTROLS, "gl_normal_mode": st.NORMAL_MODES,
            "gl_shade_model": st.SHADE_MODELS, "gl_color_material_face": st.FACES,
            "gl_color_material_mode": st.COLOR_MATERIAL_MODES, "gl_method": ("vertex", "pixel"),
            "gl_front_face": ("ccw", "cw"), "gl_cull_face": CULL_CHOICES}


def id_path(idblock) -> str:
    """Where a value lives, as the messages name it: objects['Light'], materials['Material'], scene."""
    if isinstance(idblock, bpy.types.Scene):
        return "scene"
    kind = "materials" if isinstance(idblock, bpy.types.Material) else "objects"
    return f"{kind}[{idblock.name!r}]"


def _plain(value):
    """An ID property as plain Python (arrays and groups come back as IDPropertyArray / Group)."""
    if hasattr(value, "to_list"):
        return value.to_list()
    if hasattr(value, "to_dict"):
        return value.to_dict()
    return value


def check_value(path: str, name: str, default, value):
    """One stored value through the scene file's rules (core/state.py): the right type, finite,
    within GL's range; the cleaned value, or GLStateError naming the path, the value and the rule.
    Stored state is edited outside the panels (the Custom Properties panel, scripts, older files),
    so it is read as untrusted as a scene file is."""
    value = _plain(value)
    if isinstance(default, tuple):
        return st.check_vector(path, value, len(default))
    if isinstance(default, bool):
        if isinstance(value, int) and not isinstance(value, bool) and value in (0, 1):
            return bool(value)  # the Custom Properties panel's own way of holding a toggle
        return st.check_bool(path, value)
    if isinstance(default, int):
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise st.GLStateError(path, value, "must be a whole number >= 0")
        return value
    if isinstance(default, float):
        if name == "gl_spot_cutoff":
            return st.check_cutoff(path, value)
        if name.endswith("_attenuation"):
            return st.check_attenuation(path, value)
        if name in _RANGES:
            return st.check_range(path, value, *_RANGES[name])
        return st.check_number(path, value)
    if not isinstance(value, str):
        raise st.GLStateError(path, value, "must be a string: one of " + ", ".join(repr(c) for c in _CHOICES[name]))
    return st.check_choice(path, value, _CHOICES[name])


def _read(idblock, props: dict, name: str, default=None):
    """The stored value (validated) or, when absent, the default."""
    declared = props[name][0]
    if name not in idblock:
        value = declared if default is None else default
        return tuple(float(v) for v in value) if isinstance(value, tuple) else value
    return check_value(f"{id_path(idblock)}.{name}", name, declared, idblock[name])


def _shown(read, fallback):
    """What a panel shows: the stored value if GL accepts it, else `fallback` (GL's initial
    value); the error itself is shown by the panels (stored_errors)."""
    try:
        return read()
    except st.GLStateError:
        return fallback


def stored_errors(idblock) -> list[st.GLStateError]:
    """Every stored GL value of `idblock` that GL's rules refuse (a GL light, material or scene)."""
    props = props_of(idblock)
    out = []
    for name in props:
        if name in idblock:
            try:
                check_value(f"{id_path(idblock)}.{name}", name, props[name][0], idblock[name])
            except st.GLStateError as e:
                out.append(e)
    return out


def props_of(idblock) -> dict:
    """The declared GL values of an ID: a GL light's, a material's, a scene's (with the method)
    or a camera's."""
    if isinstance(idblock, bpy.types.Scene):
        return SCENE_AND_METHOD
    if isinstance(idblock, bpy.types.Material):
        return MATERIAL_PROPS
    if idblock.get(GL_TAG) == "light":
        return LIGHT_PROPS
    if idblock.get(GL_TAG) == "camera":
        return CAMERA_PROPS
    if getattr(idblock, "type", None) == "MESH":
        return OBJECT_PROPS
    return {}


def write_value(idblock, name: str, value) -> None:
    """Any declared GL value of a light, material, scene or camera, with its UI data."""
    props = props_of(idblock)
    if props is LIGHT_PROPS:
        write_light_value(idblock, name, value)
    elif name == "gl_method":
        idblock[name] = value
    else:
        _store(idblock, props, name, value)


# --- lights ---------------------------------------------------------------------------------

def is_gl_light(obj) -> bool:
    """A GL light object: a scene's GL_LIGHTi, or a placement of one (is_light_placement)."""
    return obj.get(GL_TAG) == "light"


# A light re-specified between draws (glLight(GL_POSITION) under another modelview, or any other
# parameter changed) is a second GL light object carrying the same gl_index, tagged a placement:
# it is no GL_LIGHTi of the scene (scene_lights leaves it out), and only the objects whose
# gl_light<i>_placement points at it see it in place of the scene's GL_LIGHTi.
PLACEMENT_PROP = "gl_placement"


def is_light_placement(obj) -> bool:
    return is_gl_light(obj) and bool(obj.get(PLACEMENT_PROP, False))


def placement_prop(index: int) -> str:
    return f"gl_light{index}_placement"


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
    index = _shown(lambda: _read(obj, LIGHT_PROPS, "gl_index"), 0) if name != "gl_index" else int(value)
    _store(obj, LIGHT_PROPS, name, value, default=light_defaults(max(index, 0)).get(name))


def write_light(obj, light: st.Light, directional: bool, spot_direction_local, placement: bool = False) -> None:
    """Store a GL light's parameters on a Blender object (its transform is set by the caller);
    placement: the object is a placement of GL_LIGHT<index> (PLACEMENT_PROP), not the light."""
    obj[GL_TAG] = "light"
    if placement:
        obj[PLACEMENT_PROP] = True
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
    """One light value as stored (validated: GLStateError), or GL's initial value for the
    light's index when absent."""
    if name in obj:
        return _read(obj, LIGHT_PROPS, name)
    return _read(obj, LIGHT_PROPS, name, default=light_defaults(_read(obj, LIGHT_PROPS, "gl_index"))[name])


def shown_light_value(obj, name: str):
    """The light value a panel shows: as stored if valid, else GL's initial value (never raises)."""
    index = _shown(lambda: _read(obj, LIGHT_PROPS, "gl_index"), 0)
    default = light_defaults(index)[name]
    return _shown(lambda: read_light_value(obj, name),
                  tuple(float(v) for v in default) if isinstance(default, tuple) else default)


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
    """A GL light's structure; every stored value is validated (GLStateError)."""
    r = {name: read_light_value(obj, name) for name in LIGHT_PROPS}
    index = r["gl_index"]
    attenuated = (r["gl_constant_attenuation"], r["gl_linear_attenuation"], r["gl_quadratic_attenuation"]) != (1.0, 0.0, 0.0)
    return LightData(obj, index, r["gl_enabled"], r["gl_directional"], r["gl_spot_cutoff"] != 180.0, attenuated)


def scene_lights(scene) -> list[LightData]:
    """The scene's GL light objects, by GL index; an index used twice is an error."""
    lights = sorted((read_light(o) for o in scene.objects if is_gl_light(o) and not is_light_placement(o)),
                    key=lambda l: l.index)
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
    """One material value as stored (validated: GLStateError), or glMaterial's initial value."""
    return _read(mat, MATERIAL_PROPS, name)


def shown_material_value(mat, name: str):
    """The material value a panel shows: as stored if valid, else glMaterial's initial value."""
    default = MATERIAL_PROPS[name][0]
    return _shown(lambda: read_material_value(mat, name),
                  tuple(float(v) for v in default) if isinstance(default, tuple) else default)


def read_material(mat) -> st.MaterialPair:
    """The material's front and back glMaterial state; every stored value validated."""
    faces = []
    for face in FACES:
        values = {ch: read_material_value(mat, f"gl_{face}_{ch}") for ch in MATERIAL_CHANNELS}
        values["shininess"] = read_material_value(mat, f"gl_{face}_shininess")
        faces.append(st.Material(**values))
    return st.MaterialPair(*faces)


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
    return read_material_value(mat, f"gl_{face}_shininess")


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
    """The scene's light model and flags; every stored value validated (GLStateError)."""
    r = {name: _read(scene, SCENE_PROPS, name) for name in SCENE_PROPS}
    cm = st.ColorMaterial(r["gl_color_material"], r["gl_color_material_face"], r["gl_color_material_mode"])
    return SceneSettings(r["gl_lighting"], r["gl_local_viewer"], r["gl_two_side"],
                         r["gl_color_control"] == "separate_specular", r["gl_normal_mode"], cm)


def read_scene_value(scene, name: str):
    """One scene value as stored (validated: GLStateError), or GL's initial value."""
    return _read(scene, SCENE_PROPS, name)


def shown_scene_value(scene, name: str):
    """The scene value a panel shows: as stored if valid, else GL's initial value."""
    return _shown(lambda: read_scene_value(scene, name), SCENE_PROPS[name][0])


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
    method = _plain(scene.get("gl_method", "vertex"))
    st.check_choice("scene.gl_method", method, LIGHTING_METHODS)
    if method == "pixel":
        return "pixel"
    return _read(scene, SCENE_PROPS, "gl_shade_model")


def shown_scene_method(scene) -> str:
    """The method a panel shows: scene_method(), or GL's own (smooth) when the stored one is invalid."""
    return _shown(lambda: scene_method(scene), "smooth")


def write_method(scene, method: str) -> None:
    """Compile `method` ("smooth", "flat" or "pixel") from now on: glShadeModel for the first two."""
    st.check_choice("method", method, ("smooth", "flat", "pixel"))
    scene["gl_method"] = "pixel" if method == "pixel" else "vertex"
    scene.update_tag()
    if method != "pixel":
        _store(scene, SCENE_PROPS, "gl_shade_model", method)


# --- per-object draw state ----------------------------------------------------------------------

def read_object_state(obj) -> dict:
    """The object's draw-state overrides: {property: validated value} for those present (absent =
    as the scene). Validated as a scene file's override is (GLStateError naming the object, the
    property, the value and the rule)."""
    return {name: check_value(f"{id_path(obj)}.{name}", name, OBJECT_PROPS[name][0], obj[name])
            for name in OBJECT_PROPS if name in obj}


def write_object_value(obj, name: str, value) -> None:
    """One draw-state override on a mesh object (None: back to "as the scene")."""
    if name not in OBJECT_PROPS:
        raise st.GLStateError(f"{id_path(obj)}.{name}", value, "not a per-object draw-state property")
    if value is None:
        if name in obj:
            del obj[name]
            obj.update_tag()
        return
    check_value(f"{id_path(obj)}.{name}", name, OBJECT_PROPS[name][0], value)
    _store(obj, OBJECT_PROPS, name, value)


def object_placements(obj) -> dict:
    """{GL light index: LightData of the placement this object's draw sees GL_LIGHT<i> at}, from
    its gl_light<i>_placement properties; each must point at a placement of that very index
    (GLStateError naming the property)."""
    out = {}
    for i in range(st.MAX_GL_LIGHTS):
        name = placement_prop(i)
        if name not in obj:
            continue
        target = obj[name]
        path = f"{id_path(obj)}.{name}"
        if not isinstance(target, bpy.types.Object) or not is_light_placement(target):
            shown = getattr(target, "name", target)
            raise st.GLStateError(path, shown, f"must be a placement of GL_LIGHT{i} (a GL light object with "
                                  f"{PLACEMENT_PROP} set and gl_index {i}); delete the property to see the "
                                  "scene's light")
        light = read_light(target)
        if light.index != i:
            raise st.GLStateError(path, target.name, f"is a placement of GL_LIGHT{light.index}, not of GL_LIGHT{i}")
        out[i] = light
    return out


def set_object_placement(obj, index: int, target) -> None:
    """Point the object's GL_LIGHT<index> at a placement (None: back to the scene's light)."""
    name = placement_prop(index)
    if target is None:
        if name in obj:
            del obj[name]
    else:
        if not is_light_placement(target) or read_light(target).index != index:
            raise st.GLStateError(f"{id_path(obj)}.{name}", getattr(target, "name", target),
                                  f"must be a placement of GL_LIGHT{index}")
        obj[name] = target
    obj.update_tag()


@dataclass(frozen=True)
class ObjectDraw:
    """What one object's draw compiles with: the scene's settings refined by its overrides."""

    settings: SceneSettings
    shade_model: str
    enabled: dict  # GL light index -> enabled for this draw (only overrides)
    ambient: bool  # the light model ambient is the object's own (gl_ambient)
    front_face: str
    cull_face: str
    placements: dict = field(default_factory=dict)  # GL light index -> LightData of the draw's placement


def object_draw(obj, settings: SceneSettings, scene_shade: str) -> ObjectDraw:
    o = read_object_state(obj)
    cm = settings.color_material
    cm = st.ColorMaterial(o.get("gl_color_material", cm.enabled), o.get("gl_color_material_face", cm.face),
                          o.get("gl_color_material_mode", cm.mode))
    sep = settings.separate_specular if "gl_color_control" not in o else o["gl_color_control"] == "separate_specular"
    s = SceneSettings(o.get("gl_lighting", settings.lighting), o.get("gl_local_viewer", settings.local_viewer),
                      o.get("gl_two_side", settings.two_side), sep, o.get("gl_normal_mode", settings.normal_mode), cm)
    enabled = {i: o[f"gl_light{i}_enabled"] for i in range(st.MAX_GL_LIGHTS) if f"gl_light{i}_enabled" in o}
    return ObjectDraw(s, o.get("gl_shade_model", scene_shade), enabled, "gl_ambient" in o,
                      o.get("gl_front_face", "ccw"), o.get("gl_cull_face", "none"), object_placements(obj))


def read_eye_offset(obj) -> float:
    """The camera's gl_eye_offset (validated: a finite number), 0 when absent."""
    return _read(obj, CAMERA_PROPS, "gl_eye_offset")


def read_eye_frame(obj):
    """(gl_eye_position, gl_eye_axis) of a camera of a general projection (validated; the axis
    not zero), or None for a camera whose GL eye is gl_eye_offset in front of it."""
    if "gl_eye_position" not in obj and "gl_eye_axis" not in obj:
        return None
    pos, axis = _read(obj, CAMERA_PROPS, "gl_eye_position"), _read(obj, CAMERA_PROPS, "gl_eye_axis")
    if not any(axis):
        raise st.GLStateError(f"{id_path(obj)}.gl_eye_axis", list(axis), "must not be zero (GL eye space's +Z)")
    return pos, axis


def read_clip_rows(obj):
    """(gl_clip_z, gl_clip_w) of a camera whose oblique near/far planes cut an object (validated:
    finite, the w row not zero), or None (Blender's clip_start/clip_end are GL's planes)."""
    if obj is None or ("gl_clip_z" not in obj and "gl_clip_w" not in obj):
        return None
    z, w = _read(obj, CAMERA_PROPS, "gl_clip_z"), _read(obj, CAMERA_PROPS, "gl_clip_w")
    if not any(w):
        raise st.GLStateError(f"{id_path(obj)}.gl_clip_w", list(w), "must not be zero (the projection's w row)")
    return z, w


def read_shear(obj) -> float:
    """The camera's gl_shear (validated: a finite number), 0 when absent or no camera."""
    return 0.0 if obj is None else _read(obj, CAMERA_PROPS, "gl_shear")


def write_camera(obj, eye_offset: float, eye_position=None, eye_axis=None, clip_rows=None, shear=0.0) -> None:
    """The camera's GL eye: `eye_offset` in front of it, or (a general projection) at
    `eye_position` with +Z along `eye_axis`, both in the camera's own frame; `clip_rows`: the
    projection's z and w rows in that frame, when its oblique near/far planes cut an object."""
    obj[GL_TAG] = "camera"
    _store(obj, CAMERA_PROPS, "gl_eye_offset", eye_offset)
    if eye_position is not None:
        _store(obj, CAMERA_PROPS, "gl_eye_position", tuple(eye_position))
        _store(obj, CAMERA_PROPS, "gl_eye_axis", tuple(eye_axis))
    for name, row in zip(("gl_clip_z", "gl_clip_w"), clip_rows or ()):
        _store(obj, CAMERA_PROPS, name, tuple(row))
    if shear:
        _store(obj, CAMERA_PROPS, "gl_shear", shear)


def register():
    pass


def unregister():
    pass
