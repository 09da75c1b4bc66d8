"""Blender quads and n-gons lit flat (GL_FLAT) on the factory startup file: a quad shows its
fourth corner's colour (GL_QUADS), an n-gon its first (GL_POLYGON), GL 2.1 §2.14.7 Table 2.2.

Blender (Cycles) is compared with the core's reference of the exported scene (whose triangles
all end with the face's provoking corner, scene_io/flat_faces.py) and with real GL: Mesa drawing
the Blender faces themselves with glBegin(GL_QUADS) / glBegin(GL_POLYGON), from the mesh's own
positions, corner normals and world matrix (not the exported triangles). The camera, light and
material state given to Mesa is the exported scene's (tested on its own in test_export.py)."""
import numpy as np
import pytest

from blender_helpers import require_bpy

bpy = require_bpy()

import mesa_gl  # noqa: E402
from gl_lighting import checker  # noqa: E402
from gl_lighting.blender import stored_state  # noqa: E402
from gl_lighting.blender.scene_io import exact_render, exporter  # noqa: E402
from gl_lighting.core import compare, render as core_render, scene as sc  # noqa: E402
from test_artist_session import apply_to, use_as_gl_light  # noqa: E402

TOLERANCE = 0.5  # /255
SIZE = (160, 90)


@pytest.fixture(autouse=True)
def registered(addon):
    yield addon


def _factory_gl(flat_scene=True):
    """Use as GL Light on 'Light', Apply on the Cube; the scene's glShadeModel flat."""
    light, cube = bpy.data.objects["Light"], bpy.data.objects["Cube"]
    bpy.context.view_layer.update()
    use_as_gl_light(light)
    apply_to(cube)
    if flat_scene:
        bpy.context.scene.gl_state.shade_model = "FLAT"  # the Scene panel's field
    bpy.context.view_layer.update()
    return light, cube


def _render(scene):
    scene.render.resolution_x, scene.render.resolution_y = SIZE
    scene.render.resolution_percentage = 100
    return exact_render.render(scene)


def _reference(scene):
    res = exporter.export_scene(scene)
    s = sc.scene_from_dict(sc.scene_to_dict(res.scene))
    return res, s, core_render.render(s, None)


def _against_reference(scene):
    blender = _render(scene)
    _res, _s, ref = _reference(scene)
    assert int((blender.coverage != ref.coverage).sum()) == 0
    mask = core_render.comparable(ref, blender.coverage, None)
    assert mask.sum() > 500
    return compare.compare(blender.rgba, ref.rgba, mask)


def _corner_arrays(obj):
    """(positions (L, 3), corner normals (L, 3), faces [(loop indices)]) of the mesh as rendered."""
    ev = obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
    me = ev.data
    co = np.array([tuple(me.vertices[lp.vertex_index].co) for lp in me.loops], dtype=np.float64)
    nor = np.array([tuple(c.vector) for c in me.corner_normals], dtype=np.float64)
    return co, nor, [tuple(p.loop_indices) for p in me.polygons]


def mesa_faces(gl, scene, res, s):
    """Mesa's image of the Blender objects, each face its own GL primitive: GL_TRIANGLES,
    GL_QUADS or GL_POLYGON by its corner count, vertices in the face's corner order, glShadeModel
    by the object's draw state; unorm16 colour buffer, depth GL_LESS (row 0 = top)."""
    GL = mesa_gl.GL  # loaded by the context, on the osmesa platform
    gl.begin_frame(s)
    GL.glDisableClientState(GL.GL_VERTEX_ARRAY)
    GL.glDisableClientState(GL.GL_NORMAL_ARRAY)
    GL.glDisableClientState(GL.GL_COLOR_ARRAY)
    for sobj in s.objects:
        obj = scene.objects[res.objects[sobj.name][0]]
        view = mesa_gl.drawn(s, sobj)
        gl._common_state(view, view.shade_model, clamp=True)
        gl._object_state(view, sobj)
        GL.glMatrixMode(GL.GL_MODELVIEW)
        GL.glLoadMatrixd(mesa_gl._mat(s.view_matrix() @ np.array(obj.matrix_world, dtype=np.float64)))
        co, nor, faces = _corner_arrays(obj)
        for face in faces:
            GL.glBegin({3: GL.GL_TRIANGLES, 4: GL.GL_QUADS}.get(len(face), GL.GL_POLYGON))
            for li in face:
                GL.glColor4d(1.0, 1.0, 1.0, 1.0)
                GL.glNormal3dv(nor[li])
                GL.glVertex3dv(co[li])
            GL.glEnd()
    return gl.end_frame(s)


