"""Apply / Remove / Set Up Exact Render: idempotent, the user's nodes kept and given back exactly,
bad input refused whole, undo (which does work headless with the bpy wheel, for operators called
with undo=True, as the UI calls them)."""
import math

import pytest

from blender_helpers import require_bpy, scene_dict, tree_snapshot

bpy = require_bpy()

from gl_lighting.blender import stored_state
from gl_lighting.blender.nodegen import compiler, user_nodes  # noqa: E402

FRAME_LABEL = "Original nodes (GL Lighting)"


@pytest.fixture(autouse=True)
def registered(addon):
    yield addon


def user_material(name="painted"):
    """A user's tree with everything Remove must give back: a chain, a frame with a child, a muted
    link, a second (inactive) output, a node holding a name the add-on uses, a driver."""
    mat = bpy.data.materials.new(name)
    nt = stored_state.node_tree(mat)
    bsdf = nt.nodes["Principled BSDF"]
    coord = nt.nodes.new("ShaderNodeTexCoord")
    noise = nt.nodes.new("ShaderNodeTexNoise")
    ramp = nt.nodes.new("ShaderNodeValToRGB")
    coord.location, noise.location, ramp.location = (-900, 300), (-700, 300), (-500, 300)
    nt.links.new(coord.outputs["Object"], noise.inputs["Vector"])
    nt.links.new(noise.outputs["Fac"], ramp.inputs["Fac"])
    nt.links.new(ramp.outputs["Color"], bsdf.inputs["Base Color"])
    frame = nt.nodes.new("NodeFrame")
    frame.label = "my frame"
    rough = nt.nodes.new("ShaderNodeValue")
    rough.parent = frame
    rough.location = (-400, -200)
    link = nt.links.new(rough.outputs[0], bsdf.inputs["Roughness"])
    link.is_muted = True
    other_out = nt.nodes.new("ShaderNodeOutputMaterial")
    other_out.name = compiler.OUTPUT_NODE  # collides with the add-on's own node name
    other_out.location = (400, -300)
    nt.links.new(bsdf.outputs[0], other_out.inputs["Surface"])
    nt.nodes["Material Output"].is_active_output = True
    fc = rough.outputs[0].driver_add("default_value")
    fc.driver.expression = "0.25"
    mat.cycles.emission_sampling = "FRONT"
    return mat


def mesh_with(mat, name="obj", location=(0, 0, 0)):
    bpy.ops.mesh.primitive_uv_sphere_add(segments=12, ring_count=6, location=location)
    obj = bpy.context.object
    obj.name = name
    obj.data.materials.append(mat)
    return obj


def select_only(*objs):
    for o in bpy.context.view_layer.objects:
        o.select_set(False)
    for o in objs:
        o.select_set(True)
    bpy.context.view_layer.objects.active = objs[0]


def add_lights():
    """LIGHT0 directional, LIGHT1 a positional spot; the selection is left as it was."""
    selected, active = list(bpy.context.selected_objects), bpy.context.view_layer.objects.active
    bpy.ops.gl_lighting.light_add(index=0, directional=True)
    bpy.ops.gl_lighting.light_add(index=1)
    l1 = bpy.context.object
    l1.location = (2, -2, 2)
    l1.gl_light.diffuse = (0.5, 0.4, 0.3, 1.0)
    l1.gl_light.spot = True
    if selected:
        select_only(*([active] if active in selected else []), *[o for o in selected if o != active])
    return l1


def scene_snapshot():
    return {"groups": sorted(g.name for g in bpy.data.node_groups),
            "materials": {m.name: tree_snapshot(m.node_tree) for m in bpy.data.materials},
            "gl": {m.name: {k: (m[k].to_list() if hasattr(m[k], "to_list") else m[k]) for k in m.keys()
                            if k.startswith("gl_")} for m in bpy.data.materials}}


