"""A user's own nodes on a GL material are never destroyed: they are kept, and given back.

The first time the compiler wires a material (Apply), every node that is not the add-on's own
is kept where it is, parented to a frame labelled 'Original nodes (GL Lighting)', and its links
are removed (so nothing of it reaches the render). What is needed to restore it exactly is
recorded on the material as JSON (custom property `gl_original_nodes`): each node's parent and
location, every link between the user's nodes (socket identifiers, muted state, in order), the
active Material Output, names the add-on had to take, and the material's Cycles emission
sampling (the compiler turns it off). Remove (restore()) deletes the add-on's nodes and drivers
and puts all of that back, so the tree compares equal node by node and link by link.

The add-on's own nodes carry the custom property gl_managed = "node" AND one of the add-on's
names (NODE_NAMES, which the stash frees); the frame carries gl_managed = "stash" and its own
name. A node the user copies from one of ours (Shift+D copies custom properties, and the copy
gets a new name) is therefore the user's, and survives every recompile and Remove, as do the
nodes the user adds after Apply.

The record is read back as untrusted (it is a custom property anyone can edit): restore()
checks all of it (parse_record) before it changes anything, and a damaged record is refused
with what is wrong, leaving the tree as it is.
"""
from __future__ import annotations

import json
import math
import re

from ...core.state import GLStateError
from .. import stored_state

STASH_PROP = "gl_original_nodes"
STASH_FRAME = "GL original nodes"
STASH_LABEL = "Original nodes (GL Lighting)"
NODE_TAG = "node"
FRAME_TAG = "stash"
# the add-on's nodes in a material (compiler.wire_material): group, rig, Emission, output
MATERIAL_NODE, RIG_NODE, EMISSION_NODE, OUTPUT_NODE = NODE_NAMES = ("GL lighting", "GL scene", "GL emission",
                                                                    "GL output")
# per pixel, a material of several draw states has more nodes of ours (pixel_variants.PixelVariant):
# "GL lighting 1", "GL lighting state", "GL lighting is 2", "GL lighting select 1", ... A copy
# the user makes gets Blender's ".001" suffix, which these names never have.
VARIANT_PREFIX = "GL lighting "
_VARIANT_NAME = re.compile(r"GL lighting (\d+|state|ambient|transparent|culled|(is|or|select|cull select|vertex) \d+)")


def is_gl_node(node) -> bool:
    tag = node.get(stored_state.GL_TAG)
    return (tag == NODE_TAG and (node.name in NODE_NAMES or _VARIANT_NAME.fullmatch(node.name) is not None)) or (
        tag == FRAME_TAG and node.name == STASH_FRAME)


def user_nodes(tree) -> list:
    return [n for n in tree.nodes if not is_gl_node(n)]


class RecordError(GLStateError):
    pass


def _short(value):
    """A value as quoted in a message: whole if short, else its first characters."""
    text = value if isinstance(value, str) else json.dumps(value)
    if len(text) <= 60:
        return value
    return text[:57] + "..."


