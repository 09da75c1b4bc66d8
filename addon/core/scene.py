"""Scene files: one legacy GL frame as JSON (docs/scene-format.md, docs/scene.schema.json).

Loading validates everything and refuses unknown keys; saving writes every field explicitly,
so load → save → load gives an equal Scene.
"""
from __future__ import annotations

import json
import os
import re
import stat
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from . import draw_state as ds
from . import limits, state as st
from .draw_state import DrawState, SceneLight  # noqa: F401  (SceneLight: part of this module's API)
from .meshes import Mesh, mesh_from_spec, mesh_size
from .state import GLStateError
from .transforms import projection_matrix, steps_matrix

FORMAT = "gl-lighting-scene"
VERSION = 2  # what save writes
VERSIONS = (1, 2)  # what load reads; version 1 has no per-draw state


@dataclass
class SceneObject:
    name: str
    mesh_spec: dict
    material: str = "default"
    transform: list = field(default_factory=list)
    color: st.Color = (1.0, 1.0, 1.0, 1.0)
    state: str | dict | None = None  # the name of an entry of Scene.states, an inline override, or none

    def mesh(self) -> Mesh:
        return mesh_from_spec(f"objects[{self.name}].mesh", self.mesh_spec)


@dataclass
class Scene:
    viewport: tuple[int, int] = (256, 256)
    projection: dict = field(default_factory=lambda: {"ortho": [-1.5, 1.5, -1.5, 1.5, -10.0, 10.0]})
    view: list = field(default_factory=list)
    clear_color: st.Color = (0.0, 0.0, 0.0, 0.0)
    lighting: bool = True
    light_model: st.LightModel = field(default_factory=st.LightModel)
    shade_model: str = "smooth"
    normal_mode: str = "none"
    color_material: st.ColorMaterial = field(default_factory=st.ColorMaterial)
    beyond_gl: bool = False
    front_face: str = "ccw"
    cull_face: str | None = None
    states: dict[str, dict] = field(default_factory=dict)  # name -> override (draw_state.check_override)
    lights: list[SceneLight] = field(default_factory=list)
    materials: dict[str, st.MaterialPair] = field(default_factory=dict)
    objects: list[SceneObject] = field(default_factory=list)
    description: str = ""

    # --- derived matrices ---
    def projection_matrix(self) -> np.ndarray:
        w, h = self.viewport
        return projection_matrix("projection", self.projection, w / h)

    def view_matrix(self) -> np.ndarray:
        # worked out once per view, not once per object (each object's modelview starts from it)
        key = repr(self.view)
        cached = self.__dict__.get("_view_matrix")
        if cached is None or cached[0] != key:
            cached = self.__dict__["_view_matrix"] = (key, steps_matrix("view", self.view))
        return cached[1].copy()

    def light_modelview(self, sl: SceneLight, path: str = "light.transform") -> np.ndarray:
        base = np.eye(4) if sl.specified_in == "eye" else self.view_matrix()
        with np.errstate(all="ignore"):
            return _finite(path, sl.transform, base @ steps_matrix(path, sl.transform))

    def object_modelview(self, obj: SceneObject, path: str | None = None) -> np.ndarray:
        path = path or f"objects[{obj.name}].transform"
        with np.errstate(all="ignore"):
            return _finite(path, obj.transform, self.view_matrix() @ steps_matrix(path, obj.transform))

    def material_pair(self, name: str) -> st.MaterialPair:
        return self.materials.get(name, st.MaterialPair())

    def base_state(self) -> DrawState:
        """The state every object inherits: the file's top-level values."""
        return DrawState(self.lighting, self.light_model, self.shade_model, self.normal_mode, self.color_material,
                         self.front_face, self.cull_face, tuple(self.lights))

    def draw_state(self, obj: SceneObject, path: str | None = None) -> DrawState:
        """The state `obj` was drawn with."""
        override = self.states.get(obj.state) if isinstance(obj.state, str) else obj.state
        where = f"states.{obj.state}" if isinstance(obj.state, str) else (path or f"objects[{obj.name}].state")
        return ds.resolve(where, self.base_state(), override, self.beyond_gl)

    def as_drawn(self, obj: SceneObject) -> "Scene":
        """A one-object scene whose top level is the state `obj` was drawn with: everything that
        lights or draws one object with one state (the reference, the Mesa harness) reads it."""
        d = self.draw_state(obj)
        view = replace(self, lighting=d.lighting, light_model=d.light_model, shade_model=d.shade_model,
                       normal_mode=d.normal_mode, color_material=d.color_material, front_face=d.front_face,
                       cull_face=d.cull_face, lights=list(d.lights), states={}, objects=[replace(obj, state=None)])
        if "_view_matrix" in self.__dict__:  # the same view (view_matrix checks it)
            view.__dict__["_view_matrix"] = self.__dict__["_view_matrix"]
        return view

    def gl_state(self) -> st.GLState:
        return st.GLState(tuple(sl.light for sl in self.lights), self.light_model, self.shade_model,
                          self.normal_mode, self.color_material, self.lighting, self.beyond_gl)


