"""State-key groups kept on disk (blender/nodegen/group_cache.py): a check appends a group an earlier
check built, and what it appends is that group, node for node; what cannot be read is built again."""
import json

import numpy as np
import pytest

from blender_helpers import require_bpy, scene_dict

bpy = require_bpy()

from gl_lighting import checker  # noqa: E402
from gl_lighting.blender import stored_state  # noqa: E402
from gl_lighting.blender.nodegen import builder, compiler, group_cache, per_vertex  # noqa: E402
from gl_lighting.blender.nodegen.key import KEY_PROP  # noqa: E402
from gl_lighting.blender.scene_io import exact_render, importer  # noqa: E402
from gl_lighting.core import scene as sc  # noqa: E402

# two draw states besides the scene's: three per-vertex keys, so three geometry groups
STATES = {"flat": {"shade_model": "flat"},
          "two": {"light_model": {"two_side": True}, "normal_mode": "normalize"}}


def _scene(tmp_path, **changes):
    d = scene_dict(version=2, states=STATES, **changes)
    ball = d["objects"][0]
    d["objects"] = [dict(ball, name="plain"),
                    dict(ball, name="flat", state="flat", transform=[{"translate": [1.2, 0.0, 0.0]}]),
                    dict(ball, name="two", state="two", transform=[{"translate": [-1.2, 0.0, 0.0]}])]
    path = tmp_path / "scene.json"
    path.write_text(json.dumps(d))
    return path


def _value(v):
    if isinstance(v, bpy.types.bpy_struct):
        return v.name
    if isinstance(v, (str, bool, int, set)):
        return sorted(v) if isinstance(v, set) else v
    try:
        return [round(float(x), 9) for x in v]
    except TypeError:
        return round(float(v), 9)


def structure(tree) -> dict:
    """Everything of a group Blender evaluates, by value: its interface, each node's type and settings
    and unlinked inputs, each link, and the add-on's properties on it."""
    nodes = {}
    for n in tree.nodes:
        settings = {p.identifier: _value(getattr(n, p.identifier)) for p in n.bl_rna.properties
                    if p.type in ("ENUM", "BOOLEAN", "INT", "FLOAT") and not p.is_readonly
                    and p.identifier not in ("location", "width", "height", "select", "show_options",
                                             "show_preview", "hide", "mute", "show_texture", "use_custom_color",
                                             "color", "width_hidden", "location_absolute", "warning_propagation")}
        inputs = [(s.identifier, _value(s.default_value)) for s in n.inputs
                  if hasattr(s, "default_value") and not s.is_linked]
        nodes[n.name] = (n.bl_idname, settings, inputs)
    links = sorted((l.from_node.name, l.from_socket.identifier, l.to_node.name, l.to_socket.identifier)
                   for l in tree.links)
    interface = [(i.in_out, i.name, i.socket_type) for i in tree.interface.items_tree if i.item_type == "SOCKET"]
    props = {k: tree[k] for k in (KEY_PROP, stored_state.GL_TAG)}
    return {"nodes": nodes, "links": links, "interface": interface, "props": props, "type": tree.bl_idname}


def _compile(path, method="smooth", layout=False):
    """Import and compile the scene into a new scene of the open file, as a check does; the key groups."""
    s = sc.load(path)
    target = bpy.data.scenes.new("chk")
    built = importer.build_scene(s, target, method=method, normal_source="gl", compile=False)
    if layout:
        compiler.compile_scene(built.scene, method=method, normal_source="gl", share_trees=True)
    else:
        with builder.without_layout():
            compiler.compile_scene(built.scene, method=method, normal_source="gl", share_trees=True)
    return {(g.bl_idname, g[KEY_PROP]): g for g in bpy.data.node_groups if KEY_PROP in g}


def _no_building(monkeypatch):
    def refuse(key):
        raise AssertionError(f"built, not appended: {key.name()}")
    for module, name in ((per_vertex, "build_mesh_group"), (per_vertex, "build_shade_group"),
                         (compiler, "build_lighting_group")):
        monkeypatch.setattr(module, name, refuse)


