"""The compiler's output: canonical keys, minimal trees per key, sharing, no rebuild on edits."""
import json

import pytest

from blender_helpers import require_bpy, scene_dict

bpy = require_bpy()

from gl_lighting.blender.nodegen import builder, compiler
from gl_lighting.blender.scene_io import importer  # noqa: E402
from gl_lighting.blender.nodegen.key import LightKey, StateKey  # noqa: E402
from gl_lighting.core import scene as sc  # noqa: E402

D0 = LightKey(0, directional=True)


def names(tree):
    return [n.name for n in tree.nodes]


def ops(tree, frame=None):
    """(bl_idname, operation) of every node, optionally inside one frame."""
    out = []
    for n in tree.nodes:
        if n.bl_idname == "NodeFrame" or (frame and (n.parent is None or n.parent.label != frame)):
            continue
        out.append((n.bl_idname, getattr(n, "operation", None)))
    return out


# --- keys -----------------------------------------------------------------------------------

def test_key_canonicalisation_drops_what_cannot_matter():
    assert StateKey(lighting=False, two_side=True, lights=(D0,)).canonical() == StateKey(lighting=False)
    assert StateKey(lights=(LightKey(0, True, attenuated=True),)).canonical().lights == (D0,)
    assert StateKey(lights=(D0,), back_shininess_zero=True).canonical().back_shininess_zero is False
    assert StateKey(lights=(), local_viewer=True, normal_mode="rescale").canonical() == StateKey(lights=())
    a = StateKey(lights=(LightKey(3), D0))
    assert a.canonical().lights == (D0, LightKey(3)) and StateKey.from_json(a.to_json()) == a.canonical()


def test_vertex_material_is_kept_only_where_it_changes_the_tree():
    """glMaterial per vertex per pixel (pixel_variants): the group must not multiply the material
    into each light's colours; two-sided, without lights or per vertex there are no products."""
    k = StateKey(lights=(D0,), vertex_material=True)
    assert k.canonical().vertex_material and k.name() == "GL pixel none L0d vm"
    assert not compiler.equation.premultiplies(k) and compiler.equation.premultiplies(StateKey(lights=(D0,)))
    for other in (StateKey(lights=(D0,), two_side=True, vertex_material=True),
                  StateKey(lights=(), vertex_material=True), StateKey(method="smooth", lights=(D0,), vertex_material=True)):
        assert not other.canonical().vertex_material
    assert "vertex_material" not in StateKey(lights=(D0,)).to_json()  # keys without it keep their text
    assert StateKey.from_json(k.to_json()) == k


def test_key_of_core_state_drops_disabled_lights():
    from gl_lighting.blender.nodegen import key

    s = sc.scene_from_dict(scene_dict(lights=[{"index": 0, "enabled": False},
                                              {"index": 2, "position": [0, 0, 3, 1], "spot_cutoff": 30}]))
    k = key.from_gl(s.gl_state(), s.material_pair("m"))
    assert k.lights == (LightKey(2, directional=False, spot=True),)
    assert k.name() == "GL pixel none L2ps"


# --- minimal trees --------------------------------------------------------------------------

def test_directional_light_has_no_distance_spot_or_attenuation_nodes():
    g = compiler.build_lighting_group(StateKey(lights=(D0,)))
    light = ops(g, "GL_LIGHT0")
    assert ("ShaderNodeVectorMath", "LENGTH") not in light  # no distance
    assert ("ShaderNodeVectorMath", "SUBTRACT") not in light  # VP̂ comes precomputed from the rig
    assert not any("spot" in n or "attenuation" in n for n in names(g))
    assert [i.name for i in g.interface.items_tree if i.item_type == "SOCKET" and i.name.startswith("L0")] == \
        ["L0 ambient", "L0 diffuse", "L0 specular", "L0 direction", "L0 half"]  # ĥ: a constant, from the rig
    assert "Eye axis" not in [i.name for i in g.interface.items_tree]  # no light computes ĥ itself
    assert "surface geometry" not in names(g)  # no positional light, no local viewer: P is not read


def test_positional_light_without_cone_or_attenuation():
    g = compiler.build_lighting_group(StateKey(lights=(LightKey(0),)))
    light = ops(g, "GL_LIGHT0")
    assert light.count(("ShaderNodeVectorMath", "NORMALIZE")) == 2  # VP̂ and ĥ
    assert ("ShaderNodeVectorMath", "LENGTH") not in light and ("ShaderNodeMath", "DIVIDE") not in light
    assert not any("spot" in n for n in names(g))


