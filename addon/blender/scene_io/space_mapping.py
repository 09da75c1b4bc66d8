"""GL scene → Blender placement, as plain numpy (no bpy): camera parameters, the world frame,
light orientations, per-vertex normal weights. docs/blender-mapping.md explains the choices.

Frames. GL lights in eye space; Blender shades in its world space. Lighting only involves dot
products, lengths and the eye, so it is invariant under a rigid motion applied to everything
at once. When the viewing transform V is rigid, Blender's world is GL's world (the camera gets
V⁻¹, objects their modelling transforms, so the scene looks as the GL program set it up);
otherwise Blender's world is GL's eye space (camera at the origin, objects get the modelview).
A Blender camera's local frame is GL's eye frame: it looks along −Z with +Y up.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...core import evaluate as ev
from ...core.scene import Scene, SceneLight
from ...core.state import GLStateError

RIGID_TOL = 1e-9


class UnsupportedError(GLStateError):
    """A valid GL scene that the Blender mapping cannot reproduce (yet)."""


def is_rigid(m: np.ndarray, tol: float = RIGID_TOL) -> bool:
    m = np.asarray(m, dtype=float)
    r = m[:3, :3]
    return (np.allclose(m[3], [0, 0, 0, 1], atol=0) and np.abs(r.T @ r - np.eye(3)).max() < tol
            and np.linalg.det(r) > 0)


def rigid_inverse(m: np.ndarray) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = m[:3, :3].T
    out[:3, 3] = -m[:3, :3].T @ m[:3, 3]
    return out


@dataclass
class Frustum:
    ortho: bool
    left: float
    right: float
    bottom: float
    top: float
    near: float
    far: float


def frustum_of(proj: np.ndarray, path: str = "projection") -> Frustum:
    """Recover glFrustum/glOrtho parameters from a projection matrix; anything else is refused."""
    p = np.asarray(proj, dtype=float)
    scale = np.abs(p).max()
    tol = 1e-12 * max(scale, 1.0)

    def zero(*idx):
        return all(abs(p[i, j]) <= tol for i, j in idx)

    common = zero((0, 1), (1, 0), (2, 0), (2, 1))
    if common and zero((3, 0), (3, 1), (3, 3), (0, 3), (1, 3)) and abs(p[3, 2] + 1) <= tol:
        a, b = p[2, 2], p[2, 3]
        near, far = b / (a - 1), b / (a + 1)
        l, r = near * (p[0, 2] - 1) / p[0, 0], near * (p[0, 2] + 1) / p[0, 0]
        bt, t = near * (p[1, 2] - 1) / p[1, 1], near * (p[1, 2] + 1) / p[1, 1]
        f = Frustum(False, l, r, bt, t, near, far)
    elif common and zero((0, 2), (1, 2), (3, 0), (3, 1), (3, 2)) and abs(p[3, 3] - 1) <= tol:
        l, r = (-1 - p[0, 3]) / p[0, 0], (1 - p[0, 3]) / p[0, 0]
        bt, t = (-1 - p[1, 3]) / p[1, 1], (1 - p[1, 3]) / p[1, 1]
        near, far = (p[2, 3] + 1) / p[2, 2], (p[2, 3] - 1) / p[2, 2]
        f = Frustum(True, l, r, bt, t, near, far)
    else:
        raise UnsupportedError(path, "matrix", "is neither a glFrustum nor a glOrtho matrix; a Blender camera "
                                               "cannot reproduce it (unsupported)")
    if not (f.right > f.left and f.top > f.bottom):
        raise UnsupportedError(path, [f.left, f.right, f.bottom, f.top],
                               "mirrors the image (left > right or bottom > top); a Blender camera cannot (unsupported)")
    if not f.far > f.near or (not f.ortho and f.near <= 0):
        raise UnsupportedError(path, [f.near, f.far], "needs near < far (and near > 0 for a perspective) "
                                                      "to be a Blender camera's clipping range (unsupported)")
    return f


SKEW_TOL = 1e-9
FAR_AT_INFINITY = 1e12  # clip_end when GL's far plane is at or beyond infinity


@dataclass
class ProjectionCamera:
    """A projection as a Blender camera: `frustum` is the camera's own glFrustum/glOrtho in its
    local frame (looking along −Z, +Y up), `camera_from_eye` takes GL eye coordinates to that
    frame. Its 3×3 part is orthogonal; det −1 (a mirroring projection) is carried by mirroring
    Blender's world instead (Placement.mirrored), since a Blender camera cannot mirror."""
    frustum: Frustum
    camera_from_eye: np.ndarray
    general: bool  # not a plain glFrustum/glOrtho: the GL eye is not the camera's own (gl_eye_position/axis)
    # near/far planes oblique to the view that cut an object: P's z and w rows (2×4) in the camera's
    # frame; the trees make a shading point with |z| > w transparent (GL clipped it away)
    clip_rows: np.ndarray | None = None
    # a skew: the objects' geometry is sheared by x += shear·y in the camera's frame (H, shear_matrix)
    # after GL's lighting, which sees it unsheared; clip_rows then act on sheared points
    shear: float = 0.0


