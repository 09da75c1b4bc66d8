"""Face culling under a projection given as a matrix that is no glFrustum or glOrtho (GL 2.1
§2.14.1, eq. 2.6: facing is the sign of the triangle's window-space area, whatever P is). The
Blender camera of such a projection reproduces GL's window (space_mapping.projection_camera:
it sits at the projection's centre, or looks along its parallel lines of sight), so the
object's tree tests facing in the camera's image (N·(C − P), or N·ẑ_camera), not from the GL
eye. Imported into the factory startup file; Cycles against the reference and against Mesa."""
import numpy as np
import pytest

from blender_helpers import (rendered_before_and_after_reopening_without_the_add_on, require_bpy, scene_dict,
                             camera_moved_and_exported, versus_reference)

bpy = require_bpy()

from gl_lighting.blender.scene_io import exact_render, importer  # noqa: E402
from gl_lighting.core import compare, render, scene as sc, transforms as tf  # noqa: E402

TOLERANCE_255 = 0.5

PROJECTIONS = {
    # a glFrustum behind a turn of the eye: a perspective camera at the eye, turned
    "turned frustum": tf.frustum(-0.5, 0.5, -0.5, 0.5, 1.0, 20.0) @ tf.rotate(15.0, 0.0, 1.0, 0.0),
    # a glFrustum seen from a point beside the eye: the centre of projection is not the GL eye
    "moved frustum": tf.frustum(-0.5, 0.5, -0.5, 0.5, 1.0, 20.0) @ tf.translate(0.8, -0.4, 0.0),
    # a glOrtho behind a turn: parallel lines of sight that are not the eye's z axis
    "turned ortho": tf.ortho(-3.0, 3.0, -3.0, 3.0, -10.0, 10.0) @ tf.rotate(25.0, 1.0, 0.0, 0.0),
    # mirrored in x: GL's window winding flips with it
    "mirrored frustum": tf.frustum(-0.5, 0.5, -0.5, 0.5, 1.0, 20.0) @ tf.scale(-1.0, 1.0, 1.0)
    @ tf.rotate(10.0, 1.0, 0.0, 0.0),
}

SPHERE = {"sphere": {"radius": 0.9, "slices": 14, "stacks": 10}}


def _scene(proj, states):
    d = scene_dict(version=2)
    d["light_model"]["two_side"] = True  # the inside of a front-culled ball shows its back colours
    d["projection"] = {"matrix": np.asarray(proj).tolist()}
    d["objects"] = [{"name": f"ball{k}", "mesh": SPHERE, "material": "m",
                     "transform": [{"translate": [-1.6 + 1.6 * k, 0.3 * k - 0.3, 0.0]},
                                   {"rotate": [30.0 * k, 1.0, 1.0, 0.0]}], "state": state}
                    for k, state in enumerate(states)]
    return d


STATES = [{"cull_face": "back"}, {"cull_face": "front"}, {"cull_face": "front", "front_face": "cw"}]


def _culled_somewhere(s):
    """How far the reference is from itself with culling off (the test is not vacuous: the
    front-culled balls show their insides)."""
    d = sc.scene_to_dict(s)
    d["states"] = {}
    for o in d["objects"]:
        o["state"] = None
    plain = render.render(sc.scene_from_dict(d), None)
    return float(np.abs(plain.rgba - render.render(s, None).rgba).max() * 255)


@pytest.mark.parametrize("name", sorted(PROJECTIONS))
def test_culling_under_a_projection_matrix_matches_the_reference(factory_startup, name):
    s = sc.scene_from_dict(_scene(PROJECTIONS[name], STATES))
    built = importer.build_scene(s)
    assert "gl_eye_position" in built.camera  # a general projection's camera, not a glFrustum/glOrtho
    bpy.data.objects["Cube"].hide_render = True
    blender = exact_render.render(bpy.context.scene)
    # a pixel centre on the edge to a culled triangle is the tie rule's: no coverage differs inside
    ref, mask, stats = versus_reference(blender, s)
    assert int((blender.coverage != ref.coverage).sum()) < 0.02 * ref.coverage.sum()
    assert mask.sum() > 500 and stats.max_error_255 <= TOLERANCE_255, stats
    assert _culled_somewhere(s) > 20


@pytest.mark.parametrize("name", sorted(PROJECTIONS))
def test_culling_under_a_projection_matrix_matches_mesa(gl, name):
    s = sc.scene_from_dict(_scene(PROJECTIONS[name], STATES))
    importer.build_scene(s)
    blender = exact_render.render(bpy.context.scene)
    mesa = gl.render(s)
    mesa_tri = gl.triangle_ids(s)
    interior = compare.interior_mask(blender.coverage & (mesa_tri >= 0))
    ours = render.render(s)
    mask = interior & (mesa_tri == ours.triangle) & render.comparable(ours, blender.coverage, None)
    # Mesa culls what Blender does: inside both, the same triangle (front or back) is drawn
    both = compare.interior_mask(blender.coverage) & compare.interior_mask(mesa_tri >= 0)
    assert int((both & (mesa_tri != ours.triangle)).sum()) < 0.01 * both.sum()
    assert mask.sum() > 300
    assert compare.compare(blender.rgba, mesa, mask).max_error_255 <= TOLERANCE_255


def test_culling_follows_the_camera_live(factory_startup):
    """The camera of a general projection moved: the facing test reads its transform (no
    recompile); the exported scene (its projection read back from the camera) says what GL draws."""
    s = sc.scene_from_dict(_scene(PROJECTIONS["moved frustum"], STATES))
    built = importer.build_scene(s)
    bpy.data.objects["Cube"].hide_render = True
    before, moved, again = camera_moved_and_exported(built.camera, 0.6, 0.15)
    _, _, stats = versus_reference(moved, again)
    assert stats.max_error_255 <= TOLERANCE_255
    assert np.abs(moved.rgba - before.rgba).max() > 0.05


def test_a_saved_file_culls_the_same_without_the_add_on(factory_startup, tmp_path):
    before, after = rendered_before_and_after_reopening_without_the_add_on(
        tmp_path, lambda: importer.build_scene(sc.scene_from_dict(_scene(PROJECTIONS["moved frustum"], STATES))))
    assert np.array_equal(after, before)
