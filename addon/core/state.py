"""The GL fixed-function lighting state (GL 2.1 Table 2.10), with GL's own range rules.

Plain dataclasses, no bpy. Every number is checked where it enters (`validate_*`), and an error
names the field path, the value and the rule, the way GL would refuse it with GL_INVALID_VALUE.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace

MAX_GL_LIGHTS = 8
MAX_BEYOND_GL_INDEX = 255  # past GL_MAX_LIGHTS (beyond_gl): the panels' bound on a light's number

Color = tuple[float, float, float, float]
Vec3 = tuple[float, float, float]
Vec4 = tuple[float, float, float, float]

SHADE_MODELS = ("smooth", "flat")
NORMAL_MODES = ("none", "rescale", "normalize")
COLOR_CONTROLS = ("single", "separate_specular")
FACES = ("front", "back", "front_and_back")
COLOR_MATERIAL_MODES = ("emission", "ambient", "diffuse", "specular", "ambient_and_diffuse")


class GLStateError(ValueError):
    """Invalid GL state. The message reads `path = value: rule`."""

    def __init__(self, path: str, value, rule: str, *, exact: bool = False):
        """exact: floats as written (64.0), for rules about whole numbers; else a whole float
        reads as the number it is (95, as a panel shows 95.000)."""
        self.path, self.value, self.rule = path, value, rule
        super().__init__(f"{path} = {_show(value, exact)}: {rule}")


MAX_SHOWN = 120  # characters of a value quoted in a message: a 10⁶-element list is not echoed back


def _show(value, exact: bool = False) -> str:
    """The value cut to MAX_SHOWN characters, with the size of what was left out."""
    text = _text(value, MAX_SHOWN + 1, 0, exact)
    if len(text) > MAX_SHOWN:
        text = text[:MAX_SHOWN - 3] + "..." + _size_note(value)
    return text


def _size_note(value) -> str:
    if isinstance(value, (list, tuple, dict)):
        return f" ({len(value)} items)"
    if isinstance(value, str):
        return f" ({len(value)} characters)"
    return ""


def _text(value, budget: int, depth: int, exact: bool = False) -> str:
    """Builds at most about `budget` characters, so a huge or deeply nested value costs nothing."""
    if depth > 8:
        return "..."
    if isinstance(value, (list, tuple)):
        parts, used = [], 1
        for v in value:
            if used > budget:
                parts.append("...")
                break
            part = _text(v, budget - used, depth + 1, exact)
            parts.append(part)
            used += len(part) + 2
        return "[" + ", ".join(parts) + "]"
    if isinstance(value, dict):
        parts, used = [], 1
        for k, v in value.items():
            if used > budget:
                parts.append("...")
                break
            part = f"{_text(k, budget - used, depth + 1, exact)}: {_text(v, budget - used, depth + 1, exact)}"
            parts.append(part)
            used += len(part) + 2
        return "{" + ", ".join(parts) + "}"
    if isinstance(value, str):
        return repr(value[:budget])
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) >= 10 ** 30:
        digits = len(str(abs(value))) if value.bit_length() < 20000 else int(value.bit_length() * 0.30103) + 1
        return f"{'-' if value < 0 else ''}a whole number of {digits} digits"
    if isinstance(value, float) and value.is_integer() and abs(value) < 1e15 and not exact:
        return str(int(value))
    return str(value)


def _bound(x: float) -> str:
    """A rule's bound: 90 rather than 90.0."""
    return str(int(x)) if float(x).is_integer() else str(x)


# --- small checkers: each returns the cleaned value or raises GLStateError ------------------

FLOAT_MAX = 3.4028234663852886e38  # the largest 32-bit float: GL (and Blender) store its values so