@pytest.mark.parametrize("method", ["smooth", "pixel"])
def test_an_appended_group_is_the_group_built(tmp_path, monkeypatch, method):
    monkeypatch.setenv(group_cache.CACHE_ENV, str(tmp_path / "cache"))
    path = _scene(tmp_path)
    built = {k: structure(g) for k, g in _compile(path, method).items()}
    kept = sorted((tmp_path / "cache").rglob("*.blend"))
    assert len(kept) == len(built) >= (3 if method == "smooth" else 1)
    bpy.ops.wm.read_homefile(use_empty=True)
    _no_building(monkeypatch)
    appended = {k: structure(g) for k, g in _compile(path, method).items()}
    assert appended == built
    assert not bpy.data.libraries  # appended, not linked: the file depends on no cache file
    assert all(stored_state.is_own(g, "lighting") for g in bpy.data.node_groups if KEY_PROP in g)


def test_a_check_with_appended_groups_matches_the_reference_and_the_first_check(tmp_path, monkeypatch):
    """The second check's groups all come from the cache; both checks stay within Cycles' tolerance of
    the reference evaluator, and Blender's two images are the same to the bit."""
    monkeypatch.setenv(group_cache.CACHE_ENV, str(tmp_path / "cache"))
    path = _scene(tmp_path)
    first = checker.check(path, tmp_path / "first", size=(48, 48))
    _no_building(monkeypatch)
    second = checker.check(path, tmp_path / "second", size=(48, 48))
    for result in (first, second):
        assert result.ok and result.report["overall"]["max_error_255"] <= checker.TOLERANCE_255["cycles"]
    # the reports say where each group came from
    built, appended = first.report["compile"]["groups"], second.report["compile"]["groups"]
    assert len(built) == len(appended) >= 3 and all(g["created"] for g in built.values())
    assert not any(g["from_cache"] for g in built.values()) and all(g["from_cache"] for g in appended.values())
    assert "from the cache" in second.summary() and "from the cache" not in first.summary()
    # groups built again after the appended ones were removed (their memory free for new ones) are built
    monkeypatch.undo()
    monkeypatch.setenv(group_cache.CACHE_ENV, "off")
    third = checker.check(path, tmp_path / "third", size=(48, 48))
    assert third.ok and not any(g["from_cache"] for g in third.report["compile"]["groups"].values())
    a = exact_render.read_exr(str(tmp_path / "first" / "blender.exr"))
    b = exact_render.read_exr(str(tmp_path / "second" / "blender.exr"))
    assert np.array_equal(np.asarray(a), np.asarray(b))


def test_a_file_that_is_not_a_group_is_built_over(tmp_path, monkeypatch):
    monkeypatch.setenv(group_cache.CACHE_ENV, str(tmp_path / "cache"))
    path = _scene(tmp_path)
    built = {k: structure(g) for k, g in _compile(path).items()}
    for f in (tmp_path / "cache").rglob("*.blend"):
        f.write_bytes(b"not a blend file")
    bpy.ops.wm.read_homefile(use_empty=True)
    groups_before = len(bpy.data.node_groups)
    again = {k: structure(g) for k, g in _compile(path).items()}
    assert again == built
    # nothing half-appended was left, and the files were written anew: a third compile appends
    assert len([g for g in bpy.data.node_groups if KEY_PROP in g]) == len(built) + groups_before
    bpy.ops.wm.read_homefile(use_empty=True)
    _no_building(monkeypatch)
    assert {k: structure(g) for k, g in _compile(path).items()} == built


def test_a_group_named_as_a_users_is_appended_beside_it_and_stays_ours(tmp_path, monkeypatch):
    monkeypatch.setenv(group_cache.CACHE_ENV, str(tmp_path / "cache"))
    path = _scene(tmp_path)
    names = {g.name for g in _compile(path).values()}
    bpy.ops.wm.read_homefile(use_empty=True)
    users = [bpy.data.node_groups.new(name, "GeometryNodeTree") for name in sorted(names)]
    _no_building(monkeypatch)
    ours = _compile(path).values()
    assert all(stored_state.is_own(g, "lighting") and g.name not in names for g in ours)
    assert [u.name for u in users] == sorted(names) and not any(KEY_PROP in u for u in users)


