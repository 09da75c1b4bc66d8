"""The uber build: the baseline the specialisation is measured against (tests/bench/bench_addon.py).

ONE group with every feature on, shared by every lit material: all 8 lights positional + spot +
attenuated, local viewer, two-sided, separate specular, GL_RESCALE_NORMAL and GL_NORMALIZE, as an
"uber shader" does with uniforms. Its rig (`GL scene <scene> uber`) feeds it values for which it
computes the same image: a directional light is w = 0 (VP = L − w·P) with attenuation (1, 0, 0);
no cone is cutoff cos −1 with exponent 0 (pow(x, 0) = 1); an unused slot has black colours; the
light-model and normal-mode flags are 0/1 factors of exact mixes (factor 0 or 1 selects one side
exactly in Cycles).
"""
from __future__ import annotations

import json

import bpy

from .. import stored_state
from .drivers import COS_CUTOFF, LEN_D, ROT_ROWS, camera_eye, driven_nodes, prop_var, quat_vars, transform_var
from .equation import COLOUR, add_group_sockets, light_sockets
from .key import LightKey
from .builder import Builder

RIG_PROP = "gl_rig_key"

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
            out.append((f"{face.capitalize()} {ch}", COLOUR, f"gl_{face}_{ch}"))
        out.append((f"{face.capitalize()} shininess", "NodeSocketFloat", f"gl_{face}_shininess"))
    return out