def test_apply_keeps_user_nodes_unlinked_in_a_frame():
    mat = user_material()
    before = tree_snapshot(mat.node_tree)
    select_only(mesh_with(mat))
    add_lights()
    assert bpy.ops.gl_lighting.apply(scope="SELECTED") == {"FINISHED"}
    nt = mat.node_tree
    frame = nt.nodes[user_nodes.STASH_FRAME]
    assert frame.label == FRAME_LABEL
    users = [n for n in nt.nodes if not user_nodes.is_gl_node(n)]
    assert {n.name for n in users} == set(before["nodes"]) - {compiler.OUTPUT_NODE} | {"GL output (user)"}
    assert all(n.parent is not None for n in users)  # in the frame (or in their own frame, inside it)
    assert not any(not user_nodes.is_gl_node(l.from_node) and not user_nodes.is_gl_node(l.to_node) for l in nt.links)
    assert nt.nodes[compiler.OUTPUT_NODE].get(stored_state.GL_TAG) == "node" and nt.nodes[compiler.OUTPUT_NODE].is_active_output
    assert not nt.nodes["Material Output"].is_active_output
    for n in users:  # nobody moved on screen
        assert tuple(round(v, 3) for v in n.location_absolute) == before["nodes"][
            "GL output" if n.name == "GL output (user)" else n.name][2]
    assert mat.cycles.emission_sampling == "NONE"
    assert any(fc.data_path.startswith('nodes["Value"]') for fc in nt.animation_data.drivers)  # the user's driver


def test_apply_twice_is_idempotent():
    mat = user_material()
    select_only(mesh_with(mat), mesh_with(bpy.data.materials.new("plain"), "b", (3, 0, 0)))
    add_lights()
    bpy.ops.gl_lighting.apply(scope="SELECTED")
    first = scene_snapshot()
    n_groups = len(bpy.data.node_groups)
    bpy.ops.gl_lighting.apply(scope="SELECTED")
    bpy.ops.gl_lighting.apply(scope="SCENE")
    assert scene_snapshot() == first
    assert len(bpy.data.node_groups) == n_groups
    assert not any(n.name.endswith(".001") for m in bpy.data.materials for n in m.node_tree.nodes)
    assert not any(g.name.endswith(".001") for g in bpy.data.node_groups)


def test_remove_restores_the_user_tree_exactly():
    mat = user_material()
    before = tree_snapshot(mat.node_tree)
    obj = mesh_with(mat)
    select_only(obj)
    add_lights()
    bpy.ops.gl_lighting.apply(scope="SELECTED")
    assert tree_snapshot(mat.node_tree) != before
    assert obj.data.attributes.get(stored_state.ATTR_NORMAL) is not None
    assert bpy.ops.gl_lighting.remove(scope="SELECTED") == {"FINISHED"}
    assert tree_snapshot(mat.node_tree) == before
    assert mat.cycles.emission_sampling == "FRONT"
    assert not stored_state.is_gl_material(mat) and user_nodes.STASH_PROP not in mat and compiler.KEY_PROP not in mat
    assert obj.data.attributes.get(stored_state.ATTR_NORMAL) is None and obj.data.attributes.get(stored_state.ATTR_COLOR) is None
    assert not [g for g in bpy.data.node_groups if g.get(stored_state.GL_TAG)]  # nothing left unused
    # Apply again brings the same GL state back (values kept by default) ...
    bpy.ops.gl_lighting.apply(scope="SELECTED")
    bpy.ops.gl_lighting.remove(scope="SELECTED", keep_values=False)
    assert tree_snapshot(mat.node_tree) == before
    assert not [k for k in mat.keys() if k.startswith("gl_")]  # ... or nothing of the add-on stays


def test_remove_after_user_edits_keeps_their_new_nodes():
    mat = user_material()
    select_only(mesh_with(mat))
    bpy.ops.gl_lighting.apply(scope="SELECTED")
    extra = mat.node_tree.nodes.new("ShaderNodeMath")  # added after Apply
    bpy.ops.gl_lighting.remove(scope="SELECTED")
    assert extra.name in mat.node_tree.nodes


