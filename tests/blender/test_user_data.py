"""The user's own data survives the add-on's operators: a node the user copied from one of ours,
a modifier of theirs that happens to be called "GL lighting", a damaged record of their nodes
(refused whole, before Remove changes anything), a material shared with another scene. From the
factory startup file, looked at in the same session."""
import json

import pytest

from blender_helpers import id_props, require_bpy, tree_snapshot

bpy = require_bpy()

from gl_lighting import cli  # noqa: E402
from gl_lighting.blender import stored_state  # noqa: E402
from gl_lighting.blender.nodegen import compiler, per_vertex, user_nodes  # noqa: E402
from gl_lighting.blender.scene_io import exporter  # noqa: E402
from gl_lighting.core.state import GLStateError  # noqa: E402
from test_stored_state_checks import factory, render_against  # noqa: E402


@pytest.fixture(autouse=True)
def registered(addon):
    yield addon


def escaped(text):
    for c in "[]().'":
        text = text.replace(c, "\\" + c)
    return text


def test_the_add_on_node_names_are_the_ones_the_stash_frees():
    assert user_nodes.NODE_NAMES == compiler.MATERIAL_NODES


def shift_d(tree, node):
    """What Shift+D makes of a node in the node editor: the same type and settings, the custom
    properties copied (the add-on's tag among them), a new unique name. (The node editor's
    operator needs a window, which the bpy module has not.)"""
    copy = tree.nodes.new(node.bl_idname)
    if hasattr(node, "node_tree"):
        copy.node_tree = node.node_tree
    for k in node.keys():
        copy[k] = node[k]
    copy.location = (node.location[0] + 40.0, node.location[1] - 40.0)
    copy.name = node.name  # taken: Blender makes it unique ("GL emission.001")
    return copy


def test_a_users_copy_of_a_gl_node_survives_recompile_and_remove():
    scene, light, mat = factory(method="vertex")
    tree = mat.node_tree
    emission = tree.nodes[compiler.EMISSION_NODE]
    copy = shift_d(tree, emission)
    name = copy.name
    assert name != compiler.EMISSION_NODE and copy.get(stored_state.GL_TAG) == "node"
    mix = tree.nodes.new("ShaderNodeMixShader")
    tree.links.new(copy.outputs[0], mix.inputs[1])
    light.gl_light.spot = False  # a structural change: the add-on's nodes are rebuilt
    assert tree.nodes[compiler.MATERIAL_NODE].node_tree.name == "GL smooth none L0p shade"
    assert name in tree.nodes and any(l.from_node.name == name and l.to_node == mix for l in tree.links)
    assert bpy.ops.gl_lighting.apply(scope="SCENE") == {"FINISHED"}
    assert name in tree.nodes
    assert bpy.ops.gl_lighting.remove(scope="SCENE") == {"FINISHED"}
    assert name in tree.nodes and mix.name in tree.nodes  # the user's, kept
    assert compiler.EMISSION_NODE not in tree.nodes


def test_a_users_modifier_called_gl_lighting_is_left_alone(tmp_path, capsys):
    def user_modifier():  # the user's, by chance of the same name
        bevel = bpy.data.objects["Cube"].modifiers.new(per_vertex.MODIFIER, "BEVEL")
        bevel.width, bevel.segments = 0.1, 2

    scene, light, mat = factory(method="vertex", before_apply=user_modifier)
    cube = bpy.data.objects["Cube"]
    before = [(m.name, m.type) for m in cube.modifiers if not per_vertex._ours(m)]
    ours = per_vertex.our_modifier(cube)
    assert ours is not None and ours.name != per_vertex.MODIFIER and cube.modifiers[-1] == ours
    assert cube.modifiers[per_vertex.MODIFIER].type == "BEVEL" and cube.modifiers[per_vertex.MODIFIER].width == pytest.approx(0.1)
    light.gl_light.spot = False  # a light edit recompiles without a traceback
    light.gl_light.light_type = "DIRECTIONAL"
    assert per_vertex.our_modifier(cube) == cube.modifiers[-1]
    intended = exporter.export_scene(scene).scene  # the bevelled mesh, as Cycles renders it
    stats, _, _ = render_against(scene, intended, "smooth")
    assert stats.pixels > 300 and stats.max_error_255 <= 0.5
    path = tmp_path / "bevel.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    assert bpy.ops.gl_lighting.remove(scope="SCENE") == {"FINISHED"}
    assert [(m.name, m.type) for m in cube.modifiers] == before
    capsys.readouterr()
    assert cli.main(["check", str(path), "--out", str(tmp_path / "out")]) == 0, capsys.readouterr()