def parse_record(mat) -> dict | None:
    """The material's record of the user's nodes, checked whole before anything uses it; None if
    there is none. A damaged record (edited by hand, cut short) is a RecordError saying what."""
    text = mat.get(STASH_PROP)
    if text is None:
        return None
    path = f"materials[{mat.name!r}].{STASH_PROP}"
    if not isinstance(text, str):
        raise RecordError(path, _short(stored_state._plain(text)), "must be the JSON text Apply wrote")
    try:
        rec = json.loads(text)
    except (ValueError, RecursionError) as e:
        raise RecordError(path, _short(text), f"is not valid JSON ({e or 'nested too deeply'})") from None

    def fail(where, value, rule):
        raise RecordError(f"{path}{where}", _short(value), rule)

    def name_or_none(where, value):
        if value is not None and not isinstance(value, str):
            fail(where, value, "must be a node name or null")

    if not isinstance(rec, dict):
        fail("", rec, "must be a JSON object")
    for key, kind in (("nodes", dict), ("links", list), ("renamed", dict)):
        if not isinstance(rec.get(key), kind):
            fail(f".{key}", rec.get(key), f"must be a JSON {'object' if kind is dict else 'array'}")
    for name, info in rec["nodes"].items():
        where = f".nodes[{name!r}]"
        if not isinstance(info, dict):
            fail(where, info, "must be an object with parent and location")
        name_or_none(f"{where}.parent", info.get("parent"))
        loc = info.get("location")
        if not (isinstance(loc, list) and len(loc) == 2 and all(
                isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in loc)):
            fail(f"{where}.location", loc, "must be a list of 2 finite numbers")
    for i, link in enumerate(rec["links"]):
        if not (isinstance(link, list) and len(link) == 5 and all(isinstance(v, str) for v in link[:4])
                and isinstance(link[4], bool)):
            fail(f".links[{i}]", link, "must be [from node, from socket, to node, to socket, muted]")
    for current, original in rec["renamed"].items():
        if not isinstance(original, str):
            fail(f".renamed[{current!r}]", original, "must be a node name")
    name_or_none(".active_output", rec.get("active_output"))
    name_or_none(".frame", rec.get("frame"))
    sampling = rec.get("emission_sampling")
    cycles = getattr(mat, "cycles", None)
    if sampling is not None and cycles is not None:
        items = [i.identifier for i in cycles.bl_rna.properties["emission_sampling"].enum_items]
        if sampling not in items:
            fail(".emission_sampling", sampling, "must be one of " + ", ".join(items))
    return rec


def record(mat) -> dict | None:
    return parse_record(mat)


def _socket(sockets, identifier: str):
    return next((s for s in sockets if s.identifier == identifier), None)


def stash(mat, reserved_names=()) -> bool:
    """Keep the user's nodes of `mat` (once): unlinked, in a frame, recorded. Returns whether
    a record was made now. Names in `reserved_names` held by a user node are freed (and given
    back by restore())."""
    if STASH_PROP in mat:
        return False
    tree = mat.node_tree
    users = user_nodes(tree)
    sampling = getattr(getattr(mat, "cycles", None), "emission_sampling", None)
    rec = {"nodes": {}, "links": [], "active_output": None, "renamed": {}, "emission_sampling": sampling,
           "frame": None}
    for n in users:
        rec["nodes"][n.name] = {"parent": n.parent.name if n.parent else None, "location": list(n.location)}
        if n.bl_idname == "ShaderNodeOutputMaterial" and n.is_active_output:
            rec["active_output"] = n.name
    for link in tree.links:
        if not (is_gl_node(link.from_node) or is_gl_node(link.to_node)):
            rec["links"].append([link.from_node.name, link.from_socket.identifier, link.to_node.name,
                                 link.to_socket.identifier, bool(link.is_muted)])
    for name in tuple(reserved_names) + (STASH_FRAME,):  # the frame's name is ours too
        n = tree.nodes.get(name)
        if n is not None and not is_gl_node(n):
            n.name = f"{name} (user)"
            rec["renamed"][n.name] = name
    if users:
        for link in list(tree.links):
            if not (is_gl_node(link.from_node) or is_gl_node(link.to_node)):
                tree.links.remove(link)
        frame = tree.nodes.new("NodeFrame")
        frame.name, frame.label = STASH_FRAME, STASH_LABEL
        frame[stored_state.GL_TAG] = FRAME_TAG
        rec["frame"] = frame.name
        for n in users:
            if n.parent is None:
                n.parent = frame  # keeps the node where it is on screen (location becomes relative)
    # rename the recorded nodes to their current names (a reserved one may have moved)
    renamed_back = {orig: cur for cur, orig in rec["renamed"].items()}
    rec["nodes"] = {renamed_back.get(k, k): v for k, v in rec["nodes"].items()}
    rec["links"] = [[renamed_back.get(a, a), b, renamed_back.get(c, c), d, e] for a, b, c, d, e in rec["links"]]
    if rec["active_output"] is not None:
        rec["active_output"] = renamed_back.get(rec["active_output"], rec["active_output"])
    mat[STASH_PROP] = json.dumps(rec)
    return True


