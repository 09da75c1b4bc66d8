"""File ▸ Import of a scene file into the user's file (issue 10, defect 5), from the FACTORY startup
file (the Cube with its Material, the Light, the Camera), looked at in the same session.

By default the import adds its objects, GL lights and a GL camera to the active collection and
leaves the user's camera, world and render settings alone; a GL light index already taken is
remapped to the next free one (or the import is refused, and then nothing of the file has
changed: a snapshot of bpy.data before and after); the options do what they say."""
import json

import pytest

from blender_helpers import require_bpy, scene_dict, tree_snapshot

bpy = require_bpy()

from gl_lighting.blender import stored_state  # noqa: E402
from gl_lighting.blender.scene_io import exact_render, exporter  # noqa: E402
from gl_lighting.core import compare, render, scene as sc  # noqa: E402
from test_export import assert_equivalent  # noqa: E402

FACTORY = {"objects": ["Camera", "Cube", "Light"], "resolution": (1920, 1080, 100)}
BLACK = "GL black"


@pytest.fixture(autouse=True)
def factory(addon):
    bpy.ops.wm.read_homefile(use_factory_startup=True)
    assert sorted(o.name for o in bpy.data.objects) == FACTORY["objects"]
    yield addon


@pytest.fixture
def scene_file(tmp_path):
    def write(**changes):
        path = tmp_path / f"scene{len(list(tmp_path.iterdir()))}.json"
        path.write_text(json.dumps(scene_dict(**changes)))
        return path
    return write


def _value(v):
    return v.to_dict() if hasattr(v, "to_dict") else v.to_list() if hasattr(v, "to_list") else v


def id_state(i) -> dict:
    """Users, custom properties (not the storage Blender < 5.0 makes for the add-on's registered
    bpy.props on first access: the add-on stores nothing there), and what else an import could touch."""
    rna = i.bl_rna.properties
    out = {"users": i.users, "fake_user": i.use_fake_user,
           "props": {k: _value(i[k]) for k in i.keys() if k not in rna}}
    if isinstance(i, bpy.types.Object):
        out.update(matrix=[list(r) for r in i.matrix_world], parent=i.parent and i.parent.name,
                   data=i.data and i.data.name, slots=[s.material and s.material.name for s in i.material_slots],
                   collections=sorted(c.name for c in i.users_collection), modifiers=[m.name for m in i.modifiers])
    if isinstance(i, (bpy.types.Material, bpy.types.World)):
        out["tree"] = tree_snapshot(i.node_tree)
    if isinstance(i, bpy.types.Collection):
        out["objects"] = sorted(o.name for o in i.objects)
    if isinstance(i, bpy.types.Light):
        out.update(type=i.type, energy=i.energy, color=list(i.color))
    return out


def data_snapshot() -> dict:
    """Every ID of every bpy.data collection, and the scene's settings an import could touch."""
    out = {}
    for name in dir(bpy.data):
        coll = getattr(bpy.data, name, None)
        if isinstance(coll, bpy.types.bpy_prop_collection) and name not in ("window_managers", "screens",
                                                                            "workspaces"):
            out[name] = {i.name: id_state(i) for i in coll if isinstance(i, bpy.types.ID)}
    scene = bpy.context.scene
    r = scene.render
    out["scene settings"] = {
        "camera": scene.camera and scene.camera.name, "world": scene.world and scene.world.name,
        "render": (r.resolution_x, r.resolution_y, r.resolution_percentage, r.pixel_aspect_x, r.pixel_aspect_y,
                   r.engine), "view": scene.view_settings.view_transform,
        "master": sorted(o.name for o in scene.collection.objects)}
    return out


def before_import():
    """What the factory file holds that an import must not change."""
    scene = bpy.context.scene
    return {"cube": id_state(bpy.data.objects["Cube"]), "material": id_state(bpy.data.materials["Material"]),
            "light": id_state(bpy.data.objects["Light"]), "light data": id_state(bpy.data.lights["Light"]),
            "camera": id_state(bpy.data.objects["Camera"]), "world": tree_snapshot(bpy.data.worlds["World"].node_tree),
            "world color": list(bpy.data.worlds["World"].color), "engine": scene.render.engine,
            "resolution": (scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage)}