def _against_mesa(gl, scene):
    blender = _render(scene)
    res, s, ref = _reference(scene)
    mesa = mesa_faces(gl, scene, res, s)
    # interior of both, flat edges and face seams left out (a pixel centre on an edge is either face's)
    mask = core_render.comparable(ref, blender.coverage, None) & compare.interior_mask(mesa[..., 3] > 0)
    assert mask.sum() > 500
    return compare.compare(blender.rgba, mesa, mask), blender, mesa, mask


def test_factory_cube_lit_flat_renders_as_the_exported_reference(factory_startup):
    _light, cube = _factory_gl()
    assert stored_state.scene_method(bpy.context.scene) == "flat" and len(cube.data.polygons[0].vertices) == 4
    stats = _against_reference(bpy.context.scene)
    assert stats.max_error_255 <= TOLERANCE, stats  # 26.95/255 before the exporter kept GL_QUADS' vertex


@pytest.mark.parametrize("shade", ["flat", "smooth"])
def test_exported_triangles_of_the_factory_cube(factory_startup, shade):
    """Flat: each quad (0, 1, 2, 3) as (0, 1, 3), (1, 2, 3), both ending with corner 3, position and
    normal; smooth: Blender's own split (0, 1, 2), (0, 2, 3)."""
    _light, cube = _factory_gl(flat_scene=shade == "flat")
    res = exporter.export_scene(bpy.context.scene)
    mesh = res.scene.objects[0].mesh()
    tris = mesh.positions[mesh.triangles]  # (T, 3 corners, xyz)
    tri_n = mesh.normals[mesh.triangles]
    co, nor, faces = _corner_arrays(cube)
    want = [(0, 1, 3), (1, 2, 3)] if shade == "flat" else [(0, 1, 2), (0, 2, 3)]
    expected = np.array([[co[face[k]] for k in t] for face in faces for t in want])
    expected_n = np.array([[nor[face[k]] for k in t] for face in faces for t in want])
    assert len(tris) == 12
    np.testing.assert_allclose(tris, expected, atol=1e-6)
    np.testing.assert_allclose(tri_n, expected_n, atol=1e-6)


def test_factory_cube_with_its_own_flat_draw_state(factory_startup):
    _light, cube = _factory_gl(flat_scene=False)
    cube.gl_draw.shade_model = "FLAT"  # the Object tab's GL Draw State, the scene staying smooth
    bpy.context.view_layer.update()
    assert cube["gl_shade_model"] == "flat" and stored_state.scene_method(bpy.context.scene) == "smooth"
    stats = _against_reference(bpy.context.scene)
    assert stats.max_error_255 <= TOLERANCE, stats


def test_factory_cube_lit_flat_is_gl_quads_in_mesa(factory_startup, gl):
    _factory_gl()
    stats, blender, mesa, mask = _against_mesa(gl, bpy.context.scene)
    assert stats.max_error_255 <= TOLERANCE, stats
    # each visible face one colour: GL_QUADS' fourth vertex, not a mix of two triangles' last ones
    assert len(np.unique(np.round(mesa[mask][:, :3], 4), axis=0)) == 3


def test_cylinder_cap_is_gl_polygon_in_mesa(factory_startup, gl):
    """A 5-vertex cylinder: pentagon caps (GL_POLYGON: the first corner's colour) and quad sides."""
    _light, cube = _factory_gl()
    bpy.ops.mesh.primitive_cylinder_add(vertices=5, radius=1.2, depth=1.0, location=(0.0, 0.0, 0.0))
    cyl = bpy.context.active_object
    cyl.data.materials.append(cube.active_material)
    bpy.data.objects.remove(cube)
    bpy.context.view_layer.update()
    assert sorted(len(p.vertices) for p in cyl.data.polygons) == [4] * 5 + [5, 5]
    stats, blender, mesa, mask = _against_mesa(gl, bpy.context.scene)
    assert stats.max_error_255 <= TOLERANCE, stats
    assert _against_reference(bpy.context.scene).max_error_255 <= TOLERANCE


def test_custom_corner_normals_light_the_provoking_corner(factory_startup, gl):
    """Custom normals differing per corner: GL_FLAT lights with the provoking corner's normal."""
    cube = bpy.data.objects["Cube"]
    me = cube.data
    rng = np.random.default_rng(7)
    face_n = np.array([tuple(me.polygons[lp_face].normal) for lp_face in
                       np.repeat(np.arange(len(me.polygons)), [p.loop_total for p in me.polygons])])
    n = face_n + rng.uniform(-0.35, 0.35, face_n.shape)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    me.normals_split_custom_set(n.tolist())
    bpy.context.view_layer.update()
    _factory_gl()
    got = np.array([tuple(c.vector) for c in cube.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
                    .corner_normals])
    assert np.abs(got - n).max() < 1e-3  # the custom normals are what Blender has per corner
    stats, _blender, _mesa, _mask = _against_mesa(gl, bpy.context.scene)
    assert stats.max_error_255 <= TOLERANCE, stats
    assert _against_reference(bpy.context.scene).max_error_255 <= TOLERANCE


