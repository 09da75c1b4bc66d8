"""The state key: the STRUCTURE of a GL lighting setup as booleans and enums, nothing numeric.

One node group is compiled per key and shared by every material with that key; numbers
(colours, exponents, attenuation factors, positions, directions) are never part of it, so
editing them never rebuilds a tree. The fields follow Mesa's ffvertex_prog.c state key and
are canonicalised as gl4es's fpe_ReleventState does: disabled lights are dropped, and a field
that cannot change the result is reset to its default (lighting off keeps only the method;
attenuation is meaningless for directional lights; the back shininess only matters two-sided;
with no light at all only the emission, ambient and two-sidedness remain).

bpy-free, so it is testable and usable (reports) without Blender.
"""
from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, replace
from functools import lru_cache

from ...core import state as st

METHODS = ("pixel", "smooth", "flat")  # per pixel (a labelled deviation); GL_SMOOTH; GL_FLAT
KEY_PROP = "gl_state_key"  # on a compiled group (and material): the canonical key text
NORMAL_SOURCES = ("gl", "blender")
CULL_FACES = ("front", "back", "front_and_back")


@dataclass(frozen=True, order=True)
class LightKey:
    index: int
    directional: bool = False  # GL_POSITION w = 0
    spot: bool = False  # GL_SPOT_CUTOFF != 180
    attenuated: bool = False  # (k0, k1, k2) != (1, 0, 0); positional lights only

    def code(self) -> str:
        return f"L{self.index}" + ("d" if self.directional else "p") + ("s" if self.spot else "") + \
            ("a" if self.attenuated else "")


_CM_FACE = {"front": "f", "back": "b", "front_and_back": "fb"}
_CM_MODE = {"emission": "e", "ambient": "a", "diffuse": "d", "specular": "s", "ambient_and_diffuse": "ad"}


