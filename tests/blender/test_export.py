"""Reading GL state back from Blender (exporter): scene file → import → export gives an equal
scene (up to float32 storage) for every preset and the hard cases; a .blend authored with the
panels and operators is checked by `python -m gl_lighting check FILE.blend --method pixel`."""
import json
import math
from pathlib import Path

import numpy as np
import pytest

from blender_helpers import require_bpy, scene_dict

bpy = require_bpy()

from gl_lighting import cli  # noqa: E402
from gl_lighting.blender.scene_io import exporter, importer  # noqa: E402
from gl_lighting.core import compare, evaluate as ev, render, scene as sc  # noqa: E402
from gl_lighting.core.state import GLStateError  # noqa: E402

PRESETS = sorted((Path(__file__).resolve().parents[2] / "presets" / "scenes").glob("*.json"))
TOL = 2e-6  # Blender stores matrices, camera parameters and vertices as float32


def unit(v):
    v = np.asarray(v, dtype=float)
    n = np.linalg.norm(v)
    return v / n if n > 0 else v


def eye_position(light: ev.EyeLight):
    p = np.asarray(light.position, dtype=float)
    return unit(p[:3]) if light.directional else p[:3] / p[3]


def assert_equivalent(a: sc.Scene, b: sc.Scene):
    """Equal as GL sees them: the same viewport, projection, eye-space geometry, normals and
    lights (directions up to length, as GL normalises them), materials and state."""
    assert a.viewport == b.viewport
    assert np.allclose(a.projection_matrix(), b.projection_matrix(), rtol=TOL, atol=TOL)
    assert (a.lighting, a.normal_mode, a.shade_model, a.light_model.local_viewer, a.light_model.two_side,
            a.light_model.color_control) == (b.lighting, b.normal_mode, b.shade_model, b.light_model.local_viewer,
                                             b.light_model.two_side, b.light_model.color_control)
    assert np.allclose(a.light_model.ambient, b.light_model.ambient) and np.allclose(a.clear_color, b.clear_color)
    assert [sl.light.index for sl in a.lights] == [sl.light.index for sl in b.lights]
    for la, lb in zip(sorted(a.lights, key=lambda s: s.light.index), b.lights):
        ea, eb = ev.eye_light(la.light, a.light_modelview(la)), ev.eye_light(lb.light, b.light_modelview(lb))
        assert ea.directional == eb.directional and la.specified_in == lb.specified_in
        assert np.allclose(eye_position(ea), eye_position(eb), atol=TOL)
        assert np.allclose(unit(ea.spot_direction), unit(eb.spot_direction), atol=TOL)
        for f in ("enabled", "ambient", "diffuse", "specular", "spot_exponent", "spot_cutoff",
                  "constant_attenuation", "linear_attenuation", "quadratic_attenuation"):
            assert np.allclose(getattr(la.light, f), getattr(lb.light, f), rtol=1e-12), f
    assert [o.name for o in a.objects] == [o.name for o in b.objects]
    for oa, ob in zip(a.objects, b.objects):
        ma, mb = oa.mesh(), ob.mesh()
        mva, mvb = a.object_modelview(oa), b.object_modelview(ob)
        assert np.allclose(mva, mvb, atol=TOL * max(1, np.abs(mva).max()))
        pa, pb = ma.positions[ma.triangles], mb.positions[mb.triangles]  # per corner, in drawing order
        assert pa.shape == pb.shape and np.allclose(pa, pb, atol=TOL)
        assert np.allclose(ma.normals[ma.triangles], mb.normals[mb.triangles], atol=TOL)
        assert np.allclose(render.object_colors(oa, ma)[ma.triangles], render.object_colors(ob, mb)[mb.triangles])
        pair_a, pair_b = a.material_pair(oa.material), b.material_pair(ob.material)
        assert pair_a == pair_b or all(np.allclose(getattr(getattr(pair_a, f), c), getattr(getattr(pair_b, f), c))
                                       for f in ("front", "back")
                                       for c in ("ambient", "diffuse", "specular", "emission", "shininess"))


