"""Where this Mesa (llvmpipe) departs from GL 2.1 §2.14.1, and proof that the harness is sound.

Part 1 - one small hand-built scene per departure rule of mesa_gl (the ones the conformance
tests exclude): the spec's answer is derived by hand in the comment and asserted to differ
from Mesa's, and the rule is asserted to flag exactly that vertex. If Mesa changes, these fail
and the rule can go.
Part 2 - the harness itself: hand-computed GL 2.1 values that Mesa must reproduce through
mesa_gl (vertex colours and rendered pixels), and the harness's own assumptions about Mesa
(float-buffer clamping, the clamped-points shortcut, the secondary colour's alpha).

Common setup unless a test says otherwise: one vertex at the eye-space origin (identity
modelview), infinite viewer, scene ambient 0, GL_SEPARATE_SPECULAR_COLOR so the specular sum
is the secondary colour on its own, material a = d = e = 0 and s = (1,1,1), light a = d = 0
and s = (1,1,1): c_sec is then just att · spot · f · (n⊙ĥ)^shininess.
"""
from __future__ import annotations

import math

import numpy as np

import mesa_gl
from gl_lighting.core import scene as sc

ROOT3 = math.sqrt(3.0)



SPEC_ONLY = {"ambient": [0, 0, 0, 1], "diffuse": [0, 0, 0, 1], "specular": [1, 1, 1, 1], "emission": [0, 0, 0, 1],
             "shininess": 0}
WHITE_SPEC_LIGHT = {"ambient": [0, 0, 0, 1], "diffuse": [0, 0, 0, 1], "specular": [1, 1, 1, 1]}


def points_scene(normals, lights, front=None, back=None, positions=None, **top) -> sc.Scene:
    """Vertices only (no triangles): one object 'v' with the given normals (and positions,
    default all at the origin), material `front` (and `back`)."""
    positions = positions or [[0.0, 0.0, 0.0]] * len(normals)
    material = {"front": dict(SPEC_ONLY, **(front or {}))}
    if back is not None:
        material["back"] = dict(SPEC_ONLY, **back)
    d = {"format": "gl-lighting-scene", "version": 1, "lights": lights,
         "light_model": {"ambient": [0, 0, 0, 1], "color_control": "separate_specular"},
         "materials": {"m": material},
         "objects": [{"name": "v", "material": "m", "mesh": {"inline": {
             "positions": positions, "normals": normals, "triangles": []}}}]}
    for k, v in top.items():
        if k == "light_model":
            d["light_model"].update(v)
        else:
            d[k] = v
    return sc.scene_from_dict(d)


def mesa_lit(gl, scene, clamp=False):
    return gl.vertex_colors(scene, scene.objects[0], clamp=clamp)


def flagged(scene, rule, face="front"):
    return mesa_gl.departures(scene, scene.objects[0], face)[rule]


# === Part 1: the departures ======================================================================

def test_shininess0_specular_under_a_spot_light(gl):
    # n = (0,0,1); directional light at (√3/2, 0, 1/2, 0): VP̂ = (√3/2, 0, 1/2), n·VP̂ = 1/2.
    # Spot aimed straight at the scene, ŝ = -VP̂, cutoff 30, exponent 0: P_pliV̂·ŝ = 1 >= cos 30°,
    # spot = 1^0 = 1. f = 1 (n·VP̂ > 0), shininess 0: (n⊙ĥ)^0 = 1 (and 0⁰ = 1 anyway, §2.1.1).
    # GL: c_sec = 1 · 1 · 1 · 1 = 1.  Mesa runs LIT on dots = (n·VP̂)×4: (1/2)^(1/2) = 0.70711.
    scene = points_scene([[0, 0, 1]], [dict(WHITE_SPEC_LIGHT, index=0, position=[ROOT3 / 2, 0, 0.5, 0],
                                            spot_direction=[-ROOT3 / 2, 0, -0.5], spot_cutoff=30)])
    sec = mesa_lit(gl, scene)[1][0, :3]
    spec = 1.0
    assert np.allclose(sec, math.sqrt(0.5), atol=1e-6) and not np.allclose(sec, spec, atol=0.01)
    assert flagged(scene, "shininess-0 specular under attenuated or spot lights")[0]


