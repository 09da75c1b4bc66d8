"""GL state → shader nodes: one lighting group per state key, one light rig per scene.

A GL material's node tree is four nodes:

    [GL scene rig] ──lights, eye, scene ambient──▶ [GL lighting <key>] ──Color──▶ [Emission 1] ──▶ [Output]
                         material values (drivers) ──┘

- The LIGHTING GROUP (`GL pixel none L0d ...`) is a pure function of its inputs, built from
  the state key alone (key.py) and shared by every material with that key; it is found again
  through the key stored on it (custom property gl_state_key). It computes GL 2.1's equation
  (§2.14.1) at every shading point and emits only what the key needs: no spot nodes without a
  cone, no distance or attenuation nodes for directional or unattenuated lights, no half
  vector or pow with shininess 0, no back material when one-sided, no secondary colour
  without GL_SEPARATE_SPECULAR_COLOR.
- The RIG (`GL scene <scene>`) has no inputs: it reads the scene's GL lights, light model
  and camera through drivers with simple expressions (no Python needed to evaluate) and
  outputs what the lighting groups consume: world-space light positions, the unit direction
  VP̂ and constant spot factor of directional lights (computed on the CPU, as Mesa does),
  colours, attenuation factors, the eye.
- Material values reach the group node's inputs through drivers reading the material's
  custom properties.

Editing a number (a colour, an exponent, moving a light or the camera) therefore rebuilds
nothing; changing structure (a light becomes directional, shininess becomes 0, ...) changes
the key, and compile_scene() then builds (or finds) the right group.

compile_scene(..., build="uber") is the baseline the specialisation is measured against
(tests/bench/bench_addon.py): ONE group with every feature on, shared by every lit material:
all 8 lights positional + spot + attenuated, local viewer, two-sided, separate specular,
GL_RESCALE_NORMAL and GL_NORMALIZE, as an "uber shader" does with uniforms. Its rig
(`GL scene <scene> uber`) feeds it values for which it computes the same image: a directional
light is w = 0 (VP = L − w·P) with attenuation (1, 0, 0); no cone is cutoff cos −1 with
exponent 0 (pow(x, 0) = 1); an unused slot has black colours; the light-model and normal-mode
flags are 0/1 factors of exact mixes (factor 0 or 1 selects one side exactly in Cycles).
"""
from __future__ import annotations

import json
import time
from dataclasses import dataclass, field

import bpy

from . import props, stash
from .key import LightKey, StateKey
from .nodes import Builder, count_nodes

MATERIAL_NODE = "GL lighting"
RIG_NODE = "GL scene"
EMISSION_NODE = "GL emission"
OUTPUT_NODE = "GL output"
KEY_PROP = "gl_state_key"
RIG_PROP = "gl_rig_key"
MATERIAL_NODES = (MATERIAL_NODE, RIG_NODE, EMISSION_NODE, OUTPUT_NODE)  # the add-on's nodes in a material


# --- drivers ------------------------------------------------------------------------------------

def _prop_var(idblock, path: str):
    return ("SINGLE_PROP", idblock, path)


def _transform_var(obj, channel: str):
    return ("TRANSFORMS", obj, channel)


def drive(owner, prop: str, index, expression: str, variables: dict) -> None:
    """A driver with a simple expression (evaluated without Python, so a saved file renders
    identically without the add-on and with scripts disabled)."""
    fcurve = owner.driver_add(prop) if index is None else owner.driver_add(prop, index)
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
    if not d.is_simple_expression:
        raise RuntimeError(f"driver {expression!r} is not a simple expression")


def _quat_vars(obj) -> dict:
    return {q: _transform_var(obj, f"ROT_{q.upper()}") for q in ("w", "x", "y", "z")}


# R(q) · (dx, dy, dz), q = (w, x, y, z) unit: one row of the rotation matrix per component
_ROT_ROWS = (
    ("(1 - 2*(y*y + z*z))", "2*(x*y - w*z)", "2*(x*z + w*y)"),
    ("2*(x*y + w*z)", "(1 - 2*(x*x + z*z))", "2*(y*z - w*x)"),
    ("2*(x*z - w*y)", "2*(y*z + w*x)", "(1 - 2*(x*x + y*y))"),
)
_LEN_D = "max(sqrt(dx*dx + dy*dy + dz*dz), 1e-30)"
_COS_CUTOFF = "(0 if c == 90 else cos(radians(c)))"  # cos 90° exactly 0, as the reference


# --- socket names shared by the rig (outputs) and the lighting groups (inputs) -------------------

def light_sockets(lk: LightKey) -> list[tuple[str, str]]:
    p = f"L{lk.index} "
    out = [(p + "ambient", "NodeSocketColor"), (p + "diffuse", "NodeSocketColor"),
           (p + "specular", "NodeSocketColor")]
    if lk.directional:
        out.append((p + "direction", "NodeSocketVector"))  # VP̂, unit, towards the light
        if lk.spot:
            out.append((p + "spot factor", "NodeSocketFloat"))
    else:
        out.append((p + "position", "NodeSocketVector"))
        if lk.spot:
            out += [(p + "spot direction", "NodeSocketVector"), (p + "spot exponent", "NodeSocketFloat"),
                    (p + "spot cos cutoff", "NodeSocketFloat")]
        if lk.attenuated:
            out += [(p + "k0", "NodeSocketFloat"), (p + "k1", "NodeSocketFloat"), (p + "k2", "NodeSocketFloat")]
    return out


def rig_sockets(lights: tuple[LightKey, ...], local_viewer: bool) -> list[tuple[str, str]]:
    out = [("Scene ambient", "NodeSocketColor"),
           ("Eye position" if local_viewer else "Eye axis", "NodeSocketVector")]
    for lk in lights:
        out += light_sockets(lk)
    return out


def _faces(key: StateKey) -> tuple[str, ...]:
    return ("front", "back") if key.needs_back else ("front",)


def uses_pow(key: StateKey) -> bool:
    """A half vector and pow are needed unless every face in use has shininess 0."""
    if not key.lighting or not key.lights:
        return False
    zero = {"front": key.front_shininess_zero, "back": key.back_shininess_zero}
    return not all(zero[f] for f in _faces(key))


