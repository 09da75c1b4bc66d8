"""A reference triangle rasteriser that follows OpenGL 2.1's rules (§2.11-2.12, §3.5-3.6).

Viewport (0, 0, width, height), depth range [0, 1], samples at pixel centres, GL_LESS
depth test against a buffer cleared to 1.0, face culling and glFrontFace per triangle (§2.14.1
eq. 2.6, §3.5.1: the sign of the window-space area decides).  Everything is vectorised:
over triangles, then over (triangle, row) items, whose exact spans of covered samples are
computed from the edge equations, then over the samples of those spans.  Only the few
triangles crossing the near/far planes go through a Python loop (for clipping).
"""
from __future__ import annotations

import functools

import numpy as np

from . import buffers
from .gather import gather
from .lazy import Later, Lazy, pending
from .parallel import in_chunks

# About this many samples are processed at once (a band of rows of the image, see below).
# Small enough for the temporaries to stay in cache (numpy is several times faster on 64k-
# element arrays than on 1M-element ones), large enough that the Python between numpy's calls
# stays small: 2^16 took 8-12 % less than 2^15 once the bands ran one after another (512² and
# 1080p, interleaved in one process).
CHUNK = 1 << 16

# Homogeneous clip planes: near (z >= -w), far (z <= w) and w > 0.  The last is implied by
# the first two except at w = z = 0, where the perspective divide would blow up.
_W_EPS = 1e-12


def _plane_distances(v: np.ndarray) -> np.ndarray:
    """(..., 4) clip coords -> (..., 3) signed distances, inside when >= 0."""
    z, w = v[..., 2], v[..., 3]
    return np.stack([w + z, w - z, w - _W_EPS], axis=-1)


class Fragments:
    """The fragments that survived the depth test, one per covered pixel, sorted by pixel.

    pixel: (K,) int64 flat index row * width + col, row 0 = top of the image; tri: (K,) int64
    index into the `tris` passed to rasterize; bary: (K, 3) perspective-correct barycentrics
    w.r.t. that triangle; front: (K,) bool, front-facing (counter-clockwise in window space
    unless glFrontFace(GL_CW)); depth: (K,) window-space depth in [0, 1). From rasterize, each
    fragment's primitive (`prim`) and the primitives' setup come along, and tri, bary, front
    and depth are computed on first read (shading by planes needs none of them)."""

    FIELDS = ("tri", "bary", "front", "depth")
    tri, bary, front, depth = (Lazy() for _ in FIELDS)

    def __init__(self, pixel, tri=None, bary=None, front=None, depth=None, width=0, height=0, prim=None,
                 setup: "_Setup | None" = None):
        self.pixel, self.width, self.height, self.prim, self.setup = pixel, width, height, prim, setup
        for name, value in zip(self.FIELDS, (tri, bary, front, depth)):
            if value is None and setup is not None:  # (pixel and prim, not self: no reference cycle)
                value = Later(functools.partial(getattr(setup, name), pixel, prim))
            setattr(self, name, value)

    def subset(self, sel: np.ndarray) -> "Fragments":
        later = pending(self, self.FIELDS)
        done = [None if name in later or getattr(self, name) is None else getattr(self, name)[sel]
                for name in self.FIELDS]
        return Fragments(self.pixel[sel], *done, self.width, self.height,
                         None if self.prim is None else self.prim[sel], self.setup)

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
    """Cull and clip.  Returns the vertices (the given clip coords, then those made by
    clipping), the (M,3) vertex indices and (M,) source triangle ids of the primitives in
    source order (clipped pieces where their triangle was), for each primitive the index of
    its (3,3) barycentrics w.r.t. the source triangle in `maps` (-1: unclipped), and maps."""
    # Outcodes per vertex: x > w, x < -w, y > w, y < -w, then outside near, far and w > 0.
    x, y, w = clip[:, 0], clip[:, 1], clip[:, 3]
    code = np.zeros(len(clip), np.uint8)
    for bit, out in enumerate([x > w, x < -w, y > w, y < -w, *(~(_plane_distances(clip) >= 0)).T]):
        code |= out.astype(np.uint8) << bit
    c = code[tris]
    dropped = (c[:, 0] & c[:, 1] & c[:, 2]) != 0                # all outside one plane
    simple = ~dropped & ((c[:, 0] | c[:, 1] | c[:, 2]) < 16)    # inside near, far and w > 0
    src = np.flatnonzero(simple)
    prims = tris if len(src) == len(tris) else gather(tris, src, 0)
    verts, piece, maps = clip, np.full(len(src), -1), np.zeros((0, 3, 3))
    pieces = [(t, p) for t in np.flatnonzero(~dropped & ~simple) for p in _clip_triangle(clip[tris[t]])]
    if pieces:
        p = np.stack([p for _, p in pieces])                    # (P, 3, 7)
        verts = np.concatenate([clip, p[..., :4].reshape(-1, 4)])
        prims = np.concatenate([prims, len(clip) + np.arange(3 * len(p)).reshape(-1, 3)])
        src = np.concatenate([src, [t for t, _ in pieces]])
        piece = np.concatenate([piece, np.arange(len(p))])
        maps = p[..., 4:]
        order = np.argsort(src, kind="stable")
        prims, src, piece = prims[order], src[order], piece[order]
    return verts, prims, src, piece, maps