def round_trip(s: sc.Scene) -> sc.Scene:
    importer.build_scene(s, method="pixel")
    d = exporter.export_to_dict()
    json.dumps(d)  # a plain scene file
    return sc.scene_from_dict(json.loads(json.dumps(d)))


@pytest.mark.parametrize("path", PRESETS, ids=[p.stem for p in PRESETS])
def test_preset_round_trip(path):
    s = sc.load(path)
    e = round_trip(s)
    assert_equivalent(s, e)
    ra, rb = render.render(s, "pixel"), render.render(e, "pixel")
    mask = compare.interior_mask(ra.coverage & rb.coverage)
    assert (ra.coverage != rb.coverage).sum() <= 2 and compare.compare(rb.rgba, ra.rgba, mask).max_error_255 < 0.05


SHEAR = [{"rotate": [30.0, 1.0, 1.0, 0.0]}, {"scale": [1.5, 0.6, 1.0]}, {"rotate": [40.0, 0.0, 0.0, 1.0]}]
HARD = {
    "base": {},
    "shear-normalize": dict(normal_mode="normalize", objects=[dict(scene_dict()["objects"][0], transform=SHEAR)]),
    "two-side-mirrored": dict(light_model={"two_side": True, "local_viewer": True, "color_control": "separate_specular"},
                              objects=[{"name": "plane", "material": "m",
                                        "mesh": {"plane": {"size": [3.0, 3.0], "divisions": [2, 2]}},
                                        "transform": [{"rotate": [110.0, 1.0, 0.3, 0.0]}, {"scale": [-1.0, 1.0, 1.0]}]}]),
    "ortho-behind-eye": dict(projection={"ortho": [-2.0, 1.5, -1.2, 2.0, -5.0, 10.0]}, viewport=[96, 80]),
    "stretched-off-centre": dict(projection={"frustum": [-0.3, 0.5, -0.2, 0.4, 1.0, 20.0]}, viewport=[96, 96]),
    "non-rigid-view": dict(view=[{"scale": [1.0, 1.3, 1.0]},
                                 {"look_at": {"eye": [1, 2, 5], "center": [0, 0, 0], "up": [0, 1, 0]}}]),
    "eye-light-lighting-off": dict(lighting=False, clear_color=[0.1, 0.2, 0.3, 1.0], shade_model="flat",
                                   lights=[{"index": 0, "position": [0.5, 0.5, 0.0, 1.0], "specified_in": "eye"}]),
    "beyond-gl": dict(beyond_gl=True, lights=[{"index": 9, "position": [1.0, 2.0, 3.0, 1.0], "enabled": False}]),
}


@pytest.mark.parametrize("name", list(HARD))
def test_hard_cases_round_trip(name):
    s = sc.scene_from_dict(scene_dict(**HARD[name]))
    e = round_trip(s)
    assert_equivalent(s, e)
    assert e.beyond_gl == (name == "beyond-gl")


def test_export_needs_a_camera_and_reports_what_it_leaves_out():
    with pytest.raises(GLStateError, match="scene.camera = None: a GL frame needs a camera"):
        exporter.export_scene(bpy.context.scene)
    importer.build_scene(sc.scene_from_dict(scene_dict()), method="pixel")
    bpy.ops.mesh.primitive_cube_add()
    res = exporter.export_scene(bpy.context.scene)
    assert res.warnings == ["objects['Cube']: no GL material, left out"]
    assert [o.name for o in res.scene.objects] == ["ball"]


