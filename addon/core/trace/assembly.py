"""Primitives into triangles (GL 2.1 §2.6.1), each ordered so its provoking vertex is last.

Scene files draw GL_TRIANGLES, whose flat-shading colour is the last vertex's. GL's provoking
vertex (§2.14.7, Table 2.2) is vertex 3i for independent triangles, i+2 for strips and fans,
4i for quads, 2i+2 for quad strips and 1 for a polygon (one-based), so each triangle is
rotated (which keeps its winding) to end at that vertex.

How a quad is split is the implementation's choice (§2.6.1); smooth interpolation shows it.
Mesa (measured: tests/trace_programs/quad_splits.c) splits a GL_QUAD_STRIP quad along the
diagonal through its provoking vertex (v2i-v2i+3) always, and a GL_QUADS quad from v0 to v2
when drawn by glBegin/glEnd or glDrawArrays, but through its provoking vertex (v1-v3) when
drawn indexed (glDrawElements) or from a display list (`through_provoking`). A flat-shaded
quad has one colour, so it is always split through the provoking vertex, which the scene needs
last in both triangles.
"""
from __future__ import annotations

import numpy as np

TRIANGLE_MODES = ("GL_TRIANGLES", "GL_TRIANGLE_STRIP", "GL_TRIANGLE_FAN", "GL_QUADS", "GL_QUAD_STRIP", "GL_POLYGON")
LINE_MODES = ("GL_LINES", "GL_LINE_STRIP", "GL_LINE_LOOP")
POINT_MODES = ("GL_POINTS",)
MODES = TRIANGLE_MODES + LINE_MODES + POINT_MODES


def triangles(mode: str, n: int, through_provoking: bool = False) -> np.ndarray:
    """(T, 3) vertex numbers of the triangles `n` vertices of `mode` make; an incomplete last
    primitive makes nothing, as in GL."""
    if mode == "GL_TRIANGLES":
        k = n // 3
        return np.arange(3 * k, dtype=np.int64).reshape(k, 3)
    if mode == "GL_TRIANGLE_STRIP":
        i = np.arange(max(n - 2, 0))
        odd = i % 2 == 1
        return np.stack([np.where(odd, i + 1, i), np.where(odd, i, i + 1), i + 2], axis=1).astype(np.int64)
    if mode == "GL_TRIANGLE_FAN":
        i = np.arange(max(n - 2, 0))
        return np.stack([np.zeros_like(i), i + 1, i + 2], axis=1).astype(np.int64)
    if mode == "GL_QUADS":
        q = 4 * np.arange(n // 4)
        a, b, c, d = q, q + 1, q + 2, q + 3
        if through_provoking:  # the diagonal through the provoking vertex d, which ends both
            return np.stack([np.stack([a, b, d], 1), np.stack([b, c, d], 1)], 1).reshape(-1, 3).astype(np.int64)
        return np.stack([np.stack([a, b, c], 1), np.stack([a, c, d], 1)], 1).reshape(-1, 3).astype(np.int64)
    if mode == "GL_QUAD_STRIP":
        q = 2 * np.arange(max(n // 2 - 1, 0))
        a, b, c, d = q, q + 1, q + 3, q + 2  # the quad's boundary; c provokes
        return np.stack([np.stack([d, a, c], 1), np.stack([a, b, c], 1)], 1).reshape(-1, 3).astype(np.int64)
    if mode == "GL_POLYGON":
        i = np.arange(1, max(n - 1, 1))
        return np.stack([i, i + 1, np.zeros_like(i)], axis=1).astype(np.int64)
    return np.zeros((0, 3), dtype=np.int64)
