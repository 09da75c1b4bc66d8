"""The GL state of one draw: what an object was drawn with, when state changed between draws.

GL is a state machine: glShadeModel, glEnable(GL_NORMALIZE), glLightModel, glColorMaterial,
glEnable(GL_LIGHTi), glFrontFace and glCullFace hold from the call until the next one, and each
draw uses what is current at the time. A scene file's top-level values are the state every
object inherits; a *state override* (named in `states`, or inline on an object) changes some of
it for one draw (docs/scene-format.md, "Per-draw state").

A light can be re-specified between draws: glLight(GL_POSITION / GL_SPOT_DIRECTION) stores the
vector in eye coordinates under the modelview current at the call (GL 2.1 §2.14.1, p. 66), so
two draws may see one GL_LIGHTi in two places. An override's light entry may therefore change
any glLight parameter and where it was specified (`specified_in`, `transform`).
"""
from __future__ import annotations

from dataclasses import dataclass, field, fields, replace

from . import state as st
from .state import GLStateError
from .transforms import steps_matrix

PLACEMENTS = ("eye", "world")
FRONT_FACES = ("ccw", "cw")  # glFrontFace
CULL_FACES = ("front", "back", "front_and_back")  # glCullFace; None = GL_CULL_FACE disabled


@dataclass
class SceneLight:
    """A light plus where glLight(GL_POSITION / GL_SPOT_DIRECTION) was called: `eye` is an
    identity modelview (the light moves with the viewpoint), `world` is right after the viewing
    transform (stationary), and `transform` adds modelling steps after that base (moved)."""

    light: st.Light
    specified_in: str = "world"
    transform: list = field(default_factory=list)


@dataclass(frozen=True)
class DrawState:
    """Everything of GL's state that lights and rasterises one draw."""

    lighting: bool = True
    light_model: st.LightModel = field(default_factory=st.LightModel)
    shade_model: str = "smooth"
    normal_mode: str = "none"
    color_material: st.ColorMaterial = field(default_factory=st.ColorMaterial)
    front_face: str = "ccw"
    cull_face: str | None = None
    lights: tuple = ()  # SceneLight, one per GL light index the draw knows of


# the keys an override may hold; each one replaces (or, for light_model and lights, refines)
# the inherited value
OVERRIDE_KEYS = ("lighting", "light_model", "shade_model", "normal_mode", "color_material", "front_face",
                 "cull_face", "lights")
_LIGHT_PLACEMENT_KEYS = ("specified_in", "transform")


def check_front_face(path: str, value) -> str:
    return st.check_choice(path, value, FRONT_FACES)


def check_cull_face(path: str, value) -> str | None:
    return None if value is None else st.check_choice(path, value, CULL_FACES)


def light_entry_from_dict(path: str, data, index: int, beyond_gl: bool) -> SceneLight:
    """A top-level `lights[i]` entry: every glLight parameter plus where it was specified."""
    data = st._require_dict(path, data)
    gl = {k: v for k, v in data.items() if k not in _LIGHT_PLACEMENT_KEYS}
    light = st.light_from_dict(path, gl, index, beyond_gl)
    return SceneLight(light, *_placement(path, data, "world", []))


def _placement(path: str, data: dict, where: str, transform: list) -> tuple[str, list]:
    where = st.check_choice(f"{path}.specified_in", data.get("specified_in", where), PLACEMENTS)
    transform = data.get("transform", transform)
    steps_matrix(f"{path}.transform", transform)
    return where, transform


def _light_index(path: str, key: str, beyond_gl: bool) -> int:
    if not (isinstance(key, str) and key.isdigit() and (key == "0" or not key.startswith("0"))):
        raise GLStateError(path, key, "light keys are GL light numbers: \"0\" to \"7\"")
    if len(key) > 3 or int(key) > st.MAX_BEYOND_GL_INDEX:
        raise GLStateError(path, key, f"must be at most {st.MAX_BEYOND_GL_INDEX}, even beyond GL")
    index = int(key)
    if index >= st.MAX_GL_LIGHTS and not beyond_gl:
        raise GLStateError(path, key, f"GL has lights 0..{st.MAX_GL_LIGHTS - 1}; set \"beyond_gl\": true to go past GL_MAX_LIGHTS")
    return index


def check_override(path: str, data, beyond_gl: bool) -> dict:
    """A validated copy of an override dict (the file's own shape, so it saves as loaded).
    Light entries are checked on their own here, and again against the light they refine when
    the state is resolved."""
    data = st._require_dict(path, data)
    st._unknown_keys(path, data, OVERRIDE_KEYS)
    out = {}
    for key, value in data.items():
        p = f"{path}.{key}"
        if key == "lighting":
            out[key] = st.check_bool(p, value)
        elif key == "light_model":
            st.light_model_from_dict(p, value)
            out[key] = dict(value)
        elif key == "shade_model":
            out[key] = st.check_choice(p, value, st.SHADE_MODELS)
        elif key == "normal_mode":
            out[key] = st.check_choice(p, value, st.NORMAL_MODES)
        elif key == "color_material":
            st.color_material_from_dict(p, value)
            out[key] = None if value is None else dict(value)
        elif key == "front_face":
            out[key] = check_front_face(p, value)
        elif key == "cull_face":
            out[key] = check_cull_face(p, value)
        else:
            value = st._require_dict(p, value)
            lights = {}
            for k, entry in value.items():
                index = _light_index(f"{p}.{k}", k, beyond_gl)
                _refine_light(f"{p}.{k}", SceneLight(st.Light.default(index)), entry, beyond_gl)
                lights[k] = dict(entry)
            out[key] = lights
    return out


def _refine_light(path: str, base: SceneLight, data, beyond_gl: bool) -> SceneLight:
    data = st._require_dict(path, data)
    if "index" in data:
        raise GLStateError(f"{path}.index", data["index"], "the entry's key is its GL light number")
    gl = {k: v for k, v in data.items() if k not in _LIGHT_PLACEMENT_KEYS}
    allowed = {f.name for f in fields(st.Light)} - {"index"}
    st._unknown_keys(path, gl, allowed)
    values = st.light_from_dict(path, dict(gl, index=base.light.index), base.light.index, beyond_gl)
    light = replace(base.light, **{k: getattr(values, k) for k in gl})
    return SceneLight(light, *_placement(path, data, base.specified_in, base.transform))


def resolve(path: str, base: DrawState, override: dict | None, beyond_gl: bool) -> DrawState:
    """The state of a draw: `base` (the scene's top level) changed by `override`."""
    if not override:
        return base
    values = {}
    for key, value in override.items():
        p = f"{path}.{key}"
        if key == "light_model":
            merged = dict(st.light_model_to_dict(base.light_model), **value)
            values[key] = st.light_model_from_dict(p, merged)
        elif key == "color_material":
            values[key] = st.color_material_from_dict(p, value)
        elif key == "lights":
            lights = {sl.light.index: sl for sl in base.lights}
            for k, entry in value.items():
                index = int(k)
                known = lights.get(index) or SceneLight(replace(st.Light.default(index), enabled=False))
                lights[index] = _refine_light(f"{p}.{k}", known, entry, beyond_gl)
            values[key] = tuple(lights[i] for i in sorted(lights))
        else:
            values[key] = value
    return replace(base, **values)
