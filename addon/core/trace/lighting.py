"""GL 2.1's fixed-function lighting state as a trace sets it (§2.14): glLight, glLightModel,
glMaterial, glColorMaterial, glShadeModel, the current colour and normal (§2.7), and the
enables that decide a draw's state.

Light positions and spot directions are stored in eye coordinates when glLight is called
(§2.14.1: the position is transformed by the modelview, the spot direction by its upper 3×3),
so a light re-specified between draws is simply a new value. Invalid values are ignored as GL
ignores a call that raises GL_INVALID_VALUE (§2.5).
"""
from __future__ import annotations

import copy

import numpy as np

LIGHT_PARAMS = {"GL_AMBIENT": "ambient", "GL_DIFFUSE": "diffuse", "GL_SPECULAR": "specular",
                "GL_POSITION": "position", "GL_SPOT_DIRECTION": "spot_direction",
                "GL_SPOT_EXPONENT": "spot_exponent", "GL_SPOT_CUTOFF": "spot_cutoff",
                "GL_CONSTANT_ATTENUATION": "constant_attenuation",
                "GL_LINEAR_ATTENUATION": "linear_attenuation", "GL_QUADRATIC_ATTENUATION": "quadratic_attenuation"}
MATERIAL_PARAMS = {"GL_AMBIENT": ("ambient",), "GL_DIFFUSE": ("diffuse",), "GL_SPECULAR": ("specular",),
                   "GL_EMISSION": ("emission",), "GL_SHININESS": ("shininess",),
                   "GL_AMBIENT_AND_DIFFUSE": ("ambient", "diffuse")}
FACES = {"GL_FRONT": ("front",), "GL_BACK": ("back",), "GL_FRONT_AND_BACK": ("front", "back")}
CM_MODES = {"GL_EMISSION": "emission", "GL_AMBIENT": "ambient", "GL_DIFFUSE": "diffuse",
            "GL_SPECULAR": "specular", "GL_AMBIENT_AND_DIFFUSE": "ambient_and_diffuse"}
CM_FACE_NAMES = {"GL_FRONT": "front", "GL_BACK": "back", "GL_FRONT_AND_BACK": "front_and_back"}


def default_light(i: int) -> dict:
    """Table 2.10 (p. 176 of GL 2.1's state tables): LIGHT0 is white, the others black."""
    white = i == 0
    return {"ambient": (0.0, 0.0, 0.0, 1.0), "diffuse": (1.0, 1.0, 1.0, 1.0) if white else (0.0, 0.0, 0.0, 1.0),
            "specular": (1.0, 1.0, 1.0, 1.0) if white else (0.0, 0.0, 0.0, 1.0),
            "position": (0.0, 0.0, 1.0, 0.0), "spot_direction": (0.0, 0.0, -1.0), "spot_exponent": 0.0,
            "spot_cutoff": 180.0, "constant_attenuation": 1.0, "linear_attenuation": 0.0,
            "quadratic_attenuation": 0.0}


def default_material() -> dict:
    return {"ambient": (0.2, 0.2, 0.2, 1.0), "diffuse": (0.8, 0.8, 0.8, 1.0), "specular": (0.0, 0.0, 0.0, 1.0),
            "emission": (0.0, 0.0, 0.0, 1.0), "shininess": 0.0}


def _int_color(v) -> float:
    """Table 2.9: a signed integer colour component c maps to (2c + 1) / (2^32 - 1)."""
    return (2.0 * v + 1.0) / 4294967295.0


def _vector(values, n: int, integer_color: bool = False) -> tuple:
    vals = list(values) if isinstance(values, (list, tuple)) else [values]
    vals = [float(_int_color(v) if integer_color else v) for v in vals[:n]]
    return tuple(vals)


