"""A render's masks are computed when first read (render.Image), and colours are interpolated by
planes per primitive (raster._Setup.shade): a colour-only render equals the full one, each mask
equals what is worked out by hand, and the planes agree with the barycentric closed form."""
from __future__ import annotations

import pickle
import threading
import time

import numpy as np
import pytest

from gl_lighting.core import raster, render
from gl_lighting.core.lazy import Later, Lazy, pending
from gl_lighting.core.scene import scene_from_dict

# 8x8 viewport, glOrtho(-1, 1, -1, 1, -1, 1): window x = 4 (ndc x + 1). Object "a": window
# (0.5, 0.5), (7.5, 0.5), (0.5, 7.5), counter-clockwise. Its left edge runs through the centres
# of column 0 and is taken (inward normal points right), its bottom edge through those of row
# y = 0 and is not (points up), the hypotenuse through c + y = 7, not taken (points left). So
# it covers c >= 0, y >= 1, c + y <= 6, and its barycentric opposite the left edge, c / 7, is 0
# on column 0 only. Object "b": window (8, 0), (0, 8), (8, 8), clockwise (a back face), covers
# c + y >= 7 (the diagonal's centres, its inward normal pointing right), and those centres lie
# on its edge.
A = [[-0.875, -0.875, 0], [0.875, -0.875, 0], [-0.875, 0.875, 0]]
B = [[1, -1, 0], [-1, 1, 0], [1, 1, 0]]


def two_triangles(**extra) -> dict:
    mesh = lambda p: {"inline": {"positions": p, "normals": [[0, 0, 1]] * 3, "triangles": [[0, 1, 2]]}}  # noqa: E731
    return {"format": "gl-lighting-scene", "version": 1, "viewport": [8, 8], "lighting": False,
            "projection": {"ortho": [-1, 1, -1, 1, -1, 1]},
            "objects": [{"name": "a", "mesh": mesh(A), "color": [0.2, 0.4, 0.6, 1]},
                        {"name": "b", "mesh": mesh(B), "color": [0.9, 0.1, 0.3, 1]}], **extra}


def by_hand():
    c, y = np.meshgrid(np.arange(8), np.arange(8))
    a = (y >= 1) & (c + y <= 6)
    b = c + y >= 7
    on_edge = (a & (c == 0)) | (b & (c + y == 7))
    return a[::-1], b[::-1], on_edge[::-1]  # image rows: row 0 = the top, GL row 7


def test_each_mask_as_worked_out_by_hand():
    a, b, on_edge = by_hand()
    img = render.render(scene_from_dict(two_triangles()))
    assert (img.coverage == (a | b)).all()
    assert (img.object_id == np.where(a, 0, np.where(b, 1, -1))).all()
    assert (img.triangle == np.where(a, 0, np.where(b, 1, -1))).all()
    assert (img.front == a).all()  # b winds clockwise in window space
    assert (img.edge == on_edge).all()
    assert not img.seam.any()  # no edge is shared
    assert np.allclose(img.rgba[a], [0.2, 0.4, 0.6, 1]) and np.allclose(img.rgba[b], [0.9, 0.1, 0.3, 1])
    assert np.allclose(img.rgba[~(a | b)], [0, 0, 0, 0])


