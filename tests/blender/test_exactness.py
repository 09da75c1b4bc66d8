"""Cycles per pixel against the reference per pixel, on what the presets do not cover: every
normal mode under uniform, non-uniform and sheared modelling transforms, two-sided lighting
(mirrored too), the local viewer, separate specular, off-centre and stretched projections, an
orthographic near plane behind the eye, a non-rigid view, eye-space and directional spot lights.

Tolerance: 0.5/255 on interior pixels; measured errors are ~1e-3/255 (float32), so these also
assert < 0.02/255, which would catch a sampling or mapping error of a fraction of a pixel."""
import pytest

from blender_helpers import QUAD, build_and_render, lit_fraction, require_bpy, scene_dict

bpy = require_bpy()

EXACT = 0.02  # /255; see the module docstring

NONUNIFORM = [{"rotate": [30.0, 1.0, 1.0, 0.0]}, {"scale": [1.5, 0.6, 1.0]}]
UNIFORM = [{"rotate": [30.0, 1.0, 1.0, 0.0]}, {"scale": [1.7, 1.7, 1.7]}]
SHEAR = NONUNIFORM + [{"rotate": [40.0, 0.0, 0.0, 1.0]}]  # scale after a rotation: not loc/rot/scale


def ball(transform):
    return [{"name": "ball", "mesh": {"sphere": {"radius": 1.0, "slices": 12, "stacks": 8}}, "material": "m",
             "transform": transform}]


def plane(transform, divisions=4):
    return [{"name": "plane", "mesh": {"plane": {"size": [3.0, 3.0], "divisions": [divisions, divisions]}},
             "material": "m", "transform": transform}]


CASES = {
    **{f"{mode}-{name}": dict(normal_mode=mode, objects=ball(t))
       for mode in ("none", "rescale", "normalize")
       for name, t in (("uniform", UNIFORM), ("nonuniform", NONUNIFORM), ("shear", SHEAR))},
    "two-side-back": dict(light_model={"two_side": True, "ambient": [0.1, 0.1, 0.1, 1]},
                          objects=plane([{"rotate": [110.0, 1.0, 0.3, 0.0]}])),
    "two-side-mirrored": dict(light_model={"two_side": True, "ambient": [0.1, 0.1, 0.1, 1]},
                              objects=plane([{"rotate": [110.0, 1.0, 0.3, 0.0]}, {"scale": [-1.0, 1.0, 1.0]}])),
    "two-side-ball": dict(light_model={"two_side": True, "local_viewer": True}, objects=ball(NONUNIFORM)),
    "local-viewer-separate": dict(light_model={"local_viewer": True, "color_control": "separate_specular",
                                               "ambient": [0.1, 0.1, 0.1, 1]}),
    "off-centre-frustum": dict(projection={"frustum": [-0.3, 0.5, -0.2, 0.4, 1.0, 20.0]}, viewport=[96, 72]),
    "stretched-pixels": dict(projection={"frustum": [-0.3, 0.5, -0.2, 0.4, 1.0, 20.0]}, viewport=[96, 96]),
    "ortho-behind-eye-local-viewer": dict(projection={"ortho": [-2.0, 1.5, -1.2, 2.0, -5.0, 10.0]},
                                          light_model={"local_viewer": True}, viewport=[96, 80]),
    "non-rigid-view": dict(view=[{"scale": [1.0, 1.3, 1.0]},
                                 {"look_at": {"eye": [1, 2, 5], "center": [0, 0, 0], "up": [0, 1, 0]}}]),
    "eye-space-light": dict(lights=[{"index": 0, "position": [0.5, 0.5, 0.0, 1.0], "specified_in": "eye",
                                     "diffuse": [0.6, 0.5, 0.4, 1.0], "specular": [0.4, 0.4, 0.4, 1.0]}]),
    "directional-spot": dict(lights=[{"index": 0, "position": [1.0, 2.0, 3.0, 0.0], "spot_cutoff": 60.0,
                                      "spot_exponent": 2.0, "spot_direction": [-0.2, -0.5, -1.0],
                                      "diffuse": [0.8, 0.6, 0.5, 1.0], "specular": [0.4, 0.4, 0.4, 1.0]}]),
    "moved-light": dict(lights=[{"index": 3, "position": [0.0, 0.0, 2.5, 1.0], "specified_in": "world",
                                 "transform": [{"rotate": [60.0, 1.0, 0.0, 0.0]}],
                                 "diffuse": [0.7, 0.7, 0.7, 1.0], "specular": [0.4, 0.4, 0.4, 1.0],
                                 "constant_attenuation": 0.5, "quadratic_attenuation": 0.1}]),
    "no-lights": dict(lights=[], light_model={"two_side": True, "ambient": [0.3, 0.3, 0.3, 1]},
                      materials={"m": {"front": {"emission": [0.2, 0.1, 0.0, 1.0]}}}),
    "lighting-off-vertex-colours": dict(lighting=False, objects=[
        {"name": "q", "mesh": {"inline": dict(QUAD["inline"], colors=[[1, 0, 0, 1], [0, 1, 0, 1], [0, 0, 1, 1],
                                                                       [1, 1, 1, 1]])}, "material": "m"}]),
}


