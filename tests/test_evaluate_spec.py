"""The reference evaluator against values worked out by hand from GL 2.1 §2.14.1 and §2.11.3.

Each expected number is derived in the comment beside it; none is taken from the code.
Default material: a = 0.2, d = 0.8, s = 0, e = 0; scene ambient 0.2; so emission plus scene
ambient alone contributes 0.2 × 0.2 = 0.04.
"""
import math

import numpy as np
import pytest

from gl_lighting.core import evaluate as ev
from gl_lighting.core import state as st

Z = np.array([[0.0, 0.0, 1.0]])
ORIGIN = np.zeros((1, 3))


def lit(light=None, material=None, model=None, pos=ORIGIN, normal=Z, modelview=np.eye(4), face="front", colors=None,
        cm=st.ColorMaterial()):
    lights = [] if light is None else [ev.eye_light(light, modelview)]
    mat = ev.face_material(material or st.Material(), face, cm, colors)
    return ev.light_vertices(np.asarray(pos, float), np.asarray(normal, float), lights, model or st.LightModel(), mat)


def test_scene_ambient_and_emission_only():
    prim, sec = lit(material=st.Material(emission=(0.1, 0.2, 0.3, 1)))
    assert np.allclose(prim[0], [0.14, 0.24, 0.34, 1.0])  # e + 0.2*0.2
    assert np.allclose(sec[0, :3], 0)


def test_light0_head_on():
    prim, _ = lit(st.Light.default(0))  # (0,0,1,0) onto n = +z: n.VP = 1
    assert np.allclose(prim[0], [0.84, 0.84, 0.84, 1.0])  # 0.04 + 0.8*1


def test_diffuse_and_specular_at_sixty_degrees():
    light = st.Light(position=(math.sin(math.pi / 3), 0, 0.5, 0))
    mat = st.Material(specular=(0.5, 0.5, 0.5, 1), shininess=2)
    prim, _ = lit(light, mat)
    # n.VP = cos 60 = 0.5 -> 0.4 diffuse; h = VP + (0,0,1) = (0.866, 0, 1.5), |h| = sqrt(3),
    # n.h = 1.5/sqrt(3) = 0.8660, squared 0.75, times 0.5 -> 0.375
    assert np.allclose(prim[0, :3], 0.04 + 0.4 + 0.375)


def test_alpha_is_the_diffuse_alpha():
    prim, _ = lit(st.Light.default(0), st.Material(ambient=(0.2, 0.2, 0.2, 0.1), diffuse=(0.8, 0.8, 0.8, 0.25)))
    assert prim[0, 3] == 0.25


def test_shininess_zero_gives_full_specular_even_where_n_dot_h_is_zero():
    # VP = +x; n = (1,0,-1)/sqrt2: n.VP = 0.7071 > 0 so f = 1; h ∝ (1,0,1): n.h = 0; 0^0 = 1 (§2.1.1)
    n = np.array([[1.0, 0.0, -1.0]]) / math.sqrt(2)
    prim, _ = lit(st.Light(position=(1, 0, 0, 0)), st.Material(specular=(0.5, 0.5, 0.5, 1), shininess=0), normal=n)
    assert np.allclose(prim[0, :3], 0.04 + 0.8 * (1 / math.sqrt(2)) + 0.5)


def test_no_specular_behind_the_terminator():
    # n.VP < 0 -> f = 0, even with shininess 0 where (n.h)^0 would be 1
    prim, _ = lit(st.Light(position=(0, 0, -1, 0)), st.Material(specular=(1, 1, 1, 1), shininess=0))
    assert np.allclose(prim[0, :3], 0.04)


def test_distance_attenuation():
    light = st.Light(position=(0, 0, 2, 1), constant_attenuation=1, linear_attenuation=1, quadratic_attenuation=1,
                     ambient=(0.7, 0.7, 0.7, 1))
    prim, _ = lit(light)
    # d = 2: att = 1/(1 + 2 + 4) = 1/7, applied to the light's ambient too
    assert np.allclose(prim[0, :3], 0.04 + (0.2 * 0.7 + 0.8) / 7)


def test_attenuation_uses_the_w_divided_position():
    light = st.Light(position=(0, 0, 4, 2), linear_attenuation=1, constant_attenuation=0)
    prim, _ = lit(light)  # the light is at (0,0,2): att = 1/2
    assert np.allclose(prim[0, :3], 0.04 + 0.8 / 2)


