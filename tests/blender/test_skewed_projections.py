"""Skewed projections (the image's x and y axes not perpendicular: glFrustum times a shear, a
glOrtho whose x and y rows are not perpendicular), which no Blender camera has. The camera is
the skew-free box and the objects' geometry is sheared in the camera's frame after GL's
lighting (nodegen/shear.py), which sees the unsheared scene. Imported into the factory startup
file; Cycles against the reference (per pixel, smooth, flat) and against Mesa (per vertex, and
per pixel with lighting off); with GL_NORMALIZE, culling, per-object draw states and an oblique
near plane cutting the ball; live when the camera moves; exported and reopened without the
add-on."""
import numpy as np
import pytest

from blender_helpers import (rendered_before_and_after_reopening_without_the_add_on, require_bpy, scene_dict,
                             camera_moved_and_exported, versus_reference)

bpy = require_bpy()

from gl_lighting.blender.nodegen import per_vertex  # noqa: E402
from gl_lighting.blender.scene_io import exact_render, exporter, importer  # noqa: E402
from gl_lighting.core import compare, render, scene as sc, transforms as T  # noqa: E402

TOL = 0.5  # /255
SHEAR = np.array([[1.0, 0.3, 0, 0], [0, 1.0, 0, 0], [0, 0, 1.0, 0], [0, 0, 0, 1.0]])  # x += 0.3·y in eye space
FRUSTUM = T.frustum(-0.3, 0.5, -0.2, 0.4, 1.0, 20.0)
SKEWED_FRUSTUM = FRUSTUM @ SHEAR
# x_ndc = (x + 0.4·y)/2 after a turn: x and y rows not perpendicular
SKEWED_ORTHO = T.ortho(-2.0, 2.0, -2.0, 2.0, -10.0, 10.0) @ np.array(
    [[1.0, 0.4, 0, 0], [0, 1.0, 0, 0], [0, 0, 1.0, 0], [0, 0, 0, 1.0]]) @ T.rotate(10.0, 1.0, 0.0, 0.0)
BALL = {"sphere": {"radius": 1.0, "slices": 24, "stacks": 16}}
MODEL = {"local_viewer": True, "two_side": True, "ambient": [0.1, 0.1, 0.1, 1.0]}


def _cut_by_an_oblique_plane():
    """The skewed frustum with an oblique near plane through the ball (z ≥ −w is plane(e) ≥ 0;
    seen from the view's eye at (1, 2, 5) the ball's centre is at eye depth ≈ 5.48):
    plane(e) = (0.4, 0, −1)·e − 5.48."""
    p = SKEWED_FRUSTUM.copy()
    plane = np.array([0.4, 0.0, -1.0, -5.48])
    p[2] = 0.1 * plane - p[3]
    return p


CASES = {
    "skewed frustum": dict(projection={"matrix": SKEWED_FRUSTUM.tolist()}, light_model=MODEL),
    "skewed ortho": dict(projection={"matrix": SKEWED_ORTHO.tolist()}, light_model=MODEL),
    "skewed frustum, GL_NORMALIZE": dict(projection={"matrix": SKEWED_FRUSTUM.tolist()}, light_model=MODEL,
                                         normal_mode="normalize"),
    "skewed frustum cutting the ball obliquely": dict(projection={"matrix": _cut_by_an_oblique_plane().tolist()},
                                                      light_model=MODEL),
}


def build(d, method):
    s = sc.scene_from_dict(scene_dict(**d))
    built = importer.build_scene(s, method=method)
    bpy.data.objects["Cube"].hide_render = True
    return s, built


def _rendered(s, method):
    blender = exact_render.render(bpy.context.scene)
    ref = render.render(s, method)
    mask = render.comparable(ref, blender.coverage, method)
    return blender, ref, mask


@pytest.mark.parametrize("method", ["pixel", "smooth", "flat"])
@pytest.mark.parametrize("name", list(CASES))
def test_skewed_projections_match_the_reference(factory_startup, name, method):
    s, built = build(CASES[name], method)
    assert built.camera["gl_shear"] != 0
    blender, ref, mask = _rendered(s, method)
    assert not (mask & (blender.coverage != ref.coverage)).any()
    assert int((blender.coverage != ref.coverage).sum()) < 0.03 * ref.coverage.sum()
    stats = compare.compare(blender.rgba, ref.rgba, mask)
    print(name, method, stats)
    assert mask.sum() > 300 and stats.max_error_255 <= TOL, stats