def test_spot_and_attenuation_appear_only_with_their_bits():
    g = compiler.build_lighting_group(StateKey(lights=(LightKey(1, spot=True, attenuated=True),)))
    light = [n.name for n in g.nodes if n.parent and n.parent.label == "GL_LIGHT1"]
    for part in ("L1 spot cos", "L1 spot pow", "L1 spot outside", "L1 spot", "L1 d", "L1 att spot"):
        assert part in light
    assert "L1 attenuation" not in light  # spot / (k0 + k1·d + k2·d²): one divide
    spot_only = compiler.build_lighting_group(StateKey(lights=(LightKey(1, spot=True),)))
    assert "L1 attenuation" not in names(spot_only) and "L1 spot" in names(spot_only)
    attenuated = compiler.build_lighting_group(StateKey(lights=(LightKey(1, attenuated=True),)))
    assert "L1 attenuation" in names(attenuated) and "L1 att spot" not in names(attenuated)
    directional_spot = compiler.build_lighting_group(StateKey(lights=(LightKey(0, True, spot=True),)))
    assert "L0 spot pow" not in names(directional_spot)  # a constant factor, in the rig's colours
    assert [i.name for i in directional_spot.interface.items_tree if i.name.startswith("L0")] == \
        ["L0 spotlit ambient", "L0 spotlit diffuse", "L0 spotlit specular", "L0 direction", "L0 half"]


def test_shininess_zero_has_no_half_vector_and_no_pow():
    g = compiler.build_lighting_group(StateKey(lights=(D0, LightKey(1)), front_shininess_zero=True))
    assert ("ShaderNodeMath", "POWER") not in ops(g)
    assert not any(n.endswith("h unit") for n in names(g))
    assert "Eye axis" not in [i.name for i in g.interface.items_tree]
    # two-sided with a shiny back: pow is needed, and the front's 0 uses Blender's pow(x, 0) = 1
    g2 = compiler.build_lighting_group(StateKey(lights=(D0,), two_side=True, front_shininess_zero=True))
    assert ("ShaderNodeMath", "POWER") in ops(g2)


def test_one_sided_has_no_back_material_and_no_backfacing():
    g = compiler.build_lighting_group(StateKey(lights=(D0,)))
    items = [i.name for i in g.interface.items_tree]
    assert not any(i.startswith("Back") for i in items) and "surface back" not in names(g)
    assert not any(n.bl_idname == "ShaderNodeMix" and n.data_type == "FLOAT" for n in g.nodes)
    g2 = compiler.build_lighting_group(StateKey(lights=(D0,), two_side=True))
    assert "surface back" in names(g2) and "Back diffuse" in [i.name for i in g2.interface.items_tree]


def test_secondary_colour_only_with_separate_specular():
    single = compiler.build_lighting_group(StateKey(lights=(D0,)))
    separate = compiler.build_lighting_group(StateKey(lights=(D0,), separate_specular=True))
    # one-sided, the sums are the colours (equation.premultiplies): the specular goes into the
    # primary sum, or into a sum of its own, clamped on its own
    assert "L0 sum s" in names(single) and "sum secondary clamped" not in names(single)
    assert single.nodes["L0 sum s"].inputs[2].links[0].from_node.name == "L0 sum d"  # onto the primary
    assert {"sum secondary clamped", "sum colour sum", "sum final"} <= set(names(separate))
    assert separate.nodes["L0 sum s"].operation == "SCALE"  # a sum of its own
    two = names(compiler.build_lighting_group(StateKey(lights=(D0,), two_side=True, separate_specular=True)))
    assert "sum secondary" in two and "sum + s" not in two and "sum + s" in names(
        compiler.build_lighting_group(StateKey(lights=(D0,), two_side=True)))


def test_normal_modes_emit_their_own_step():
    none = names(compiler.build_lighting_group(StateKey(lights=(D0,))))
    rescale = names(compiler.build_lighting_group(StateKey(lights=(D0,), normal_mode="rescale")))
    normalize = compiler.build_lighting_group(StateKey(lights=(D0,), normal_mode="normalize"))
    assert "surface rescale factor" in rescale and "surface rescale factor" not in none
    assert "surface normalized" in names(normalize) and "surface normalized" not in none
    assert normalize.nodes["surface normal attribute"].attribute_name == "gl_normal_unit"


