"""Seams: edges that faces of different colours share, as a cube's edges (its vertices are
duplicated per face, each with its face's normal). A sample on such an edge shows whichever
face the rasteriser's tie rule picks (GL 2.1 §3.5.1 asks only that neighbours do not both take
it), so comparisons between rasterisers leave those pixels out (render.excluded, "face_seam").
"""
from __future__ import annotations

import numpy as np

from .raster import Fragments


def on_seams(colour: np.ndarray, tris: np.ndarray, clip: np.ndarray, frags: Fragments, near: float,
             same: float) -> np.ndarray:
    """(K,) bool: the fragment's sample lies within `near` (in barycentrics) of an edge of its
    triangle that another triangle shares (the same two clip-space points) with other colours
    at its ends: `colour` (N, C) per vertex, equal within `same`. Only edges between points
    that several vertices share can be such edges, so a mesh whose vertices are all distinct
    points (a smooth sphere's) costs one pass over its vertices."""
    out = np.zeros(len(frags.pixel), bool)
    if not len(tris) or not len(out):
        return out
    point, shared = _points(clip)
    if not shared.any():  # every vertex a point of its own: no edge is shared
        return out
    a = np.concatenate([tris[:, (i + 1) % 3] for i in range(3)])  # half-edge i of triangle t: row i T + t
    b = np.concatenate([tris[:, (i + 2) % 3] for i in range(3)])
    cand = np.flatnonzero(shared[a] & shared[b])
    if not len(cand):
        return out
    in_order = point[a] <= point[b]
    lo, hi = np.where(in_order, a, b)[cand], np.where(in_order, b, a)[cand]  # its ends, ordered by point
    key = point[lo] * (point.max() + 1) + point[hi]
    order = np.argsort(key, kind="stable")
    cand, key, lo, hi = cand[order], key[order], lo[order], hi[order]  # half-edges of one edge: runs
    starts = np.r_[True, key[1:] != key[:-1]]
    group = np.cumsum(starts) - 1
    first = np.flatnonzero(starts)[group]  # each half-edge's run's first
    differs = np.zeros(len(cand), bool)
    for end in (lo, hi):
        v = colour[end]
        differs |= (np.abs(v - v[first]) > same).any(axis=1)
    seam_edge = np.zeros(len(a), bool)
    seam_edge[cand] = (np.bincount(group, differs) > 0)[group]
    if seam_edge.any():
        for i in range(3):  # near the edge opposite corner i, and that edge a seam
            out |= (frags.bary[:, i] < near) & seam_edge[i * len(tris) + frags.tri]
    return out


def _points(clip: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per vertex, an id of its clip-space point (equal bits, equal id) and whether other
    vertices share it. The rows are hashed to 64 bits; a vertex alone in its bucket of the
    hash's top bits (4 buckets or more a vertex) shares no point and keeps its own index as id,
    so only the crowded ones are sorted (a seventh of a smooth mesh's vertices, not all). A
    hash collision, found by comparing each crowded row with one of its id's, falls back to
    sorting those rows themselves."""
    clip = np.ascontiguousarray(clip, dtype=np.float64)
    bits, h = clip.view(np.uint64), np.zeros(len(clip), np.uint64)
    for col in range(4):  # splitmix64's finaliser over the four coordinates' bits
        h ^= bits[:, col]
        h ^= h >> np.uint64(30)
        h *= np.uint64(0xBF58476D1CE4E5B9)
        h ^= h >> np.uint64(27)
        h *= np.uint64(0x94D049BB133111EB)
        h ^= h >> np.uint64(31)
    n = len(clip)
    top = min(max(4 * n, 1).bit_length(), 62)
    bucket = (h >> np.uint64(64 - top)).astype(np.intp)
    crowded = np.flatnonzero(np.bincount(bucket, minlength=1 << top)[bucket] > 1)
    point, shared = np.arange(n), np.zeros(n, bool)
    if len(crowded):
        _, sub, count = np.unique(h[crowded], return_inverse=True, return_counts=True)
        some = np.empty(len(count), np.intp)
        some[sub] = crowded  # a vertex of each id
        if not (clip[crowded] == clip[some[sub]]).all():
            _, sub, count = np.unique(clip[crowded].view(np.dtype((np.void, 32))).ravel(), return_inverse=True,
                                      return_counts=True)
        sub = sub.ravel()
        point[crowded] = n + sub  # past the lone vertices' own indices
        shared[crowded] = count[sub] > 1
    return point, shared
