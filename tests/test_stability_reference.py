"""The stability suite (presets/stability/*.json) through the reference, without bpy.

For every scene file:
- every vertex is lit (render.light_object, and evaluate.light_vertices for the raw sums) and
  the scene is rendered smooth, flat and per pixel (render.render): nothing may be NaN or Inf;
- the spec's answer is asserted at probe vertices, with every expected value worked out by
  hand below from GL 2.1 §2.14.1 / §2.11.3 (or, where GL leaves the result undefined, from
  docs/reference-policies.md), never taken from the code;
- the reference's clamped per-vertex colours are compared with Mesa's real fixed-function
  pipeline (OSMesa), within 1/255, leaving out the vertices that mesa_gl.DEPARTURES names (as
  test_mesa_conformance.py does). Scenes beyond GL_MAX_LIGHTS are not sent to Mesa.

Notation in the probes: unless a probe says otherwise, scene ambient 0.2, material ambient 0.2,
lights' ambient 0, so emission + scene ambient is 0.2 * 0.2 = 0.04 in every channel; the viewer
is at infinity, so e = (0, 0, 1) and h = VP + e normalised.
"""
from __future__ import annotations

import math
import pathlib
import re

import numpy as np
import pytest

import mesa_gl
from gl_lighting.core import evaluate as ev
from gl_lighting.core import render
from gl_lighting.core import scene as sc

ROOT = pathlib.Path(__file__).resolve().parents[1]
FILES = sorted((ROOT / "presets" / "stability").glob("*.json"))
CASES = [p.stem for p in FILES]
MESA_TOL = 1 / 255
BASE = 0.2 * 0.2  # material ambient * scene ambient
ATOL = 1e-9

_SCENES: dict[str, sc.Scene] = {}


def load(case: str) -> sc.Scene:
    if case not in _SCENES:
        _SCENES[case] = sc.load(ROOT / "presets" / "stability" / f"{case}.json")
    return _SCENES[case]


def obj_named(scene: sc.Scene, name: str | None) -> sc.SceneObject:
    return scene.objects[0] if name is None else next(o for o in scene.objects if o.name == name)


def raw(scene: sc.Scene, obj: sc.SceneObject, face: str = "front") -> tuple[np.ndarray, np.ndarray]:
    """Unclamped (primary, secondary) of one face, as render.light_object computes them before clamping."""
    mesh = obj.mesh()
    mv = scene.object_modelview(obj)
    normal = ev.eye_normals(mesh.normals, mv, scene.normal_mode)
    front_mat, back_mat = render.materials(scene, obj, render.object_colors(obj, mesh))
    mat, n = (front_mat, normal) if face == "front" else (back_mat, -normal)
    return ev.light_vertices(ev.eye_positions(mesh.positions, mv), n, render.eye_lights(scene), scene.light_model, mat)


def rgb(scene: sc.Scene, name: str | None = None, face: str = "front") -> np.ndarray:
    """Unclamped primary RGB per vertex."""
    return raw(scene, obj_named(scene, name), face)[0][:, :3]


def clamped(scene: sc.Scene, name: str | None = None, face: str = "front") -> np.ndarray:
    lit = render.light_object(scene, obj_named(scene, name), render.eye_lights(scene))
    return (lit.front if face == "front" else lit.back)[0][:, :3]


def close(actual, expected, atol=ATOL, rtol=0.0):
    np.testing.assert_allclose(np.asarray(actual, float), np.broadcast_to(np.asarray(expected, float), np.shape(actual)),
                               atol=atol, rtol=rtol)


def pixel(scene: sc.Scene, x: float, y: float) -> tuple[int, int]:
    """(row, col) of the pixel whose centre is nearest to eye-space (x, y), for the default ortho projection."""
    l, r, b, t = scene.projection["ortho"][:4]
    w, h = scene.viewport
    return int(round((t - y) / (t - b) * h - 0.5)), int(round((x - l) / (r - l) * w - 0.5))


# --- 1. every file is a small, valid scene -----------------------------------------------------

def test_the_suite_is_complete():
    assert len(CASES) >= 22
    assert set(CASES) == set(PROBES), "every scene file needs a probe below, and every probe a file"


@pytest.mark.parametrize("case", CASES)
def test_scene_file(case):
    scene = load(case)
    assert re.fullmatch(r"\d\d-[a-z0-9]+(-[a-z0-9]+)*", case)
    assert scene.description.strip()
    assert max(scene.viewport) <= 96
    assert sum(len(o.mesh().positions) for o in scene.objects) <= 100
    assert scene.beyond_gl == (max(sl.light.index for sl in scene.lights) >= 8)


# --- 2. finite everywhere --------------------------------------------------------------------------

