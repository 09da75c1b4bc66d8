"""Per pixel, a material worn by objects of different draw states (docs/blender-mapping.md): one
group node per distinct draw state (a PixelVariant), each fed by the rig's outputs of the light
placements its objects see, and the object's own picked by its gl_pixel_state, a plain custom
property an Attribute node of type Object reads (no add-on needed to render).
"""
from __future__ import annotations

import json
from dataclasses import dataclass, replace

from . import clipping, draw_keys, equation, user_nodes
from .builder import Builder
from .drivers import drive_material_inputs
from .equation import group_inputs, material_sockets
from .key import StateKey
from .user_nodes import MATERIAL_NODE, OUTPUT_NODE, RIG_NODE
from .. import stored_state

STATE_NODE = user_nodes.VARIANT_PREFIX + "state"
AMBIENT_NODE = user_nodes.VARIANT_PREFIX + "ambient"
PIXEL_STATE_PROP = "gl_pixel_state"  # on an object: its draw state's number, read by an Attribute node
VARIANTS_PROP = "gl_pixel_variants"  # on a material: the draw states its tree selects among


@dataclass(frozen=True)
class PixelVariant:
    """Per pixel, what one group node of a material computes for the objects of one draw state:
    the key's group, fed from the rig's outputs of the placements those objects see (lights:
    ("L0 ", "L0.1 ") pairs) and the light model ambient of the object itself (ambient)."""

    key: StateKey
    lights: tuple = ()
    ambient: bool = False
    vertex_materials: tuple = ()  # (material property, mesh attribute): glMaterial per vertex

    @property
    def plain(self) -> bool:
        return not self.lights and not self.ambient and not self.key.cull and not self.vertex_materials

    def text(self) -> str:
        return json.dumps([self.key.to_json(), [list(p) for p in self.lights], self.ambient,
                           [list(p) for p in self.vertex_materials]])


def pixel_variants(draws, mats, rig, clip: bool = False, sheared: bool = False) -> tuple[dict, dict, dict]:
    """({material name: [PixelVariant]}, {material name: [the state numbers of each variant]},
    {object name: its state number}) per pixel: a material
    worn by objects of different draw states gets a group node per distinct variant and selects
    among them by the object's gl_pixel_state (an Attribute node of type Object: a plain custom
    property, read without the add-on). Numbers are given to the distinct combinations of
    variants an object wears, so nodes grow with the distinct states, never with the objects.
    Only objects wearing a material of several variants get a number (the others: None)."""
    names = {m.name for m in mats}
    variants = {n: [] for n in names}
    worn = {}
    for o in draws:
        placed = draw_keys.socket_map(o, rig)
        combo = []
        for name, key in o.keys.items():
            if name not in names:
                continue
            used = {f"L{lk.index} " for lk in key.lights} if key.lighting else set()
            props = {prop for _, _, prop in material_sockets(key)}  # what the key reads of the material
            per_vertex = tuple(sorted((p, a) for p, a in o.vertex_materials.items() if p in props))
            # a material varying per pixel: its group multiplies it after the sums, not into each light
            v = PixelVariant(replace(key, clip=clip, shear=sheared, vertex_material=bool(per_vertex)).canonical(),
                             tuple(sorted((a, p) for a, p in placed.items() if a in used)),
                             o.draw.ambient and key.lighting, per_vertex)
            if v not in variants[name]:
                variants[name].append(v)
            combo.append((name, variants[name].index(v)))
        worn[o.obj.name] = tuple(sorted(combo))
    numbers, states = {}, {}
    for obj_name, combo in worn.items():
        if any(len(variants[n]) > 1 for n, _ in combo):
            states[obj_name] = numbers.setdefault(combo, len(numbers))
        else:
            states[obj_name] = None
    numbers = {n: [sorted({states[o] for o, combo in worn.items() if states[o] is not None and (n, j) in combo})
                   for j in range(len(vs))] for n, vs in variants.items()}
    return variants, numbers, states