def test_shininess0_specular_under_an_attenuated_light(gl):
    # The same geometry with a positional light at 2·(√3/2, 0, 1/2) (d = 2), no spot.
    # k = (2, 0, 0): att = 1/2, GL: c_sec = 1/2.  Mesa: 1/2 · (1/2)^(1/2) = 0.35355.
    # k = (1, 0, 0) is "not attenuated" in Mesa's key: the exact path, c_sec = 1 as GL says.
    pos = [ROOT3, 0, 1, 1]
    attenuated = points_scene([[0, 0, 1]], [dict(WHITE_SPEC_LIGHT, index=0, position=pos, constant_attenuation=2)])
    plain = points_scene([[0, 0, 1]], [dict(WHITE_SPEC_LIGHT, index=0, position=pos)])
    sec = mesa_lit(gl, attenuated)[1][0, :3]
    assert np.allclose(sec, 0.5 * math.sqrt(0.5), atol=1e-6) and not np.allclose(sec, 0.5, atol=0.01)
    assert np.allclose(mesa_lit(gl, plain)[1][0, :3], 1.0, atol=1e-6)
    assert flagged(attenuated, "shininess-0 specular under attenuated or spot lights")[0]
    assert not flagged(plain, "shininess-0 specular under attenuated or spot lights")[0]


def test_pow_zero_zero_on_llvmpipe(gl):
    # Two-sided lighting, front shininess 0, back shininess 10 (so Mesa's key is not "shininess
    # zero" and the front face goes through LIT's pow). n = (1, 0, -1)/√2; directional light
    # (1, 0, 0.1, 0): VP̂ = (1, 0, 0.1)/√1.01, n·VP̂ = 0.9/(√2·√1.01) = 0.6332 > 0, so f = 1.
    # ĥ ∝ VP̂ + (0,0,1) = (0.99504, 0, 1.09950): n·ĥ ∝ 0.99504 - 1.09950 < 0, n⊙ĥ = 0.
    # GL: c_sec = (n⊙ĥ)^0 = 0⁰ = 1 (§2.1.1).  llvmpipe: pow(0, 0) = 0.
    # With the back shininess 0 too, Mesa takes the exact path and gives 1.
    light = [dict(WHITE_SPEC_LIGHT, index=0, position=[1, 0, 0.1, 0])]
    n = [[1 / math.sqrt(2), 0, -1 / math.sqrt(2)]]
    mixed = points_scene(n, light, back={"shininess": 10}, light_model={"two_side": True})
    both_zero = points_scene(n, light, back={"shininess": 0}, light_model={"two_side": True})
    assert np.allclose(mesa_lit(gl, mixed)[1][0, :3], 0.0, atol=1e-7)  # GL: 1
    assert np.allclose(mesa_lit(gl, both_zero)[1][0, :3], 1.0, atol=1e-6)
    assert flagged(mixed, "pow(0,0) on llvmpipe")[0]
    assert not flagged(both_zero, "pow(0,0) on llvmpipe")[0]


def test_terminator_tie(gl):
    # n = (0.2, 0.3, 0); directional light (0.3, -0.2, 0, 0). In exact arithmetic (on the very
    # float values Mesa receives) n·VP = (0.2·0.3 - 0.3·0.2)/|VP| = 0, so f = 0 (eq. 2.2) and
    # GL gives c_sec = 0 (shininess 0 would otherwise give 1). Mesa's float32 dot product of n
    # with its float32-normalised VP̂ comes out positive: the full specular 1 appears.
    scene = points_scene([[0.2, 0.3, 0.0]], [dict(WHITE_SPEC_LIGHT, index=0, position=[0.3, -0.2, 0, 0])])
    from fractions import Fraction
    f32 = lambda x: Fraction(float(np.float32(x)))  # noqa: E731
    assert f32(0.2) * f32(0.3) - f32(0.3) * f32(0.2) == 0  # the exact n·(unnormalised VP)
    assert np.allclose(mesa_lit(gl, scene)[1][0, :3], 1.0, atol=1e-6)  # GL: 0
    assert flagged(scene, "terminator tie")[0]