def material_sockets(key: StateKey) -> list[tuple[str, str, str]]:
    """(socket name, socket type, material property) for the material inputs the key uses."""
    out = []
    channels = ["emission", "ambient"] + (["diffuse", "specular"] if key.lighting and key.lights else [])
    for face in _faces(key) if key.lighting else ():
        for ch in channels:
            if key.tracks(face, ch):  # GL_COLOR_MATERIAL: the gl_color attribute, not the material
                continue
            out.append((f"{face.capitalize()} {ch}", "NodeSocketColor", f"gl_{face}_{ch}"))
        if uses_pow(key):
            out.append((f"{face.capitalize()} shininess", "NodeSocketFloat", f"gl_{face}_shininess"))
    return out


def group_inputs(key: StateKey) -> list[tuple[str, str]]:
    if not key.lighting:
        return []
    out = [(name, kind) for name, kind, _ in material_sockets(key)] + [("Scene ambient", "NodeSocketColor")]
    if uses_pow(key):
        out.append(("Eye position" if key.local_viewer else "Eye axis", "NodeSocketVector"))
    for lk in key.lights:
        out += light_sockets(lk)
    return out


# --- the lighting group -----------------------------------------------------------------------

def _add_group_sockets(b: Builder, inputs) -> None:
    """The group's inputs, in panels per light and material face, and its one colour output."""
    panels = {}
    for name, kind in inputs:
        first = name.split(" ")[0]  # Front / Back / Scene / Eye / L<i>
        if first in ("Front", "Back"):
            section = f"{first} material"
        elif first[0] == "L" and first[1:].isdigit():
            section = f"GL_LIGHT{first[1:]}"
        else:
            section = "Scene"
        if section not in panels:
            panels[section] = b.panel(section)
        default = (0.0, 0.0, 0.0, 1.0) if kind == "NodeSocketColor" else None
        b.add_input(name, kind, default=default, panel=panels[section])
    b.add_output("Color", "NodeSocketColor", "the clamped GL colour (primary + secondary)")


