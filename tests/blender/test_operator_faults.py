"""The Blender layer under faults: every operator either completes (and one undo gives the file
back as it was) or changes nothing, and says why without a traceback. For each operator and each
bad state (wrong-typed and out-of-range stored values, a damaged record of the user's nodes, a
user's modifier of our name, Edit Mode, no camera, a GL material on a curve, a material shared
with a scene lit otherwise), the file's data is snapshotted before and after: IDs, their custom
properties, node trees (nodes, links, drivers), modifiers, mesh attributes."""
import pytest

from blender_helpers import id_props, require_bpy, tree_snapshot

bpy = require_bpy()

from gl_lighting.blender.nodegen import user_nodes  # noqa: E402
from test_stored_state_checks import factory  # noqa: E402

@pytest.fixture(autouse=True)
def registered(addon):
    yield addon


def _plain(idb):
    return id_props(idb)


def _round(values):
    return tuple(round(float(v), 5) for v in values)


def snapshot():
    """The file's data as comparable values."""
    d = bpy.data
    out = {"ids": {kind: sorted(i.name for i in getattr(d, kind))
                   for kind in ("objects", "meshes", "materials", "node_groups", "lights", "cameras", "scenes",
                                "worlds", "curves", "collections")}}
    out["props"] = {f"{kind}:{i.name}": _plain(i) for kind in ("objects", "meshes", "materials", "node_groups",
                                                               "scenes", "lights", "cameras", "worlds")
                    for i in getattr(d, kind)}
    out["trees"] = {f"material:{m.name}": tree_snapshot(m.node_tree) for m in d.materials}
    out["trees"].update({f"group:{g.name}": tree_snapshot(g) for g in d.node_groups})
    out["trees"].update({f"world:{w.name}": tree_snapshot(w.node_tree) for w in d.worlds})
    out["objects"] = {o.name: {"modifiers": [(m.name, m.type, m.show_viewport,
                                              getattr(getattr(m, "node_group", None), "name", None))
                                             for m in o.modifiers],
                               "slots": [s.material.name if s.material else None for s in o.material_slots],
                               "parent": o.parent.name if o.parent else None, "mode": o.mode,
                               "matrix": [_round(r) for r in o.matrix_world],
                               "users_scene": sorted(s.name for s in o.users_scene), "fake": o.use_fake_user}
                      for o in d.objects}
    out["meshes"] = {m.name: sorted((a.name, a.domain, a.data_type) for a in m.attributes) for m in d.meshes}
    out["lights"] = {l.name: (l.type, round(l.energy, 5), _round(l.color), round(getattr(l, "spot_size", 0), 5))
                     for l in d.lights}
    out["scenes"] = {s.name: {"camera": s.camera.name if s.camera else None,
                              "world": s.world.name if s.world else None, "engine": s.render.engine,
                              "resolution": (s.render.resolution_x, s.render.resolution_y),
                              "samples": s.cycles.samples, "view": s.view_settings.view_transform,
                              "film": s.render.film_transparent, "format": s.render.image_settings.file_format}
                     for s in d.scenes}
    out["worlds"] = {w.name: w.use_fake_user for w in d.worlds}
    return out


# --- the bad states --------------------------------------------------------------------------

def _light():
    return bpy.data.objects["Light"]


def _mat():
    return bpy.data.materials["Material"]


def _edit_mode():
    cube = bpy.data.objects["Cube"]
    bpy.context.view_layer.objects.active = cube
    bpy.ops.object.mode_set(mode="EDIT")


def _curve():
    bpy.ops.curve.primitive_bezier_curve_add(location=(0.0, 0.0, 1.5))
    bpy.context.object.data.materials.append(_mat())


