"""The checker's scaling work (issue 14) keeps its results: objects sharing a state get copies
of one modifier tree, each reading its own object; the per-object figures come from one pass
over the image; meshes are written from numpy arrays. Values are checked against the scene
file itself and the core's independent reference, starting from the factory startup file."""
import json
import threading

import numpy as np
import pytest

from blender_helpers import QUAD, require_bpy, scene_dict

bpy = require_bpy()

from gl_lighting import checker  # noqa: E402
from gl_lighting.blender.nodegen import compiler, per_vertex  # noqa: E402
from gl_lighting.blender.scene_io import exact_render, importer  # noqa: E402
from gl_lighting.core import compare, render, scene as sc  # noqa: E402

# three states over nine objects; objects 2, 5 and 8 each draw with a light model ambient of their own
AMBIENTS = {2: [0.6, 0.1, 0.1, 1.0], 5: [0.1, 0.6, 0.1, 1.0], 8: [0.1, 0.1, 0.6, 1.0]}


def _scene() -> dict:
    d = scene_dict(version=2)
    d["states"] = {"flat": {"shade_model": "flat"}}
    objs = []
    for i in range(9):
        state = "flat" if i % 3 == 1 else ({"light_model": {"ambient": AMBIENTS[i]}} if i in AMBIENTS else None)
        objs.append({"name": f"o{i}", "mesh": {"sphere": {"radius": 0.3, "slices": 10, "stacks": 8}},
                     "material": "m", "state": state,
                     "transform": [{"translate": [(i % 3) * 0.8 - 0.8, (i // 3) * 0.8 - 0.8, 0.0]}]})
    d["objects"] = objs
    return d


def test_objects_sharing_a_state_get_trees_of_their_own_that_read_their_own_object(factory_startup):
    s = sc.scene_from_dict(_scene())
    target = bpy.data.scenes.new("GL")
    built = importer.build_scene(s, target, method="smooth")
    trees = [per_vertex.our_modifier(o).node_group for o in built.objects]
    assert len(set(t.name for t in trees)) == 9
    for obj, tree in zip(built.objects, trees):
        assert tree.users == 1 and tree["gl_object"] == obj.name == json.loads(tree[per_vertex.MESH_KEY_PROP])["object"]
        ambient_ids = {v.targets[0].id for fc in tree.animation_data.drivers for v in fc.driver.variables
                       if v.targets[0].id_type == "OBJECT" and v.targets[0].data_path.startswith('["gl_ambient"]')}
        assert ambient_ids == ({obj} if int(obj.name[1:]) in AMBIENTS else set())
    # the trees of one state hold the same nodes
    names = [sorted(n.name for n in t.nodes) for t in trees]
    assert names[0] == names[3] == names[6] and names[1] == names[4] == names[7] and names[2] == names[5] == names[8]
    # the factory file's own objects are untouched
    assert {"Cube", "Light", "Camera"} <= {o.name for o in bpy.data.objects}
    assert per_vertex.our_modifier(bpy.data.objects["Cube"]) is None

    # each object renders as the reference lights it, by its own state
    bpy.context.window.scene = target
    rendered = exact_render.render(target)
    ref = render.render(s, None)
    mask = render.comparable(ref, rendered.coverage, None)
    for i, st in enumerate(compare.compare_labels(rendered.rgba, ref.rgba, mask, ref.object_id, 9)):
        assert st.pixels > 20 and st.max_error_255 < 0.5, (i, st)
    # the own ambient shows: the red-ambient sphere is redder than its default neighbour
    def mean(i, k):
        return rendered.rgba[..., k][mask & (ref.object_id == i)].mean()

    # up to (0.6 − 0.1) · the material's default GL_AMBIENT 0.2 = 0.1 more red (less where a channel
    # saturates; the spheres also sit in different places), none more green or blue
    assert 0.05 < mean(2, 0) - mean(0, 0) <= 0.1 and 0.05 < mean(5, 1) - mean(0, 1) <= 0.1
    assert 0.05 < mean(8, 2) - mean(6, 2) <= 0.1


def test_the_check_reports_each_object_as_compared_alone(factory_startup, tmp_path):
    path = tmp_path / "nine.json"
    path.write_text(json.dumps(_scene()))
    result = checker.check(path, tmp_path / "out")
    assert result.ok
    s = sc.scene_from_dict(_scene())
    rendered = exact_render.read_exr(str(tmp_path / "out" / "blender.exr"))
    ref = render.render(s, None)
    mask = render.comparable(ref, rendered[..., 3] > 0, None)
    for i in range(9):  # each object's figures: those of a comparison of its pixels alone
        alone = compare.compare(rendered, ref.rgba, mask & (ref.object_id == i)).to_dict()
        assert result.report["objects"][f"o{i}"]["pixels"] == alone["pixels"] > 20
        assert result.report["objects"][f"o{i}"]["max_error_255"] == pytest.approx(alone["max_error_255"], abs=0)
    assert {"Cube", "Light", "Camera"} <= {o.name for o in bpy.data.objects}  # the open file as it was
    assert bpy.context.scene.name == "Scene"


def test_a_mesh_written_from_arrays_holds_the_scene_files_vertices_and_triangles(factory_startup):
    d = scene_dict(version=2)
    positions = [[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [1.0, 1.0, 0.1], [-1.0, 1.0, 0.0], [0.0, 0.0, 0.3]]
    triangles = [[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]]
    d["objects"] = [{"name": "fan", "material": "m",
                     "mesh": {"inline": {"positions": positions, "normals": [[0, 0, 2]] * 4 + [[0.6, 0, 0.8]],
                                         "triangles": triangles}}}]
    built = importer.build_scene(sc.scene_from_dict(d), bpy.data.scenes.new("GL"))
    me = built.objects[0].data
    assert np.array_equal(np.array([v.co[:] for v in me.vertices]), np.array(positions, dtype=np.float32))
    assert [list(p.vertices) for p in me.polygons] == triangles
    assert [(p.loop_start, p.loop_total) for p in me.polygons] == [(0, 3), (3, 3), (6, 3), (9, 3)]
    assert sorted(tuple(sorted(e.vertices)) for e in me.edges) == sorted(
        {tuple(sorted((t[k], t[(k + 1) % 3]))) for t in triangles for k in range(3)})
    assert all(p.use_smooth for p in me.polygons)
    # Blender shows the file's normals (unit length): each corner has its vertex's
    corner = np.array([c.vector[:] for c in me.corner_normals])
    want = np.array([[0.0, 0.0, 1.0]] * 4 + [[0.6, 0.0, 0.8]])[[v for t in triangles for v in t]]
    assert np.allclose(corner, want, atol=1e-7)
    assert me.validate() is False  # nothing for Blender to correct


@pytest.mark.parametrize("spec", [{"sphere": {"radius": 0.5, "slices": 12, "stacks": 7}},
                                  {"sphere": {"radius": 0.5, "slices": 3, "stacks": 2}},
                                  {"torus": {"inner": 0.2, "outer": 0.6, "sides": 5, "rings": 9}},
                                  {"plane": {"size": [1.0, 1.5], "divisions": [6, 4]}}],
                         ids=["sphere", "sphere-2-stacks", "torus", "plane"])
def test_a_generated_shapes_written_edges_are_those_blender_finds_for_its_faces(factory_startup, spec, monkeypatch):
    written = []
    set_edges = importer._set_edges
    monkeypatch.setattr(importer, "_set_edges", lambda me, *edges: written.append(me.name) or set_edges(me, *edges))
    monkeypatch.setattr(importer, "KNOWN_EDGES_FROM", 0)  # these small shapes too
    d = scene_dict(version=2)
    d["objects"] = [{"name": "shape", "material": "m", "mesh": spec}]
    me = importer.build_scene(sc.scene_from_dict(d), bpy.data.scenes.new("GL")).objects[0].data
    assert written == [me.name]
    faces = [list(p.vertices) for p in me.polygons]
    found = bpy.data.meshes.new("found by Blender")
    found.from_pydata([v.co[:] for v in me.vertices], [], faces)  # Blender's own calc_edges
    assert len(me.edges) == len(found.edges) > 0
    assert {tuple(sorted(e.vertices)) for e in me.edges} == {tuple(sorted(e.vertices)) for e in found.edges}
    for p in me.polygons:  # each corner's edge runs to the next corner of its face
        for k in range(3):
            a, b = me.loops[p.loop_start + k], me.loops[p.loop_start + (k + 1) % 3]
            assert set(me.edges[a.edge_index].vertices) == {a.vertex_index, b.vertex_index}
    assert me.validate() is False  # nothing for Blender to correct


def test_big_generated_shapes_get_their_edges_written_and_small_ones_found_by_blender(factory_startup, monkeypatch):
    written = []
    set_edges = importer._set_edges
    monkeypatch.setattr(importer, "_set_edges", lambda me, *edges: written.append(me.name) or set_edges(me, *edges))
    d = scene_dict(version=2)
    d["objects"] = [{"name": "small", "material": "m", "mesh": {"sphere": {"radius": 0.5, "slices": 10, "stacks": 8}}},
                    {"name": "big", "material": "m", "mesh": {"plane": {"size": [1.0, 1.0], "divisions": [40, 30]}}}]
    built = importer.build_scene(sc.scene_from_dict(d), bpy.data.scenes.new("GL"))
    small, big = (o.data for o in built.objects)
    assert len(big.polygons) == 2400 >= importer.KNOWN_EDGES_FROM > len(small.polygons) == 140
    assert written == [big.name]
    assert len(big.edges) == 40 * 31 + 30 * 41 + 40 * 30 and len(small.edges) == 3 * 10 * 7
    assert big.validate() is False and small.validate() is False


def test_one_pass_figures_do_not_change_with_the_object_order(factory_startup):
    quads = [{"name": f"q{i}", "mesh": QUAD, "material": "m",
              "transform": [{"translate": [i * 0.5 - 0.5, 0.0, 0.0]}, {"scale": [0.2, 0.2, 0.2]}]} for i in range(3)]
    s = sc.scene_from_dict(scene_dict(objects=quads))
    ref = render.render(s, None)
    rgba = ref.rgba + 0.001 * (ref.object_id[..., None] + 1)  # a known error per object: (i + 1)/1000
    stats = compare.compare_labels(rgba, ref.rgba, ref.coverage, ref.object_id, 3)
    for i, st in enumerate(stats):
        assert st.pixels == int((ref.object_id == i).sum()) > 0
        assert st.max_error_255 == pytest.approx((i + 1) * 0.255)


def test_the_reference_on_its_own_thread_gives_the_report_computed_after_the_render(factory_startup, tmp_path,
                                                                                     monkeypatch):
    """The check starts the reference before Blender on a thread of its own (two cores or more):
    the figures are those of the reference computed after Blender's render, as on one core."""
    path = tmp_path / "nine.json"
    path.write_text(json.dumps(_scene()))
    monkeypatch.setattr(checker, "THREAD_VERTICES_PER_OBJECT", 1)  # these small spheres too
    started = []
    real = checker._Reference.start
    monkeypatch.setattr(checker._Reference, "start", lambda self: (real(self), started.append(self.job)))
    reports = {}
    for threads in ("1", "2"):
        monkeypatch.setenv("GL_LIGHTING_THREADS", threads)
        reports[threads] = checker.check(path, tmp_path / threads).report
    assert started[0] is None and started[1] is not None  # inline on one core, on a thread on two
    assert reports["1"]["ok"] and reports["2"]["ok"]
    assert not [t for t in threading.enumerate() if t.name == "gl-background"]  # none left running
    for key in ("overall", "coverage", "objects"):
        assert reports["1"][key] == reports["2"][key]
    s = sc.scene_from_dict(_scene())
    ref = render.render(s, None)  # the core's reference, here, against what the threaded check compared
    rendered = exact_render.read_exr(str(tmp_path / "2" / "blender.exr"))
    mask = render.comparable(ref, rendered[..., 3] > 0, None)
    assert reports["2"]["overall"]["pixels"] == int(mask.sum())
    assert reports["2"]["overall"]["max_error_255"] == pytest.approx(compare.compare(rendered, ref.rgba, mask)
                                                                     .max_error_255, abs=0)



def test_a_render_without_the_viewports_modifiers_is_the_same_image_and_shows_them_again(factory_startup):
    """viewport=False (the check's render): the render operator's evaluation of the view layer
    runs without the modifiers, which are shown again afterwards; the render itself evaluates
    them by their render visibility, so the image is the same, and the reference's."""
    s = sc.scene_from_dict(_scene())
    target = bpy.data.scenes.new("GL")
    built = importer.build_scene(s, target, method="smooth")
    bpy.context.window.scene = target
    shown = []
    handler = lambda *_: shown.append([m.show_viewport for o in built.objects for m in o.modifiers])  # noqa: E731
    bpy.app.handlers.render_pre.append(handler)
    try:
        without = exact_render.render(target, viewport=False)
        with_viewport = exact_render.render(target)
    finally:
        bpy.app.handlers.render_pre.remove(handler)
    assert shown[0] == [False] * 9 and shown[1] == [True] * 9  # one GL modifier per object
    assert all(m.show_viewport and m.show_render for o in built.objects for m in o.modifiers)
    assert np.array_equal(without.rgba, with_viewport.rgba)
    ref = render.render(s, None)
    mask = render.comparable(ref, without.coverage, None)
    assert mask.sum() > 500 and compare.compare(without.rgba, ref.rgba, mask).max_error_255 < 0.5


def test_trees_built_by_a_check_are_not_laid_out_and_others_are(factory_startup, tmp_path):
    """A check's trees skip the layout (builder.without_layout: nobody opens its file); trees
    built outside it, as the panels do, still get node locations."""
    from gl_lighting.blender.nodegen import builder

    s = sc.scene_from_dict(_scene())
    built = importer.build_scene(s, bpy.data.scenes.new("GL"), method="smooth", compile=False)
    with builder.without_layout():
        compiler.compile_scene(built.scene, method="smooth")
    groups = list(bpy.data.node_groups)  # the factory file has none: all are the compile's
    assert len(groups) >= 3 and {tuple(n.location) for g in groups for n in g.nodes} == {(0.0, 0.0)}
    names = [g.name for g in groups]
    for o in built.objects:
        per_vertex.remove_modifier(o)  # and its tree
    for name in names:
        if name in bpy.data.node_groups:
            bpy.data.node_groups.remove(bpy.data.node_groups[name])
    compiler.compile_scene(built.scene, method="smooth")
    laid = {g.name: len({tuple(n.location) for n in g.nodes}) for g in bpy.data.node_groups}
    assert len(laid) >= 3 and all(count > 1 for count in laid.values()) and max(laid.values()) > 10


_FORKED_CHECK = """
import json, sys
from gl_lighting import checker
from gl_lighting.core import forked

made = []
real = forked.Forked.__init__
forked.Forked.__init__ = lambda self, *a: (made.append(sys.modules.get("bpy") is None), real(self, *a))[1]
result = checker.check(sys.argv[1], sys.argv[2], reset=True)
print(json.dumps({"forked": made, "report": checker.strict(result.report)}))
"""


@pytest.mark.parametrize("threads", ["2", "1"])
def test_the_reference_in_a_child_process_gives_the_report_computed_here(factory_startup, tmp_path, threads):
    """A process that has not imported bpy yet (the command line's check) forks the reference
    into a child before Blender starts, with two cores; with one (a batch worker's share) it runs
    inline. The figures are those of the reference computed here against Blender's image."""
    import subprocess
    import sys

    path = tmp_path / "nine.json"
    path.write_text(json.dumps(_scene()))
    p = subprocess.run([sys.executable, "-c", _FORKED_CHECK, str(path), str(tmp_path / "o")], capture_output=True,
                       text=True, timeout=300, env=dict(__import__("os").environ, GL_LIGHTING_THREADS=threads))
    assert p.returncode == 0, p.stderr[-3000:]
    got = json.loads(p.stdout.strip().splitlines()[-1])
    assert got["forked"] == ([True] if threads == "2" else [])  # forked before bpy was imported
    report = got["report"]
    s = sc.scene_from_dict(_scene())
    ref = render.render(s, None)
    rendered = exact_render.read_exr(str(tmp_path / "o" / "blender.exr"))
    mask = render.comparable(ref, rendered[..., 3] > 0, None)
    assert report["ok"] and report["overall"]["pixels"] == int(mask.sum()) > 500
    assert report["overall"]["max_error_255"] == pytest.approx(compare.compare(rendered, ref.rgba, mask)
                                                               .max_error_255, abs=0)
    for i, st in enumerate(compare.compare_labels(rendered, ref.rgba, mask, ref.object_id, 9)):
        assert report["objects"][f"o{i}"]["pixels"] == st.pixels > 20
        assert report["objects"][f"o{i}"]["max_error_255"] == pytest.approx(st.max_error_255, abs=0)


def test_shared_trees_render_each_object_as_its_own_and_a_later_compile_gives_each_its_own(factory_startup):
    """The checker's compile (share_trees): objects of one draw state whose tree reads nothing of
    the object share one tree (Self Object gives each its own matrices); one whose drivers read
    its own object keeps a tree of its own. Rendered as the reference lights each object; the
    next ordinary compile gives every object a tree of its own again, rendering the same."""
    d = _scene()
    d["objects"].append(dict(d["objects"][2], name="o9", transform=[{"translate": [-0.4, -0.4, 0.3]}]))
    s = sc.scene_from_dict(d)
    target = bpy.data.scenes.new("GL")
    built = importer.build_scene(s, target, method="smooth", compile=False)
    compiler.compile_scene(target, method="smooth", share_trees=True)
    trees = {o.name: per_vertex.our_modifier(o).node_group for o in built.objects}
    assert trees["o0"] == trees["o3"] == trees["o6"] and trees["o1"] == trees["o4"] == trees["o7"]
    assert trees["o0"] != trees["o1"] and trees["o0"].users == 3
    # o2 and o9 draw with the same ambient of their own, read from each object by a driver: a copy each
    assert trees["o2"] != trees["o9"] and trees["o2"].users == trees["o9"].users == 1
    for name in ("o2", "o9"):
        ids = {v.targets[0].id for fc in trees[name].animation_data.drivers for v in fc.driver.variables
               if v.targets[0].id_type == "OBJECT"}
        assert ids == {bpy.data.objects[name]}
    bpy.context.window.scene = target
    ref = render.render(s, None)

    def figures():
        rendered = exact_render.render(target)
        mask = render.comparable(ref, rendered.coverage, None)
        return [(st.pixels, st.max_error_255) for st in
                compare.compare_labels(rendered.rgba, ref.rgba, mask, ref.object_id, len(d["objects"]))]

    shared = figures()
    assert all(pixels > 20 and err < 0.5 for pixels, err in shared), shared
    compiler.compile_scene(target, method="smooth")
    own = {o.name: per_vertex.our_modifier(o).node_group for o in built.objects}
    assert len({t.name for t in own.values()}) == len(own) and all(t.users == 1 for t in own.values())
    assert all(t["gl_object"] == name for name, t in own.items())
    assert figures() == shared


_FAILING_CHECK = """
import os, sys, time
from gl_lighting import checker

def slow_failing_reference(s, method):
    time.sleep(60)
    raise ValueError("the reference's own failure")

checker._reference = slow_failing_reference  # what the forked child runs
os.makedirs(os.path.join(sys.argv[2], "blender.exr"))  # Blender cannot write its render there
t = time.perf_counter()
try:
    checker.check(sys.argv[1], sys.argv[2], reset=True)
except Exception as e:
    print("raised:", type(e).__name__, str(e).splitlines()[0][:300])
print("quick:", time.perf_counter() - t < 30)
try:
    os.waitid(os.P_ALL, 0, os.WEXITED | os.WNOHANG)
    print("a child is left")
except ChildProcessError:
    print("no child left")
"""


def test_when_blender_fails_its_error_is_raised_and_the_forked_reference_is_ended(tmp_path):
    """Blender fails for real (its render's file is a directory): its error is the one the check
    raises; the reference's child (still working, and failing too) is ended at once rather than
    waited for, and reaped."""
    import os
    import subprocess
    import sys

    path = tmp_path / "nine.json"
    path.write_text(json.dumps(_scene()))
    p = subprocess.run([sys.executable, "-c", _FAILING_CHECK, str(path), str(tmp_path / "o")], capture_output=True,
                       text=True, timeout=300, env=dict(os.environ, GL_LIGHTING_THREADS="2"))
    assert p.returncode == 0, p.stderr[-3000:]
    raised, quick, left = p.stdout.strip().splitlines()[-3:]
    assert raised.startswith("raised: RuntimeError") and "Error writing render result" in raised, raised
    assert "the reference's own failure" not in p.stdout + p.stderr
    assert (quick, left) == ("quick: True", "no child left")