@pytest.mark.parametrize("case", CASES)
def test_everything_is_finite(case):
    scene = load(case)
    lights = render.eye_lights(scene)
    for obj in scene.objects:
        lit = render.light_object(scene, obj, lights)
        for name, a in [("eye positions", lit.eye_pos), ("eye normals", lit.eye_normal), ("clip", lit.clip),
                        ("front primary", lit.front[0]), ("front secondary", lit.front[1]),
                        ("back primary", lit.back[0]), ("back secondary", lit.back[1])]:
            assert np.isfinite(a).all(), f"{obj.name}: {name} not finite"
        for face in ("front", "back"):
            prim, sec = raw(scene, obj, face)
            assert np.isfinite(prim).all() and np.isfinite(sec).all(), f"{obj.name}: unclamped {face} colours not finite"
    for method in render.METHODS:
        image = render.render(scene, method)
        assert np.isfinite(image.rgba).all(), f"{method} image not finite"
        assert image.coverage.any(), f"{method}: nothing drawn"


# --- 3. the spec's answers, by hand ------------------------------------------------------------------

PROBES = {}


def probe(case):
    def register(fn):
        PROBES[case] = fn
        return fn
    return register


@probe("01-shininess0-terminator")
def _(s):
    # LIGHT0 directional +x: VP = (1,0,0); column k's normal (c, 0, sqrt(1-c^2)), so n.VP = c.
    # Material d = 0.5, s = 0.5, shininess 0; light d = s = 1. f = 1 iff n.VP > 0 (eq. 2.2), (n.h)^0 = 1.
    col = rgb(s)
    for k, c in enumerate([0.5, 1e-3, 1e-4, 0.0, -1e-4, -1e-3, -0.5]):
        expected = BASE + 0.5 * c + 0.5 * 1.0 if c > 0 else BASE
        close(col[[2 * k, 2 * k + 1]], expected)
    close(col[4], 0.04 + 0.5e-4 + 0.5)  # n.VP = +1e-4: the full specular
    close(col[8], 0.04)  # n.VP = -1e-4: none


@probe("02-shininess0-n-dot-h-zero")
def _(s):
    # VP = (1,0,0), h = (1,0,1)/sqrt2; d = 0.25, s = 0.5, shininess 0: specular = 0.5 wherever n.VP > 0 (0^0 = 1)
    col = rgb(s)
    r2 = math.sqrt(2.0)
    expected = [BASE + 0.25 / r2 + 0.5,   # n = (1,0,1)/sqrt2: n.VP = 1/sqrt2, n.h = 1
                BASE + 0.25 * 1.0 + 0.5,  # n = (1,0,0): n.h = 1/sqrt2, ^0 = 1
                BASE + 0.25 * 1.0 + 0.5,  # n = (1,0,-1) (length sqrt2, used as is): n.VP = 1, n.h = (1-1)/sqrt2 = 0, 0^0 = 1
                BASE + 0.25 * 0.6 + 0.5,  # n = (0.6,0,-0.8): n.h = -0.2/sqrt2 -> clamped 0, 0^0 = 1
                BASE]                     # n = (-1,0,1): n.VP = -1, f = 0
    for k, e in enumerate(expected):
        close(col[[2 * k, 2 * k + 1]], e)
    assert col[4, 0] == pytest.approx(0.79, abs=1e-12)


@probe("03-spot-exponent0-axis")
def _(s):
    # plane 2.4 x 1.0, 4 x 2 cells: vertex i*5 + j at (-1.2 + 0.6j, -0.5 + 0.5i, 0), n = +z, d_m = 0.5.
    # LIGHT0 red at (0,0,1), s = -z, cutoff 45, exp 0: VP = (-x,-y,1), cos = n.VP = 1/dist, inside iff x^2+y^2 <= 1.
    # LIGHT1 green at (-1.2,0,1), s = +x, cutoff 90, exp 0: cos = (x+1.2)/dist >= 0, always inside, spot 1.
    col = rgb(s)
    close(col[7], [BASE + 0.5 * 1.0 * 1.0 ** 0, BASE + 0.5 / math.sqrt(1.2 ** 2 + 1), BASE])  # on LIGHT0's axis
    close(col[8], [BASE + 0.5 / math.sqrt(0.36 + 1), BASE + 0.5 / math.sqrt(1.8 ** 2 + 1), BASE])  # inside: cos^0 = 1
    close(col[12], [BASE + 0.5 / math.sqrt(0.25 + 1), BASE + 0.5 / math.sqrt(1.44 + 0.25 + 1), BASE])
    close(col[9, 0], BASE)  # (1.2, 0): outside LIGHT0's cone
    # (-1.2, 0) and (-1.2, +-0.5) lie in LIGHT1's plane: clamped cosine 0 >= cos 90, spot = 0^0 = 1
    close(col[5], [BASE, BASE + 0.5 * 1.0, BASE])
    close(col[[0, 10], 1], BASE + 0.5 / math.sqrt(0.25 + 1))


