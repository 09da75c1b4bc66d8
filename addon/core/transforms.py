"""GL's matrix calls as float64 numpy 4x4 matrices (column vectors, M = M · T as glMultMatrix does).

A transform in a scene file is a list of steps, composed left to right exactly as the calls
would be issued on the modelview stack: [{"translate": ...}, {"rotate": ...}] is
glTranslate(...); glRotate(...), so the rotation acts on the geometry first.
"""
from __future__ import annotations

import math

import numpy as np

from .state import GLStateError, check_number, check_vector


def translate(x: float, y: float, z: float) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = (x, y, z)
    return m


def scale(x: float, y: float, z: float) -> np.ndarray:
    return np.diag([x, y, z, 1.0])


def rotate(angle_deg: float, x: float, y: float, z: float) -> np.ndarray:
    """glRotate: counter-clockwise by angle about the axis (x, y, z), normalised."""
    axis = np.array([x, y, z], dtype=float)
    axis /= np.linalg.norm(axis)
    x, y, z = axis
    c, s = math.cos(math.radians(angle_deg)), math.sin(math.radians(angle_deg))
    m = np.eye(4)
    m[:3, :3] = [
        [x * x * (1 - c) + c, x * y * (1 - c) - z * s, x * z * (1 - c) + y * s],
        [y * x * (1 - c) + z * s, y * y * (1 - c) + c, y * z * (1 - c) - x * s],
        [x * z * (1 - c) - y * s, y * z * (1 - c) + x * s, z * z * (1 - c) + c],
    ]
    return m


def look_at(eye, center, up) -> np.ndarray:
    """gluLookAt."""
    eye, center, up = (np.asarray(v, dtype=float) for v in (eye, center, up))
    f = center - eye
    f /= np.linalg.norm(f)
    s = np.cross(f, up)
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = s, u, -f
    return m @ translate(*(-eye))


def ortho(left, right, bottom, top, near, far) -> np.ndarray:
    m = np.eye(4)
    m[0, 0] = 2 / (right - left)
    m[1, 1] = 2 / (top - bottom)
    m[2, 2] = -2 / (far - near)
    m[:3, 3] = (-(right + left) / (right - left), -(top + bottom) / (top - bottom), -(far + near) / (far - near))
    return m


def frustum(left, right, bottom, top, near, far) -> np.ndarray:
    m = np.zeros((4, 4))
    m[0, 0] = 2 * near / (right - left)
    m[1, 1] = 2 * near / (top - bottom)
    m[0, 2] = (right + left) / (right - left)
    m[1, 2] = (top + bottom) / (top - bottom)
    m[2, 2] = -(far + near) / (far - near)
    m[2, 3] = -2 * far * near / (far - near)
    m[3, 2] = -1.0
    return m


def perspective(fovy_deg, aspect, near, far) -> np.ndarray:
    """gluPerspective."""
    f = 1.0 / math.tan(math.radians(fovy_deg) / 2)
    m = np.zeros((4, 4))
    m[0, 0] = f / aspect
    m[1, 1] = f
    m[2, 2] = (far + near) / (near - far)
    m[2, 3] = 2 * far * near / (near - far)
    m[3, 2] = -1.0
    return m


# --- parsing steps from scene-file dicts --------------------------------------------------------

def check_matrix(path: str, rows) -> np.ndarray:
    if not isinstance(rows, (list, tuple)) or len(rows) != 4:
        raise GLStateError(path, rows, "must be 4 rows of 4 numbers (row-major, column vectors)")
    m = np.array([check_vector(f"{path}[{i}]", r, 4) for i, r in enumerate(rows)])
    return m