def shear_matrix(shear: float) -> np.ndarray:
    """H (4×4) in the camera's frame: x += shear·y. It fixes the camera's origin and z axis, so
    depths along each line of sight and the window's winding are kept."""
    h = np.eye(4)
    h[0, 1] = shear
    return h


def _clip_rows(p: np.ndarray, camera_from_eye: np.ndarray, shear: float = 0.0) -> np.ndarray:
    """P's z and w rows acting on camera-frame points: (z, w)_clip = rows · (H·camera_from_eye)⁻¹ · x."""
    return p[[2, 3]] @ np.linalg.inv(shear_matrix(shear) @ camera_from_eye)


def _rq(m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """m = U·Q with U upper triangular and Q orthogonal (by a QR of the flipped transpose)."""
    flip = np.flipud(np.eye(3))
    q, r = np.linalg.qr((flip @ m).T)
    return flip @ r.T @ flip, flip @ q.T


def _depths(path, pz: np.ndarray, axis: np.ndarray, beta: float, scale: float, perspective: bool,
            depths=lambda: None):
    """The camera depths d (along the view axis from the camera's origin) of GL's near (z_ndc = −1)
    and far (z_ndc = +1) planes (§2.11: clip volume −w ≤ z ≤ w). z_ndc along the axis is
    κ + β/(scale·d) (perspective) or κ·d + β (orthographic), with κ from the z row's component
    along the axis; Blender's clip_start/clip_end are planes perpendicular to it. Oblique planes
    clip nothing when every vertex lies inside them (`depths`: the vertices' camera depths, from
    `depths()`, None otherwise): the clip range then just holds them all. Oblique planes that cut
    an object give None: the caller holds GL's whole view volume in the range (_volume_depths)
    and the trees clip per shading point (ProjectionCamera.clip_rows)."""
    kappa = float(pz @ axis)
    if np.linalg.norm(pz - kappa * axis) > SKEW_TOL * max(np.linalg.norm(pz), 1.0):
        depths = depths()
        if depths is None:
            return None
        lo, hi = float(depths.min()), float(depths.max())
        return (0.5 * lo, 2.0 * hi) if perspective else (lo - 1.0, hi + 1.0)
    if perspective:  # z_ndc = κ − |β|/(scale·d) rises from −∞ at d = 0+ towards κ
        kappa /= scale
        if kappa <= -1:
            raise UnsupportedError(path, "matrix", "puts every point in front of the eye before its near plane "
                                                   "(z_ndc < −1 for all w > 0): GL draws nothing")
        near = abs(beta) / (scale * (kappa + 1))
        far = abs(beta) / (scale * (kappa - 1)) if kappa > 1 else FAR_AT_INFINITY * near
        return near, far
    return (-1 - beta) / kappa, (1 - beta) / kappa


_CORNERS = np.array([[x, y, z, 1.0] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])


def _volume_depths(path, p: np.ndarray, depth, scale: float, perspective: bool) -> tuple[float, float]:
    """The least and greatest camera depth of GL's whole view volume (§2.11: −w ≤ x, y, z ≤ w,
    w > 0), for near/far planes oblique to the view. Its points are P⁻¹·(x, y, z, 1)/h₃ over the
    NDC cube where h₃ (affine in x, y, z) is > 0, with w_clip = 1/h₃. A perspective depth is
    w_clip/|w row| = 1/(|w row|·h₃): least at the corner of greatest h₃ (always > 0: the near
    plane can always be placed so that nothing GL keeps is cut), unbounded when h₃ ≤ 0 somewhere
    on the cube; an orthographic depth is affine in x, y, z: both extremes at corners."""
    h = _CORNERS @ np.linalg.inv(p).T
    if perspective:
        top = float(h[:, 3].max())
        if top <= 0:
            raise UnsupportedError(path, "matrix", "leaves no point of the view volume with w > 0: GL draws nothing")
        near = 1.0 / (scale * top)
        low = float(h[:, 3].min())
        return near, (1.0 / (scale * low) if low > 0 else FAR_AT_INFINITY * near)
    d = np.array([depth(c[:3] / c[3]) for c in h])
    return float(d.min()), float(d.max())


class _lazy:
    """Eye points computed on first use (only oblique planes need them)."""

    def __init__(self, make):
        self.make, self.value = make, None

    def get(self) -> np.ndarray:
        if self.value is None:
            self.value = self.make()
        return self.value


def _points(points) -> np.ndarray:
    return points.get() if isinstance(points, _lazy) else points


def _inside(p: np.ndarray, points: np.ndarray | None) -> bool:
    """Every point (eye space, N×3) strictly inside GL's clip volume in z and w (§2.11): then GL
    clips no triangle against near or far (the volume is a convex cone in clip space)."""
    if isinstance(points, _lazy):
        points = points.get()
    if points is None or not len(points):
        return False
    if not np.isfinite(points).all():
        return False
    c = np.c_[points, np.ones(len(points))] @ p.T
    return bool(((c[:, 3] > 0) & (np.abs(c[:, 2]) < c[:, 3])).all())


def projection_camera(proj: np.ndarray, path: str = "projection",
                      points: np.ndarray | None = None) -> ProjectionCamera:
    """The Blender camera that draws what GL draws with the projection P (GL 2.1 §2.11: clip
    coordinates P·e, the volume −w ≤ x, y, z ≤ w with w > 0, window coordinates from x/w, y/w,
    attributes interpolated linearly in eye space, i.e. perspective-correct, §3.5.1 eq. 3.9).

    A glFrustum/glOrtho matrix is that camera itself (frustum_of). Any other P is decomposed:
    the eye-space points that land on one pixel form a line, and all those lines share one
    point, the centre c = P⁻¹·(0, 0, 1, 0) (x = y = w = 0 there): a finite centre is a
    perspective camera at c, a direction (w row (0, 0, 0, d), d > 0) an orthographic one. With
    the rows x, y, w of P (first three columns) written as U·Q (RQ: U upper triangular, Q
    orthogonal, signs so that U's diagonal is +, +, −), Q is the camera's orientation, and U
    is glFrustum's own x, y, w rows (focal lengths, centre shifts), after H when it has a skew. The
    depth z_ndc = z/w only has to order points along each line as GL_LESS does and put the
    near and far planes where GL clips.

    Near/far planes oblique to the view direction: when `points` (every vertex, in eye space, or
    a callable giving them) lie inside them GL clips nothing there, and the camera's range holds
    them; when they cut an object the range holds GL's whole view volume (_volume_depths) and
    clip_rows (P's z and w rows in the camera's frame) let the trees hide what GL clips away.

    A skew (U₀₁ ≠ 0, or orthographic x and y rows not perpendicular) is U = K'·H with K' the
    skew-free box (the camera) and H: x += shear·y in the camera's frame, which the trees apply
    to the objects' geometry after lighting (`shear`, nodegen/shear.py).

    What no Blender camera can do is refused with the reason: a depth that runs towards a
    perspective camera (GL keeps the farthest surface, a camera ray the nearest), a singular P
    (depth constant along lines of sight, or a collapsed image), and projections under which
    GL draws nothing.

    Lighting is untouched: it happens in eye space, and the camera only moves relative to it
    rigidly (camera_from_eye is orthogonal); the GL eye (the local viewer's position, the
    infinite viewer's +Z) is kept on the camera as gl_eye_position/gl_eye_axis for the rigs."""
    p = np.asarray(proj, dtype=float)
    try:
        with np.errstate(divide="ignore", invalid="ignore"):  # a singular matrix is refused below
            f = frustum_of(p, path)
        back = np.eye(4)
        if f.ortho and f.near < 1e-6:  # a Blender camera cannot see behind itself: step back
            offset = 1.0 - f.near
            back[2, 3] = -offset
            f = Frustum(True, f.left, f.right, f.bottom, f.top, f.near + offset, f.far + offset)
        return ProjectionCamera(f, back, False)
    except UnsupportedError:
        pass
    if not np.isfinite(p).all():
        raise UnsupportedError(path, "not finite", "the projection holds inf or NaN")
    p = p / np.abs(p).max()
    if callable(points):
        points = _lazy(points)
    if abs(np.linalg.det(p)) < 1e-12:
        raise UnsupportedError(path, "matrix", "is singular: GL's window depth is then constant along lines of "
                                               "sight (it keeps the first triangle drawn, a camera the nearest) or "
                                               "the image collapses to a line (unsupported)")
    pw, pz = p[3, :3], p[2, :3]
    if np.linalg.norm(pw) <= 1e-12:  # parallel projection: w = p33 everywhere
        if p[3, 3] <= 0:
            raise UnsupportedError(path, "matrix", "gives every point w <= 0 (its last row is (0, 0, 0, w <= 0)): "
                                                   "GL clips everything and draws nothing")
        p = p / p[3, 3]
        a, b = p[0, :3], p[1, :3]
        y_axis = b / np.linalg.norm(b)
        a_perp = a - (a @ y_axis) * y_axis  # a skew (x and y rows not perpendicular): x += shear·y
        shear = float(a @ y_axis) / np.linalg.norm(a_perp)
        if abs(a @ b) <= SKEW_TOL * np.linalg.norm(a) * np.linalg.norm(b):
            shear = 0.0
        ray = np.cross(a, b)
        view = ray * np.sign(p[2, :3] @ ray) / np.linalg.norm(ray)  # z_ndc grows along the view: GL_LESS
        rot = np.vstack([a_perp / np.linalg.norm(a_perp), y_axis, -view])
        planes = _depths(path, p[2, :3], view, p[2, 3], 1.0, False,
                         lambda: _points(points) @ view if _inside(p, points) else None)
        near, far = planes or _volume_depths(path, p, lambda e: float(e @ view), 1.0, False)
        back = near - 1.0 if near < 1e-6 else 0.0  # a Blender camera cannot see behind itself: step back
        origin = view * back
        near, far = near - back, far - back
        n = np.eye(4)
        n[:3, :3], n[:3, 3] = rot, -rot @ origin
        # x_ndc = a·e + p03 = |a|·(X_cam − (l + r)/2) with r − l = 2/|a|
        scales = [np.linalg.norm(a_perp), np.linalg.norm(b)]  # x_ndc = |a⊥|·(X + shear·Y) + a·origin + p03
        centre = [-(p[k, :3] @ origin + p[k, 3]) / scales[k] for k in (0, 1)]
        half = [1 / scales[0], 1 / scales[1]]
        f = Frustum(True, centre[0] - half[0], centre[0] + half[0], centre[1] - half[1], centre[1] + half[1],
                    near, far)
        return ProjectionCamera(f, n, True, None if planes else _clip_rows(p, n, shear), shear)
    m3, m = p[[0, 1, 3], :3], p[[0, 1, 3], 3]
    if abs(np.linalg.det(m3)) < 1e-12:
        raise UnsupportedError(path, "matrix", "has parallel lines of sight while w varies across them (its x, y "
                                               "and w rows share a null direction): neither a perspective nor an "
                                               "orthographic camera (unsupported)")
    centre = -np.linalg.solve(m3, m)  # x = y = w = 0 there
    beta = float(p[2, :3] @ centre + p[2, 3])  # z_clip at the centre; z_ndc = κ + β/(|pw|·d)
    if beta > 0:  # z_ndc = κ + β/(|pw|·d) falls from +∞ towards κ along each line
        kappa = float(pz @ pw) / float(pw @ pw)
        if kappa >= 1:
            raise UnsupportedError(path, "matrix", "puts every point in front of the eye beyond its far plane "
                                                   "(z_ndc > 1 for all w > 0): GL draws nothing")
        raise UnsupportedError(path, "matrix", "has its depth running towards the centre of projection (far "
                                               "plane nearer than the near one): GL_LESS keeps the farthest "
                                               "surface, a camera ray sees the nearest (unsupported)")
    u, q = _rq(m3)
    d = np.diag(np.sign([u[0, 0], u[1, 1], -u[2, 2]]))
    u, q = u @ d, d @ q
    k = u / -u[2, 2]  # glFrustum's rows: [[2n/(r−l), 0, (r+l)/(r−l)], [0, 2n/(t−b), (t+b)/(t−b)], [0, 0, −1]]
    # a skew k01: k = K'·H with K' skew-free and H: x += (k01/k00)·y in the camera's frame
    shear = float(k[0, 1] / k[0, 0]) if abs(k[0, 1]) > SKEW_TOL * max(k[0, 0], k[1, 1]) else 0.0
    view = pw / np.linalg.norm(pw)  # w grows along the view
    planes = _depths(path, pz, view, beta, np.linalg.norm(pw), True,
                     lambda: (_points(points) - centre) @ view if _inside(p, points) else None)
    near, far = planes or _volume_depths(path, p, None, float(np.linalg.norm(pw)), True)
    n = np.eye(4)
    n[:3, :3], n[:3, 3] = q, -q @ centre
    f = Frustum(False, near * (k[0, 2] - 1) / k[0, 0], near * (k[0, 2] + 1) / k[0, 0],
                near * (k[1, 2] - 1) / k[1, 1], near * (k[1, 2] + 1) / k[1, 1], near, far)
    return ProjectionCamera(f, n, True, None if planes else _clip_rows(p, n, shear), shear)


@dataclass
class CameraParams:
    ortho: bool
    lens: float  # mm, with sensor_fit HORIZONTAL
    sensor_width: float
    ortho_scale: float
    shift_x: float  # in units of the image width (Blender's convention with a horizontal fit)
    shift_y: float
    clip_start: float
    clip_end: float
    eye_offset: float  # the camera sits this far behind the GL eye (along the eye's +Z)
    resolution: tuple[int, int]
    pixel_aspect: tuple[float, float]
    # GL eye coordinates -> the camera's local frame (4 rows); orthogonal, det −1 when mirrored
    camera_from_eye: tuple = ((1.0, 0.0, 0.0, 0.0), (0.0, 1.0, 0.0, 0.0), (0.0, 0.0, 1.0, 0.0), (0.0, 0.0, 0.0, 1.0))
    general: bool = False  # the GL eye is stored on the camera (eye_position, eye_axis)
    # P's z and w rows in the camera's frame when oblique near/far planes cut an object (gl_clip_z/w)
    clip_rows: tuple | None = None
    shear: float = 0.0  # a skew: x += shear·y in the camera's frame, applied to the objects' geometry (gl_shear)

    @property
    def eye_position(self) -> tuple[float, float, float]:
        """The GL eye (eye space's origin) in the camera's local frame."""
        return tuple(float(v) for v in np.array(self.camera_from_eye)[:3, 3])

    @property
    def eye_axis(self) -> tuple[float, float, float]:
        """GL eye space's +Z (the infinite viewer) in the camera's local frame."""
        return tuple(float(v) for v in np.array(self.camera_from_eye)[:3, 2])


LENS = 50.0


def eye_points(scene: Scene) -> np.ndarray:
    """Every vertex of the scene's objects in eye space (N×3), for oblique clip planes."""
    parts = [np.zeros((0, 3))]
    for obj in scene.objects:
        mv = scene.object_modelview(obj)
        pos = np.asarray(obj.mesh().positions, dtype=float)
        h = np.c_[pos, np.ones(len(pos))] @ mv.T
        with np.errstate(all="ignore"):  # a projective modelview is refused with its path elsewhere
            parts.append(h[:, :3] / h[:, 3:])
    return np.vstack(parts)


def camera_params(scene: Scene) -> CameraParams:
    """Blender's viewplane (BKE_camera_params_compute_viewplane, Cycles' blender_camera_viewplane)
    with sensor_fit HORIZONTAL: width at distance 1 = sensor_width / lens (perspective) or
    ortho_scale; height = width · (H/W) · pixel_aspect_y / pixel_aspect_x; shifts in widths.
    The frustum is projection_camera's, in the camera's own frame."""
    w, h = scene.viewport
    pc = projection_camera(scene.projection_matrix(), points=lambda: eye_points(scene))
    f = pc.frustum
    width, height = f.right - f.left, f.top - f.bottom
    ycor = (height * w) / (width * h)  # GL's pixels are not square when the frustum's aspect is not the viewport's
    aspect = (1.0, ycor) if ycor >= 1 else (1.0 / ycor, 1.0)
    if max(aspect) > 200:
        raise UnsupportedError("projection", [f.left, f.right, f.bottom, f.top],
                               f"stretches pixels by {max(aspect):.4g}; Blender's pixel aspect stops at 200 (unsupported)")
    n = tuple(tuple(float(v) for v in row) for row in pc.camera_from_eye)
    offset = 0.0 if pc.general else -float(pc.camera_from_eye[2, 3])
    shift = ((f.right + f.left) / (2 * width), (f.top + f.bottom) / (2 * width))
    rows = None if pc.clip_rows is None else tuple(tuple(float(v) for v in row) for row in pc.clip_rows)
    if f.ortho:
        return CameraParams(True, LENS, 36.0, width, *shift, f.near, f.far, offset, (w, h), aspect, n, pc.general,
                            rows, pc.shear)
    plane = width / f.near  # viewplane width at distance 1
    return CameraParams(False, LENS, LENS * plane, 0.0, *shift, f.near, f.far, 0.0, (w, h), aspect, n, pc.general,
                        rows, pc.shear)


MIRROR_X = np.diag([-1.0, 1.0, 1.0, 1.0])


@dataclass
class Placement:
    world_from_eye: np.ndarray  # 4×4 orthogonal: rigid, times MIRROR_X when mirrored
    view_is_rigid: bool
    mirrored: bool = False  # the projection mirrors the image: Blender's world is GL's, mirrored in eye x

    def camera_matrix(self, cp: CameraParams) -> np.ndarray:
        """The camera's matrix_world: world_from_eye · eye_from_camera, a rotation and translation
        (a mirroring camera_from_eye meets the mirrored world: the product is proper)."""
        n = np.array(cp.camera_from_eye)
        inv = np.eye(4)
        inv[:3, :3] = n[:3, :3].T
        inv[:3, 3] = -n[:3, :3].T @ n[:3, 3]
        return self.world_from_eye @ inv


def placement(scene: Scene) -> Placement:
    """Blender's world frame: GL's world when the view is rigid, else eye space; mirrored in eye x
    when the projection mirrors the image (GL's window winding then flips, GL 2.1 §2.14.1 eq.
    2.6), so that Cycles' Backfacing, corrected by det(M) < 0 as the trees do, is GL's facing and
    lighting (dot products and lengths only) is unchanged."""
    v = scene.view_matrix()
    try:
        pc = projection_camera(scene.projection_matrix(), points=lambda: eye_points(scene))
        mirrored = bool(np.linalg.det(pc.camera_from_eye[:3, :3]) < 0)
    except UnsupportedError:  # camera_params says why
        mirrored = False
    base = (rigid_inverse(v), True) if is_rigid(v) else (np.eye(4), False)
    return Placement(base[0] @ MIRROR_X if mirrored else base[0], base[1], mirrored)


def object_matrix(scene: Scene, pl: Placement, obj) -> np.ndarray:
    """The Blender matrix_world of a scene object: its modelling transform when the view is
    rigid, else its whole modelview (Blender world = eye space)."""
    mv = scene.object_modelview(obj)
    path = f"objects[{obj.name}].transform"
    if not np.isfinite(mv).all():  # the loader refuses these; a hand-built Scene may still hold one
        raise UnsupportedError(path, "not finite", "the modelview holds inf or NaN")
    if not pl.view_is_rigid and abs(np.linalg.det(scene.view_matrix()[:3, :3])) < 1e-300:
        raise UnsupportedError("view", scene.view, "is singular: Blender cannot shade through a modelview with "
                                                   "no inverse (unsupported)")
    if not np.allclose(mv[3], [0, 0, 0, 1], atol=0):
        raise UnsupportedError(path, "projective", "a modelview with a projective last row cannot be a Blender "
                                                   "object transform (unsupported)")
    m = pl.world_from_eye @ mv
    if abs(np.linalg.det(m[:3, :3])) < 1e-300:
        raise UnsupportedError(path, "singular", "a singular modelview has no normal transform; Blender cannot "
                                                 "shade it (unsupported)")
    return m


def frame_with_z(z: np.ndarray) -> np.ndarray:
    """A rotation whose third column is the unit vector z."""
    z = np.asarray(z, dtype=float)
    z = z / np.linalg.norm(z)
    helper = np.array([0.0, 1.0, 0.0]) if abs(z[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return np.column_stack([x, y, z])


@dataclass
class LightPlacement:
    matrix_world: np.ndarray  # 4×4, rotation + translation
    directional: bool
    spot_direction_local: tuple[float, float, float]


def light_placement(scene: Scene, pl: Placement, sl: SceneLight, path: str | None = None) -> LightPlacement:
    """A positional light sits at its w-divided position and looks along its spot direction
    (−Z), as Blender's spot lights do; a directional light's +Z points towards the light
    (GL's position w = 0 is the direction to the light) and its spot direction, which GL
    lets differ, is kept in its local frame."""
    e = ev.eye_light(sl.light, scene.light_modelview(sl))
    rot = pl.world_from_eye[:3, :3]
    pos = pl.world_from_eye @ e.position
    spot = rot @ e.spot_direction  # unit or zero
    m = np.eye(4)
    if path is None:  # a light of the top level; else a light of one draw (path: where it is given)
        path = f"lights[{next(k for k, other in enumerate(scene.lights) if other is sl)}]"
    lost = not np.any(pos[:3]) if e.directional else pos[3] == 0
    if lost and any(sl.light.position):  # the light was placed; its modelview (singular) lost it
        where = f"{path}.transform" if sl.transform else ("view" if sl.specified_in != "eye" else None)
        if where is not None:
            raise UnsupportedError(where, sl.transform if sl.transform else scene.view,
                                   f"maps {path}.position {list(sl.light.position)} to "
                                   f"{[float(v) for v in e.position]}: a singular modelview (unsupported)")
    if e.directional:
        if not np.any(pos[:3]):
            raise UnsupportedError(f"{path}.position", list(sl.light.position),
                                   "a directional light needs a direction; (0, 0, 0, 0) has none (unsupported)")
        m[:3, :3] = frame_with_z(pos[:3])
    else:
        m[:3, 3] = pos[:3] / pos[3]
        if np.any(spot):
            m[:3, :3] = frame_with_z(-spot)
    local = m[:3, :3].T @ spot
    if not e.directional and np.any(spot):
        local = np.array([0.0, 0.0, -1.0])
    local[np.abs(local) < 1e-15] = 0.0
    return LightPlacement(m, e.directional, tuple(float(v) for v in local))


def unit_normal_weights(normals: np.ndarray, matrix_world: np.ndarray) -> np.ndarray:
    """n / |n · M⁻¹| per vertex (0 for zero): GL_NORMALIZE's per-vertex step, folded into the
    object-space normal so that the tree's n · M⁻¹ of the interpolated value is the
    interpolation of unit eye normals, as the reference's per-pixel mode does. Rigid motions of
    the object leave the weights unchanged; they are baked against its scale and shear."""
    inv = np.linalg.inv(np.asarray(matrix_world, dtype=float))[:3, :3]
    n = np.asarray(normals, dtype=float)
    out = n @ inv  # the result is written over it: a million rows' fresh array is 24 MB of page faults
    length = row_lengths(out)
    if np.all(length > 0):
        return np.divide(n, length, out=out)
    out[...] = 0.0
    return np.divide(n, length, out=out, where=length > 0)


def row_lengths(v: np.ndarray) -> np.ndarray:
    """(N, 1) Euclidean length of each row of an (N, 3) array: one pass over it (np.linalg.norm
    squares into a temporary first; a fourth of the time for a million rows)."""
    return np.sqrt(np.einsum("ij,ij->i", v, v))[:, None]
