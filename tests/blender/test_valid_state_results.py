"""Valid state renders GL's answer, and what is checked is what Cycles renders: a Subdivision
Surface at its render level, linked duplicates of different scales under GL_NORMALIZE, a GL
material given to a curve (which GL cannot light: said in the panel and by the checker). From
the factory startup file, looked at in the same session."""
import json

import pytest

from blender_helpers import require_bpy

bpy = require_bpy()

from gl_lighting import cli  # noqa: E402
from gl_lighting.blender.editing.panels import status  # noqa: E402
from gl_lighting.blender.scene_io import exporter  # noqa: E402
from test_stored_state_checks import factory, render_against  # noqa: E402


@pytest.fixture(autouse=True)
def registered(addon):
    yield addon


def subdivided():
    cube = bpy.data.objects["Cube"]
    mod = cube.modifiers.new("Subdivision", "SUBSURF")  # Blender's default: level 1 shown, 2 rendered
    assert (mod.levels, mod.render_levels) == (1, 2)


@pytest.mark.parametrize("method", ["vertex", "pixel"])
def test_a_default_subdivision_is_checked_at_its_render_level(tmp_path, capsys, method):
    scene, light, mat = factory(method=method, before_apply=subdivided)
    scene.render.resolution_x, scene.render.resolution_y = 128, 96
    exported = exporter.export_scene(scene)
    mod = bpy.data.objects["Cube"].modifiers["Subdivision"]
    assert mod.levels == 1 and mod.show_viewport  # the user's settings are back
    tris = sum(len(o.mesh_spec["inline"]["triangles"]) for o in exported.scene.objects)
    assert tris == 6 * 16 * 2  # level 2: each face in 4 x 4 quads, two triangles each
    stats, _, _ = render_against(scene, exported.scene, "smooth" if method == "vertex" else "pixel")
    assert stats.pixels > 400 and stats.max_error_255 <= 0.5
    path = tmp_path / "subdivided.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    capsys.readouterr()
    assert cli.main(["check", str(path), "--out", str(tmp_path / "out")]) == 0, capsys.readouterr()
    report = json.loads((tmp_path / "out" / "report.json").read_text())
    assert report["blend_file"]["max_error_255"] <= 0.5


def test_linked_duplicates_of_different_scales_under_gl_normalize():
    """GL_NORMALIZE per pixel folds 1/|n·M⁻¹| into the normal per vertex, which depends on each
    object's M; Alt+D duplicates share the mesh, so it is computed per object."""
    def smooth_and_duplicated():
        cube = bpy.data.objects["Cube"]
        mat = cube.active_material
        bpy.data.objects.remove(cube)
        bpy.ops.mesh.primitive_uv_sphere_add(segments=16, ring_count=8, location=(-1.2, 0.0, 0.0))
        ball = bpy.context.object
        ball.data.shade_smooth()
        ball.data.materials.append(mat)
        ball.scale = (0.8, 0.8, 0.8)
        twin = bpy.data.objects.new("Sphere twin", ball.data)  # what Alt+D makes: the same mesh
        bpy.context.collection.objects.link(twin)
        twin.location, twin.scale = (1.3, 0.5, 0.0), (0.4, 1.3, 0.9)
        bpy.context.scene.gl_state.normal_mode = "NORMALIZE"

    scene, light, mat = factory(method="pixel", before_apply=smooth_and_duplicated)
    light.gl_light.spot = False  # light both
    scene.render.resolution_x, scene.render.resolution_y = 128, 96
    exported = exporter.export_scene(scene)
    assert sorted(o.name for o in exported.scene.objects) == ["Sphere", "Sphere twin"]
    stats, ref, mask = render_against(scene, exported.scene, "pixel")
    assert stats.pixels > 700 and stats.max_error_255 <= 0.5


def test_a_gl_material_given_to_a_curve_is_said_in_the_panel_and_by_the_checker(tmp_path, capsys):
    scene, light, mat = factory(method="vertex")
    bpy.ops.curve.primitive_bezier_curve_add(location=(0.0, 0.0, 1.5))
    curve = bpy.context.object
    curve.name = "Curve"
    curve.data.bevel_depth = 0.2  # a curve that renders as a surface
    curve.data.materials.append(mat)
    bpy.context.view_layer.update()
    shown = status.scene_error(scene)
    assert shown.startswith("objects['Curve'].type = 'CURVE': GL lighting needs mesh normals: it renders black")
    path = tmp_path / "curve.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    capsys.readouterr()
    assert cli.main(["check", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["error: objects['Curve'].type = 'CURVE': GL lighting needs mesh normals: only mesh objects "
                   "can be exported"]