def test_default_import_leaves_the_users_file_alone(scene_file):
    kept = before_import()
    path = scene_file()
    assert bpy.ops.import_scene.gl_lighting(filepath=str(path)) == {"FINISHED"}
    scene = bpy.context.scene
    assert scene.camera.name == "Camera" and scene.world.name == "World" and BLACK not in bpy.data.worlds
    assert (scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage) == (1920, 1080,
                                                                                                          100)
    after = before_import()
    for k in ("material", "light", "light data", "camera", "world", "world color", "engine", "resolution"):
        assert after[k] == kept[k], k
    cube = dict(after["cube"], users=kept["cube"]["users"])
    assert cube == kept["cube"]
    assert bpy.data.objects["Cube"].active_material.name == "Material" and not bpy.data.materials["Material"].keys()
    new = {o.name for o in bpy.data.objects} - set(FACTORY["objects"])
    assert new == {"ball", "ball shear", "GL camera", "GL_LIGHT0", "GL_LIGHT1"}
    # the file's GL state, written as given: LIGHT1's colour and the light model (the scene had none)
    assert tuple(bpy.data.objects["GL_LIGHT1"]["gl_diffuse"]) == pytest.approx((0.3, 0.15, 0.12, 1.0))
    assert tuple(scene["gl_ambient"]) == pytest.approx((0.1, 0.1, 0.1, 1.0))
    assert bpy.data.objects["ball"].active_material["gl_front_shininess"] == 30.0
    # Blender's importers leave the imported objects selected
    assert {o.name for o in bpy.context.selected_objects} == new
    assert bpy.context.view_layer.objects.active.name == "ball"


def test_imports_land_in_the_active_collection(scene_file):
    coll = bpy.data.collections.new("Imported")
    bpy.data.collections["Collection"].children.link(coll)
    layer = bpy.context.view_layer.layer_collection.children["Collection"].children["Imported"]
    bpy.context.view_layer.active_layer_collection = layer
    assert bpy.ops.import_scene.gl_lighting(filepath=str(scene_file())) == {"FINISHED"}
    assert sorted(o.name for o in coll.objects) == ["GL camera", "GL_LIGHT0", "GL_LIGHT1", "ball", "ball shear"]
    assert sorted(o.name for o in bpy.data.collections["Collection"].objects) == FACTORY["objects"]
    assert not bpy.context.scene.collection.objects
    assert all(len(o.users_collection) == 1 for o in coll.objects)


def make_light0():
    bpy.context.view_layer.objects.active = bpy.data.objects["Light"]
    assert bpy.ops.gl_lighting.light_make() == {"FINISHED"}
    assert bpy.data.objects["Light"]["gl_index"] == 0


@pytest.mark.parametrize("changes", [{}, {"objects": [scene_dict()["objects"][0], {
    "name": "bad", "material": "m", "mesh": {"inline": {"positions": [[0, 0, 0], [1, 0, 0], [0, 1, 0]],
                                                         "normals": [[0, 0, 1]] * 3, "triangles": [[0, 1, 1]]}}}]}],
                         ids=["light-clash", "bad-second-object"])
def test_a_refused_import_changes_nothing(scene_file, changes):
    """Everything asked (camera, world, resolution, light model), so that a half-write would show."""
    make_light0()
    path = scene_file(**changes)
    before = data_snapshot()
    with pytest.raises(RuntimeError) as e:
        bpy.ops.import_scene.gl_lighting(filepath=str(path), light_clash="REFUSE", set_camera=True,
                                         set_resolution=True, set_world=True, light_model="FILE")
    if changes:
        assert "objects[1].mesh.triangles[0] = [0, 1, 1]: a triangle repeating a vertex" in str(e.value)
    else:
        assert ("lights[0].index = 0: GL_LIGHT0 is already 'Light' in this file; each GL light index may appear once"
                in str(e.value))
    assert data_snapshot() == before


def test_a_users_modifier_named_like_ours_is_no_obstacle(scene_file):
    """The Cube's Material made a GL material, and a Subdivision modifier of the user's holding the
    per-vertex modifier's name: ours is known by its tree, so the import goes ahead and the
    user's modifier keeps its name, type and place."""
    cube = bpy.data.objects["Cube"]
    stored_state.ensure_material(cube.active_material)
    mine = cube.modifiers.new("GL lighting", "SUBSURF")
    assert bpy.ops.import_scene.gl_lighting(filepath=str(scene_file())) == {"FINISHED"}
    assert cube.modifiers[0] == mine and mine.name == "GL lighting" and mine.type == "SUBSURF"


def test_a_failure_while_writing_is_rolled_back(scene_file):
    """A plan made before the file changed (a GL_LIGHT0 added meanwhile) fails in the compile,
    after everything was written: the rollback leaves the file as it was."""
    from gl_lighting.blender.scene_io import import_plan, importer

    s = sc.load(scene_file())
    p = import_plan.plan(s, bpy.context.scene, import_plan.ImportOptions(collection=bpy.context.collection))
    make_light0()
    bpy.data.worlds["World"].use_fake_user = False
    before = data_snapshot()
    with pytest.raises(Exception, match="each GL light index may appear once"):
        importer.write(p)
    assert data_snapshot() == before