@probe("04-spot-cutoff-edge")
def _(s):
    # ring i has spot cosine c_i (= n.VP, light at height 0.5 over n = +z); cutoff 60 (cos 0.5), exponent 1:
    # inside: 0.04 + d_m * (n.VP) * spot = 0.04 + 0.5 * c * c; outside: 0.04. The boundary is inside (>=).
    col = rgb(s)
    for i, c in enumerate([0.6, 0.51, 0.501, 0.5, 0.499, 0.49, 0.4]):
        expected = BASE + 0.5 * c * c if c >= 0.5 else BASE
        close(col[3 * i:3 * i + 3], expected)
    close(col[3 * 2], 0.04 + 0.5 * 0.501 ** 2)
    close(col[3 * 3], 0.04 + 0.125)  # exactly on the cone
    close(col[3 * 4], 0.04)          # 0.001 outside


@probe("05-spot-cutoff90-exponent0")
def _(s):
    # both lights at (0,0,0.5), s = +x, cutoff 90; vertex (x,y): dist = sqrt(x^2+y^2+0.25), n.VP = 0.5/dist,
    # spot cosine x/dist. Red (exp 0): spot 1 everywhere. Green (exp 1): x/dist for x > 0, 0^1 = 0 for x <= 0.
    col = rgb(s)
    close(col[9], [BASE + 0.5 * (0.5 / 1.3), BASE + 0.5 * (0.5 / 1.3) * (1.2 / 1.3), BASE])  # (1.2, 0), dist 1.3
    close(col[7], [BASE + 0.5 * 1.0, BASE, BASE])  # (0, 0), dist 0.5: in the spot's plane
    close(col[5], [BASE + 0.5 * (0.5 / 1.3), BASE, BASE])  # (-1.2, 0): behind the light, still lit by red
    close(col[6], [BASE + 0.5 * 0.5 / math.sqrt(0.61), BASE, BASE])  # (-0.6, 0)
    close(col[8], [BASE + 0.5 * 0.5 / math.sqrt(0.61), BASE + 0.5 * 0.5 * 0.6 / 0.61, BASE])  # (0.6, 0)


@probe("06-directional-spot")
def _(s):
    # VP = (0,0,1), P_pli V = (0,0,-1). LIGHT0: -VP.s = 0.8 >= cos 45, spot = 0.8^2; LIGHT1: 0.6 < cos 45, spot 0.
    # n = +z: n.VP = 1, h = (0,0,1), n.h = 1; d_m = s_m = 0.5, shininess 1.
    close(rgb(s), [BASE + 0.8 ** 2 * 0.5 * 1.0, BASE, BASE + 0.8 ** 2 * 0.5 * 1.0 ** 1])


@probe("07-spot-direction-non-unit")
def _(s):
    # LIGHT0 red at (0,0,1), s = (0,0,-5) -> (0,0,-1), cutoff 45, exp 4: cos = 1/dist, spot = cos^4, n.VP = 1/dist.
    # LIGHT1 green directional, s = (0.3,0,-0.4) -> (0.6,0,-0.8): -VP.s = 0.8, spot = 0.8^2.
    col = rgb(s)
    green = BASE + 0.5 * 0.8 ** 2
    close(col[7], [BASE + 0.5 * 1.0 * 1.0, green, BASE])  # on the axis, not 5^4
    close(col[8], [BASE + 0.5 / math.sqrt(1.36) * (1 / math.sqrt(1.36)) ** 4, green, BASE])  # (0.6, 0)
    close(col[12], [BASE + 0.5 / math.sqrt(1.25) * (1 / math.sqrt(1.25)) ** 4, green, BASE])  # (0, 0.5)
    close(col[9], [BASE, green, BASE])  # (1.2, 0): cos 1/sqrt(2.44) < cos 45


def zero_normal_probe(s, unit: bool):
    # scale 2: M^-1 = I/2, n' = n/2 (none); rescale multiplies by 1/|row 3 of M^-1| = 2; normalize: n/|n|.
    # emission 0.05, a_m 0.2, LIGHT0 ambient 0.3: 0.05 + 0.2*0.2 + 0.2*0.3 = 0.15 in every channel.
    # LIGHT0 +z: red diffuse, blue specular (s_m 0.25, shininess 2, h = (0,0,1)); LIGHT1 +x green diffuse; d_m = 0.4.
    base = 0.05 + 0.2 * 0.2 + 0.2 * 0.3
    col = rgb(s)
    close(col[2:6], base)  # the zero normals: only emission and ambient
    lit = render.light_object(s, s.objects[0], render.eye_lights(s))
    close(lit.eye_normal[2:6], 0.0)
    k = 1.0 if unit else 0.5
    nz, nx = 1.0 * k, 0.0  # column 0: (0,0,1)
    close(col[0:2], [base + 0.4 * nz, base + 0.4 * nx, base + 0.25 * nz ** 2])
    nz, nx = 0.6 * k, 0.8 * k  # column 3: (0.8,0,0.6)
    close(col[6:8], [base + 0.4 * nz, base + 0.4 * nx, base + 0.25 * nz ** 2])
    return col


