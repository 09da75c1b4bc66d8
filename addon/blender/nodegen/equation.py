"""GL 2.1's lighting equation (§2.14.1) as nodes, shared by the per-pixel shader groups and the
per-vertex geometry-node groups: the socket names the rig provides and the groups consume, and
the two emitters (the per-light sums and the colours) that both kinds of group call with their
own normal, position, eye vector and material. Math, Vector Math, Mix and Combine XYZ nodes exist
in shader and geometry trees alike, so one emitter serves both.
"""
from __future__ import annotations

from . import clipping
from .key import LightKey, StateKey
from .builder import Builder

# GL colours travel as vectors: Blender's colour sockets and RGB nodes clamp negative values to 0,
# and GL's colours may be negative (only the results are clamped, §2.14.6)
COLOUR = "NodeSocketVector"

# --- socket names shared by the rig (outputs) and the lighting groups (inputs) -------------------

def light_prefixes(indices) -> list[str]:
    """The rig's socket prefix of each light, in order: "L<i> " for the first of an index, then
    "L<i>.1 ", "L<i>.2 " ... for placements of that light seen by some draws (draw_keys.py)."""
    seen: dict = {}
    out = []
    for i in indices:
        k = seen.get(i, 0)
        seen[i] = k + 1
        out.append(f"L{i} " if k == 0 else f"L{i}.{k} ")
    return out


SPOTLIT = "spotlit "  # a directional spot's colours times its constant spot factor


def light_sockets(lk: LightKey, prefix: str | None = None, half: bool = False, rig: bool = False
                  ) -> list[tuple[str, str]]:
    """The sockets of one light. half: a directional light's ĥ = normalize(VP̂ + ê) for the
    infinite viewer. A directional spot's factor is a constant too, so a group takes its colours
    already weighted by it (SPOTLIT). Both are computed once in the rig, not in every group; the
    rig (rig=True) also keeps the plain colours and the spot factor that groups compiled before
    read."""
    p = prefix or f"L{lk.index} "
    out = [(p + ch, COLOUR) for ch in ("ambient", "diffuse", "specular")]
    if lk.directional and lk.spot:
        spotlit = [(p + SPOTLIT + ch, COLOUR) for ch in ("ambient", "diffuse", "specular")]
        out = out + spotlit if rig else spotlit
    if lk.directional:
        out.append((p + "direction", "NodeSocketVector"))  # VP̂, unit, towards the light
        if half:
            out.append((p + "half", "NodeSocketVector"))
        if lk.spot and rig:
            out.append((p + "spot factor", "NodeSocketFloat"))
    else:
        out.append((p + "position", "NodeSocketVector"))
        if lk.spot:
            out += [(p + "spot direction", "NodeSocketVector"), (p + "spot exponent", "NodeSocketFloat"),
                    (p + "spot cos cutoff", "NodeSocketFloat")]
        if lk.attenuated:
            out += [(p + "k0", "NodeSocketFloat"), (p + "k1", "NodeSocketFloat"), (p + "k2", "NodeSocketFloat")]
    return out


def rig_sockets(lights: tuple[LightKey, ...], local_viewer) -> list[tuple[str, str]]:
    """local_viewer: True, False or "both" (objects of both kinds, per-object draw state)."""
    out = [("Scene ambient", COLOUR)]
    if local_viewer == "both":
        out += [("Eye position", "NodeSocketVector"), ("Eye axis", "NodeSocketVector")]
    else:
        out.append(("Eye position" if local_viewer else "Eye axis", "NodeSocketVector"))
    for lk, prefix in zip(lights, light_prefixes(lk.index for lk in lights)):
        out += light_sockets(lk, prefix, half=local_viewer is not True, rig=True)
    return out


def faces(key: StateKey) -> tuple[str, ...]:
    return ("front", "back") if key.needs_back else ("front",)


def rig_half(key: StateKey) -> bool:
    """Do the key's directional lights take their half vector from the rig (infinite viewer)?"""
    return uses_pow(key) and not key.local_viewer


def needs_eye(key: StateKey) -> bool:
    """Does the group need the eye (Eye position or Eye axis) itself? Not when every light's
    half vector comes from the rig."""
    return uses_pow(key) and (key.local_viewer or any(not lk.directional for lk in key.lights))


def needs_position(key: StateKey) -> bool:
    """Is the shaded point's position used: by a positional light's VP, or by a local viewer?"""
    return any(not lk.directional for lk in key.lights) or (uses_pow(key) and key.local_viewer)


def uses_pow(key: StateKey) -> bool:
    """A half vector and pow are needed unless every face in use has shininess 0."""
    if not key.lighting or not key.lights:
        return False
    zero = {"front": key.front_shininess_zero, "back": key.back_shininess_zero}
    return not all(zero[f] for f in faces(key))


