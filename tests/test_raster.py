"""The rasteriser against coverage, barycentrics and depths worked out by hand (GL 2.1 §2.11-2.12,
§3.5-3.6).  Pixel centres of a W-wide viewport sit at window x = c + 0.5, NDC x = (2c + 1)/W - 1;
`y` below is the GL window row (0 = bottom), image row = H - 1 - y."""
from pathlib import Path

import numpy as np
import pytest

import gl_lighting.core.raster as raster
from gl_lighting.core.raster import interpolate, provoking, rasterize


def ortho(ndc):
    """Identity projection: NDC (x, y[, z]) -> clip (x, y, z, 1)."""
    ndc = np.asarray(ndc, dtype=float)
    if ndc.shape[1] == 2:
        ndc = np.c_[ndc, np.zeros(len(ndc))]
    return np.c_[ndc, np.ones(len(ndc))]


def frustum(n=1.0, f=10.0):
    """glFrustum(-1, 1, -1, 1, n, f)."""
    return np.array([[n, 0, 0, 0], [0, n, 0, 0],
                     [0, 0, -(f + n) / (f - n), -2 * f * n / (f - n)], [0, 0, -1, 0]])


def to_clip(proj, eye):
    return (proj @ np.c_[eye, np.ones(len(eye))].T).T


def image_mask(h, w, inside):
    """Boolean image from a predicate on (col, GL row y)."""
    return np.array([[inside(c, h - 1 - r) for c in range(w)] for r in range(h)])


def pixel_ndc(frags):
    row, col = np.divmod(frags.pixel, frags.width)
    y = frags.height - 1 - row
    return (2 * col + 1) / frags.width - 1, (2 * y + 1) / frags.height - 1


# Lower-left half of the viewport: window (0,0), (8,0), (0,8) on 8x8, counter-clockwise.
LOWER_LEFT = ortho([[-1, -1], [1, -1], [-1, 1]])


def test_triangle_covers_hand_counted_pixel_centres():
    # Centres (c+.5, y+.5) with c + y + 1 < 8 are inside: c + y <= 6, 7+6+...+1 = 28 pixels.
    # c + y == 7 lies exactly on the hypotenuse, whose inward normal (-1,-1) points left: out.
    fr = rasterize(LOWER_LEFT, [[0, 1, 2]], 8, 8)
    assert len(fr.pixel) == 28
    assert (fr.coverage() == image_mask(8, 8, lambda c, y: c + y <= 6)).all()
    # The other half takes that diagonal (normal (1,1) points right): 64 - 28 = 36 pixels.
    upper = ortho([[1, -1], [1, 1], [-1, 1]])
    fr = rasterize(upper, [[0, 1, 2]], 8, 8)
    assert len(fr.pixel) == 36
    assert (fr.coverage() == image_mask(8, 8, lambda c, y: c + y >= 7)).all()


def test_quad_split_in_two_covers_every_pixel_exactly_once():
    quad = ortho([[-1, -1], [1, -1], [1, 1], [-1, 1]])
    tris = np.array([[0, 1, 2], [0, 2, 3]])
    # The diagonal (0,0)-(4,4) passes through the centres c == y.  Triangle 0 lies below-right
    # of it (inward normal points right) so it takes them: 4 + 3 + 2 + 1 = 10; triangle 1 gets 6.
    a = rasterize(quad, tris[:1], 4, 4).coverage()
    b = rasterize(quad, tris[1:], 4, 4).coverage()
    assert a.sum() == 10 and b.sum() == 6
    assert not (a & b).any() and (a | b).all()
    assert (a == image_mask(4, 4, lambda c, y: c >= y)).all()
    both = rasterize(quad, tris, 4, 4)
    assert len(both.pixel) == 16 and (both.tri == np.where(a.ravel(), 0, 1)).all()