@pytest.mark.parametrize("name", list(CASES))
def test_matches_reference(name):
    built, blender, ref, mask, stats = build_and_render(scene_dict(**CASES[name]))
    assert stats.pixels > 300, "too few interior pixels to mean anything"
    assert stats.max_error_255 <= 0.5
    assert stats.max_error_255 <= EXACT, stats
    if name not in ("no-lights", "two-side-mirrored"):
        # unclamped pixels, so the comparison has teeth (without GL_NORMALIZE a non-uniform scale
        # lengthens normals and (n·ĥ)^30 saturates half of the ball: GL's own behaviour)
        assert lit_fraction(ref, mask) > 0.4


def test_two_sided_mirrored_object_shows_the_gl_front_face():
    """A mirrored modelview flips the window winding: GL lights the visible side as a front face
    (normal away from the viewer: ambient only). Cycles' Backfacing does not flip for negative
    scale; the tree corrects it with det(M) < 0."""
    _, blender, ref, mask, stats = build_and_render(scene_dict(**CASES["two-side-mirrored"]))
    front_unlit = 0.05 + 0.2 * (0.1 + 0.05)  # e + a_cm·(a_cs + LIGHT0's ambient): nothing lit
    assert abs(ref.rgba[..., 0][mask] - front_unlit).max() < 1e-6
    assert stats.max_error_255 < EXACT


def test_blender_normal_source_is_not_exact_on_coarse_meshes():
    """Why the trees read the GL normals from an attribute: Blender's Normal is renormalised per
    pixel, the reference's GL_NORMALIZE-less per-pixel mode is not (a coarse sphere: several /255)."""
    from gl_lighting.blender.nodegen import compiler
    from gl_lighting.blender.scene_io import exact_render
    from gl_lighting.core import compare

    built, blender, ref, mask, exact = build_and_render(scene_dict(objects=ball([])))
    compiler.compile_scene(built.scene, normal_source="blender")
    approx = compare.compare(exact_render.render(built.scene).rgba, ref.rgba, mask)
    assert exact.max_error_255 < EXACT < 0.5 < approx.max_error_255


def test_sampler_offset_is_measured_and_undone():
    """Cycles' single sample sits ~1/2048 px off the pixel centre; render() shifts the camera by
    the measured offset while rendering and puts the camera back afterwards."""
    from gl_lighting.blender.scene_io import exact_render

    ox, oy = exact_render.calibrate()
    assert abs(ox) < 0.01 and abs(oy) < 0.01  # measured 4.88e-4 px (Cycles 5.0)
    built, blender, ref, mask, stats = build_and_render(scene_dict())
    cam = built.camera.data
    shift = (cam.shift_x, cam.shift_y)
    raw = exact_render.render(built.scene, centre_samples=False).rgba
    assert (cam.shift_x, cam.shift_y) == shift
    from gl_lighting.core import compare

    uncorrected = compare.compare(raw, ref.rgba, mask)
    assert stats.max_error_255 <= uncorrected.max_error_255