def wire_variants(b: Builder, mat, rig, variants, camera=None) -> tuple:
    """The group nodes of a material's variants [(PixelVariant, group, state numbers)], each fed
    by the rig (its placements' outputs in place of the scene light's) and the material's
    drivers, and the colour of the object's own: a Mix per variant after the first, its factor
    1 exactly where gl_pixel_state is one of that variant's numbers (Compare within 0.5).
    Returns (colour, culled, clipped): culled (None when no variant culls) selected likewise;
    clipped (None unless the keys clip) the first variant's (it depends on the camera only)."""
    lit = rig is not None and any(v.key.lighting for v, _, _ in variants)
    rig_node = b.node("ShaderNodeGroup", RIG_NODE, rig.name, node_tree=rig) if lit else None
    state = b.node("ShaderNodeAttribute", STATE_NODE, f"draw state ({PIXEL_STATE_PROP})", attribute_type="OBJECT",
                   attribute_name=PIXEL_STATE_PROP) if len(variants) > 1 else None
    ambient = b.node("ShaderNodeAttribute", AMBIENT_NODE, "object's ambient (gl_ambient)", attribute_type="OBJECT",
                     attribute_name="gl_ambient") if any(v.ambient for v, _, _ in variants) else None
    colour = culled = clipped = None
    culls = any(v.key.cull for v, _, _ in variants)
    attributes = {}  # mesh attribute -> its Attribute node (interpolated per pixel, as the reference does)
    for v, _, _ in variants:
        for _, name in v.vertex_materials:
            if name not in attributes:
                attributes[name] = b.node("ShaderNodeAttribute", f"{user_nodes.VARIANT_PREFIX}vertex {len(attributes)}",
                                          f"glMaterial per vertex ({name})", attribute_type="GEOMETRY",
                                          attribute_name=name)
    for j, (v, group, numbers) in enumerate(variants):
        node = b.node("ShaderNodeGroup", MATERIAL_NODE if j == 0 else f"{user_nodes.VARIANT_PREFIX}{j}",
                      group.name, node_tree=group)
        if v.key.lighting and rig_node is not None:
            renamed = dict(v.lights)
            for name, _ in group_inputs(v.key):
                if name == "Scene ambient" and v.ambient:
                    b.link(ambient.outputs["Vector"], node.inputs[name])
                    continue
                prefix = name[:name.index(" ") + 1]
                src = renamed.get(prefix, prefix) + name[len(prefix):]
                if src in rig_node.outputs:
                    b.link(rig_node.outputs[src], node.inputs[name])
            per_vertex_props = dict(v.vertex_materials)
            sockets = material_sockets(v.key)
            for name, kind, prop in sockets:
                if prop in per_vertex_props:
                    attr = attributes[per_vertex_props[prop]]
                    b.link(attr.outputs["Vector" if kind == equation.COLOUR else "Fac"], node.inputs[name])
            drive_material_inputs(node, mat, [sk for sk in sockets if sk[2] not in per_vertex_props])
        if v.key.clip and clipped is None:
            clipping.drive_inputs(node, camera)
            clipped = node.outputs["Clipped"]
        own_culled = node.outputs["Culled"] if v.key.cull else 0.0
        if colour is None:
            colour, culled = node.outputs["Color"], own_culled if culls else None
            continue
        fac = None
        for n in numbers:
            hit = b.math("COMPARE", state.outputs["Fac"], float(n), 0.5,
                         name=f"{user_nodes.VARIANT_PREFIX}is {n}", label=f"{PIXEL_STATE_PROP} = {n}")
            fac = hit if fac is None else b.math("ADD", fac, hit, name=f"{user_nodes.VARIANT_PREFIX}or {n}")
        colour = b.mix("RGBA", colour, node.outputs["Color"], 0.0 if fac is None else fac,
                       name=f"{user_nodes.VARIANT_PREFIX}select {j}", label=f"draw state {j}")
        if culls:
            culled = b.mix("FLOAT", culled, own_culled, 0.0 if fac is None else fac,
                           name=f"{user_nodes.VARIANT_PREFIX}cull select {j}", label=f"culled in draw state {j}")
    return colour, culled, clipped


def variants_text(variants) -> str:
    return json.dumps([[v.text(), g.name, list(n)] for v, g, n in variants])


def variants_wired(mat, rig, variants) -> bool:
    nodes = mat.node_tree.nodes if mat.node_tree is not None else {}
    if mat.get(VARIANTS_PROP) != variants_text(variants):
        return False
    for j, (_, group, _) in enumerate(variants):
        node = nodes.get(MATERIAL_NODE if j == 0 else f"{user_nodes.VARIANT_PREFIX}{j}")
        if node is None or node.node_tree != group or node.get(stored_state.GL_TAG) != user_nodes.NODE_TAG:
            return False
    out = nodes.get(OUTPUT_NODE)
    if out is None or not out.is_active_output:
        return False
    rn = nodes.get(RIG_NODE)
    return rig is None or not any(v.key.lighting for v, _, _ in variants) or (rn is not None and rn.node_tree == rig)


def set_pixel_state(obj, number) -> None:
    """The object's gl_pixel_state (pixel_variants): written only when it changes, deleted when
    no material it wears selects by it."""
    if number is None:
        if PIXEL_STATE_PROP in obj:
            del obj[PIXEL_STATE_PROP]
            obj.update_tag()
    elif obj.get(PIXEL_STATE_PROP) != number:
        obj[PIXEL_STATE_PROP] = number
        obj.update_tag()
