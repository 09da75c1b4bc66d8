"""Per-object draw state → state keys: one key per (object's draw state, material).

GL uses whatever state is current at each draw (docs/scene-format.md, "Per-draw state"), and an
object's overrides live on the object (stored_state.OBJECT_PROPS). Lit per vertex, each object
already has its own GL modifier and tree, so its state goes there: the object's tree uses the
geometry group of the key its own state gives with each of its materials. Groups stay one per
distinct key, so the node count depends on the distinct states, not on the number of objects.

A material's shade group only reads the colours the object's tree stored (primary, secondary,
and two-sided the back ones, picked by Backfacing); a material worn by objects of different
states gets the shade group of the union of what they store (shade_key), and each object's
tree fills what its own key does not compute (stores()): one-sided, the back colours are the
front ones (GL lights both faces with the front material), and no secondary colour is 0.

A light re-specified between draws is a placement (stored_state.PLACEMENT_PROP): a second GL
light object of the same gl_index that some objects point at. Their keys are built from the
placement's structure (directional, spot, attenuated), so a key never knows which placement it
is fed by; the rig gets one set of outputs per placement in use ("L0.1 position", ...), and each
object's tree links the group's "L0 ..." inputs from its own placement's outputs (rig_lights,
socket_map). Nodes grow with the placements and the distinct keys, not with the objects.

Lit per pixel, the keys are the per-pixel groups' and also say the object's front face and
culling (key.front_cw, key.cull); a material selects among them by the object's
gl_pixel_state (pixel_variants.py).
"""
from __future__ import annotations

from dataclasses import dataclass, replace

from ...core.state import GLStateError
from .. import stored_state
from .key import LightKey, StateKey
from . import equation, per_vertex


@dataclass(frozen=True)
class ObjectKeys:
    obj: object
    draw: stored_state.ObjectDraw
    keys: dict  # material name -> StateKey
    lights: tuple  # LightData enabled for this draw (empty when unlit)
    vertex_materials: dict  # material property -> the mesh attribute giving it per vertex


def _light_key(l) -> LightKey:
    return LightKey(l.index, l.directional, l.spot, l.attenuated and not l.directional)


def key_for(mat, s: stored_state.SceneSettings, lights, method: str, normal_source: str,
            vertex_materials=(), pair=None, front_cw: bool = False, cull: str = "") -> StateKey:
    """vertex_materials: the material properties the mesh gives per vertex (glMaterial per
    vertex): a shininess given per vertex is never the constant 0 the key could leave pow out for.
    pair: the material's values when the caller has read them already."""
    pair = stored_state.read_material(mat) if pair is None else pair
    zero = {f: getattr(pair, f).shininess == 0.0 and f"gl_{f}_shininess" not in vertex_materials
            for f in stored_state.FACES}
    return StateKey(method=method, lighting=s.lighting, lights=tuple(_light_key(l) for l in lights),
                    local_viewer=s.local_viewer, two_side=s.two_side, separate_specular=s.separate_specular,
                    front_shininess_zero=zero["front"], back_shininess_zero=zero["back"],
                    normal_mode=s.normal_mode, normal_source=normal_source,
                    color_material_face=s.color_material.face if s.color_material.enabled else "",
                    color_material_mode=s.color_material.mode if s.color_material.enabled else "",
                    front_cw=front_cw, cull=cull).canonical()