def test_spot_cutoff_boundary(gl):
    # Default material (d = 0.8), LIGHT0 diffuse 1 at (0,0,1,0), n = (0,0,1): n·VP̂ = 1.
    # Spot cutoff 0 aimed exactly at the vertex, ŝ = (0,0,-1): P_pliV̂·ŝ = 1 >= cos 0° = 1, so
    # the vertex is inside and spot = 1^0 = 1 (eq. 2.5 uses >=): GL c_pri = 0.8.
    # Mesa tests cos_cutoff < dot strictly: spot = 0, c_pri = 0.
    scene = points_scene([[0, 0, 1]], [{"index": 0, "position": [0, 0, 1, 0], "spot_direction": [0, 0, -1],
                                        "spot_cutoff": 0, "specular": [0, 0, 0, 1]}],
                         front={"ambient": [0.2, 0.2, 0.2, 1], "diffuse": [0.8, 0.8, 0.8, 1], "specular": [0, 0, 0, 1]})
    prim = mesa_lit(gl, scene)[0][0, :3]
    assert np.allclose(prim, 0.0, atol=1e-7)  # GL: 0.8
    assert flagged(scene, "spot cutoff boundary")[0]


def test_spot90_back_half_space(gl):
    # As above but cutoff 90, exponent 0, and ŝ = (0,0,1) pointing away from the vertex:
    # P_pliV̂ = -VP̂ = (0,0,-1), P_pliV̂·ŝ = -1, P_pliV̂ ⊙ ŝ = max(-1, 0) = 0 >= cos 90° = 0,
    # so eq. 2.5 puts the vertex inside the cone: spot = 0^0 = 1 and GL c_pri = 0.8.
    # Mesa: nothing at or behind the spot's plane, c_pri = 0. Aimed at the vertex, both give 0.8.
    mat = {"ambient": [0.2, 0.2, 0.2, 1], "diffuse": [0.8, 0.8, 0.8, 1], "specular": [0, 0, 0, 1]}
    def scene(direction):  # noqa: E306
        return points_scene([[0, 0, 1]], [{"index": 0, "position": [0, 0, 1, 0], "spot_direction": direction,
                                           "spot_cutoff": 90, "specular": [0, 0, 0, 1]}], front=mat)
    behind, ahead = scene([0, 0, 1]), scene([0, 0, -1])
    assert np.allclose(mesa_lit(gl, behind)[0][0, :3], 0.0, atol=1e-7)  # GL: 0.8
    assert np.allclose(mesa_lit(gl, ahead)[0][0, :3], 0.8, atol=1e-6)
    assert flagged(behind, "90-degree spot back half-space")[0]
    assert not flagged(ahead, "90-degree spot back half-space")[0]


def back_triangle_scene(color_material, lights, materials, color, two_side=True) -> sc.Scene:
    """A screen-filling triangle wound clockwise (a back face) with normal (0,0,1), ortho view."""
    return sc.scene_from_dict({
        "format": "gl-lighting-scene", "version": 1, "viewport": [8, 8], "projection": {"ortho": [-1, 1, -1, 1, -1, 1]},
        "light_model": {"ambient": [0, 0, 0, 1], "two_side": two_side}, "color_material": color_material,
        "lights": lights, "materials": {"m": materials},
        "objects": [{"name": "t", "material": "m", "color": color, "mesh": {"inline": {
            "positions": [[-3, -3, 0], [0, 3, 0], [3, -3, 0]], "normals": [[0, 0, 1]] * 3, "triangles": [[0, 1, 2]]}}}]})


