"""Seeded random scene dicts (valid for gl_lighting.core.scene.scene_from_dict), for conformance runs
against Mesa. `random_scene(seed)` is deterministic per seed (its own numpy Generator, no global
state) and covers, across seeds:

- 1-8 lights: directional (non-unit direction, w = 0) and positional (w = 1, sometimes another
  w), spot or not (cutoff 1-90 and exactly 90, exponent 0-128, non-unit spot direction),
  attenuated or not, specified in eye or world coordinates with random modelling transforms
  (rotations, translations, non-uniform scales), some disabled; colours sometimes negative or > 1;
- random front/back materials (shininess 0 a quarter of the time, otherwise 0-128);
- light model: ambient, local viewer, two-sided, separate specular;
- normal modes none / rescale / normalize, non-uniform scale in object transforms;
- shade smooth/flat, sometimes ColorMaterial (every face and mode), per-object or per-vertex
  colours (inline meshes), sometimes lighting off;
- perspective, frustum and ortho projections, a look_at view;
- spheres, tori, cubes, planes (and inline copies of them with colours), modest tessellation;
- a viewport around 64x64.
"""
from __future__ import annotations

import numpy as np

from gl_lighting.core import meshes

FORMAT, VERSION = "gl-lighting-scene", 1


def _f(x) -> float:
    return float(round(float(x), 6))


def _vec(v) -> list[float]:
    return [_f(x) for x in v]


def _unit(rng) -> np.ndarray:
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def _color(rng, lo=0.0, hi=1.0, wild=0.0) -> list[float]:
    """RGBA; with probability `wild` the RGB may go negative or above 1 (GL allows both)."""
    rgb = rng.uniform(lo, hi, 3)
    if rng.random() < wild:
        rgb = rng.uniform(-0.5, 1.6, 3)
    alpha = 1.0 if rng.random() < 0.7 else rng.uniform(0.0, 1.0)
    return _vec([*rgb, alpha])


def _transform(rng, max_steps=3, nonuniform=0.3, translate=1.0) -> list[dict]:
    steps = []
    for _ in range(rng.integers(0, max_steps + 1)):
        kind = rng.choice(["rotate", "translate", "scale"], p=[0.5, 0.3, 0.2])
        if kind == "rotate":
            steps.append({"rotate": _vec([rng.uniform(-180, 180), *_unit(rng)])})
        elif kind == "translate":
            steps.append({"translate": _vec(rng.uniform(-translate, translate, 3))})
        else:
            if rng.random() < nonuniform:
                s = rng.uniform(0.5, 1.8, 3)
            else:
                s = np.full(3, rng.uniform(0.6, 1.6))
            steps.append({"scale": _vec(s)})
    return steps


def _light(rng, index: int) -> dict:
    d: dict = {"index": index, "enabled": bool(rng.random() < 0.9)}
    d["ambient"] = _color(rng, 0.0, 0.3, wild=0.1)
    d["diffuse"] = _color(rng, 0.0, 1.0, wild=0.1)
    d["specular"] = _color(rng, 0.0, 1.0, wild=0.1)
    d["specified_in"] = str(rng.choice(["world", "eye"]))
    directional = rng.random() < 0.4
    if directional:
        d["position"] = _vec([*(_unit(rng) * rng.uniform(0.3, 3.0)), 0.0])
    else:
        # a few units from the scene's centre (world) or in front of the eye (eye)
        if d["specified_in"] == "world":
            p = _unit(rng) * rng.uniform(2.0, 5.0)
        else:
            p = _unit(rng) * rng.uniform(0.0, 3.0) + np.array([0.0, 0.0, -rng.uniform(0.0, 6.0)])
        w = 1.0 if rng.random() < 0.8 else float(rng.choice([0.5, 2.0, 4.0]))
        d["position"] = _vec([*(p * w), w])
    if rng.random() < 0.5:
        # aim roughly at the objects: from the light towards the origin (world) or the scene's
        # centre in eye space, then perturbed; never unit length
        pos = np.array(d["position"][:3]) / (d["position"][3] or 1.0)
        centre = np.zeros(3) if d["specified_in"] == "world" else np.array([0.0, 0.0, -6.0])
        aim = (centre - pos) if not directional else -pos
        aim = aim / (np.linalg.norm(aim) or 1.0) + 0.4 * rng.normal(size=3)
        d["spot_direction"] = _vec(aim * rng.uniform(0.3, 3.0))
        d["spot_cutoff"] = 90.0 if rng.random() < 0.15 else _f(rng.uniform(1.0, 89.0))
        r = rng.random()
        d["spot_exponent"] = 0.0 if r < 0.3 else _f(rng.uniform(0.0, 8.0) if r < 0.8 else rng.uniform(8.0, 128.0))
    if rng.random() < 0.5:
        d["constant_attenuation"] = _f(rng.uniform(0.2, 2.0) if rng.random() < 0.85 else 0.0)
        d["linear_attenuation"] = _f(rng.uniform(0.0, 0.6))
        d["quadratic_attenuation"] = _f(rng.uniform(0.0, 0.3))
        if d["constant_attenuation"] + d["linear_attenuation"] + d["quadratic_attenuation"] == 0.0:
            d["linear_attenuation"] = 0.25
    if directional or rng.random() < 0.7:
        d["transform"] = _transform(rng, nonuniform=0.5)
    else:
        d["transform"] = []
    return d