@probe("08-zero-normal-none")
def _(s):
    col = zero_normal_probe(s, unit=False)
    close(col[0], [0.35, 0.15, 0.2125])


@probe("09-zero-normal-rescale")
def _(s):
    col = zero_normal_probe(s, unit=True)
    close(col[0], [0.55, 0.15, 0.4])


@probe("10-zero-normal-normalize")
def _(s):
    col = zero_normal_probe(s, unit=True)
    close(col[6], [0.39, 0.47, 0.24])


@probe("11-attenuation-all-zero")
def _(s):
    # LIGHT0 (k = 0,0,0): attenuation 0 by the reference's policy, even its ambient 0.5 is gone;
    # LIGHT1 green directional +z onto n = +z: 0.5 * 1.
    close(rgb(s), [BASE, BASE + 0.5 * 1.0, BASE])


@probe("12-vertex-at-light")
def _(s):
    # apex 0 at (0,0,0) = both lights; base vertices (1,0,-1), ... : VP = (-1,0,1), dist sqrt2, n.VP = 1/sqrt2,
    # h = (VP/sqrt2 + e)/|.|: n.h = (1/sqrt2 + 1)/sqrt(2 + sqrt2) = cos 22.5; LIGHT1's spot cosine there 1/sqrt2 >= cos 60.
    col = rgb(s)
    close(col[0], [BASE + 0.2 * 0.25 * 1.0, BASE, BASE])  # VP = 0: ambient only; LIGHT1: cosine 0 < 0.5, spot 0
    r2 = math.sqrt(2.0)
    n_h = (1 / r2 + 1) / math.sqrt(2 + r2)
    assert n_h == pytest.approx(math.cos(math.radians(22.5)))
    close(col[1:5], [BASE + 0.2 * 0.25, BASE + 0.5 * (1 / r2), BASE + 0.5 * n_h ** 4 + 0.2 * 0.25 * 1.0])


@probe("13-attenuation-at-light")
def _(s):
    # apex: LIGHT0 att = 1/(0.5 + 0.5*0) = 2 on its ambient 0.25 (red); LIGHT1 1/(0 + 1*0): 0 by policy.
    # base (dist sqrt2, n.VP = 1/sqrt2): att0 = 1/(0.5 + 0.5 sqrt2), att1 = 1/sqrt2; d_m = 0.5.
    col = rgb(s)
    close(col[0], [BASE + 0.2 * 0.25 * 2.0, BASE, BASE])
    r2 = math.sqrt(2.0)
    att0, att1 = 1 / (0.5 + 0.5 * r2), 1 / r2
    close(col[1:5], [BASE + att0 * (0.2 * 0.25 + 0.5 / r2), BASE + att1 * (0.2 * 0.25 + 0.5 / r2), BASE])


@probe("14-attenuation-huge")
def _(s):
    # all at (0,0,1); centre vertex 4: dist 1, n.VP = 1; corner 0 (-1,-1,0): dist sqrt3, n.VP = 1/sqrt3.
    col = rgb(s)
    close(col[4, 0], BASE + (0.2 * 0.5 + 0.5 * 1.0) / (1 + 1e6 * 1.0), atol=1e-15)
    close(col[4, 1], BASE + 0.5 / (1e30 * 1.0), atol=1e-15)
    close(col[4, 2], BASE + 0.5 * 1.0 / 1e-30, rtol=1e-12)
    r3 = math.sqrt(3.0)
    close(col[0], [BASE + (0.1 + 0.5 / r3) / (1 + 1e6 * 3.0), BASE + 0.5 / r3 / (1e30 * r3), BASE + 0.5 / r3 / 1e-30],
          atol=1e-15, rtol=1e-12)
    assert col[4, 0] - BASE < 1e-6 and col[4, 1] - BASE < 1e-29  # vanishing, but there
    close(clamped(s)[:, 2], 1.0)


