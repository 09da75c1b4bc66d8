"""A small fluent builder for shader node trees: add math nodes, link sockets, frame and lay out.

    b = Builder(tree)
    with b.frame("GL_LIGHT0", "L0 "):
        ndl = b.vmath("DOT_PRODUCT", n, vp, name="n.VP", label="n·VP̂")
        lit = b.math("GREATER_THAN", ndl, 0.0, name="f")
    b.layout()

Every value argument is either a socket (linked), a node (its first output is linked) or a
constant (written to the input's default_value). Each helper returns the output socket.
"""
from __future__ import annotations

from contextlib import contextmanager

import bpy

NodeSocket = bpy.types.NodeSocket

# Vector Math operations whose result is the "Value" output, not "Vector"
_VMATH_SCALAR = {"DOT_PRODUCT", "LENGTH", "DISTANCE"}
_LAYOUT = [True]


@contextmanager
def without_layout():
    """Trees built inside are not laid out (layout() does nothing) and get none of what only the
    node editor shows: no frames, no labels. For a headless check, whose file nobody opens. A
    node's location, label or frame changes nothing Blender evaluates, and each one set costs a
    node tree update (0.15-0.5 ms here: the locations about a sixth of a compile, the labels and
    frames about a quarter of what is left)."""
    before = _LAYOUT[0]
    _LAYOUT[0] = False
    try:
        yield
    finally:
        _LAYOUT[0] = before


def layout_enabled() -> bool:
    """False inside without_layout()."""
    return _LAYOUT[0]


def has_outputs(tree, outputs) -> bool:
    """Is the tree's interface exactly these outputs ((name, socket type) pairs), and no input?"""
    items = [i for i in tree.interface.items_tree if i.item_type == "SOCKET"]
    return all(i.in_out == "OUTPUT" for i in items) and [(i.name, i.socket_type) for i in items] == list(outputs)