def build_lighting_group(key: StateKey):
    key = key.canonical()
    tree = bpy.data.node_groups.new(key.name(), "ShaderNodeTree")
    tree[KEY_PROP] = key.to_json()
    tree[props.GL_TAG] = "lighting"
    tree.description = f"GL 2.1 fixed-function lighting, per pixel, for the state key {key.to_json()}"
    b = Builder(tree)
    _add_group_sockets(b, group_inputs(key))
    inp = b.group_input

    if not key.lighting:  # GL_LIGHTING off: the current colour
        with b.frame("GL_UNLIT", "unlit "):
            attr = b.node("ShaderNodeAttribute", "glColor", "glColor", attribute_type="GEOMETRY",
                          attribute_name=props.ATTR_COLOR)
            b.group_output("Color", b.clamp01(attr.outputs["Color"], name="clamp"))
        b.layout()
        return tree

    has_lights = bool(key.lights)
    faces = _faces(key)
    with b.frame("GL_SURFACE", "surface "):
        geo_node = []

        def geo(output: str):
            if not geo_node:
                geo_node.append(b.node("ShaderNodeNewGeometry", "geometry", "Geometry"))
            return geo_node[0].outputs[output]

        back = None
        n = None
        if key.normal_source == "gl":
            cols = None
            if has_lights or key.two_side:
                cols = [b.transform(e, "VECTOR", "WORLD", "OBJECT", name=f"M^-1 e{i}", label=f"column {i} of M⁻¹")
                        for i, e in enumerate(((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)))]
            if has_lights:
                attr_name = props.ATTR_NORMAL_UNIT if key.normal_mode == "normalize" else props.ATTR_NORMAL
                attr = b.node("ShaderNodeAttribute", "normal attribute", f"n ({attr_name})",
                              attribute_type="GEOMETRY", attribute_name=attr_name)
                n_obj = attr.outputs["Vector"]
                n = b.combine(*(b.vmath("DOT_PRODUCT", c, n_obj, name=f"n.c{i}", label=f"(n·M⁻¹){'xyz'[i]}")
                                for i, c in enumerate(cols)), name="n M^-1", label="n·M⁻¹ (world)").outputs[0]
                if key.normal_mode == "rescale":
                    z = [b.separate(c, name=f"c{i} xyz")[2] for i, c in enumerate(cols)]
                    row = b.vmath("LENGTH", b.combine(*z, name="row 3", label="row 3 of M⁻¹"), name="|row 3|")
                    f = b.math("DIVIDE", 1.0, row, name="rescale factor", label="1/|row 3 of M⁻¹|")
                    n = b.scale(n, f, name="rescaled", label="GL_RESCALE_NORMAL")
                elif key.normal_mode == "normalize":
                    n = b.vmath("NORMALIZE", n, name="normalized", label="GL_NORMALIZE")
            if key.two_side:  # GL's back = clockwise in the window: Cycles' Backfacing, unless mirrored
                det = b.vmath("DOT_PRODUCT", cols[0], b.vmath("CROSS_PRODUCT", cols[1], cols[2], name="c1 x c2"),
                              name="det M^-1", label="det M⁻¹")
                mirrored = b.math("LESS_THAN", det, 0.0, name="mirrored", label="det < 0")
                back = b.math("ABSOLUTE", b.math("SUBTRACT", geo("Backfacing"), mirrored, name="xor"),
                              name="back", label="back face (GL)")
        else:  # Blender's Normal: unit, and flipped towards the viewer on back faces
            if key.two_side:
                back = geo("Backfacing")
                n = geo("Normal") if has_lights else None
            elif has_lights:
                sign = b.math("MULTIPLY_ADD", geo("Backfacing"), -2.0, 1.0, name="front sign",
                              label="1 − 2·Backfacing")
                n = b.scale(geo("Normal"), sign, name="front normal", label="N_front")
        if back is not None and has_lights:
            sign = b.math("MULTIPLY_ADD", back, -2.0, 1.0, name="normal sign", label="1 − 2·back")
            n = b.scale(n, sign, name="face normal", label="±n")
        mat = {}
        colour_node = []

        def current_colour():  # glColor, interpolated per pixel: the mesh's colour attribute
            if not colour_node:
                colour_node.append(b.node("ShaderNodeAttribute", "glColor", f"glColor ({props.ATTR_COLOR})",
                                          attribute_type="GEOMETRY", attribute_name=props.ATTR_COLOR))
            return colour_node[0].outputs["Color"]

        def channel(face: str, ch: str):
            return current_colour() if key.tracks(face, ch) else inp(f"{face.capitalize()} {ch}")

        channels = ["emission", "ambient"] + (["diffuse", "specular"] if has_lights else [])
        channels += ["shininess"] if uses_pow(key) else []
        for ch in channels:
            front = channel("front", ch)
            if key.two_side:
                other = channel("back", ch)
                dt = "FLOAT" if ch == "shininess" else "RGBA"
                mat[ch] = b.mix(dt, front, other, back, name=f"{ch} of face", label=f"{ch} (front/back)")
            else:
                mat[ch] = front
        pos = geo("Position") if has_lights else None

    eye = None
    if uses_pow(key):
        if key.local_viewer:
            with b.frame("GL_VIEWER", "viewer "):
                eye = b.vmath("NORMALIZE", b.vmath("SUBTRACT", inp("Eye position"), pos, name="to eye"),
                              name="e", label="ê (local viewer)")
        else:
            eye = inp("Eye axis")

    sums = {"a": None, "d": None, "s": None}

    def accumulate(term: str, colour, weight, label: str):
        prev = sums[term]
        if weight is None:
            sums[term] = colour if prev is None else b.vmath("ADD", colour, prev, name=f"sum {term}", label=label)
        elif prev is None:
            sums[term] = b.scale(colour, weight, name=f"sum {term}", label=label)
        else:
            sums[term] = b.vmath("MULTIPLY_ADD", colour, weight, prev, name=f"sum {term}", label=label)

    for lk in key.lights:
        i = lk.index
        with b.frame(f"GL_LIGHT{i}", f"L{i} "):
            li = lambda what: inp(f"L{i} {what}")  # noqa: E731
            factors = []
            if lk.directional:
                vp = li("direction")
                if lk.spot:
                    factors.append(li("spot factor"))
            else:
                to_light = b.vmath("SUBTRACT", li("position"), pos, name="VP", label="VP")
                vp = b.vmath("NORMALIZE", to_light, name="VP unit", label="VP̂")
                if lk.attenuated:
                    d = b.vmath("LENGTH", to_light, name="d", label="d = |VP|")
                    t = b.math("MULTIPLY_ADD", li("k2"), d, li("k1"), name="k2 d + k1")
                    den = b.math("MULTIPLY_ADD", t, d, li("k0"), name="k0 + k1 d + k2 d2", label="k0 + k1·d + k2·d²")
                    factors.append(b.math("DIVIDE", 1.0, den, name="attenuation", label="att"))
                if lk.spot:
                    sd = b.vmath("DOT_PRODUCT", vp, li("spot direction"), name="spot dot", label="VP̂·ŝ")
                    cos = b.math("MULTIPLY", sd, -1.0, clamp=True, name="spot cos", label="max(−VP̂·ŝ, 0)")
                    pw = b.math("POWER", cos, li("spot exponent"), name="spot pow", label="cos^exponent")
                    outside = b.math("GREATER_THAN", li("spot cos cutoff"), cos, name="spot outside",
                                     label="cos < cos cutoff")
                    factors.append(b.mix("FLOAT", pw, 0.0, outside, name="spot", label="spot"))
            weight = factors[0] if factors else None
            if len(factors) == 2:
                weight = b.math("MULTIPLY", factors[0], factors[1], name="att spot", label="att·spot")
            ndl_raw = b.vmath("DOT_PRODUCT", n, vp, name="n.VP", label="n·VP̂")
            ndl = b.math("MAXIMUM", ndl_raw, 0.0, name="n.VP+", label="max(n·VP̂, 0)")
            lit = b.math("GREATER_THAN", ndl_raw, 0.0, name="f", label="f (n·VP̂ > 0)")
            if uses_pow(key):
                h = b.vmath("NORMALIZE", b.vmath("ADD", vp, eye, name="h", label="VP̂ + ê"), name="h unit", label="ĥ")
                ndh = b.math("MAXIMUM", b.vmath("DOT_PRODUCT", n, h, name="n.h", label="n·ĥ"), 0.0,
                             name="n.h+", label="max(n·ĥ, 0)")
                pw = b.math("POWER", ndh, mat["shininess"], name="n.h^s", label="(n·ĥ)^shininess")
                coef = b.math("MULTIPLY", pw, lit, name="spec coef", label="f·(n·ĥ)^s")
            else:
                coef = lit  # shininess 0: 0⁰ = 1, the coefficient is f alone (Mesa's emit_degenerate_lit)
            wd = ndl if weight is None else b.math("MULTIPLY", weight, ndl, name="w n.VP")
            wc = coef if weight is None else b.math("MULTIPLY", weight, coef, name="w coef")
            accumulate("a", li("ambient"), weight, "Σ att·spot·a_l")
            accumulate("d", li("diffuse"), wd, "Σ att·spot·(n·VP̂)·d_l")
            accumulate("s", li("specular"), wc, "Σ att·spot·f·(n·ĥ)^s·s_l")

    with b.frame("GL_SUM", "sum "):
        ambient = inp("Scene ambient")
        if sums["a"] is not None:
            ambient = b.vmath("ADD", ambient, sums["a"], name="ambient", label="a_cs + Σ a_l")
        prim = b.vmath("MULTIPLY_ADD", mat["ambient"], ambient, mat["emission"], name="e + a", label="e + a·(…)")
        secondary = None
        if has_lights:
            prim = b.vmath("MULTIPLY_ADD", mat["diffuse"], sums["d"], prim, name="+ d", label="+ d_cm·Σ")
            if key.separate_specular:
                secondary = b.vmath("MULTIPLY", mat["specular"], sums["s"], name="secondary", label="s_cm·Σ")
            else:
                prim = b.vmath("MULTIPLY_ADD", mat["specular"], sums["s"], prim, name="+ s", label="+ s_cm·Σ")
        colour = b.clamp01(prim, name="primary", label="primary clamped")
        if secondary is not None:
            secondary = b.clamp01(secondary, name="secondary clamped", label="secondary clamped")
            colour = b.clamp01(b.vmath("ADD", colour, secondary, name="colour sum", label="colour sum"),
                               name="final", label="sum clamped")
        b.group_output("Color", colour)
    b.layout()
    return tree


