"""space_mapping.projection_camera (bpy-free): projections as a Blender camera plus an orthogonal
motion of the eye, against matrices worked out by hand from GL 2.1 §2.11 (clip coordinates P·e,
the volume −w ≤ x, y, z ≤ w, window x/w, y/w) and glFrustum/glOrtho's own definitions."""
import numpy as np
import pytest

from gl_lighting.blender.scene_io import space_mapping as sm
from gl_lighting.core import scene as sc, transforms as T

FRUSTUM = T.frustum(-0.3, 0.5, -0.2, 0.4, 1.0, 20.0)
MIRROR_X = np.diag([-1.0, 1.0, 1.0, 1.0])


def frustum_tuple(f):
    return (f.ortho, f.left, f.right, f.bottom, f.top, f.near, f.far)


def test_identity_is_an_ortho_box_seen_from_behind_its_near_plane():
    """P = I: z_ndc = z_eye, so the near plane (z_ndc = −1) is z_eye = −1 and the far plane
    z_eye = +1, and GL_LESS keeps the smallest z_eye: lines of sight run along +Z. The camera
    looks along +Z from z = −2 (its near plane 1 in front, its far plane 3), its image x is eye
    x, so its frame is (x, y, −z): a mirror, met by mirroring Blender's world."""
    pc = sm.projection_camera(np.eye(4))
    assert pc.general
    assert frustum_tuple(pc.frustum) == pytest.approx((True, -1, 1, -1, 1, 1, 3))
    assert pc.camera_from_eye == pytest.approx(np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, -1, -2], [0, 0, 0, 1]]))


def test_identity_camera_params_and_placement():
    s = sc.scene_from_dict({"format": "gl-lighting-scene", "version": 1, "viewport": [64, 64],
                            "projection": {"matrix": np.eye(4).tolist()}, "view": [],
                            "objects": [{"name": "s", "mesh": {"sphere": {"radius": 0.8, "slices": 8, "stacks": 6}}}]})
    cp = sm.camera_params(s)
    assert (cp.ortho, cp.ortho_scale, cp.shift_x, cp.shift_y, cp.clip_start, cp.clip_end) == \
        pytest.approx((True, 2.0, 0.0, 0.0, 1.0, 3.0))
    assert cp.eye_position == pytest.approx((0, 0, -2)) and cp.eye_axis == pytest.approx((0, 0, -1))
    pl = sm.placement(s)
    assert pl.mirrored and pl.world_from_eye == pytest.approx(MIRROR_X)
    # a half turn about y, at z = −2: a proper camera looking along world +Z
    assert pl.camera_matrix(cp) == pytest.approx(np.array([[-1, 0, 0, 0], [0, 1, 0, 0], [0, 0, -1, -2],
                                                           [0, 0, 0, 1]]))


def test_a_frustum_given_as_a_matrix_is_that_frustum():
    pc = sm.projection_camera(FRUSTUM)
    assert not pc.general
    assert frustum_tuple(pc.frustum) == pytest.approx((False, -0.3, 0.5, -0.2, 0.4, 1.0, 20.0))
    assert pc.camera_from_eye == pytest.approx(np.eye(4))


def test_a_positive_factor_changes_nothing():
    """Clip coordinates scaled by k > 0 give the same window coordinates and clip the same."""
    a, b = sm.projection_camera(FRUSTUM @ T.translate(0.4, -0.2, 0.5)), \
        sm.projection_camera(3.7 * (FRUSTUM @ T.translate(0.4, -0.2, 0.5)))
    assert frustum_tuple(a.frustum) == pytest.approx(frustum_tuple(b.frustum))
    assert a.camera_from_eye == pytest.approx(b.camera_from_eye)


def test_a_frustum_after_a_translation_is_a_camera_elsewhere():
    """P = F·T(t): the centre of projection is −t, the eye lies at t in the camera's frame."""
    pc = sm.projection_camera(FRUSTUM @ T.translate(0.4, -0.2, 0.5))
    assert frustum_tuple(pc.frustum) == pytest.approx((False, -0.3, 0.5, -0.2, 0.4, 1.0, 20.0))
    assert pc.camera_from_eye == pytest.approx(T.translate(0.4, -0.2, 0.5))


def test_a_rolled_projection_is_a_rolled_camera():
    """R_z(25°)·gluPerspective(40, 1, 1, 20) = gluPerspective·R_z(25°): its x, y block is f·I."""
    pc = sm.projection_camera(T.rotate(25.0, 0, 0, 1) @ T.perspective(40.0, 1.0, 1.0, 20.0))
    f = 1 / np.tan(np.radians(20.0))
    assert frustum_tuple(pc.frustum) == pytest.approx((False, -1 / f, 1 / f, -1 / f, 1 / f, 1.0, 20.0))
    assert pc.camera_from_eye == pytest.approx(T.rotate(25.0, 0, 0, 1))


