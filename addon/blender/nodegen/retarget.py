"""Pointing an existing group node at another state key's group, in place.

A structural edit (a light turned into a spot, say) changes the key of every material, but
seldom the nodes around each group node: what the rig feeds it, the drivers of its material
inputs, where its colours go. Each node Blender adds costs a tree update (and one per user of
a tree in use), so in a scene of many materials rebuilding those nodes is most of a recompile;
swapping the group and mending the links and drivers that differ is a fraction of it.
"""
from __future__ import annotations

from . import equation
from .drivers import drive_material_inputs
from .key import StateKey


def retarget(tree, node, group, rig_node, key: StateKey, old_key: StateKey, mat, material_sockets=None) -> None:
    """`node` (a group node in `tree`) computes `key` with `group` from now on: the rig's outputs it
    needs are linked to it by name (and no others of the rig's), its material inputs are driven again only if
    they changed (their drivers address sockets by index), and what its outputs fed, by name,
    is fed again (an output's identifier depends on how many inputs precede it)."""
    outgoing = [(l.from_socket.name, l.to_socket) for l in tree.links if l.from_node == node]
    if node.node_tree != group:
        node.node_tree = group
        node.label = group.name
    names = [name for name, _ in equation.group_inputs(key)] if key.lighting and rig_node is not None else []
    wanted = {(name, name) for name in names if name in rig_node.outputs}
    for link in [l for l in tree.links if l.to_node == node and l.from_node == rig_node]:
        pair = (link.from_socket.name, link.to_socket.name)
        if pair in wanted:
            wanted.discard(pair)
        else:
            tree.links.remove(link)  # links from the user's own nodes stay
    for src, dst in sorted(wanted):
        tree.links.new(rig_node.outputs[src], node.inputs[dst])
    sockets = material_sockets if material_sockets is not None else equation.material_sockets(key)
    before = equation.material_sockets(old_key) if old_key.lighting else None
    if not key.lighting or sockets != before:
        ad = tree.animation_data
        prefix = f'nodes["{node.name}"].'
        for fc in [fc for fc in (ad.drivers if ad else ()) if fc.data_path.startswith(prefix)]:
            ad.drivers.remove(fc)
        if key.lighting:
            drive_material_inputs(node, mat, sockets)
    for name, to_socket in outgoing:
        if name in node.outputs and not any(l.to_socket == to_socket and l.from_node == node for l in tree.links):
            tree.links.new(node.outputs[name], to_socket)