def find_group(key: StateKey):
    text = key.canonical().to_json()
    for g in bpy.data.node_groups:
        if g.get(KEY_PROP) == text:
            return g
    return None


def ensure_group(key: StateKey) -> tuple[object, bool]:
    """(group, created): the group of this key, built only if no group carries the key yet."""
    g = find_group(key)
    if g is not None:
        return g, False
    return build_lighting_group(key), True


# --- the scene rig ------------------------------------------------------------------------------

def _rig_key_text(scene, lights, local_viewer: bool) -> str:
    return json.dumps({"scene": scene.name, "camera": scene.camera.name if scene.camera else None,
                       "local_viewer": local_viewer,
                       "lights": [[l.obj.name, l.index, l.directional, l.spot, l.attenuated and not l.directional]
                                  for l in lights]}, sort_keys=True)


def _light_key(l: props.LightData) -> LightKey:
    return LightKey(l.index, l.directional, l.spot, l.attenuated and not l.directional)


def _driven_nodes(b: Builder):
    """A rig's three kinds of driven node: an RGB from a colour property, a value and an XYZ from
    simple-expression drivers (a value without an expression holds a constant)."""

    def rgb(name, idblock, prop):
        node = b.node("ShaderNodeRGB", name, name)
        for k in range(3):
            drive(node.outputs[0], "default_value", k, "v", {"v": _prop_var(idblock, f'["{prop}"][{k}]')})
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


def build_rig(tree, scene, lights: list[props.LightData], local_viewer: bool) -> None:
    """(Re)fill `tree` with the scene's rig. Drivers read world transforms (TRANSFORMS variables,
    so they follow parents and constraints) and custom properties."""
    tree.animation_data_clear()
    tree.nodes.clear()
    tree.interface.clear()
    b = Builder(tree)
    keys = tuple(_light_key(l) for l in lights)
    for name, kind in rig_sockets(keys, local_viewer):
        b.add_output(name, kind)

    rgb, value, vector = _driven_nodes(b)

    with b.frame("GL_LIGHT_MODEL", "model "):
        b.group_output("Scene ambient", rgb("ambient", scene, "gl_ambient"))
        cam = scene.camera
        if local_viewer:
            offset = b.node("ShaderNodeValue", "eye offset", "eye offset")
            if cam is not None and "gl_eye_offset" in cam:
                drive(offset.outputs[0], "default_value", None, "v", {"v": _prop_var(cam, '["gl_eye_offset"]')})
            else:
                offset.outputs[0].default_value = 0.0
            eye = b.transform(b.combine(0.0, 0.0, offset, name="eye in camera"), "POINT", "CAMERA", "WORLD",
                              name="eye", label="GL eye (world)")
            b.group_output("Eye position", eye)
        else:  # GL's (0, 0, 1) in eye space; Cycles' camera space looks along +Z
            b.group_output("Eye axis", b.transform((0.0, 0.0, -1.0), "VECTOR", "CAMERA", "WORLD",
                                                   name="eye axis", label="eye +Z (world)"))
    for l, lk in zip(lights, keys):
        o, p = l.obj, f"L{l.index} "
        with b.frame(f"GL_LIGHT{l.index}", p):
            for ch in ("ambient", "diffuse", "specular"):
                b.group_output(p + ch, rgb(ch, o, f"gl_{ch}"))
            q = _quat_vars(o)
            if lk.directional:  # VP̂ = the object's +Z axis: a constant per light, on the CPU
                b.group_output(p + "direction", vector("direction", [row[2] for row in _ROT_ROWS], q))
                if lk.spot:  # −ŝ·VP̂ = −d̂_z in the light's own frame: a constant too
                    cos = f"max(-dz/{_LEN_D}, 0)"
                    variables = {"dx": _prop_var(o, '["gl_spot_direction"][0]'),
                                 "dy": _prop_var(o, '["gl_spot_direction"][1]'),
                                 "dz": _prop_var(o, '["gl_spot_direction"][2]'),
                                 "e": _prop_var(o, '["gl_spot_exponent"]'), "c": _prop_var(o, '["gl_spot_cutoff"]')}
                    b.group_output(p + "spot factor", value(
                        "spot factor", f"pow({cos}, max(e, 0)) if {cos} >= {_COS_CUTOFF} else 0", variables))
            else:
                loc = {a: _transform_var(o, f"LOC_{a.upper()}") for a in "xyz"}
                b.group_output(p + "position", vector("position", ["x", "y", "z"], loc))
                if lk.spot:
                    variables = dict(q, dx=_prop_var(o, '["gl_spot_direction"][0]'),
                                     dy=_prop_var(o, '["gl_spot_direction"][1]'),
                                     dz=_prop_var(o, '["gl_spot_direction"][2]'))
                    exprs = [f"({r[0]}*dx + {r[1]}*dy + {r[2]}*dz)/{_LEN_D}" for r in _ROT_ROWS]
                    b.group_output(p + "spot direction", vector("spot direction", exprs, variables))
                    b.group_output(p + "spot exponent",  # never negative: no 0 to a negative power
                                   value("spot exponent", "max(e, 0)", {"e": _prop_var(o, '["gl_spot_exponent"]')}))
                    b.group_output(p + "spot cos cutoff",
                                   value("spot cos cutoff", _COS_CUTOFF, {"c": _prop_var(o, '["gl_spot_cutoff"]')}))
                if lk.attenuated:
                    for k, which in enumerate(("constant", "linear", "quadratic")):
                        b.group_output(p + f"k{k}", value(f"k{k}", "v", {
                            "v": _prop_var(o, f'["gl_{which}_attenuation"]')}))
    b.layout()