def test_the_skew_is_not_vacuous(factory_startup):
    """The skewed frustum's image is not the plain frustum's (the ball's outline moves)."""
    a = render.render(sc.scene_from_dict(scene_dict(**CASES["skewed frustum"])), "pixel")
    b = render.render(sc.scene_from_dict(scene_dict(**dict(CASES["skewed frustum"],
                                                           projection={"matrix": FRUSTUM.tolist()}))), "pixel")
    assert int((a.coverage != b.coverage).sum()) > 200


@pytest.mark.parametrize("name", ["skewed frustum", "skewed ortho", "skewed frustum cutting the ball obliquely"])
def test_skewed_projections_match_mesa_per_vertex(factory_startup, gl, name):
    s, _ = build(CASES[name], "smooth")
    blender = exact_render.render(bpy.context.scene)
    mesa, mesa_tri = gl.render(s, "smooth"), gl.triangle_ids(s)
    ours = render.render(s, "smooth")
    both = compare.interior_mask(blender.coverage) & compare.interior_mask(mesa_tri >= 0)
    assert int((both & (mesa_tri != ours.triangle)).sum()) < 0.01 * both.sum()
    mask = both & (mesa_tri == ours.triangle) & render.comparable(ours, blender.coverage, "smooth")
    stats = compare.compare(blender.rgba, mesa, mask)
    print(name, stats)
    assert mask.sum() > 300 and stats.max_error_255 <= TOL, stats


def test_skewed_unlit_colours_per_pixel_match_mesa(factory_startup, gl):
    """Lighting off, per-vertex glColor: GL's per-pixel output is its interpolated colour, which
    the per-pixel trees reproduce too; under the skew the interpolation is still GL's."""
    base = sc.scene_from_dict(scene_dict(**CASES["skewed frustum"]))
    m = base.objects[0].mesh()
    pos = np.asarray(m.positions, dtype=float)
    colours = np.c_[0.5 + 0.4 * np.sin(3 * pos), np.ones(len(pos))]
    obj = dict(scene_dict()["objects"][0], mesh={"inline": {
        "positions": pos.tolist(), "normals": np.asarray(m.normals).tolist(),
        "triangles": np.asarray(m.triangles).tolist(), "colors": colours.tolist()}})
    s, _ = build(dict(CASES["skewed frustum"], lighting=False, objects=[obj]), "pixel")
    blender = exact_render.render(bpy.context.scene)
    mesa, mesa_tri = gl.render(s, "smooth"), gl.triangle_ids(s)
    ours = render.render(s, "pixel")
    both = compare.interior_mask(blender.coverage) & compare.interior_mask(mesa_tri >= 0)
    assert int((both & (mesa_tri != ours.triangle)).sum()) < 0.01 * both.sum()
    stats = compare.compare(blender.rgba, mesa, both & (mesa_tri == ours.triangle))
    assert stats.pixels > 300 and stats.max_error_255 <= TOL, stats


def test_skewed_unlit_colours_outside_0_1_are_clamped_per_vertex(factory_startup, gl):
    """Lighting off, glColor outside [0, 1] (0.5 + 1.2·sin): GL clamps each vertex's colour before
    it is interpolated (§2.14.8). Under a skew the object's one GL modifier clamps and then shears;
    Mesa (GL's own clamp and interpolation) and the reference agree with Cycles."""
    base = sc.scene_from_dict(scene_dict(**CASES["skewed frustum"]))
    m = base.objects[0].mesh()
    pos = np.asarray(m.positions, dtype=float)
    colours = np.c_[0.5 + 1.2 * np.sin(3 * pos), np.ones(len(pos))]
    assert (colours < 0).any() and (colours > 1).any()
    obj = dict(scene_dict()["objects"][0], mesh={"inline": {
        "positions": pos.tolist(), "normals": np.asarray(m.normals).tolist(),
        "triangles": np.asarray(m.triangles).tolist(), "colors": colours.tolist()}})
    s, built = build(dict(CASES["skewed frustum"], lighting=False, objects=[obj]), "pixel")
    tree = per_vertex.our_modifier(built.objects[0]).node_group
    assert "clamp store clamped colour" in tree.nodes and "skew sheared" in tree.nodes  # clamp, then shear
    blender = exact_render.render(bpy.context.scene)
    _, mask, stats = versus_reference(blender, s, "pixel")
    assert mask.sum() > 300 and stats.max_error_255 <= TOL, stats
    mesa, mesa_tri = gl.render(s, "smooth"), gl.triangle_ids(s)
    ours = render.render(s, "pixel")
    both = compare.interior_mask(blender.coverage) & compare.interior_mask(mesa_tri >= 0)
    stats = compare.compare(blender.rgba, mesa, both & (mesa_tri == ours.triangle))
    assert stats.pixels > 300 and stats.max_error_255 <= TOL, stats