def test_clash_remapped_to_the_next_free_index(scene_file):
    """The factory Light is GL_LIGHT0; the file's GL_LIGHT0 and GL_LIGHT1 come in as GL_LIGHT2 and
    GL_LIGHT1. Exported back, the scene is the file's with that index changed; rendered with the
    user's light off and the Cube hidden, it is the file's own reference image."""
    make_light0()
    path = scene_file()
    assert bpy.ops.import_scene.gl_lighting(filepath=str(path), set_camera=True, set_resolution=True,
                                            light_model="FILE") == {"FINISHED"}
    lights = {o.name: o["gl_index"] for o in bpy.data.objects if stored_state.is_gl_light(o)}
    assert lights == {"Light": 0, "GL_LIGHT2": 2, "GL_LIGHT1": 1}
    exported = exporter.export_scene(bpy.context.scene).scene
    assert exported.lights[0].light.index == 0
    exported.lights = exported.lights[1:]  # the user's own light
    expected = sc.load(path)
    for sl in expected.lights:
        if sl.light.index == 0:
            sl.light = type(sl.light)(**dict(vars(sl.light), index=2))
    expected.lights.sort(key=lambda sl: sl.light.index)
    assert_equivalent(expected, exported)

    bpy.data.objects["Light"].gl_light.enabled = False  # live recompile: the user's light leaves the rig
    bpy.data.objects["Cube"].hide_render = True
    rendered = exact_render.render(bpy.context.scene)
    s = sc.load(path)
    ref = render.render(s, s.shade_model)
    mask = render.comparable(ref, rendered.coverage, s.shade_model)
    stats = compare.compare(rendered.rgba, ref.rgba, mask)
    print("remapped import vs reference:", stats)
    assert stats.pixels > 300 and stats.max_error_255 <= 0.02, stats  # measured 5e-4/255


def test_a_remapped_light_keeps_the_values_of_its_file_index(scene_file):
    """GL_LIGHT0 starts white, every other light black (GL 2.1 Table 2.10): a file's GL_LIGHT0
    that leaves its colours at the defaults is white, and stays white as GL_LIGHT1."""
    make_light0()
    path = scene_file(lights=[{"index": 0, "position": [1.0, 2.0, 3.0, 0.0]}])
    assert bpy.ops.import_scene.gl_lighting(filepath=str(path)) == {"FINISHED"}
    moved = bpy.data.objects["GL_LIGHT1"]
    assert moved["gl_index"] == 1
    assert tuple(moved["gl_diffuse"]) == (1.0, 1.0, 1.0, 1.0) and tuple(moved["gl_specular"]) == (1.0, 1.0, 1.0, 1.0)


def test_remap_and_what_was_kept_are_reported(scene_file, capfd):
    make_light0()
    capfd.readouterr()
    bpy.ops.import_scene.gl_lighting(filepath=str(scene_file()))
    out = capfd.readouterr().out  # headless, Blender prints an operator's reports
    assert "GL_LIGHT0 of the file imported as GL_LIGHT2 (GL_LIGHT0 is taken in this file)" in out
    assert "kept the active camera 'Camera'" in out and "kept the world 'World'" in out
    assert "kept the render resolution 1920x1080 (the file's viewport is 96x96)" in out


def test_options_set_camera_world_and_resolution(scene_file):
    world = bpy.data.worlds["World"]
    assert bpy.ops.import_scene.gl_lighting(filepath=str(scene_file(viewport=[96, 72])), set_camera=True,
                                            set_resolution=True, set_world=True) == {"FINISHED"}
    scene = bpy.context.scene
    assert scene.camera.name == "GL camera" and scene.world.name == BLACK
    assert (scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage) == (96, 72, 100)
    assert world.use_fake_user, "the replaced world must survive a save"
    assert "Camera" in bpy.data.objects and bpy.data.objects["Camera"].users_collection


def test_a_scene_without_camera_or_world_gets_the_imported_ones(scene_file):
    bpy.data.objects.remove(bpy.data.objects["Camera"])
    bpy.context.scene.world = None
    assert bpy.ops.import_scene.gl_lighting(filepath=str(scene_file())) == {"FINISHED"}
    assert bpy.context.scene.camera.name == "GL camera" and bpy.context.scene.world.name == BLACK
    assert bpy.context.scene.render.resolution_x == 1920