# exact node counts (frames excluded) per key: the structure, documented; see docs/blender-mapping.md.
# Derived by hand from the emitters, by frame (io = Group Input + Group Output = 2):
# - GL_SURFACE, the scene's normal n·M⁻¹: 3 Vector Transform (columns of M⁻¹) + the normal attribute
#   + 3 dot products + Combine XYZ = 8; + Geometry (Position) when a positional light or a local
#   viewer reads P: 9. GL_RESCALE_NORMAL +7 (3 Separate XYZ, Combine, Length, Divide, Scale),
#   GL_NORMALIZE +1 (Normalize). Two-sided: + det M⁻¹ (Cross, Dot), mirrored (Less Than), back
#   (Subtract, Absolute), Geometry (Backfacing), sign (Multiply Add), ±n (Scale), and a front/back
#   Mix per material channel (emission, ambient, diffuse, specular, shininess) = 8 + 13 = 21.
# - GL_SPECULAR_BOUND, without GL_NORMALIZE (normals may be longer than 1) and with a pow: P^(1/s)
#   = 2^(64/s) (Divide, Power) = 2 per group (equation.POW_BOUND); each light's max(n·ĥ, 0) is
#   then the Clamp to [0, P^(1/s)], so a light costs the same with or without it.
# One-sided, no glColor channel (equation.premultiplies: the material's colours go into each
# light's before the sums):
# - GL_PRODUCTS: e_cm + a_cm·a_cs (Multiply Add) 1, per light a_l·a_cm, d_l·d_cm, s_l·s_cm (3
#   Multiply), per light of weight 1 (directional, or positional without cone and attenuation) the
#   Add of its ambient product: directional or plain positional 4, weighted 3.
# - a directional light, infinite viewer (ĥ from the rig): n·VP̂, max, f, n·ĥ, max, pow, f·pow = 7,
#   + d and s (2 Multiply Add onto the colour) = 9. A directional spot the same (its constant
#   factor is in the rig's spotlit colours): 9. Shininess 0: n·VP̂, max, f + 2 = 5. Separate
#   specular: the d Multiply Add, s a Scale (the first light) or Multiply Add into its own sum: 9.
# - a positional light: VP (Subtract), VP̂ (Normalize), n·VP̂, max, f, ĥ (Add, Normalize), n·ĥ, max,
#   pow, f·pow = 11, + 2 Multiply Add = 13. Attenuation +3 (Length, 2 Multiply Add) + 1 (Divide: att,
#   or spot/den with a cone); a cone +5 (Dot, clamped Multiply, Power, Greater Than, Mix); with a
#   weight the light's colour is a_l·a_cm + d·(n·VP̂) + s·coef (2 Multiply Add) and the weight
#   multiplies it into the sum once (1 Multiply Add), 3 instead of 2: attenuated 13 + 4 + 1 = 18,
#   spot 13 + 5 + 1 = 19, spot and attenuation 13 + 3 + 5 + 1 + 1 = 23.
# - a local viewer: ê = normalize(E − P) (GL_VIEWER: Subtract, Normalize) = 2, and the directional
#   light computes ĥ itself (Add, Normalize): 11.
# - GL_SUM: the sum is the colour: clamp (Mix) = 1; separate specular: 2 clamps, the colour sum
#   (Add), its clamp = 4.
# Two-sided (the material is picked per pixel: no products):
# - a directional light: 7 + its Σ terms: a_cs + a_l (Add), d and s (Scale for the first light,
#   Multiply Add after) = 10; GL_SUM: e + a·(a_cs + Σ a_l), + d·Σ, + s·Σ (3 Multiply Add), clamp = 4.
# No lights: GL_SUM e + a, clamp = 2.
NODE_COUNTS = {
    StateKey(lights=(D0,)): 8 + 2 + 4 + 1 + 2 + 9 + 1,  # 27
    StateKey(lights=(D0,), front_shininess_zero=True): 8 + 2 + 4 + 1 + 5 + 1,  # 21
    StateKey(lights=(LightKey(0),)): 9 + 2 + 4 + 1 + 2 + 13 + 1,  # 32
    StateKey(lights=(LightKey(0, attenuated=True),)): 9 + 2 + 3 + 1 + 2 + 18 + 1,  # 36
    StateKey(lights=(LightKey(0, spot=True),)): 9 + 2 + 3 + 1 + 2 + 19 + 1,  # 37
    StateKey(lights=(LightKey(1, spot=True, attenuated=True),)): 9 + 2 + 3 + 1 + 2 + 23 + 1,  # 41
    StateKey(lights=(LightKey(0, True, spot=True),)): 8 + 2 + 4 + 1 + 2 + 9 + 1,  # 27
    StateKey(lights=(D0,), local_viewer=True): 9 + 2 + 2 + 4 + 1 + 2 + 11 + 1,  # 32
    StateKey(lights=(D0,), two_side=True): 21 + 2 + 2 + 10 + 4,  # 39
    StateKey(lights=(D0,), separate_specular=True): 8 + 2 + 4 + 1 + 2 + 9 + 4,  # 30
    StateKey(lights=(D0,), normal_mode="rescale"): 8 + 7 + 2 + 4 + 1 + 2 + 9 + 1,  # 34
    StateKey(lights=(D0,), normal_mode="normalize"): 8 + 1 + 2 + 4 + 1 + 9 + 1,  # 26
    StateKey(lights=(D0, LightKey(1))): 9 + 2 + 1 + 4 + 4 + 2 + 9 + 13 + 1,  # 45 (products 1 + 4 + 4)
    StateKey(lights=()): 2 + 2,  # 4
    StateKey(lighting=False): 3,
}

