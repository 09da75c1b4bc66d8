"""A reference triangle rasteriser that follows OpenGL 2.1's rules (§2.11-2.12, §3.5-3.6).

Viewport (0, 0, width, height), depth range [0, 1], samples at pixel centres, GL_LESS
depth test against a buffer cleared to 1.0, no face culling.  Everything is vectorised
over (triangle, pixel) candidate pairs; only the few triangles crossing the near/far
planes go through a Python loop (for clipping).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# Candidate (triangle, pixel) pairs evaluated at once.  Bounds the temporaries to ~100 MB
# whatever the triangle sizes (memory then grows only with the surviving fragments), and
# keeps them closer to cache: 1M is faster than 4M.
CHUNK = 1 << 20

# Homogeneous clip planes: near (z >= -w), far (z <= w) and w > 0.  The last is implied by
# the first two except at w = z = 0, where the perspective divide would blow up.
_W_EPS = 1e-12


def _plane_distances(v: np.ndarray) -> np.ndarray:
    """(..., 4) clip coords -> (..., 3) signed distances, inside when >= 0."""
    z, w = v[..., 2], v[..., 3]
    return np.stack([w + z, w - z, w - _W_EPS], axis=-1)


@dataclass
class Fragments:
    """The fragments that survived the depth test, one per covered pixel, sorted by pixel."""
    pixel: np.ndarray   # (K,) int64 flat index row * width + col, row 0 = top of the image
    tri: np.ndarray     # (K,) int64 index into the `tris` passed to rasterize
    bary: np.ndarray    # (K, 3) perspective-correct barycentrics w.r.t. that triangle
    front: np.ndarray   # (K,) bool, counter-clockwise in window space
    depth: np.ndarray   # (K,) window-space depth in [0, 1)
    width: int
    height: int

    def coverage(self) -> np.ndarray:
        mask = np.zeros(self.width * self.height, dtype=bool)
        mask[self.pixel] = True
        return mask.reshape(self.height, self.width)


def _cut(p: np.ndarray, q: np.ndarray, dp: float, dq: float) -> np.ndarray:
    # Always interpolate from the same endpoint so that an edge shared by two triangles is
    # cut at bit-identical points and the clipped pieces still meet without cracks.
    if tuple(q[:4]) < tuple(p[:4]):
        p, q, dp, dq = q, p, dq, dp
    return p + (dp / (dp - dq)) * (q - p)


def _clip_triangle(v: np.ndarray) -> list[np.ndarray]:
    """Sutherland-Hodgman against near, far and w > 0; returns (3, 7) pieces of
    clip xyzw + barycentrics w.r.t. the original vertices (linear in clip space)."""
    poly = list(np.hstack([v, np.eye(3)]))
    for plane in range(3):
        out = []
        for k, p in enumerate(poly):
            q = poly[(k + 1) % len(poly)]
            dp, dq = _plane_distances(p)[plane], _plane_distances(q)[plane]
            if dp >= 0:
                out.append(p)
            if (dp >= 0) != (dq >= 0):
                out.append(_cut(p, q, dp, dq))
        poly = out
        if len(poly) < 3:
            return []
    return [np.stack([poly[0], poly[i], poly[i + 1]]) for i in range(1, len(poly) - 1)]


def _primitives(clip: np.ndarray, tris: np.ndarray):
    """Cull and clip.  Returns (M,3,4) clip coords, (M,) source triangle ids, and for the
    clipped pieces - which come last, after the `n_simple` untouched triangles - their
    (3,3) barycentrics w.r.t. the source triangle."""
    v = clip[tris]
    # (Explicit per-vertex ops: numpy's reductions over length-3 axes are slow.)
    def all3(m):
        return m[:, 0] & m[:, 1] & m[:, 2]
    x, y, w = v[..., 0], v[..., 1], v[..., 3]
    dropped = all3(x > w) | all3(x < -w) | all3(y > w) | all3(y < -w)
    inside = _plane_distances(v) >= 0                           # (T, vertex, plane)
    for plane in range(3):
        dropped |= all3(~inside[..., plane])
    simple = ~dropped & all3(inside[..., 0] & inside[..., 1] & inside[..., 2])
    verts, src, maps = [v[simple]], [np.flatnonzero(simple)], [np.zeros((0, 3, 3))]
    for t in np.flatnonzero(~dropped & ~simple):
        pieces = _clip_triangle(v[t])
        if pieces:
            pieces = np.stack(pieces)
            verts.append(pieces[..., :4])
            maps.append(pieces[..., 4:])
            src.append(np.full(len(pieces), t))
    return np.concatenate(verts), np.concatenate(src).astype(np.int64), np.concatenate(maps), \
        int(simple.sum())


def _groups(sizes: np.ndarray, limit: int):
    """Split consecutive units into runs of at most ~limit total size (plus one unit)."""
    starts = np.cumsum(sizes) - sizes
    cuts = np.flatnonzero(np.diff(starts // limit)) + 1
    bounds = np.concatenate([[0], cuts, [len(sizes)]])
    return zip(bounds[:-1], bounds[1:])


def _offsets(counts: np.ndarray) -> np.ndarray:
    """0-based position of every item within its unit, for units of the given sizes."""
    return np.arange(int(counts.sum())) - np.repeat(np.cumsum(counts) - counts, counts)


def rasterize(clip: np.ndarray, tris: np.ndarray, width: int, height: int) -> Fragments:
    clip = np.asarray(clip, dtype=np.float64).reshape(-1, 4)
    tris = np.asarray(tris, dtype=np.int64).reshape(-1, 3)
    v, src, maps, n_simple = _primitives(clip, tris)

    inv_w = 1.0 / v[..., 3]
    wx = (v[..., 0] * inv_w + 1.0) * 0.5 * width
    wy = (v[..., 1] * inv_w + 1.0) * 0.5 * height
    wz = (v[..., 2] * inv_w + 1.0) * 0.5

    # Edge i is opposite vertex i.  Its coefficients are computed from the lexicographically
    # smaller endpoint, so an edge shared by two triangles gets bit-identical coefficients up
    # to sign, and samples on it are classified exactly oppositely (no cracks, no double hits).
    ax, ay, bx, by = wx[:, [1, 2, 0]], wy[:, [1, 2, 0]], wx[:, [2, 0, 1]], wy[:, [2, 0, 1]]
    swap = (ax > bx) | ((ax == bx) & (ay > by))
    x0, y0 = np.where(swap, bx, ax), np.where(swap, by, ay)
    dx, dy = np.where(swap, ax, bx) - x0, np.where(swap, ay, by) - y0
    flip = np.where(swap, -1.0, 1.0)
    area2 = flip[:, 0] * (dx[:, 0] * (wy[:, 0] - y0[:, 0]) - dy[:, 0] * (wx[:, 0] - x0[:, 0]))
    ok = np.isfinite(area2) & (area2 != 0)                      # degenerate: no fragments
    sgn = flip * np.sign(area2)[:, None]
    # E_i(p) = A p.x + (B p.y + C), positive inside whatever the winding.
    A, B, C = -sgn * dy, sgn * dx, sgn * (dy * x0 - dx * y0)
    # Samples exactly on an edge count when the inward normal (A, B) points right, or
    # straight down: i.e. sample at p + (eps, -eps^2).  Neighbours across an edge have
    # opposite normals, so exactly one of them takes the sample (shared vertices included).
    tie = (A > 0) | ((A == 0) & (B < 0))
    # Depth is linear in window space (GL 2.1 eq. 3.7): z = Gx p.x + Gy p.y + G0.  Written
    # relative to z0 so a constant-depth triangle gives exactly z0 everywhere (exact ties).
    with np.errstate(divide="ignore", invalid="ignore"):
        dz = (wz[:, 1:] - wz[:, :1]) / np.abs(area2)[:, None]
        Gx, Gy = (dz * A[:, 1:]).sum(1), (dz * B[:, 1:]).sum(1)
        G0 = wz[:, 0] + (dz * C[:, 1:]).sum(1)
    A, B, C, tie = A.T.copy(), B.T.copy(), C.T.copy(), tie.T.copy()   # (3, M) rows
    absB, absC = np.abs(B), np.abs(C)

    # Pixel-centre bounding boxes clamped to the viewport (all the x/y clipping needed).
    c0 = np.clip(np.ceil(wx.min(1) - 0.5), 0, width)
    c1 = np.clip(np.floor(wx.max(1) - 0.5), -1, width - 1)
    r0 = np.clip(np.ceil(wy.min(1) - 0.5), 0, height)
    r1 = np.clip(np.floor(wy.max(1) - 0.5), -1, height - 1)
    nrow = np.where(ok & (c1 >= c0), np.maximum(r1 - r0 + 1, 0), 0).astype(np.int64)

    zbuf = np.ones(width * height)                              # glClearDepth(1.0)
    parts = []
    for ta, tb in _groups(nrow, CHUNK // 8):
        # One item per (triangle, row), ...
        tr = np.repeat(np.arange(ta, tb), nrow[ta:tb])
        row = r0[tr] + _offsets(nrow[ta:tb])
        y = row + 0.5
        # ... spanning the columns the edges allow, widened by a bound on the rounding error
        # so no sample is lost; the exact edge test below has the final word.
        lo, hi = c0[tr], c1[tr]
        a, bc, tie_r = [], [], []
        for i in range(3):
            a.append(A[i][tr])
            bc.append(B[i][tr] * y + C[i][tr])
            tie_r.append(tie[i][tr])
            with np.errstate(divide="ignore", invalid="ignore"):
                xb = -bc[i] / a[i]
                # Rounding in xb and in E is ~1e-16 (|A x| + |B y| + |C|) / |A|; allow 1e7x.
                slack = 1e-9 * ((absB[i][tr] * y + absC[i][tr]) / np.abs(a[i]) + width + 2)
                lo = np.where(a[i] > 0, np.maximum(lo, np.ceil(xb - slack - 0.5)), lo)
                hi = np.where(a[i] < 0, np.minimum(hi, np.floor(xb + slack - 0.5)), hi)
        ncol = np.maximum(hi - lo + 1, 0).astype(np.int64)
        base = (height - 1 - row.astype(np.int64)) * width + lo.astype(np.int64)
        z_row = G0[tr] + Gy[tr] * y

        for ra, rb in _groups(ncol, CHUNK):
            n = ncol[ra:rb]
            k = _offsets(n)
            px = np.repeat(lo[ra:rb] + 0.5, n) + k
            covered = np.ones(len(k), dtype=bool)
            edges = []
            for i in range(3):
                ei = np.repeat(a[i][ra:rb], n) * px + np.repeat(bc[i][ra:rb], n)
                covered &= (ei > 0) | ((ei == 0) & np.repeat(tie_r[i][ra:rb], n))
                edges.append(ei)
            c = np.flatnonzero(covered)
            t = np.repeat(tr[ra:rb], n)[c]
            px = px[c]
            depth = np.maximum(np.repeat(z_row[ra:rb], n)[c] + Gx[t] * px, 0.0)
            pix = np.repeat(base[ra:rb], n)[c] + k[c]
            # GL_LESS against the buffer; losers seen so far are dropped now to bound memory.
            np.minimum.at(zbuf, pix, depth)
            keep = (depth < 1.0) & (depth == zbuf[pix])
            parts.append((pix[keep], depth[keep], t[keep]) + tuple(ei[c[keep]] for ei in edges))
    if not parts:
        parts = [(np.zeros(0, np.int64), np.zeros(0), np.zeros(0, np.int64)) + (np.zeros(0),) * 3]
    pix, depth, t, e0, e1, e2 = (np.concatenate(p) for p in zip(*parts))
    # Depth ties go to the earlier triangle, as in-order drawing with GL_LESS does.
    win = depth == zbuf[pix]
    first = np.full(width * height, len(tris))
    np.minimum.at(first, pix[win], src[t[win]])
    win &= src[t] == first[pix]
    # One fragment per pixel, in pixel order.
    slot = np.full(width * height, -1)
    slot[pix[win]] = np.flatnonzero(win)
    sel = slot[slot >= 0]
    pix, depth, t = pix[sel], depth[sel], t[sel]

    # Perspective correction: weight the window-space barycentrics by 1/w and renormalise;
    # clipped pieces then map theirs (linear in clip space) onto the source triangle.
    bary = np.stack([e0[sel], e1[sel], e2[sel]], axis=1) * inv_w[t]
    bary /= bary.sum(1, keepdims=True)
    clipped = np.flatnonzero(t >= n_simple)
    bary[clipped] = np.einsum("ki,kij->kj", bary[clipped], maps[t[clipped] - n_simple])
    return Fragments(pix, src[t], bary, area2[t] > 0, depth, width, height)


def interpolate(frags: Fragments, tris: np.ndarray, values: np.ndarray) -> np.ndarray:
    """(N, C) per-vertex values -> (K, C) per fragment, perspective-correct."""
    corners = np.asarray(tris, dtype=np.int64).reshape(-1, 3)[frags.tri]
    values = np.asarray(values, dtype=np.float64)
    b = frags.bary
    # three gathers and products: several times faster than einsum over a (K, 3, C) gather
    return b[:, 0:1] * values[corners[:, 0]] + b[:, 1:2] * values[corners[:, 1]] + b[:, 2:3] * values[corners[:, 2]]


def provoking(frags: Fragments, tris: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Flat shading: GL_TRIANGLES takes the value of each triangle's last vertex."""
    tris = np.asarray(tris, dtype=np.int64).reshape(-1, 3)
    return np.asarray(values)[tris[frags.tri, 2]]