def check_number(path: str, value) -> float:
    """A finite number a 32-bit float holds: GL and Blender keep values as floats, where a
    larger one is infinity; within that range the reference's float64 arithmetic stays finite."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise GLStateError(path, value, "must be a number")
    if isinstance(value, float) and not math.isfinite(value):
        raise GLStateError(path, value, "must be finite")
    if abs(value) > FLOAT_MAX:
        raise GLStateError(path, value, "must be within ±3.4e38 (a 32-bit float, as GL and Blender store it)")
    return float(value)


def check_vector(path: str, value, n: int) -> tuple[float, ...]:
    if not isinstance(value, (list, tuple)) or len(value) != n:
        raise GLStateError(path, value, f"must be a list of {n} numbers")
    return tuple(check_number(f"{path}[{i}]", v) for i, v in enumerate(value))


def check_range(path: str, value, lo: float, hi: float) -> float:
    number = check_number(path, value)
    if not lo <= number <= hi:
        raise GLStateError(path, value, f"must be in [{_bound(lo)}, {_bound(hi)}] (GL_INVALID_VALUE)")
    return number


def check_bool(path: str, value) -> bool:
    if not isinstance(value, bool):
        raise GLStateError(path, value, "must be true or false")
    return value


def check_choice(path: str, value, choices) -> str:
    if value not in choices:
        raise GLStateError(path, value, "must be one of " + ", ".join(repr(c) for c in choices) + " (GL_INVALID_ENUM)")
    return value


def check_cutoff(path: str, value) -> float:
    number = check_number(path, value)
    if not (0.0 <= number <= 90.0 or number == 180.0):
        raise GLStateError(path, value, "must be in [0, 90] or exactly 180 (GL_INVALID_VALUE)")
    return number


def check_attenuation(path: str, value) -> float:
    number = check_number(path, value)
    if number < 0.0:
        raise GLStateError(path, value, "must be >= 0 (GL_INVALID_VALUE)")
    return number


# --- the state ---------------------------------------------------------------------------------

@dataclass(frozen=True)
class Light:
    """One GL_LIGHTi as given to glLight*: position and spot direction in the coordinates of the
    modelview that was current when they were set (the scene says which modelview that was)."""

    index: int = 0
    enabled: bool = True
    ambient: Color = (0.0, 0.0, 0.0, 1.0)
    diffuse: Color = (1.0, 1.0, 1.0, 1.0)
    specular: Color = (1.0, 1.0, 1.0, 1.0)
    position: Vec4 = (0.0, 0.0, 1.0, 0.0)
    spot_direction: Vec3 = (0.0, 0.0, -1.0)
    spot_exponent: float = 0.0
    spot_cutoff: float = 180.0
    constant_attenuation: float = 1.0
    linear_attenuation: float = 0.0
    quadratic_attenuation: float = 0.0

    @classmethod
    def default(cls, index: int) -> "Light":
        """GL's initial state of GL_LIGHT<index>: only LIGHT0 has white diffuse and specular."""
        if index == 0:
            return cls(index=0)
        black = (0.0, 0.0, 0.0, 1.0)
        return cls(index=index, diffuse=black, specular=black)

    @property
    def directional(self) -> bool:
        return self.position[3] == 0.0

    @property
    def spot(self) -> bool:
        return self.spot_cutoff != 180.0

    @property
    def attenuated(self) -> bool:
        return (self.constant_attenuation, self.linear_attenuation, self.quadratic_attenuation) != (1.0, 0.0, 0.0)


@dataclass(frozen=True)
class Material:
    """One face's glMaterial* state."""

    ambient: Color = (0.2, 0.2, 0.2, 1.0)
    diffuse: Color = (0.8, 0.8, 0.8, 1.0)
    specular: Color = (0.0, 0.0, 0.0, 1.0)
    emission: Color = (0.0, 0.0, 0.0, 1.0)
    shininess: float = 0.0


@dataclass(frozen=True)
class MaterialPair:
    front: Material = field(default_factory=Material)
    back: Material = field(default_factory=Material)


@dataclass(frozen=True)
class LightModel:
    ambient: Color = (0.2, 0.2, 0.2, 1.0)
    local_viewer: bool = False
    two_side: bool = False
    color_control: str = "single"


@dataclass(frozen=True)
class ColorMaterial:
    """glColorMaterial; when enabled, the current colour replaces the tracked material colours."""

    enabled: bool = False
    face: str = "front_and_back"
    mode: str = "ambient_and_diffuse"

    def tracks(self, face: str, channel: str) -> bool:
        if not self.enabled or self.face not in (face, "front_and_back"):
            return False
        return self.mode == channel or (self.mode == "ambient_and_diffuse" and channel in ("ambient", "diffuse"))


@dataclass(frozen=True)
class GLState:
    lights: tuple[Light, ...] = (Light.default(0),)
    light_model: LightModel = field(default_factory=LightModel)
    shade_model: str = "smooth"
    normal_mode: str = "none"
    color_material: ColorMaterial = field(default_factory=ColorMaterial)
    lighting: bool = True
    beyond_gl: bool = False

    @property
    def enabled_lights(self) -> tuple[Light, ...]:
        return tuple(light for light in self.lights if light.enabled)


# --- building validated state from plain dicts (the scene file's shape) ------------------------

def _unknown_keys(path: str, data: dict, allowed) -> None:
    for key in data:
        if key not in allowed:
            raise GLStateError(f"{path}.{key}" if path else key, data[key],
                               "unknown key; allowed: " + ", ".join(sorted(allowed)))


def _require_dict(path: str, data) -> dict:
    if not isinstance(data, dict):
        raise GLStateError(path, data, "must be an object")
    return data