def test_directional_lights_are_not_attenuated():
    light = st.Light(position=(0, 0, 5, 0), constant_attenuation=3, quadratic_attenuation=2)
    prim, _ = lit(light)
    assert np.allclose(prim[0, :3], 0.84)


def test_spot_cone_with_non_unit_direction():
    light = st.Light(position=(0, 0, 2, 1), spot_direction=(0, 0, -2), spot_cutoff=45, spot_exponent=2,
                     ambient=(1, 1, 1, 1))
    pos = np.array([[1.0, 0.0, 0.0], [3.0, 0.0, 0.0]])
    prim, _ = lit(light, pos=pos, normal=np.vstack([Z, Z]))
    # vertex (1,0,0): VP = (-1,0,2)/sqrt5, cos to the axis = 2/sqrt5 = 0.894 >= cos45: spot = 0.8;
    # n.VP = 2/sqrt5. Sum: 0.04 + 0.8 * (0.2*1 + 0.8*0.894)
    assert np.isclose(prim[0, 0], 0.04 + 0.8 * (0.2 + 0.8 * 2 / math.sqrt(5)))
    # vertex (3,0,0): cos = 2/sqrt13 = 0.555 < 0.707: outside, no ambient from this light either
    assert np.isclose(prim[1, 0], 0.04)


def test_spot_applies_to_directional_lights():
    inside = st.Light(position=(0, 0, 1, 0), spot_direction=(0, 0, -1), spot_cutoff=30, spot_exponent=3)
    outside = st.Light(position=(0, 0, 1, 0), spot_direction=(0, 1, -1), spot_cutoff=30)
    assert np.allclose(lit(inside)[0][0, :3], 0.84)  # -VP.s = 1, 1^3 = 1
    assert np.allclose(lit(outside)[0][0, :3], 0.04)  # cos = 0.707 < cos 30 = 0.866


def test_cutoff_90_exponent_0_on_the_boundary_and_behind():
    light = st.Light(position=(0, 0, 1, 1), spot_direction=(1, 0, 0), spot_cutoff=90, spot_exponent=0)
    prim, _ = lit(light)
    # VP = (0,0,1); -VP.s = 0 = cos 90, so the point is inside: spot = 0^0 = 1
    assert np.allclose(prim[0, :3], 0.84)
    behind = st.Light(position=(0, 0, 1, 1), spot_direction=(0, 0, 1), spot_cutoff=90, spot_exponent=0)
    # -VP.s = -1 clamps to 0 by the ⊙ operator: still >= cos 90, so spot = 1 (the spec's literal answer)
    assert np.allclose(lit(behind)[0][0, :3], 0.84)


def test_spot_direction_uses_the_upper_3x3_not_the_inverse_transpose():
    m = np.diag([1.0, 2.0, 1.0, 1.0])
    e = ev.eye_light(st.Light(spot_direction=(1, 1, 0)), m)
    assert np.allclose(e.spot_direction, np.array([1, 2, 0]) / math.sqrt(5))
    assert np.allclose(e.position, [0, 0, 1, 0])


def test_light_position_goes_through_the_modelview():
    m = np.array([[1, 0, 0, 3], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])
    assert np.allclose(ev.eye_light(st.Light(position=(1, 0, 0, 1)), m).position, [4, 0, 0, 1])
    assert np.allclose(ev.eye_light(st.Light(position=(1, 0, 0, 0)), m).position, [1, 0, 0, 0])  # w=0: no shift


@pytest.mark.parametrize("mode, expected", [
    ("none", 0.04 + 0.8 * 0.5),  # n' = n M^-1 = n/2: the classic too-dark scaled object
    ("rescale", 0.84),  # f = 1/|row 3 of M^-1| = 2
    ("normalize", 0.84),
])
def test_normal_modes_under_uniform_scale(mode, expected):
    m = np.diag([2.0, 2.0, 2.0, 1.0])
    n = ev.eye_normals(Z, m, mode)
    prim, _ = lit(st.Light.default(0), normal=n)
    assert np.allclose(prim[0, :3], expected)


def test_rescale_under_non_uniform_scale_is_not_normalize():
    m = np.diag([1.0, 1.0, 4.0, 1.0])
    n = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    # M^-1 = diag(1, 1, 1/4): n' = (1,0,0) and (0,0,1/4); row 3 of M^-1 has length 1/4, f = 4
    assert np.allclose(ev.eye_normals(n, m, "rescale"), [[4, 0, 0], [0, 0, 1]])
    assert np.allclose(ev.eye_normals(n, m, "normalize"), [[1, 0, 0], [0, 0, 1]])
    assert np.allclose(ev.eye_normals(n, m, "none"), [[1, 0, 0], [0, 0, 0.25]])