def _finite(path: str, steps, m: np.ndarray) -> np.ndarray:
    """Each step is within float range; their product (with the view) may still overflow."""
    if not np.isfinite(m).all():
        raise GLStateError(path, steps, "the composed modelview overflows float64 (entries beyond ±1.8e308); "
                                        "use smaller factors")
    return m


_TOP_KEYS = ("format", "version", "description", "viewport", "projection", "view", "clear_color", "lighting",
             "light_model", "shade_model", "normal_mode", "color_material", "beyond_gl", "lights", "materials",
             "objects", "front_face", "cull_face", "states")
_V2_KEYS = ("front_face", "cull_face", "states")


def scene_from_dict(data: dict) -> Scene:
    if not isinstance(data, dict):
        raise GLStateError("scene", data, "must be a JSON object")
    st._unknown_keys("", data, _TOP_KEYS)
    if data.get("format") != FORMAT:
        raise GLStateError("format", data.get("format"), f"must be {FORMAT!r}")
    version = data.get("version")
    if type(version) is not int or version not in VERSIONS:  # true == 1 in Python
        raise GLStateError("version", version, "must be " + " or ".join(map(str, VERSIONS)), exact=True)
    if version == 1:
        for key in _V2_KEYS:
            if key in data:
                raise GLStateError(key, data[key], "per-draw state needs \"version\": 2")
    s = Scene()
    if "description" in data:
        if not isinstance(data["description"], str):
            raise GLStateError("description", data["description"], "must be a string")
        s.description = data["description"]
    if "viewport" in data:
        vp = data["viewport"]
        if (not isinstance(vp, list) or len(vp) != 2
                or not all(isinstance(v, int) and not isinstance(v, bool) and 1 <= v <= 16384 for v in vp)):
            raise GLStateError("viewport", vp, "must be [width, height], whole numbers in [1, 16384]", exact=True)
        s.viewport = (vp[0], vp[1])
    if "projection" in data:
        s.projection = data["projection"]
    s.projection_matrix()  # validates
    if "view" in data:
        s.view = data["view"]
    s.view_matrix()
    if "clear_color" in data:
        s.clear_color = st.check_vector("clear_color", data["clear_color"], 4)
    for key in ("lighting", "beyond_gl"):
        if key in data:
            setattr(s, key, st.check_bool(key, data[key]))
    if "light_model" in data:
        s.light_model = st.light_model_from_dict("light_model", data["light_model"])
    if "shade_model" in data:
        s.shade_model = st.check_choice("shade_model", data["shade_model"], st.SHADE_MODELS)
    if "normal_mode" in data:
        s.normal_mode = st.check_choice("normal_mode", data["normal_mode"], st.NORMAL_MODES)
    if "color_material" in data:
        s.color_material = st.color_material_from_dict("color_material", data["color_material"])
    if "front_face" in data:
        s.front_face = ds.check_front_face("front_face", data["front_face"])
    if "cull_face" in data:
        s.cull_face = ds.check_cull_face("cull_face", data["cull_face"])
    s.lights = _lights(data.get("lights", []), s.beyond_gl)
    st.check_lights("lights", [sl.light for sl in s.lights], s.beyond_gl)
    for i, sl in enumerate(s.lights):
        s.light_modelview(sl, f"lights[{i}].transform")
    s.materials = _materials(data.get("materials", {}))
    s.states = _states(data.get("states", {}), s.beyond_gl)
    s.objects = _objects(data.get("objects", []), s.materials, s.states, s.beyond_gl, version)
    for name in s.states:  # every named state resolves, used or not
        ds.resolve(f"states.{name}", s.base_state(), s.states[name], s.beyond_gl)
    proj = s.projection_matrix()
    for i, obj in enumerate(s.objects):
        if isinstance(obj.state, dict):
            s.draw_state(obj, f"objects[{i}].state")
        with np.errstate(all="ignore"):
            mvp = proj @ s.object_modelview(obj, f"objects[{i}].transform")
        if not np.isfinite(mvp).all():
            raise GLStateError(f"objects[{i}].transform", obj.transform,
                               "projection × modelview overflows float64; use smaller factors")
    _require_meshes(s.objects)
    return s


