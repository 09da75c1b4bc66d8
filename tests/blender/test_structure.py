"""The compiler's output: canonical keys, minimal trees per key, sharing, no rebuild on edits."""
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
        ["L0 ambient", "L0 diffuse", "L0 specular", "L0 direction"]


def test_positional_light_without_cone_or_attenuation():
    g = compiler.build_lighting_group(StateKey(lights=(LightKey(0),)))
    light = ops(g, "GL_LIGHT0")
    assert light.count(("ShaderNodeVectorMath", "NORMALIZE")) == 2  # VP̂ and ĥ
    assert ("ShaderNodeVectorMath", "LENGTH") not in light and ("ShaderNodeMath", "DIVIDE") not in light
    assert not any("spot" in n for n in names(g))


def test_spot_and_attenuation_appear_only_with_their_bits():
    g = compiler.build_lighting_group(StateKey(lights=(LightKey(1, spot=True, attenuated=True),)))
    light = [n.name for n in g.nodes if n.parent and n.parent.label == "GL_LIGHT1"]
    for part in ("L1 spot cos", "L1 spot pow", "L1 spot outside", "L1 spot", "L1 d", "L1 attenuation", "L1 att spot"):
        assert part in light
    spot_only = compiler.build_lighting_group(StateKey(lights=(LightKey(1, spot=True),)))
    assert "L1 attenuation" not in names(spot_only) and "L1 spot" in names(spot_only)
    directional_spot = compiler.build_lighting_group(StateKey(lights=(LightKey(0, True, spot=True),)))
    assert "L0 spot pow" not in names(directional_spot)  # a constant factor from the rig
    assert "L0 spot factor" in [i.name for i in directional_spot.interface.items_tree]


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
    assert "sum secondary" not in names(single) and "sum + s" in names(single)
    assert {"sum secondary", "sum secondary clamped", "sum colour sum", "sum final"} <= set(names(separate))


def test_normal_modes_emit_their_own_step():
    none = names(compiler.build_lighting_group(StateKey(lights=(D0,))))
    rescale = names(compiler.build_lighting_group(StateKey(lights=(D0,), normal_mode="rescale")))
    normalize = compiler.build_lighting_group(StateKey(lights=(D0,), normal_mode="normalize"))
    assert "surface rescale factor" in rescale and "surface rescale factor" not in none
    assert "surface normalized" in names(normalize) and "surface normalized" not in none
    assert normalize.nodes["surface normal attribute"].attribute_name == "gl_normal_unit"


# exact node counts (frames excluded) per key: the structure, documented; see docs/blender-mapping.md.
# Without GL_NORMALIZE each light with a pow has one more node: min((n·ĥ)^s, 2^64) (equation.POW_BOUND)
NODE_COUNTS = {
    StateKey(lights=(D0,)): 28,
    StateKey(lights=(D0,), front_shininess_zero=True): 21,
    StateKey(lights=(LightKey(0),)): 30,
    StateKey(lights=(LightKey(0, attenuated=True),)): 37,
    StateKey(lights=(LightKey(0, spot=True),)): 38,
    StateKey(lights=(LightKey(1, spot=True, attenuated=True),)): 43,
    StateKey(lights=(LightKey(0, True, spot=True),)): 31,
    StateKey(lights=(D0,), local_viewer=True): 30,
    StateKey(lights=(D0,), two_side=True): 40,
    StateKey(lights=(D0,), separate_specular=True): 31,
    StateKey(lights=(D0,), normal_mode="rescale"): 35,
    StateKey(lights=(D0,), normal_mode="normalize"): 28,
    StateKey(lights=(D0, LightKey(1))): 43,
    StateKey(lights=()): 4,
    StateKey(lighting=False): 3,
}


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
        expected = ["GL_SURFACE"] + viewer + [f"GL_LIGHT{l.index}" for l in key.lights] + ["GL_SUM"]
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
