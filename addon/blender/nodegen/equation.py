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
# The bound is put on the base, in the Clamp that also does max(n·ĥ, 0): pow is increasing for
# s > 0, so clamp(n·ĥ, 0, P^(1/s))^s = min(max(n·ĥ, 0)^s, P) with one node fewer per light; for
# s = 0 Blender's safe 64/0 = 0 makes the bound 1, and x⁰ = 1 either way. P^(1/s) = 2^(64/s)
# depends on the shininess alone, a constant Cycles folds (inf in float32 for s ≤ 0.5: no bound,
# and none is needed, x^s ≤ FLT_MAX^s stays finite).
POW_BOUND = 2.0 ** 64
POW_BOUND_LOG2 = 64.0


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


def premultiplies(key: StateKey) -> bool:
    """Does the per-pixel group multiply the material's colours into each light's before the
    sums (emit_lights' products)? Only where the material is one constant per group node: one
    face (two-sided, the face's material is picked per pixel), no channel from glColor and no
    glMaterial per vertex (key.vertex_material)."""
    return (key.lighting and bool(key.lights) and not key.needs_back and not key.vertex_material
            and not any(key.tracks("front", ch) for ch in ("emission", "ambient", "diffuse", "specular")))


def emit_lights(b: Builder, key: StateKey, n, pos, eye, mat: dict, inp, face: str = "",
                products: bool = False) -> dict:
    """Σ over the key's lights of att·spot·a_l, att·spot·(n·VP̂)·d_l and att·spot·f·(n·ĥ)^s·s_l
    (sockets, None for no light). `face` names the frames and nodes when a group lights both faces.

    products (premultiplies(key)): the material's colours are multiplied into each light's first
    (a_l·a_cm, d_l·d_cm, s_l·s_cm: nodes of the group's inputs alone, constants Cycles folds, and
    live as those inputs are) and the sums are GL's colours themselves: {"p": e_cm + a_cm·a_cs +
    Σ …, "s": the specular sum with GL_SEPARATE_SPECULAR_COLOR}. The constant part (emission,
    the scene's and the unweighted lights' ambient) is summed first, so it folds too; per pixel a
    light then costs two multiply-adds, an attenuated or spot one three (its weight applied once
    to its whole colour), and the material's three products after the sums go."""
    suffix, prefix = (f" ({face})", f"{face} ") if face else ("", "")
    # Σ a_l starts at the light model's ambient: a_cs + Σ a_l takes no add of its own
    sums = {"a": inp("Scene ambient") if key.lights else None, "d": None, "s": None}
    product = {}
    if products:
        with b.frame(f"GL_PRODUCTS{suffix}", f"{prefix}product "):
            base = b.vmath("MULTIPLY_ADD", mat["ambient"], inp("Scene ambient"), mat["emission"], name="e + a",
                           label="e_cm + a_cm·a_cs")
            for lk in key.lights:
                spotlit = SPOTLIT if lk.directional and lk.spot else ""
                for ch in ("ambient", "diffuse", "specular"):
                    product[lk.index, ch] = b.vmath("MULTIPLY", inp(f"L{lk.index} {spotlit}{ch}"), mat[ch],
                                                    name=f"L{lk.index} {ch}", label=f"L{lk.index} {ch}·{ch}_cm")
                if lk.directional or not (lk.spot or lk.attenuated):  # weight 1: the ambient is a constant
                    base = b.vmath("ADD", product[lk.index, "ambient"], base, name=f"+ L{lk.index} ambient",
                                   label=f"+ L{lk.index} a_l·a_cm")
        sums = {"p": base, "s": None}

    def add_products(i: int, weight, ndl, coef):
        a, d, s = (product[i, ch] for ch in ("ambient", "diffuse", "specular"))
        separate = key.separate_specular
        if weight is None:
            sums["p"] = b.vmath("MULTIPLY_ADD", d, ndl, sums["p"], name="sum d", label="+ (n·VP̂)·d_l·d_cm")
            if not separate:
                sums["p"] = b.vmath("MULTIPLY_ADD", s, coef, sums["p"], name="sum s", label="+ f·(n·ĥ)^s·s_l·s_cm")
        else:  # one weight for the light's whole colour
            own = b.vmath("MULTIPLY_ADD", d, ndl, a, name="own", label="a_l·a_cm + (n·VP̂)·d_l·d_cm")
            if not separate:
                own = b.vmath("MULTIPLY_ADD", s, coef, own, name="own s", label="+ f·(n·ĥ)^s·s_l·s_cm")
            sums["p"] = b.vmath("MULTIPLY_ADD", own, weight, sums["p"], name="sum", label="+ att·spot·(…)")
            if separate:
                coef = b.math("MULTIPLY", weight, coef, name="w coef")
        if separate:
            sums["s"] = (b.scale(s, coef, name="sum s", label="Σ att·spot·f·(n·ĥ)^s·s_l·s_cm") if sums["s"] is None
                         else b.vmath("MULTIPLY_ADD", s, coef, sums["s"], name="sum s",
                                      label="Σ att·spot·f·(n·ĥ)^s·s_l·s_cm"))

    def accumulate(term: str, colour, weight, label: str):
        prev = sums[term]
        if weight is None:
            sums[term] = colour if prev is None else b.vmath("ADD", colour, prev, name=f"sum {term}", label=label)
        elif prev is None:
            sums[term] = b.scale(colour, weight, name=f"sum {term}", label=label)
        else:
            sums[term] = b.vmath("MULTIPLY_ADD", colour, weight, prev, name=f"sum {term}", label=label)

    bound = None  # P^(1/s) = 2^(64/s), once per group: a constant Cycles folds (one-sided)
    if uses_pow(key) and normals_may_exceed_one(key):
        with b.frame(f"GL_SPECULAR_BOUND{suffix}", f"{prefix}bound "):
            bound = b.math("POWER", 2.0, b.math("DIVIDE", POW_BOUND_LOG2, mat["shininess"], name="64/s"),
                           name="P^(1/s)", label="2^(64/s) = P^(1/s)")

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
                ndh = b.vmath("DOT_PRODUCT", n, h, name="n.h", label="n·ĥ")
                if normals_may_exceed_one(key):  # min((n·ĥ)^s, P) as the base's bound: one Clamp
                    ndh = b.clamp(ndh, 0.0, bound, name="n.h+ bounded", label="clamp(n·ĥ, 0, P^(1/s))")
                else:
                    ndh = b.math("MAXIMUM", ndh, 0.0, name="n.h+", label="max(n·ĥ, 0)")
                pw = b.math("POWER", ndh, mat["shininess"], name="n.h^s", label="(n·ĥ)^shininess")
                coef = b.math("MULTIPLY", pw, lit, name="spec coef", label="f·(n·ĥ)^s")
            else:
                coef = lit  # shininess 0: 0⁰ = 1, the coefficient is f alone (Mesa's emit_degenerate_lit)
            if products:
                add_products(i, weight, ndl, coef)
                continue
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
        if "p" in sums:  # emit_lights' products: the sums are the colours
            prim, secondary = sums["p"], sums["s"]
        else:
            ambient = inp("Scene ambient") if sums["a"] is None else sums["a"]  # a_cs + Σ a_l
            prim = b.vmath("MULTIPLY_ADD", mat["ambient"], ambient, mat["emission"], name="e + a", label="e + a·(…)")
            secondary = None
        if has_lights and "p" not in sums:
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