def test_normals_use_the_inverse_transpose():
    m = np.diag([2.0, 1.0, 1.0, 1.0])
    n = np.array([[1.0, 1.0, 0.0]])  # a plane x + y = c; scaled x by 2 its normal becomes (1/2, 1, 0)
    assert np.allclose(ev.eye_normals(n, m, "none"), [[0.5, 1.0, 0.0]])


def test_zero_normal_policy_and_singular_modelview():
    assert np.array_equal(ev.eye_normals(np.zeros((1, 3)), np.eye(4), "normalize"), np.zeros((1, 3)))
    assert np.array_equal(ev.eye_normals(Z, np.diag([1.0, 0.0, 1.0, 1.0]), "normalize"), np.zeros((1, 3)))
    prim, _ = lit(st.Light(ambient=(0.5, 0.5, 0.5, 1)), normal=np.zeros((1, 3)))
    assert np.allclose(prim[0, :3], 0.04 + 0.2 * 0.5)  # only ambient terms survive


def test_local_viewer_half_vector():
    light = st.Light(position=(1, 0, 1, 0))
    mat = st.Material(specular=(1, 1, 1, 1), shininess=10)
    pos = np.array([[2.0, 0.0, -2.0]])
    ndl = 1 / math.sqrt(2)
    # local: V_e = (-1,0,1)/sqrt2, VP = (1,0,1)/sqrt2, h ∝ (0,0,1): n.h = 1
    local, _ = lit(light, mat, st.LightModel(local_viewer=True), pos=pos)
    assert np.allclose(local[0, :3], 0.04 + 0.8 * ndl + 1.0)
    # infinite: h ∝ (0.7071, 0, 1.7071): n.h = cos 22.5° = 0.92388, to the 10th
    infinite, _ = lit(light, mat, pos=pos)
    assert np.allclose(infinite[0, :3], 0.04 + 0.8 * ndl + math.cos(math.pi / 8) ** 10)


def test_separate_specular_goes_to_the_secondary_colour():
    mat = st.Material(specular=(0.5, 0.25, 0.0, 1), shininess=1)
    prim, sec = lit(st.Light.default(0), mat, st.LightModel(color_control="separate_specular"))
    assert np.allclose(prim[0], [0.84, 0.84, 0.84, 1])
    assert np.allclose(sec[0, :3], [0.5, 0.25, 0.0])  # n.h = 1


def test_two_sided_back_face_uses_minus_n_and_the_back_material():
    back = st.Material(diffuse=(0.0, 0.5, 0.0, 1))
    prim, _ = lit(st.Light(position=(0, 0, -1, 0)), back, normal=-Z, face="back")
    assert np.allclose(prim[0, :3], [0.04, 0.04 + 0.5, 0.04])


def test_negative_colours_are_summed_unclamped_then_clamped():
    prim, _ = lit(st.Light(diffuse=(-1, 2, 0.5, 1)))
    assert np.allclose(prim[0, :3], [0.04 - 0.8, 0.04 + 1.6, 0.04 + 0.4])
    assert np.allclose(ev.clamp(prim)[0, :3], [0, 1, 0.44])


def test_all_zero_attenuation_and_vertex_at_the_light_stay_finite():
    zero_k = st.Light(position=(0, 0, 1, 1), constant_attenuation=0)
    prim, _ = lit(zero_k, pos=np.array([[0, 0, 1.0]]))  # d = 0 and k = 0: attenuation 0 by policy
    assert np.allclose(prim[0, :3], 0.04)
    at_light = st.Light(position=(0, 0, 1, 1), ambient=(0.5, 0.5, 0.5, 1))
    prim, _ = lit(at_light, pos=np.array([[0, 0, 1.0]]))  # VP has no direction: zero vector by policy
    assert np.allclose(prim[0, :3], 0.04 + 0.1)
    assert np.all(np.isfinite(prim))


def test_color_material_diffuse_tracks_the_current_colour_and_its_alpha():
    cm = st.ColorMaterial(True, "front_and_back", "diffuse")
    prim, _ = lit(st.Light.default(0), colors=np.array([[1.0, 0.0, 0.5, 0.5]]), cm=cm)
    assert np.allclose(prim[0], [0.04 + 1.0, 0.04, 0.04 + 0.5, 0.5])