def ensure_rig(scene, lights, local_viewer: bool) -> tuple[object, bool]:
    text = _rig_key_text(scene, lights, local_viewer)
    rig = next((g for g in bpy.data.node_groups if g.get(props.GL_TAG) == "rig" and g.get("gl_scene") == scene.name
                and BUILD_PROP not in g), None)
    if rig is not None and rig.get(RIG_PROP) == text:
        return rig, False
    if rig is None:
        rig = bpy.data.node_groups.new(f"GL scene {scene.name}", "ShaderNodeTree")
        rig[props.GL_TAG] = "rig"
        rig["gl_scene"] = scene.name
    build_rig(rig, scene, lights, local_viewer)
    rig[RIG_PROP] = text
    return rig, True


# --- the uber build (the baseline) ---------------------------------------------------------------

BUILD_PROP = "gl_build"  # on the uber group and rig: the uber build's description (JSON)
UBER_LIGHTS = 8  # GL_MAX_LIGHTS
UBER_FLAGS = ("Local viewer", "Two-sided", "Separate specular", "Rescale normal", "Normalize")


def uber_light_sockets(i: int) -> list[tuple[str, str]]:
    """A positional + spot + attenuated light's sockets, and w (0 = directional: position is VP̂)."""
    out = light_sockets(LightKey(i, directional=False, spot=True, attenuated=True))
    return out[:4] + [(f"L{i} w", "NodeSocketFloat")] + out[4:]


def uber_material_sockets() -> list[tuple[str, str, str]]:
    out = []
    for face in ("front", "back"):
        for ch in ("emission", "ambient", "diffuse", "specular"):
            out.append((f"{face.capitalize()} {ch}", "NodeSocketColor", f"gl_{face}_{ch}"))
        out.append((f"{face.capitalize()} shininess", "NodeSocketFloat", f"gl_{face}_shininess"))
    return out


def uber_group_inputs() -> list[tuple[str, str]]:
    out = [(name, kind) for name, kind, _ in uber_material_sockets()]
    out += [("Scene ambient", "NodeSocketColor"), ("Eye axis", "NodeSocketVector"),
            ("Eye position", "NodeSocketVector")]
    out += [(flag, "NodeSocketFloat") for flag in UBER_FLAGS]
    for i in range(UBER_LIGHTS):
        out += uber_light_sockets(i)
    return out


def _uber_build_text(method: str) -> str:
    return json.dumps({"build": "uber", "method": method, "lights": UBER_LIGHTS, "normal_source": "gl"},
                      sort_keys=True, separators=(",", ":"))


