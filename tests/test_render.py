"""The reference renderer: per-vertex lighting then interpolation, checked against hand values.

Scenes use glOrtho(-1, 1, -1, 1, -1, 1) on a 4×4 viewport, so pixel centres sit at
x, y = ±0.25, ±0.75 and a quad spanning [-1, 1]² covers every pixel.
"""
import math

import numpy as np
import pytest

from gl_lighting.core import render, scene as sc

QUAD = {"inline": {"positions": [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]],
                   "normals": [[0, 0, 1]] * 4, "triangles": [[0, 1, 2], [0, 2, 3]]}}
CW_QUAD = {"inline": {**QUAD["inline"], "triangles": [[0, 2, 1], [0, 3, 2]]}}


def scene(**kw):
    base = {"format": "gl-lighting-scene", "version": 1, "viewport": [4, 4],
            "projection": {"ortho": [-1, 1, -1, 1, -1, 1]}, "objects": [{"name": "quad", "mesh": QUAD}]}
    base.update(kw)
    return sc.scene_from_dict(base)


def test_head_on_light_gives_a_uniform_quad():
    img = render.render(scene(lights=[{}]))
    assert img.coverage.all()
    assert np.allclose(img.rgba[..., :3], 0.84, atol=1e-6)  # 0.2*0.2 + 0.8*1 (float32 image)
    assert np.allclose(img.rgba[..., 3], 1.0)


def test_clear_colour_where_nothing_is_drawn():
    s = scene(clear_color=[0.1, 0.2, 0.3, 0.4], objects=[])
    img = render.render(s)
    assert not img.coverage.any() and np.allclose(img.rgba, [0.1, 0.2, 0.3, 0.4])


def test_smooth_interpolates_vertex_colours_and_flat_takes_the_last_vertex():
    colors = [[1, 0, 0, 1], [0, 1, 0, 1], [0, 0, 1, 1], [1, 1, 1, 1]]
    mesh = {"inline": {**QUAD["inline"], "colors": colors}}
    s = scene(lighting=False, objects=[{"name": "q", "mesh": mesh}])
    smooth = render.render(s, "smooth").rgba
    # pixel (row 3, col 0) is x = -0.75, y = -0.75, in triangle (0,1,2): barycentrics
    # (b0, b1, b2) = (0.875, 0.0, 0.125)... solve: p = v0 + b1(v1-v0) + b2(v2-v0)
    # with v0=(-1,-1), v1=(1,-1), v2=(1,1): x = -1 + 2b1 + 2b2, y = -1 + 2b2 -> b2 = 0.125, b1 = 0
    assert np.allclose(smooth[3, 0, :3], [0.875, 0, 0.125], atol=1e-6)
    flat = render.render(s, "flat").rgba
    assert np.allclose(flat[3, 0, :3], [0, 0, 1])  # triangle (0,1,2): vertex 2 is blue
    assert np.allclose(flat[0, 0, :3], [1, 1, 1])  # triangle (0,2,3): vertex 3 is white


def test_one_sided_back_faces_show_the_front_colour_two_sided_the_back_material():
    mats = {"m": {"front": {"diffuse": [0.8, 0, 0, 1]}, "back": {"diffuse": [0, 0.8, 0, 1]}}}
    lights = [{"position": [0, 0, 1, 0]}]
    one = render.render(scene(lights=lights, materials=mats, objects=[{"name": "q", "mesh": CW_QUAD, "material": "m"}]))
    # back face, one-sided: lit with n = +z and the front material -> 0.04 + 0.8 red
    assert np.allclose(one.rgba[1, 1, :3], [0.84, 0.04, 0.04], atol=1e-6)
    two = render.render(scene(lights=lights, materials=mats, light_model={"two_side": True},
                              objects=[{"name": "q", "mesh": CW_QUAD, "material": "m"}]))
    # two-sided: back material, n = -z faces away from the light -> ambient only
    assert np.allclose(two.rgba[1, 1, :3], [0.04, 0.04, 0.04], atol=1e-6)
    lit_back = render.render(scene(lights=[{"position": [0, 0, -1, 0]}], materials=mats, light_model={"two_side": True},
                                   objects=[{"name": "q", "mesh": CW_QUAD, "material": "m"}]))
    assert np.allclose(lit_back.rgba[1, 1, :3], [0.04, 0.84, 0.04], atol=1e-6)