def _groups(sizes: np.ndarray, limit: int):
    """Split consecutive units into runs of at most ~limit total size (plus one unit)."""
    if sizes.sum() <= limit:
        return [(0, len(sizes))] if len(sizes) else []
    starts = np.cumsum(sizes) - sizes
    cuts = np.flatnonzero(np.diff(starts // limit)) + 1
    bounds = np.concatenate([[0], cuts, [len(sizes)]])
    return zip(bounds[:-1], bounds[1:])


# A span end read off an edge's root is trusted when the root is at least this far (in
# pixels) from a rounding step.  The root is computed to within ~5e-16 (|slope| * height +
# |offset|) pixels of where the edge test flips: edges where that could exceed 5e-8 are
# always settled exactly.
_TRUST = 1e-6
BOX_MARGIN = 1e-6  # pixels: far beyond the ~1e-13 rounding of window coordinates
_SAFE = 1e8
BLOCK = 16  # columns: the early depth test bounds a band's depth buffer over blocks this wide


SETUP_CHUNK = 1 << 16  # primitives set up at once (the 1M-vertex plane: 1.24 s a render against 1.40 s with 2^14)


def owners(n: np.ndarray) -> np.ndarray:
    """For runs of n[i] >= 0 items laid end to end, each item's run i. Per-run values are spread
    over their items by one take each of this index: np.repeat of each (five a band) copies item
    by item, 1.8x slower in all (measured on a band's spans)."""
    return np.repeat(np.arange(len(n)), n)


def _lowest(v):
    return np.minimum(np.minimum(v[0], v[1]), v[2])


def _highest(v):
    return np.maximum(np.maximum(v[0], v[1]), v[2])


CULL_BACK, CULL_FRONT = 1, 2  # bits of rasterize's `cull`: glCullFace(GL_BACK), (GL_FRONT); both = FRONT_AND_BACK


def rasterize(clip: np.ndarray, tris: np.ndarray, width: int, height: int, front_cw: np.ndarray | None = None,
              cull: np.ndarray | None = None) -> Fragments:
    """front_cw: (T,) bool per triangle, glFrontFace(GL_CW) was current; cull: (T,) CULL_* bits
    per triangle, 0 where GL_CULL_FACE was disabled. Culled triangles write nothing, depth
    included."""
    clip = np.asarray(clip, dtype=np.float64).reshape(-1, 4)
    tris = np.asarray(tris, dtype=np.int64).reshape(-1, 3)
    verts, prims, src, piece, maps = _primitives(clip, tris)

    # Everything per primitive goes in chunks of primitives over the threads, into arrays made
    # here: rows per edge (edge i is opposite vertex i) or per corner, and per span slot (below).
    M = len(prims)
    m = np.arange(M)
    # (those the fragments keep are their own; the rest, used only here, reuse a kept buffer)
    A, B, C, iw = (np.empty((3, M)) for _ in range(4))
    X0, Y0, area = (np.empty(M) for _ in range(3))
    front = np.empty(M, bool)
    SA, SB, SC, s, hP, hQ, Gx, Gy, G0, c0, c1, r0, clamp_lone, clamp_pair, nrow, winner_image = buffers.arrays(
        "rasterize", [((3, M), float)] * 6 + [((M,), float)] * 8 + [((M,), np.intp), ((height * width,), np.intp)])
    front_cw = None if front_cw is None else np.asarray(front_cw, dtype=bool)
    cull = None if cull is None else np.asarray(cull)

    # Window coordinates per vertex (take() copies a strided column whole, at every call)
    with np.errstate(divide="ignore", invalid="ignore"):         # unused vertices may have w = 0
        per_vertex = buffers.arrays("window", [((len(verts),), float)] * 4)
        inv_w = np.divide(1.0, verts[:, 3], out=per_vertex[3])
        for k, (v, scale) in enumerate(zip(per_vertex[:3], (0.5 * width, 0.5 * height, 0.5))):
            np.multiply(verts[:, k], inv_w, out=v)
            v += 1.0
            v *= scale

    def setup(lo, hi):
        # Per corner.  (Everything per triangle is kept as 1-D arrays, one per corner or edge:
        # numpy is much slower on the columns of (M, 3).)
        corners = [prims[lo:hi, k].copy() for k in range(3)]
        wx, wy, wz = ([gather(v, c) for c in corners] for v in per_vertex[:3])
        for k, c in enumerate(corners):
            gather(per_vertex[3], c, out=iw[k, lo:hi])

        # Its constant is computed about the lexicographically smaller endpoint, so an edge
        # shared by two triangles gets bit-identical coefficients up to sign, and samples on it
        # are classified exactly oppositely (no cracks, no double hits): the neighbour's
        # differences along the edge are these negated, exactly (x - y = -(y - x) in IEEE
        # arithmetic, and products and differences keep that symmetry).
        # E_i(p) = A p.x + (B p.y + C), positive inside whatever the winding.
        a, b, cc = A[:, lo:hi], B[:, lo:hi], C[:, lo:hi]
        for i in range(3):
            ax, ay, bx, by = wx[(i + 1) % 3], wy[(i + 1) % 3], wx[(i + 2) % 3], wy[(i + 2) % 3]
            swap = (ax > bx) | ((ax == bx) & (ay > by))
            x0, y0 = np.where(swap, bx, ax), np.where(swap, by, ay)
            dx, dy = bx - ax, by - ay
            if i == 0:
                area2 = dx * (wy[0] - y0) - dy * (wx[0] - x0)
                sgn = np.sign(area2)
                minus_sgn = -sgn
            np.multiply(minus_sgn, dy, out=a[i])
            np.multiply(sgn, dx, out=b[i])
            np.multiply(sgn, dy * x0 - dx * y0, out=cc[i])
        ok = np.isfinite(area2) & (area2 != 0)                  # degenerate: no fragments
        X0[lo:hi], Y0[lo:hi] = wx[0], wy[0]
        np.abs(area2, out=area[lo:hi])
        fr = area2 > 0
        if front_cw is not None:
            fr = fr != front_cw[src[lo:hi]]
        if cull is not None:
            cu = cull[src[lo:hi]]
            ok &= ~((((cu & CULL_BACK) != 0) & ~fr) | (((cu & CULL_FRONT) != 0) & fr))
        front[lo:hi] = fr
        # Samples exactly on an edge count when the inward normal (A, B) points right, or
        # straight down: i.e. sample at p + (eps, -eps^2).  Neighbours across an edge have
        # opposite normals, so exactly one of them takes the sample (shared vertices included).
        tie = [(a[i] > 0) | ((a[i] == 0) & (b[i] < 0)) for i in range(3)]
        # Depth is linear in window space (GL 2.1 eq. 3.7): z = Gx p.x + Gy p.y + G0.  Written
        # relative to z0 so a constant-depth triangle gives exactly z0 everywhere (exact ties).
        with np.errstate(divide="ignore", invalid="ignore"):
            dz1, dz2 = (wz[1] - wz[0]) / area[lo:hi], (wz[2] - wz[0]) / area[lo:hi]
            Gx[lo:hi], Gy[lo:hi] = dz1 * a[1] + dz2 * a[2], dz1 * b[1] + dz2 * b[2]
            G0[lo:hi] = wz[0] + (dz1 * cc[1] + dz2 * cc[2])

        # Pixel-centre bounding boxes clamped to the viewport (all the x/y clipping needed);
        # columns [c0, c1), rows [r0, r1].  The box is only a cull, so it is widened by
        # BOX_MARGIN: a sample within rounding of a vertex's row or column (an edge through
        # pixel centres, as a sphere's meridian at y = 0 in an odd-sized viewport) is then
        # settled by the edge functions, which neighbours share bit for bit, and not by the
        # vertices, which decide it for one neighbour only (holes, seen).
        c0[lo:hi] = b0 = np.clip(np.ceil(_lowest(wx) - 0.5 - BOX_MARGIN), 0, width)
        c1[lo:hi] = b1 = np.clip(np.floor(_highest(wx) - 0.5 + BOX_MARGIN), -1, width - 1) + 1
        r0[lo:hi] = top = np.clip(np.ceil(_lowest(wy) - 0.5 - BOX_MARGIN), 0, height)
        r1 = np.clip(np.floor(_highest(wy) - 0.5 + BOX_MARGIN), -1, height - 1)
        nrow[lo:hi] = np.where(ok & (b1 > b0), np.maximum(r1 - top + 1, 0), 0)

        # Row spans: exactly the samples that testing E_i at every pixel centre of the box
        # would take.  Along a row E is monotone, rounding included.  Where A > 0 the edge
        # starts the span at T, the first column with E >= 0 (the tie rule); where A < 0 it
        # ends it at T, the first with E <= 0; A = 0 keeps or empties the row.  With s = +1 on
        # tie edges and -1 on the others, T is the first column where F = s E = |A| (col + .5)
        # + s (B y + C) >= 0 (exactly: rounding is symmetric), and s T = rint(-(B y + C) / |A|)
        # except close to the rounding steps, where F itself settles it.  So, with v = max(s T,
        # clamp) per side, the span is [v_left, -v_right).  One side has one edge ("lone"), the
        # other two: slots 0, and 1 and 2.
        sg = [np.where(t, 1.0, -1.0) for t in tie]
        total = sg[0] + sg[1] + sg[2]
        lone = np.where(sg[0] != total, 0, np.where(sg[1] != total, 1, 2))
        # slot 0 the lone edge, slots 1 and 2 the others in order (np.where: np.choose is ~7x slower)
        l0, l1, l2 = lone == 0, lone == 1, lone == 2
        for slot, e in ((SA, a), (SB, b), (SC, cc), (s, sg)):
            slot[0, lo:hi] = np.where(l0, e[0], np.where(l1, e[1], e[2]))
            slot[1, lo:hi] = np.where(l0, e[1], e[0])
            slot[2, lo:hi] = np.where(l2, e[1], e[2])
        minus_abs = np.abs(SA[:, lo:hi])
        np.negative(minus_abs, out=minus_abs)
        p, q = hP[:, lo:hi], hQ[:, lo:hi]
        with np.errstate(divide="ignore", invalid="ignore"):
            np.divide(SB[:, lo:hi], minus_abs, out=p)
            np.divide(SC[:, lo:hi], minus_abs, out=q)
        unsafe = ~(np.abs(p) * (height + 1) + np.abs(q) < _SAFE)
        p[unsafe], q[unsafe] = 0.0, 2.0 ** 40 + 0.5              # a step: always settled
        clamp_lone[lo:hi] = np.where(s[0, lo:hi] > 0, b0, -b1)
        clamp_pair[lo:hi] = np.where(s[0, lo:hi] > 0, -b1, b0)
    in_chunks(setup, M, SETUP_CHUNK)
    SA, SB, SC, s = (v.reshape(-1) for v in (SA, SB, SC, s))   # slot j of t at j M + t

    def spans(ids, first, count):
        """The (triangle, row) items for `count` rows from row `first` of primitives `ids`:
        triangle, y = row + .5, and the exact span [lo, lo + n) of columns."""
        at = owners(count)
        tr = gather(ids, at)
        y = gather(first + 0.5 - (np.cumsum(count) - count), at)
        y += np.arange(len(tr))
        r = gather(hP, tr, 1)                                   # (3 slots, items)
        r *= y
        r += gather(hQ, tr, 1)
        h = np.rint(r)
        # Near a rounding step settle T with F itself.
        r -= h
        odd = np.flatnonzero(np.abs(r, out=r) > 0.5 - _TRUST)
        if len(odd):
            i = odd % len(tr)
            ti = tr[i]
            f = odd // len(tr) * len(m) + ti
            fa, sg = np.abs(SA[f]), s[f]
            fbc = sg * (SB[f] * y[i] + SC[f])
            with np.errstate(divide="ignore", invalid="ignore"):
                g = np.ceil(-fbc / fa - 0.5)                    # within 1 of T
                g = g - (fa * (g - 0.5) + fbc >= 0) + (fa * (g + 0.5) + fbc < 0)
            g[fa == 0] = np.where(fbc >= 0, -np.inf, np.inf)[fa == 0]
            h.ravel()[odd] = sg * np.clip(g, c0[ti] - 1, c1[ti] + 1)
        v_lone = np.maximum(gather(clamp_lone, tr), h[0], out=h[0])
        v_pair = np.maximum(gather(clamp_pair, tr), h[1], out=h[1])
        np.maximum(v_pair, h[2], out=v_pair)
        lo = np.maximum(v_lone, v_pair)                         # v_right = -end < 0 <= start
        v_lone += v_pair
        n = np.maximum(-v_lone, 0).astype(np.intp)
        return tr, y, lo, n

    def samples(tr, y, lo, n, top):
        """Band pixel index (band of rows below `top`), depth and primitive of every sample in
        these spans."""
        start = np.cumsum(n) - n
        at = owners(n)
        prim = gather(tr, at)
        k = np.arange(len(prim))
        px = gather(lo + 0.5 - start, at)                       # col + .5, exactly
        px += k
        pix = gather(((top - y) * width + lo - start).astype(np.intp), at)
        pix += k
        z_row = gather(Gy, tr)
        z_row *= y
        z_row += gather(G0, tr)
        depth = gather(Gx, prim)
        depth *= px
        depth += gather(z_row, at)
        return pix, np.maximum(depth, 0.0, out=depth), prim

    def hidden(ids, first, last, zbuf, b1):
        """(len(ids),) bool: primitives all of whose samples in GL rows first..last (of the
        band of rows below b1, depth buffer `zbuf`) lie behind the buffer, so that GL_LESS
        fails there now and at any later depth. As samples() computes it, a sample's depth
        is monotone in its column and in its row (products and sums each round
        monotonically), so its least over the grid of the primitive's box is at a corner,
        computed here with the very same operations: exact. The buffer is bounded by its
        maxima over the band's rows in blocks of BLOCK columns (boxes over at most 4)."""
        depth = []
        for y in (first + 0.5, last + 0.5):
            z_row = gather(Gy, ids) * y
            z_row += gather(G0, ids)
            for px in (gather(c0, ids) + 0.5, gather(c1, ids) - 0.5):
                d = gather(Gx, ids) * px
                d += z_row
                depth.append(d)
        near = np.maximum(np.minimum(np.minimum(depth[0], depth[1]), np.minimum(depth[2], depth[3])), 0.0)
        blocks = np.maximum.reduceat(zbuf.reshape(-1, width).max(axis=0), np.arange(0, width, BLOCK))
        b_lo, b_hi = gather(c0, ids).astype(np.intp) // BLOCK, (gather(c1, ids) - 1).astype(np.intp) // BLOCK
        far = gather(blocks, b_lo)
        for j in range(1, 4):
            np.maximum(far, gather(blocks, np.minimum(b_lo + j, b_hi)), out=far)
        return (near > far) & (b_hi - b_lo < 4)

    def band(ids, b0, b1):
        """GL_LESS (against a buffer cleared to 1.0, glClearDepth) for rows b0..b1-1 of
        primitives ids, into zbuf_image and winner_image (the winning primitive); returns the
        pixels covered. Front faces go first: on a closed surface they hide the back faces,
        which hidden() then drops before their spans are made (an early depth test). The
        result does not depend on the order: a pixel's final depth is the least, and of the
        samples at it the first primitive's wins (below)."""
        rows = slice((height - b1) * width, (height - b0) * width)
        zbuf, winner = zbuf_image[rows], winner_image[rows]
        zbuf[:], winner[:] = 1.0, -1
        # Samples are kept for the tie break below; if too many pile up, those already
        # behind the buffer are dropped.
        parts, kept = [], 0
        facing = front[ids]
        for phase, some in enumerate((ids[facing], ids[~facing])):
            first = np.maximum(r0[some], b0)
            last = np.minimum(r_last[some], b1 - 1)
            if phase and parts and len(some):
                k = ~hidden(some, first, last, zbuf, b1)
                some, first, last = some[k], first[k], last[k]
            if not len(some):
                continue
            tr, y, lo, n = spans(some, first, (last - first + 1).astype(np.intp))
            for ra, rb in _groups(n, CHUNK):
                pix, depth, prim = samples(tr[ra:rb], y[ra:rb], lo[ra:rb], n[ra:rb], b1 - 0.5)
                np.minimum.at(zbuf, pix, depth)
                parts.append((pix, depth, prim))
                kept += len(pix)
                if kept > 64 * CHUNK:
                    parts = [(p[k], d[k], t[k]) for p, d, t in parts for k in [np.flatnonzero(d == gather(zbuf, p))]]
                    kept = sum(len(p[0]) for p in parts)

        # Of the samples at a pixel's final depth the first primitive's wins: primitives
        # are in source order, so that is the earlier triangle, as in-order drawing keeps.
        # (Plain stores do unless two samples of a pixel tie, which is rare.)
        def at_final_depth():
            for p, d, t in parts:
                k = np.flatnonzero(d == gather(zbuf, p))
                yield p[k], t[k]
        n_final = 0
        for p, tt in at_final_depth():
            winner[p] = tt
            n_final += len(p)
        if np.count_nonzero(winner >= 0) < n_final:             # some equal depths
            winner[:] = len(prims)
            for p, tt in at_final_depth():
                np.minimum.at(winner, p, tt)
        return np.flatnonzero(zbuf < 1.0) + (height - b1) * width

    # The image goes in bands of rows, top first, small enough (about CHUNK samples) for a
    # band's samples and depth buffer to stay in cache; the depth test of a band is over
    # once its primitives are done.  Each primitive goes to the bands its rows cross, in
    # primitive order (a stable sort by band).
    rows = max(1, min(height, CHUNK * height // max(int((nrow * (c1 - c0)).sum()) // 2, 1)))
    r_last = r0 + nrow - 1
    b_first = (height - 1 - r_last.astype(np.intp)) // rows
    n_bands = np.where(nrow > 0, (height - 1 - r0.astype(np.intp)) // rows - b_first + 1, 0)
    pair = np.repeat(m, n_bands)
    key = b_first[pair] + np.arange(len(pair)) - np.repeat(np.cumsum(n_bands) - n_bands, n_bands)
    order = np.argsort(key.astype(np.int16 if height // rows < 1 << 15 else np.intp), kind="stable")
    pair, ends = pair[order], np.searchsorted(key[order], np.arange(-(-height // rows)), "right")
    bands = [(pair[a:b], max(height - (k + 1) * rows, 0), height - k * rows)
             for k, (a, b) in enumerate(zip(np.r_[0, ends[:-1]], ends)) if b > a]
    # Bands write disjoint rows of one depth buffer and one buffer of winning primitives (read
    # where a fragment passed, below) and return those pixels, top band first: in pixel order.
    # One after another, not on the threads: a band is many numpy calls on a few thousand items
    # each, so its threads held the GIL in turns, and each turn cost a context switch (1,400 a
    # 512² render); serially the whole render was faster (docs/benchmarks.md).
    zbuf_image = np.empty(height * width)                       # each band clears its rows
    pix = [band(*item) for item in bands]
    pix = np.concatenate(pix) if pix else np.zeros(0, np.intp)
    setup = _Setup(A, B, C, iw, src, front, piece, maps, X0, Y0, area, zbuf_image, width, height)
    return Fragments(pix, width=width, height=height, prim=gather(winner_image, pix), setup=setup)


class _Setup:
    """What rasterize keeps of its primitives for the fragments' fields and shading: edge
    functions E_i(p) = A_i p.x + B_i p.y + C_i (edge i opposite corner i, positive inside),
    1/w per corner, source triangle, facing, the clipped pieces' maps, corner 0 and |2 area| in
    window space, and the depth buffer."""

    def __init__(self, A, B, C, iw, src, front, piece, maps, X0, Y0, area, zbuf, width, height):
        self.A, self.B, self.C, self.iw, self.src, self.facing, self.piece, self.maps = A, B, C, iw, src, front, piece, maps
        self.X0, self.Y0, self.area, self.zbuf, self.width, self.height = X0, Y0, area, zbuf, width, height

    def tri(self, pixel, prim):
        return gather(self.src, prim)

    def front(self, pixel, prim):
        return gather(self.facing, prim)

    def depth(self, pixel, prim):
        return gather(self.zbuf, pixel)

    def centres(self, pk):
        """Window coordinates (x, y) of these pixels' centres."""
        row = np.floor(pk / self.width)  # exact: pk / width is at least 1/width below the next integer
        return (pk - row * self.width) + 0.5, (self.height - 0.5) - row

    def bary(self, pixel, prim):
        """Edge values at the samples (as the edge test evaluates them), weighted by 1/w and
        renormalised: perspective correction. Clipped pieces then map theirs (linear in clip
        space) onto the source triangle."""
        A, B, C, iw = self.A, self.B, self.C, self.iw
        bary = np.empty((3, len(pixel)))                        # returned transposed

        def weights(ka, kb):
            tk = prim[ka:kb]
            px, y = self.centres(pixel[ka:kb])
            b = []
            for i in range(3):
                e = gather(B[i], tk)
                e *= y
                e += gather(C[i], tk)
                a = gather(A[i], tk)
                e += np.multiply(a, px, out=a)
                e *= gather(iw[i], tk)
                b.append(e)
            total = b[0] + b[1]
            total += b[2]
            np.divide(1.0, total, out=total)
            for i in range(3):
                np.multiply(b[i], total, out=bary[i, ka:kb])
        in_chunks(weights, len(pixel), CHUNK)
        bary = bary.T
        if len(self.maps):
            clipped = np.flatnonzero(self.piece[prim] >= 0)
            bary[clipped] = np.einsum("ki,kij->kj", bary[clipped], self.maps[self.piece[prim[clipped]]])
        return bary

    def planes(self, tris: np.ndarray, values: np.ndarray, used: np.ndarray | None = None
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per primitive (or per primitive of `used`, sorted indices), each channel's numerator of
        perspective-correct interpolation and, last, its denominator, as planes in window space
        about corner 0: N(p) = N0 + Nx (p.x - x0) + Ny (p.y - y0), N = sum over corners of E_i(p)
        c_i / w_i (with c_i = 1, the denominator). E_i at corner 0 is |2 area| for i = 0, else 0,
        so N0 = |2 area| c_0 / w_0: about a corner the planes lose nothing to the size of the edge
        functions' constants. (C + 1, M) each, in this thread's kept buffer (core/buffers.py):
        valid until its next planes()."""
        M, planes = len(self.src) if used is None else len(used), values.shape[1] + 1
        n0, nx, ny = buffers.arrays("planes", [((planes, M), float)] * 3)
        # its rows are gathered below: a column-major array (as a[:, idx] is) would be gathered
        # element by element, from columns far apart (the 1M-vertex plane's render took 2x)
        values = np.ascontiguousarray(values)

        def chunk(lo, hi):
            def part(a):  # these primitives' entries of a per-primitive array (last axis)
                return a[..., lo:hi] if used is None else gather(a, used[lo:hi], axis=-1)
            piece, iw, area, A, B = part(self.piece), part(self.iw), part(self.area), part(self.A), part(self.B)
            corner = gather(tris, part(self.src), 0)            # (m, 3) vertex indices
            q = np.empty((3, planes, hi - lo))                  # (corner, channel + 1, primitive): c_i / w_i
            for k in range(3):
                q[k, :-1] = gather(values, corner[:, k], 0).T
                q[k, -1] = 1.0
            if len(self.maps):  # a clipped piece's corners: its source's values mapped (linear in clip space)
                cut = np.flatnonzero(piece >= 0)
                q[:, :-1, cut] = np.einsum("mij,jcm->icm", self.maps[piece[cut]], q[:, :-1, cut])
            q *= iw[:, None, :]
            np.multiply(q[0], area, out=n0[:, lo:hi])
            for out, coef in ((nx, A), (ny, B)):
                o = out[:, lo:hi]
                np.multiply(q[0], coef[0], out=o)
                o += q[1] * coef[1]
                o += q[2] * coef[2]
        in_chunks(chunk, M, SETUP_CHUNK)
        return n0, nx, ny

    def shade(self, pixel, prim, tris: np.ndarray, values: np.ndarray, dtype=np.float64) -> np.ndarray:
        """(N, C) per-vertex values at these fragments, perspective-correct, by planes: (K, C),
        computed in float64 and each result rounded once to `dtype`. A channel equal at every
        vertex (a material's alpha) is that value at every fragment. float32 results (an
        image's) are rows, (K, C) contiguous: an image takes them as they are (numpy's transposing
        copy of a (C, K) float32 array costs 4x the strided stores); others a transposed view of
        (C, K), whose channels are contiguous."""
        rows = np.dtype(dtype) == np.float32
        out = np.empty((len(pixel), values.shape[1]) if rows else (values.shape[1], len(pixel)), dtype)
        channel = out.T if rows else out                        # channel[c, ka:kb]
        same = (values == values[:1]).all(axis=0) if len(values) else np.ones(values.shape[1], bool)
        for c in np.flatnonzero(same):
            channel[c] = values[0, c] if len(values) else 0.0
        varies = np.flatnonzero(~same)
        if not len(varies) or not len(pixel):
            return out if rows else out.T
        X0, Y0, used = self.X0, self.Y0, None
        if 2 * len(pixel) < len(self.src):  # most primitives won no fragment (many smaller than a pixel)
            won = np.zeros(len(self.src), bool)
            won[prim] = True
            used = np.flatnonzero(won)
            X0, Y0 = gather(X0, used), gather(Y0, used)
            prim = np.searchsorted(used, prim)                  # its index among the primitives used
        n0, nx, ny = self.planes(tris, values[:, varies], used)

        def chunk(ka, kb):
            tk = prim[ka:kb]
            px, y = self.centres(pixel[ka:kb])
            px -= gather(X0, tk)
            y -= gather(Y0, tk)
            denominator = None
            for c in range(len(n0) - 1, -1, -1):                # the denominator first
                v = gather(nx[c], tk)
                v *= px
                v += gather(n0[c], tk)
                term = gather(ny[c], tk)
                term *= y
                v += term
                if denominator is None:
                    denominator = np.divide(1.0, v, out=v)
                else:
                    np.multiply(v, denominator, out=channel[varies[c], ka:kb])
        in_chunks(chunk, len(pixel), CHUNK)
        return out if rows else out.T


def interpolate(frags: Fragments, tris: np.ndarray, values: np.ndarray, dtype=np.float64) -> np.ndarray:
    """(N, C) per-vertex values -> (K, C) per fragment, perspective-correct (float64: a transposed
    view of a (C, K) array), computed in float64 and given as `dtype` (float32: what an image keeps,
    rounded once). Fragments from rasterize are shaded by planes per primitive (_Setup.shade: no
    barycentrics per fragment); others by their barycentrics."""
    tris = np.asarray(tris, dtype=np.int64).reshape(-1, 3)
    values = np.asarray(values, dtype=np.float64).reshape(len(values), -1)
    if frags.setup is not None and frags.prim is not None:
        return frags.setup.shade(frags.pixel, frags.prim, tris, values, dtype)
    return interpolate_barycentric(frags, tris, values).astype(dtype, copy=False)


def interpolate_barycentric(frags: Fragments, tris: np.ndarray, values: np.ndarray) -> np.ndarray:
    """interpolate by the fragments' barycentrics: sum over corners of b_i v_i."""
    tris = np.asarray(tris, dtype=np.int64).reshape(-1, 3)
    values = np.asarray(values, dtype=np.float64)
    # Channel by channel over 1-D arrays: numpy's loops over rows of 3 or 4 are several times
    # slower than over long contiguous runs. Sums in the order b0 v0 + b1 v1 + b2 v2.
    channels = np.ascontiguousarray(values.T)
    corner = [np.ascontiguousarray(tris[:, k]) for k in range(3)]
    weight = frags.bary.T
    out = np.empty((values.shape[1], len(frags.tri)))

    def chunk(lo, hi):
        tri = frags.tri[lo:hi]
        at = [gather(c, tri) for c in corner]
        b = [weight[k, lo:hi] for k in range(3)]
        for v, o in zip(channels, out[:, lo:hi]):
            np.multiply(b[0], gather(v, at[0]), out=o)
            for k in (1, 2):
                term = gather(v, at[k])
                term *= b[k]
                o += term
    in_chunks(chunk, out.shape[1], CHUNK)
    return out.T


def provoking(frags: Fragments, tris: np.ndarray, values: np.ndarray, vertex: np.ndarray | None = None) -> np.ndarray:
    """Flat shading (§2.14.7): GL_TRIANGLES takes the value of each triangle's last vertex, or of
    `vertex[t]`, triangle t's own provoking vertex (a quad's or polygon's, Table 2.2)."""
    if vertex is None:
        vertex = np.asarray(tris, dtype=np.int64).reshape(-1, 3)[:, 2]
    return np.asarray(values)[np.asarray(vertex)[frags.tri]]