def build_uber_group(method: str = "pixel"):
    """GL 2.1's lighting with every feature on; the same image as the specialised group of any
    lit key, given the uber rig's values (module docstring)."""
    tree = bpy.data.node_groups.new(f"GL {method} uber", "ShaderNodeTree")
    tree[BUILD_PROP] = _uber_build_text(method)
    tree[props.GL_TAG] = "lighting"
    tree.description = "GL 2.1 fixed-function lighting, per pixel, every feature on (the uber baseline)"
    b = Builder(tree)
    _add_group_sockets(b, uber_group_inputs())
    inp = b.group_input

    with b.frame("GL_SURFACE", "surface "):
        geo = b.node("ShaderNodeNewGeometry", "geometry", "Geometry")
        cols = [b.transform(e, "VECTOR", "WORLD", "OBJECT", name=f"M^-1 e{i}", label=f"column {i} of M⁻¹")
                for i, e in enumerate(((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)))]

        def times_m_inv(attr_name: str, tag: str):
            attr = b.node("ShaderNodeAttribute", f"normal attribute {tag}", f"n ({attr_name})",
                          attribute_type="GEOMETRY", attribute_name=attr_name)
            return b.combine(*(b.vmath("DOT_PRODUCT", c, attr.outputs["Vector"], name=f"n.c{i} {tag}")
                               for i, c in enumerate(cols)), name=f"n M^-1 {tag}", label="n·M⁻¹ (world)").outputs[0]

        n = times_m_inv(props.ATTR_NORMAL, "as given")
        z = [b.separate(c, name=f"c{i} xyz")[2] for i, c in enumerate(cols)]
        row = b.vmath("LENGTH", b.combine(*z, name="row 3", label="row 3 of M⁻¹"), name="|row 3|")
        f = b.math("DIVIDE", 1.0, row, name="rescale factor", label="1/|row 3 of M⁻¹|")
        n = b.mix("VECTOR", n, b.scale(n, f, name="rescaled", label="GL_RESCALE_NORMAL"), inp("Rescale normal"),
                  name="rescale?", label="rescale on/off")
        normalized = b.vmath("NORMALIZE", times_m_inv(props.ATTR_NORMAL_UNIT, "unit"), name="normalized",
                             label="GL_NORMALIZE")
        n = b.mix("VECTOR", n, normalized, inp("Normalize"), name="normalize?", label="normalize on/off")
        det = b.vmath("DOT_PRODUCT", cols[0], b.vmath("CROSS_PRODUCT", cols[1], cols[2], name="c1 x c2"),
                      name="det M^-1", label="det M⁻¹")
        mirrored = b.math("LESS_THAN", det, 0.0, name="mirrored", label="det < 0")
        back = b.math("ABSOLUTE", b.math("SUBTRACT", geo.outputs["Backfacing"], mirrored, name="xor"),
                      name="back face", label="back face (GL)")
        back = b.math("MULTIPLY", back, inp("Two-sided"), name="back", label="back material? (two-sided)")
        sign = b.math("MULTIPLY_ADD", back, -2.0, 1.0, name="normal sign", label="1 − 2·back")
        n = b.scale(n, sign, name="face normal", label="±n")
        mat = {}
        for name, kind, prop in uber_material_sockets():
            face, ch = prop.split("_")[1:]
            if face == "front":
                dt = "FLOAT" if ch == "shininess" else "RGBA"
                mat[ch] = b.mix(dt, inp(name), inp(name.replace("Front", "Back")), back, name=f"{ch} of face",
                                label=f"{ch} (front/back)")
        pos = geo.outputs["Position"]

    with b.frame("GL_VIEWER", "viewer "):
        local = b.vmath("NORMALIZE", b.vmath("SUBTRACT", inp("Eye position"), pos, name="to eye"),
                        name="e local", label="ê (local viewer)")
        eye = b.mix("VECTOR", inp("Eye axis"), local, inp("Local viewer"), name="e", label="ê")

    sums = {}
    for i in range(UBER_LIGHTS):
        with b.frame(f"GL_LIGHT{i}", f"L{i} "):
            li = lambda what: inp(f"L{i} {what}")  # noqa: E731
            to_light = b.vmath("SUBTRACT", li("position"), b.scale(pos, li("w"), name="w P", label="w·P"),
                               name="VP", label="VP = L − w·P")
            vp = b.vmath("NORMALIZE", to_light, name="VP unit", label="VP̂")
            d = b.vmath("LENGTH", to_light, name="d", label="d = |VP|")
            t = b.math("MULTIPLY_ADD", li("k2"), d, li("k1"), name="k2 d + k1")
            den = b.math("MULTIPLY_ADD", t, d, li("k0"), name="k0 + k1 d + k2 d2", label="k0 + k1·d + k2·d²")
            att = b.math("DIVIDE", 1.0, den, name="attenuation", label="att")
            sd = b.vmath("DOT_PRODUCT", vp, li("spot direction"), name="spot dot", label="VP̂·ŝ")
            cos = b.math("MULTIPLY", sd, -1.0, clamp=True, name="spot cos", label="max(−VP̂·ŝ, 0)")
            pw = b.math("POWER", cos, li("spot exponent"), name="spot pow", label="cos^exponent")
            outside = b.math("GREATER_THAN", li("spot cos cutoff"), cos, name="spot outside",
                             label="cos < cos cutoff")
            spot = b.mix("FLOAT", pw, 0.0, outside, name="spot", label="spot")
            weight = b.math("MULTIPLY", att, spot, name="att spot", label="att·spot")
            ndl_raw = b.vmath("DOT_PRODUCT", n, vp, name="n.VP", label="n·VP̂")
            ndl = b.math("MAXIMUM", ndl_raw, 0.0, name="n.VP+", label="max(n·VP̂, 0)")
            lit = b.math("GREATER_THAN", ndl_raw, 0.0, name="f", label="f (n·VP̂ > 0)")
            h = b.vmath("NORMALIZE", b.vmath("ADD", vp, eye, name="h", label="VP̂ + ê"), name="h unit", label="ĥ")
            ndh = b.math("MAXIMUM", b.vmath("DOT_PRODUCT", n, h, name="n.h", label="n·ĥ"), 0.0,
                         name="n.h+", label="max(n·ĥ, 0)")
            coef = b.math("MULTIPLY", b.math("POWER", ndh, mat["shininess"], name="n.h^s", label="(n·ĥ)^shininess"),
                          lit, name="spec coef", label="f·(n·ĥ)^s")
            wd = b.math("MULTIPLY", weight, ndl, name="w n.VP")
            wc = b.math("MULTIPLY", weight, coef, name="w coef")
            for term, colour, w, label in (("a", li("ambient"), weight, "Σ att·spot·a_l"),
                                           ("d", li("diffuse"), wd, "Σ att·spot·(n·VP̂)·d_l"),
                                           ("s", li("specular"), wc, "Σ att·spot·f·(n·ĥ)^s·s_l")):
                prev = sums.get(term)
                sums[term] = (b.scale(colour, w, name=f"sum {term}", label=label) if prev is None else
                              b.vmath("MULTIPLY_ADD", colour, w, prev, name=f"sum {term}", label=label))

    with b.frame("GL_SUM", "sum "):
        ambient = b.vmath("ADD", inp("Scene ambient"), sums["a"], name="ambient", label="a_cs + Σ a_l")
        prim = b.vmath("MULTIPLY_ADD", mat["ambient"], ambient, mat["emission"], name="e + a", label="e + a·(…)")
        prim = b.vmath("MULTIPLY_ADD", mat["diffuse"], sums["d"], prim, name="+ d", label="+ d_cm·Σ")
        spec = b.vmath("MULTIPLY", mat["specular"], sums["s"], name="specular", label="s_cm·Σ")
        single = b.math("SUBTRACT", 1.0, inp("Separate specular"), name="single", label="1 − separate")
        prim = b.vmath("MULTIPLY_ADD", spec, b.combine(single, single, single, name="single xyz"), prim,
                       name="+ s", label="+ (1 − separate)·s")
        secondary = b.scale(spec, inp("Separate specular"), name="secondary", label="separate·s")
        colour = b.clamp01(b.vmath("ADD", b.clamp01(prim, name="primary", label="primary clamped"),
                                   b.clamp01(secondary, name="secondary clamped", label="secondary clamped"),
                                   name="colour sum", label="colour sum"), name="final", label="sum clamped")
        b.group_output("Color", colour)
    b.layout()
    return tree


def ensure_uber_group(method: str = "pixel") -> tuple[object, bool]:
    text = _uber_build_text(method)
    g = next((g for g in bpy.data.node_groups if g.get(BUILD_PROP) == text and g.get(props.GL_TAG) == "lighting"),
             None)
    return (g, False) if g is not None else (build_uber_group(method), True)


def _uber_rig_text(scene, lights, settings: props.SceneSettings) -> str:
    return json.dumps({"build": "uber", "scene": scene.name, "camera": scene.camera.name if scene.camera else None,
                       "flags": [settings.local_viewer, settings.two_side, settings.separate_specular,
                                 settings.normal_mode],
                       "lights": [[l.obj.name, l.index, l.directional] for l in lights]}, sort_keys=True)