def test_separate_specular_is_added_after_clamping_each_colour():
    mats = {"m": {"front": {"diffuse": [2, 0, 0, 1], "specular": [0.5, 0.5, 0.5, 1]}}}
    s = scene(lights=[{}], materials=mats, light_model={"color_control": "separate_specular"},
              objects=[{"name": "q", "mesh": QUAD, "material": "m"}])
    # primary red 0.04 + 2 -> clamps to 1; secondary 0.5 (n.h = 1); sum clamps to 1 again
    assert np.allclose(render.render(s).rgba[0, 0, :3], [1.0, 0.54, 0.54], atol=1e-6)


def test_per_pixel_lights_each_pixel_and_differs_from_gouraud():
    # a positional light just above the quad's centre: per vertex, all four corners see it at
    # the same grazing angle, so Gouraud is flat; per pixel, the centre pixels are brighter
    s = scene(lights=[{"position": [0, 0, 0.5, 1]}])
    smooth = render.render(s, "smooth").rgba
    corner = 0.04 + 0.8 * 0.5 / math.sqrt(2 + 0.25)  # n.VP at (±1, ±1, 0)
    assert np.allclose(smooth[..., 0], corner, atol=1e-6)
    pixel = render.render(s, "pixel").rgba
    inner = 0.04 + 0.8 * 0.5 / math.sqrt(0.125 + 0.25)  # pixel centre (±0.25, ±0.25)
    assert np.isclose(pixel[1, 1, 0], inner, atol=1e-6)
    assert pixel[1, 1, 0] - smooth[1, 1, 0] > 0.3


def test_perspective_correct_interpolation_of_lit_colours():
    # a quad receding in depth under a frustum: Gouraud colours interpolate in eye space
    colors = [[0, 0, 0, 1], [0, 0, 0, 1], [1, 1, 1, 1], [1, 1, 1, 1]]
    mesh = {"inline": {"positions": [[-1, -1, -1], [1, -1, -1], [1, 1, -3], [-1, 1, -3]],
                       "normals": [[0, 0, 1]] * 4, "triangles": [[0, 1, 2], [0, 2, 3]], "colors": colors}}
    s = sc.scene_from_dict({"format": "gl-lighting-scene", "version": 1, "viewport": [64, 64], "lighting": False,
                            "projection": {"frustum": [-1, 1, -1, 1, 1, 10]}, "objects": [{"name": "q", "mesh": mesh}]})
    img = render.render(s).rgba
    col = img[:, 32, 0]
    covered = render.render(s).coverage[:, 32]
    rows = np.flatnonzero(covered)
    # colour = t, the quad's own parameter (vertices 0,1 at t = 0 are black, 2,3 at t = 1 white):
    # y = -1 + 2t, z = -1 - 2t, and glFrustum with near 1 puts it at ndc y_s = y / -z
    # = (2t - 1) / (2t + 1), so t = (1 + y_s) / (2 (1 - y_s)); screen-linear would give (1 + y_s) / 2
    for r in rows[2:-2]:
        ys = 1 - (r + 0.5) / 32  # ndc y of the pixel centre of row r
        t = (1 + ys) / (2 * (1 - ys))
        assert np.isclose(col[r], t, atol=1e-5), (r, col[r], t)


def test_unknown_method_is_refused():
    with pytest.raises(ValueError, match="method = 'phong': must be one of smooth, flat, pixel"):
        render.render(scene(), "phong")


def test_singular_scale_and_zero_attenuation_render_finite():
    s = scene(lights=[{"position": [0, 0, 0, 1], "constant_attenuation": 0}],
              objects=[{"name": "q", "mesh": QUAD, "transform": [{"scale": [1, 1, 0]}]}], normal_mode="normalize")
    img = render.render(s)
    assert np.isfinite(img.rgba).all()
    assert np.allclose(img.rgba[..., :3], 0.04, atol=1e-6)  # zero normals, attenuation 0: scene ambient only
