"""Preset libraries: GL materials and light rigs as data files (presets/materials, presets/lights).

A preset file is JSON, never code: it is read with json and validated by the same rules as scene
files (a material is a scene file's `materials` entry, a light a scene file's `lights` entry,
with its placement), so a bad value is refused with its path, the value and GL's rule:

    materials.ruby.front.shininess = 300: must be in [0, 128] (GL_INVALID_VALUE)

    {"format": "gl-lighting-presets", "version": 1, "kind": "materials" | "lights",
     "title": ..., "source": ..., "notes": [...],
     "materials": {name: {"front": {...}, "back": {...}}}      (kind "materials")
     "rigs": {name: {"description", "light_model"?, "lights": [...]}}  (kind "lights")
     "spheres": {name: {"description", "radius", "slices", "stacks", "tile": [w, h]}}  (kind "spheres":
         the sphere a library check puts each material on, and the pixels of its tile)
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

from . import draw_state as ds
from . import state as st
from .state import GLStateError

FORMAT = "gl-lighting-presets"
VERSION = 1
KINDS = ("materials", "lights", "spheres")
_ITEMS = {"materials": "materials", "lights": "rigs", "spheres": "spheres"}  # kind -> the key holding its entries
_TOP = ("format", "version", "kind", "title", "source", "notes", "materials", "rigs", "spheres")
_RIG = ("description", "light_model", "lights")
_SPHERE = ("description", "radius", "slices", "stacks", "tile")
TILE_RANGE = (8, 1024)  # a tile's width and height in pixels


@dataclass
class LightRig:
    name: str
    description: str
    lights: list  # draw_state.SceneLight, each with where it was specified
    light_model: dict | None = None  # the glLightModel values the rig sets (the rest are left alone)


@dataclass
class Sphere:
    """A gluSphere-style UV sphere (core.meshes.sphere) and the tile, in pixels, it is rendered at."""
    name: str
    description: str
    radius: float
    slices: int
    stacks: int
    tile: tuple  # (width, height)

    def mesh_spec(self) -> dict:
        return {"sphere": {"radius": self.radius, "slices": self.slices, "stacks": self.stacks}}


@dataclass
class PresetFile:
    kind: str
    title: str
    source: str
    notes: list = field(default_factory=list)
    materials: dict = field(default_factory=dict)  # name -> state.MaterialPair
    rigs: dict = field(default_factory=dict)  # name -> LightRig
    spheres: dict = field(default_factory=dict)  # name -> Sphere
    raw: dict = field(default_factory=dict)  # the validated file, as written (for saving back)


def _text(path: str, value, required: bool = True) -> str:
    if value is None and not required:
        return ""
    if not isinstance(value, str) or (required and not value.strip()):
        raise GLStateError(path, value, "must be a non-empty string")
    return value


def _name(path: str, name) -> str:
    if not isinstance(name, str) or not name.strip() or len(name) > 63:
        raise GLStateError(path, name, "a preset name must be 1 to 63 characters (Blender's name limit)")
    return name


def presets_from_dict(data) -> PresetFile:
    data = st._require_dict("presets", data)
    st._unknown_keys("", data, _TOP)
    if data.get("format") != FORMAT:
        raise GLStateError("format", data.get("format"), f"must be {FORMAT!r}")
    if isinstance(data.get("version"), bool) or data.get("version") != VERSION:
        raise GLStateError("version", data.get("version"), f"must be {VERSION}")
    kind = st.check_choice("kind", data.get("kind"), KINDS)
    notes = data.get("notes", [])
    if not isinstance(notes, list) or not all(isinstance(n, str) for n in notes):
        raise GLStateError("notes", notes, "must be a list of strings")
    out = PresetFile(kind, _text("title", data.get("title")), _text("source", data.get("source")), notes, raw=data)
    for other in set(_ITEMS.values()) - {_ITEMS[kind]}:
        if other in data:
            raise GLStateError(other, "...", f"a {kind!r} file holds {_ITEMS[kind]} only")
    key = _ITEMS[kind]
    items = st._require_dict(key, data.get(key))
    read = {"materials": lambda p, k, v: st.material_pair_from_dict(p, v), "lights": _rig, "spheres": _sphere}[kind]
    setattr(out, key, {_name(f"{key}.{k}", k): read(f"{key}.{k}", k, v) for k, v in items.items()})
    return out


def _rig(path: str, name: str, data) -> LightRig:
    data = st._require_dict(path, data)
    st._unknown_keys(path, data, _RIG)
    items = data.get("lights")
    if not isinstance(items, list) or not items:
        raise GLStateError(f"{path}.lights", items, "must be a non-empty list of lights")
    lights = [ds.light_entry_from_dict(f"{path}.lights[{i}]", item, i, False) for i, item in enumerate(items)]
    st.check_lights(f"{path}.lights", [sl.light for sl in lights], False)
    model = data.get("light_model")
    if model is not None:
        st.light_model_from_dict(f"{path}.light_model", model)
    return LightRig(name, _text(f"{path}.description", data.get("description"), required=False), lights,
                    dict(model) if model is not None else None)


def _count(path: str, value, lo: int, hi: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        raise GLStateError(path, value, f"must be a whole number in [{lo}, {hi}]")
    return value


def _sphere(path: str, name: str, data) -> Sphere:
    data = st._require_dict(path, data)
    st._unknown_keys(path, data, _SPHERE)
    radius = st.check_number(f"{path}.radius", data.get("radius"))
    if radius <= 0:
        raise GLStateError(f"{path}.radius", data.get("radius"), "must be > 0")
    tile = data.get("tile")
    if not isinstance(tile, list) or len(tile) != 2:
        raise GLStateError(f"{path}.tile", tile, "must be [width, height] in pixels")
    return Sphere(name, _text(f"{path}.description", data.get("description"), required=False), radius,
                  _count(f"{path}.slices", data.get("slices"), 3, 256), _count(f"{path}.stacks", data.get("stacks"), 2, 256),
                  tuple(_count(f"{path}.tile[{i}]", v, *TILE_RANGE) for i, v in enumerate(tile)))


def load(path: str | Path) -> PresetFile:
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as e:
        raise GLStateError(str(path), f"line {e.lineno} column {e.colno}", f"is not valid JSON: {e.msg}") from None
    except (OSError, UnicodeDecodeError) as e:
        raise GLStateError(str(path), type(e).__name__, f"cannot be read: {e}") from None
    return presets_from_dict(data)


def bundled(root: str | Path) -> dict[str, PresetFile]:
    """Every preset file under root (presets/), by its path relative to root."""
    root = Path(root)
    return {str(p.relative_to(root)): load(p) for p in sorted(root.glob("*/*.json"))
            if p.parent.name in ("materials", "lights")}


def material_preset_dict(pair: st.MaterialPair) -> dict:
    """A material as a preset entry (both faces written out)."""
    return {"front": st.material_to_dict(pair.front), "back": st.material_to_dict(pair.back)}