@probe("15-negative-colours")
def _(s):
    # a_m (0.5,-0.5,0.5), d_m (0.5,0.5,-0.5), s_m (-0.5,0.5,0.5), e (-1.5,0.5,0.6), shininess 1; scene ambient
    # (0.2,0.2,-0.2); light a (-0.2,0.4,0.2), d (1,-0.5,0.5), s (-1,0.5,-0.4), directional +z, h = (0,0,1).
    col = rgb(s)
    for idx, c in ((slice(0, 4), 1.0), (slice(4, 6), 0.8)):  # n = +z: n.VP = n.h = 1; n = (0.6,0,0.8): 0.8
        red = -1.5 + 0.5 * 0.2 + 0.5 * -0.2 + 0.5 * 1.0 * c + -0.5 * -1.0 * c
        green = 0.5 + -0.5 * 0.2 + -0.5 * 0.4 + 0.5 * -0.5 * c + 0.5 * 0.5 * c
        blue = 0.6 + 0.5 * -0.2 + 0.5 * 0.2 + -0.5 * 0.5 * c + 0.5 * -0.4 * c
        close(col[idx], [red, green, blue])
        close(clamped(s)[idx], [max(red, 0.0), green, blue])
    close(col[0], [-0.5, 0.2, 0.15])
    close(col[4], [-0.7, 0.2, 0.24])
    close(clamped(s)[0], [0.0, 0.2, 0.15])  # clamping each term first would give green 0.5 + 0.25 = 0.75


@probe("16-colours-above-one")
def _(s):
    # centre vertex 4, n = +z; LIGHT0 +z (a 1, d 3, s 2), LIGHT1 at (0,0,2) (d 2): n.VP = 1 for both, n.h = 1.
    # material e (2,0,0), a 1, d (1,0.5,0.25), s (1,1,0), shininess 16; separate specular.
    prim, sec = raw(s, s.objects[0])
    close(prim[4, :3], [2 + 1 * 0.2 + 1 * 1 + 1.0 * 3 + 1.0 * 2, 0 + 0.2 + 1 + 0.5 * 3 + 0.5 * 2, 0.2 + 1 + 0.25 * 3 + 0.25 * 2])
    close(prim[4, :3], [8.2, 3.7, 2.45])
    close(sec[4, :3], [1 * 2 * 1.0 ** 16, 1 * 2, 0 * 2])
    lit = render.light_object(s, s.objects[0], render.eye_lights(s))
    close(lit.front[0][:, :3], 1.0)
    close(lit.front[1][4, :3], [1.0, 1.0, 0.0])
    for method in render.METHODS:
        image = render.render(s, method)
        close(image.rgba[image.coverage], 1.0, atol=1e-6)


def sphere_probe(s, expected):
    # 8x6 sphere: vertex 0 the pole (0,0,1); 9 = ring 60 deg, azimuth 0: (sin 60, 0, cos 60); 17 = equator (1,0,0).
    mesh = s.objects[0].mesh()
    close(mesh.normals[[0, 9, 17]], [[0, 0, 1], [math.sqrt(3) / 2, 0, 0.5], [1, 0, 0]], atol=1e-15)
    # scale (1.25, 1, 0.5): n M^-1 = (0.8 nx, ny, 2 nz). Red = 0.04 + 0.4 max(n'z, 0) (LIGHT0 +z), green =
    # 0.04 + 0.4 max(n'x, 0) (LIGHT1 +x), blue = 0.04 + 0.25 n'z^2 where n'z > 0 (h = (0,0,1), shininess 2).
    col = rgb(s)
    for v, n in expected.items():
        nx, nz = n
        close(col[v], [BASE + 0.4 * max(nz, 0), BASE + 0.4 * max(nx, 0), BASE + (0.25 * nz ** 2 if nz > 0 else 0)])
    return col


@probe("17-nonuniform-scale-none")
def _(s):
    h = math.sqrt(3) / 2
    col = sphere_probe(s, {0: (0.0, 2.0), 9: (0.8 * h, 2 * 0.5), 17: (0.8, 0.0)})
    close(col[0], [0.84, 0.04, 1.04])  # the pole's n' = (0,0,2): specular 0.25 * 2^2


@probe("18-nonuniform-scale-rescale")
def _(s):
    h = math.sqrt(3) / 2
    f = 1 / 2.0  # 1 / |row 3 of M^-1| = 1 / |(0,0,2)|
    col = sphere_probe(s, {0: (0.0, 2.0 * f), 9: (0.8 * h * f, 1.0 * f), 17: (0.8 * f, 0.0)})
    close(col[17, 1], 0.04 + 0.4 * 0.4)  # the equator's normal has length 0.4: rescale is exact only for uniform scale


@probe("19-nonuniform-scale-normalize")
def _(s):
    h = math.sqrt(3) / 2
    length9 = math.sqrt((0.8 * h) ** 2 + 1.0 ** 2)  # sqrt(1.48)
    sphere_probe(s, {0: (0.0, 1.0), 9: (0.8 * h / length9, 1.0 / length9), 17: (1.0, 0.0)})


LEFT, RIGHT = (-0.7, 0.0), (0.7, 0.0)  # quad centres of 20 and 21