# Of those, the nodes Cycles runs per shading point (builder.per_point_nodes): all but the group's
# I/O and what depends on its inputs alone (drivers and the rig: constants Cycles folds), i.e. the
# products, the specular bound of one-sided keys, and a_cs + a_l of unweighted lights two-sided.
PER_POINT = {
    StateKey(lights=(D0,)): 27 - 2 - 5 - 2,  # 18
    StateKey(lights=(LightKey(1, spot=True, attenuated=True),)): 41 - 2 - 4 - 2,  # 33
    StateKey(lights=(D0,), two_side=True): 39 - 2 - 1,  # 36: the Mix of s makes the bound per point
    StateKey(lights=(D0, LightKey(1))): 45 - 2 - 9 - 2,  # 32
    StateKey(lights=(D0,), normal_mode="normalize"): 26 - 2 - 5,  # 19: no bound under GL_NORMALIZE
}


@pytest.mark.parametrize("key", list(PER_POINT), ids=[k.name() for k in PER_POINT])
def test_per_point_nodes_per_key(key):
    assert builder.per_point_nodes(compiler.build_lighting_group(key)) == PER_POINT[key]


@pytest.mark.parametrize("key", list(NODE_COUNTS), ids=[k.name() for k in NODE_COUNTS])
def test_node_count_per_key(key):
    g = compiler.build_lighting_group(key)
    assert sum(builder.count_nodes(g).values()) == NODE_COUNTS[key]
    assert g.name == key.name() and StateKey.from_json(g["gl_state_key"]) == key.canonical()
    frames = [n.label for n in g.nodes if n.bl_idname == "NodeFrame"]
    if not key.lighting:
        expected = ["GL_UNLIT"]
    else:
        viewer = ["GL_VIEWER"] if key.local_viewer and compiler.uses_pow(key) else []
        products = ["GL_PRODUCTS"] if compiler.equation.premultiplies(key) else []
        bound = ["GL_SPECULAR_BOUND"] if compiler.uses_pow(key) and key.normal_mode != "normalize" else []
        expected = (["GL_SURFACE"] + viewer + products + bound + [f"GL_LIGHT{l.index}" for l in key.lights]
                    + ["GL_SUM"])
    assert frames == expected


def test_layout_runs_left_to_right():
    g = compiler.build_lighting_group(StateKey(lights=(LightKey(1, spot=True, attenuated=True),), two_side=True))
    for link in g.links:
        assert link.from_node.location_absolute[0] < link.to_node.location_absolute[0], \
            (link.from_node.name, link.to_node.name)


# --- sharing and edits --------------------------------------------------------------------

def two_materials_scene():
    d = scene_dict()
    d["materials"]["twin"] = d["materials"]["m"]  # same values, hence the same key
    d["materials"]["matte"] = {"front": {"diffuse": [0.5, 0.5, 0.5, 1.0]}}  # shininess 0: another key
    d["objects"] = [dict(d["objects"][0], name=n, material=m) for n, m in (("a", "m"), ("b", "twin"), ("c", "matte"))]
    return sc.scene_from_dict(d)


def test_materials_with_the_same_key_share_one_group():
    built = importer.build_scene(two_materials_scene(), method="pixel")
    trees = {name: mat.node_tree.nodes[compiler.MATERIAL_NODE].node_tree for name, mat in built.materials.items()}
    assert trees["m"] == trees["twin"] and trees["matte"] != trees["m"]
    assert trees["matte"].name.endswith("s0f")
    lighting_groups = [g for g in bpy.data.node_groups if "gl_state_key" in g]
    assert len(lighting_groups) == 2
    rig = built.materials["m"].node_tree.nodes[compiler.RIG_NODE].node_tree
    assert all(m.node_tree.nodes[compiler.RIG_NODE].node_tree == rig for m in built.materials.values())