def _shared():
    other = bpy.data.scenes.new("Other")
    me = bpy.data.meshes.new("other")
    me.from_pydata([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [], [(0, 1, 2)])
    me.materials.append(_mat())
    other.collection.objects.link(bpy.data.objects.new("other", me))
    other.collection.objects.link(_light())
    other["gl_method"] = "pixel"


def _bare_mesh_in_two_scenes():
    me = bpy.data.meshes.new("bare")
    me.from_pydata([(0, 0, 2), (1, 0, 2), (0, 1, 2)], [], [(0, 1, 2)])
    obj = bpy.data.objects.new("bare", me)
    bpy.context.scene.collection.objects.link(obj)
    bpy.data.scenes.new("Other").collection.objects.link(obj)


def _record_damaged():
    _mat()[user_nodes.STASH_PROP] = _mat()[user_nodes.STASH_PROP][:40]


def _user_modifier():
    bevel = bpy.data.objects["Cube"].modifiers.new("GL lighting", "BEVEL")
    bevel.width = 0.1


# (name, written in a session without the add-on and saved, done in this session, before Apply)
STATES = {
    "valid": (None, None, None),
    "gl_index 'abc'": (lambda: _light().__setitem__("gl_index", "abc"), None, None),
    "gl_enabled 'no'": (lambda: _light().__setitem__("gl_enabled", "no"), None, None),
    "cutoff 95": (lambda: _light().__setitem__("gl_spot_cutoff", 95.0), None, None),
    "shininess 500": (lambda: _mat().__setitem__("gl_front_shininess", 500.0), None, None),
    "diffuse 'red'": (lambda: _mat().__setitem__("gl_front_diffuse", "red"), None, None),
    "normal mode 7": (lambda: bpy.context.scene.__setitem__("gl_normal_mode", 7), None, None),
    "method 'phong'": (lambda: bpy.context.scene.__setitem__("gl_method", "phong"), None, None),
    "damaged record": (_record_damaged, None, None),
    "user modifier 'GL lighting'": (None, None, _user_modifier),
    "edit mode": (None, _edit_mode, None),
    "no camera": (lambda: setattr(bpy.context.scene, "camera", None), None, None),
    "curve with a GL material": (_curve, None, None),
    "material shared with a per-pixel scene": (_shared, None, None),
    "a bare mesh also in another scene": (_bare_mesh_in_two_scenes, None, None),
}


def _plain_light():
    data = bpy.data.lights.new("Plain", "SPOT")
    obj = bpy.data.objects.new("Plain", data)
    bpy.context.collection.objects.link(obj)
    obj.location = (-3.0, -3.0, 3.0)


def make_state(tmp_path, state):
    import gl_lighting

    saved, live, before_apply = STATES[state]

    def setup():
        _plain_light()
        if before_apply:
            before_apply()

    factory(method="vertex", before_apply=setup)
    if saved is not None:
        gl_lighting.unregister()
        try:
            saved()
            path = tmp_path / "state.blend"
            bpy.ops.wm.save_as_mainfile(filepath=str(path))
        finally:
            gl_lighting.register()
        bpy.ops.wm.open_mainfile(filepath=str(path), load_ui=False)
    if live is not None:
        live()


def _active(name):
    def select():
        obj = bpy.data.objects[name]
        if bpy.context.view_layer.objects.active is not None and bpy.context.object.mode == "EDIT":
            return  # Edit Mode is the state under test: keep it (and its active object)
        for o in bpy.context.view_layer.objects:
            o.select_set(False)
        obj.select_set(True)
        bpy.context.view_layer.objects.active = obj
    return select


OPERATORS = {
    "compile": (_active("Cube"), lambda p: bpy.ops.gl_lighting.compile("EXEC_DEFAULT", True)),
    "apply scene": (_active("Cube"), lambda p: bpy.ops.gl_lighting.apply("EXEC_DEFAULT", True, scope="SCENE")),
    "apply active": (_active("Cube"), lambda p: bpy.ops.gl_lighting.apply("EXEC_DEFAULT", True, scope="ACTIVE")),
    "remove": (_active("Cube"), lambda p: bpy.ops.gl_lighting.remove("EXEC_DEFAULT", True, scope="SCENE")),
    "remove values": (_active("Cube"), lambda p: bpy.ops.gl_lighting.remove("EXEC_DEFAULT", True, scope="SCENE",
                                                                            keep_values=False)),
    "setup exact render": (_active("Cube"), lambda p: bpy.ops.gl_lighting.setup_exact_render("EXEC_DEFAULT", True)),
    "light add": (_active("Cube"), lambda p: bpy.ops.gl_lighting.light_add("EXEC_DEFAULT", True)),
    "light make": (_active("Plain"), lambda p: bpy.ops.gl_lighting.light_make("EXEC_DEFAULT", True)),
    "light reset": (_active("Light"), lambda p: bpy.ops.gl_lighting.light_reset("EXEC_DEFAULT", True)),
    "export": (_active("Cube"), lambda p: bpy.ops.export_scene.gl_lighting("EXEC_DEFAULT", True,
                                                                             filepath=str(p / "out.json"))),
}


@pytest.mark.parametrize("op", list(OPERATORS))
@pytest.mark.parametrize("state", list(STATES))
def test_every_operator_completes_or_changes_nothing(tmp_path, state, op):
    make_state(tmp_path, state)
    select, run = OPERATORS[op]
    select()
    bpy.ops.ed.undo_push(message="before")
    before = snapshot()
    try:
        result = run(tmp_path)
    except RuntimeError as e:  # an error report: the operator was refused
        assert "Traceback" not in str(e) and ("Error: " in str(e) or ".poll()" in str(e)), str(e)
        result = {"CANCELLED"}
    if result != {"FINISHED"}:
        assert snapshot() == before, f"{op} in state {state!r} was refused but changed the file"
        return
    if bpy.context.object is not None and bpy.context.object.mode == "EDIT":
        bpy.ops.object.mode_set(mode="OBJECT")  # undo in Edit Mode is the mesh's own: leave it first
        bpy.ops.ed.undo_push(message="left Edit Mode")
        bpy.ops.ed.undo()
    bpy.ops.ed.undo()
    assert snapshot() == before, f"{op} in state {state!r}: undo did not give the file back"