def test_off_and_laid_out_groups_keep_nothing(tmp_path, monkeypatch):
    path = _scene(tmp_path)
    monkeypatch.setenv(group_cache.CACHE_ENV, "off")
    assert group_cache.folder() is None
    _compile(path)
    bpy.ops.wm.read_homefile(use_empty=True)
    monkeypatch.setenv(group_cache.CACHE_ENV, str(tmp_path / "cache"))
    _compile(path, layout=True)  # the artist's compile: laid out, labelled, always built
    assert not (tmp_path / "cache").exists()


def test_a_folder_that_cannot_be_made_builds_as_without_a_cache(tmp_path, monkeypatch):
    (tmp_path / "a file").write_text("")
    monkeypatch.setenv(group_cache.CACHE_ENV, str(tmp_path / "a file" / "cache"))
    path = _scene(tmp_path)
    assert len(_compile(path)) >= 3


def test_the_folder_names_the_blender_and_the_code(tmp_path, monkeypatch):
    monkeypatch.setenv(group_cache.CACHE_ENV, str(tmp_path))
    where = group_cache.folder()
    assert where.parent == tmp_path and bpy.app.version_string.split()[0] in where.name
    monkeypatch.delenv(group_cache.CACHE_ENV)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert group_cache.folder().parent == tmp_path / "xdg" / "gl-lighting"


def test_a_new_folder_leaves_the_two_last_used_of_older_code(tmp_path, monkeypatch):
    import os

    monkeypatch.setenv(group_cache.CACHE_ENV, str(tmp_path))
    for age, name in enumerate(["blender-4.5.0-old1", "blender-5.0.1-old2", "blender-5.0.1-old3", "blender-5.0.1-old4"]):
        (tmp_path / name).mkdir()
        (tmp_path / name / "x.blend").write_bytes(b"")
        os.utime(tmp_path / name, (1e9 + age, 1e9 + age))  # old4 used last
    (tmp_path / "notes").mkdir()  # not a folder of this cache: never removed
    _compile(_scene(tmp_path))
    assert sorted(f.name for f in tmp_path.iterdir()) == sorted(
        ["blender-5.0.1-old3", "blender-5.0.1-old4", group_cache.folder().name, "notes", "scene.json"])


def test_the_samplers_offset_is_measured_once_per_blender_and_code(tmp_path, monkeypatch):
    """The two calibration renders of exact_render.calibrate run in the first process; later ones
    read the offset kept beside the groups, and a file that does not hold an offset is measured over."""
    monkeypatch.setenv(group_cache.CACHE_ENV, str(tmp_path / "cache"))
    monkeypatch.setattr(exact_render, "_OFFSETS", {})
    passes = []
    measure = exact_render._calibration_pass
    monkeypatch.setattr(exact_render, "_calibration_pass", lambda *a: passes.append(a) or measure(*a))
    measured = exact_render.calibrate("cycles")
    assert len(passes) == 2 and all(abs(v) < 0.5 / 16 for v in measured)  # Cycles' sample: near the centre
    kept = sorted((tmp_path / "cache").rglob("sample-offset-cycles-*.json"))
    assert len(kept) == 1
    monkeypatch.setattr(exact_render, "_OFFSETS", {})  # as a new process
    assert exact_render.calibrate("cycles") == measured and len(passes) == 2
    for damaged in ("[0.1]", "not json", '["x", 0]', "[0.9, 0.0]"):
        kept[0].write_text(damaged)
        monkeypatch.setattr(exact_render, "_OFFSETS", {})
        assert exact_render.calibrate("cycles") == measured
    assert len(passes) == 2 + 2 * 4
    monkeypatch.setenv(group_cache.CACHE_ENV, "off")
    monkeypatch.setattr(exact_render, "_OFFSETS", {})
    assert exact_render.calibrate("cycles") == measured and len(passes) == 12