@dataclass(frozen=True)
class StateKey:
    method: str = "pixel"
    lighting: bool = True
    lights: tuple[LightKey, ...] = ()
    local_viewer: bool = False
    two_side: bool = False
    separate_specular: bool = False
    front_shininess_zero: bool = False
    back_shininess_zero: bool = False
    normal_mode: str = "none"
    normal_source: str = "gl"  # gl = the scene's normals (mesh attribute); blender = Blender's Normal
    # glColorMaterial(face, mode) while GL_COLOR_MATERIAL is enabled; "" = disabled
    color_material_face: str = ""
    color_material_mode: str = ""
    # glFrontFace(GL_CW), per pixel only (per vertex the object's tree is told, per_vertex.py):
    # which window winding is GL's front face; it matters only where the back face is lit apart
    front_cw: bool = False
    # GL_CULL_FACE with glCullFace per pixel only ("" = disabled): the group's "Culled" output is 1
    # on the faces GL culls, which the material shows as a Transparent BSDF (they write nothing)
    cull: str = ""
    # the projection's near/far planes are oblique to the view and cut an object (the camera holds
    # gl_clip_z/w): the group's "Clipped" output is 1 where |z_clip| > w_clip, which the material shows
    # as a Transparent BSDF (GL clipped the point away; what lies behind shows). A scene's keys
    # have it only when its projection needs it, so ordinary scenes get no extra nodes.
    clip: bool = False
    # per pixel, a skewed projection (nodegen/shear.py): the geometry is sheared after lighting, so
    # the group lights the vertex's unsheared position (gl_position) instead of the shading point's
    shear: bool = False
    # per pixel, glMaterial per vertex (pixel_variants.py): some material inputs come from mesh
    # attributes, per pixel, so the group does not multiply the material into each light's colours
    # (equation.premultiplies); only where that would change the tree
    vertex_material: bool = False

    def __post_init__(self):
        st.check_choice("method", self.method, METHODS)
        st.check_choice("normal_mode", self.normal_mode, st.NORMAL_MODES)
        st.check_choice("normal_source", self.normal_source, NORMAL_SOURCES)
        if self.cull:
            st.check_choice("cull", self.cull, CULL_FACES)
        if self.color_material_face or self.color_material_mode:
            st.check_choice("color_material_face", self.color_material_face, st.FACES)
            st.check_choice("color_material_mode", self.color_material_mode, st.COLOR_MATERIAL_MODES)

    @property
    def color_material(self) -> st.ColorMaterial:
        if not self.color_material_face:
            return st.ColorMaterial()
        return st.ColorMaterial(True, self.color_material_face, self.color_material_mode)

    def tracks(self, face: str, channel: str) -> bool:
        """Does the current colour (glColor) replace this face's material channel?"""
        return self.lighting and self.color_material.tracks(face, channel)

    def _canonical_color_material(self) -> tuple[str, str]:
        """Only what can change the image: one-sided lighting shows the front material only
        (so GL_BACK tracks nothing and GL_FRONT_AND_BACK is GL_FRONT); with no light only the
        emission and ambient channels are used."""
        face, mode = self.color_material_face, self.color_material_mode
        if not face:
            return "", ""
        if not self.two_side:
            if face == "back":
                return "", ""
            face = "front"
        if not self.lights:
            if mode in ("diffuse", "specular"):
                return "", ""
            if mode == "ambient_and_diffuse":
                mode = "ambient"
        return face, mode

    def canonical(self) -> "StateKey":
        """The key with what cannot change the image left at its defaults (computed once per
        distinct key: a compile asks for it several times per object)."""
        return _canonical(self)

    def _canonical(self) -> "StateKey":
        facing = self.cull in ("front", "back")  # which faces are GL's front matters for culling them
        if not self.lighting:
            return StateKey(method=self.method, lighting=False, cull=self.cull, front_cw=self.front_cw and facing,
                            clip=self.clip)
        lights = tuple(sorted(replace(l, attenuated=l.attenuated and not l.directional) for l in self.lights))
        k = replace(self, lights=lights, back_shininess_zero=self.back_shininess_zero and self.two_side)
        face, mode = k._canonical_color_material()
        k = replace(k, color_material_face=face, color_material_mode=mode, front_cw=self.front_cw and (self.two_side or facing))
        if not lights:  # e + a_cm·a_cs only: no normal, no viewer, no specular
            k = replace(k, local_viewer=False, separate_specular=False, front_shininess_zero=False,
                        back_shininess_zero=False, normal_mode="none", normal_source="gl", shear=False)
        if k.method != "pixel":  # per vertex the modifier lights before it shears
            k = replace(k, shear=False)
        if k.method != "pixel" or not lights or k.two_side:  # no products to leave out
            k = replace(k, vertex_material=False)
        return k

    def to_json(self) -> str:
        """The canonical text stored on the node group (custom property gl_state_key)."""
        return _key_text(self)

    def _text(self) -> str:
        k = self.canonical()
        d = asdict(k)
        d["lights"] = [asdict(l) for l in k.lights]
        if not d["color_material_face"]:  # disabled: the text of a key without colour material
            del d["color_material_face"], d["color_material_mode"]
        # fields added later, at their defaults (counter-clockwise, no culling, planes Blender's
        # camera clips on, no skew): left out, so a key without them has the text it always had
        for name in ("front_cw", "cull", "clip", "shear", "vertex_material"):
            if not d[name]:
                del d[name]
        return json.dumps(d, sort_keys=True, separators=(",", ":"))

    @classmethod
    def from_json(cls, text: str) -> "StateKey":
        d = json.loads(text)
        d["lights"] = tuple(LightKey(**l) for l in d["lights"])
        return cls(**d)

    @property
    def needs_back(self) -> bool:
        return self.lighting and self.two_side

    def name(self) -> str:
        """A readable node-group name, e.g. 'GL pixel none L0d L1psa lv 2s sep s0f'."""
        k = self.canonical()
        cull = {"": "", "front": " cull:f", "back": " cull:b", "front_and_back": " cull:fb"}[k.cull]
        cull += (" clip" if k.clip else "") + (" skew" if k.shear else "") + (" vm" if k.vertex_material else "")
        if not k.lighting:
            return f"GL {k.method} unlit{cull}" + (" cw" if k.front_cw else "")
        parts = ["GL", k.method, k.normal_mode]
        if k.normal_source != "gl":
            parts.append(f"N:{k.normal_source}")
        parts += [l.code() for l in k.lights] or ["nolight"]
        parts += [flag for flag, on in (("lv", k.local_viewer), ("2s", k.two_side), ("sep", k.separate_specular),
                                        ("s0f", k.front_shininess_zero), ("s0b", k.back_shininess_zero),
                                        ("cw", k.front_cw)) if on]
        if k.color_material_face:
            parts.append("cm:" + _CM_FACE[k.color_material_face] + ":" + _CM_MODE[k.color_material_mode])
        name = " ".join(parts) + cull
        if len(name) > 60:  # Blender's ID names are short; the full key is on the group anyway
            name = name[:50].rstrip() + " #" + hashlib.sha1(self.to_json().encode()).hexdigest()[:8]
        return name


@lru_cache(maxsize=4096)
def _key_text(key: StateKey) -> str:  # a compile asks each key's text several times per material
    return key._text()


def from_gl(state: st.GLState, pair: st.MaterialPair, method: str = "pixel",
            normal_source: str = "gl") -> StateKey:
    """The key of one material under a core GLState (what the importer's scene will compile to)."""
    lights = tuple(LightKey(l.index, l.directional, l.spot, l.attenuated) for l in state.enabled_lights)
    return StateKey(method=method, lighting=state.lighting, lights=lights,
                    local_viewer=state.light_model.local_viewer, two_side=state.light_model.two_side,
                    separate_specular=state.light_model.color_control == "separate_specular",
                    front_shininess_zero=pair.front.shininess == 0.0, back_shininess_zero=pair.back.shininess == 0.0,
                    normal_mode=state.normal_mode, normal_source=normal_source,
                    color_material_face=state.color_material.face if state.color_material.enabled else "",
                    color_material_mode=state.color_material.mode if state.color_material.enabled else "",
                    ).canonical()


@lru_cache(maxsize=1024)
def _canonical(key: StateKey) -> StateKey:
    # keyed by the key's value: its fields are strings, booleans and a tuple of LightKeys
    return key._canonical()
