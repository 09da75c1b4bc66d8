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


LENS = 50.0


def camera_params(scene: Scene) -> CameraParams:
    """Blender's viewplane (BKE_camera_params_compute_viewplane, Cycles' blender_camera_viewplane)
    with sensor_fit HORIZONTAL: width at distance 1 = sensor_width / lens (perspective) or
    ortho_scale; height = width · (H/W) · pixel_aspect_y / pixel_aspect_x; shifts in widths."""
    w, h = scene.viewport
    f = frustum_of(scene.projection_matrix())
    width, height = f.right - f.left, f.top - f.bottom
    ycor = (height * w) / (width * h)  # GL's pixels are not square when the frustum's aspect is not the viewport's
    aspect = (1.0, ycor) if ycor >= 1 else (1.0 / ycor, 1.0)
    if max(aspect) > 200:
        raise UnsupportedError("projection", [f.left, f.right, f.bottom, f.top],
                               f"stretches pixels by {max(aspect):.4g}; Blender's pixel aspect stops at 200 (unsupported)")
    offset = 0.0
    if f.ortho:
        if f.near < 1e-6:  # a Blender camera cannot see behind itself: step back
            offset = 1.0 - f.near
        return CameraParams(True, LENS, 36.0, width, (f.right + f.left) / (2 * width), (f.top + f.bottom) / (2 * width),
                            f.near + offset, f.far + offset, offset, (w, h), aspect)
    plane = width / f.near  # viewplane width at distance 1
    return CameraParams(False, LENS, LENS * plane, 0.0, (f.right + f.left) / (2 * width),
                        (f.top + f.bottom) / (2 * width), f.near, f.far, 0.0, (w, h), aspect)


@dataclass
class Placement:
    world_from_eye: np.ndarray  # 4×4 rigid
    view_is_rigid: bool

    def camera_matrix(self, eye_offset: float) -> np.ndarray:
        back = np.eye(4)
        back[2, 3] = eye_offset
        return self.world_from_eye @ back


def placement(scene: Scene) -> Placement:
    v = scene.view_matrix()
    if is_rigid(v):
        return Placement(rigid_inverse(v), True)
    return Placement(np.eye(4), False)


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


def light_placement(scene: Scene, pl: Placement, sl: SceneLight) -> LightPlacement:
    """A positional light sits at its w-divided position and looks along its spot direction
    (−Z), as Blender's spot lights do; a directional light's +Z points towards the light
    (GL's position w = 0 is the direction to the light) and its spot direction, which GL
    lets differ, is kept in its local frame."""
    e = ev.eye_light(sl.light, scene.light_modelview(sl))
    rot = pl.world_from_eye[:3, :3]
    pos = pl.world_from_eye @ e.position
    spot = rot @ e.spot_direction  # unit or zero
    m = np.eye(4)
    i = next(k for k, other in enumerate(scene.lights) if other is sl)
    lost = not np.any(pos[:3]) if e.directional else pos[3] == 0
    if lost and any(sl.light.position):  # the light was placed; its modelview (singular) lost it
        where = f"lights[{i}].transform" if sl.transform else ("view" if sl.specified_in != "eye" else None)
        if where is not None:
            raise UnsupportedError(where, sl.transform if sl.transform else scene.view,
                                   f"maps lights[{i}].position {list(sl.light.position)} to "
                                   f"{[float(v) for v in e.position]}: a singular modelview (unsupported)")
    if e.directional:
        if not np.any(pos[:3]):
            raise UnsupportedError(f"lights[{i}].position", list(sl.light.position),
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
    length = np.linalg.norm(n @ inv, axis=1, keepdims=True)
    return np.divide(n, length, out=np.zeros_like(n), where=length > 0)
