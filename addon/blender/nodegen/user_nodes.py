"""A user's own nodes on a GL material are never destroyed: they are kept, and given back.

The first time the compiler wires a material (Apply), every node that is not the add-on's own
is kept where it is, parented to a frame labelled 'Original nodes (GL Lighting)', and its links
are removed (so nothing of it reaches the render). What is needed to restore it exactly is
recorded on the material as JSON (custom property `gl_original_nodes`): each node's parent and
location, every link between the user's nodes (socket identifiers, muted state, in order), the
active Material Output, names the add-on had to take, and the material's Cycles emission
sampling (the compiler turns it off). Remove (restore()) deletes the add-on's nodes and drivers
and puts all of that back, so the tree compares equal node by node and link by link.

The add-on's own nodes carry the custom property gl_lighting = "node"; the frame carries
gl_lighting = "stash". Nodes the user adds to a GL material after Apply are left alone.
"""
from __future__ import annotations

import json

from .. import stored_state

STASH_PROP = "gl_original_nodes"
STASH_FRAME = "GL original nodes"
STASH_LABEL = "Original nodes (GL Lighting)"
NODE_TAG = "node"
FRAME_TAG = "stash"


def is_gl_node(node) -> bool:
    return node.get(stored_state.GL_TAG) in (NODE_TAG, FRAME_TAG)


def user_nodes(tree) -> list:
    return [n for n in tree.nodes if not is_gl_node(n)]


def record(mat) -> dict | None:
    text = mat.get(STASH_PROP)
    return json.loads(text) if text else None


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
    for name in reserved_names:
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
    gl = [n for n in tree.nodes if n.get(stored_state.GL_TAG) == NODE_TAG]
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
    remove_gl_nodes(mat)
    rec = record(mat)
    missing = []
    if rec is None:
        return missing
    for name, info in rec["nodes"].items():
        n = tree.nodes.get(name)
        if n is None:
            missing.append(name)
            continue
        parent = tree.nodes.get(info["parent"]) if info["parent"] else None
        if n.parent != parent:
            n.parent = parent
        n.location = info["location"]
    for n in [n for n in tree.nodes if n.get(stored_state.GL_TAG) == FRAME_TAG]:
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
