"""glPushAttrib / glPopAttrib (GL 2.1 §6.1.14): the groups of state an import needs saved and
restored (current, lighting, polygon, transform, viewport, eval, depth, colour buffer, enables).
A mixin of machine.Machine."""
from __future__ import annotations

import copy

ATTRIB_GROUPS = {  # glPushAttrib bits -> the parts of the state they save (§6.1.14, Table 6.x)
    "GL_CURRENT_BIT": ("color", "normal"), "GL_LIGHTING_BIT": ("lights", "touched", "model", "material",
                                                               "material_version", "cm_face", "cm_mode",
                                                               "shade_model", "cm_fresh"),
    "GL_POLYGON_BIT": ("front_face", "cull_mode", "poly_mode"), "GL_TRANSFORM_BIT": ("matrix_mode",),
    "GL_VIEWPORT_BIT": ("viewport",), "GL_EVAL_BIT": ("maps1", "maps2", "grid1", "grid2"),
    "GL_DEPTH_BUFFER_BIT": ("depth",), "GL_COLOR_BUFFER_BIT": ("clear_color",)}
ATTRIB_CAPS = {"GL_LIGHTING_BIT": lambda c: c in ("GL_LIGHTING", "GL_COLOR_MATERIAL") or c.startswith("GL_LIGHT"),
               "GL_POLYGON_BIT": lambda c: c in ("GL_CULL_FACE", "GL_POLYGON_SMOOTH", "GL_POLYGON_STIPPLE")
               or c.startswith("GL_POLYGON_OFFSET"),
               "GL_TRANSFORM_BIT": lambda c: c in ("GL_NORMALIZE", "GL_RESCALE_NORMAL") or c.startswith("GL_CLIP_PLANE"),
               "GL_EVAL_BIT": lambda c: c.startswith(("GL_MAP1", "GL_MAP2")) or c == "GL_AUTO_NORMAL",
               "GL_DEPTH_BUFFER_BIT": lambda c: c == "GL_DEPTH_TEST",
               "GL_COLOR_BUFFER_BIT": lambda c: c in ("GL_BLEND", "GL_ALPHA_TEST", "GL_COLOR_LOGIC_OP", "GL_DITHER"),
               "GL_FOG_BIT": lambda c: c == "GL_FOG",
               "GL_TEXTURE_BIT": lambda c: c.startswith("GL_TEXTURE"),
               "GL_SCISSOR_BIT": lambda c: c == "GL_SCISSOR_TEST",
               "GL_STENCIL_BUFFER_BIT": lambda c: c == "GL_STENCIL_TEST",
               "GL_ENABLE_BIT": lambda c: True}


class AttribCalls:
    def _glPushAttrib(self, call):
        mask = call.arg(0)
        mask = mask if isinstance(mask, tuple) else (mask,)
        if "GL_ALL_ATTRIB_BITS" in mask or mask == (0xFFFFFFFF,):
            mask = tuple(ATTRIB_CAPS) + tuple(ATTRIB_GROUPS)
        saved = {}
        for bit in mask:
            for attr in ATTRIB_GROUPS.get(bit, ()):
                saved[attr] = self._get(attr)
        caps = [ATTRIB_CAPS[b] for b in mask if b in ATTRIB_CAPS]
        self.attrib_stack.append((saved, caps, set(self.enabled)))

    def _glPopAttrib(self, call):
        if not self.attrib_stack:
            return
        saved, caps, enabled = self.attrib_stack.pop()
        for attr, value in saved.items():
            self._set(attr, value)
        for cap in set(self.enabled) | enabled:
            if any(f(cap) for f in caps):
                (self.enabled.add if cap in enabled else self.enabled.discard)(cap)

    _LT = ("color", "normal", "lights", "touched", "model", "material", "material_version", "cm_face", "cm_mode",
           "shade_model")

    def _get(self, attr):
        if attr in self._LT:
            return copy.copy(getattr(self.lt, attr))
        if attr == "matrix_mode":
            return self.mx.mode
        return copy.copy(getattr(self, attr))

    def _set(self, attr, value):
        if attr in self._LT:
            setattr(self.lt, attr, value)
        elif attr == "matrix_mode":
            self.mx.mode = value
        else:
            setattr(self, attr, value)