def sphere_and_cube() -> dict:
    """Several methods, two-sided lighting, a seam-bearing cube and a triangle crossing the near
    plane (clipped pieces), in perspective."""
    return {"format": "gl-lighting-scene", "version": 1, "viewport": [61, 47],
            "projection": {"perspective": [50.0, None, 1.0, 20.0]},
            "view": [{"look_at": {"eye": [0, 0, 4], "center": [0, 0, 0], "up": [0, 1, 0]}}],
            "light_model": {"two_side": True}, "lights": [{"position": [1, 2, 3, 0]}],
            "materials": {"m": {"front": {"diffuse": [0.8, 0.5, 0.3, 1]}, "back": {"diffuse": [0.1, 0.7, 0.2, 1]}}},
            "objects": [{"name": "sphere", "material": "m", "mesh": {"sphere": {"radius": 0.9, "slices": 24, "stacks": 16}},
                         "transform": [{"translate": [-0.6, 0, 0]}]},
                        {"name": "cube", "material": "m", "mesh": {"cube": {"size": 1.0}},
                         "transform": [{"translate": [0.9, 0.2, 0]}, {"rotate": [30, 1, 1, 0]}]},
                        {"name": "floor", "material": "m",
                         "mesh": {"inline": {"positions": [[-3, -1, -4], [3, -1, -4], [0, -1, 6]],
                                             "normals": [[0, 1, 0]] * 3, "triangles": [[0, 1, 2]]}}}]}


def seam_cube() -> dict:
    """A cube whose front edge lies on a row of pixel centres (as in test_seam_ties), beside a
    flat quad and a per-pixel sphere."""
    s = sphere_and_cube()
    s.update(viewport=[31, 31], projection={"ortho": [-1.5, 1.5, -1.5, 1.5, -10, 10]}, view=[], normal_mode="normalize")
    s["objects"][1]["transform"] = [{"matrix": [[1, 0, 0, 0], [0, 1, -1, 0], [0, 1, 1, 0], [0, 0, 0, 1]]}]
    s["objects"][0]["transform"] = [{"translate": [-1.2, 1.2, 0]}]
    s["objects"][2]["mesh"]["inline"]["positions"] = [[-1.5, -1.5, -2], [1.5, -1.5, -2], [-1.5, -0.8, -2]]
    return s


@pytest.mark.parametrize("scene", [sphere_and_cube, seam_cube])
def test_a_colour_only_render_equals_the_full_one(scene):
    s = scene_from_dict(scene())
    methods = ("pixel", "smooth", "flat")
    full = render.render(s, methods).resolve()
    assert full.edge.any() and len(np.unique(full.object_id)) == 4
    assert full.seam.any() == (scene is seam_cube)
    colour_only = render.render(s, methods)
    assert np.array_equal(colour_only.rgba, full.rgba)
    for name in render.Image.MASKS:  # each read alone, in a render of its own, as resolve() gives it
        alone = getattr(render.render(s, methods), name)
        assert alone.dtype == getattr(full, name).dtype and np.array_equal(alone, getattr(full, name)), name
    back = pickle.loads(pickle.dumps(colour_only))  # as the checker's forked reference hands it back
    for name in ("rgba",) + render.Image.MASKS:
        assert np.array_equal(getattr(back, name), getattr(full, name)), name
    assert back.methods == methods


def closed_form(clip, tris, frags, values):
    """Perspective-correct interpolation at the fragments' pixel centres in long double, from the
    clip coordinates: barycentrics of window space weighted by 1/w (GL 2.1 eq. 3.6)."""
    L = np.longdouble
    v = np.asarray(clip, L)[np.asarray(tris)[frags.tri]]
    iw = 1 / v[..., 3]
    wx, wy = (v[..., 0] * iw + 1) * frags.width / L(2), (v[..., 1] * iw + 1) * frags.height / L(2)
    row, col = np.divmod(frags.pixel, frags.width)
    px, py = col + L(0.5), frags.height - row - L(0.5)
    e = np.stack([(wx[:, (i + 2) % 3] - wx[:, (i + 1) % 3]) * (py - wy[:, (i + 1) % 3])
                  - (wy[:, (i + 2) % 3] - wy[:, (i + 1) % 3]) * (px - wx[:, (i + 1) % 3]) for i in range(3)], 1) * iw
    b = e / e.sum(1, keepdims=True)
    return np.einsum("ki,kic->kc", b, np.asarray(values, L)[np.asarray(tris)[frags.tri]])