def test_structural_recompile_keeps_user_links_to_the_gl_nodes():
    mat = user_material()
    obj = mesh_with(mat)
    select_only(obj)
    l1 = add_lights()
    bpy.ops.gl_lighting.apply(scope="SELECTED")
    nt = mat.node_tree
    mix = nt.nodes.new("ShaderNodeMixRGB")
    nt.links.new(nt.nodes[compiler.MATERIAL_NODE].outputs["Color"], mix.inputs[1])
    l1.gl_light.spot = False  # a new key: the add-on's nodes are rebuilt
    assert nt.nodes[compiler.MATERIAL_NODE].node_tree.name == "GL smooth none L0d L1p s0f shade"
    assert any(l.to_node == mix and l.from_node.name == compiler.MATERIAL_NODE for l in nt.links)


@pytest.mark.parametrize("field, value, message", [
    ("gl_spot_cutoff", 95.0, "gl_spot_cutoff = 95: must be in [0, 90] or exactly 180 (GL_INVALID_VALUE)"),
    ("gl_linear_attenuation", -0.5, "gl_linear_attenuation = -0.5: must be >= 0 (GL_INVALID_VALUE)"),
    ("gl_spot_exponent", 129.0, "gl_spot_exponent = 129: must be in [0, 128] (GL_INVALID_VALUE)"),
])
def test_bad_light_input_is_refused_and_nothing_is_half_applied(field, value, message, tmp_path):
    mats = [user_material("a"), bpy.data.materials.new("b")]
    select_only(mesh_with(mats[0]), mesh_with(mats[1], "b", (3, 0, 0)))
    l1 = add_lights()
    import gl_lighting

    gl_lighting.unregister()  # set by a script in a session without the add-on, and saved: opened
    try:                      # here, there is no valid value of this session to go back to
        l1[field] = value
        path = str(tmp_path / "bad.blend")
        bpy.ops.wm.save_as_mainfile(filepath=path)
    finally:
        gl_lighting.register()
    bpy.ops.wm.open_mainfile(filepath=path, load_ui=False)
    before = scene_snapshot()
    mesh_attrs = {o.name: sorted(a.name for a in o.data.attributes) for o in bpy.context.scene.objects
                  if o.type == "MESH"}
    with pytest.raises(RuntimeError, match=message.replace("[", r"\[").replace("]", r"\]").replace("(", r"\(")
                       .replace(")", r"\)")):
        bpy.ops.gl_lighting.apply(scope="SELECTED")
    assert scene_snapshot() == before
    assert {o.name: sorted(a.name for a in o.data.attributes) for o in bpy.context.scene.objects
            if o.type == "MESH"} == mesh_attrs


def test_bad_material_input_is_refused():
    mat = bpy.data.materials.new("shiny")
    mat["gl_front_shininess"] = 500.0
    select_only(mesh_with(mat))
    before = tree_snapshot(mat.node_tree)
    with pytest.raises(RuntimeError, match=r"materials\['shiny'\].gl_front_shininess = 500: must be in \[0, 128\]"):
        bpy.ops.gl_lighting.apply(scope="ACTIVE")
    assert stored_state.GL_TAG not in mat and tree_snapshot(mat.node_tree) == before


def test_apply_gives_a_bare_mesh_a_gl_material_with_gl_defaults():
    bpy.ops.mesh.primitive_cube_add()
    obj = bpy.context.object
    bpy.ops.gl_lighting.apply(scope="SELECTED")
    mat = obj.active_material
    assert stored_state.is_gl_material(mat) and list(mat["gl_front_diffuse"]) == pytest.approx([0.8, 0.8, 0.8, 1.0])
    assert list(mat["gl_front_ambient"]) == pytest.approx([0.2, 0.2, 0.2, 1.0]) and mat["gl_front_shininess"] == 0
    assert obj.data.attributes[stored_state.ATTR_NORMAL].domain == "CORNER"  # Blender's corner normals (flat cube)