def author_blend(path, addon):
    """A scene made the way a user makes it: primitives, a camera, GL lights from the add-on's
    operator, values through the RNA properties, Apply on the selection, save."""
    bpy.ops.mesh.primitive_uv_sphere_add(segments=16, ring_count=8, radius=1.0)
    ball = bpy.context.object
    bpy.ops.object.shade_smooth()
    bpy.ops.mesh.primitive_cube_add(size=1.0, location=(1.8, 0.5, -0.3))  # flat: corner normals
    cube = bpy.context.object
    user = bpy.data.materials.new("user nodes")  # a user's own tree: kept and the result still exact
    cube.data.materials.append(user)
    scene = bpy.context.scene
    cam = bpy.data.objects.new("cam", bpy.data.cameras.new("cam"))
    scene.collection.objects.link(cam)
    cam.location, cam.rotation_euler = (0.5, -6.0, 2.0), (math.radians(75), 0.0, math.radians(5))
    scene.camera = cam
    scene.render.resolution_x, scene.render.resolution_y = 96, 72
    bpy.ops.gl_lighting.light_add(index=0, directional=True)
    bpy.context.object.rotation_euler = (0.5, 0.3, 0.0)
    bpy.context.object.gl_light.diffuse = (0.5, 0.5, 0.45, 1.0)
    bpy.ops.gl_lighting.light_add(index=1)
    l1 = bpy.context.object
    l1.location, l1.rotation_euler = (-2.0, -2.0, 2.0), (math.radians(45), 0.0, math.radians(-45))
    g = l1.gl_light
    g.diffuse, g.specular = (0.6, 0.4, 0.3, 1.0), (0.5, 0.5, 0.5, 1.0)
    g.spot, g.spot_cutoff, g.spot_exponent, g.linear_attenuation = True, 40.0, 2.0, 0.1
    scene.gl_state.ambient = (0.1, 0.1, 0.1, 1.0)
    for o in scene.objects:
        o.select_set(o in (ball, cube))
    bpy.context.view_layer.objects.active = ball
    bpy.ops.gl_lighting.apply(scope="SELECTED")
    m = ball.active_material.gl_material
    m.front_diffuse, m.front_specular, m.front_shininess = (0.7, 0.5, 0.4, 1.0), (0.5, 0.5, 0.5, 1.0), 30.0
    bpy.ops.wm.save_as_mainfile(filepath=str(path))


def test_check_a_blend_authored_in_the_panels(tmp_path, addon, capsys):
    blend = tmp_path / "authored.blend"
    author_blend(blend, addon)
    out = tmp_path / "out"
    capsys.readouterr()
    rc = cli.main(["check", str(blend), "--out", str(out)])  # the file's own method: GL's per-vertex look
    summary = capsys.readouterr().out.strip().splitlines()
    assert rc == 0 and len(summary) == 1 and summary[0].startswith("ok   authored.blend cycles smooth 96x72")
    report = json.loads((out / "report.json").read_text())
    s = sc.load(out / "scene.json")  # the GL state read back, a valid scene file
    assert [sl.light.index for sl in s.lights] == [0, 1] and s.lights[1].light.spot_cutoff == 40.0
    assert sorted(s.materials) == ["GL Sphere", "user nodes"] and len(s.objects) == 2
    assert report["ok"] and report["overall"]["max_error_255"] < 0.05 and report["overall"]["pixels"] > 1000
    b = report["blend_file"]  # the .blend itself, as saved, against the same reference
    assert b["ok"] and b["max_error_255"] < 0.05 and b["coverage"]["differ"] <= 2 and b["rewired_on_load"] == []
    ref = render.render(s, "smooth")
    rgb = ref.rgba[..., :3][ref.coverage]
    assert np.mean(np.all((rgb > 0.02) & (rgb < 0.98), axis=1)) > 0.5  # lit, not clamped: the check has teeth


