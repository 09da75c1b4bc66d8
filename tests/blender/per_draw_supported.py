"""random_per_draw_scene restricted to the per-draw state the Blender layer builds: no per-vertex
glMaterial, light overrides only switching a top-level light on or off (the rest of each random
state is kept: shade model, normal mode, lighting, colour material, the light model's flags and
ambient, front face, face culling)."""
import copy

import random_scenes


def _supported_override(o: dict, indices: set) -> dict:
    o = copy.deepcopy(o)
    lights = {k: {"enabled": v["enabled"]} for k, v in o.get("lights", {}).items()
              if int(k) in indices and "enabled" in v}
    o.pop("lights", None)
    if lights:
        o["lights"] = lights
    return o


def supported_per_draw_scene(seed: int) -> dict:
    d = random_scenes.random_per_draw_scene(seed)
    indices = {light.get("index", i) for i, light in enumerate(d["lights"])}
    d["states"] = {name: _supported_override(o, indices) for name, o in d.get("states", {}).items()}
    for obj in d["objects"]:
        if isinstance(obj.get("state"), dict):
            obj["state"] = _supported_override(obj["state"], indices)
        inline = obj["mesh"].get("inline")
        if inline is not None:
            inline.pop("materials", None)
    return d


def per_draw_scene_with_lights(seed: int) -> dict:
    """random_per_draw_scene without per-vertex glMaterial only: every light override is kept
    (lights re-specified between draws under another modelview, with other colours, lights only
    some draws have), as the Blender layer builds them with placements."""
    d = random_scenes.random_per_draw_scene(seed)
    for obj in d["objects"]:
        inline = obj["mesh"].get("inline")
        if inline is not None:
            inline.pop("materials", None)
    return d


def full_per_draw_scene(seed: int) -> dict:
    """random_per_draw_scene as it is: every light override and glMaterial per vertex."""
    return random_scenes.random_per_draw_scene(seed)
