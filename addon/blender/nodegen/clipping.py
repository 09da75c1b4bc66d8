"""GL's near/far clipping where Blender's camera cannot do it: planes oblique to the view.

GL 2.1 §2.11: a primitive is clipped to −w ≤ z ≤ w in clip coordinates. Clipping changes no
attribute at the points it keeps (clip-space linear interpolation is the perspective-correct
one, §3.5.1), so the image is the unclipped triangles' with every point outside those planes
removed, depth included: behind it, what else GL drew shows. The camera's clip range then
holds GL's whole view volume (space_mapping._volume_depths) and the material shows a
Transparent BSDF where the group's "Clipped" output is 1 (as for GL_CULL_FACE).

(z, w)_clip of a shading point are P's z and w rows applied to it in the render camera's frame:
the camera holds them (gl_clip_z, gl_clip_w, in its own frame, which looks along −Z; Cycles'
camera space looks along +Z, so the rows' z components are negated in the drivers). Only keys
with `clip` (key.py) emit these nodes."""
from __future__ import annotations

from .builder import Builder
from .drivers import drive, prop_var

INPUTS = [("Clip z", "NodeSocketVector"), ("Clip z0", "NodeSocketFloat"),
          ("Clip w", "NodeSocketVector"), ("Clip w0", "NodeSocketFloat")]
OUTPUT = ("Clipped", "NodeSocketFloat")
ROWS = {"z": "gl_clip_z", "w": "gl_clip_w"}


def emit_clipped(b: Builder, position, inp) -> None:
    """The "Clipped" output: 1 where |z_clip| > w_clip (outside GL's near or far plane), else 0."""
    with b.frame("GL_CLIP", "clip "):
        cam = b.transform(position, "POINT", "WORLD", "CAMERA", name="position in camera",
                          label="position (camera)")
        clip = {}
        for row in "zw":
            dot = b.vmath("DOT_PRODUCT", cam, inp(f"Clip {row}"), name=f"{row} row", label=f"{row} row · p")
            clip[row] = b.math("ADD", dot, inp(f"Clip {row}0"), name=f"{row}_clip", label=f"{row}_clip")
        outside = b.math("SUBTRACT", b.math("ABSOLUTE", clip["z"], name="|z|", label="|z_clip|"), clip["w"],
                         name="|z| - w", label="|z_clip| − w_clip")
        b.group_output("Clipped", b.math("GREATER_THAN", outside, 0.0, name="clipped", label="clipped (|z| > w)"))


def drive_inputs(node, cam) -> None:
    """The group node's clip inputs follow the camera's gl_clip_z / gl_clip_w (drivers)."""
    for row, prop in ROWS.items():
        vec = node.inputs[f"Clip {row}"]
        for k in range(3):
            drive(vec, "default_value", k, "-v" if k == 2 else "v", {"v": prop_var(cam, f'["{prop}"][{k}]')})
        drive(node.inputs[f"Clip {row}0"], "default_value", None, "v", {"v": prop_var(cam, f'["{prop}"][3]')})