_COLOR_FIELDS = ("ambient", "diffuse", "specular", "emission")


def light_from_dict(path: str, data: dict, index: int, beyond_gl: bool) -> Light:
    data = _require_dict(path, data)
    allowed = {f.name for f in fields(Light)}
    _unknown_keys(path, data, allowed)
    index = data.get("index", index)
    if isinstance(index, bool) or not isinstance(index, int) or index < 0:
        raise GLStateError(f"{path}.index", index, "must be a whole number >= 0", exact=True)
    if index >= MAX_GL_LIGHTS and not beyond_gl:
        raise GLStateError(f"{path}.index", index,
                           f"GL has lights 0..{MAX_GL_LIGHTS - 1}; set \"beyond_gl\": true to go past GL_MAX_LIGHTS")
    if index > MAX_BEYOND_GL_INDEX:
        raise GLStateError(f"{path}.index", index, f"must be at most {MAX_BEYOND_GL_INDEX}, even beyond GL "
                                                   "(the panels' bound on a light's number)")
    light = Light.default(index)
    values = {}
    for key, value in data.items():
        p = f"{path}.{key}"
        if key == "index":
            continue
        if key == "enabled":
            values[key] = check_bool(p, value)
        elif key in ("ambient", "diffuse", "specular"):
            values[key] = check_vector(p, value, 4)
        elif key == "position":
            values[key] = check_vector(p, value, 4)
        elif key == "spot_direction":
            values[key] = check_vector(p, value, 3)
        elif key == "spot_exponent":
            values[key] = check_range(p, value, 0, 128)
        elif key == "spot_cutoff":
            values[key] = check_cutoff(p, value)
        else:
            values[key] = check_attenuation(p, value)
    return replace(light, **values)


def material_from_dict(path: str, data: dict, base: Material | None = None) -> Material:
    data = _require_dict(path, data)
    _unknown_keys(path, data, {f.name for f in fields(Material)})
    values = {}
    for key, value in data.items():
        p = f"{path}.{key}"
        values[key] = check_range(p, value, 0, 128) if key == "shininess" else check_vector(p, value, 4)
    return replace(base or Material(), **values)


def material_pair_from_dict(path: str, data: dict) -> MaterialPair:
    """`front` and `back`; a missing `back` is the front material (glMaterial(GL_FRONT_AND_BACK))."""
    data = _require_dict(path, data)
    _unknown_keys(path, data, {"front", "back"})
    front = material_from_dict(f"{path}.front", data.get("front", {}))
    back = material_from_dict(f"{path}.back", data["back"]) if "back" in data else front
    return MaterialPair(front, back)


def light_model_from_dict(path: str, data: dict) -> LightModel:
    data = _require_dict(path, data)
    _unknown_keys(path, data, {f.name for f in fields(LightModel)})
    values = {}
    for key, value in data.items():
        p = f"{path}.{key}"
        if key == "ambient":
            values[key] = check_vector(p, value, 4)
        elif key == "color_control":
            values[key] = check_choice(p, value, COLOR_CONTROLS)
        else:
            values[key] = check_bool(p, value)
    return LightModel(**values)


def color_material_from_dict(path: str, data) -> ColorMaterial:
    if data is None:
        return ColorMaterial()
    data = _require_dict(path, data)
    _unknown_keys(path, data, {"face", "mode"})
    face = check_choice(f"{path}.face", data.get("face", "front_and_back"), FACES)
    mode = check_choice(f"{path}.mode", data.get("mode", "ambient_and_diffuse"), COLOR_MATERIAL_MODES)
    return ColorMaterial(True, face, mode)


def check_lights(path: str, lights: list[Light], beyond_gl: bool) -> tuple[Light, ...]:
    seen = set()
    for i, light in enumerate(lights):
        if light.index in seen:
            raise GLStateError(f"{path}[{i}].index", light.index, "each GL light index may appear once")
        seen.add(light.index)
    if len(lights) > MAX_GL_LIGHTS and not beyond_gl:
        raise GLStateError(path, f"{len(lights)} lights",
                           f"GL_MAX_LIGHTS is {MAX_GL_LIGHTS}; set \"beyond_gl\": true to go past it")
    return tuple(lights)


def light_to_dict(light: Light) -> dict:
    return {f.name: _plain(getattr(light, f.name)) for f in fields(Light)}


def material_to_dict(material: Material) -> dict:
    return {f.name: _plain(getattr(material, f.name)) for f in fields(Material)}


def light_model_to_dict(model: LightModel) -> dict:
    return {f.name: _plain(getattr(model, f.name)) for f in fields(LightModel)}


def _plain(value):
    return list(value) if isinstance(value, tuple) else value