def test_planes_agree_with_the_closed_form_and_the_barycentrics():
    rng = np.random.default_rng(5)
    eye = np.c_[rng.uniform(-2, 2, (300, 2)), rng.uniform(-8, -1.5, 300)]
    tris = rng.integers(0, 300, (200, 3))
    proj = np.array([[1.2, 0, 0, 0], [0, 1.6, 0, 0], [0, 0, -1.2, -2.2], [0, 0, -1, 0]])  # near 1, far 11
    clip = np.c_[eye, np.ones(300)] @ proj.T
    values = rng.uniform(0, 1, (300, 4))
    frags = raster.rasterize(clip, tris, 53, 41)
    planes = raster.interpolate(frags, tris, values)
    exact = closed_form(clip, tris, frags, values)
    assert len(frags.pixel) > 1000
    assert np.abs(planes - exact).max() < 1e-12
    assert np.abs(planes - raster.interpolate_barycentric(frags, tris, values)).max() < 1e-12
    # a triangle reaching behind the eye: interpolated over its clipped pieces
    eye = np.array([[-1, -0.5, -3], [1, -0.5, -3], [0, -0.5, 1]])
    clip = np.c_[eye, np.ones(3)] @ proj.T
    frags = raster.rasterize(clip, [[0, 1, 2]], 64, 64)
    assert (frags.setup.piece >= 0).all() and len(frags.pixel) > 100
    got = raster.interpolate(frags, [[0, 1, 2]], eye)
    assert np.abs(got - raster.interpolate_barycentric(frags, [[0, 1, 2]], eye)).max() < 1e-12
    # the eye point seen through each centre lies on the floor y = -0.5 and projects back onto it
    assert np.abs(got[:, 1] + 0.5).max() < 1e-13


def test_planes_of_only_the_primitives_that_won_fragments_agree_with_the_closed_form():
    # many more primitives than fragments (a dense mesh in a small viewport), some of them clipped
    # pieces of triangles reaching behind the eye: planes are made for the winners alone
    rng = np.random.default_rng(11)
    n = 6000
    centre = np.c_[rng.uniform(-2, 2, (n, 2)), rng.uniform(-8, -2, n)]
    eye = np.repeat(centre, 3, axis=0) + rng.normal(scale=0.05, size=(3 * n, 3))
    eye = np.vstack([eye, [[-1, -0.5, -3], [1, -0.5, -3], [0, -0.5, 1], [-1, 0.4, -2], [1, 0.5, -2], [0, 0.45, 2]]])
    tris = np.vstack([np.arange(3 * n).reshape(-1, 3), [[3 * n, 3 * n + 1, 3 * n + 2], [3 * n + 3, 3 * n + 4, 3 * n + 5]]])
    proj = np.array([[1.2, 0, 0, 0], [0, 1.6, 0, 0], [0, 0, -1.2, -2.2], [0, 0, -1, 0]])
    clip = np.c_[eye, np.ones(len(eye))] @ proj.T
    values = rng.uniform(0, 1, (len(eye), 3))
    frags = raster.rasterize(clip, tris, 37, 29)
    assert 2 * len(frags.pixel) < len(frags.setup.src) and (frags.setup.piece[frags.prim] >= 0).any()
    got = raster.interpolate(frags, tris, values)
    assert np.abs(got - closed_form(clip, tris, frags, values)).max() < 1e-12
    assert np.abs(got - raster.interpolate_barycentric(frags, tris, values)).max() < 1e-12


def test_a_field_read_by_two_threads_at_once_is_computed_once():
    calls = []

    class Holder:
        field = Lazy()

    def slow():
        calls.append(1)
        time.sleep(0.05)
        return np.arange(3)

    h = Holder()
    h.field = Later(slow)
    threads = [threading.Thread(target=lambda: h.field) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(calls) == 1 and np.array_equal(h.field, [0, 1, 2]) and not pending(h, ["field"])