def build_uber_rig(tree, scene, lights: list[props.LightData], settings: props.SceneSettings) -> None:
    """The uber group's values: every light slot filled, structure turned into numbers."""
    tree.animation_data_clear()
    tree.nodes.clear()
    tree.interface.clear()
    b = Builder(tree)
    names = [name for name, _ in uber_group_inputs() if not name.startswith(("Front ", "Back "))]
    kinds = dict(uber_group_inputs())
    for name in names:
        b.add_output(name, kinds[name])

    rgb, value, vector = _driven_nodes(b)

    with b.frame("GL_LIGHT_MODEL", "model "):
        b.group_output("Scene ambient", rgb("ambient", scene, "gl_ambient"))
        cam = scene.camera
        offset = b.node("ShaderNodeValue", "eye offset", "eye offset")
        if cam is not None and "gl_eye_offset" in cam:
            drive(offset.outputs[0], "default_value", None, "v", {"v": _prop_var(cam, '["gl_eye_offset"]')})
        else:
            offset.outputs[0].default_value = 0.0
        b.group_output("Eye position", b.transform(b.combine(0.0, 0.0, offset, name="eye in camera"), "POINT",
                                                   "CAMERA", "WORLD", name="eye", label="GL eye (world)"))
        b.group_output("Eye axis", b.transform((0.0, 0.0, -1.0), "VECTOR", "CAMERA", "WORLD", name="eye axis",
                                               label="eye +Z (world)"))
        for flag, on in zip(UBER_FLAGS, (settings.local_viewer, settings.two_side, settings.separate_specular,
                                         settings.normal_mode == "rescale", settings.normal_mode == "normalize")):
            b.group_output(flag, value(flag, constant=1.0 if on else 0.0))
    by_index = {l.index: l for l in lights}
    for i in range(UBER_LIGHTS):
        p, l = f"L{i} ", by_index.get(i)
        with b.frame(f"GL_LIGHT{i}", p):
            if l is None:  # an unused slot: black, so it adds exactly 0
                black = b.node("ShaderNodeRGB", "black", "unused: black")
                black.outputs[0].default_value = (0.0, 0.0, 0.0, 1.0)
                for ch in ("ambient", "diffuse", "specular"):
                    b.group_output(p + ch, black)
                b.group_output(p + "position", (0.0, 0.0, 0.0))
                b.group_output(p + "spot direction", (0.0, 0.0, -1.0))
                for name, v in (("w", 1.0), ("spot exponent", 0.0), ("spot cos cutoff", -1.0), ("k0", 1.0),
                                ("k1", 0.0), ("k2", 0.0)):
                    b.group_output(p + name, value(name, constant=v))
                continue
            o = l.obj
            for ch in ("ambient", "diffuse", "specular"):
                b.group_output(p + ch, rgb(ch, o, f"gl_{ch}"))
            q = _quat_vars(o)
            if l.directional:  # VP̂ = the object's +Z axis, w = 0; GL ignores attenuation: (1, 0, 0)
                b.group_output(p + "position", vector("direction", [row[2] for row in _ROT_ROWS], q))
                b.group_output(p + "w", value("w", constant=0.0))
                for k, v in enumerate((1.0, 0.0, 0.0)):
                    b.group_output(p + f"k{k}", value(f"k{k}", constant=v))
            else:
                loc = {a: _transform_var(o, f"LOC_{a.upper()}") for a in "xyz"}
                b.group_output(p + "position", vector("position", ["x", "y", "z"], loc))
                b.group_output(p + "w", value("w", constant=1.0))
                for k, which in enumerate(("constant", "linear", "quadratic")):
                    b.group_output(p + f"k{k}", value(f"k{k}", "v", {
                        "v": _prop_var(o, f'["gl_{which}_attenuation"]')}))
            variables = dict(q, **{f"d{a}": _prop_var(o, f'["gl_spot_direction"][{k}]') for k, a in enumerate("xyz")})
            b.group_output(p + "spot direction", vector(
                "spot direction", [f"({r[0]}*dx + {r[1]}*dy + {r[2]}*dz)/{_LEN_D}" for r in _ROT_ROWS], variables))
            ec = {"e": _prop_var(o, '["gl_spot_exponent"]'), "c": _prop_var(o, '["gl_spot_cutoff"]')}
            # no cone (180): exponent 0 and cos cutoff −1, so the factor is pow(·, 0) = 1 everywhere
            b.group_output(p + "spot exponent", value("spot exponent", "0 if c == 180 else max(e, 0)", ec))
            b.group_output(p + "spot cos cutoff", value("spot cos cutoff", f"-1 if c == 180 else {_COS_CUTOFF}", ec))
    b.layout()


def ensure_uber_rig(scene, lights, settings: props.SceneSettings) -> tuple[object, bool]:
    text = _uber_rig_text(scene, lights, settings)
    rig = next((g for g in bpy.data.node_groups if g.get(props.GL_TAG) == "rig" and g.get("gl_scene") == scene.name
                and BUILD_PROP in g), None)
    if rig is not None and rig.get(RIG_PROP) == text:
        return rig, False
    if rig is None:
        rig = bpy.data.node_groups.new(f"GL scene {scene.name} uber", "ShaderNodeTree")
        rig[props.GL_TAG] = "rig"
        rig[BUILD_PROP] = "uber"
        rig["gl_scene"] = scene.name
    build_uber_rig(rig, scene, lights, settings)
    rig[RIG_PROP] = text
    return rig, True


# --- materials ----------------------------------------------------------------------------------

def wire_material(mat, group, rig, key: StateKey, uber: bool = False) -> None:
    """Rebuild the add-on's part of the material's tree: rig → lighting group → Emission
    (strength 1) → output. The user's own nodes are never deleted: the first time, they are
    kept unlinked in a frame (stash.py, given back by Remove); later rebuilds replace only the
    add-on's nodes (custom property gl_lighting = "node") and their drivers, and restore links
    the user made between those and their own nodes."""
    tree = mat.node_tree
    if KEY_PROP in mat and stash.STASH_PROP not in mat:  # wired before nodes were tagged: those are ours
        for name in MATERIAL_NODES:
            if name in tree.nodes and props.GL_TAG not in tree.nodes[name]:
                tree.nodes[name][props.GL_TAG] = stash.NODE_TAG
    stash.stash(mat, reserved_names=MATERIAL_NODES)
    kept = stash.remove_gl_nodes(mat)
    b = Builder(tree)
    node = b.node("ShaderNodeGroup", MATERIAL_NODE, group.name, node_tree=group)
    if key.lighting:
        rig_node = b.node("ShaderNodeGroup", RIG_NODE, rig.name, node_tree=rig)
        for name, _ in (uber_group_inputs() if uber else group_inputs(key)):
            if name in rig_node.outputs:
                b.link(rig_node.outputs[name], node.inputs[name])
        for name, kind, prop in (uber_material_sockets() if uber else material_sockets(key)):
            sock = node.inputs[name]
            if kind == "NodeSocketColor":
                for k in range(3):
                    drive(sock, "default_value", k, "v", {"v": _prop_var(mat, f'["{prop}"][{k}]')})
            else:  # the shininess; never negative: no 0 to a negative power
                drive(sock, "default_value", None, "max(v, 0)", {"v": _prop_var(mat, f'["{prop}"]')})
    emission = b.node("ShaderNodeEmission", EMISSION_NODE, "Emission (strength 1)")
    emission.inputs["Strength"].default_value = 1.0
    b.link(node.outputs["Color"], emission.inputs["Color"])
    out = b.node("ShaderNodeOutputMaterial", OUTPUT_NODE, target="ALL")
    b.link(emission.outputs[0], out.inputs["Surface"])
    out.is_active_output = True  # over any Material Output of the user's
    for n in b.created:
        n[props.GL_TAG] = stash.NODE_TAG
    bounds = stash.user_bounds(tree)  # the add-on's nodes go above the user's, which never move
    b.layout(nodes=b.created, origin=(0.0, 0.0) if bounds is None else (bounds[0], bounds[1] + 400.0))
    stash.relink(mat, kept)
    if hasattr(mat, "cycles") and hasattr(mat.cycles, "emission_sampling"):
        mat.cycles.emission_sampling = "NONE"  # a display colour, not a light source: nothing to sample
    mat[KEY_PROP] = key.to_json()