def material_sockets(key: StateKey) -> list[tuple[str, str, str]]:
    """(socket name, socket type, material property) for the material inputs the key uses."""
    out = []
    channels = ["emission", "ambient"] + (["diffuse", "specular"] if key.lighting and key.lights else [])
    for face in faces(key) if key.lighting else ():
        for ch in channels:
            if key.tracks(face, ch):  # GL_COLOR_MATERIAL: the gl_color attribute, not the material
                continue
            out.append((f"{face.capitalize()} {ch}", COLOUR, f"gl_{face}_{ch}"))
        if uses_pow(key):
            out.append((f"{face.capitalize()} shininess", "NodeSocketFloat", f"gl_{face}_shininess"))
    return out


def group_inputs(key: StateKey) -> list[tuple[str, str]]:
    clip = list(clipping.INPUTS) if key.clip else []  # from the camera (clipping.drive_inputs)
    if not key.lighting:
        return clip
    out = [(name, kind) for name, kind, _ in material_sockets(key)] + [("Scene ambient", COLOUR)]
    if needs_eye(key):
        out.append(("Eye position" if key.local_viewer else "Eye axis", "NodeSocketVector"))
    for lk in key.lights:
        out += light_sockets(lk, half=rig_half(key))
    return out + clip


# --- the lighting group -----------------------------------------------------------------------

def add_group_sockets(b: Builder, inputs, outputs=None) -> None:
    """The group's inputs, in panels per light and material face, and its outputs (by default
    one colour: the per-pixel group's clamped colour sum)."""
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
        default = None
        b.add_input(name, kind, default=default, panel=panels[section])
    if outputs is None:
        b.add_output("Color", "NodeSocketColor", "the clamped GL colour (primary + secondary)")
    for name, kind in outputs or ():
        b.add_output(name, kind)



# --- the equation -------------------------------------------------------------------------------

# Unnormalised normals (GL_NORMALIZE off, normals longer than 1) make n·ĥ > 1, and (n·ĥ)^s
# overflows float32 (5^120 = 7.5e83 > 3.4e38): Cycles shows an inf emission black, and inf·0 (f,
# a spot or attenuation factor, a specular colour of 0) is NaN, where GL's 0·x = 0 (§2.1.1).
# Bounded at P = 2^64 = sqrt(FLT_MAX), a specular term k·min(p, P) (k = f·att·spot·s_l·s_cm of
# one light and channel, R the rest of that colour channel) equals GL's k·p when p ≤ P; when
# p > P, k = 0 gives 0 as GL does, and |k| ≥ (1 + |R|)/P puts both R + k·P and R + k·p on the
# same side of [0, 1], so the clamped colour (§2.14.8) is GL's. It can differ only for
# 0 < |k| < 5.4e-20·(1 + |R|), or for two overflowing lights of opposite-signed specular products;
# and k·P stays finite in float32 for |k| < FLT_MAX/P = 1.8e19 (docs/limits.md).
POW_BOUND = 2.0 ** 64


def normals_may_exceed_one(key: StateKey) -> bool:
    """Whether n can be longer than 1: not under GL_NORMALIZE, nor with Blender's unit Normal."""
    return key.normal_source == "gl" and key.normal_mode != "normalize"


def emit_eye(b: Builder, key: StateKey, pos, inp):
    """ê, the unit vector towards the eye: GL's (0, 0, 1) of eye space (an input, from the rig), or
    with a local viewer normalise(eye − P) per point; None when no light needs it (no half
    vector, or only directional lights, whose half vectors come from the rig)."""
    if not needs_eye(key):
        return None
    if not key.local_viewer:
        return inp("Eye axis")
    with b.frame("GL_VIEWER", "viewer "):
        return b.vmath("NORMALIZE", b.vmath("SUBTRACT", inp("Eye position"), pos, name="to eye"),
                       name="e", label="ê (local viewer)")