def back_face_probe(s, shown_right):
    # front material a 0.2, d (0.8,0.2,0.2); LIGHT0 +z white diffuse. Left quad (vertices 0-3, front-facing, n = +z):
    # n.VP = 1 -> (0.84, 0.24, 0.24). Right quad (4-7, clockwise = back-facing, n = -z): front colour n.VP = -1 -> 0.04.
    front = rgb(s)
    close(front[0:4], [BASE + 0.8, BASE + 0.2, BASE + 0.2])
    close(front[4:8], BASE)
    for method in render.METHODS:
        image = render.render(s, method)
        for (x, y), expected in ((LEFT, [0.84, 0.24, 0.24]), (RIGHT, shown_right)):
            row, col = pixel(s, x, y)
            assert image.object_id[row, col] == 0
            close(image.rgba[row, col, :3], expected, atol=1e-6)


@probe("20-back-faces-one-sided")
def _(s):
    back_face_probe(s, shown_right=[BASE, BASE, BASE])  # one-sided: back faces show the front colour


@probe("21-back-faces-two-sided")
def _(s):
    # back material: e (0,0.25,0), a 0.1, d (0.2,0.2,0.8), lit with -n. Right quad: -n = +z, n.VP = 1;
    # left quad: -n = -z, n.VP = -1 (its back colour is never shown).
    back_right = [0.0 + 0.1 * 0.2 + 0.2, 0.25 + 0.1 * 0.2 + 0.2, 0.0 + 0.1 * 0.2 + 0.8]
    close(rgb(s, face="back")[4:8], back_right)
    close(rgb(s, face="back")[0:4], [0.1 * 0.2, 0.25 + 0.1 * 0.2, 0.1 * 0.2])
    close(back_right, [0.22, 0.47, 0.82])
    back_face_probe(s, shown_right=back_right)


@probe("22-eight-lights")
def _(s):
    # centre vertex 12: eye position (0,0,-3), n = +z; d_m = s_m = 0.5, shininess 8. Per light: att * spot * (n.VP) * d_l:
    terms = [
        (1.0, (0.2, 0.0, 0.0)),          # 0 directional +z
        (0.8, (0.0, 0.2, 0.0)),          # 1 (0,0.8,0.6) rotated 90 about x -> (0,-0.6,0.8): n.VP = 0.8
        (1.0, (0.0, 0.0, 0.2)),          # 2 at eye (0,0,-1): VP = (0,0,2)
        (1 / (1 + 0.5 * 2 + 0.25 * 4), (0.3, 0.3, 0.0)),  # 3 the same place, k = (1, 0.5, 0.25), dist 2
        (1.0 * 1.0 ** 2, (0.0, 0.2, 0.2)),  # 4 spot on its axis, dist 1
        (0.8 ** 1, (0.25, 0.0, 0.25)),   # 5 directional spot, -VP.s = 0.8, exp 1
        (1 / (0.04 * 25) * 0.8, (0.1, 0.1, 0.1)),  # 6 at eye (3,0,1): VP = (3,0,4), dist 5, n.VP = 0.8
    ]
    expected = np.full(3, BASE)
    for factor, d_l in terms:
        expected += factor * 0.5 * np.array(d_l)
    expected += 0.5 * 0.2 * 1.0 ** 8  # LIGHT2's specular 0.2: h = (0,0,1)
    expected += 0.2 * 0.4  # LIGHT7 (eye coordinates (0,0,-1), att 1): ambient 0.4
    close(expected, [0.51, 0.49, 0.56], atol=1e-12)
    close(rgb(s)[12], expected)


@probe("23-twelve-lights-beyond-gl")
def _(s):
    # d_m = 1. Centre vertex 4: lights 0-7 directional red 0.05 each; 8, 9 at (0,0,1) green 0.1 (10 is disabled);
    # 11 a cutoff-50 spot at (0,0,1), blue 0.4, on its axis. Corner 0 (-1,-1,0): dist sqrt3, n.VP = 1/sqrt3,
    # and 1/sqrt3 < cos 50 so light 11 misses it.
    col = rgb(s)
    close(col[4], [BASE + 8 * 0.05, BASE + 2 * 0.1, BASE + 0.4])
    close(col[0], [BASE + 8 * 0.05, BASE + 2 * 0.1 / math.sqrt(3), BASE])


@probe("24-degenerate-triangles")
def _(s):
    close(rgb(s, "quad"), BASE + 0.5)
    close(rgb(s, "collinear"), BASE + 0.5)
    close(rgb(s, "edge_on"), BASE + 0.5 * 0.8)  # n = (0,-0.6,0.8)
    for method in render.METHODS:
        ids = render.render(s, method).object_id
        assert (ids == 0).sum() > 0
        assert not np.isin(ids, [1, 2]).any(), f"{method}: a zero-area triangle produced fragments"