def test_recompiling_unchanged_scene_touches_nothing():
    built = importer.build_scene(two_materials_scene(), method="pixel")
    again = compiler.compile_scene(built.scene)
    assert again.rewired == [] and not again.rig_rebuilt
    assert not any(g["created"] for g in again.groups.values())


def test_editing_numbers_rebuilds_nothing_and_changes_the_render():
    from gl_lighting.blender.scene_io import exact_render

    built = importer.build_scene(sc.scene_from_dict(scene_dict()), method="pixel")
    group = built.materials["m"].node_tree.nodes[compiler.MATERIAL_NODE].node_tree
    before_ptr, before_nodes = group.as_pointer(), names(group)
    a = exact_render.render(built.scene).rgba
    light0 = next(o for o in built.lights if o["gl_index"] == 0)
    light0["gl_diffuse"] = [0.05, 0.6, 0.05, 1.0]  # a colour
    light1 = next(o for o in built.lights if o["gl_index"] == 1)
    light1.location.x += 0.5  # a position
    built.materials["m"]["gl_front_specular"] = [0.1, 0.1, 0.1, 1.0]  # a material value
    res = compiler.compile_scene(built.scene)
    assert res.rewired == [] and not res.rig_rebuilt and not any(g["created"] for g in res.groups.values())
    assert group.as_pointer() == before_ptr and names(group) == before_nodes
    b = exact_render.render(built.scene).rgba
    diff = abs(b[..., 1] - a[..., 1]).max()
    assert diff > 0.05  # the drivers carried the edits into the render


def test_changing_structure_switches_group():
    built = importer.build_scene(sc.scene_from_dict(scene_dict()), method="pixel")
    light1 = next(o for o in built.lights if o["gl_index"] == 1)
    light1["gl_spot_cutoff"] = 180.0
    res = compiler.compile_scene(built.scene)
    assert res.rig_rebuilt and res.rewired == ["m"]
    assert list(res.groups) == ["GL pixel none L0d L1pa"] and res.groups["GL pixel none L0d L1pa"]["created"]


def test_every_driver_is_a_valid_simple_expression():
    built = importer.build_scene(sc.scene_from_dict(scene_dict(light_model={"local_viewer": True})), method="pixel")
    trees = [m.node_tree for m in built.materials.values()] + [g for g in bpy.data.node_groups]
    drivers = [fc.driver for t in trees if t.animation_data for fc in t.animation_data.drivers]
    assert len(drivers) > 40
    assert all(d.is_simple_expression and d.is_valid for d in drivers)
    lighting = [g for g in bpy.data.node_groups if "gl_state_key" in g]
    assert all(g.animation_data is None or not g.animation_data.drivers for g in lighting)  # pure functions


def test_a_rig_built_before_the_half_vectors_is_rebuilt_with_them():
    """A rig of a file compiled before directional lights took ĥ (and a directional spot its
    spotlit colours) from the rig has neither output and an older key text: the next compile
    rebuilds it, and the group reads them again (else ĥ would be an unlinked 0)."""
    d = scene_dict()
    d["lights"].append({"index": 2, "position": [0.0, 0.0, 1.0, 0.0], "spot_direction": [0.0, 0.0, -1.0],
                        "spot_cutoff": 60.0, "spot_exponent": 2.0, "diffuse": [0.2, 0.1, 0.1, 1.0]})
    built = importer.build_scene(sc.scene_from_dict(d), method="pixel")
    mat = built.materials["m"]
    rig = mat.node_tree.nodes[compiler.RIG_NODE].node_tree
    # as the previous rig was: no "half" nor "spotlit" outputs, its key text without "outputs"
    for item in [i for i in rig.interface.items_tree if i.item_type == "SOCKET"
                 and (i.name.endswith(" half") or " spotlit " in i.name)]:
        rig.interface.remove(item)
    text = json.loads(rig[compiler.RIG_PROP])
    del text["outputs"]
    rig[compiler.RIG_PROP] = json.dumps(text, sort_keys=True)
    group_node = mat.node_tree.nodes[compiler.MATERIAL_NODE]
    assert not group_node.inputs["L0 half"].is_linked
    res = compiler.compile_scene(built.scene)
    assert res.rig_rebuilt and res.rig_relink
    group_node = mat.node_tree.nodes[compiler.MATERIAL_NODE]
    for name in ("L0 half", "L2 half", "L2 spotlit ambient", "L2 spotlit diffuse", "L2 spotlit specular"):
        link = group_node.inputs[name].links[0]
        assert link.from_node.name == compiler.RIG_NODE and link.from_socket.name == name