class Builder:
    def __init__(self, tree, x_step: float = 220.0, y_gap: float = 30.0, names_looked_up: bool = True):
        """names_looked_up=False: nothing finds this tree's nodes by name (a state key's group: no
        drivers, no lookups), so without_layout() leaves them Blender's own names. Each name set
        is a rename, as costly as the node's creation (0.19 ms a node in a 80-node tree)."""
        self.tree = tree
        self.names_looked_up = names_looked_up
        self.x_step, self.y_gap = x_step, y_gap
        self._frame = None
        self._prefix = ""
        self._group_in = None
        self._group_out = None
        self.frames = []
        self.created = []  # nodes made by node(), in order

    # --- nodes and links ------------------------------------------------------------------
    def node(self, idname: str, name: str | None = None, label: str | None = None, **props):
        node = self.tree.nodes.new(idname)
        if name and (self.names_looked_up or _LAYOUT[0]):
            node.name = self._prefix + name
        if label and _LAYOUT[0]:
            node.label = label
        for key, value in props.items():
            # a plain value already there is not set again: each set is a node tree update
            if not (isinstance(value, (str, bool, int)) and getattr(node, key) == value):
                setattr(node, key, value)
        if self._frame is not None:
            node.parent = self._frame
        self.created.append(node)
        return node

    def link(self, src, dst: NodeSocket) -> None:
        if isinstance(src, bpy.types.Node):
            src = next(s for s in src.outputs if s.enabled)
        self.tree.links.new(src, dst)

    def feed(self, dst: NodeSocket, value) -> None:
        """Link a socket/node into dst, or write a constant to its default value."""
        if value is None:
            return
        if isinstance(value, (NodeSocket, bpy.types.Node)):
            self.link(value, dst)
        elif isinstance(value, (tuple, list)) and len(dst.default_value) != len(value):
            dst.default_value = tuple(value) + (1.0,) * (len(dst.default_value) - len(value))
        elif not (isinstance(value, (int, float)) and dst.default_value == value):  # one update less
            dst.default_value = value

    @staticmethod
    def _by_id(sockets, identifier: str):
        return next(s for s in sockets if s.identifier == identifier)

    @staticmethod
    def enabled(sockets, name: str):
        """The enabled socket called `name`: nodes with a data type (Named Attribute, Store Named
        Attribute, Evaluate at Index) keep a hidden socket of that name per type."""
        return next(s for s in sockets if s.name == name and s.enabled)

    # --- arithmetic -------------------------------------------------------------------------
    def math(self, op: str, a, b=None, c=None, *, clamp: bool = False, name=None, label=None) -> NodeSocket:
        n = self.node("ShaderNodeMath", name, label, operation=op, use_clamp=clamp)
        for sock, v in zip(n.inputs, (a, b, c)):
            self.feed(sock, v)
        return n.outputs[0]

    def vmath(self, op: str, a, b=None, c=None, *, scale=None, name=None, label=None) -> NodeSocket:
        n = self.node("ShaderNodeVectorMath", name, label, operation=op)
        for sock, v in zip(n.inputs[:3], (a, b, c)):
            self.feed(sock, v)
        if scale is not None:
            self.feed(n.inputs["Scale"], scale)
        return n.outputs["Value" if op in _VMATH_SCALAR else "Vector"]

    def scale(self, vector, factor, *, name=None, label=None) -> NodeSocket:
        return self.vmath("SCALE", vector, scale=factor, name=name, label=label)

    def mix(self, data_type: str, a, b, factor, *, clamp_result: bool = False, name=None, label=None) -> NodeSocket:
        """ShaderNodeMix: (1 − f)·a + f·b, exactly a at f = 0 and b at f = 1."""
        n = self.node("ShaderNodeMix", name, label, data_type=data_type, clamp_result=clamp_result)
        suffix = {"FLOAT": "Float", "VECTOR": "Vector", "RGBA": "Color"}[data_type]
        self.feed(self._by_id(n.inputs, "Factor_Float"), factor)
        self.feed(self._by_id(n.inputs, f"A_{suffix}"), a)
        self.feed(self._by_id(n.inputs, f"B_{suffix}"), b)
        return self._by_id(n.outputs, f"Result_{suffix}")

    def clamp(self, value, lo, hi, *, name=None, label=None) -> NodeSocket:
        """min(max(value, lo), hi): one Clamp node (MINMAX)."""
        n = self.node("ShaderNodeClamp", name, label, clamp_type="MINMAX")
        for sock, v in zip(n.inputs, (value, lo, hi)):
            self.feed(sock, v)
        return n.outputs[0]

    def clamp01(self, colour, *, name=None, label="clamp [0, 1]") -> NodeSocket:
        """Each channel clamped to [0, 1] (a Mix at factor 0 with a clamped result)."""
        return self.mix("RGBA", colour, (0.0, 0.0, 0.0, 1.0), 0.0, clamp_result=True, name=name, label=label)

    def combine(self, x=0.0, y=0.0, z=0.0, *, name=None, label=None):
        n = self.node("ShaderNodeCombineXYZ", name, label)
        for sock, v in zip(n.inputs, (x, y, z)):
            self.feed(sock, v)
        return n

    def separate(self, vector, *, name=None, label=None):
        n = self.node("ShaderNodeSeparateXYZ", name, label)
        self.feed(n.inputs[0], vector)
        return n.outputs

    def transform(self, vector, kind: str, src: str, dst: str, *, name=None, label=None) -> NodeSocket:
        n = self.node("ShaderNodeVectorTransform", name, label, vector_type=kind, convert_from=src, convert_to=dst)
        self.feed(n.inputs[0], vector)
        return n.outputs[0]

    # --- group interface --------------------------------------------------------------------
    def add_input(self, name: str, socket_type: str, default=None, panel=None, description: str = "",
                  min_value=None, max_value=None):
        item = self.tree.interface.new_socket(name, description=description, in_out="INPUT",
                                              socket_type=socket_type, parent=panel)
        if default is not None:
            item.default_value = default
        if min_value is not None:
            item.min_value = min_value
        if max_value is not None:
            item.max_value = max_value
        return item

    def add_output(self, name: str, socket_type: str, description: str = ""):
        return self.tree.interface.new_socket(name, description=description, in_out="OUTPUT", socket_type=socket_type)

    def declare_outputs(self, outputs) -> bool:
        """The tree's outputs are exactly `outputs` ((name, socket type) pairs). An interface that
        is already so is kept: clearing it drops every link from the group nodes that use this
        tree, in every tree using it. Returns whether the interface changed."""
        if has_outputs(self.tree, outputs):
            return False
        self.tree.interface.clear()
        for name, kind in outputs:
            self.add_output(name, kind)
        return True

    def panel(self, name: str):
        return self.tree.interface.new_panel(name)

    def group_input(self, name: str) -> NodeSocket:
        if self._group_in is None:
            self._group_in = self.tree.nodes.new("NodeGroupInput")
        return self._group_in.outputs[name]

    def group_output(self, name: str, value) -> None:
        if self._group_out is None:
            self._group_out = self.tree.nodes.new("NodeGroupOutput")
        self.feed(self._group_out.inputs[name], value)

    # --- frames and layout ------------------------------------------------------------------
    @contextmanager
    def frame(self, label: str, prefix: str = ""):
        """Nodes made inside are parented to a frame labelled `label`, named with `prefix`
        (without_layout: named alone, no frame: None is yielded)."""
        outer, outer_prefix = self._frame, self._prefix
        if not _LAYOUT[0]:
            self._prefix = outer_prefix + prefix
            try:
                yield None
            finally:
                self._prefix = outer_prefix
            return
        frame = self.tree.nodes.new("NodeFrame")
        frame.name = frame.label = label
        frame.label_size = 16
        self.frames.append(frame)
        self._frame, self._prefix = frame, outer_prefix + prefix
        try:
            yield frame
        finally:
            self._frame, self._prefix = outer, outer_prefix

    def layout(self, nodes=None, origin=(0.0, 0.0)) -> None:
        """Left to right by link depth (the group input first, the output last); each frame is a
        horizontal band of its own, stacked top to bottom in creation order, so frames never
        overlap and data flows rightwards inside and across them. `nodes` restricts the layout
        to those nodes (default: the whole tree); `origin` is the top-left corner."""
        if not _LAYOUT[0]:
            return
        source = self.tree.nodes if nodes is None else nodes
        nodes = [n for n in source if n.bl_idname != "NodeFrame"]
        gin, gout = self._group_in, self._group_out
        depth = {n.name: 0 for n in nodes}
        incoming = {n.name: [] for n in nodes}
        for link in self.tree.links:
            if link.to_node.name not in incoming or link.from_node.name not in depth:
                continue
            if gin is None or link.from_node.name != gin.name:
                incoming[link.to_node.name].append(link.from_node.name)
        for _ in range(len(nodes)):  # longest path; trees here are DAGs
            changed = False
            for n in nodes:
                d = max((depth[s] + 1 for s in incoming[n.name]), default=0)
                if d != depth[n.name]:
                    depth[n.name], changed = d, True
            if not changed:
                break
        bands: dict[str, list] = {f.name: [] for f in self.frames}
        bands[""] = []
        for n in nodes:
            if n in (gin, gout):
                continue
            bands.setdefault(n.parent.name if n.parent else "", []).append(n)
        x0, y0 = origin
        last = max(depth.values(), default=0)
        for members in bands.values():
            if not members:
                continue
            columns: dict[int, float] = {}
            for n in members:  # creation order
                col = depth[n.name]
                y = columns.get(col, y0)
                _set_location(n, (x0 + col * self.x_step, y))
                columns[col] = y - _height(n) - self.y_gap
            y0 = min(columns.values()) - 3 * self.y_gap
        if gin is not None:
            _set_location(gin, (x0 - self.x_step, origin[1]))
        if gout is not None:
            _set_location(gout, (x0 + (last + 1) * self.x_step, origin[1]))