@probe("25-grazing-angles")
def _(s):
    # n = R_x(85) (0,0,1) = (0, -sin 85, cos 85); d_m = s_m = 0.5, shininess 1; all lights directional, so every
    # vertex alike. LIGHT0: n.VP = cos 89.9, VP_z = cos 89.9 cos 85, n.h = (n.VP + n.e) / |VP + e|;
    # LIGHT1: n.VP = cos 90.1 < 0; LIGHT2: VP = e, n.VP = n.h = cos 85.
    c899, c85 = math.cos(math.radians(89.9)), math.cos(math.radians(85.0))
    n_h0 = (c899 + c85) / math.sqrt(2 + 2 * c899 * c85)
    close(rgb(s), [BASE + 0.5 * c899 + 0.5 * n_h0, BASE, BASE + 0.5 * c85 + 0.5 * c85])


@probe("26-shininess128-coarse-sphere")
def _(s):
    # VP at 30 deg from +z, azimuth -22.5; h at 15 deg, same azimuth. d_m 0.3, s_m 1, shininess 128.
    # Pole (vertex 0): n.VP = cos 30, n.h = cos 15. Vertex 1 (30 deg, azimuth 0) and 2 (30 deg, azimuth -45):
    # n.VP = sin30 sin30 cos22.5 + cos30 cos30, n.h = sin30 sin15 cos22.5 + cos30 cos15.
    col = rgb(s)
    c, sn = math.cos, math.sin
    rad = math.radians
    close(col[0], BASE + 0.3 * c(rad(30)) + c(rad(15)) ** 128)
    n_vp = sn(rad(30)) ** 2 * c(rad(22.5)) + c(rad(30)) ** 2
    n_h = sn(rad(30)) * sn(rad(15)) * c(rad(22.5)) + c(rad(30)) * c(rad(15))
    close(col[[1, 2]], BASE + 0.3 * n_vp + n_h ** 128)
    assert c(rad(15)) ** 128 < 0.012
    # the pole is the vertex nearest h, so no vertex gets more than cos^128 15 of specular, and smooth shading
    # (convex combinations of vertex colours) cannot show the highlight; per pixel (a labelled deviation) n.h
    # reaches 1 inside the triangle (pole, 1, 2) and the colour saturates
    smooth = render.render(s, "smooth").rgba[..., :3]
    assert smooth.max() <= clamped(s).max() + 1e-6
    assert smooth.max() <= BASE + 0.3 * 1.0 + c(rad(15)) ** 128
    assert render.render(s, "pixel").rgba[..., :3].max() >= 0.999


@probe("27-zero-half-vector")
def _(s):
    # VP = (0,0,-1), VP + e = 0: h = 0 by policy, n.h = 0. n = (0,0.6,-0.8): n.VP = 0.8; d_m = s_m = 0.5.
    close(rgb(s, "shiny")[0:6], BASE + 0.5 * 0.8 + 0.0)        # shininess 10: 0^10 = 0
    close(rgb(s, "matte")[0:6], BASE + 0.5 * 0.8 + 0.5 * 1.0)  # shininess 0: 0^0 = 1
    close(rgb(s, "shiny")[6:8], BASE)  # n = (0,0,1): n.VP = -1
    close(rgb(s, "matte")[6:8], BASE)


@probe("28-zero-spot-direction")
def _(s):
    # both lights at (0,0,1); s = 0: LIGHT0's spot cosine is 0 < cos 45: nothing; LIGHT1 (cutoff 180) no spot.
    col = rgb(s)
    close(col[4], [BASE, BASE + 0.5 * 1.0, BASE])  # centre, dist 1
    close(col[0], [BASE, BASE + 0.5 / math.sqrt(3), BASE])  # corner, dist sqrt3
    close(col[:, 0], BASE)


@pytest.mark.parametrize("case", CASES)
def test_spec_answer(case):
    PROBES[case](load(case))


# --- 4. against Mesa -----------------------------------------------------------------------------

# Vertices where this Mesa differs from the reference in a way docs/mesa-conformance.md does not
# (yet) describe: GL leaves the result undefined and the reference applies a policy
# (docs/reference-policies.md), while Mesa's generated program produces Inf/NaN. Not hidden: the
# strict xfail test below asserts that Mesa really differs there.
NEW_DIFFERENCE = ("attenuated positional light at distance 0, or with k0 + k1 d + k2 d^2 = 0: Mesa's colour is "
                  "Inf/NaN (0 or 1 after clamping), the reference takes att = 1/k0 at d = 0 and att = 0 for a zero "
                  "denominator")