def test_color_material_back_only_breaks_back_colours(gl):
    # Two-sided; glColorMaterial(GL_BACK, GL_AMBIENT) with colour (0.01, 0.02, 0.04); LIGHT0
    # ambient 0.5, diffuse and specular 0; scene ambient 0; back material otherwise 0.
    # The back face's colour is e + a_cm·a_cs + a_cm·a_cl = colour · 0.5 = (0.005, 0.01, 0.02).
    # Mesa gets red right and green and blue wrong: (0.005, 1, 1) here; with the vertex clamp
    # off, (0.005, 0.005, 1, 1), i.e. the right colour swizzled .xxww (alpha = d_cm's alpha, 1).
    # GL_FRONT_AND_BACK tracking gives the right answer.
    light = [{"index": 0, "ambient": [0.5, 0.5, 0.5, 1], "diffuse": [0, 0, 0, 1], "specular": [0, 0, 0, 1],
              "position": [0, 0, -1, 0]}]
    zero = {"ambient": [0, 0, 0, 1], "diffuse": [0, 0, 0, 1], "specular": [0, 0, 0, 1]}
    color = [0.01, 0.02, 0.04, 1]
    spec = np.array([0.005, 0.01, 0.02])
    back_only = back_triangle_scene({"face": "back", "mode": "ambient"}, light, {"front": zero, "back": zero}, color)
    both = back_triangle_scene({"face": "front_and_back", "mode": "ambient"}, light, {"front": zero, "back": zero}, color)
    got = gl.render(back_only)[4, 4, :3]
    assert abs(got[0] - spec[0]) < 1e-4 and np.all(np.abs(got[1:] - spec[1:]) > 0.3), got
    raw = gl.render(back_only, target="float", clamp=False)[4, 4]
    np.testing.assert_allclose(raw, [0.005, 0.005, 1.0, 1.0], atol=1e-6)
    assert np.allclose(gl.render(both)[4, 4, :3], spec, atol=1e-4)
    assert mesa_gl.departures(back_only, back_only.objects[0], "back")["ColorMaterial(GL_BACK) back colours"].all()
    assert not mesa_gl.departures(both, both.objects[0], "back")["ColorMaterial(GL_BACK) back colours"].any()


def test_back_material_per_vertex_breaks_back_colours(gl):
    # The back-facing triangle, two-sided, LIGHT0 ambient 0.5 (diffuse, specular 0), scene
    # ambient 0; back material a = 0.02, 0.04, 0.08, all else 0. glMaterial(GL_BACK, GL_AMBIENT,
    # (0.01, 0.02, 0.04)) before each vertex: c = 0.5 · a = (0.005, 0.01, 0.02). Mesa: red
    # right, green and blue wrong (raw: .xxww, as ColorMaterial(GL_BACK) gives). Per-vertex
    # GL_EMISSION (e = 0.01.. plus 0.5 · the constant a) and front values are right.
    light = [{"index": 0, "ambient": [0.5, 0.5, 0.5, 1], "diffuse": [0, 0, 0, 1], "specular": [0, 0, 0, 1],
              "position": [0, 0, -1, 0]}]
    zero = {"ambient": [0, 0, 0, 1], "diffuse": [0, 0, 0, 1], "specular": [0, 0, 0, 1]}
    c = [[0.01, 0.02, 0.04, 1]] * 3

    def scene(vm):
        d = sc.scene_to_dict(back_triangle_scene(None, light, {"front": zero, "back": dict(
            zero, ambient=[0.02, 0.04, 0.08, 1])}, [1, 1, 1, 1]))
        d["objects"][0]["mesh"]["inline"]["materials"] = vm
        return sc.scene_from_dict(d)

    rule = "glMaterial(GL_BACK) per vertex back colours"
    broken = scene({"back": {"ambient": c}})
    got = gl.render(broken)[4, 4, :3]
    assert abs(got[0] - 0.005) < 1e-4 and np.all(np.abs(got[1:] - [0.01, 0.02]) > 0.3), got
    np.testing.assert_allclose(gl.render(broken, target="float", clamp=False)[4, 4], [0.005, 0.005, 1.0, 1.0], atol=1e-6)
    assert flagged(broken, rule, "back").all()
    for vm, want in (({"back": {"emission": c}}, [0.02, 0.04, 0.08]), ({"front": {"ambient": c}}, [0.01, 0.02, 0.04])):
        right = scene(vm)
        assert np.allclose(gl.render(right)[4, 4, :3], want, atol=1e-4), vm
        assert not flagged(right, rule, "back").any()