def test_set_up_exact_render():
    scene = bpy.context.scene
    old = bpy.data.worlds.new("mine")
    scene.world = old
    assert bpy.ops.gl_lighting.setup_exact_render() == {"FINISHED"}
    c, r = scene.cycles, scene.render
    assert (r.engine, c.device, c.samples, c.use_adaptive_sampling, c.use_denoising) == ("CYCLES", "CPU", 1, False, False)
    assert (r.image_settings.file_format, r.image_settings.color_depth) == ("OPEN_EXR", "32")
    assert scene.view_settings.view_transform == "Raw" and r.film_transparent
    bg = next(n for n in scene.world.node_tree.nodes if n.bl_idname == "ShaderNodeBackground")
    assert tuple(bg.inputs["Color"].default_value)[:3] == (0, 0, 0) and bg.inputs["Strength"].default_value == 0
    assert old.use_fake_user  # the user's world is kept


# --- undo --------------------------------------------------------------------------------------

def test_apply_then_undo_and_redo():
    """bpy.ops.ed.undo works in background mode with the wheel. Operators push an undo step when
    called with undo=True (what the UI does; a plain bpy.ops call from Python does not push)."""
    mat = user_material()
    obj = mesh_with(mat)
    select_only(obj)
    add_lights()
    before = tree_snapshot(mat.node_tree)
    bpy.ops.ed.undo_push(message="before Apply")
    assert bpy.ops.gl_lighting.apply("EXEC_DEFAULT", True, scope="SELECTED") == {"FINISHED"}
    applied = tree_snapshot(bpy.data.materials["painted"].node_tree)
    assert applied != before
    name = obj.name
    assert [m.type for m in obj.modifiers] == ["NODES"]  # GL's per-vertex look: the default
    bpy.ops.ed.undo()
    mat = bpy.data.materials["painted"]  # undo reloads the data: old references are gone
    assert tree_snapshot(mat.node_tree) == before and not stored_state.is_gl_material(mat)
    assert not [g for g in bpy.data.node_groups if g.get(stored_state.GL_TAG)]
    assert not bpy.data.objects[name].modifiers
    bpy.ops.ed.redo()
    assert tree_snapshot(bpy.data.materials["painted"].node_tree) == applied
    assert [m.name for m in bpy.data.objects[name].modifiers] == ["GL lighting"]


def test_remove_then_undo():
    mat = user_material()
    obj = mesh_with(mat)
    name = obj.name
    select_only(obj)
    bpy.ops.gl_lighting.apply(scope="SELECTED")
    applied = tree_snapshot(mat.node_tree)
    bpy.ops.ed.undo_push(message="applied")
    bpy.ops.gl_lighting.remove("EXEC_DEFAULT", True, scope="SELECTED")
    assert not bpy.data.objects[name].modifiers  # Remove takes the GL modifier too
    bpy.ops.ed.undo()
    assert tree_snapshot(bpy.data.materials["painted"].node_tree) == applied
    assert [m.name for m in bpy.data.objects[name].modifiers] == ["GL lighting"]


def test_light_add_then_undo():
    bpy.ops.ed.undo_push(message="empty")
    bpy.ops.gl_lighting.light_add("EXEC_DEFAULT", True, index=2)
    assert "GL_LIGHT2" in bpy.data.objects
    bpy.ops.ed.undo()
    assert "GL_LIGHT2" not in bpy.context.scene.objects


def test_spot_size_shows_twice_the_cutoff():
    l1 = add_lights()
    l1.gl_light.spot_cutoff = 30.0
    assert l1.data.type == "SPOT" and l1.data.spot_size == pytest.approx(math.radians(60.0))
    l1.gl_light.spot = False
    assert l1.data.type == "POINT"
    l1.gl_light.light_type = "DIRECTIONAL"
    assert l1.data.type == "SUN"


def test_scene_dict_helper_is_importable():
    assert scene_dict()["format"] == "gl-lighting-scene"