def _material(rng) -> dict:
    r = rng.random()
    shininess = 0.0 if r < 0.25 else _f(rng.uniform(0.0, 128.0) if r < 0.7 else rng.uniform(0.5, 20.0))
    return {
        "ambient": _color(rng, 0.0, 1.0, wild=0.1),
        "diffuse": _color(rng, 0.0, 1.0, wild=0.1),
        "specular": _color(rng, 0.0, 1.0, wild=0.1),
        "emission": _color(rng, 0.0, 0.3, wild=0.05) if rng.random() < 0.4 else [0.0, 0.0, 0.0, 1.0],
        "shininess": shininess,
    }


def _mesh(rng) -> dict:
    kind = rng.choice(["sphere", "torus", "cube", "plane"], p=[0.35, 0.25, 0.2, 0.2])
    if kind == "sphere":
        spec = {"sphere": {"radius": _f(rng.uniform(0.5, 1.2)), "slices": int(rng.integers(5, 14)),
                           "stacks": int(rng.integers(3, 10))}}
    elif kind == "torus":
        spec = {"torus": {"inner": _f(rng.uniform(0.15, 0.4)), "outer": _f(rng.uniform(0.6, 1.1)),
                          "sides": int(rng.integers(4, 10)), "rings": int(rng.integers(5, 14))}}
    elif kind == "cube":
        spec = {"cube": {"size": _f(rng.uniform(0.7, 1.6))}}
    else:
        spec = {"plane": {"size": _vec(rng.uniform(1.0, 2.5, 2)),
                          "divisions": [int(rng.integers(1, 7)), int(rng.integers(1, 7))]}}
    if rng.random() < 0.15:  # the same mesh written out inline, with a colour per vertex
        mesh = meshes.mesh_from_spec("mesh", spec)
        colors = [_color(rng, 0.0, 1.0, wild=0.1) for _ in range(len(mesh.positions))]
        spec = {"inline": {"positions": [_vec(p) for p in mesh.positions],
                           "normals": [_vec(n) for n in mesh.normals],
                           "triangles": [[int(i) for i in t] for t in mesh.triangles],
                           "colors": colors}}
    return spec


def _projection(rng, aspect: float) -> dict:
    r = rng.random()
    if r < 0.5:
        return {"perspective": [_f(rng.uniform(30.0, 60.0)), None, _f(rng.uniform(0.5, 2.0)), 30.0]}
    if r < 0.65:
        n = _f(rng.uniform(1.0, 2.0))
        h = n * np.tan(np.radians(rng.uniform(15.0, 30.0)))
        return {"frustum": _vec([-h * aspect, h * aspect, -h, h, n, 30.0])}
    h = rng.uniform(1.8, 3.0)
    return {"ortho": _vec([-h * aspect, h * aspect, -h, h, 0.5, 30.0])}