# === Part 2: the harness =========================================================================

DEFAULT_MAT = {"ambient": [0.2, 0.2, 0.2, 1], "diffuse": [0.8, 0.8, 0.8, 1], "specular": [0, 0, 0, 1]}


def test_directional_diffuse_by_hand(gl):
    # GL's defaults: material a = 0.2, d = 0.8; LIGHT0 diffuse 1, ambient 0, at (0,0,1,0);
    # scene ambient 0.2. A normal at angle θ from +z: c = 0.2·0.2 + 0.8·max(cos θ, 0).
    angles = [0, 30, 60, 89, 120]
    normals = [[math.sin(math.radians(a)), 0, math.cos(math.radians(a))] for a in angles]
    scene = points_scene(normals, [{"index": 0}], front=DEFAULT_MAT,
                         light_model={"ambient": [0.2, 0.2, 0.2, 1], "color_control": "single"})
    prim, sec = mesa_lit(gl, scene)
    expected = [0.04 + 0.8 * max(math.cos(math.radians(a)), 0.0) for a in angles]
    np.testing.assert_allclose(prim[:, :3], np.repeat(np.array(expected)[:, None], 3, axis=1), atol=1e-6)
    np.testing.assert_allclose(prim[:, 3], 1.0)  # alpha = d_cm's alpha
    np.testing.assert_allclose(sec[:, :3], 0.0)


def test_attenuated_spot_by_hand(gl):
    # LIGHT0 at (0,0,2,1), k = (1, 0.5, 0.25), spot (0,0,-1) cutoff 45 exponent 2; default
    # material, scene ambient 0.2, n = (0,0,1).
    # Vertex (0,0,0): d = 2, att = 1/(1+1+1) = 1/3; spot = 1^2 = 1; n·VP̂ = 1:
    #   c = 0.04 + (1/3)·0.8 = 0.306667.
    # Vertex (1,0,0): VP = (-1,0,2), d = √5; att = 1/(1 + 0.5√5 + 0.25·5) = 1/3.368034;
    #   P_pliV̂·ŝ = 2/√5 = 0.894427 >= cos 45°, spot = 0.8; n·VP̂ = 2/√5:
    #   c = 0.04 + att·0.8·0.8·0.894427 = 0.209963.
    # Vertex (3,0,0): P_pliV̂·ŝ = 2/√13 = 0.5547 < cos 45°: spot = 0, c = 0.04.
    scene = points_scene([[0, 0, 1]] * 3, [{"index": 0, "position": [0, 0, 2, 1], "constant_attenuation": 1,
                                            "linear_attenuation": 0.5, "quadratic_attenuation": 0.25,
                                            "spot_direction": [0, 0, -1], "spot_cutoff": 45, "spot_exponent": 2}],
                         front=DEFAULT_MAT, positions=[[0, 0, 0], [1, 0, 0], [3, 0, 0]],
                         light_model={"ambient": [0.2, 0.2, 0.2, 1]})
    att1 = 1 / (1 + 0.5 * math.sqrt(5) + 0.25 * 5)
    expected = [0.04 + 0.8 / 3, 0.04 + att1 * 0.8 * 0.8 * (2 / math.sqrt(5)), 0.04]
    np.testing.assert_allclose(mesa_lit(gl, scene)[0][:, 0], expected, atol=1e-6)


