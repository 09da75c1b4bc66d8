"""A skewed projection (its image x and y axes not perpendicular), which no Blender camera has.

The projection's rows x, y, w are K'·H·Q (space_mapping.projection_camera): Q the camera's
orientation, K' a skew-free glFrustum/glOrtho box (the camera) and H: x += shear·y in the
camera's frame. H fixes the camera's origin and z axis, so applying it to the objects' geometry
after GL's lighting gives GL's window coordinates (x, y from K'·H·Q) and, H being linear, the
same perspective-correct interpolation, depth order along each line of sight and window
winding. Lighting must see the unsheared scene: the objects' transforms, the lights and the eye
stay unsheared, the GL modifier lights the vertices before this last stage (per vertex), and
per pixel the lighting group reads the vertex's unsheared position stored here (gl_position)
instead of the shading point's, its normals coming from gl_normal and the unsheared transform.

In object space the stage is x ← M⁻¹·C·H·C⁻¹·M·x with M the object's and C the camera's world
matrix (both live: moving the camera or the object re-shears), H's shear driven from the
camera's gl_shear."""
from __future__ import annotations

from .. import stored_state
from .builder import Builder
from .drivers import drive, prop_var

ATTR_POSITION = stored_state.ATTR_POSITION  # POINT FLOAT_VECTOR: the vertex before the shear (object space)


def _multiply(b: Builder, first, second, name: str):
    n = b.node("FunctionNodeMatrixMultiply", name, name)
    b.link(first, n.inputs[0])
    b.link(second, n.inputs[1])
    return n.outputs[0]


def _invert(b: Builder, matrix, name: str):
    n = b.node("FunctionNodeInvertMatrix", name, name)
    b.link(matrix, n.inputs[0])
    return n.outputs[0]


def append_shear(b: Builder, geometry, camera):
    """The geometry with gl_position stored, then sheared (module docstring)."""
    with b.frame("GL_SKEW", "skew "):
        store = b.node("GeometryNodeStoreNamedAttribute", "store unsheared position", ATTR_POSITION,
                       data_type="FLOAT_VECTOR", domain="POINT")
        store.inputs["Name"].default_value = ATTR_POSITION
        b.link(geometry, store.inputs["Geometry"])
        position = b.node("GeometryNodeInputPosition", "position", "position").outputs[0]
        b.link(position, b.enabled(store.inputs, "Value"))
        m = b.node("GeometryNodeObjectInfo", "self", "M (this object)", transform_space="ORIGINAL")
        b.link(b.node("GeometryNodeSelfObject", "self object", "self object").outputs[0], m.inputs["Object"])
        c = b.node("GeometryNodeObjectInfo", "camera", "C (the camera)", transform_space="ORIGINAL")
        c.inputs["Object"].default_value = camera
        h = b.node("FunctionNodeCombineMatrix", "H", "H: x += shear·y")
        for col in range(4):
            for row in range(4):
                h.inputs[f"Column {col + 1} Row {row + 1}"].default_value = 1.0 if row == col else 0.0
        drive(h.inputs["Column 2 Row 1"], "default_value", None, "v", {"v": prop_var(camera, '["gl_shear"]')})
        world = _multiply(b, _multiply(b, c.outputs["Transform"], h.outputs[0], "C H"),
                          _invert(b, c.outputs["Transform"], "C^-1"), "C H C^-1")
        local = _multiply(b, _multiply(b, _invert(b, m.outputs["Transform"], "M^-1"), world, "M^-1 S"),
                          m.outputs["Transform"], "M^-1 S M")
        moved = b.node("FunctionNodeTransformPoint", "sheared", "sheared position")
        b.link(position, moved.inputs["Vector"])
        b.link(local, moved.inputs["Transform"])
        setp = b.node("GeometryNodeSetPosition", "shear", "shear the geometry")
        b.link(store.outputs["Geometry"], setp.inputs["Geometry"])
        b.link(moved.outputs[0], setp.inputs["Position"])
    return setp.outputs["Geometry"]


def scene_shear(scene) -> float:
    """The scene camera's gl_shear (0: no skew)."""
    return stored_state.read_shear(scene.camera)