def object_keys(scene, objects, method: str, normal_source: str) -> list[ObjectKeys]:
    """Every object's draw and keys, validated (GLStateError naming the object and property)."""
    settings = stored_state.read_scene(scene)
    all_lights = stored_state.scene_lights(scene)
    shade = stored_state.read_scene_value(scene, "gl_shade_model")
    out = []
    pairs = {}  # each material read once, not once per object wearing it
    for obj in objects:
        draw = stored_state.object_draw(obj, settings, shade)
        path = stored_state.id_path(obj)
        known = {l.index for l in all_lights}
        for index in draw.enabled:
            if index not in known:
                raise GLStateError(f"{path}.gl_light{index}_enabled", draw.enabled[index],
                                   f"the scene has no GL_LIGHT{index} (a GL light object with gl_index {index})")
        for index in draw.placements:
            if index not in known:
                raise GLStateError(f"{path}.{stored_state.placement_prop(index)}", draw.placements[index].obj.name,
                                   f"the scene has no GL_LIGHT{index} (a GL light object with gl_index {index}) "
                                   "for it to place")
        # a draw's light: the placement it sees, else the scene's; on by the object's own enable,
        # else by that light's (a placement's header toggle switches it for the draws seeing it)
        seen = [draw.placements.get(l.index, l) for l in all_lights]
        lights = tuple(l for l in seen if draw.enabled.get(l.index, l.enabled)) if draw.settings.lighting else ()
        obj_method = method if method == "pixel" else draw.shade_model
        vm = stored_state.vertex_materials(obj)
        # per vertex the object's tree is told the front face and culls; per pixel the key says them
        pixel = method == "pixel"
        cw, cull = pixel and draw.front_face == "cw", draw.cull_face if pixel and draw.cull_face != "none" else ""
        mats = dict.fromkeys(s.material for s in obj.material_slots if stored_state.is_gl_material(s.material))
        for m in mats:
            if m.name not in pairs:
                pairs[m.name] = stored_state.read_material(m)
        keys = {m.name: key_for(m, draw.settings, lights, obj_method, normal_source, vm, pairs[m.name],
                                front_cw=cw, cull=cull) for m in mats}
        out.append(ObjectKeys(obj, draw, keys, lights, vm))
    return out


def has_overrides(obj) -> bool:
    """The object draws with state of its own: overrides, placements, or glMaterial per vertex."""
    return any(name in obj for name in stored_state.OBJECT_PROPS) or any(
        stored_state.placement_prop(i) in obj for i in range(stored_state.st.MAX_GL_LIGHTS)) or bool(
        stored_state.vertex_materials(obj))


def shade_key(keys: list[StateKey]) -> StateKey:
    """The key of a material's shade group: its one key when every object wearing it has the
    same, else one whose outputs are the union of theirs (module docstring)."""
    keys = list(dict.fromkeys(keys))
    if len(keys) == 1:
        return keys[0]
    want = set()
    for k in keys:
        want |= set(per_vertex.outputs(k))
    for k in keys:
        if set(per_vertex.outputs(k)) == want:
            return k
    lit = [k for k in keys if k.lighting and k.lights] or [k for k in keys if k.lighting]
    base = lit[0]
    return replace(base, two_side=any(k.needs_back for k in keys),
                   separate_specular=any("Front secondary" in per_vertex.outputs(k) for k in keys)).canonical()


def rig_viewers(objs: list[ObjectKeys]):
    """What eye the per-vertex rig must give: True (local viewer), False (eye axis) or "both"."""
    if any(o.draw.cull_face not in ("none", "front_and_back") for o in objs):
        return "both"  # culling reads the eye: its position (perspective) or axis (orthographic)
    viewers = {k.local_viewer for o in objs for k in o.keys.values() if k.lighting and k.lights}
    if len(viewers) == 2:
        return "both"
    return viewers.pop() if viewers else False


def rig_lights(objs: list[ObjectKeys]) -> list:
    """The lights any draw enables, by index, and after each the placements of it that draws
    see (by name): what the rig provides (its socket prefixes: equation.light_prefixes)."""
    seen = {}
    for o in objs:
        if any(k.lighting for k in o.keys.values()):
            for l in o.lights:
                seen.setdefault((l.index, stored_state.is_light_placement(l.obj), l.obj.name), l)
    return [seen[k] for k in sorted(seen)]


def socket_map(o: ObjectKeys, rig: list) -> dict:
    """{"L<i> ": the rig's prefix of the placement this object sees} for its placed lights."""
    prefixes = {l.obj.name: p for l, p in zip(rig, equation.light_prefixes(l.index for l in rig))}
    return {f"L{l.index} ": prefixes[l.obj.name] for l in o.lights
            if prefixes.get(l.obj.name, f"L{l.index} ") != f"L{l.index} "}