def test_check_blend_accepts_the_flat_factory_cube(factory_startup, tmp_path):
    _factory_gl()
    assert _against_reference(bpy.context.scene).max_error_255 <= TOLERANCE  # looked at before saving
    path = tmp_path / "cube.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    result = checker.check_blend(path, tmp_path / "out", method="flat", size=(96, 54), replace_file=True)
    assert result.ok, result.report
    assert result.report["blend_file"]["max_error_255"] <= TOLERANCE
    assert result.report["overall"]["max_error_255"] <= TOLERANCE


def test_check_blend_of_a_per_object_flat_cube_beside_a_smooth_one(factory_startup, tmp_path):
    """The .blend's own render is compared like the scene file: each object by its own shade model."""
    _light, cube = _factory_gl(flat_scene=False)
    other = cube.copy()  # shares 'Material' and the mesh
    other.location = (0.0, 2.6, 0.0)
    bpy.context.collection.objects.link(other)
    other.gl_draw.shade_model = "FLAT"
    bpy.context.view_layer.update()
    assert _against_reference(bpy.context.scene).max_error_255 <= TOLERANCE  # looked at before saving
    path, name = tmp_path / "two.blend", other.name
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    # the .blend's own method: smooth
    result = checker.check_blend(path, tmp_path / "out", size=(96, 54), replace_file=True)
    assert result.ok and result.report["blend_file"]["max_error_255"] <= TOLERANCE, result.report["blend_file"]
    assert result.report["objects"][name]["draw_state"]["shade_model"] == "flat"


def _dart(reflex_corner: int, lift: float = 0.0):
    """A concave quad in the camera's view: a square with one corner pushed in past the diagonal,
    and lifted off the plane by `lift`."""
    square = [(-2.0, -2.0), (2.0, -2.0), (2.0, 2.0), (-2.0, 2.0)]
    square[reflex_corner] = tuple(0.4 * c for c in square[(reflex_corner + 2) % 4])
    me = bpy.data.meshes.new("dart")
    me.from_pydata([(x, y, lift if k == reflex_corner else 0.0) for k, (x, y) in enumerate(square)], [],
                   [(0, 1, 2, 3)])
    return me


@pytest.mark.parametrize("lift", [0.0, 0.8])
@pytest.mark.parametrize("reflex", [1, 3])
def test_concave_quad_split_by_blender_through_its_fourth_corner(factory_startup, reflex, lift):
    """Reflex at corner 1 or 3: Blender splits 1-3 itself, the diagonal through the provoking corner,
    so its own triangles are exported, planar or not."""
    _light, cube = _factory_gl()
    cube.data = _dart(reflex, lift)
    cube.data.materials.append(bpy.data.materials["Material"])
    cube.rotation_euler = (0.9, 0.0, 0.8)
    bpy.context.view_layer.update()
    assert _against_reference(bpy.context.scene).max_error_255 <= TOLERANCE


def _exported_mesh(scene):
    res = exporter.export_scene(scene)
    return sc.scene_to_dict(res.scene)["objects"][0]["mesh"]["inline"]


@pytest.mark.parametrize("reflex", [0, 2])
def test_concave_quad_the_fan_would_leave_is_its_own_triangles_with_the_fourth_corner(factory_startup, reflex):
    """Reflex at corner 0 or 2: Blender splits 1-3 or 0-2, and the fan through corner 3 would leave
    the face; the exported triangles are Blender's own, each showing corner 3 (the `provoking`
    field), where the exporter refused before."""
    _light, cube = _factory_gl()
    cube.data = _dart(reflex)
    cube.data.materials.append(bpy.data.materials["Material"])
    cube.rotation_euler = (0.9, 0.0, 0.8)
    bpy.context.view_layer.update()
    inline = _exported_mesh(bpy.context.scene)
    fourth = [k for k, p in enumerate(inline["positions"])
              if np.allclose(p, cube.data.vertices[3].co, atol=1e-6)]
    if "provoking" in inline:
        assert set(inline["provoking"]) == set(fourth) and len(inline["triangles"]) == 2
    assert _against_reference(bpy.context.scene).max_error_255 <= TOLERANCE
    exporter.export_scene(bpy.context.scene, method="smooth")  # smooth: Blender's own split, exported


def _bent_cube():
    _light, cube = _factory_gl()
    cube.data.vertices[0].co.z += 0.3
    cube.data.update()
    bpy.context.view_layer.update()
    return cube