def user_bounds(tree):
    """(x_min, y_max) of the user's nodes on screen, or None."""
    pts = [tuple(getattr(n, "location_absolute", n.location)) for n in user_nodes(tree)
           if n.bl_idname != "NodeFrame"]
    if not pts:
        return None
    return min(p[0] for p in pts), max(p[1] for p in pts)


def remove_gl_nodes(mat) -> list:
    """Delete the add-on's nodes (not the stash frame) and their drivers; returns the links
    between them and the user's nodes, as (gl node name, socket name, user node, socket
    identifier, direction) so that a rebuild can restore them."""
    tree = mat.node_tree
    gl = [n for n in tree.nodes if is_gl_node(n) and n.get(stored_state.GL_TAG) == NODE_TAG]
    names = {n.name for n in gl}
    kept = []
    for link in tree.links:
        a, b = link.from_node, link.to_node
        if a.name in names and b.name not in names:
            kept.append(("out", a.name, link.from_socket.name, b.name, link.to_socket.identifier))
        elif b.name in names and a.name not in names:
            kept.append(("in", b.name, link.to_socket.name, a.name, link.from_socket.identifier))
    ad = tree.animation_data
    if ad is not None:
        for fc in list(ad.drivers):
            if any(fc.data_path.startswith(f'nodes["{name}"]') for name in names):
                ad.drivers.remove(fc)
        if not ad.drivers and ad.action is None and not ad.nla_tracks:
            tree.animation_data_clear()
    for n in gl:
        tree.nodes.remove(n)
    return kept


def relink(mat, kept) -> None:
    """Restore links between rebuilt GL nodes and the user's nodes, where both sockets exist."""
    tree = mat.node_tree
    for direction, gl_name, gl_socket, user_name, user_socket in kept:
        g, u = tree.nodes.get(gl_name), tree.nodes.get(user_name)
        if g is None or u is None:
            continue
        if direction == "out":
            src, dst = g.outputs.get(gl_socket), _socket(u.inputs, user_socket)
        else:
            src, dst = _socket(u.outputs, user_socket), g.inputs.get(gl_socket)
        if src is not None and dst is not None:
            tree.links.new(src, dst)


def restore(mat) -> list[str]:
    """Remove the add-on's nodes and give the user's back as they were; returns the names of
    recorded nodes that no longer exist (deleted by the user meanwhile)."""
    tree = mat.node_tree
    rec = parse_record(mat)  # all of it checked before anything changes
    remove_gl_nodes(mat)
    missing = []
    if rec is None:
        return missing
    for name, info in rec["nodes"].items():
        n = tree.nodes.get(name)
        if n is None:
            missing.append(name)
            continue
        parent = tree.nodes.get(info["parent"]) if info.get("parent") else None
        if parent is not None and (parent.bl_idname != "NodeFrame" or parent == n):
            parent = None  # only a frame can hold a node
        if n.parent != parent:
            n.parent = parent
        n.location = info["location"]
    for n in [n for n in tree.nodes if n.get(stored_state.GL_TAG) == FRAME_TAG and n.name == STASH_FRAME]:
        for child in [c for c in tree.nodes if c.parent == n]:  # nodes the user put in the frame since
            child.parent = None
        tree.nodes.remove(n)
    for a, sa, b, sb, muted in rec["links"]:
        na, nb = tree.nodes.get(a), tree.nodes.get(b)
        if na is None or nb is None:
            continue
        src, dst = _socket(na.outputs, sa), _socket(nb.inputs, sb)
        if src is not None and dst is not None:
            link = tree.links.new(src, dst)
            link.is_muted = muted
    if rec["active_output"] and rec["active_output"] in tree.nodes:
        tree.nodes[rec["active_output"]].is_active_output = True
    for current, original in rec["renamed"].items():  # last: the records use the current names
        n = tree.nodes.get(current)
        if n is not None:
            n.name = original
    if rec.get("emission_sampling") is not None and hasattr(mat, "cycles"):
        mat.cycles.emission_sampling = rec["emission_sampling"]
    del mat[STASH_PROP]
    return missing
