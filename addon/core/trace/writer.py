"""Draws into a version-2 scene file (docs/scene-format.md, "Per-draw state").

Everything is written in GL's eye space as the trace specified it: the projection as a matrix,
an empty viewing transform, each draw's modelview as its object's transform, and lights with
the eye-space position and spot direction glLight stored (§2.14.1), so `specified_in: eye`.
The first draw's state is the top level; every other distinct state is a named override
holding only what differs, shared by the draws that used it. One object per draw, an inline
mesh with its vertices in object coordinates, per-vertex colours and glMaterial values where
they change within the draw.
"""
from __future__ import annotations

import json
import os
import re
import tempfile
from pathlib import Path

import numpy as np

from .. import scene as scene_mod
from ..meshes import VERTEX_MATERIAL_CHANNELS
from .leftout import LeftOut
from .machine import Draw

_STATE_KEYS = ("lighting", "shade_model", "normal_mode", "front_face", "cull_face", "color_material")


def _plain(v):
    if isinstance(v, tuple):
        return [_plain(x) for x in v]
    if isinstance(v, float) and v.is_integer():
        return float(v)
    return v


def _rows(m: np.ndarray) -> list:
    return [[float(x) for x in row] for row in m]


def _light(values: dict) -> dict:
    return {k: _plain(v) for k, v in values.items()}


def compatible(draws: list[Draw], left: LeftOut) -> list[Draw]:
    """The draws one scene can hold: those with the first draw's projection and viewport
    (a scene has one of each); the others are counted as left out."""
    if not draws:
        return []
    first = draws[0]
    keep = []
    for d in draws:
        if d.viewport != first.viewport:
            left.add("draws with another viewport", d.call_no)
        elif not np.allclose(d.projection, first.projection, rtol=1e-6, atol=1e-9):
            left.add("draws with another projection", d.call_no)
        else:
            keep.append(d)
    x, y, w, h = first.viewport
    if (x, y) != (0, 0):
        left.add(f"viewport offset ({x}, {y})", first.call_no)
    return keep


def scene_dict(draws: list[Draw], clear_color, description: str) -> tuple[dict, dict]:
    """(scene file dict, counts) for `draws` (already compatible)."""
    base = draws[0].state
    used_lights = sorted({i for d in draws for i, l in d.state["lights"].items() if l["enabled"]}
                         | {i for d in draws for i in d.state["touched"]})
    x, y, w, h = draws[0].viewport
    data = {
        "format": scene_mod.FORMAT, "version": 2, "description": description,
        "viewport": [max(int(w), 1), max(int(h), 1)], "projection": {"matrix": _rows(draws[0].projection)},
        "view": [], "clear_color": [float(c) for c in clear_color],
        **{k: base[k] for k in _STATE_KEYS}, "light_model": _light(base["light_model"]),
        "lights": [dict(_light(base["lights"][i]), index=i, specified_in="eye", transform=[]) for i in used_lights],
        "states": {}, "materials": {}, "objects": [],
    }
    states: dict[str, str] = {}
    materials: dict[str, str] = {}
    triangles = 0
    for k, d in enumerate(draws):
        override = _override(base, d.state, used_lights)
        state_name = None
        if override:
            key = json.dumps(override, sort_keys=True)
            if key not in states:
                states[key] = f"state{len(states) + 1}"
                data["states"][states[key]] = override
            state_name = states[key]
        mesh, material = _mesh(d)
        mkey = json.dumps(material, sort_keys=True)
        if mkey not in materials:
            materials[mkey] = f"material{len(materials) + 1}"
            data["materials"][materials[mkey]] = material
        data["objects"].append({"name": f"call{d.call_no}" if k == 0 or draws[k - 1].call_no != d.call_no
                                else f"call{d.call_no}.{k}",
                                "mesh": {"inline": mesh}, "material": materials[mkey],
                                "transform": [] if np.array_equal(d.modelview, np.eye(4))
                                else [{"matrix": _rows(d.modelview)}],
                                "color": [float(c) for c in d.colors[0]], "state": state_name})
        triangles += len(d.triangles)
    _unique_names(data["objects"])
    lit = {i for d in draws if d.state["lighting"] for i, l in d.state["lights"].items() if l["enabled"]}
    return data, {"draws": len(draws), "triangles": triangles, "lights": len(lit), "states": 1 + len(states)}


def _unique_names(objects):
    seen = {}
    for o in objects:
        n = o["name"]
        if n in seen:
            seen[n] += 1
            o["name"] = f"{n}.{seen[n]}"
        else:
            seen[n] = 0


def _override(base: dict, state: dict, used_lights) -> dict:
    out = {k: state[k] for k in _STATE_KEYS if state[k] != base[k]}
    model = {k: _plain(v) for k, v in state["light_model"].items() if v != base["light_model"][k]}
    if model:
        out["light_model"] = model
    lights = {}
    for i in used_lights:
        diff = {k: _plain(v) for k, v in state["lights"][i].items() if v != base["lights"][i][k]}
        if diff:
            lights[str(i)] = diff
    if lights:
        out["lights"] = lights
    return out


def _tracked(state: dict) -> set:
    cm = state["color_material"]
    if not cm:
        return set()
    faces = ("front", "back") if cm["face"] == "front_and_back" else (cm["face"],)
    chans = ("ambient", "diffuse") if cm["mode"] == "ambient_and_diffuse" else (cm["mode"],)
    return {(f, c) for f in faces for c in chans}