def test_a_mirrored_frustum_is_a_mirrored_eye():
    """diag(−1, 1, 1, 1)·glFrustum(l, r, …): x_ndc = −(2n/(r−l)·x + (r+l)/(r−l)·z)/(−z), which is
    glFrustum(−r, −l, …) of X = −x: the camera frame mirrors eye x (det −1)."""
    pc = sm.projection_camera(MIRROR_X @ FRUSTUM)
    assert frustum_tuple(pc.frustum) == pytest.approx((False, -0.5, 0.3, -0.2, 0.4, 1.0, 20.0))
    assert pc.camera_from_eye == pytest.approx(MIRROR_X)


def test_an_ortho_box_behind_the_eye_after_a_rotation():
    """glOrtho(−2, 1.5, −1.2, 2, −5, 10)·R: the camera turned by R, stepped back 6 (near 1,
    far 16), as glOrtho alone is (1 − near)."""
    r = T.rotate(15.0, 1.0, 1.0, 0.0)
    pc = sm.projection_camera(T.ortho(-2.0, 1.5, -1.2, 2.0, -5.0, 10.0) @ r)
    assert frustum_tuple(pc.frustum) == pytest.approx((True, -2.0, 1.5, -1.2, 2.0, 1.0, 16.0))
    assert pc.camera_from_eye == pytest.approx(T.translate(0, 0, -6) @ r)


@pytest.mark.parametrize("seed", range(24))
def test_window_coordinates_and_depth_order_are_gls(seed):
    """For points inside GL's clip volume: the camera's window x, y equal P's, and its depth
    orders points along a line of sight as P's z_ndc does (GL_LESS). Mirrors in x, y or both."""
    rng = np.random.default_rng(seed)
    base = (T.ortho(-2, 1.5, -1, 2, rng.uniform(-5, 1), 10) if seed % 3 == 0
            else T.frustum(-0.4, 0.3, -0.2, 0.5, rng.uniform(0.5, 2), 30))
    flip = np.diag([(-1) ** seed, (-1) ** (seed // 2), 1, 1])
    p = rng.uniform(0.5, 3) * (flip @ base @ T.rotate(rng.uniform(-40, 40), *rng.normal(size=3))
                               @ T.translate(*rng.uniform(-1, 1, 3)))
    pc = sm.projection_camera(p)
    f = pc.frustum
    q = (T.ortho if f.ortho else T.frustum)(f.left, f.right, f.bottom, f.top, f.near, f.far) @ pc.camera_from_eye
    inv = np.linalg.inv(p)

    def eye(ndc):  # the eye point GL maps to these NDC, with clip w > 0
        e = (inv @ np.c_[ndc, np.ones(len(ndc))].T).T
        return e / e[:, 3:]

    ndc = rng.uniform(-1, 1, (500, 3))
    e = eye(ndc)
    assert ((p @ e.T).T[:, 3] > 0).all()
    got = (q @ e.T).T
    assert (got[:, 3] > 0).all() and (np.abs(got[:, 2] / got[:, 3]) <= 1 + 1e-9).all()
    assert got[:, :2] / got[:, 3:] == pytest.approx(ndc[:, :2], abs=1e-9)
    near, far = ndc.copy(), ndc.copy()  # along each line of sight z_ndc of both rises together
    near[:, 2], far[:, 2] = -0.5, 0.5
    zs = [(lambda c: c[:, 2] / c[:, 3])((q @ eye(pts).T).T) for pts in (near, far)]
    assert (zs[1] > zs[0]).all()


def test_an_infinite_far_plane():
    """glFrustum's limit f → ∞ (shadow volumes): z row (0, 0, −1, −2n), so z_ndc = 1 − 2n/d
    never reaches 1; the near plane stays at n, clip_end goes far (FAR_AT_INFINITY × n)."""
    m = T.frustum(-0.3, 0.5, -0.2, 0.4, 1.0, 20.0)
    m[2] = [0.0, 0.0, -1.0, -2.0]
    pc = sm.projection_camera(m)
    assert frustum_tuple(pc.frustum) == pytest.approx((False, -0.3, 0.5, -0.2, 0.4, 1.0, sm.FAR_AT_INFINITY))
    assert pc.camera_from_eye == pytest.approx(np.eye(4))


def test_minus_p_draws_nothing():
    """−glFrustum(…, n, f): w = z_eye, so only points behind the eye (z = d > 0) have w > 0, and
    there z_ndc = (f+n)/(f−n) + 2fn/((f−n)·d) > 1: beyond the far plane. −glOrtho: w = −1."""
    for m in (-FRUSTUM, -T.ortho(-1, 1, -1, 1, 1, 10)):
        with pytest.raises(sm.UnsupportedError, match="draws nothing"):
            sm.projection_camera(m)


REFUSED = {
    "far nearer than near": (T.frustum(-0.5, 0.5, -0.5, 0.5, 20.0, 1.0), "keeps the farthest"),
    "singular": (np.diag([1.0, 1.0, 0.0, 1.0]), "is singular"),
    "w <= 0": (np.diag([1.0, 1.0, 1.0, -1.0]), "draws nothing"),
    "before the near plane": (np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 2, -1], [0, 0, -1, 0]]), "draws nothing"),
    "parallel lines, varying w": (np.array([[0, 0, 0, 1.0], [0, 1, 0, 0], [0, 0, 1, 0], [1, 0, 0, 0]]),
                                  "parallel lines of sight"),
}


