"""Drivers with simple expressions: how GL values reach node sockets without Python.

A driver whose expression is "simple" is evaluated by Blender itself, so a saved .blend renders
identically with the add-on unregistered and with scripts disabled. Variables read custom
properties (SINGLE_PROP) or world transforms (TRANSFORMS, so parents and constraints count).

Drivers read the depsgraph's evaluated copies of their targets, not the IDs Python writes to.
A copy made before a GL value was written lacks it unless the ID was tagged since, and a driver
that fails once (a property it cannot resolve) is flagged invalid and skipped by Blender from
then on, until the driver is edited or the file is read again. So every driver made here tags
its targets, and revive() clears the flag of our drivers whose targets resolve again.
"""
from __future__ import annotations

def prop_var(idblock, path: str):
    return ("SINGLE_PROP", idblock, path)


def transform_var(obj, channel: str):
    return ("TRANSFORMS", obj, channel)


def drive(owner, prop: str, index, expression: str, variables: dict) -> None:
    """A driver with a simple expression (evaluated without Python, so a saved file renders
    identically without the add-on and with scripts disabled)."""
    fcurve = owner.driver_add(prop) if index is None else owner.driver_add(prop, index)
    # a new driver's F-curve maps its value through keys (0, 0) and (1, 1), which snaps values
    # within ~1e-4 of a key (an attenuation of 1e-5 became 0): without keys the map is exact
    while fcurve.keyframe_points:
        fcurve.keyframe_points.remove(fcurve.keyframe_points[0], fast=True)
    d = fcurve.driver
    d.type = "SCRIPTED"
    for name, (kind, idblock, what) in variables.items():
        v = d.variables.new()
        v.name, v.type = name, kind
        t = v.targets[0]
        if kind == "SINGLE_PROP":
            t.id_type = idblock.id_type
            t.id = idblock
            t.data_path = what
        else:
            t.id = idblock
            t.transform_type = what
            t.transform_space = "WORLD_SPACE"
            t.rotation_mode = "QUATERNION"
    d.expression = expression
    for _kind, idblock, _what in variables.values():
        idblock.update_tag()  # its evaluated copy gets what was written to it since it was last evaluated
    if not d.is_simple_expression:
        raise RuntimeError(f"driver {expression!r} is not a simple expression")


def _resolves(var) -> bool:
    t = var.targets[0]
    if t.id is None:
        return False
    if var.type != "SINGLE_PROP":
        return True
    try:
        t.id.path_resolve(t.data_path)
    except ValueError:
        return False
    return True


def revive(idblock) -> int:
    """Clear Blender's 'invalid' flag on the drivers of `idblock` (a tree of ours) whose every
    target resolves now, e.g. after a GL value deleted in the Custom Properties panel is back,
    and tag their targets so that the next evaluation reads them. Returns how many."""
    ad = idblock.animation_data
    revived = 0
    for fc in (ad.drivers if ad else ()):
        d = fc.driver
        if d.is_valid and fc.is_valid:
            continue
        if all(_resolves(v) for v in d.variables):
            d.is_valid = fc.is_valid = True
            for v in d.variables:
                v.targets[0].id.update_tag()
            revived += 1
    if revived:
        idblock.update_tag()
    return revived


def quat_vars(obj) -> dict:
    return {q: transform_var(obj, f"ROT_{q.upper()}") for q in ("w", "x", "y", "z")}


# R(q) · (dx, dy, dz), q = (w, x, y, z) unit: one row of the rotation matrix per component
ROT_ROWS = (
    ("(1 - 2*(y*y + z*z))", "2*(x*y - w*z)", "2*(x*z + w*y)"),
    ("2*(x*y + w*z)", "(1 - 2*(x*x + z*z))", "2*(y*z - w*x)"),
    ("2*(x*z - w*y)", "2*(y*z + w*x)", "(1 - 2*(x*x + y*y))"),
)
LEN_D = "max(sqrt(dx*dx + dy*dy + dz*dz), 1e-30)"
COS_CUTOFF = "(0 if c == 90 else cos(radians(c)))"  # cos 90° exactly 0, as the reference