def step_matrix(path: str, step) -> np.ndarray:
    if not isinstance(step, dict) or len(step) != 1:
        raise GLStateError(path, step, "a step is an object with one key: translate, rotate, scale, look_at or matrix")
    (kind, arg), = step.items()
    p = f"{path}.{kind}"
    if kind == "translate":
        return translate(*check_vector(p, arg, 3))
    if kind == "scale":
        return scale(*check_vector(p, arg, 3))
    if kind == "rotate":
        angle, *axis = check_vector(p, arg, 4)
        if not any(axis):
            raise GLStateError(p, arg, "the rotation axis [x, y, z] must not be zero")
        return rotate(angle, *axis)
    if kind == "look_at":
        if not isinstance(arg, dict) or set(arg) != {"eye", "center", "up"}:
            raise GLStateError(p, arg, "must be an object with exactly eye, center and up")
        eye, center, up = (np.array(check_vector(f"{p}.{k}", arg[k], 3)) for k in ("eye", "center", "up"))
        if np.allclose(eye, center):
            raise GLStateError(f"{p}.center", list(center), "must differ from eye")
        if np.linalg.norm(np.cross(center - eye, up)) == 0:
            raise GLStateError(f"{p}.up", list(up), "must not be parallel to the view direction")
        return look_at(eye, center, up)
    if kind == "matrix":
        return check_matrix(p, arg)
    raise GLStateError(path, kind, "unknown step; allowed: translate, rotate, scale, look_at, matrix")


def steps_matrix(path: str, steps) -> np.ndarray:
    if not isinstance(steps, list):
        raise GLStateError(path, steps, "must be a list of transform steps")
    m = np.eye(4)
    for i, step in enumerate(steps):
        with np.errstate(all="ignore"):  # overflow is refused below, with the path
            one = step_matrix(f"{path}[{i}]", step)
            if not np.isfinite(one).all():  # e.g. an axis so short its length underflows
                raise GLStateError(f"{path}[{i}]", step, "its matrix is not finite in float64 (a length too close to 0)")
            m = m @ one
        if not np.isfinite(m).all():
            raise GLStateError(path, steps, f"the product of its steps overflows float64 at step {i}; "
                                            "use smaller factors")
    return m


def _finite_projection(path: str, arg, m: np.ndarray) -> np.ndarray:
    if not np.isfinite(m).all():
        raise GLStateError(path, arg, "its matrix overflows float64 (planes too close together)")
    return m


def projection_matrix(path: str, proj, aspect_of_viewport: float) -> np.ndarray:
    if not isinstance(proj, dict) or len(proj) != 1:
        raise GLStateError(path, proj, "must be an object with one key: ortho, frustum, perspective or matrix")
    (kind, arg), = proj.items()
    p = f"{path}.{kind}"
    if kind in ("ortho", "frustum"):
        l, r, b, t, n, f = check_vector(p, arg, 6)
        if l == r or b == t or n == f:
            raise GLStateError(p, list(arg), "needs left != right, bottom != top, near != far (GL_INVALID_VALUE)")
        if kind == "frustum" and (n <= 0 or f <= 0):
            raise GLStateError(p, list(arg), "needs near > 0 and far > 0 (GL_INVALID_VALUE)")
        with np.errstate(over="ignore"):
            return _finite_projection(p, arg, (ortho if kind == "ortho" else frustum)(l, r, b, t, n, f))
    if kind == "perspective":
        if not isinstance(arg, list) or len(arg) != 4:
            raise GLStateError(p, arg, "must be [fovy, aspect or null for the viewport's, near, far]")
        fovy = check_number(f"{p}[0]", arg[0])
        aspect = aspect_of_viewport if arg[1] is None else check_number(f"{p}[1]", arg[1])
        near, far = check_number(f"{p}[2]", arg[2]), check_number(f"{p}[3]", arg[3])
        if not 0 < fovy < 180:
            raise GLStateError(f"{p}[0]", fovy, "fovy must be in (0, 180) degrees")
        if aspect <= 0:
            raise GLStateError(f"{p}[1]", aspect, "aspect must be > 0")
        if near <= 0 or far <= 0 or near == far:
            raise GLStateError(p, list(arg), "needs near > 0, far > 0 and near != far")
        return _finite_projection(p, arg, perspective(fovy, aspect, near, far))
    if kind == "matrix":
        return check_matrix(p, arg)
    raise GLStateError(path, kind, "unknown projection; allowed: ortho, frustum, perspective, matrix")