def _shared(d: Draw) -> tuple[np.ndarray, list, np.ndarray, np.ndarray, np.ndarray]:
    """Vertices equal in every attribute written once (an indexed glDrawElements mesh, or a
    strip's repeated corners): (positions, materials, normals, colours, triangles)."""
    if d.shared:
        return d.positions, d.materials, d.normals, d.colors, d.triangles
    ids = {}
    mat_id = np.array([ids.setdefault(id(m), len(ids)) for m in d.materials], dtype=float)[:, None]
    rows = np.hstack([d.positions, d.normals, d.colors, mat_id])
    _, first, inverse = np.unique(rows, axis=0, return_index=True, return_inverse=True)
    inverse = inverse.reshape(-1)
    return (d.positions[first], [d.materials[i] for i in first], d.normals[first], d.colors[first],
            inverse[d.triangles])


def _mesh(d: Draw) -> tuple[dict, dict]:
    positions, materials, normals, colors, triangles = _shared(d)
    w = positions[:, 3:4]
    pos = positions[:, :3] / np.where(w == 0, 1.0, w)
    # numpy arrays until written (write_atomic formats them at float32 precision)
    mesh = {"positions": pos, "normals": np.asarray(normals, dtype=float),
            "triangles": np.asarray(triangles, dtype=np.int64)}
    if not np.all(colors == colors[0]):
        mesh["colors"] = np.asarray(colors, dtype=float)
    d = Draw(d.call_no, positions, normals, colors, materials, triangles, d.modelview, d.projection, d.viewport,
             d.state)
    first = d.materials[0]
    material = {f: {ch: _plain(first[f][ch]) for ch in VERTEX_MATERIAL_CHANNELS} for f in ("front", "back")}
    if any(m is not first for m in d.materials):
        tracked = _tracked(d.state)
        per_vertex = {}
        for f in ("front", "back"):
            for ch in VERTEX_MATERIAL_CHANNELS:
                if (f, ch) in tracked:
                    continue
                values = [m[f][ch] for m in d.materials]
                if any(v != values[0] for v in values):
                    per_vertex.setdefault(f, {})[ch] = [_plain(v) for v in values]
        if per_vertex:
            mesh["materials"] = per_vertex
    return mesh, material


def check(data: dict) -> None:
    """The scene loader's validation of everything but the inline vertex lists (which it checks
    one number at a time: seconds for a frame of teapots), and those checked with numpy: finite
    values, one normal (and colour) per position, triangle indices in range."""
    light = dict(data, objects=[])
    placeholder = {"positions": [[0.0, 0.0, 0.0]], "normals": [[0.0, 0.0, 1.0]], "triangles": [[0, 0, 0]]}
    for i, o in enumerate(data["objects"]):
        mesh = o["mesh"]["inline"]
        n = len(mesh["positions"])
        for key, width in (("positions", 3), ("normals", 3), ("colors", 4)):
            if key in mesh:
                a = np.asarray(mesh[key], dtype=float).reshape(-1, width)
                if len(a) != n or not np.all(np.isfinite(a)):
                    raise scene_mod.GLStateError(f"objects[{i}].mesh.inline.{key}", f"{len(a)} rows",
                                                 f"must be {n} finite rows of {width} (an import bug)")
        tris = np.asarray(mesh["triangles"], dtype=np.int64).reshape(-1, 3)
        if len(tris) and (tris.min() < 0 or tris.max() >= n):
            raise scene_mod.GLStateError(f"objects[{i}].mesh.inline.triangles", "out of range", "an import bug")
        small = dict(placeholder)
        if "materials" in mesh:
            small["materials"] = {f: {ch: v[:1] for ch, v in chans.items()} for f, chans in mesh["materials"].items()}
        light["objects"].append(dict(o, mesh={"inline": small}))
    scene_mod.scene_from_dict(light)


_ARRAYS = {"positions": "%.9g", "normals": "%.9g", "colors": "%.9g", "triangles": "%d"}


def _format(a: np.ndarray, fmt: str) -> str:
    """A JSON list of rows. Nine significant digits hold a float32 exactly (GL's own precision:
    the trace's values are float32), and %-formatting is four times faster than json's
    shortest-repr of the float64 they widen to."""
    if not len(a):
        return "[]"
    row = "[" + ",".join([fmt] * a.shape[1]) + "]"
    return ("[" + ",".join([row] * len(a)) + "]") % tuple(a.ravel().tolist())


def encode(data: dict) -> str:
    """The scene as JSON text, inline mesh arrays (numpy) formatted by _format."""
    texts = []
    objects = []
    for o in data["objects"]:
        mesh = dict(o["mesh"]["inline"])
        for key, fmt in _ARRAYS.items():
            if isinstance(mesh.get(key), np.ndarray):
                texts.append(_format(mesh[key], fmt))
                mesh[key] = f"@@array{len(texts) - 1}@@"
        objects.append(dict(o, mesh={"inline": mesh}))
    text = json.dumps(dict(data, objects=objects))
    return re.sub(r'"@@array(\d+)@@"', lambda m: texts[int(m.group(1))], text)


def write_atomic(data: dict, out: Path) -> None:
    """Validate (check), then write to a temporary file and rename it: a failed import leaves
    no file (and no half-written one)."""
    check(data)
    out = Path(out)
    fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".tmp", dir=out.parent or ".")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(encode(data))
            f.write("\n")
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp's 0600 is not what a plain open() would give
        os.replace(tmp, out)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