def _wired(mat, group, rig) -> bool:
    nodes = mat.node_tree.nodes
    node = nodes.get(MATERIAL_NODE)
    if node is None or node.node_tree != group or node.get(props.GL_TAG) != stash.NODE_TAG:
        return False
    out = nodes.get(OUTPUT_NODE)
    if out is None or not out.is_active_output:
        return False
    if rig is not None:
        rn = nodes.get(RIG_NODE)
        return rn is not None and rn.node_tree == rig
    return True


@dataclass
class CompileResult:
    keys: dict = field(default_factory=dict)  # material name -> StateKey
    groups: dict = field(default_factory=dict)  # group name -> {"created": bool, "nodes": int, "key": str}
    rig: str | None = None
    rig_rebuilt: bool = False
    rewired: list = field(default_factory=list)
    seconds: float = 0.0

    def to_dict(self) -> dict:
        return {"keys": {m: k.to_json() for m, k in self.keys.items()}, "groups": self.groups, "rig": self.rig,
                "rig_rebuilt": self.rig_rebuilt, "rewired": self.rewired, "seconds": self.seconds}


def material_key(mat, settings: props.SceneSettings, lights, method: str, normal_source: str) -> StateKey:
    return StateKey(method=method, lighting=settings.lighting,
                    lights=tuple(_light_key(l) for l in lights), local_viewer=settings.local_viewer,
                    two_side=settings.two_side, separate_specular=settings.separate_specular,
                    front_shininess_zero=props.material_shininess(mat, "front") == 0.0,
                    back_shininess_zero=props.material_shininess(mat, "back") == 0.0,
                    normal_mode=settings.normal_mode, normal_source=normal_source,
                    color_material_face=settings.color_material.face if settings.color_material.enabled else "",
                    color_material_mode=settings.color_material.mode if settings.color_material.enabled else "",
                    ).canonical()


def scene_materials(scene) -> list:
    seen, out = set(), []
    for obj in scene.objects:
        for slot in getattr(obj, "material_slots", ()):
            m = slot.material
            if props.is_gl_material(m) and m.name not in seen:
                seen.add(m.name)
                out.append(m)
    return out


def unwire_material(mat) -> list[str]:
    """Undo wire_material: the add-on's nodes and drivers go, the user's nodes come back as they
    were (stash.restore), the material is no longer compiled. Returns recorded nodes that the
    user deleted meanwhile. The GL values (gl_front_* ...) stay unless the caller removes them."""
    missing = stash.restore(mat)
    for name in (KEY_PROP, props.GL_TAG):
        if name in mat:
            del mat[name]
    return missing


BUILDS = ("specialised", "uber")


def compile_scene(scene, method: str = "pixel", normal_source: str = "gl",
                  build: str = "specialised") -> CompileResult:
    """Compile every GL material of the scene; builds only groups whose key is new.
    build="uber": every lit material gets the one all-features group instead (see above);
    unlit materials keep their (three-node) group, which has nothing to switch."""
    if build not in BUILDS:
        raise ValueError(f"build {build!r}: must be one of {', '.join(BUILDS)}")
    if build == "uber" and normal_source != "gl":
        raise ValueError("the uber build reads the scene's normals (normal_source 'gl') only")
    t0 = time.perf_counter()
    settings = props.read_scene(scene)
    if build == "uber" and settings.lighting and settings.color_material.enabled:
        raise ValueError("the uber build has no GL_COLOR_MATERIAL: compile with build='specialised'")
    lights = [l for l in props.scene_lights(scene) if l.enabled] if settings.lighting else []
    res = CompileResult()
    mats = scene_materials(scene)
    keys = {m.name: material_key(m, settings, lights, method, normal_source) for m in mats}
    rig = None
    uber = build == "uber"
    if any(k.lighting for k in keys.values()):
        if uber:
            rig, res.rig_rebuilt = ensure_uber_rig(scene, lights, settings)
        else:
            rig, res.rig_rebuilt = ensure_rig(scene, lights, settings.local_viewer)
        res.rig = rig.name
    for m in mats:
        key = keys[m.name]
        group, created = ensure_uber_group(method) if uber and key.lighting else ensure_group(key)
        if group.name not in res.groups:
            res.groups[group.name] = {"created": created, "nodes": len([n for n in group.nodes
                                                                       if n.bl_idname != "NodeFrame"]),
                                      "key": group.get(BUILD_PROP) if uber and key.lighting else key.to_json(),
                                      "by_type": count_nodes(group)}
        if res.rig_rebuilt or created or m.get(KEY_PROP) != key.to_json() or not _wired(m, group, rig):
            wire_material(m, group, rig if key.lighting else None, key, uber=uber and key.lighting)
            res.rewired.append(m.name)
        res.keys[m.name] = key
    res.seconds = time.perf_counter() - t0
    return res
