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
  VP̂ and constant spot factor of directional lights (computed on the CPU, as Mesa does), their
  half vector for the infinite viewer and a directional spot's colours times its factor (once
  per scene, not in every group), colours, attenuation factors, the eye.
- Material values reach the group node's inputs through drivers reading the material's
  custom properties.

Editing a number (a colour, an exponent, moving a light or the camera) therefore rebuilds
nothing; changing structure (a light becomes directional, shininess becomes 0, ...) changes
the key, and compile_scene() then builds (or finds) the right group.

A material worn by objects of different draw states holds one group node per distinct state
and picks the object's by its gl_pixel_state (pixel_variants.py; docs/blender-mapping.md).

compile_scene(..., build="uber") compiles the all-features baseline instead (uber.py).
The per-vertex and flat methods compute the same equation in geometry nodes (per_vertex.py).
"""
from __future__ import annotations

import json
import time
from dataclasses import dataclass, field, replace

import bpy

from . import clipping, colour_clamp, disposal, draw_keys, equation, group_cache, per_vertex, shear, user_nodes
from ...core.state import GLStateError
from .. import stored_state
from .drivers import (COS_CUTOFF, LEN_D, ROT_ROWS, drive_material_inputs, driven_nodes, eye_vars,
                      prop_var, quat_vars, rotated, revive, transform_var)
from .equation import group_inputs, material_sockets, rig_sockets, uses_pow
from .key import KEY_PROP, LightKey, StateKey
from .builder import Builder, count_nodes
from .pixel_variants import VARIANTS_PROP, pixel_variants, set_pixel_state, variants_text, variants_wired, wire_variants
from .retarget import retarget
from .user_nodes import EMISSION_NODE, MATERIAL_NODE, OUTPUT_NODE, RIG_NODE
from .uber import BUILD_PROP, build_uber_group, ensure_uber_group, ensure_uber_rig, uber_group_inputs  # noqa: F401
from .uber import uber_material_sockets

RIG_PROP = "gl_rig_key"
MATERIAL_NODES = user_nodes.NODE_NAMES  # the add-on's nodes in a material


# --- the lighting group -----------------------------------------------------------------------

def build_lighting_group(key: StateKey):
    key = key.canonical()
    tree = bpy.data.node_groups.new(key.name(), "ShaderNodeTree")
    tree[KEY_PROP] = key.to_json()
    stored_state.tag_own(tree, "lighting")
    tree.description = f"GL 2.1 fixed-function lighting, per pixel, for the state key {key.to_json()}"
    b = Builder(tree, names_looked_up=False)
    extra = ([("Culled", "NodeSocketFloat")] if key.cull else []) + ([clipping.OUTPUT] if key.clip else [])
    equation.add_group_sockets(b, group_inputs(key), [("Color", "NodeSocketColor")] + extra if extra else None)
    inp = b.group_input

    if not key.lighting:  # GL_LIGHTING off: the current colour
        if key.cull:
            _emit_culled(b, key, None)
        if key.clip:
            clipping.emit_clipped(b, b.node("ShaderNodeNewGeometry", "clip geometry", "Geometry").outputs["Position"],
                                  inp)
        with b.frame("GL_UNLIT", "unlit "):
            attr = b.node("ShaderNodeAttribute", "glColor", "glColor", attribute_type="GEOMETRY",
                          attribute_name=stored_state.ATTR_COLOR)
            b.group_output("Color", b.clamp01(attr.outputs["Color"], name="clamp"))
        b.layout()
        return tree

    has_lights = bool(key.lights)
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
                attr_name = stored_state.ATTR_NORMAL_UNIT if key.normal_mode == "normalize" else stored_state.ATTR_NORMAL
                attr = b.node("ShaderNodeAttribute", "normal attribute", f"n ({attr_name})",
                              attribute_type="GEOMETRY", attribute_name=attr_name)
                n_obj = attr.outputs["Vector"]
                # the columns of M⁻¹ dotted with n; not the Vector Transform of a NORMAL, which is
                # M⁻ᵀ·n normalised in Cycles but not in EEVEE (32/255 off under GL_NORMALIZE and a shear)
                n = b.combine(*(b.vmath("DOT_PRODUCT", c, n_obj, name=f"n.c{i}", label=f"(n·M⁻¹){'xyz'[i]}")
                                for i, c in enumerate(cols)), name="n M^-1", label="n·M⁻¹ (world)").outputs[0]
                if key.normal_mode == "rescale":
                    z = [b.separate(c, name=f"c{i} xyz")[2] for i, c in enumerate(cols)]
                    row = b.vmath("LENGTH", b.combine(*z, name="row 3", label="row 3 of M⁻¹"), name="|row 3|")
                    f = b.math("DIVIDE", 1.0, row, name="rescale factor", label="1/|row 3 of M⁻¹|")
                    n = b.scale(n, f, name="rescaled", label="GL_RESCALE_NORMAL")
                elif key.normal_mode == "normalize":
                    n = b.vmath("NORMALIZE", n, name="normalized", label="GL_NORMALIZE")
            if key.two_side:
                back = _gl_back(b, key, geo, cols)
        else:  # Blender's Normal: unit, and flipped towards the viewer on back faces
            if key.two_side:
                back = _gl_back(b, key, geo)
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
                colour_node.append(b.node("ShaderNodeAttribute", "glColor", f"glColor ({stored_state.ATTR_COLOR})",
                                          attribute_type="GEOMETRY", attribute_name=stored_state.ATTR_COLOR))
            return colour_node[0].outputs["Color"]

        def channel(face: str, ch: str):
            return current_colour() if key.tracks(face, ch) else inp(f"{face.capitalize()} {ch}")

        channels = ["emission", "ambient"] + (["diffuse", "specular"] if has_lights else [])
        channels += ["shininess"] if uses_pow(key) else []
        for ch in channels:
            front = channel("front", ch)
            if key.two_side:
                other = channel("back", ch)
                dt = "FLOAT" if ch == "shininess" else "VECTOR"
                mat[ch] = b.mix(dt, front, other, back, name=f"{ch} of face", label=f"{ch} (front/back)")
            else:
                mat[ch] = front
        pos = (_unsheared_position(b) if key.shear else geo("Position")) if equation.needs_position(key) else None

    if key.cull:
        _emit_culled(b, key, back, geo, cols if key.normal_source == "gl" else None)
    if key.clip:
        clipping.emit_clipped(b, geo("Position"), inp)
    eye = equation.emit_eye(b, key, pos, inp)

    sums = equation.emit_lights(b, key, n, pos, eye, mat, inp, products=equation.premultiplies(key))
    colour, _ = equation.emit_colours(b, key, sums, mat, inp, add=True)
    b.group_output("Color", colour)
    b.layout()
    return tree


def _unsheared_position(b: Builder):
    """A skewed projection's shading point before the shear (nodegen/shear.py): the stored
    object-space vertex, interpolated (the shear is linear: the same barycentrics), to world."""
    attr = b.node("ShaderNodeAttribute", "unsheared position", f"position before the shear ({shear.ATTR_POSITION})",
                  attribute_type="GEOMETRY", attribute_name=shear.ATTR_POSITION)
    return b.transform(attr.outputs["Vector"], "POINT", "OBJECT", "WORLD", name="P unsheared", label="P (world, unsheared)")


def _gl_back(b: Builder, key: StateKey, geo, cols=None):
    """1 on GL's back faces, else 0. GL's back is clockwise in the window (counter-clockwise
    under glFrontFace(GL_CW)): Cycles' Backfacing, unless the object mirrors (det M⁻¹ < 0: Blender
    keeps a mirrored object's normals outward, while GL's window winding turns). `cols`: the
    columns of M⁻¹ when the caller has them (with the scene's normals)."""
    if key.normal_source != "gl":  # Blender's Normal: its Backfacing is the facing the key lights by
        back = geo("Backfacing")
        return b.math("SUBTRACT", 1.0, back, name="back", label="back face (GL_CW)") if key.front_cw else back
    if cols is None:
        cols = [b.transform(e, "VECTOR", "WORLD", "OBJECT", name=f"M^-1 e{i}", label=f"column {i} of M⁻¹")
                for i, e in enumerate(((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)))]
    det = b.vmath("DOT_PRODUCT", cols[0], b.vmath("CROSS_PRODUCT", cols[1], cols[2], name="c1 x c2"),
                  name="det M^-1", label="det M⁻¹")
    if key.front_cw:  # glFrontFace(GL_CW): a clockwise front, as a mirror turns it
        mirrored = b.math("GREATER_THAN", det, 0.0, name="mirrored", label="det > 0 (GL_CW)")
    else:
        mirrored = b.math("LESS_THAN", det, 0.0, name="mirrored", label="det < 0")
    return b.math("ABSOLUTE", b.math("SUBTRACT", geo("Backfacing"), mirrored, name="xor"),
                  name="back", label="back face (GL)")


def _emit_culled(b: Builder, key: StateKey, back, geo=None, cols=None) -> None:
    """The "Culled" output: 1 on the faces GL_CULL_FACE culls (glCullFace), 0 elsewhere."""
    with b.frame("GL_CULL_FACE", "cull "):
        if key.cull == "front_and_back":
            b.group_output("Culled", 1.0)
            return
        if back is None:
            if geo is None:
                node = b.node("ShaderNodeNewGeometry", "geometry", "Geometry")
                geo = lambda output: node.outputs[output]  # noqa: E731
            back = _gl_back(b, key, geo, cols)
        b.group_output("Culled", back if key.cull == "back" else b.math("SUBTRACT", 1.0, back, name="front",
                                                                          label="front face (GL)"))


def find_group(key: StateKey, tree_type: str = "ShaderNodeTree"):
    """The group carrying this key: a key's text names its method, so per tree type there is one
    (the per-pixel lighting group or the per-vertex shade group; the per-vertex geometry group)."""
    text = key.canonical().to_json()
    for g in bpy.data.node_groups:
        if g.get(KEY_PROP) == text and g.bl_idname == tree_type and stored_state.is_own(g, "lighting"):
            return g
    return None


def ensure_group(key: StateKey, build=None, tree_type: str = "ShaderNodeTree", found: dict | None = None
                 ) -> tuple[object, bool]:
    """(group, created): the group of this key, built (by default the per-pixel lighting group)
    only if no group of that tree type carries the key yet. `found` ((key text, tree type) ->
    group, see group_index) spares a search of every node group per material."""
    text = key.canonical().to_json()
    g = found.get((text, tree_type)) if found is not None else find_group(key, tree_type)
    if g is not None:
        return g, False
    g = group_cache.build(key, build or build_lighting_group, tree_type)
    if found is not None:
        found[(text, tree_type)] = g
    return g, True


def group_index() -> dict:
    """(key text, tree type) -> group, for every group of ours carrying a key (the first of each,
    as find_group: a user's copy carries the key too, and is the user's)."""
    out = {}
    for g in bpy.data.node_groups:
        text = g.get(KEY_PROP)
        if text is not None and stored_state.is_own(g, "lighting"):
            out.setdefault((text, g.bl_idname), g)
    return out


# --- the scene rig ------------------------------------------------------------------------------

# the rig's outputs per light kind; a new number rebuilds every rig built before (a rig only gains
# outputs, so a group compiled before still finds all of its inputs). 2: directional half vectors
# and spotlit colours; 3: the shader rig's eye by drivers (it was a Vector Transform)
RIG_OUTPUTS = 3


def _rig_key_text(scene, lights, local_viewer: bool) -> str:
    return json.dumps({"scene": scene.name, "camera": scene.camera.name if scene.camera else None,
                       "local_viewer": local_viewer, "outputs": RIG_OUTPUTS,
                       "lights": [[l.obj.name, l.index, l.directional, l.spot, l.attenuated and not l.directional]
                                  for l in lights]}, sort_keys=True)


def _light_key(l: stored_state.LightData) -> LightKey:
    return LightKey(l.index, l.directional, l.spot, l.attenuated and not l.directional)


def _eye_by_drivers(b: Builder, vector, cam, local_viewer: bool) -> None:
    """The eye in world space from the camera's world transform: GL's +Z axis of eye space is the
    camera's +Z axis; a local viewer sits gl_eye_offset along it from the camera's origin. A
    camera of a general projection holds the GL eye itself (gl_eye_position, gl_eye_axis).
    Returns the eye axis (None with a local viewer only)."""
    if cam is None:
        for lv in ((True, False) if local_viewer == "both" else (local_viewer,)):
            b.group_output("Eye position" if lv else "Eye axis", (0.0, 0.0, 0.0 if lv else 1.0))
        return None if local_viewer is True else (0.0, 0.0, 1.0)
    q = quat_vars(cam)
    axis = [row[2] for row in ROT_ROWS]
    if local_viewer == "both":
        _eye_by_drivers(b, vector, cam, True)
        local_viewer = False
    if not local_viewer:
        if "gl_eye_axis" in cam:
            eye = vector("eye axis", rotated("a"), dict(q, **eye_vars(cam, "gl_eye_axis")))
        else:
            eye = vector("eye axis", axis, q)
        b.group_output("Eye axis", eye)
        return eye
    variables = dict(q, **{f"l{a}": transform_var(cam, f"LOC_{a.upper()}") for a in "xyz"})
    if "gl_eye_position" in cam:
        variables.update(eye_vars(cam, "gl_eye_position"))
        exprs = [f"l{a} + {r}" for a, r in zip("xyz", rotated("p"))]
    elif "gl_eye_offset" in cam:
        variables["o"] = prop_var(cam, '["gl_eye_offset"]')
        exprs = [f"l{a} - o*{axis[k]}" for k, a in enumerate("xyz")]  # in front = along −Z
    else:
        exprs = [f"l{a}" for a in "xyz"]
    b.group_output("Eye position", vector("eye", exprs, variables))
    return None


def build_rig(tree, scene, lights: list[stored_state.LightData], local_viewer: bool) -> bool:
    """(Re)fill `tree` with the scene's rig. Drivers read world transforms (TRANSFORMS variables,
    so they follow parents and constraints) and custom properties. Returns whether its outputs
    changed (unchanged outputs are kept, and so the links from it in trees using it)."""
    tree.animation_data_clear()
    tree.nodes.clear()
    b = Builder(tree)
    keys = tuple(_light_key(l) for l in lights)
    relinked = b.declare_outputs(rig_sockets(keys, local_viewer))

    rgb, value, vector = driven_nodes(b)

    with b.frame("GL_LIGHT_MODEL", "model "):
        b.group_output("Scene ambient", rgb("ambient", scene, "gl_ambient"))
        # the scene camera's transform by drivers, in shader and geometry rigs alike: a constant
        # for the render, so Cycles folds what depends on it alone (a directional light's ĥ for
        # the infinite viewer); a Vector Transform (camera → world) would run per shading point
        eye_axis = _eye_by_drivers(b, vector, scene.camera, local_viewer)
    for l, lk, p in zip(lights, keys, equation.light_prefixes(l.index for l in lights)):
        o = l.obj
        with b.frame(f"GL_LIGHT{l.index}" if p == f"L{l.index} " else f"GL_LIGHT{l.index} {o.name}", p):
            colours = {}
            for ch in ("ambient", "diffuse", "specular"):
                colours[ch] = rgb(ch, o, f"gl_{ch}")
                b.group_output(p + ch, colours[ch])
            q = quat_vars(o)
            if lk.directional:  # VP̂ = the object's +Z axis: a constant per light, on the CPU
                vp = vector("direction", [row[2] for row in ROT_ROWS], q)
                b.group_output(p + "direction", vp)
                if eye_axis is not None:  # ĥ for the infinite viewer: once here, not in every group
                    b.group_output(p + "half", b.vmath("NORMALIZE", b.vmath("ADD", vp, eye_axis, name="VP + e",
                                                                            label="VP̂ + ê"),
                                                       name="half", label="ĥ = normalize(VP̂ + ê)"))
                if lk.spot:  # −ŝ·VP̂ = −d̂_z in the light's own frame: a constant too
                    cos = f"max(-dz/{LEN_D}, 0)"
                    variables = {"dx": prop_var(o, '["gl_spot_direction"][0]'),
                                 "dy": prop_var(o, '["gl_spot_direction"][1]'),
                                 "dz": prop_var(o, '["gl_spot_direction"][2]'),
                                 "e": prop_var(o, '["gl_spot_exponent"]'), "c": prop_var(o, '["gl_spot_cutoff"]')}
                    factor = value("spot factor", f"pow({cos}, max(e, 0)) if {cos} >= {COS_CUTOFF} else 0", variables)
                    b.group_output(p + "spot factor", factor)
                    for ch, node in colours.items():
                        b.group_output(p + equation.SPOTLIT + ch, b.scale(node, factor, name=f"spotlit {ch}",
                                                                           label=f"spot·{ch}"))
            else:
                loc = {a: transform_var(o, f"LOC_{a.upper()}") for a in "xyz"}
                b.group_output(p + "position", vector("position", ["x", "y", "z"], loc))
                if lk.spot:
                    variables = dict(q, dx=prop_var(o, '["gl_spot_direction"][0]'),
                                     dy=prop_var(o, '["gl_spot_direction"][1]'),
                                     dz=prop_var(o, '["gl_spot_direction"][2]'))
                    exprs = [f"({r[0]}*dx + {r[1]}*dy + {r[2]}*dz)/{LEN_D}" for r in ROT_ROWS]
                    b.group_output(p + "spot direction", vector("spot direction", exprs, variables))
                    b.group_output(p + "spot exponent",  # never negative: no 0 to a negative power
                                   value("spot exponent", "max(e, 0)", {"e": prop_var(o, '["gl_spot_exponent"]')}))
                    b.group_output(p + "spot cos cutoff",
                                   value("spot cos cutoff", COS_CUTOFF, {"c": prop_var(o, '["gl_spot_cutoff"]')}))
                if lk.attenuated:
                    for k, which in enumerate(("constant", "linear", "quadratic")):
                        b.group_output(p + f"k{k}", value(f"k{k}", "v", {
                            "v": prop_var(o, f'["gl_{which}_attenuation"]')}))
    b.layout()
    return relinked


def ensure_rig(scene, lights, local_viewer: bool, tree_type: str = "ShaderNodeTree") -> tuple[object, bool, bool]:
    """(rig, rebuilt, relink): the scene's rig for shader trees (per pixel) or geometry trees (per
    vertex, flat); relink: the trees using it must link it again (a new tree, or new outputs)."""
    text = _rig_key_text(scene, lights, local_viewer)
    rig = next((g for g in bpy.data.node_groups if stored_state.is_own(g, "rig") and g.get("gl_scene") == scene.name
                and BUILD_PROP not in g and g.bl_idname == tree_type), None)
    if rig is not None and rig.get(RIG_PROP) == text:
        return rig, False, False
    old = None
    if rig is not None and rig.users:
        old, rig = rig, None  # built apart, then swapped in: every node added to a rig in use updates each user
    if rig is None:
        suffix = " mesh" if tree_type == "GeometryNodeTree" else ""
        rig = bpy.data.node_groups.new(f"GL scene {scene.name}{suffix}", tree_type)
        stored_state.tag_own(rig, "rig")
        rig["gl_scene"] = scene.name
    relinked = build_rig(rig, scene, lights, local_viewer)
    rig[RIG_PROP] = text
    if old is not None:  # the caller relinks its users (by socket name: a new tree's sockets are new)
        old.user_remap(rig)
        name = old.name
        old.name = f"{name[:50]} (retired)"
        disposal.retire(old)
        rig.name = name
        stored_state.tag_own(rig, "rig")  # under the name it now has: a group renamed since is a user's
        relinked = True
    return rig, True, relinked


# --- materials ----------------------------------------------------------------------------------

def wire_material(mat, group, rig, key: StateKey, uber: bool = False, variants=None, camera=None) -> None:
    """Rebuild the add-on's part of the material's tree: rig → lighting group → Emission
    (strength 1) → output. The user's own nodes are never deleted: the first time, they are
    kept unlinked in a frame (user_nodes.py, given back by Remove); later rebuilds replace only the
    add-on's nodes (custom property gl_lighting = "node") and their drivers, and restore links
    the user made between those and their own nodes."""
    tree = stored_state.node_tree(mat)
    if KEY_PROP in mat and user_nodes.STASH_PROP not in mat:  # wired before nodes were tagged: those are ours
        for name in MATERIAL_NODES:
            if name in tree.nodes and stored_state.GL_TAG not in tree.nodes[name]:
                tree.nodes[name][stored_state.GL_TAG] = user_nodes.NODE_TAG
    user_nodes.stash(mat, reserved_names=MATERIAL_NODES)
    kept = user_nodes.remove_gl_nodes(mat)
    b = Builder(tree)
    culled = clipped = None
    if variants is not None:
        colour, culled, clipped = wire_variants(b, mat, rig, variants, camera)
    else:
        node = b.node("ShaderNodeGroup", MATERIAL_NODE, group.name, node_tree=group)
        if key.lighting and rig is not None:  # per vertex, the values go to the mesh's tree instead
            rig_node = b.node("ShaderNodeGroup", RIG_NODE, rig.name, node_tree=rig)
            for name, _ in (uber_group_inputs() if uber else group_inputs(key)):
                if name in rig_node.outputs:
                    b.link(rig_node.outputs[name], node.inputs[name])
            drive_material_inputs(node, mat, uber_material_sockets() if uber else material_sockets(key))
        if key.clip:  # oblique near/far planes (clipping.py): from the camera, whatever the method
            clipping.drive_inputs(node, camera)
            clipped = node.outputs["Clipped"]
        colour = node.outputs["Color"]
    emission = b.node("ShaderNodeEmission", EMISSION_NODE, "Emission (strength 1)")
    emission.inputs["Strength"].default_value = 1.0
    b.link(colour, emission.inputs["Color"])
    out = b.node("ShaderNodeOutputMaterial", OUTPUT_NODE, target="ALL")
    if clipped is not None:  # clipped away by GL (clipping.py), or culled: nothing is written either way
        culled = clipped if culled is None else b.math("MAXIMUM", culled, clipped, name=f"{user_nodes.VARIANT_PREFIX}hidden",
                                                       label="culled or clipped")
    if culled is not None:  # GL_CULL_FACE: a culled face writes nothing, depth included: what is behind shows
        transparent = b.node("ShaderNodeBsdfTransparent", f"{user_nodes.VARIANT_PREFIX}transparent", "culled: nothing")
        shader = b.node("ShaderNodeMixShader", f"{user_nodes.VARIANT_PREFIX}culled", "culled faces")
        b.link(culled, shader.inputs["Fac"])
        b.link(emission.outputs[0], shader.inputs[1])
        b.link(transparent.outputs[0], shader.inputs[2])
        b.link(shader.outputs[0], out.inputs["Surface"])
    else:
        b.link(emission.outputs[0], out.inputs["Surface"])
    out.is_active_output = True  # over any Material Output of the user's
    for n in b.created:
        n[stored_state.GL_TAG] = user_nodes.NODE_TAG
    bounds = user_nodes.user_bounds(tree)  # the add-on's nodes go above the user's, which never move
    b.layout(nodes=b.created, origin=(0.0, 0.0) if bounds is None else (bounds[0], bounds[1] + 400.0))
    user_nodes.relink(mat, kept)
    if hasattr(mat, "cycles") and hasattr(mat.cycles, "emission_sampling"):
        mat.cycles.emission_sampling = "NONE"  # a display colour, not a light source: nothing to sample
    mat[KEY_PROP] = key.to_json()
    if variants is not None:
        mat[VARIANTS_PROP] = variants_text(variants)
    elif VARIANTS_PROP in mat:
        del mat[VARIANTS_PROP]


def _wired(mat, group, rig) -> bool:
    nodes = mat.node_tree.nodes
    node = nodes.get(MATERIAL_NODE)
    if node is None or node.node_tree != group or node.get(stored_state.GL_TAG) != user_nodes.NODE_TAG:
        return False
    out = nodes.get(OUTPUT_NODE)
    if out is None or not out.is_active_output:
        return False
    if rig is not None:
        rn = nodes.get(RIG_NODE)
        return rn is not None and rn.node_tree == rig
    return True


def retarget_material(mat, group, rig, key: StateKey) -> bool:
    """A material whose key changed but whose tree keeps its nodes: its group node computes the
    new key with `group` (retarget.py), the rig still feeds it; its tree keeps every node and the
    user's links. False when the tree is not as wire_material left it for this method (then it
    is rewired)."""
    tree = mat.node_tree
    node = tree.nodes.get(MATERIAL_NODE) if tree is not None else None
    if node is None or node.node_tree is None:
        return False
    try:
        old = StateKey.from_json(mat[KEY_PROP])
    except (KeyError, ValueError, TypeError):
        return False
    rig_node = tree.nodes.get(RIG_NODE)
    if rig_node is not None and rig_node.get(stored_state.GL_TAG) != user_nodes.NODE_TAG:
        rig_node = None
    if (old.method != key.method or old.clip or key.clip or old.shear != key.shear
            or (rig is None) != (rig_node is None) or not _wired(mat, node.node_tree, rig)):
        return False
    chain = {(l.from_node.name, l.to_node.name) for l in tree.links if not l.is_muted}
    if not {(MATERIAL_NODE, EMISSION_NODE), (EMISSION_NODE, OUTPUT_NODE)} <= chain:
        return False
    retarget(tree, node, group, rig_node, key, old, mat, material_sockets=None if rig is not None else [])
    mat[KEY_PROP] = key.to_json()
    return True


@dataclass
class CompileResult:
    keys: dict = field(default_factory=dict)  # material name -> StateKey
    groups: dict = field(default_factory=dict)  # group name -> {"created": bool, "nodes": int, "key": str}
    rig: str | None = None
    rig_rebuilt: bool = False
    rig_relink: bool = False  # the rig is a new tree or has new outputs: the trees using it are relinked
    rewired: list = field(default_factory=list)
    seconds: float = 0.0

    def to_dict(self) -> dict:
        return {"keys": {m: k.to_json() for m, k in self.keys.items()}, "groups": self.groups, "rig": self.rig,
                "rig_rebuilt": self.rig_rebuilt, "rig_relink": self.rig_relink, "rewired": self.rewired, "seconds": self.seconds}


def material_key(mat, settings: stored_state.SceneSettings, lights, method: str, normal_source: str) -> StateKey:
    pair = stored_state.read_material(mat)  # every value the drivers read, validated
    return StateKey(method=method, lighting=settings.lighting,
                    lights=tuple(_light_key(l) for l in lights), local_viewer=settings.local_viewer,
                    two_side=settings.two_side, separate_specular=settings.separate_specular,
                    front_shininess_zero=pair.front.shininess == 0.0,
                    back_shininess_zero=pair.back.shininess == 0.0,
                    normal_mode=settings.normal_mode, normal_source=normal_source,
                    color_material_face=settings.color_material.face if settings.color_material.enabled else "",
                    color_material_mode=settings.color_material.mode if settings.color_material.enabled else "",
                    ).canonical()


def scene_materials(scene) -> list:
    seen, out = set(), []
    for obj in scene.objects:
        for slot in getattr(obj, "material_slots", ()):
            m = slot.material
            if stored_state.is_gl_material(m) and m.name not in seen:
                seen.add(m.name)
                out.append(m)
    return out


def unwire_material(mat) -> list[str]:
    """Undo wire_material: the add-on's nodes and drivers go, the user's nodes come back as they
    were (user_nodes.restore), the material is no longer compiled. Returns recorded nodes that the
    user deleted meanwhile. The GL values (gl_front_* ...) stay unless the caller removes them."""
    missing = user_nodes.restore(mat)
    for name in (KEY_PROP, stored_state.GL_TAG, VARIANTS_PROP):
        if name in mat:
            del mat[name]
    return missing


BUILDS = ("specialised", "uber")


def _record(res: CompileResult, group, created: bool, key_text: str) -> None:
    if group.name not in res.groups:
        res.groups[group.name] = {"created": created, "nodes": len([n for n in group.nodes if n.bl_idname != "NodeFrame"]),
                                  "key": key_text, "by_type": count_nodes(group), "tree": group.bl_idname,
                                  "from_cache": created and group_cache.appended(group)}


def scene_mesh_objects(scene) -> list:
    return [o for o in scene.objects if o.type == "MESH"
            and any(stored_state.is_gl_material(s.material) for s in o.material_slots)]


def _counter(progress, total: int):
    done = [0]

    def step():
        done[0] += 1
        progress(done[0], total)
    return step


def _driven_trees(scene, rig, mats) -> list:
    """Every tree of the scene holding the add-on's drivers: the rig, the materials' trees, the
    GL modifiers' trees."""
    trees = [rig] if rig is not None else []
    trees += [m.node_tree for m in mats if m.node_tree is not None]
    for obj in scene_mesh_objects(scene):
        mod = per_vertex.our_modifier(obj)
        if mod is not None:
            trees.append(mod.node_group)
    return trees


def _other_scene_key(other, mat, normal_source: str):
    """The key `mat` compiles to in another scene, or None if that scene's GL state is invalid."""
    try:
        settings = stored_state.read_scene(other)
        lights = [l for l in stored_state.scene_lights(other) if l.enabled] if settings.lighting else []
        return replace(material_key(mat, settings, lights, stored_state.scene_method(other), normal_source),
                       clip=scene_clips(other), shear=bool(shear.scene_shear(other))).canonical()
    except GLStateError:
        return None


def _uses(scene, mat) -> bool:
    return any(sl.material == mat for o in scene.objects for sl in getattr(o, "material_slots", ()))


def check_shared(scene, mats, keys: dict, method: str, normal_source: str = "gl") -> None:
    """One material has one node tree, and one object one GL modifier: what this compile wires
    must not change what another scene showing the same material or object renders. Allowed when
    the tree is the same for both (the same key, and no scene's rig inside it: per vertex, or
    unlit); else refused before anything changes (GLStateError), naming both scenes."""
    for m in mats:
        for other in bpy.data.scenes:
            if other == scene or not _uses(other, m):
                continue
            theirs = _other_scene_key(other, m, normal_source)
            ours = keys[m.name]
            rig_inside = (method == "pixel" and ours.lighting) or (theirs is not None and theirs.method == "pixel"
                                                                   and theirs.lighting)
            if theirs is None or theirs != ours or rig_inside:
                raise GLStateError(
                    f"materials[{m.name!r}]", f"in scenes {scene.name!r} and {other.name!r}",
                    f"one material has one node tree, and compiling it for scene {scene.name!r} "
                    f"({ours.name()}) would change how scene {other.name!r} renders "
                    f"({theirs.name() if theirs else 'invalid GL state'}); give each scene its own copy of the "
                    "material (Object > Relations > Make Single User > Materials), or light both per vertex "
                    "with the same GL state")
    if method in per_vertex.METHODS:
        names = {m.name for m in mats if keys[m.name].lighting}
        elsewhere = _elsewhere(scene)
        for obj in scene.objects:
            if obj.type != "MESH" or not any(sl.material is not None and sl.material.name in names
                                             for sl in obj.material_slots):
                continue
            check_one_scene(scene, obj, elsewhere)


def _elsewhere(scene) -> dict:
    """{object pointer: the first other scene holding it}, read once for all objects:
    Object.users_scene lists every scene's objects for each object it is asked about (1000
    objects: 0.16 s of a compile)."""
    out = {}
    for other in bpy.data.scenes:
        if other != scene:
            for o in other.objects:
                out.setdefault(o.as_pointer(), other)
    return out


def check_one_scene(scene, obj, elsewhere: dict | None = None) -> None:
    """Lit per vertex, an object's GL modifier reads one scene's rig: the object may not be in
    another scene too (GLStateError). elsewhere: _elsewhere(scene), when checking many objects."""
    if elsewhere is None:
        others = [s for s in obj.users_scene if s != scene]
    else:
        others = [elsewhere[obj.as_pointer()]] if obj.as_pointer() in elsewhere else []
    if others:
        raise GLStateError(
            f"objects[{obj.name!r}]", f"in scenes {scene.name!r} and {others[0].name!r}",
            "lit per vertex, an object's GL modifier reads one scene's lights and camera; give the "
            "other scene its own copy of the object (Object > Relations > Make Single User > Object)")


def check_scene(scene, mats=None, method: str | None = None, normal_source: str = "gl") -> dict:
    """Everything compile_scene() reads, validated before it writes anything: the scene's GL state,
    its lights, every material's values and key, and what is shared with other scenes. Returns
    {material name: StateKey} for `mats` (by default the scene's GL materials)."""
    return _checked(scene, mats, method, normal_source)[0]


def _checked(scene, mats, method, normal_source):
    """check_scene's keys, the objects' draw keys it read (object_draws), per pixel their
    pixel_variants (else empty), and whether the scene's camera clips (oblique planes) and shears
    (a skew): what compile_scene goes on with."""
    method = method or stored_state.scene_method(scene)
    mats = scene_materials(scene) if mats is None else mats
    settings = stored_state.read_scene(scene)
    lights = [l for l in stored_state.scene_lights(scene) if l.enabled] if settings.lighting else []
    clip, sheared = scene_clips(scene), bool(shear.scene_shear(scene))
    keys = {m.name: replace(material_key(m, settings, lights, method, normal_source), clip=clip,
                            shear=sheared).canonical() for m in mats}
    per_object = object_draws(scene, method, normal_source)
    variants = ({}, {}, {})
    if per_object is not None and method == "pixel":  # the first variant's: the key the material is stored with
        variants = pixel_variants(per_object, mats, draw_keys.rig_lights(per_object), clip, sheared)
        keys.update({n: vs[0].key for n, vs in variants[0].items() if vs})
    elif per_object is not None:
        keys.update(shade_keys(per_object, [m for m in mats if m.name in keys], clip))
    check_shared(scene, mats, keys, method, normal_source)
    return keys, per_object, variants, clip, sheared


def object_draws(scene, method: str, normal_source: str):
    """Each object's draw keys (draw_keys.py) when any object has draw state of its own, else None
    (a one-state scene compiles as it always has). Per pixel, a material selects among the groups
    of the draw states of the objects wearing it (pixel_variants)."""
    objects = scene_mesh_objects(scene)
    if not any(draw_keys.has_overrides(o) for o in objects):
        return None
    return draw_keys.object_keys(scene, objects, method, normal_source)


def _object_keys(obj, draw_of: dict, keys: dict) -> list:
    """The state keys an object is drawn with: its own draw's, or its GL materials' keys."""
    if obj.name in draw_of:
        return list(draw_of[obj.name].keys.values())
    return [keys[m.name] for m in (sl.material for sl in obj.material_slots)
            if stored_state.is_gl_material(m) and m.name in keys]


def _unlit_out_of_range(obj, draw_of: dict, keys: dict) -> bool:
    """Per pixel, lighting off, with a glColor outside [0, 1]: the object needs its colours
    clamped per vertex (colour_clamp.py)."""
    ks = _object_keys(obj, draw_of, keys)
    return bool(ks) and all(k.method == "pixel" and not k.lighting for k in ks) and colour_clamp.needs_clamp(obj)


def shade_keys(objs, mats, clip: bool = False) -> dict:
    """{material name: the key of its shade group} over the objects wearing it."""
    return {m.name: replace(draw_keys.shade_key([o.keys[m.name] for o in objs if m.name in o.keys]), clip=clip)
            for m in mats}


def scene_clips(scene) -> bool:
    """Does the scene's camera clip per shading point (oblique near/far planes: gl_clip_z/w)?"""
    return stored_state.read_clip_rows(scene.camera) is not None


def compile_scene(scene, method: str | None = None, normal_source: str = "gl",
                  build: str = "specialised", progress=None, share_trees: bool = False) -> CompileResult:
    """Compile every GL material of the scene; builds only groups whose key is new.
    method "smooth" / "flat": GL's per-vertex colours in each mesh's modifier (per_vertex.py);
    "pixel": the equation per shading point in the material. build="uber": every lit material
    gets the one all-features per-pixel group instead (uber.py); unlit materials keep their
    (three-node) group, which has nothing to switch. progress(done, total) is called after each
    material and each object. share_trees: objects whose modifier trees would be copies reading
    nothing of their own object share one (per_vertex.Templates; the checker's compile)."""
    method = method or stored_state.scene_method(scene)
    if build not in BUILDS:
        raise ValueError(f"build {build!r}: must be one of {', '.join(BUILDS)}")
    if build == "uber" and normal_source != "gl":
        raise ValueError("the uber build reads the scene's normals (normal_source 'gl') only")
    if build == "uber" and method != "pixel":
        raise ValueError(f"the uber build is per pixel only (method {method!r})")
    t0 = time.perf_counter()
    settings = stored_state.read_scene(scene)
    if build == "uber" and settings.lighting and settings.color_material.enabled:
        raise ValueError("the uber build has no GL_COLOR_MATERIAL: compile with build='specialised'")
    lights = [l for l in stored_state.scene_lights(scene) if l.enabled] if settings.lighting else []
    res = CompileResult()
    mats = scene_materials(scene)
    keys, draws, (variants, numbers, states), clip, sheared = _checked(scene, mats, method, normal_source)
    lit_per_vertex = method in per_vertex.METHODS
    if draws is not None and build == "uber":
        raise ValueError("the uber build has no per-object draw state: compile with build='specialised'")
    shear_camera = scene.camera if sheared else None
    if (clip or shear_camera is not None) and build == "uber":
        raise ValueError("the uber build has no clipping on oblique near/far planes and no skew: compile with "
                         "build='specialised'")
    if shear_camera is not None and normal_source != "gl":
        raise ValueError("under a skewed projection Blender's normals are sheared: compile with normal_source 'gl'")
    viewer = settings.local_viewer
    if draws is not None:
        lights, viewer = draw_keys.rig_lights(draws), draw_keys.rig_viewers(draws)
    rig = None
    uber = build == "uber"
    if any(k.lighting for k in keys.values()) or (draws and any(
            k.lighting or o.draw.cull_face != "none" for o in draws for k in o.keys.values())):
        if uber:
            rig, res.rig_rebuilt, res.rig_relink = ensure_uber_rig(scene, lights, settings)
        else:
            rig, res.rig_rebuilt, res.rig_relink = ensure_rig(
                scene, lights, viewer, "GeometryNodeTree" if lit_per_vertex else "ShaderNodeTree")
        res.rig = rig.name
    mesh_groups = {}
    found = group_index()
    objects = scene_mesh_objects(scene)
    step = (lambda: None) if progress is None else _counter(progress, len(mats) + len(objects))
    for m in mats:
        key = keys[m.name]
        vs = variants.get(m.name)
        if vs and (len(vs) > 1 or not vs[0].plain):  # per pixel, objects of several draw states
            wired, stale = [], res.rig_relink
            for v, n in zip(vs, numbers[m.name]):
                group, created = ensure_group(v.key, found=found)
                _record(res, group, created, v.key.to_json())
                wired.append((v, group, n))
                stale = stale or created
            if stale or not variants_wired(m, rig, wired):
                wire_material(m, wired[0][1], rig, key, variants=wired, camera=scene.camera)
                res.rewired.append(m.name)
            res.keys[m.name] = key
            step()
            continue
        if lit_per_vertex:
            if draws is None:  # else each object's own keys' groups (below)
                mesh_key = replace(key, clip=False)  # clipping is per pixel, in the material (shade group)
                mesh_groups[m.name], created = ensure_group(mesh_key, per_vertex.build_mesh_group, "GeometryNodeTree",
                                                            found)
                _record(res, mesh_groups[m.name], created, mesh_key.to_json())
            group, created = ensure_group(key, per_vertex.build_shade_group, found=found)
            material_rig = None
        elif uber and key.lighting:
            group, created = ensure_uber_group(method)
            material_rig = rig
        else:
            group, created = ensure_group(key, found=found)
            material_rig = rig if key.lighting else None
        _record(res, group, created, group.get(BUILD_PROP) if uber and key.lighting else key.to_json())
        stale = (res.rig_relink and material_rig is not None) or created or m.get(KEY_PROP) != key.to_json() \
            or VARIANTS_PROP in m
        if stale or not _wired(m, group, material_rig):
            if uber or VARIANTS_PROP in m or not retarget_material(m, group, material_rig, key):
                wire_material(m, group, material_rig, key, uber=uber and key.lighting, camera=scene.camera)
            res.rewired.append(m.name)
        res.keys[m.name] = key
        step()
    draw_of = {o.obj.name: o for o in draws} if draws is not None else {}
    # objects needing the same new tree get copies of the first, or share it (per_vertex.Templates)
    templates = per_vertex.Templates(share=share_trees)
    for obj in objects:
        step()
        if lit_per_vertex and obj.name in draw_of:
            o = draw_of[obj.name]
            entries = []
            for m in o.keys:
                group, created = ensure_group(o.keys[m], per_vertex.build_mesh_group, "GeometryNodeTree", found)
                _record(res, group, created, o.keys[m].to_json())
                entries.append((bpy.data.materials[m], group, o.keys[m]))
            draw = {"stores": {m: per_vertex.outputs(keys[m]) for m in o.keys}, "cw": o.draw.front_face == "cw",
                    "ambient": o.draw.ambient}
            if o.vertex_materials:  # glMaterial per vertex: attributes in place of the material's drivers
                draw["vertex_materials"] = dict(sorted(o.vertex_materials.items()))
            placed = draw_keys.socket_map(o, lights)
            if placed:  # the rig's outputs of the placements this object sees
                draw["lights"] = placed
            if o.draw.cull_face != "none":
                draw["cull"] = o.draw.cull_face
                draw["ortho"] = scene.camera is not None and scene.camera.data.type == "ORTHO"
                if scene.camera is not None and stored_state.read_eye_frame(scene.camera) is not None:
                    draw["camera"] = scene.camera.name  # a projection matrix: facing in the camera's image
            if per_vertex.ensure_modifier(obj, entries, rig, relink=res.rig_relink, draw=draw,
                                           templates=templates, shear_camera=shear_camera):
                res.rewired.append(obj.name)
        elif lit_per_vertex:
            entries = [(m, mesh_groups[m.name], replace(keys[m.name], clip=False)) for m in
                       dict.fromkeys(s.material for s in obj.material_slots if stored_state.is_gl_material(s.material))]
            if per_vertex.ensure_modifier(obj, entries, rig, relink=res.rig_relink, templates=templates,
                                           shear_camera=shear_camera):
                res.rewired.append(obj.name)
        elif any(k.lighting and k.lights and k.normal_mode == "normalize" and k.normal_source == "gl"
                 for k in _object_keys(obj, draw_of, keys)):
            if per_vertex.ensure_unit_normal_modifier(obj, templates, shear_camera):  # GL_NORMALIZE's weights
                res.rewired.append(obj.name)
        elif _unlit_out_of_range(obj, draw_of, keys):  # glColor clamped per vertex (§2.14.8), then any shear
            if colour_clamp.ensure_clamp_modifier(obj, templates, shear_camera):
                res.rewired.append(obj.name)
        elif shear_camera is not None:  # per pixel, a skewed projection: the shear alone
            if per_vertex.ensure_unit_normal_modifier(obj, templates, shear_camera, unit=False):
                res.rewired.append(obj.name)
        elif per_vertex.remove_modifier(obj, dispose=disposal.retire):
            res.rewired.append(obj.name)
        set_pixel_state(obj, states.get(obj.name))
    for tree in _driven_trees(scene, rig, mats):
        revive(tree)
    res.seconds = time.perf_counter() - t0
    return res
