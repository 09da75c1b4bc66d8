"""GL_LIGHTING off, lit per pixel: glColor clamped per vertex before it is interpolated.

GL 2.1 §2.14.8 clamps each vertex's colour to [0, 1] before rasterisation, and the rasteriser
interpolates the clamped values; a clamp of the interpolated colour (the per-pixel unlit group's
own) differs wherever a vertex's colour is outside [0, 1] and its neighbours' are not (56.5/255
on a random per-draw scene). So an unlit per-pixel object whose gl_color holds such values gets
a GL modifier storing the clamped colour over gl_color in the evaluated mesh, at the attribute's
own domain (a vertex or a face corner, as GL's vertex): the shader reads the clamped values, the
mesh keeps the artist's, and an edit of the attribute is clamped on the next evaluation. The
evaluated mesh also carries the values as given (gl_color_given), which the exporter writes, so
a scene file's colours come back out as they went in. Objects whose colours are in range get
nothing (the clamp after interpolation is then exact), so such scenes keep their node counts;
the live-update signature carries `needs_clamp` so an edit that takes a colour out of range
recompiles.
"""
from __future__ import annotations

import numpy as np

from .. import stored_state
from . import per_vertex as pv, shear


def needs_clamp(obj) -> bool:
    """Whether the mesh's gl_color (a float colour attribute) has a channel outside [0, 1]."""
    a = getattr(getattr(obj, "data", None), "attributes", None)
    a = a.get(stored_state.ATTR_COLOR) if a is not None else None
    if a is None or a.data_type != "FLOAT_COLOR" or not len(a.data):
        return False
    c = np.empty(len(a.data) * 4, np.float32)
    a.data.foreach_get("color", c)
    return bool(((c < 0.0) | (c > 1.0)).any())


def build_clamp_tree(tree, domain: str, shear_camera=None) -> None:
    """gl_color clamped per vertex (and the values as given kept), then, under a skewed projection
    (`shear_camera`), the shear of shear.py as the last stage, as every GL modifier ends."""
    b = pv._geometry_builder(tree)
    with b.frame("GL_UNLIT_CLAMP", "clamp "):
        colour, _ = pv._named_attribute(b, stored_state.ATTR_COLOR, "FLOAT_COLOR", "colour attribute", "glColor")
        store = b.node("GeometryNodeStoreNamedAttribute", "store clamped colour", f"{stored_state.ATTR_COLOR} clamped",
                       data_type="FLOAT_COLOR", domain=domain)
        store.inputs["Name"].default_value = stored_state.ATTR_COLOR
        given = b.node("GeometryNodeStoreNamedAttribute", "store given colour", stored_state.ATTR_COLOR_GIVEN,
                       data_type="FLOAT_COLOR", domain=domain)
        given.inputs["Name"].default_value = stored_state.ATTR_COLOR_GIVEN
        b.link(b.group_input("Geometry"), given.inputs["Geometry"])
        b.link(colour, b.enabled(given.inputs, "Value"))
        b.link(given.outputs["Geometry"], store.inputs["Geometry"])
        b.link(b.clamp01(colour, name="clamp per vertex", label="clamp [0, 1] per vertex (§2.14.8)"),
               b.enabled(store.inputs, "Value"))
    geometry = store.outputs["Geometry"]
    if shear_camera is not None:
        geometry = shear.append_shear(b, geometry, shear_camera)
    b.group_output("Geometry", geometry)
    b.layout()


def ensure_clamp_modifier(obj, templates: dict | None = None, shear_camera=None) -> bool:
    """The object's GL modifier clamping gl_color per vertex, last in the stack; rebuilt only when
    what it stores changed (`templates`: as for per_vertex.ensure_modifier). Returns whether
    anything changed."""
    domain = obj.data.attributes[stored_state.ATTR_COLOR].domain
    return pv.ensure_plain_modifier(obj, {"clamped_colour": domain}, shear_camera, templates,
                                    lambda tree: build_clamp_tree(tree, domain, shear_camera))
