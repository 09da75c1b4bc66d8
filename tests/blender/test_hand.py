"""Single pixels against values computed by hand (not by the reference): a unit quad facing the
eye under glOrtho(-1, 1, -1, 1, -1, 1) on an 8×8 viewport, pixel centres at ±1/8, ±3/8, ...
GL's defaults: material ambient 0.2, diffuse 0.8, specular 0; LIGHT0 white diffuse, black
ambient; scene ambient 0.2. So a directional light at angle θ from the normal gives
0.2·0.2 + 0.8·cos θ = 0.04 + 0.8·cos θ."""
import math

import numpy as np
import pytest

from blender_helpers import QUAD, require_bpy

bpy = require_bpy()

from gl_lighting.blender.scene_io import exact_render, importer  # noqa: E402
from gl_lighting.core import scene as sc  # noqa: E402

N = 8
CENTRES = (np.arange(N) + 0.5) / N * 2 - 1  # x of columns; rows run from y = +7/8 down to -7/8


def render(lights, material=None, **extra):
    d = {"format": "gl-lighting-scene", "version": 1, "viewport": [N, N],
         "projection": {"ortho": [-1, 1, -1, 1, -1, 1]}, "lights": lights,
         "objects": [{"name": "quad", "mesh": QUAD, "material": "q" if material else "default"}], **extra}
    if material:
        d["materials"] = {"q": {"front": material}}
    importer.build_scene(sc.scene_from_dict(d), method="pixel")
    rgba = exact_render.render(bpy.context.scene).rgba
    assert (rgba[..., 3] == 1).all()
    return rgba[..., :3].astype(np.float64)


@pytest.mark.parametrize("theta", [0.0, 30.0, 60.0, 89.0, 100.0])
def test_directional_diffuse(theta):
    t = math.radians(theta)
    rgb = render([{"index": 0, "position": [0.0, math.sin(t), math.cos(t), 0.0]}])
    expected = 0.04 + 0.8 * max(math.cos(t), 0.0)
    assert np.abs(rgb - expected).max() < 3e-7


def test_directional_specular_half_vector():
    """ĥ = normalize(VP̂ + (0,0,1)); n·ĥ = cos(θ/2): 0.04 + 0.4·cos θ + 0.3·cos(θ/2)^10."""
    t = math.radians(50.0)
    rgb = render([{"index": 0, "position": [math.sin(t), 0.0, math.cos(t), 0.0]}],
                 {"diffuse": [0.4, 0.4, 0.4, 1], "specular": [0.3, 0.3, 0.3, 1], "shininess": 10.0})
    expected = 0.04 + 0.4 * math.cos(t) + 0.3 * math.cos(t / 2) ** 10
    assert np.abs(rgb - expected).max() < 3e-7


def test_positional_attenuated_light():
    """At (x, y, 0) under a light at (0, 0, 2): d² = x² + y² + 4, n·VP̂ = 2/d, att = 1/(1 + d²/4)."""
    rgb = render([{"index": 0, "position": [0.0, 0.0, 2.0, 1.0], "quadratic_attenuation": 0.25}])
    x, y = np.meshgrid(CENTRES, CENTRES[::-1])
    d = np.sqrt(x * x + y * y + 4)
    expected = 0.04 + 0.8 * (2 / d) / (1 + 0.25 * d * d)
    assert np.abs(rgb - expected[..., None]).max() < 3e-7


def test_spot_cone_and_exponent():
    """A spot at (0, 0, 2) looking down, cutoff 20°, exponent 2: inside the cone (2/d ≥ cos 20°)
    0.04 + 0.8·(2/d)·(2/d)², outside 0.04."""
    rgb = render([{"index": 0, "position": [0.0, 0.0, 2.0, 1.0], "spot_direction": [0.0, 0.0, -1.0],
                   "spot_cutoff": 20.0, "spot_exponent": 2.0}])
    x, y = np.meshgrid(CENTRES, CENTRES[::-1])
    c = 2 / np.sqrt(x * x + y * y + 4)
    expected = np.where(c >= math.cos(math.radians(20.0)), 0.04 + 0.8 * c * c ** 2, 0.04)
    assert (c < math.cos(math.radians(20.0))).any() and (c >= math.cos(math.radians(20.0))).any()
    assert np.abs(rgb - expected[..., None]).max() < 3e-7


def test_back_face_two_sided_uses_back_material_and_minus_n():
    """Wound clockwise, the quad is a back face; its normals (0, 0, −1) point away from the eye.
    Two-sided, it is lit with the back material and −n = (0, 0, 1), which faces a light at +z:
    0.2·0.2 + (0, 0.5, 0)·1."""
    cw = {"inline": dict(QUAD["inline"], triangles=[[0, 2, 1], [0, 3, 2]], normals=[[0, 0, -1]] * 4)}
    d_lights = [{"index": 0, "position": [0.0, 0.0, 1.0, 0.0]}]
    importer.build_scene(sc.scene_from_dict({
        "format": "gl-lighting-scene", "version": 1, "viewport": [N, N],
        "projection": {"ortho": [-1, 1, -1, 1, -1, 1]}, "lights": d_lights, "light_model": {"two_side": True},
        "materials": {"q": {"front": {"diffuse": [1, 0, 0, 1]}, "back": {"diffuse": [0, 0.5, 0, 1]}}},
        "objects": [{"name": "quad", "mesh": cw, "material": "q"}]}), method="pixel")
    rgb = exact_render.render(bpy.context.scene).rgba[..., :3]
    assert np.abs(rgb - np.array([0.04, 0.04 + 0.5, 0.04])).max() < 3e-7