def test_mesh_on_the_pixel_grid_has_no_cracks_or_double_hits():
    # 16x16 grid of 4x4 cells whose interior vertices are moved onto pixel centres/corners and
    # whose diagonals alternate, so many edges and vertices pass exactly through centres.
    rng = np.random.default_rng(1)
    g = np.arange(0, 17, 4.0)
    X, Y = np.meshgrid(g, g)
    inner = (X > 0) & (X < 16) & (Y > 0) & (Y < 16)
    X[inner] += rng.integers(-2, 3, inner.sum()) * 0.5
    Y[inner] += rng.integers(-2, 3, inner.sum()) * 0.5
    win = np.c_[X.ravel(), Y.ravel()]
    tris = []
    for i in range(4):
        for j in range(4):
            a, b, c, d = i * 5 + j, i * 5 + j + 1, i * 5 + j + 5, i * 5 + j + 6
            tris += [(a, b, d), (a, d, c)] if (i + j) % 2 else [(a, b, c), (b, d, c)]
    p = win[np.array(tris)]
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    assert (e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0] > 0).all()    # no folds: a true tiling
    clip = ortho(win / 8 - 1)
    hits = sum(rasterize(clip, [t], 16, 16).coverage().astype(int) for t in tris)
    assert (hits == 1).all()


def test_fan_around_a_pixel_centre_hits_it_once():
    # Eight triangles around the window point (4.5, 4.5), a pixel centre, on 9x9.
    centre = np.array([4.5, 4.5])
    ring = centre + 3 * np.array([[np.cos(a), np.sin(a)] for a in np.arange(8) * np.pi / 4])
    clip = ortho(np.vstack([centre, ring]) / 4.5 - 1)
    hits = [rasterize(clip, [[0, 1 + k, 1 + (k + 1) % 8]], 9, 9).coverage() for k in range(8)]
    total = sum(h.astype(int) for h in hits)
    assert total.max() == 1
    assert total[9 - 1 - 4, 4] == 1


def test_barycentrics_and_depth_at_a_pixel_centre():
    # Window vertices (0,0), (8,0), (0,8); NDC z 0, .5, -.5 -> window depth .5, .75, .25.
    clip = ortho([[-1, -1, 0], [1, -1, 0.5], [-1, 1, -0.5]])
    fr = rasterize(clip, [[0, 1, 2]], 8, 8)
    # Column 1, GL row 2 -> centre (1.5, 2.5), image row 8-1-2 = 5, pixel 5*8+1 = 41.
    # b1 = x/8 = .1875, b2 = y/8 = .3125, b0 = 1 - .5 = .5.
    k = np.flatnonzero(fr.pixel == 41)[0]
    assert np.allclose(fr.bary[k], [0.5, 0.1875, 0.3125], atol=1e-12)
    # Depth linear in window space: .5*.5 + .1875*.75 + .3125*.25 = .46875
    assert fr.depth[k] == pytest.approx(0.46875, abs=1e-12)
    assert np.allclose(fr.bary.sum(1), 1)


def test_perspective_correct_interpolation_is_the_one_over_w_closed_form():
    # Same window triangle, but the vertices carry w = 1, 2, 4 (clip = ndc * w).
    w = np.array([1.0, 2.0, 4.0])
    clip = LOWER_LEFT * w[:, None]
    fr = rasterize(clip, [[0, 1, 2]], 8, 8)
    k = np.flatnonzero(fr.pixel == 41)[0]
    # Window barycentrics l = (.5, .1875, .3125); perspective-correct b_i = (l_i/w_i) / sum:
    # l/w = (.5, .09375, .078125), sum .671875.
    assert np.allclose(fr.bary[k], np.array([0.5, 0.09375, 0.078125]) / 0.671875, atol=1e-12)
    # so w itself interpolates harmonically: 1 / .671875
    assert interpolate(fr, [[0, 1, 2]], w[:, None])[k, 0] == pytest.approx(1 / 0.671875, abs=1e-12)


def test_tilted_quad_interpolated_eye_position_reprojects_onto_the_pixel_centre():
    # A quad receding from z = -2 (left) to z = -4 (right).  Perspective-correct interpolation of
    # eye-space position must give the point of the quad seen through each pixel centre, and the
    # depth (linear in window space for a plane) must equal that point's projected depth.
    eye = np.array([[-1, -1, -2], [1, -1, -4], [1, 1, -4], [-1, 1, -2]], dtype=float)
    tris = [[0, 1, 2], [0, 2, 3]]
    proj = frustum()
    fr = rasterize(to_clip(proj, eye), tris, 64, 64)
    assert len(fr.pixel) > 400
    clip = to_clip(proj, interpolate(fr, tris, eye))
    nx, ny = pixel_ndc(fr)
    assert np.allclose(clip[:, 0] / clip[:, 3], nx, atol=1e-9)
    assert np.allclose(clip[:, 1] / clip[:, 3], ny, atol=1e-9)
    assert np.allclose((clip[:, 2] / clip[:, 3] + 1) / 2, fr.depth, atol=1e-9)