def new_difference_vertices(scene: sc.Scene, obj: sc.SceneObject) -> np.ndarray:
    """Per vertex: some enabled positional light with attenuation other than (1, 0, 0) (Mesa's 'attenuated'
    key) is at distance 0 from it, or its attenuation denominator is 0 there. Plain float64 geometry."""
    mesh = obj.mesh()
    m = scene.object_modelview(obj)
    homo = np.hstack([mesh.positions, np.ones((len(mesh.positions), 1))]) @ m.T
    pos = homo[:, :3] / homo[:, 3:]
    out = np.zeros(len(pos), dtype=bool)
    for sl in scene.lights:
        li = sl.light
        if not li.enabled or li.position[3] == 0.0 or not li.attenuated:
            continue
        p = scene.light_modelview(sl) @ np.array(li.position)
        d = np.linalg.norm(p[:3] / p[3] - pos, axis=1)
        out |= (d == 0.0) | (li.constant_attenuation + li.linear_attenuation * d + li.quadratic_attenuation * d * d == 0.0)
    return out


def mesa_errors(gl, scene, obj):
    """Per vertex, max |Mesa - reference| over primary RGBA and secondary RGB, clamped colours; NaN -> inf."""
    mp, ms = gl.vertex_colors(scene, obj, clamp=True)
    ep, es = render.light_object(scene, obj, render.eye_lights(scene)).front
    err = np.maximum(np.abs(mp - ep).max(axis=1), np.abs(ms[:, :3] - es[:, :3]).max(axis=1))
    return np.where(np.isnan(err), np.inf, err)


def documented_departures(scene, obj):
    with np.errstate(all="ignore"):  # the rules' own spec arithmetic meets 1/0 in the scenes above
        rules = mesa_gl.departures(scene, obj, "front")
    out = np.zeros(len(obj.mesh().positions), dtype=bool)
    for flagged in rules.values():
        out |= flagged
    return out


MESA_CASES = [c for c in CASES if not load(c).beyond_gl]
NEW_DIFFERENCE_CASES = [c for c in MESA_CASES if any(new_difference_vertices(load(c), o).any() for o in load(c).objects)]


@pytest.mark.parametrize("case", CASES)
def test_vertex_colors_match_mesa(gl, case):
    scene = load(case)
    if scene.beyond_gl:
        pytest.skip("more than GL_MAX_LIGHTS lights: real GL cannot render this scene")
    failures, compared = [], 0
    for obj in scene.objects:
        err = mesa_errors(gl, scene, obj)
        kept = ~documented_departures(scene, obj) & ~new_difference_vertices(scene, obj)
        compared += int(kept.sum())
        for i in np.flatnonzero(kept & ~(err <= MESA_TOL))[:5]:
            failures.append(f"{obj.name} vertex {i}: {err[i] * 255:.4g}/255")
    # 11's light has a zero denominator at every vertex: all of it is test_new_mesa_difference's
    assert compared > 0 or case in NEW_DIFFERENCE_CASES, "every vertex was excluded: nothing compared"
    assert not failures, f"{case}: Mesa and the reference differ beyond 1/255 at " + "; ".join(failures)


@pytest.mark.parametrize("case", [pytest.param(c, marks=pytest.mark.xfail(strict=True, raises=AssertionError,
                                                                         reason=NEW_DIFFERENCE))
                                  for c in NEW_DIFFERENCE_CASES])
def test_new_mesa_difference(gl, case):
    scene = load(case)
    for obj in scene.objects:
        flagged = new_difference_vertices(scene, obj)
        if flagged.any():
            assert (mesa_errors(gl, scene, obj)[flagged] <= MESA_TOL).all()


def test_new_mesa_difference_is_where_expected():
    assert NEW_DIFFERENCE_CASES == ["11-attenuation-all-zero", "13-attenuation-at-light"]


@pytest.mark.parametrize("case", ["20-back-faces-one-sided", "21-back-faces-two-sided"])
def test_back_faces_in_mesa_images(gl, case):
    """vertex_colors gives front colours only; the back quad's colour is read from Mesa's image."""
    scene = load(case)
    back = [0.22, 0.47, 0.82] if scene.light_model.two_side else [0.04, 0.04, 0.04]  # as in the probes
    for shade in ("smooth", "flat"):
        image = gl.render(scene, shade)
        for (x, y), expected in ((LEFT, [0.84, 0.24, 0.24]), (RIGHT, back)):
            close(image[pixel(scene, x, y)][:3], expected, atol=MESA_TOL)


def test_degenerate_triangles_draw_nothing_in_mesa(gl):
    scene = load("24-degenerate-triangles")
    ids = gl.triangle_ids(scene)
    assert np.isin(ids, [0, 1]).any()  # the quad's two triangles
    assert not np.isin(ids, [2, 3, 4]).any()  # collinear (2, 3) and edge-on (4)