class Lighting:
    """The lighting part of GL's state (what glPushAttrib(GL_LIGHTING_BIT) saves, plus the
    current colour and normal of GL_CURRENT_BIT)."""

    def __init__(self, max_lights: int = 8):
        self.lights = [default_light(i) for i in range(max_lights)]
        self.touched: set[int] = set()  # lights a call named (their number appears in the scene)
        self.model = {"ambient": (0.2, 0.2, 0.2, 1.0), "local_viewer": False, "two_side": False,
                      "color_control": "single"}
        self.material = {"front": default_material(), "back": default_material()}
        self.material_version = 0  # bumped on every change, so vertices share one snapshot per change
        self.pending: set = set()  # (face, channel) set by glMaterial since the last draw (Mesa: _glEnable)
        self.cm_face, self.cm_mode = "front_and_back", "ambient_and_diffuse"
        self.shade_model = "smooth"
        self.color = (1.0, 1.0, 1.0, 1.0)
        self.normal = (0.0, 0.0, 1.0)

    # --- the calls ---
    def light(self, call, modelview: np.ndarray) -> None:
        a = list(call.args.values())
        name, pname, value = a[0], a[1], a[2]
        if not (isinstance(name, str) and name.startswith("GL_LIGHT") and name[8:].isdigit()):
            return
        i = int(name[8:])
        if i >= len(self.lights) or pname not in LIGHT_PARAMS:
            return
        key = LIGHT_PARAMS[pname]
        integer = call.name.endswith(("i", "iv"))
        light = dict(self.lights[i])  # copied on write: draws keep the dicts they saw
        if key in ("ambient", "diffuse", "specular"):
            light[key] = _vector(value, 4, integer)
        elif key == "position":
            light[key] = tuple(float(x) for x in modelview @ np.array(_vector(value, 4), dtype=float))
        elif key == "spot_direction":
            light[key] = tuple(float(x) for x in modelview[:3, :3] @ np.array(_vector(value, 3), dtype=float))
        else:
            v = float(value[0] if isinstance(value, list) else value)
            if key == "spot_exponent" and not 0 <= v <= 128:
                return
            if key == "spot_cutoff" and not (0 <= v <= 90 or v == 180):
                return
            if key.endswith("attenuation") and v < 0:
                return
            light[key] = v
        self.lights[i] = light
        self.touched.add(i)

    def light_model(self, call) -> None:
        pname, value = list(call.args.values())[:2]
        v = value[0] if isinstance(value, list) and pname != "GL_LIGHT_MODEL_AMBIENT" else value
        if pname == "GL_LIGHT_MODEL_AMBIENT":
            self.model["ambient"] = _vector(value, 4, call.name.endswith("iv"))
        elif pname == "GL_LIGHT_MODEL_LOCAL_VIEWER":
            self.model["local_viewer"] = bool(v) and v != "GL_FALSE"
        elif pname == "GL_LIGHT_MODEL_TWO_SIDE":
            self.model["two_side"] = bool(v) and v != "GL_FALSE"
        elif pname == "GL_LIGHT_MODEL_COLOR_CONTROL":
            if v in ("GL_SEPARATE_SPECULAR_COLOR", 0x81FA):
                self.model["color_control"] = "separate_specular"
            elif v in ("GL_SINGLE_COLOR", 0x81F9):
                self.model["color_control"] = "single"

    def set_material(self, call) -> None:
        face, pname, value = list(call.args.values())[:3]
        if face not in FACES or pname not in MATERIAL_PARAMS:
            return
        integer = call.name.endswith(("i", "iv"))
        for channel in MATERIAL_PARAMS[pname]:
            if channel == "shininess":
                v = float(value[0] if isinstance(value, list) else value)
                if not 0 <= v <= 128:
                    return
            else:
                v = _vector(value, 4, integer)
            for f in FACES[face]:
                self._write_material(f, channel, v)
                self.pending.add((f, channel))

    def _write_material(self, face: str, channel: str, value) -> None:
        if self.material[face][channel] != value:
            self.material = copy.deepcopy(self.material)
            self.material[face][channel] = value
            self.material_version += 1

    def color_material(self, call) -> bool:
        face, mode = list(call.args.values())[:2]
        if face in CM_FACE_NAMES and mode in CM_MODES:
            self.cm_face, self.cm_mode = CM_FACE_NAMES[face], CM_MODES[mode]
            return True
        return False

    def tracked(self) -> set:
        faces = ("front", "back") if self.cm_face == "front_and_back" else (self.cm_face,)
        channels = ("ambient", "diffuse") if self.cm_mode == "ambient_and_diffuse" else (self.cm_mode,)
        return {(f, ch) for f in faces for ch in channels}

    def track_color(self, skip=frozenset()) -> None:
        """§2.14.3: with GL_COLOR_MATERIAL enabled the tracked material values follow the
        current colour (and keep the last one when it is disabled). `skip`: (face, channel)
        pairs left as they are (Mesa on glEnable: machine.Machine._glEnable)."""
        for f, ch in self.tracked() - set(skip):
            self._write_material(f, ch, self.color)

    def snapshot(self) -> "Lighting":
        return copy.deepcopy(self)
