"""Evaluators (GL 2.1 §5.1): glMap1/glMap2 Bézier maps, glMapGrid, glEvalCoord, glEvalPoint
and glEvalMesh, as GLU's NURBS and Bézier code emits them.

A map of order n over [u1, u2] is p(u) = Σ B_i^(n-1)(u') R_i with u' = (u - u1) / (u2 - u1)
and Bernstein polynomials B; a 2D map is the tensor product. With GL_AUTO_NORMAL and a
MAP2_VERTEX map, the normal is m = ∂p/∂u × ∂p/∂v normalised (for MAP2_VERTEX_4, the
derivatives of the homogeneous point are taken as Mesa does: ∂p/∂u·w − p·∂w/∂u, the same
direction as the derivative of p/w). EvalMesh2 in GL_FILL is a GL_QUAD_STRIP per grid row in
the spec, drawn by Mesa as a GL_TRIANGLE_STRIP (machine.Machine._glEvalMesh2).
Evaluated values are used for the vertex but do not change the current colour or normal.
"""
from __future__ import annotations

from dataclasses import dataclass
from math import comb

import numpy as np

SIZES = {"VERTEX_3": 3, "VERTEX_4": 4, "NORMAL": 3, "COLOR_4": 4, "INDEX": 1, "TEXTURE_COORD_1": 1,
         "TEXTURE_COORD_2": 2, "TEXTURE_COORD_3": 3, "TEXTURE_COORD_4": 4}


@dataclass
class Map:
    lo: tuple  # (u1,) or (u1, v1)
    hi: tuple
    points: np.ndarray  # (uorder, k) or (uorder, vorder, k)


def _bernstein(order: int, t) -> tuple[np.ndarray, np.ndarray]:
    """B_i^(order-1)(t) and its derivative for every t: two (len(t), order) arrays."""
    t = np.atleast_1d(np.asarray(t, dtype=float))[:, None]
    n = order - 1
    i = np.arange(order)[None, :]
    b = np.array([comb(n, k) for k in range(order)], dtype=float) * t ** i * (1 - t) ** (n - i)
    if n == 0:
        return b, np.zeros_like(b)
    k = np.arange(n)[None, :]
    lower = np.array([comb(n - 1, j) for j in range(n)], dtype=float) * t ** k * (1 - t) ** (n - 1 - k)
    d = np.zeros_like(b)
    d[:, :-1] -= n * lower
    d[:, 1:] += n * lower
    return b, d


def map_from_call(call) -> tuple[str, Map] | None:
    """(target, Map) of a glMap1f/d or glMap2f/d call, points unpacked with their strides."""
    a = list(call.args.values())
    target = a[0]
    kind = target.split("_", 2)[-1] if isinstance(target, str) else None
    if kind not in SIZES:
        return None
    k = SIZES[kind]
    if call.name.startswith("glMap1"):
        u1, u2, stride, order, pts = a[1:6]
        flat = np.asarray(pts, dtype=float)
        idx = np.arange(order)[:, None] * stride + np.arange(k)[None, :]
        return target, Map((float(u1),), (float(u2),), flat[idx])
    u1, u2, ustride, uorder, v1, v2, vstride, vorder, pts = a[1:10]
    flat = np.asarray(pts, dtype=float)
    idx = (np.arange(uorder)[:, None, None] * ustride + np.arange(vorder)[None, :, None] * vstride
           + np.arange(k)[None, None, :])
    return target, Map((float(u1), float(v1)), (float(u2), float(v2)), flat[idx])


def eval1(m: Map, u) -> np.ndarray:
    """(len(u), k) values of a 1D map."""
    b, _ = _bernstein(len(m.points), (np.atleast_1d(u) - m.lo[0]) / (m.hi[0] - m.lo[0]))
    return b @ m.points


def eval2(m: Map, u, v, derivatives: bool = False):
    """(len(u), k) values of a 2D map at the pairs (u[i], v[i]), and with `derivatives` the
    partial derivatives ∂p/∂u, ∂p/∂v."""
    du_len, dv_len = m.hi[0] - m.lo[0], m.hi[1] - m.lo[1]
    bu, du = _bernstein(m.points.shape[0], (np.atleast_1d(u) - m.lo[0]) / du_len)
    bv, dv = _bernstein(m.points.shape[1], (np.atleast_1d(v) - m.lo[1]) / dv_len)
    p = np.einsum("ni,nj,ijk->nk", bu, bv, m.points)
    if not derivatives:
        return p
    pu = np.einsum("ni,nj,ijk->nk", du, bv, m.points) / du_len
    pv = np.einsum("ni,nj,ijk->nk", bu, dv, m.points) / dv_len
    return p, pu, pv


def auto_normal(p: np.ndarray, pu: np.ndarray, pv: np.ndarray) -> np.ndarray:
    """(K, 3) unit normals m / |m|, m = ∂p/∂u × ∂p/∂v, for (K, 3) or (K, 4) points."""
    if p.shape[1] == 4:
        pu = pu[:, :3] * p[:, 3:] - p[:, :3] * pu[:, 3:]
        pv = pv[:, :3] * p[:, 3:] - p[:, :3] * pv[:, 3:]
    m = np.cross(pu[:, :3], pv[:, :3])
    n = np.linalg.norm(m, axis=1, keepdims=True)
    return np.divide(m, n, out=np.zeros_like(m), where=n > 0)


def grid_coord(grid: tuple, i: float, j: float | None = None) -> tuple:
    """glEvalPoint / EvalMesh: u = i·Δu + u1 (and v = j·Δv + v1) on the glMapGrid grid."""
    if j is None:
        n, u1, u2 = grid
        return (i * (u2 - u1) / n + u1,)
    un, u1, u2, vn, v1, v2 = grid
    return (i * (u2 - u1) / un + u1, j * (v2 - v1) / vn + v1)