def _require_meshes(objects) -> None:
    """The scene's meshes, built together, within the memory budget: the largest is named."""
    sizes = [mesh_size(f"objects[{i}].mesh", o.mesh_spec, validated=True) for i, o in enumerate(objects)]
    if not sizes:
        return
    costs = [limits.mesh_bytes(v, t) for v, t in sizes]
    big = max(range(len(costs)), key=costs.__getitem__)
    v, t = sizes[big]
    limits.require(f"objects[{big}].mesh", objects[big].mesh_spec, costs[big],
                   f"a mesh of {v} vertices and {t} triangles")
    total_v, total_t = sum(v for v, _ in sizes), sum(t for _, t in sizes)
    limits.require("objects", f"{len(objects)} objects", sum(costs),
                   f"all meshes together ({total_v} vertices, {total_t} triangles)")


def _lights(items, beyond_gl) -> list[SceneLight]:
    if not isinstance(items, list):
        raise GLStateError("lights", items, "must be a list")
    return [ds.light_entry_from_dict(f"lights[{i}]", item, i, beyond_gl) for i, item in enumerate(items)]


def _states(items, beyond_gl) -> dict[str, dict]:
    if not isinstance(items, dict):
        raise GLStateError("states", items, "must be an object of name: {state override}")
    return {name: ds.check_override(f"states.{name}", value, beyond_gl) for name, value in items.items()}


def _materials(items) -> dict[str, st.MaterialPair]:
    if not isinstance(items, dict):
        raise GLStateError("materials", items, "must be an object of name: {front, back}")
    return {name: st.material_pair_from_dict(f"materials.{name}", m) for name, m in items.items()}


_OBJECT_KEYS = ("name", "mesh", "material", "transform", "color", "state")


def _object_state(path: str, value, states: dict, beyond_gl: bool, version: int):
    if value is None:
        return None
    if version == 1:
        raise GLStateError(path, value, "per-draw state needs \"version\": 2")
    if isinstance(value, str):
        if value not in states:
            raise GLStateError(path, value, "must name an entry of states, or be an inline state object, or null")
        return value
    return ds.check_override(path, value, beyond_gl)


def _objects(items, materials, states, beyond_gl, version) -> list[SceneObject]:
    if not isinstance(items, list):
        raise GLStateError("objects", items, "must be a list")
    out, names = [], set()
    for i, item in enumerate(items):
        path = f"objects[{i}]"
        item = st._require_dict(path, item)
        st._unknown_keys(path, item, _OBJECT_KEYS)
        name = item.get("name", f"object{i}")
        if not isinstance(name, str) or not name or name in names:
            raise GLStateError(f"{path}.name", name, "must be a unique non-empty string")
        names.add(name)
        if "mesh" not in item:
            raise GLStateError(f"{path}.mesh", None, "is required")
        mesh_size(f"{path}.mesh", item["mesh"])  # validated, not built: the budget comes first
        material = item.get("material", "default")
        if not isinstance(material, str) or (material != "default" and material not in materials):
            raise GLStateError(f"{path}.material", material,
                               "must name an entry of materials (or 'default', GL's initial material)")
        transform = item.get("transform", [])
        steps_matrix(f"{path}.transform", transform)
        color = st.check_vector(f"{path}.color", item.get("color", [1.0, 1.0, 1.0, 1.0]), 4)
        state = _object_state(f"{path}.state", item.get("state"), states, beyond_gl, version)
        out.append(SceneObject(name, item["mesh"], material, transform, color, state))
    return out