def _height(node) -> float:
    visible = sum(1 for s in node.inputs if s.enabled and not s.hide) + sum(1 for s in node.outputs if s.enabled)
    return 60.0 + 22.0 * visible


def _set_location(node, xy) -> None:
    if hasattr(node, "location_absolute"):
        node.location_absolute = xy
    else:  # before Blender 4.4 a framed node's location is relative to its frame
        x, y = xy
        p = node.parent
        while p is not None:
            x, y = x - p.location.x, y - p.location.y
            p = p.parent
        node.location = (x, y)


def count_nodes(tree, frame_label: str | None = None) -> dict[str, int]:
    """Node counts by bl_idname (frames excluded), optionally only inside one frame."""
    counts: dict[str, int] = {}
    for n in tree.nodes:
        if n.bl_idname == "NodeFrame":
            continue
        if frame_label is not None and (n.parent is None or n.parent.label != frame_label):
            continue
        counts[n.bl_idname] = counts.get(n.bl_idname, 0) + 1
    return counts


# nodes whose value varies over a shading point; Cycles folds every other node whose inputs are all
# constant (the group's inputs are: rig outputs and material values come from drivers)
PER_POINT_SOURCES = {"ShaderNodeNewGeometry", "ShaderNodeAttribute", "ShaderNodeVectorTransform",
                     "ShaderNodeTexCoord", "ShaderNodeObjectInfo"}


def per_point_nodes(tree) -> int:
    """How many of a lighting group's nodes run per shading point: the sources above and every
    node fed by one (the group's inputs taken as constants, frames and group I/O not counted)."""
    fed: dict = {}

    def varies(node) -> bool:
        if node.name not in fed:
            fed[node.name] = False  # no cycles in a shader tree; guards the recursion anyway
            fed[node.name] = node.bl_idname in PER_POINT_SOURCES or any(
                varies(link.from_node) for sock in node.inputs for link in sock.links)
        return fed[node.name]

    return sum(1 for n in tree.nodes if n.bl_idname not in ("NodeFrame", "NodeGroupInput", "NodeGroupOutput")
               and varies(n))