def uber_group_inputs() -> list[tuple[str, str]]:
    out = [(name, kind) for name, kind, _ in uber_material_sockets()]
    out += [("Scene ambient", COLOUR), ("Eye axis", "NodeSocketVector"),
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
    stored_state.tag_own(tree, "lighting")
    tree.description = "GL 2.1 fixed-function lighting, per pixel, every feature on (the uber baseline)"
    b = Builder(tree)
    add_group_sockets(b, uber_group_inputs())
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

        n = times_m_inv(stored_state.ATTR_NORMAL, "as given")
        z = [b.separate(c, name=f"c{i} xyz")[2] for i, c in enumerate(cols)]
        row = b.vmath("LENGTH", b.combine(*z, name="row 3", label="row 3 of M⁻¹"), name="|row 3|")
        f = b.math("DIVIDE", 1.0, row, name="rescale factor", label="1/|row 3 of M⁻¹|")
        n = b.mix("VECTOR", n, b.scale(n, f, name="rescaled", label="GL_RESCALE_NORMAL"), inp("Rescale normal"),
                  name="rescale?", label="rescale on/off")
        normalized = b.vmath("NORMALIZE", times_m_inv(stored_state.ATTR_NORMAL_UNIT, "unit"), name="normalized",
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
                dt = "FLOAT" if ch == "shininess" else "VECTOR"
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
    g = next((g for g in bpy.data.node_groups if g.get(BUILD_PROP) == text and stored_state.is_own(g, "lighting")),
             None)
    return (g, False) if g is not None else (build_uber_group(method), True)


def _uber_rig_text(scene, lights, settings: stored_state.SceneSettings) -> str:
    return json.dumps({"build": "uber", "scene": scene.name, "camera": scene.camera.name if scene.camera else None,
                       "flags": [settings.local_viewer, settings.two_side, settings.separate_specular,
                                 settings.normal_mode],
                       "lights": [[l.obj.name, l.index, l.directional] for l in lights]}, sort_keys=True)


def build_uber_rig(tree, scene, lights: list[stored_state.LightData], settings: stored_state.SceneSettings) -> bool:
    """The uber group's values: every light slot filled, structure turned into numbers. Returns
    whether its outputs changed (never, once made: the same slots whatever the structure)."""
    tree.animation_data_clear()
    tree.nodes.clear()
    b = Builder(tree)
    names = [name for name, _ in uber_group_inputs() if not name.startswith(("Front ", "Back "))]
    kinds = dict(uber_group_inputs())
    relinked = b.declare_outputs([(name, kinds[name]) for name in names])

    rgb, value, vector = driven_nodes(b)

    with b.frame("GL_LIGHT_MODEL", "model "):
        b.group_output("Scene ambient", rgb("ambient", scene, "gl_ambient"))
        cam = scene.camera
        b.group_output("Eye position", camera_eye(b, vector, cam, True))
        b.group_output("Eye axis", camera_eye(b, vector, cam, False))
        for flag, on in zip(UBER_FLAGS, (settings.local_viewer, settings.two_side, settings.separate_specular,
                                         settings.normal_mode == "rescale", settings.normal_mode == "normalize")):
            b.group_output(flag, value(flag, constant=1.0 if on else 0.0))
    by_index = {l.index: l for l in lights}
    for i in range(UBER_LIGHTS):
        p, l = f"L{i} ", by_index.get(i)
        with b.frame(f"GL_LIGHT{i}", p):
            if l is None:  # an unused slot: black, so it adds exactly 0
                for ch in ("ambient", "diffuse", "specular"):
                    b.group_output(p + ch, (0.0, 0.0, 0.0))
                b.group_output(p + "position", (0.0, 0.0, 0.0))
                b.group_output(p + "spot direction", (0.0, 0.0, -1.0))
                for name, v in (("w", 1.0), ("spot exponent", 0.0), ("spot cos cutoff", -1.0), ("k0", 1.0),
                                ("k1", 0.0), ("k2", 0.0)):
                    b.group_output(p + name, value(name, constant=v))
                continue
            o = l.obj
            for ch in ("ambient", "diffuse", "specular"):
                b.group_output(p + ch, rgb(ch, o, f"gl_{ch}"))
            q = quat_vars(o)
            if l.directional:  # VP̂ = the object's +Z axis, w = 0; GL ignores attenuation: (1, 0, 0)
                b.group_output(p + "position", vector("direction", [row[2] for row in ROT_ROWS], q))
                b.group_output(p + "w", value("w", constant=0.0))
                for k, v in enumerate((1.0, 0.0, 0.0)):
                    b.group_output(p + f"k{k}", value(f"k{k}", constant=v))
            else:
                loc = {a: transform_var(o, f"LOC_{a.upper()}") for a in "xyz"}
                b.group_output(p + "position", vector("position", ["x", "y", "z"], loc))
                b.group_output(p + "w", value("w", constant=1.0))
                for k, which in enumerate(("constant", "linear", "quadratic")):
                    b.group_output(p + f"k{k}", value(f"k{k}", "v", {
                        "v": prop_var(o, f'["gl_{which}_attenuation"]')}))
            variables = dict(q, **{f"d{a}": prop_var(o, f'["gl_spot_direction"][{k}]') for k, a in enumerate("xyz")})
            b.group_output(p + "spot direction", vector(
                "spot direction", [f"({r[0]}*dx + {r[1]}*dy + {r[2]}*dz)/{LEN_D}" for r in ROT_ROWS], variables))
            ec = {"e": prop_var(o, '["gl_spot_exponent"]'), "c": prop_var(o, '["gl_spot_cutoff"]')}
            # no cone (180): exponent 0 and cos cutoff −1, so the factor is pow(·, 0) = 1 everywhere
            b.group_output(p + "spot exponent", value("spot exponent", "0 if c == 180 else max(e, 0)", ec))
            b.group_output(p + "spot cos cutoff", value("spot cos cutoff", f"-1 if c == 180 else {COS_CUTOFF}", ec))
    b.layout()
    return relinked


def ensure_uber_rig(scene, lights, settings: stored_state.SceneSettings) -> tuple[object, bool, bool]:
    text = _uber_rig_text(scene, lights, settings)
    rig = next((g for g in bpy.data.node_groups if stored_state.is_own(g, "rig") and g.get("gl_scene") == scene.name
                and BUILD_PROP in g), None)
    if rig is not None and rig.get(RIG_PROP) == text:
        return rig, False, False
    if rig is None:
        rig = bpy.data.node_groups.new(f"GL scene {scene.name} uber", "ShaderNodeTree")
        stored_state.tag_own(rig, "rig")
        rig[BUILD_PROP] = "uber"
        rig["gl_scene"] = scene.name
    relinked = build_uber_rig(rig, scene, lights, settings)
    rig[RIG_PROP] = text
    return rig, True, relinked