def test_specular_infinite_and_local_viewer_by_hand(gl):
    # Vertex (1,0,-1), n = (0,0,1), directional light (1,0,1,0): VP̂ = (1,0,1)/√2; shininess 2.
    # Infinite viewer: ĥ = norm(VP̂ + (0,0,1)) = norm(0.7071, 0, 1.7071): n·ĥ = cos 22.5° = 0.92388,
    #   c_sec = 0.92388² = 0.853553.
    # Local viewer: the eye is at the origin, PV̂_e = (-1,0,1)/√2, ĥ = norm((0, 0, √2)) = (0,0,1):
    #   c_sec = 1.
    def scene(local):
        return points_scene([[0, 0, 1]], [dict(WHITE_SPEC_LIGHT, index=0, position=[1, 0, 1, 0])],
                            front={"shininess": 2}, positions=[[1, 0, -1]], light_model={"local_viewer": local})
    assert np.allclose(mesa_lit(gl, scene(False))[1][0, :3], math.cos(math.radians(22.5)) ** 2, atol=1e-6)
    assert np.allclose(mesa_lit(gl, scene(True))[1][0, :3], 1.0, atol=1e-6)


def test_normal_modes_by_hand(gl):
    # Object scaled by 2 (modelview diag(2,2,2)), object normal (0,1,0), LIGHT0 at (0,1,0,0),
    # default material, scene ambient 0.2. §2.11.3: n' = n·M⁻¹ = (0, 0.5, 0).
    #   none:      n'·VP̂ = 0.5, c = 0.04 + 0.8·0.5 = 0.44
    #   rescale:   f = 1/|row 3 of M⁻¹| = 1/0.5 = 2, n = (0,1,0): c = 0.84
    #   normalize: (0,1,0): c = 0.84
    for mode, want in (("none", 0.44), ("rescale", 0.84), ("normalize", 0.84)):
        scene = points_scene([[0, 1, 0]], [{"index": 0, "position": [0, 1, 0, 0]}], front=DEFAULT_MAT,
                             light_model={"ambient": [0.2, 0.2, 0.2, 1]}, normal_mode=mode,
                             view=[{"scale": [2, 2, 2]}])
        assert np.allclose(mesa_lit(gl, scene)[0][0, :3], want, atol=1e-6), mode


def test_spot_direction_uses_upper_3x3_by_hand(gl):
    # A positional light at the eye origin with spot direction (1,1,0) given under the modelview
    # scale(1,4,1): GL 2.1 p. 66 transforms it by the upper 3x3, ŝ = norm(1,4,0). A vertex at
    # 3ŝ with n = -ŝ is on the axis: spot = 1 (cutoff 10), n·VP̂ = 1, c = 0.04 + 0.8 = 0.84.
    # (Under the inverse transpose, ŝ = norm(1, 0.25, 0), 62° away: outside, c = 0.04.)
    s_hat = np.array([1.0, 4.0, 0.0]) / math.sqrt(17)
    scene = points_scene([list(-s_hat)], [{"index": 0, "position": [0, 0, 0, 1], "spot_direction": [1, 1, 0],
                                           "spot_cutoff": 10, "specified_in": "eye", "transform": [{"scale": [1, 4, 1]}]}],
                         front=DEFAULT_MAT, positions=[list(3 * s_hat)], light_model={"ambient": [0.2, 0.2, 0.2, 1]})
    assert np.allclose(mesa_lit(gl, scene)[0][0, :3], 0.84, atol=1e-6)


