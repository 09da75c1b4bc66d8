"""GL's matrix calls, checked against the closed forms in the GL 2.1 spec (§2.11.2) and GLU."""
import numpy as np
import pytest

from gl_lighting.core import transforms as tf
from gl_lighting.core.state import GLStateError


def test_steps_compose_like_the_matrix_stack():
    # glTranslatef(1,0,0); glRotatef(90,0,0,1): the rotation acts first on the geometry
    m = tf.steps_matrix("t", [{"translate": [1, 0, 0]}, {"rotate": [90, 0, 0, 1]}])
    assert np.allclose(m @ [1, 0, 0, 1], [1, 1, 0, 1])


def test_rotate_about_unnormalised_axis():
    m = tf.rotate(120, 1, 1, 1)  # a third of a turn about the diagonal cycles x -> y -> z
    assert np.allclose(m[:3, :3] @ [1, 0, 0], [0, 1, 0])


def test_look_at_from_plus_z_is_a_translation():
    m = tf.look_at([0, 0, 5], [0, 0, 0], [0, 1, 0])
    assert np.allclose(m, tf.translate(0, 0, -5))


def test_look_at_from_plus_x():
    m = tf.look_at([3, 0, 0], [0, 0, 0], [0, 1, 0])
    assert np.allclose(m @ [0, 0, 0, 1], [0, 0, -3, 1])  # the centre lies straight ahead (-z)
    assert np.allclose(m @ [3, 0, -1, 1], [1, 0, 0, 1])  # world -z is the eye's right


def test_ortho_closed_form():
    m = tf.ortho(-1.5, 1.5, -1, 1, -10, 10)
    assert np.allclose(np.diag(m), [2 / 3, 1, -0.1, 1])
    assert np.allclose(m @ [1.5, 1, -10, 1], [1, 1, 1, 1])


def test_perspective_closed_form():
    m = tf.perspective(90, 1, 1, 3)
    assert np.allclose(m, [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, -2, -3], [0, 0, -1, 0]])
    near = m @ [0, 0, -1, 1]
    assert np.isclose(near[2] / near[3], -1)


def test_frustum_equals_symmetric_perspective():
    assert np.allclose(tf.frustum(-1, 1, -1, 1, 1, 3), tf.perspective(90, 1, 1, 3))


@pytest.mark.parametrize("proj, rule", [
    ({"ortho": [1, 1, -1, 1, 0, 1]}, "left != right"),
    ({"frustum": [-1, 1, -1, 1, 0, 10]}, "near > 0"),
    ({"perspective": [180, 1, 1, 10]}, "fovy must be in"),
    ({"orthographic": [1]}, "unknown projection"),
])
def test_projection_errors(proj, rule):
    with pytest.raises(GLStateError, match=rule):
        tf.projection_matrix("projection", proj, 1.0)


def test_step_errors():
    with pytest.raises(GLStateError, match=r"view\[0\]\.rotate = \[30, 0, 0, 0\]: the rotation axis"):
        tf.steps_matrix("view", [{"rotate": [30, 0, 0, 0]}])
    with pytest.raises(GLStateError, match=r"view\[0\]\.look_at\.up"):
        tf.steps_matrix("view", [{"look_at": {"eye": [0, 0, 5], "center": [0, 0, 0], "up": [0, 0, 1]}}])