def scene_to_dict(s: Scene) -> dict:
    cm = s.color_material
    return {
        "format": FORMAT,
        "version": VERSION,
        "description": s.description,
        "viewport": list(s.viewport),
        "projection": s.projection,
        "view": s.view,
        "clear_color": list(s.clear_color),
        "lighting": s.lighting,
        "light_model": st.light_model_to_dict(s.light_model),
        "shade_model": s.shade_model,
        "normal_mode": s.normal_mode,
        "color_material": {"face": cm.face, "mode": cm.mode} if cm.enabled else None,
        "beyond_gl": s.beyond_gl,
        "front_face": s.front_face,
        "cull_face": s.cull_face,
        "lights": [dict(st.light_to_dict(sl.light), specified_in=sl.specified_in, transform=sl.transform)
                   for sl in s.lights],
        "states": s.states,
        "materials": {name: {"front": st.material_to_dict(m.front), "back": st.material_to_dict(m.back)}
                      for name, m in s.materials.items()},
        "objects": [{"name": o.name, "mesh": o.mesh_spec, "material": o.material, "transform": o.transform,
                     "color": list(o.color), "state": o.state} for o in s.objects],
    }


def load(path: str | Path) -> Scene:
    path = Path(path)
    return scene_from_dict(parse(path, read_text(path)))


def read_text(path: Path) -> str:
    """A scene file's text: a regular file (a FIFO would block, /dev/zero never ends), at most
    limits.max_scene_bytes() long, UTF-8 (RFC 8259; a UTF-8 byte-order mark is skipped)."""
    where = str(path)
    try:
        info = os.stat(path)
    except FileNotFoundError:
        raise
    except OSError as e:
        raise GLStateError(where, "the path", f"cannot be read: {e.strerror}") from None
    if stat.S_ISDIR(info.st_mode):
        raise GLStateError(where, "a directory", "must be a scene file (.json)")
    if not stat.S_ISREG(info.st_mode):
        raise GLStateError(where, "not a regular file", "must be a regular file (not a pipe, device or socket)")
    cap = limits.max_scene_bytes()
    if info.st_size > cap:
        raise GLStateError(where, f"{info.st_size} bytes", f"a scene file may hold at most {cap} bytes "
                                                           f"({limits.SCENE_FILE_ENV} raises the cap)")
    try:
        with open(path, "rb") as f:
            chunks, size = [], 0
            while size <= cap:  # in pieces: read(cap + 1) would reserve the whole cap at once
                chunk = f.read(1 << 20)
                if not chunk:
                    break
                chunks.append(chunk)
                size += len(chunk)
            raw = b"".join(chunks)
    except OSError as e:
        raise GLStateError(where, "the file", f"cannot be read: {e.strerror}") from None
    if len(raw) > cap:
        raise GLStateError(where, f"more than {cap} bytes", f"a scene file may hold at most {cap} bytes")
    if raw[:2] in (b"\xff\xfe", b"\xfe\xff") or (len(raw) > 1 and b"\x00" in raw[:4]):
        raise GLStateError(where, "UTF-16 or UTF-32 text", "scene files are UTF-8 (RFC 8259); save it as UTF-8")
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        line = raw[:e.start].count(b"\n") + 1
        raise GLStateError(where, f"byte 0x{raw[e.start]:02x} on line {line}",
                           "is not UTF-8 (scene files are UTF-8, RFC 8259; re-save it as UTF-8)") from None


def parse(path: Path, text: str):
    where = str(path)
    depth = nesting(text)
    if depth > limits.MAX_NESTING:  # before parsing: json (and every check after it) recurses
        raise GLStateError(where, f"{depth} levels", f"is nested too deeply (at most {limits.MAX_NESTING})")
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise GLStateError(where, f"line {e.lineno} column {e.colno}", f"is not valid JSON: {e.msg}") from None
    except RecursionError:
        raise GLStateError(where, "deep nesting", f"is nested too deeply (at most {limits.MAX_NESTING} levels)") from None
    except ValueError as e:  # Python's 4300-digit cap on integers
        raise GLStateError(where, "a number", f"is not a usable JSON value: {e}") from None
    return data


_STRING = re.compile(r'"(?:[^"\\]|\\.)*"')


def nesting(text: str) -> int:
    """The deepest bracket nesting of JSON text, strings left out, counted on whole arrays."""
    raw = np.frombuffer(_STRING.sub("", text).encode("utf-8", "replace"), dtype=np.uint8)
    step = (np.isin(raw, (ord("["), ord("{"))).astype(np.int32) - np.isin(raw, (ord("]"), ord("}"))))
    return int(np.cumsum(step).max(initial=0))


def save(s: Scene, path: str | Path) -> None:
    from .imageio import write_atomic

    write_atomic(Path(path), (json.dumps(scene_to_dict(s), indent=2) + "\n").encode())