def random_scene(seed: int) -> dict:
    rng = np.random.default_rng([0x61, seed])
    w, h = int(rng.integers(56, 73)), int(rng.integers(56, 73))
    eye = _unit(rng) * 6.0
    up = _unit(rng)
    if np.linalg.norm(np.cross(eye, up)) < 0.2:
        up = np.array([0.0, 1.0, 0.0]) if abs(eye[1]) < 5.0 else np.array([1.0, 0.0, 0.0])
    n_lights = int(rng.integers(1, 9))
    indices = sorted(rng.choice(8, n_lights, replace=False).tolist())
    n_mat = int(rng.integers(1, 4))
    materials = {}
    for k in range(n_mat):
        front = _material(rng)
        materials[f"m{k}"] = {"front": front, "back": _material(rng)} if rng.random() < 0.6 else {"front": front}
    objects = []
    n_obj = int(rng.integers(1, 4))
    for k in range(n_obj):
        # spread the objects out a little; overlaps are fine (depth test), interiors stay large
        place = [{"translate": _vec(rng.uniform(-1.2, 1.2, 3) * (n_obj > 1))}]
        objects.append({
            "name": f"o{k}",
            "mesh": _mesh(rng),
            "material": "default" if rng.random() < 0.1 else f"m{int(rng.integers(n_mat))}",
            "transform": place + _transform(rng, max_steps=3, nonuniform=0.5, translate=0.3),
            "color": _color(rng, 0.0, 1.0, wild=0.15),
        })
    scene = {
        "format": FORMAT,
        "version": VERSION,
        "description": f"random scene, seed {seed}",
        "viewport": [w, h],
        "projection": _projection(rng, w / h),
        "view": [{"look_at": {"eye": _vec(eye), "center": [0.0, 0.0, 0.0], "up": _vec(up)}}],
        "clear_color": _vec([*rng.uniform(0.0, 0.3, 3), 1.0]),
        "lighting": bool(rng.random() < 0.95),
        "light_model": {
            "ambient": _color(rng, 0.0, 0.4, wild=0.1),
            "local_viewer": bool(rng.random() < 0.4),
            "two_side": bool(rng.random() < 0.4),
            "color_control": str(rng.choice(["single", "separate_specular"])),
        },
        "shade_model": str(rng.choice(["smooth", "flat"])),
        "normal_mode": str(rng.choice(["none", "rescale", "normalize"])),
        "lights": [_light(rng, i) for i in indices],
        "materials": materials,
        "objects": objects,
    }
    if rng.random() < 0.3:
        scene["color_material"] = {
            "face": str(rng.choice(["front", "back", "front_and_back"])),
            "mode": str(rng.choice(["emission", "ambient", "diffuse", "specular", "ambient_and_diffuse"])),
        }
    return scene


# --- per-draw state (scene format version 2) ------------------------------------------------------