DAMAGES = [
    ("not JSON", lambda text: text[: len(text) // 2], "is not valid JSON"),
    ("a list", lambda text: "[]", "must be a JSON object"),
    ("nested", lambda text: "[" * 100000 + "]" * 100000, "is not valid JSON"),
    ("location", lambda text: _edit(text, lambda r: r["nodes"][next(iter(r["nodes"]))].update(location="here")),
     "location = 'here': must be a list of 2 finite numbers"),
    ("links", lambda text: _edit(text, lambda r: r["links"].append(["a", "b"])), "must be [from node, from socket"),
    ("sampling", lambda text: _edit(text, lambda r: r.update(emission_sampling="LOUD")),
     "emission_sampling = 'LOUD': must be one of"),
    ("renamed", lambda text: _edit(text, lambda r: r.update(renamed={"x": 3})), "renamed['x'] = 3: must be a node name"),
]


def _edit(text, change):
    rec = json.loads(text)
    change(rec)
    return json.dumps(rec)


def data_snapshot():
    """What Remove could change: every material's tree and custom properties, every object's
    modifiers and mesh attributes, the node groups."""
    plain = id_props
    return {"materials": {m.name: (tree_snapshot(m.node_tree), plain(m)) for m in bpy.data.materials},
            "objects": {o.name: ([(md.name, md.type, getattr(md, "node_group", None) and md.node_group.name)
                                  for md in o.modifiers],
                                 sorted(a.name for a in o.data.attributes) if o.type == "MESH" else None)
                        for o in bpy.data.objects},
            "groups": sorted(g.name for g in bpy.data.node_groups)}


@pytest.mark.parametrize("what, damage, message", DAMAGES, ids=[d[0] for d in DAMAGES])
def test_a_damaged_record_is_refused_before_remove_changes_anything(what, damage, message):
    scene, light, mat = factory(method="vertex")
    mat[user_nodes.STASH_PROP] = damage(mat[user_nodes.STASH_PROP])
    before = data_snapshot()
    with pytest.raises(RuntimeError) as e:
        bpy.ops.gl_lighting.remove(scope="SCENE")
    text = str(e.value)
    assert "Traceback" not in text and "materials['Material'].gl_original_nodes" in text and message in text, text
    assert data_snapshot() == before


def test_an_object_in_two_scenes_lit_per_vertex_is_refused_naming_the_other_scene():
    """Lit per vertex, the Cube's modifier reads one scene's rig: linked into two more scenes
    (with the same light and method, so its material would compile the same for each) it is
    refused, naming the first other scene that holds it, and its modifiers are left as they were."""
    scene, light, _ = factory(method="vertex")
    cube = bpy.data.objects["Cube"]
    for name in ("Second", "Third"):
        other = bpy.data.scenes.new(name)
        other.collection.objects.link(cube)
        other.collection.objects.link(light)
        other["gl_method"] = "vertex"
    before = [m.name for m in cube.modifiers]
    with pytest.raises(GLStateError, match=escaped("objects['Cube'] = \"in scenes 'Scene' and 'Second'\"")
                       + ".*give the other scene its own copy of the object"):
        compiler.compile_scene(scene)
    assert [m.name for m in cube.modifiers] == before
    for name in ("Second", "Third"):
        bpy.data.scenes[name].collection.objects.unlink(cube)
    compiler.compile_scene(scene)  # in one scene again: compiled
    assert per_vertex.our_modifier(cube) is not None


def test_a_material_shared_by_two_scenes_is_never_compiled_wrong_for_either():
    """Scene 'Scene' lights the factory Cube per vertex; a second scene shows the same Material
    on its own mesh, lit per pixel. One material has one tree: compiling the second scene would
    change how the first renders, so it is refused, and the first still renders GL's answer."""
    scene, light, mat = factory(method="vertex")
    intended = exporter.export_scene(scene).scene
    other = bpy.data.scenes.new("Other")
    me = bpy.data.meshes.new("other")
    me.from_pydata([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [], [(0, 1, 2)])
    me.materials.append(mat)
    obj = bpy.data.objects.new("other", me)
    other.collection.objects.link(obj)
    other.collection.objects.link(light)  # the same GL light
    other["gl_method"] = "pixel"
    with pytest.raises(GLStateError, match=escaped("materials['Material'] = \"in scenes 'Other' and 'Scene'\"")
                       + ".*one material has one node tree"):
        compiler.compile_scene(other)
    stats, _, _ = render_against(scene, intended, "smooth")
    assert stats.pixels > 300 and stats.max_error_255 <= 0.5
    other["gl_method"] = "vertex"  # the same key in both, no scene's rig in the tree: one tree serves both
    compiler.compile_scene(other)
    stats, _, _ = render_against(scene, intended, "smooth")
    assert stats.max_error_255 <= 0.5


def test_a_duplicated_object_gets_its_own_gl_modifier_tree():
    """Shift+D on a lit object copies our modifier with the original's tree: the copy gets a tree
    of its own (rebuilding the shared one for the copy would change the original), and a second
    compile rebuilds nothing."""
    scene, light, mat = factory(method="vertex")
    cube = bpy.data.objects["Cube"]
    twin = cube.copy()  # what Shift+D makes (the mesh copied too: Duplicate Data's default)
    twin.data = cube.data.copy()
    twin.name = "Cube twin"
    scene.collection.objects.link(twin)
    twin.location.x += 2.5
    assert per_vertex.our_modifier(twin).node_group == per_vertex.our_modifier(cube).node_group
    first = compiler.compile_scene(scene)
    a, b = per_vertex.our_modifier(cube).node_group, per_vertex.our_modifier(twin).node_group
    assert a != b and a["gl_object"] == "Cube" and b["gl_object"] == "Cube twin"
    assert "Cube twin" in first.rewired and "Cube" not in first.rewired
    assert compiler.compile_scene(scene).rewired == []
    intended = exporter.export_scene(scene).scene
    stats, _, _ = render_against(scene, intended, "smooth")
    assert stats.pixels > 300 and stats.max_error_255 <= 0.5


def test_a_users_copy_of_a_gl_node_group_is_never_reused_nor_deleted():
    """Duplicating a data-block copies its custom properties (the tag, the state key): the copy,
    with its new name, is the user's."""
    scene, light, mat = factory(method="pixel")
    ours = mat.node_tree.nodes[compiler.MATERIAL_NODE].node_tree
    mine = ours.copy()  # the data-block menu's Duplicate
    mine.nodes.new("ShaderNodeMath").label = "my edit"
    name, our_name = mine.name, ours.name
    assert name != our_name and mine.get(stored_state.GL_TAG) == "lighting"
    assert bpy.ops.gl_lighting.remove(scope="SCENE") == {"FINISHED"}
    assert name in bpy.data.node_groups and our_name not in bpy.data.node_groups  # ours, unused, went
    assert bpy.ops.gl_lighting.apply(scope="SCENE") == {"FINISHED"}
    used = mat.node_tree.nodes[compiler.MATERIAL_NODE].node_tree
    assert used.name != name and not any(n.label == "my edit" for n in used.nodes)
    assert any(n.label == "my edit" for n in bpy.data.node_groups[name].nodes)