def test_two_sided_back_face_by_hand(gl):
    # The clockwise (back-facing) triangle, normal (0,0,1), LIGHT0 diffuse 1 at (0,0,-1,0),
    # scene ambient 0.5; front a = 0.1, d = 0.2; back a = 0.3, d = 0.4.
    # Two-sided: back material and -n = (0,0,-1), (-n)·VP̂ = 1: c = 0.5·0.3 + 0.4 = 0.55.
    # One-sided: the front colour, n·VP̂ = -1: c = 0.5·0.1 = 0.05.
    light = [{"index": 0, "position": [0, 0, -1, 0], "specular": [0, 0, 0, 1]}]
    mats = {"front": {"ambient": [0.1, 0.1, 0.1, 1], "diffuse": [0.2, 0.2, 0.2, 1]},
            "back": {"ambient": [0.3, 0.3, 0.3, 1], "diffuse": [0.4, 0.4, 0.4, 1]}}
    for two_side, want in ((True, 0.55), (False, 0.05)):
        scene = back_triangle_scene(None, light, mats, [1, 1, 1, 1], two_side)
        d = sc.scene_to_dict(scene)
        d["light_model"]["ambient"] = [0.5, 0.5, 0.5, 1]
        img = gl.render(sc.scene_from_dict(d))
        assert np.allclose(img[4, 4, :3], want, atol=1e-4), two_side  # 16-bit buffer: 1e-5 steps


def test_float_buffer_colour_sum_is_not_clamped(gl):
    # Why mesa_gl renders into a fixed-point (RGBA16) buffer: primary (diffuse) and secondary
    # (specular) both 1 under GL_SEPARATE_SPECULAR_COLOR; GL's fixed-point framebuffer (and
    # GL_CLAMP_FRAGMENT_COLOR with a float one) gives 1. This Mesa's float buffer holds 2.
    scene = back_triangle_scene(None, [{"index": 0, "position": [0, 0, 1, 0]}],
                                {"front": {"ambient": [0, 0, 0, 1], "diffuse": [1, 1, 1, 1], "specular": [1, 1, 1, 1]}},
                                [1, 1, 1, 1], two_side=False)
    d = sc.scene_to_dict(scene)
    d["objects"][0]["mesh"]["inline"]["triangles"] = [[0, 2, 1]]  # front-facing
    d["light_model"] = {"ambient": [0, 0, 0, 1], "color_control": "separate_specular"}
    scene = sc.scene_from_dict(d)
    assert np.allclose(gl.render(scene, target="float")[4, 4, :3], 2.0, atol=1e-6)
    assert np.allclose(gl.render(scene)[4, 4, :3], 1.0, atol=1e-6)


def test_clamped_points_shortcut(gl):
    # vertex_colors(clamp=True) clamps a point's colour at the fragment stage; for a point that
    # must equal GL_CLAMP_VERTEX_COLOR's clamp. Colours below 0 and above 1 on purpose.
    scene = points_scene([[0, 0, 1], [1, 0, 0], [0, 0, -1]],
                         [{"index": 0, "position": [0, 0, 1, 0], "diffuse": [3, -2, 0.5, 1]}],
                         front={"ambient": [1, 1, 1, 1], "diffuse": [1, 1, 1, 1], "shininess": 5},
                         light_model={"ambient": [-0.5, 0.2, 2, 1], "color_control": "single"})
    fragment = mesa_lit(gl, scene, clamp=True)
    gl.clamp_points_in_fragment_stage = False
    try:
        vertex = mesa_lit(gl, scene, clamp=True)
    finally:
        gl.clamp_points_in_fragment_stage = True
    raw = mesa_lit(gl, scene, clamp=False)
    assert raw[0].max() > 1 and raw[0].min() < 0
    for a, b, r in zip(fragment, vertex, raw):
        np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(a, np.clip(r, 0, 1))


def test_secondary_colour_alpha(gl):
    # Finding for the evaluator (which returns 0 in both modes): Mesa's lit secondary colour has
    # alpha 1 under GL_SEPARATE_SPECULAR_COLOR (ffvertex starts it from (0,0,0,1)); under
    # GL_SINGLE_COLOR it writes no secondary colour at all and the fragment stage reads
    # (0,0,0,0). Either way the alpha never reaches a pixel: the colour sum adds RGB only.
    for control, alpha in (("separate_specular", 1.0), ("single", 0.0)):
        scene = points_scene([[0, 0, 1]], [dict(WHITE_SPEC_LIGHT, index=0)], light_model={"color_control": control})
        sec = mesa_lit(gl, scene)[1]
        assert sec[0, 3] == alpha, control