def test_nearer_triangle_wins_in_either_order_and_equal_depth_goes_to_the_earlier():
    big = [[-1, -1], [1, -1], [-1, 1]]                 # lower-left half of 8x8
    small = [[-1, -1], [0, -1], [-1, 0]]               # lower-left quarter of that
    far = ortho([[x, y, 0.2] for x, y in big])         # depth .6
    near = ortho([[x, y, -0.5] for x, y in small])     # depth .25
    clip = np.vstack([far, near])
    small_mask = image_mask(8, 8, lambda c, y: c + y <= 2).ravel()   # 4x4 triangle: 6 pixels
    for tris, near_id in (([[0, 1, 2], [3, 4, 5]], 1), ([[3, 4, 5], [0, 1, 2]], 0)):
        fr = rasterize(clip, tris, 8, 8)
        assert len(fr.pixel) == 28
        in_small = small_mask[fr.pixel]
        assert in_small.sum() == 6
        assert (fr.tri[in_small] == near_id).all() and (fr.depth[in_small] == 0.25).all()
        assert (fr.tri[~in_small] == 1 - near_id).all() and (fr.depth[~in_small] == 0.6).all()
    # Same depth (.5) everywhere: GL_LESS keeps what was drawn first.
    same = np.vstack([ortho(big), ortho(small)])
    for tris in ([[0, 1, 2], [3, 4, 5]], [[3, 4, 5], [0, 1, 2]]):
        fr = rasterize(same, tris, 8, 8)
        in_small = small_mask[fr.pixel]
        assert (fr.tri[in_small] == 0).all()
        assert (fr.tri[~in_small] == tris.index([0, 1, 2])).all()
        assert (fr.depth == 0.5).all()


def test_facing_follows_window_winding():
    assert rasterize(LOWER_LEFT, [[0, 1, 2]], 8, 8).front.all()        # CCW
    fr = rasterize(LOWER_LEFT, [[0, 2, 1]], 8, 8)                      # CW
    assert len(fr.pixel) == 28 and not fr.front.any()