def test_check_blend_needs_gl_materials(tmp_path, capsys):
    bpy.ops.mesh.primitive_cube_add()
    cam = bpy.data.objects.new("cam", bpy.data.cameras.new("cam"))
    bpy.context.scene.collection.objects.link(cam)
    bpy.context.scene.camera = cam
    path = tmp_path / "nothing.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    assert cli.main(["check", str(path), "--method", "phong", "--out", str(tmp_path / "o")]) == 2
    assert "--method phong: must be one of smooth, flat, pixel" in capsys.readouterr().err
    assert cli.main(["check", str(path), "--out", str(tmp_path / "o")]) == 2
    assert "no object with a GL material (Apply GL lighting first); objects['Cube']: no GL material" in \
        capsys.readouterr().err
    assert cli.main(["check", str(tmp_path / "missing.blend"), "--method", "pixel", "--out", str(tmp_path)]) == 2
    assert "missing.blend: no such file" in capsys.readouterr().err


def test_check_blend_flat_takes_quads_and_exports_a_bent_one(tmp_path, capsys):
    """Flat shading of a quad is GL_QUADS (the fourth corner's colour): the scene file gets two
    triangles ending with that corner, so the check compares like with like; a non-planar quad,
    whose split Blender decides, is exported as Blender's triangles given the fourth corner
    (`provoking`), which the check's rebuild merges back into the quad (test_flat_quads.py has
    the lit cases)."""
    from gl_lighting.blender import stored_state

    bpy.ops.mesh.primitive_plane_add(size=2.0)
    plane = bpy.context.object
    mat = bpy.data.materials.new("gl")
    stored_state.ensure_material(mat)
    plane.data.materials.append(mat)
    cam = bpy.data.objects.new("cam", bpy.data.cameras.new("cam"))
    cam.location = (0.0, 0.0, 4.0)
    bpy.context.scene.collection.objects.link(cam)
    bpy.context.scene.camera = cam
    stored_state.ensure_scene(bpy.context.scene)
    path, bent = tmp_path / "quad.blend", tmp_path / "bent.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path), copy=True)
    plane.data.vertices[2].co.z = 0.5
    bpy.ops.wm.save_as_mainfile(filepath=str(bent), copy=True)
    flat = sc.scene_to_dict(exporter.export_scene(bpy.context.scene, method="flat").scene)
    assert flat["objects"][0]["mesh"]["inline"]["provoking"] == [3, 3]  # refused here before
    assert cli.main(["check", str(path), "--method", "flat", "--allow-no-lights", "--size", "32x32",
                     "--out", str(tmp_path / "o")]) == 0
    capsys.readouterr()
    assert cli.main(["check", str(bent), "--method", "flat", "--allow-no-lights", "--out", str(tmp_path / "o")]) == 0


def test_index_properties_read_whole_are_the_values_blender_gives_one_by_one(factory_startup):
    """flat_faces.indices (foreach_get into uint32, the properties' own type) against each item's
    own attribute, on the factory Cube: 6 quads of 4 loops, 12 loop triangles."""
    import bpy

    from gl_lighting.blender.scene_io import flat_faces

    me = bpy.data.objects["Cube"].data
    me.calc_loop_triangles()
    assert len(me.polygons) == 6 and len(me.loop_triangles) == 12
    cases = [(me.polygons, "loop_start", [p.loop_start for p in me.polygons]),
             (me.polygons, "loop_total", [4] * 6),
             (me.polygons, "material_index", [p.material_index for p in me.polygons]),
             (me.loops, "vertex_index", [l.vertex_index for l in me.loops]),
             (me.loop_triangles, "vertices", [v for t in me.loop_triangles for v in t.vertices]),
             (me.loop_triangles, "loops", [v for t in me.loop_triangles for v in t.loops]),
             (me.loop_triangles, "polygon_index", [t.polygon_index for t in me.loop_triangles])]
    for collection, attr, want in cases:
        got = flat_faces.indices(collection, attr, len(want))
        assert got.dtype == np.int64 and got.tolist() == want, attr
    assert [p.loop_start for p in me.polygons] == [0, 4, 8, 12, 16, 20]