def test_non_planar_flat_quad_is_blenders_split_with_the_fourth_corner(factory_startup, tmp_path):
    """A corner of the factory Cube lifted: its three quads are bent, Blender splits them 0-2 and
    the exported triangles are Blender's, each showing its quad's fourth corner (refused before)."""
    _bent_cube()
    inline = _exported_mesh(bpy.context.scene)
    tris, prov = np.array(inline["triangles"]), np.array(inline["provoking"])
    assert len(tris) == 12 and (prov != tris[:, 2]).sum() >= 1  # a bent quad split 0-2 lacks corner 3
    stats = _against_reference(bpy.context.scene)
    assert stats.max_error_255 <= TOLERANCE, stats
    path = tmp_path / "bent.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    # the check rebuilds the exported scene in Blender: the triangles lacking their provoking vertex
    # become their bent quad again (import_plan.provoking_last), which Blender splits as before
    code, line, _ = checker.check_task(_task(path, tmp_path / "out", "flat"))
    assert code == 0, line


@pytest.mark.parametrize("lifted", [1, 3])
def test_non_planar_flat_quad_is_gl_quads_in_mesa(factory_startup, gl, lifted):
    """A square with one corner lifted, which Blender splits 0-2 as Mesa's glBegin(GL_QUADS) does,
    with vertex 3's colour: Blender and the reference of the exported scene against real GL."""
    _light, cube = _factory_gl()
    square = [(-2.0, -2.0, 0.0), (2.0, -2.0, 0.0), (2.0, 2.0, 0.0), (-2.0, 2.0, 0.0)]
    square[lifted] = square[lifted][:2] + (1.2,)
    me = bpy.data.meshes.new("bent")
    me.from_pydata(square, [], [(0, 1, 2, 3)])
    me.materials.append(bpy.data.materials["Material"])
    cube.data = me
    cube.rotation_euler = (0.7, 0.0, 0.5)
    bpy.context.view_layer.update()
    me.calc_loop_triangles()
    assert sorted(sorted(t.vertices) for t in me.loop_triangles) == [[0, 1, 2], [0, 2, 3]]  # Blender's 0-2
    assert "provoking" in _exported_mesh(bpy.context.scene)
    stats, blender, mesa, mask = _against_mesa(gl, bpy.context.scene)
    assert stats.max_error_255 <= TOLERANCE, stats
    _res, _s, ref = _reference(bpy.context.scene)
    assert compare.compare(ref.rgba, mesa, mask).max_error_255 <= TOLERANCE


def test_flat_subdivision_surface_exports_flat(factory_startup, tmp_path):
    """A Subdivision Surface (level 2) over the factory Cube lit flat: its bent quads as Blender's
    own triangles through each quad's fourth corner, against the reference of the export."""
    _light, cube = _factory_gl()
    mod = cube.modifiers.new("Subdivision", "SUBSURF")
    mod.levels = mod.render_levels = 2
    cube.modifiers.move(len(cube.modifiers) - 1, 0)  # before the GL modifier, as an artist's stack
    bpy.context.view_layer.update()
    inline = _exported_mesh(bpy.context.scene)
    assert len(inline["triangles"]) == 6 * 16 * 2 and "provoking" in inline
    stats = _against_reference(bpy.context.scene)
    assert stats.max_error_255 <= TOLERANCE, stats
    path = tmp_path / "subsurf.blend"  # the check also rebuilds the export in Blender: quads again
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    code, line, _ = checker.check_task(_task(path, tmp_path / "out", "flat"))
    assert code == 0, line


def test_concave_ngon_lit_flat_is_its_own_triangles_with_the_first_corner(factory_startup):
    """A concave, non-planar 7-gon (a star's arm folded): Blender's ear clipping, each triangle
    showing corner 0 (GL_POLYGON's provoking vertex), against the reference of the export."""
    _light, cube = _factory_gl()
    pts = [(2.0, 0.0, 0.0), (1.0, 1.8, 0.3), (0.2, 0.4, 0.0), (-1.6, 1.6, -0.4), (-0.5, -0.1, 0.2),
           (-1.5, -1.8, 0.0), (0.6, -0.6, 0.5)]
    me = bpy.data.meshes.new("star")
    me.from_pydata(pts, [], [tuple(range(7))])
    me.materials.append(bpy.data.materials["Material"])
    cube.data = me
    cube.rotation_euler = (0.5, 0.3, 0.2)
    bpy.context.view_layer.update()
    inline = _exported_mesh(bpy.context.scene)
    first = [k for k, p in enumerate(inline["positions"]) if np.allclose(p, pts[0], atol=1e-6)]
    assert len(inline["triangles"]) == 5 and set(inline["provoking"]) == set(first)
    stats = _against_reference(bpy.context.scene)
    assert stats.max_error_255 <= TOLERANCE, stats


def _task(path, out, method):
    from gl_lighting.batch.tasks import Task

    return Task(index=0, input=str(path), out=str(out), method=method, engine="cycles", size=(64, 36),
                tolerance=None, normal_source="gl", allow_no_lights=False, key="")