def test_row_zero_is_the_top():
    # Upper half of NDC (y in [0, 1]) -> GL rows 4..7 -> image rows 0..3 on 8x8.
    fr = rasterize(ortho([[-1, 0], [1, 0], [-1, 1]]), [[0, 1, 2]], 8, 8)
    assert len(fr.pixel) > 0
    assert (fr.pixel // 8 < 4).all()
    # and left half of the image (x from -1): the widest row is the lowest, image row 3
    assert fr.coverage()[3].sum() == max(fr.coverage().sum(1))


def test_degenerate_triangles_give_nothing():
    clip = ortho([[-1, -1], [1, 1], [0, 0], [1, -1]])
    assert len(rasterize(clip, [[0, 1, 2]], 8, 8).pixel) == 0          # collinear
    assert len(rasterize(clip, [[0, 3, 3]], 8, 8).pixel) == 0          # repeated vertex
    assert len(rasterize(clip, np.zeros((0, 3), int), 8, 8).pixel) == 0


def test_provoking_vertex_is_the_last():
    quad = ortho([[-1, -1], [1, -1], [1, 1], [-1, 1]])
    tris = np.array([[0, 1, 2], [0, 2, 3]])
    values = np.array([[10.0], [11.0], [12.0], [13.0]])
    fr = rasterize(quad, tris, 4, 4)
    assert (provoking(fr, tris, values)[:, 0] == np.where(fr.tri == 0, 12.0, 13.0)).all()


def test_triangles_outside_the_volume_are_dropped_and_big_ones_fill_the_viewport():
    assert len(rasterize(ortho([[-1, -1, 2], [1, -1, 2], [-1, 1, 2]]), [[0, 1, 2]], 8, 8).pixel) == 0
    assert len(rasterize(ortho([[2, -1], [3, -1], [2, 1]]), [[0, 1, 2]], 8, 8).pixel) == 0
    behind = to_clip(frustum(), np.array([[-1, -1, 1], [1, -1, 1], [0, 1, 2.0]]))
    assert len(rasterize(behind, [[0, 1, 2]], 8, 8).pixel) == 0
    # NDC (-1,-1), (3,-1), (-1,3): hypotenuse x + y = 2 passes the viewport's corner, so every
    # centre of the 8x8 viewport is inside although two vertices are far outside it.
    fr = rasterize(ortho([[-1, -1], [3, -1], [-1, 3]]), [[0, 1, 2]], 8, 8)
    assert len(fr.pixel) == 64 and (fr.pixel == np.arange(64)).all()


def test_depth_on_the_far_plane_fails_gl_less():
    # window depth exactly 1.0 is not < the cleared 1.0
    assert len(rasterize(ortho([[-1, -1, 1], [1, -1, 1], [-1, 1, 1]]), [[0, 1, 2]], 8, 8).pixel) == 0


def test_near_plane_clipping_of_a_triangle_reaching_behind_the_eye():
    # Floor y = -.5 in eye space, from z = -3 out to a vertex at z = +1 behind the eye (w = -1).
    # Near plane z = -1.  The visible part projects to the trapezoid with NDC corners
    # A' = (-1/3, -1/6), B' = (1/3, -1/6) (the z = -3 edge) and (±.5, -.5) (where the side
    # edges cross the near plane): inside iff -.5 < Y < -1/6 and |X| < 1/4 - Y/2.
    eye = np.array([[-1, -0.5, -3], [1, -0.5, -3], [0, -0.5, 1]])
    proj = frustum(1, 10)
    n = 64
    fr = rasterize(to_clip(proj, eye), [[0, 1, 2]], n, n)
    c, y = np.meshgrid(np.arange(n), np.arange(n))
    X, Y = (2 * c + 1) / n - 1, (2 * y + 1) / n - 1
    dist = np.minimum.reduce([Y + 0.5, -1 / 6 - Y, 0.25 - Y / 2 - np.abs(X)])
    cov = fr.coverage()[::-1]                                   # index by GL row y
    assert (cov[dist > 1e-9]).all() and not cov[dist < -1e-9].any()
    assert 0 < cov.sum() < n * n / 4
    # Attributes: the eye point seen through centre (X, Y) on the floor is z = .5 / Y,
    # x = -X z (since X = x / -z), and its depth is (ndc_z + 1)/2, ndc_z = 11/9 + 20/(9 z).
    X, Y = pixel_ndc(fr)
    z = 0.5 / Y
    pos = interpolate(fr, [[0, 1, 2]], eye)
    assert np.allclose(pos, np.c_[-X * z, np.full_like(z, -0.5), z], atol=1e-9)
    assert np.allclose(fr.depth, (11 / 9 + 20 / (9 * z) + 1) / 2, atol=1e-12)
    assert (fr.tri == 0).all() and np.allclose(fr.bary.sum(1), 1)
    # Seen from above with this vertex order the triangle winds clockwise on screen:
    # det[x y w] of the clip vertices (-1,-.5,3), (1,-.5,3), (0,-.5,-1) = -4 < 0.
    assert not fr.front.any()


def test_chunking_does_not_change_the_result(monkeypatch):
    # A small sphere-ish fan mesh plus a screen-filling quad, with chunks of 50 candidates.
    k = 24
    ang = np.arange(k) * 2 * np.pi / k
    eye = np.vstack([[0, 0, -3], np.c_[np.cos(ang), np.sin(ang), np.full(k, -3.5)],
                     [[-8, -8, -6], [8, -8, -6], [8, 8, -6], [-8, 8, -6]]])
    tris = [[0, 1 + i, 1 + (i + 1) % k] for i in range(k)] + [[k + 1, k + 2, k + 3], [k + 1, k + 3, k + 4]]
    clip = to_clip(frustum(), eye)
    ref = rasterize(clip, tris, 40, 30)
    assert len(ref.pixel) == 40 * 30
    monkeypatch.setattr(raster, "CHUNK", 50)
    got = rasterize(clip, tris, 40, 30)
    for name in ("pixel", "tri", "bary", "front", "depth"):
        assert np.array_equal(getattr(ref, name), getattr(got, name)), name


def test_screen_filling_quad_at_512():
    quad = ortho([[-1, -1], [1, -1], [1, 1], [-1, 1]])
    fr = rasterize(quad, [[0, 1, 2], [0, 2, 3]], 512, 512)
    assert (fr.pixel == np.arange(512 * 512)).all()


def brute_force(clip, tris, width, height):
    """Per-sample reference for triangles inside the near and far planes: every pixel centre
    of a triangle's box against its three edges, defined as the rasteriser defines them, then
    GL_LESS with the earlier triangle winning equal depths.  -> {pixel: (tri, depth)}."""
    v = np.asarray(clip, float)[np.asarray(tris)]
    inv_w = 1.0 / v[..., 3]
    wx = (v[..., 0] * inv_w + 1.0) * 0.5 * width
    wy = (v[..., 1] * inv_w + 1.0) * 0.5 * height
    wz = (v[..., 2] * inv_w + 1.0) * 0.5
    cx, cy = np.meshgrid(np.arange(width) + 0.5, np.arange(height) + 0.5)
    best = {}
    for t in range(len(v)):
        edges = []
        for i in range(3):
            a = (wx[t, (i + 1) % 3], wy[t, (i + 1) % 3])
            b = (wx[t, (i + 2) % 3], wy[t, (i + 2) % 3])
            (x0, y0), (x1, y1) = sorted([a, b])                 # from the lexicographically smaller
            edges.append((x0, y0, x1 - x0, y1 - y0, -1.0 if b < a else 1.0))
        x0, y0, dx, dy, flip = edges[0]
        area2 = flip * (dx * (wy[t, 0] - y0) - dy * (wx[t, 0] - x0))
        if not np.isfinite(area2) or area2 == 0:
            continue
        inside = (cx >= np.ceil(wx[t].min() - 0.5)) & (cx - 0.5 <= np.floor(wx[t].max() - 0.5)) \
            & (cy >= np.ceil(wy[t].min() - 0.5)) & (cy - 0.5 <= np.floor(wy[t].max() - 0.5))
        coef = []
        for x0, y0, dx, dy, flip in edges:
            sgn = flip * np.sign(area2)
            A, B, C = -sgn * dy, sgn * dx, sgn * (dy * x0 - dx * y0)
            e = A * cx + (B * cy + C)
            inside &= (e > 0) | ((e == 0) & ((A > 0) | ((A == 0) & (B < 0))))
            coef.append((A, B, C))
        dz1, dz2 = (wz[t, 1] - wz[t, 0]) / abs(area2), (wz[t, 2] - wz[t, 0]) / abs(area2)
        gx, gy = dz1 * coef[1][0] + dz2 * coef[2][0], dz1 * coef[1][1] + dz2 * coef[2][1]
        g0 = wz[t, 0] + (dz1 * coef[1][2] + dz2 * coef[2][2])
        depth = np.maximum((g0 + gy * cy) + gx * cx, 0.0)
        for r, c in zip(*np.nonzero(inside)):
            pixel = (height - 1 - r) * width + c
            if depth[r, c] < best.get(pixel, (None, 1.0))[1]:
                best[pixel] = (t, depth[r, c])
    return best


@pytest.mark.parametrize("seed", range(12))
def test_spans_take_exactly_the_samples_a_per_sample_edge_test_takes(seed):
    # Vertices on the half-pixel grid (edges through pixel centres, horizontal, vertical and
    # diagonal ones), or nudged off it by ~1e-9, or nearly horizontal, with perspective w and
    # equal depths: the exact span ends must agree with the brute-force test everywhere.
    rng = np.random.default_rng(seed)
    width, height, n = 23, 17, 40
    win = rng.integers(-6, 2 * max(width, height) + 6, size=(3 * n, 2)) / 2.0
    win[: n] += rng.choice([0, 1e-9, -1e-9], size=(n, 2))
    win[n: 2 * n: 3, 1] = win[n + 1: 2 * n + 1: 3, 1] + rng.normal(size=len(win[n: 2 * n: 3])) * 1e-7
    ndc_z = rng.choice([0.0, 0.25, -0.5], size=3 * n) if seed % 2 else rng.uniform(-1, 1, 3 * n)
    w = rng.uniform(0.5, 2.0, 3 * n) if seed % 3 == 0 else np.ones(3 * n)
    clip = np.c_[2 * win[:, 0] / width - 1, 2 * win[:, 1] / height - 1, ndc_z, np.ones(3 * n)] * w[:, None]
    tris = np.arange(3 * n).reshape(-1, 3)
    fr = rasterize(clip, tris, width, height)
    ref = brute_force(clip, tris, width, height)
    assert list(fr.pixel) == sorted(ref)
    assert [int(t) for t in fr.tri] == [ref[p][0] for p in sorted(ref)]
    assert (fr.depth == [ref[p][1] for p in sorted(ref)]).all()


def test_bands_and_overdraw_do_not_change_the_result(monkeypatch):
    # Forty overlapping screen-sized quads, half of them at equal depths: with tiny chunks
    # every band is one row and the samples behind the buffer get dropped on the way.
    rng = np.random.default_rng(3)
    quad = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1.0]])
    z = np.r_[rng.choice([0.1, 0.3, -0.2], size=20), rng.uniform(-0.9, 0.9, 20)]
    clip = np.concatenate([np.c_[quad * rng.uniform(0.5, 1.5), np.full(4, zz), np.ones(4)] for zz in z])
    tris = np.concatenate([[[4 * i, 4 * i + 1, 4 * i + 2], [4 * i, 4 * i + 2, 4 * i + 3]] for i in range(40)])
    ref = rasterize(clip, tris, 32, 24)
    monkeypatch.setattr(raster, "CHUNK", 16)
    got = rasterize(clip, tris, 32, 24)
    for name in ("pixel", "tri", "bary", "front", "depth"):
        assert np.array_equal(getattr(ref, name), getattr(got, name)), name
    brute = brute_force(clip, tris, 32, 24)
    assert [int(t) for t in ref.tri] == [brute[p][0] for p in sorted(brute)]


