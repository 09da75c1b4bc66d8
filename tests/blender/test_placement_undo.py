"""Undo and redo of the light-placement operators (Re-specify GL_LIGHT<i> for the selected
objects; See the Scene's Light), from the factory startup file after Use as GL Light on its
Light and Apply on its Cube, looked at in the same session. Each operator runs as the UI runs it
(undo=True: it pushes its own step); Edit ▸ Undo gives back the file as it was before it (ID
properties, objects, node trees, modifiers) and Redo gives its result again."""
import pytest

from blender_helpers import require_bpy, tree_snapshot

bpy = require_bpy()

from gl_lighting.blender import stored_state  # noqa: E402
from test_artist_session import factory_gl_cube  # noqa: E402
from test_import_into_file import data_snapshot  # noqa: E402


@pytest.fixture(autouse=True)
def registered(addon):
    yield addon


def _by_name(v):
    """An ID held in a property by its name: undo reloads the data, and an old reference dies."""
    if isinstance(v, bpy.types.ID):
        return ("ID", type(v).__name__, v.name)
    if isinstance(v, dict):
        return {k: _by_name(x) for k, x in v.items()}
    if isinstance(v, list):
        return [_by_name(x) for x in v]
    return v


def file_state() -> dict:
    """Every ID (users, custom properties, objects' slots, modifiers and transforms, materials'
    trees: data_snapshot), and what that leaves out: every node group's tree and properties,
    every modifier's node group, every mesh's attributes."""
    out = _by_name(data_snapshot())
    out["node group trees"] = {g.name: (tree_snapshot(g), sorted(g.keys())) for g in bpy.data.node_groups}
    out["modifier groups"] = {o.name: [(m.name, m.type, getattr(m, "node_group", None) and m.node_group.name)
                                       for m in o.modifiers] for o in bpy.data.objects}
    out["mesh attributes"] = {m.name: sorted((a.name, a.domain, a.data_type) for a in m.attributes)
                              for m in bpy.data.meshes}
    return out


def on_cube(op, **kw):
    cube = bpy.data.objects["Cube"]
    with bpy.context.temp_override(object=cube, active_object=cube, selected_objects=[cube]):
        return op("EXEC_DEFAULT", True, **kw)  # undo=True: the step the UI pushes


def test_re_specify_then_undo_and_redo(factory_startup):
    light, cube = factory_gl_cube()
    assert stored_state.read_light(light).index == 0
    bpy.ops.ed.undo_push(message="GL file")
    before = file_state()
    assert on_cube(bpy.ops.gl_lighting.light_placement_add, index=0) == {"FINISHED"}
    placed = file_state()
    placement = bpy.data.objects["GL_LIGHT0 placement"]
    assert cube["gl_light0_placement"] == placement and stored_state.is_light_placement(placement)
    assert placed["objects"]["Cube"]["props"]["gl_light0_placement"] == ("ID", "Object", "GL_LIGHT0 placement")
    # recompiled in the operator: the Cube's tree now reads the placement, so undo has trees to restore
    assert placed["node group trees"]["GL mesh Cube"] != before["node group trees"]["GL mesh Cube"]
    assert set(placed["lights"]) == set(before["lights"]) | {placement.data.name}
    bpy.ops.ed.undo()
    bpy.context.view_layer.update()  # the add-on's handlers get their turn: they change nothing
    assert file_state() == before
    assert "GL_LIGHT0 placement" not in bpy.data.objects and "gl_light0_placement" not in bpy.data.objects["Cube"]
    bpy.ops.ed.redo()
    bpy.context.view_layer.update()
    assert file_state() == placed
    cube = bpy.data.objects["Cube"]  # undo and redo reload the data: old references are gone
    assert cube["gl_light0_placement"] == bpy.data.objects["GL_LIGHT0 placement"]


def test_see_the_scene_light_then_undo_and_redo(factory_startup):
    factory_gl_cube()
    assert on_cube(bpy.ops.gl_lighting.light_placement_add, index=0) == {"FINISHED"}
    bpy.context.view_layer.update()
    bpy.ops.ed.undo_push(message="placed")
    before = file_state()
    assert on_cube(bpy.ops.gl_lighting.light_placement_clear, index=0) == {"FINISHED"}
    cleared = file_state()
    assert "gl_light0_placement" not in bpy.data.objects["Cube"]
    assert "GL_LIGHT0 placement" in bpy.data.objects  # the placement itself stays
    bpy.ops.ed.undo()
    bpy.context.view_layer.update()  # the add-on's handlers get their turn: they change nothing
    assert file_state() == before
    assert bpy.data.objects["Cube"]["gl_light0_placement"] == bpy.data.objects["GL_LIGHT0 placement"]
    bpy.ops.ed.redo()
    bpy.context.view_layer.update()
    assert file_state() == cleared