def _state_override(rng, light_indices: list[int]) -> dict:
    """A random per-draw state: each GL setting changed with some probability, lights turned
    on or off, and a light re-specified under another modelview (a new `transform`, sometimes a
    new `specified_in`), as programs do between draws."""
    o: dict = {}
    if rng.random() < 0.5:
        o["shade_model"] = str(rng.choice(["smooth", "flat"]))
    if rng.random() < 0.5:
        o["normal_mode"] = str(rng.choice(["none", "rescale", "normalize"]))
    if rng.random() < 0.15:
        o["lighting"] = False
    elif rng.random() < 0.2:
        o["lighting"] = True
    if rng.random() < 0.35:
        o["color_material"] = None if rng.random() < 0.3 else {
            "face": str(rng.choice(["front", "back", "front_and_back"])),
            "mode": str(rng.choice(["emission", "ambient", "diffuse", "specular", "ambient_and_diffuse"]))}
    lm = {}
    if rng.random() < 0.3:
        lm["two_side"] = bool(rng.random() < 0.5)
    if rng.random() < 0.3:
        lm["local_viewer"] = bool(rng.random() < 0.5)
    if rng.random() < 0.3:
        lm["color_control"] = str(rng.choice(["single", "separate_specular"]))
    if rng.random() < 0.2:
        lm["ambient"] = _color(rng, 0.0, 0.4)
    if lm:
        o["light_model"] = lm
    lights = {}
    for i in range(8):
        r = rng.random()
        if i in light_indices and r < 0.2:
            lights[str(i)] = {"enabled": bool(rng.random() < 0.5)}
        elif i not in light_indices and r < 0.1:  # a light only this draw has
            entry = _light(rng, i)
            del entry["index"]
            entry["enabled"] = True
            lights[str(i)] = entry
    if light_indices and rng.random() < 0.35:  # re-specified under another modelview
        i = int(rng.choice(light_indices))
        entry = lights.setdefault(str(i), {})
        entry["transform"] = _transform(rng, nonuniform=0.5)
        if rng.random() < 0.3:
            entry["specified_in"] = str(rng.choice(["world", "eye"]))
        if rng.random() < 0.3:
            entry["diffuse"] = _color(rng, 0.0, 1.0)
    if lights:
        o["lights"] = lights
    if rng.random() < 0.2:
        o["front_face"] = "cw"
    if rng.random() < 0.2:
        o["cull_face"] = str(rng.choice(["back", "front", "front_and_back"]))
    return o


def _with_vertex_materials(rng, spec: dict) -> dict:
    """The mesh inline, with glMaterial values changing at every vertex (shininess never 0:
    Mesa's shininess-0 key bit is per draw, not per vertex)."""
    mesh = meshes.mesh_from_spec("mesh", spec)
    n = len(mesh.positions)
    front = {"diffuse": [_color(rng, 0.0, 1.0) for _ in range(n)],
             "shininess": [_f(rng.uniform(1.0, 60.0)) for _ in range(n)]}
    if rng.random() < 0.5:
        front["specular"] = [_color(rng, 0.0, 1.0) for _ in range(n)]
    if rng.random() < 0.3:
        front["emission"] = [_color(rng, 0.0, 0.3) for _ in range(n)]
    materials = {"front": front}
    if rng.random() < 0.4:
        materials["back"] = {"ambient": [_color(rng, 0.0, 1.0) for _ in range(n)]}
    inline = {"positions": [_vec(p) for p in mesh.positions], "normals": [_vec(v) for v in mesh.normals],
              "triangles": [[int(i) for i in t] for t in mesh.triangles], "materials": materials}
    if mesh.colors is not None:
        inline["colors"] = [_vec(c) for c in mesh.colors]
    return {"inline": inline}


def random_per_draw_scene(seed: int) -> dict:
    """random_scene's lights, materials and camera, with 2-5 objects that each draw with their
    own random state: some share a named state, some carry one inline, some inherit the top
    level. Shininess 0 is kept out of per-vertex materials only."""
    d = random_scene(10_000 + seed)
    rng = np.random.default_rng([0x62, seed])
    d["version"] = 2
    d["description"] = f"random per-draw scene, seed {seed}"
    indices = [light["index"] for light in d["lights"]]
    d["states"] = {f"s{k}": _state_override(rng, indices) for k in range(int(rng.integers(1, 3)))}
    n_obj = int(rng.integers(2, 6))
    objects = []
    for k in range(n_obj):
        mesh = _mesh(rng)
        if rng.random() < 0.2 and "inline" not in mesh:
            mesh = _with_vertex_materials(rng, mesh)
        r = rng.random()
        state = (None if r < 0.2 else str(rng.choice(sorted(d["states"]))) if r < 0.6
                 else _state_override(rng, indices))
        objects.append({
            "name": f"o{k}",
            "mesh": mesh,
            "material": "default" if rng.random() < 0.1 else str(rng.choice(sorted(d["materials"]))),
            "transform": [{"translate": _vec(rng.uniform(-1.4, 1.4, 3))}]
            + _transform(rng, max_steps=3, nonuniform=0.5, translate=0.3),
            "color": _color(rng, 0.0, 1.0, wild=0.15),
            "state": state,
        })
    d["objects"] = objects
    return d