def driven_nodes(b):
    """A rig's three kinds of driven node: a colour from a colour property, a value and an XYZ from
    simple-expression drivers (a value without an expression holds a constant). Colours are XYZ
    too: RGB nodes clamp negative values to 0, and GL's colours may be negative. The same nodes
    exist in shader and geometry trees."""

    def rgb(name, idblock, prop):
        node = b.combine(name=name, label=f"{name} (RGB)")
        for k in range(3):
            drive(node.inputs[k], "default_value", None, "v",
                  {"v": prop_var(idblock, f'["{prop}"][{k}]')})
        return node

    def value(name, expression=None, variables=None, constant=0.0):
        node = b.node("ShaderNodeValue", name, name)
        if expression is None:
            node.outputs[0].default_value = constant
        else:
            drive(node.outputs[0], "default_value", None, expression, variables)
        return node

    def vector(name, expressions, variables):
        node = b.combine(name=name, label=name)
        for k, expr in enumerate(expressions):
            drive(node.inputs[k], "default_value", None, expr, variables)
        return node

    return rgb, value, vector


def drive_material_inputs(node, mat, sockets) -> None:
    """The group node's material inputs follow the material's custom properties (drivers)."""
    from .equation import COLOUR  # here: equation → clipping → drivers would be circular at import
    for name, kind, prop in sockets:
        sock = node.inputs[name]
        if kind == COLOUR:
            for k in range(3):
                drive(sock, "default_value", k, "v", {"v": prop_var(mat, f'["{prop}"][{k}]')})
        else:  # the shininess; never negative: no 0 to a negative power
            drive(sock, "default_value", None, "max(v, 0)", {"v": prop_var(mat, f'["{prop}"]')})


def eye_vars(cam, prop: str) -> dict:
    """Driver variables for a camera's gl_eye_position / gl_eye_axis (x, y, z)."""
    letter = "p" if prop == "gl_eye_position" else "a"
    return {f"{letter}{c}": prop_var(cam, f'["{prop}"][{k}]') for k, c in enumerate("xyz")}


def rotated(letter: str) -> list[str]:
    """R(q)·(lx, ly, lz) for the variables of eye_vars, one expression per component."""
    return [" + ".join(f"{row[k]}*{letter}{c}" for k, c in enumerate("xyz")) for row in ROT_ROWS]


def camera_eye(b, vector, cam, local_viewer: bool):
    """The GL eye in world space for shader trees, node-native (Vector Transform, camera → world
    of the render camera; Cycles' camera space looks along +Z, the object's frame along −Z):
    the local viewer's position, or the infinite viewer's +Z axis."""
    if local_viewer:
        if cam is not None and "gl_eye_position" in cam:
            local = vector("eye in camera", ["px", "py", "-pz"], eye_vars(cam, "gl_eye_position"))
        else:
            offset = b.node("ShaderNodeValue", "eye offset", "eye offset")
            if cam is not None and "gl_eye_offset" in cam:
                drive(offset.outputs[0], "default_value", None, "v", {"v": prop_var(cam, '["gl_eye_offset"]')})
            else:
                offset.outputs[0].default_value = 0.0
            local = b.combine(0.0, 0.0, offset, name="eye in camera")
        return b.transform(local, "POINT", "CAMERA", "WORLD", name="eye", label="GL eye (world)")
    # GL's (0, 0, 1) in eye space
    local = vector("eye axis in camera", ["ax", "ay", "-az"], eye_vars(cam, "gl_eye_axis")) \
        if cam is not None and "gl_eye_axis" in cam else (0.0, 0.0, -1.0)
    return b.transform(local, "VECTOR", "CAMERA", "WORLD", name="eye axis", label="eye +Z (world)")