def test_light_model_unless_set_keeps_the_scenes_own(scene_file):
    """AUTO: the first import sets the light model; the second (another ambient) keeps it."""
    bpy.ops.import_scene.gl_lighting(filepath=str(scene_file()))
    assert tuple(bpy.context.scene["gl_ambient"]) == pytest.approx((0.1, 0.1, 0.1, 1.0))
    bpy.ops.import_scene.gl_lighting(filepath=str(scene_file(light_model={"ambient": [0.4, 0.3, 0.2, 1.0]},
                                                             lights=[])))
    assert tuple(bpy.context.scene["gl_ambient"]) == pytest.approx((0.1, 0.1, 0.1, 1.0))
    bpy.ops.import_scene.gl_lighting(filepath=str(scene_file(light_model={"ambient": [0.4, 0.3, 0.2, 1.0]},
                                                             lights=[])), light_model="FILE")
    assert tuple(bpy.context.scene["gl_ambient"]) == pytest.approx((0.4, 0.3, 0.2, 1.0))
    bpy.ops.import_scene.gl_lighting(filepath=str(scene_file(light_model={"two_side": True}, lights=[])),
                                     light_model="KEEP")
    assert bpy.context.scene["gl_two_side"] is False or bpy.context.scene["gl_two_side"] == 0


def test_remap_refused_when_every_gl_index_is_taken(scene_file):
    for i in range(8):
        bpy.ops.gl_lighting.light_add(index=i)
    before = data_snapshot()
    with pytest.raises(RuntimeError, match=r"lights\[0\]\.index = 0: GL_LIGHT0 is already 'GL_LIGHT0' in this file "
                                           r"and GL has lights 0\.\.7, all in use"):
        bpy.ops.import_scene.gl_lighting(filepath=str(scene_file()))
    assert data_snapshot() == before


def test_import_then_undo_and_redo(scene_file):
    path = str(scene_file())
    bpy.ops.ed.undo_push(message="factory")
    before = data_snapshot()
    assert bpy.ops.import_scene.gl_lighting("EXEC_DEFAULT", True, filepath=path, set_world=True) == {"FINISHED"}
    assert bpy.context.scene.world.name == BLACK
    bpy.ops.ed.undo()
    assert data_snapshot() == before
    bpy.ops.ed.redo()
    assert bpy.context.scene.world.name == BLACK and "ball" in bpy.context.scene.objects


def test_a_json_file_that_is_not_a_scene_file_is_refused_by_its_format(tmp_path):
    """The FileHandler matches any .json; a drop's invoke runs the same check before its popup."""
    other = tmp_path / "package.json"
    other.write_text(json.dumps({"name": "not a scene"}))
    with pytest.raises(RuntimeError, match=r"package.json: format = None: not a GL lighting scene file "
                                           r"\(must be 'gl-lighting-scene'\)"):
        bpy.ops.import_scene.gl_lighting("INVOKE_DEFAULT", filepath=str(other))


def test_file_handler_takes_scene_files_dropped_on_the_viewport():
    fh = bpy.types.GL_LIGHTING_FH_scene
    assert fh.bl_import_operator == "import_scene.gl_lighting" and fh.bl_file_extensions == ".json"
    assert issubclass(fh, bpy.types.FileHandler) and fh.is_registered
    screen = bpy.data.screens["Layout"]  # the factory layout: Properties, Outliner, 3D Viewport, Timeline
    takes = {}
    for area in screen.areas:
        with bpy.context.temp_override(screen=screen, area=area):
            takes[area.type] = fh.poll_drop(bpy.context)
    assert takes["VIEW_3D"] and takes["OUTLINER"] and not takes["PROPERTIES"]


def test_several_files_import_all_or_none(scene_file, tmp_path):
    """Dropped together: the second file's GL_LIGHT0 clashes with the first's (Refuse), so neither
    is imported."""
    a, b = scene_file(), scene_file(lights=[scene_dict()["lights"][0]])
    before = data_snapshot()
    with pytest.raises(RuntimeError, match=r"scene1.json: lights\[0\]\.index = 0: GL_LIGHT0 is already 'GL_LIGHT0'"):
        bpy.ops.import_scene.gl_lighting(directory=str(tmp_path), files=[{"name": a.name}, {"name": b.name}],
                                         light_clash="REFUSE")
    assert data_snapshot() == before
    assert bpy.ops.import_scene.gl_lighting(directory=str(tmp_path), files=[{"name": a.name}, {"name": b.name}]
                                            ) == {"FINISHED"}
    assert sorted(o["gl_index"] for o in bpy.data.objects if stored_state.is_gl_light(o)) == [0, 1, 2]
