"""Per-draw state between scene files (docs/scene-format.md, "Per-draw state") and the objects'
draw-state properties (stored_state.OBJECT_PROPS), both ways, bpy-free.

Import: an object gets a property for each field where the state it was drawn with differs
from the file's top level (what the Blender scene holds); "as the scene" is no property. A
light re-specified for some draws (another position, spot direction, colour, ...) becomes a
placement, a light only some draws have a disabled scene light they enable (extra_lights).
Culling works under any projection the camera reproduces (per_vertex._cull).

Export: each object's overrides become a state override; objects with the same overrides
share one named state (`s0`, `s1`, ...), so a thousand objects of three states write three.
"""
from __future__ import annotations

import json
from dataclasses import replace

from ...core import state as st
from ...core.draw_state import DrawState
from ...core.scene import Scene, SceneLight, SceneObject
from .space_mapping import UnsupportedError

def extra_lights(s: Scene) -> list[tuple[str, SceneLight]]:
    """(path, light) for each GL light number some draws have and the top level does not list:
    imported as a scene light that is disabled (GL's initial state for an unlisted light, which
    glLight does not enable), with the values of the first draw that has it; the draws that
    enable it switch it on, and a draw that sees other values gets a placement (object_props)."""
    top = {sl.light.index for sl in s.lights}
    out: dict = {}
    for k, obj in enumerate(s.objects):
        for sl in s.draw_state(obj, f"objects[{k}].state").lights:
            if sl.light.index not in top and sl.light.index not in out:
                out[sl.light.index] = (f"objects[{k}].state.lights.{sl.light.index}",
                                       replace(sl, light=replace(sl.light, enabled=False)))
    return [out[i] for i in sorted(out)]


def placement_key(sl: SceneLight) -> str:
    """Draws seeing a light with the same values in the same place share one placement."""
    return json.dumps([st.light_to_dict(replace(sl.light, enabled=True)), sl.specified_in, sl.transform],
                      sort_keys=True, default=float)


def object_props(s: Scene, index: int, obj: SceneObject, light_index=lambda i: i, extra=(),
                 base: DrawState | None = None) -> dict:
    """{property: value} of the object's own draw state (absent = as the scene); light_index
    maps the file's GL light numbers to those imported (a clash remapped); `extra`: the lights
    extra_lights() adds to the top level; `base`: the state the Blender scene gives every object
    (default: the file's top level; another when the import keeps the scene's own light model,
    so that the object is still drawn as in its file). A light this draw sees with other values
    than the top level's (re-specified between draws) comes back as gl_light<i>_placement:
    (path, SceneLight)."""
    base, d = base or s.base_state(), s.draw_state(obj, f"objects[{index}].state")
    path = f"objects[{index}].state"
    out = {}
    if d.cull_face is not None:  # a top-level glCullFace goes on every object, as glFrontFace does
        out["gl_cull_face"] = d.cull_face
    for name in ("lighting", "shade_model", "normal_mode"):
        if getattr(d, name) != getattr(base, name):
            out[f"gl_{name}"] = getattr(d, name)
    if d.front_face != "ccw":
        out["gl_front_face"] = d.front_face
    if d.color_material != base.color_material:
        out["gl_color_material"] = d.color_material.enabled
        if d.color_material.enabled:
            out["gl_color_material_face"] = d.color_material.face
            out["gl_color_material_mode"] = d.color_material.mode
    lm, blm = d.light_model, base.light_model
    for name in ("two_side", "local_viewer", "color_control"):
        if getattr(lm, name) != getattr(blm, name):
            out[f"gl_{name}"] = getattr(lm, name)
    if tuple(lm.ambient) != tuple(blm.ambient):
        out["gl_ambient"] = tuple(lm.ambient)
    top = {sl.light.index: sl for sl in s.lights}  # the file's lights are imported as the scene's
    top.update({sl.light.index: sl for _path, sl in extra})
    for sl in d.lights:
        i = sl.light.index
        t = top[i]
        if sl.light.enabled != t.light.enabled:
            out[f"gl_light{light_index(i)}_enabled"] = sl.light.enabled
        if sl.light.enabled and placement_key(sl) != placement_key(t):  # seen elsewhere: a placement
            out[f"gl_light{light_index(i)}_placement"] = (f"{path}.lights.{i}", sl)
    return out


def override(props: dict, scene_cm: st.ColorMaterial, light_numbers, placements: dict | None = None) -> dict | None:
    """A scene file's state override from an object's validated properties (read_object_state)
    and the placements it sees ({GL light index: SceneLight}, exported as that light's every
    glLight parameter and where it was specified)."""
    o = {}
    for name in ("lighting", "shade_model", "normal_mode", "front_face"):
        if f"gl_{name}" in props:
            o[name] = props[f"gl_{name}"]
    if "gl_cull_face" in props:
        o["cull_face"] = None if props["gl_cull_face"] == "none" else props["gl_cull_face"]
    if any(k in props for k in ("gl_color_material", "gl_color_material_face", "gl_color_material_mode")):
        on = props.get("gl_color_material", scene_cm.enabled)
        o["color_material"] = {"face": props.get("gl_color_material_face", scene_cm.face),
                               "mode": props.get("gl_color_material_mode", scene_cm.mode)} if on else None
    lm = {name: props[f"gl_{name}"] for name in ("two_side", "local_viewer", "color_control") if f"gl_{name}" in props}
    if "gl_ambient" in props:
        lm["ambient"] = list(props["gl_ambient"])
    if lm:
        o["light_model"] = lm
    lights = {}
    for i in range(st.MAX_GL_LIGHTS):
        if f"gl_light{i}_enabled" in props:
            if i not in light_numbers:
                raise UnsupportedError(f"gl_light{i}_enabled", props[f"gl_light{i}_enabled"],
                                       f"the scene has no GL_LIGHT{i}")
            lights[str(i)] = {"enabled": props[f"gl_light{i}_enabled"]}
    for i, sl in sorted((placements or {}).items()):
        if i not in light_numbers:
            raise UnsupportedError(f"gl_light{i}_placement", sl.light.index, f"the scene has no GL_LIGHT{i}")
        entry = {k: v for k, v in st.light_to_dict(sl.light).items() if k != "index"}
        entry["enabled"] = lights.get(str(i), {}).get("enabled", sl.light.enabled)  # the object's own, else the placement's
        lights[str(i)] = dict(entry, specified_in=sl.specified_in, transform=list(sl.transform))
    if lights:
        o["lights"] = lights
    return o or None


def name_states(objects: list[SceneObject]) -> dict:
    """Objects' inline overrides as named states (equal overrides share one); returns `states`."""
    states, names = {}, {}
    for obj in objects:
        if isinstance(obj.state, dict):
            text = json.dumps(obj.state, sort_keys=True)
            if text not in names:
                names[text] = f"s{len(names)}"
                states[names[text]] = obj.state
            obj.state = names[text]
    return states
