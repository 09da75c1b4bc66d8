"""GL 2.1 Table 2.10 defaults and GL's range rules, checked against the spec's own numbers."""
import math

import pytest

from gl_lighting.core import state as st
from gl_lighting.core.scene import scene_from_dict


def scene(**extra):
    return {"format": "gl-lighting-scene", "version": 1, **extra}


def test_light0_defaults_are_white_others_black():
    l0, l5 = st.Light.default(0), st.Light.default(5)
    assert l0.diffuse == (1, 1, 1, 1) and l0.specular == (1, 1, 1, 1)
    assert l5.diffuse == (0, 0, 0, 1) and l5.specular == (0, 0, 0, 1)
    for light in (l0, l5):
        assert light.ambient == (0, 0, 0, 1)
        assert light.position == (0, 0, 1, 0)
        assert light.spot_direction == (0, 0, -1)
        assert (light.spot_exponent, light.spot_cutoff) == (0, 180)
        assert (light.constant_attenuation, light.linear_attenuation, light.quadratic_attenuation) == (1, 0, 0)


def test_material_and_model_defaults():
    m = st.Material()
    assert m.ambient == (0.2, 0.2, 0.2, 1) and m.diffuse == (0.8, 0.8, 0.8, 1)
    assert m.specular == (0, 0, 0, 1) and m.emission == (0, 0, 0, 1) and m.shininess == 0
    lm = st.LightModel()
    assert lm.ambient == (0.2, 0.2, 0.2, 1)
    assert (lm.local_viewer, lm.two_side, lm.color_control) == (False, False, "single")
    cm = st.ColorMaterial()
    assert (cm.enabled, cm.face, cm.mode) == (False, "front_and_back", "ambient_and_diffuse")


def test_light_index_from_list_position_gets_its_own_defaults():
    s = scene_from_dict(scene(lights=[{}, {"position": [0, 1, 0, 0]}]))
    assert s.lights[0].light.diffuse == (1, 1, 1, 1)
    assert s.lights[1].light.index == 1 and s.lights[1].light.diffuse == (0, 0, 0, 1)


@pytest.mark.parametrize("field, value, message", [
    ("spot_cutoff", 95, "lights[1].spot_cutoff = 95: must be in [0, 90] or exactly 180 (GL_INVALID_VALUE)"),
    ("spot_cutoff", -1, "lights[1].spot_cutoff = -1: must be in [0, 90] or exactly 180 (GL_INVALID_VALUE)"),
    ("spot_cutoff", 90.1, "lights[1].spot_cutoff = 90.1: must be in [0, 90] or exactly 180 (GL_INVALID_VALUE)"),
    ("spot_exponent", 128.1, "lights[1].spot_exponent = 128.1: must be in [0, 128] (GL_INVALID_VALUE)"),
    ("spot_exponent", -1, "lights[1].spot_exponent = -1: must be in [0, 128] (GL_INVALID_VALUE)"),
    ("linear_attenuation", -0.5, "lights[1].linear_attenuation = -0.5: must be >= 0 (GL_INVALID_VALUE)"),
    ("diffuse", [1, 1, 1], "lights[1].diffuse = [1, 1, 1]: must be a list of 4 numbers"),
    ("position", [1, 1, "x", 0], "lights[1].position[2] = 'x': must be a number"),
    ("ambient", [0, 0, float("nan"), 1], "lights[1].ambient[2] = nan: must be finite"),
    ("enabled", 1, "lights[1].enabled = 1: must be true or false"),
    ("colour", [1, 1, 1, 1], "lights[1].colour = [1, 1, 1, 1]: unknown key; allowed:"),
])
def test_light_errors_name_field_value_and_rule(field, value, message):
    with pytest.raises(st.GLStateError) as err:
        scene_from_dict(scene(lights=[{}, {field: value}]))
    assert str(err.value).startswith(message)


def test_edge_values_of_gl_ranges_are_accepted():
    s = scene_from_dict(scene(lights=[{"spot_cutoff": 90, "spot_exponent": 128}, {"spot_cutoff": 0},
                                      {"spot_cutoff": 180, "constant_attenuation": 0}],
                              materials={"m": {"front": {"shininess": 128}, "back": {"shininess": 0}}}))
    assert [sl.light.spot_cutoff for sl in s.lights] == [90, 0, 180]
    assert s.materials["m"].front.shininess == 128


@pytest.mark.parametrize("value", [128.5, -0.1])
def test_shininess_range(value):
    with pytest.raises(st.GLStateError, match=r"materials\.m\.front\.shininess = .*must be in \[0, 128\] \(GL_INVALID_VALUE\)"):
        scene_from_dict(scene(materials={"m": {"front": {"shininess": value}}}))


def test_negative_and_large_colours_are_legal():
    s = scene_from_dict(scene(lights=[{"diffuse": [-1, 5, 0, 1]}], materials={"m": {"front": {"emission": [-2, 3, 0, 1]}}}))
    assert s.lights[0].light.diffuse == (-1, 5, 0, 1)
    assert s.materials["m"].front.emission == (-2, 3, 0, 1)


def test_more_than_eight_lights_needs_beyond_gl():
    nine = [{} for _ in range(9)]
    with pytest.raises(st.GLStateError, match=r"lights\[8\]\.index = 8: GL has lights 0\.\.7"):
        scene_from_dict(scene(lights=nine))
    s = scene_from_dict(scene(lights=nine, beyond_gl=True))
    assert len(s.lights) == 9 and s.lights[8].light.diffuse == (0, 0, 0, 1)


def test_duplicate_light_index():
    with pytest.raises(st.GLStateError, match=r"lights\[1\]\.index = 0: each GL light index may appear once"):
        scene_from_dict(scene(lights=[{"index": 0}, {"index": 0}]))


def test_enum_errors():
    with pytest.raises(st.GLStateError, match=r"shade_model = 'phong': must be one of 'smooth', 'flat' \(GL_INVALID_ENUM\)"):
        scene_from_dict(scene(shade_model="phong"))
    with pytest.raises(st.GLStateError, match=r"light_model\.color_control = 'x'"):
        scene_from_dict(scene(light_model={"color_control": "x"}))


def test_back_material_defaults_to_front_like_front_and_back():
    s = scene_from_dict(scene(materials={"m": {"front": {"diffuse": [0.1, 0.5, 0.8, 1.0]}}}))
    assert s.materials["m"].back.diffuse == (0.1, 0.5, 0.8, 1.0)


def test_color_material_tracking():
    cm = st.ColorMaterial(True, "front", "ambient_and_diffuse")
    assert cm.tracks("front", "ambient") and cm.tracks("front", "diffuse")
    assert not cm.tracks("front", "specular") and not cm.tracks("back", "diffuse")
    assert not st.ColorMaterial().tracks("front", "diffuse")  # disabled
    assert math.isclose(0.2, st.Material().ambient[0])