@pytest.mark.parametrize("name", list(REFUSED))
def test_what_no_camera_can_do_is_refused_with_the_reason(name):
    m, reason = REFUSED[name]
    with pytest.raises(sm.UnsupportedError, match=reason) as e:
        sm.projection_camera(m)
    assert e.value.path == "projection"


def test_oblique_planes_that_clip_nothing_hold_every_vertex():
    """A cabinet projection (x_ndc = x + z/2, z_ndc = −z/10): lines of sight along (−1/2, 0, 1)
    (a×b of its x and y rows), its near/far planes z = ±10 oblique to them. With every vertex
    inside (|z| < 10) GL clips nothing, so the camera's range only has to hold them: depths
    along the view v = (1/2, 0, −1)/|·| (z_ndc grows along it), plus and minus 1, stepped back
    so the near plane is at 1."""
    cab = np.array([[1.0, 0, 0.5, 0], [0, 1.0, 0, 0], [0, 0, -0.1, 0], [0, 0, 0, 1.0]])
    pts = np.array([[0.0, 0.0, -2.0], [1.0, 0.5, 3.0], [-1.0, 0.0, 0.0]])
    pc = sm.projection_camera(cab, points=pts)
    v = np.array([0.5, 0.0, -1.0]) / np.sqrt(1.25)
    d = pts @ v
    assert pc.frustum.ortho and pc.frustum.near == pytest.approx(1.0)
    assert pc.frustum.far - pc.frustum.near == pytest.approx(d.max() - d.min() + 2.0)
    assert pc.camera_from_eye[2, :3] == pytest.approx(-v)  # the camera's +Z is −v
    assert pc.clip_rows is None  # nothing to clip per point
    assert sm.projection_camera(cab, points=np.vstack([pts, [0.0, 0.0, -12.0]])).clip_rows is not None  # cut


def test_an_oblique_near_plane_that_cuts():
    """P = [[1, 0, 0, 0], [0, 1, 0, 0], [0.3, 0, −1.1, −2.1], [0, 0, −1, 0]]: a camera at the eye
    looking along −z (depth d = −z, x_ndc = x/d). Near (z = −w): 0.3·x + 2.1·d = 2.1, so along the
    image column u = x/d the near depth is 2.1/(2.1 + 0.3·u), least at u = 1: 0.875. Far (z = w):
    d·(0.1 + 0.3·u) = 2.1 never holds for u ≤ −1/3: the far plane is at infinity there."""
    p = np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0.3, 0, -1.1, -2.1], [0, 0, -1, 0.0]])
    pc = sm.projection_camera(p)
    assert not pc.frustum.ortho and pc.camera_from_eye == pytest.approx(np.eye(4))
    assert pc.frustum.near == pytest.approx(0.875)
    assert pc.frustum.far == pytest.approx(sm.FAR_AT_INFINITY * 0.875)
    assert (pc.frustum.left, pc.frustum.right) == pytest.approx((-0.875, 0.875))
    # the rows act on camera-frame points as P's z and w rows on eye points (up to one factor > 0)
    rng = np.random.default_rng(3)
    e = np.c_[rng.normal(size=(20, 3)), np.ones(20)]
    got = e @ np.linalg.inv(pc.camera_from_eye).T @ pc.clip_rows.T
    want = e @ p[[2, 3]].T
    factor = got[0, 1] / want[0, 1]
    assert factor > 0 and got == pytest.approx(factor * want)