@pytest.mark.parametrize("method", ["pixel", "smooth"])
def test_per_object_states_and_culling_under_a_skew(factory_startup, method):
    """Objects of their own draw states (one culls its front faces, one is flat, one unlit): the
    facing test and each state's trees under the shear."""
    d = dict(CASES["skewed frustum"], version=2, objects=[
        {"name": f"ball{k}", "mesh": BALL, "material": "m", "state": state,
         "transform": [{"translate": [-1.6 + 1.6 * k, 0.3 * k - 0.3, 0.0]}, {"scale": [0.7, 0.7, 0.7]}]}
        for k, state in enumerate([{"cull_face": "front"}, {"shade_model": "flat"}, {"lighting": False}])])
    s, _ = build(d, method)
    blender, ref, mask = _rendered(s, None if method == "smooth" else method)
    stats = compare.compare(blender.rgba, ref.rgba, mask)
    print(method, stats)
    assert mask.sum() > 300 and stats.max_error_255 <= TOL, stats


def test_the_shear_follows_the_camera_live(factory_startup):
    """The camera moved after import: the shear reads its transform (no recompile), and the scene
    exported from Blender (the box, the shear and the GL eye read back) is what Cycles draws."""
    s, built = build(CASES["skewed frustum"], "pixel")
    before, moved, again = camera_moved_and_exported(built.camera, 0.3, 0.1)
    _, mask, stats = versus_reference(moved, again, "pixel")
    assert mask.sum() > 300 and stats.max_error_255 <= TOL
    assert np.abs(moved.rgba - before.rgba).max() > 0.05


@pytest.mark.parametrize("name", ["skewed frustum", "skewed frustum cutting the ball obliquely"])
def test_export_writes_the_skew_back(factory_startup, name):
    s, _ = build(CASES[name], "pixel")
    out = sc.scene_from_dict(exporter.export_to_dict(bpy.context.scene))
    a, b = render.render(s, "pixel"), render.render(out, "pixel")
    mask = render.comparable(a, b.coverage, "pixel")
    assert int((a.coverage != b.coverage).sum()) == 0
    assert mask.sum() > 300 and compare.compare(b.rgba, a.rgba, mask).max_error_255 < 0.05


@pytest.mark.parametrize("method", ["pixel", "smooth"])
def test_a_saved_file_shears_the_same_without_the_add_on(factory_startup, tmp_path, method):
    before, after = rendered_before_and_after_reopening_without_the_add_on(
        tmp_path, lambda: build(CASES["skewed frustum"], method))
    assert np.array_equal(after, before)


def test_blender_normals_are_refused_under_a_skew(factory_startup):
    from gl_lighting.blender.nodegen import compiler

    build(CASES["skewed frustum"], "pixel")
    with pytest.raises(ValueError, match="sheared"):
        compiler.compile_scene(bpy.context.scene, method="pixel", normal_source="blender")


@pytest.mark.parametrize("method", ["pixel", "smooth"])
@pytest.mark.parametrize("name", ["skewed frustum", "skewed ortho", "skewed frustum cutting the ball obliquely"])
def test_eevee_draws_skews_and_cuts(factory_startup, name, method):
    """EEVEE (visual parity, 1/255: half floats) shears and clips as Cycles does."""
    ok, detail = exact_render.egl_status()
    if not ok:
        pytest.skip(detail)
    s, _ = build(CASES[name], method)
    blender = exact_render.render(bpy.context.scene, engine="eevee")
    ref = render.render(s, method)
    mask = render.comparable(ref, blender.coverage, method)
    stats = compare.compare(blender.rgba, ref.rgba, mask)
    assert mask.sum() > 300 and stats.max_error_255 <= 1.0, stats