def emit_lights(b: Builder, key: StateKey, n, pos, eye, mat: dict, inp, face: str = "") -> dict:
    """Σ over the key's lights of att·spot·a_l, att·spot·(n·VP̂)·d_l and att·spot·f·(n·ĥ)^s·s_l
    (sockets, None for no light). `face` names the frames and nodes when a group lights both faces."""
    suffix, prefix = (f" ({face})", f"{face} ") if face else ("", "")
    # Σ a_l starts at the light model's ambient: a_cs + Σ a_l takes no add of its own
    sums = {"a": inp("Scene ambient") if key.lights else None, "d": None, "s": None}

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
        with b.frame(f"GL_LIGHT{i}{suffix}", f"{prefix}L{i} "):
            li = lambda what: inp(f"L{i} {what}")  # noqa: E731
            weight = None  # att·spot, None for 1
            # a directional spot's constant factor is in its colours already (the rig's SPOTLIT)
            spotlit = SPOTLIT if lk.directional and lk.spot else ""
            colour = {ch: li(spotlit + ch) for ch in ("ambient", "diffuse", "specular")}
            if lk.directional:
                vp = li("direction")
            else:
                to_light = b.vmath("SUBTRACT", li("position"), pos, name="VP", label="VP")
                vp = b.vmath("NORMALIZE", to_light, name="VP unit", label="VP̂")
                spot = den = None
                if lk.attenuated:
                    d = b.vmath("LENGTH", to_light, name="d", label="d = |VP|")
                    t = b.math("MULTIPLY_ADD", li("k2"), d, li("k1"), name="k2 d + k1")
                    den = b.math("MULTIPLY_ADD", t, d, li("k0"), name="k0 + k1 d + k2 d2", label="k0 + k1·d + k2·d²")
                if lk.spot:
                    sd = b.vmath("DOT_PRODUCT", vp, li("spot direction"), name="spot dot", label="VP̂·ŝ")
                    cos = b.math("MULTIPLY", sd, -1.0, clamp=True, name="spot cos", label="max(−VP̂·ŝ, 0)")
                    pw = b.math("POWER", cos, li("spot exponent"), name="spot pow", label="cos^exponent")
                    outside = b.math("GREATER_THAN", li("spot cos cutoff"), cos, name="spot outside",
                                     label="cos < cos cutoff")
                    spot = b.mix("FLOAT", pw, 0.0, outside, name="spot", label="spot")
                weight = spot
                if den is not None:  # att·spot = spot / (k0 + k1·d + k2·d²): one divide, no product
                    weight = b.math("DIVIDE", 1.0 if spot is None else spot, den,
                                    name="attenuation" if spot is None else "att spot",
                                    label="att" if spot is None else "att·spot")
            ndl_raw = b.vmath("DOT_PRODUCT", n, vp, name="n.VP", label="n·VP̂")
            ndl = b.math("MAXIMUM", ndl_raw, 0.0, name="n.VP+", label="max(n·VP̂, 0)")
            lit = b.math("GREATER_THAN", ndl_raw, 0.0, name="f", label="f (n·VP̂ > 0)")
            if uses_pow(key):
                if lk.directional and rig_half(key):
                    h = li("half")
                else:
                    h = b.vmath("NORMALIZE", b.vmath("ADD", vp, eye, name="h", label="VP̂ + ê"), name="h unit",
                                label="ĥ")
                ndh = b.math("MAXIMUM", b.vmath("DOT_PRODUCT", n, h, name="n.h", label="n·ĥ"), 0.0,
                             name="n.h+", label="max(n·ĥ, 0)")
                pw = b.math("POWER", ndh, mat["shininess"], name="n.h^s", label="(n·ĥ)^shininess")
                if normals_may_exceed_one(key):
                    pw = b.math("MINIMUM", pw, POW_BOUND, name="n.h^s bounded", label="min((n·ĥ)^s, 2⁶⁴)")
                coef = b.math("MULTIPLY", pw, lit, name="spec coef", label="f·(n·ĥ)^s")
            else:
                coef = lit  # shininess 0: 0⁰ = 1, the coefficient is f alone (Mesa's emit_degenerate_lit)
            wd = ndl if weight is None else b.math("MULTIPLY", weight, ndl, name="w n.VP")
            wc = coef if weight is None else b.math("MULTIPLY", weight, coef, name="w coef")
            accumulate("a", colour["ambient"], weight, "a_cs + Σ att·spot·a_l")
            accumulate("d", colour["diffuse"], wd, "Σ att·spot·(n·VP̂)·d_l")
            accumulate("s", colour["specular"], wc, "Σ att·spot·f·(n·ĥ)^s·s_l")
    return sums


def emit_colours(b: Builder, key: StateKey, sums: dict, mat: dict, inp, face: str = "", add: bool = False):
    """(primary, secondary) each clamped to [0, 1] as GL clamps them (§2.14.6); secondary is None
    without GL_SEPARATE_SPECULAR_COLOR (the specular term is then in the primary colour).
    add=True: their sum, clamped (the fragment's colour sum, §3.9), as (colour, None)."""
    suffix, prefix = (f" ({face})", f"{face} ") if face else ("", "")
    has_lights = bool(key.lights)
    with b.frame("GL_SUM" + suffix, prefix + "sum "):
        ambient = inp("Scene ambient") if sums["a"] is None else sums["a"]  # a_cs + Σ a_l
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
            if add:
                colour = b.clamp01(b.vmath("ADD", colour, secondary, name="colour sum", label="colour sum"),
                                   name="final", label="sum clamped")
                secondary = None
    return colour, secondary