def test_a_cabinet_that_cuts_holds_the_whole_view_volume():
    """Cabinet x_ndc = x + z/2, z_ndc = −0.2·z (near/far z = ∓5), view v = (1/2, 0, −1)/√1.25.
    GL's volume is |x + z/2| ≤ 1, |y| ≤ 1, |z| ≤ 5; its depth v·e = (u/2 − 1.25·z)/√1.25 with
    u = x + z/2 spans ±6.75/√1.25: the camera steps back to near 1, far 1 + 13.5/√1.25."""
    cab = np.array([[1.0, 0, 0.5, 0], [0, 1.0, 0, 0], [0, 0, -0.2, 0], [0, 0, 0, 1.0]])
    pc = sm.projection_camera(cab)
    assert pc.frustum.ortho and pc.clip_rows is not None
    assert pc.frustum.near == pytest.approx(1.0)
    assert pc.frustum.far == pytest.approx(1.0 + 13.5 / np.sqrt(1.25))


def _window(m, e):
    c = e @ m.T
    return c[:, :2] / c[:, 3:], c[:, 2] / c[:, 3]


@pytest.mark.parametrize("m, shear", [
    # glFrustum · (x += 0.3·y): k = F·SK has k01 = 0.3·k00, so H's shear is 0.3, the camera the eye's
    (FRUSTUM @ np.array([[1, 0.3, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]]), 0.3),
    # x row (1, 0.3, 0), y row (0, 1, 0): x_ndc = X + 0.3·Y with the camera's y along the y row
    (np.array([[1, 0.3, 0, 0], [0, 1, 0, 0], [0, 0, -0.2, 0], [0, 0, 0, 1.0]]), 0.3),
])
def test_a_skew_is_a_shear_after_a_skew_free_camera(m, shear):
    """A skew (image axes not perpendicular) is the skew-free box of the camera after a shear H
    (x += shear·y in the camera's frame): box · H · camera_from_eye has P's own window
    coordinates and depth for every point."""
    pc = sm.projection_camera(m)
    assert pc.shear == pytest.approx(shear)
    f = pc.frustum
    box = (T.ortho if f.ortho else T.frustum)(f.left, f.right, f.bottom, f.top, f.near, f.far)
    rebuilt = box @ sm.shear_matrix(pc.shear) @ pc.camera_from_eye
    rng = np.random.default_rng(7)
    e = np.c_[rng.uniform(-1, 1, (40, 2)), rng.uniform(-8, -2, 40), np.ones(40)]
    (xy_a, z_a), (xy_b, z_b) = _window(m, e), _window(rebuilt, e)
    assert xy_b == pytest.approx(xy_a, abs=1e-12)
    assert np.argsort(z_b).tolist() == np.argsort(z_a).tolist()  # GL_LESS keeps the same point


@pytest.mark.parametrize("m", [
    np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0.3, 0, -1.1, -2.1], [0, 0, -1, 0.0]]),
    np.array([[1, 0, 0.5, 0], [0, 1, 0, 0], [0, 0, -0.2, 0], [0, 0, 0, 1.0]]),
    np.array([[1.2, 0.1, 0.2, 0], [0, 0.9, -0.1, 0], [0.4, -0.3, -1.3, -1.0], [0.05, 0, -1, 0.1]]),
])
def test_the_camera_range_holds_everything_gl_keeps(m):
    """Every point GL keeps (−w ≤ x, y, z ≤ w, w > 0), found as P⁻¹ of NDC points, the cube's
    faces and corners included (w small on the far side of an unbounded volume), lies within
    the camera's clip range: nothing GL draws is cut by Blender's perpendicular planes."""
    pc = sm.projection_camera(m)
    assert pc.clip_rows is not None
    rng = np.random.default_rng(11)
    ndc = rng.uniform(-1, 1, (4000, 3))
    ndc[:1000, 2] = -1.0  # on the near plane
    ndc[1000:1500] = np.sign(ndc[1000:1500])  # the corners
    h = np.c_[ndc, np.ones(len(ndc))] @ np.linalg.inv(m).T
    kept = h[:, 3] > 0
    e = h[kept] / h[kept, 3:]
    cam = e @ (sm.shear_matrix(pc.shear) @ pc.camera_from_eye).T
    depth = -cam[:, 2]
    assert kept.sum() > 1000
    assert depth.min() >= pc.frustum.near * (1 - 1e-9) and depth.max() <= pc.frustum.far * (1 + 1e-9)