def test_early_depth_test_drops_only_samples_that_cannot_show(monkeypatch):
    # A closed sphere seen in perspective (its back faces behind its front faces: the early
    # depth test drops them before their spans are made), a back face in front of it, and a
    # back face drawn first at exactly the depth of a front face after it (the back face wins
    # the tie, so it must not be dropped): the brute-force per-sample test agrees everywhere,
    # with the default bands and with one-row bands and narrow blocks (where most back faces
    # are dropped).
    slices, stacks, width, height = 16, 10, 96, 72
    theta, phi = np.meshgrid(np.linspace(0, 2 * np.pi, slices, endpoint=False), np.linspace(0, np.pi, stacks + 1))
    eye = np.c_[(np.sin(phi) * np.cos(theta)).ravel(), (np.sin(phi) * np.sin(theta)).ravel(),
                (np.cos(phi)).ravel() - 2.2]
    tris = []
    for i in range(stacks):
        for j in range(slices):
            a, b = i * slices + j, i * slices + (j + 1) % slices
            tris += [[a, a + slices, b], [b, a + slices, b + slices]]
    clip = to_clip(frustum(1.0, 10.0), eye)
    flat = ortho([[-0.95, -0.95, 0.5], [-0.2, -0.95, 0.5], [-0.95, -0.2, 0.5],     # front, at z 0.5
                  [-0.7, -0.7, 0.5], [-0.7, -0.5, 0.5], [-0.5, -0.7, 0.5],        # back, within it
                  [0.1, 0.1, -0.99], [0.1, 0.6, -0.99], [0.6, 0.1, -0.99]])        # back, nearest
    n = len(clip)
    clip = np.vstack([clip, flat])
    tris = np.array([[n + 3, n + 4, n + 5]] + tris + [[n, n + 1, n + 2], [n + 6, n + 7, n + 8]])
    ref = brute_force(clip, tris, width, height)
    for chunk, block in ((raster.CHUNK, raster.BLOCK), (16, 4)):
        monkeypatch.setattr(raster, "CHUNK", chunk)
        monkeypatch.setattr(raster, "BLOCK", block)
        fr = rasterize(clip, tris, width, height)
        assert not fr.front[fr.tri == 0].any() and (fr.tri == 0).sum() > 20       # the tie: the back face
        assert (fr.tri == len(tris) - 1).sum() > 100
        assert list(fr.pixel) == sorted(ref)
        assert [int(t) for t in fr.tri] == [ref[p][0] for p in sorted(ref)]
        assert (fr.depth == [ref[p][1] for p in sorted(ref)]).all()


def test_sphere_coverage_equals_mesa_at_odd_sizes(gl):
    """At odd sizes the sphere's meridians at y = 0 run within rounding of a row of pixel centres
    (window y 62.49999999999999 against 62.5 at 125 x 125): a bounding box cut from the vertices
    left those samples to neither neighbour (7 holes at 125, 2 to 6 at the others); real GL
    covers every one."""
    from gl_lighting.core import render, scene as sc

    s = sc.load(Path(__file__).resolve().parents[1] / "presets" / "scenes" / "redbook-5-2-sphere.json")
    for size in (61, 63, 125, 127):
        s.viewport = (size, size)
        mesa = gl.triangle_ids(s) >= 0
        ours = render.render(s).coverage
        assert not (mesa & ~ours).any(), f"{size}: {(mesa & ~ours).sum()} pixels Mesa covers and the reference does not"
        assert not (ours & ~mesa).any(), size
