"""The "face_seam" rule (render.excluded): a pixel centre on an edge that faces of different
colours share is left out of comparisons, since which face shows there is each rasteriser's tie
rule (GL 2.1 §3.5.1 only forbids both neighbours taking it).

The cube is hand-built so that one of its edges lies exactly on a row of pixel centres: a cube
of size 1 (corners at ±0.5) under the exact matrix [[1,0,0],[0,1,-1],[0,1,1]] (a 45° turn about
x, scaled by √2), so its front edge (y, z) = (0.5, 0.5) lands on y = 0 exactly, z = 1, in an
ortho view [-1.5, 1.5]² of 31×31 pixels. y = 0 is window y = 15.5, pixel row 15 from the top; the
edge runs over x ∈ [-0.5, 0.5], window x ∈ [10.33, 20.67], so the centres of columns 10 to 20
lie on it. The top face above it and the front face below it are lit differently.
"""
from __future__ import annotations

import numpy as np
import pytest

from gl_lighting.core import compare, render, seams
from gl_lighting.core.scene import scene_from_dict

ROW, COLS = 15, range(10, 21)  # the edge's pixels, worked out above
TURN_X = [[1, 0, 0, 0], [0, 1, -1, 0], [0, 1, 1, 0], [0, 0, 0, 1]]
TURN_Y = [[1, 0, 1, 0], [0, 1, 0, 0], [-1, 0, 1, 0], [0, 0, 0, 1]]  # the same edge upright: column 15


def cube_scene(matrix, mesh=None):
    return scene_from_dict(cube_dict(matrix, mesh))


def cube_dict(matrix, mesh=None) -> dict:
    return {
        "format": "gl-lighting-scene", "version": 1, "viewport": [31, 31],
        "projection": {"ortho": [-1.5, 1.5, -1.5, 1.5, -10, 10]}, "normal_mode": "normalize",
        "lights": [{"position": [1, 2, 3, 0]}, {"position": [-3, -1, 2, 0], "diffuse": [0.2, 0.6, 0.9, 1]}],
        "materials": {"m": {"front": {"diffuse": [0.8, 0.5, 0.3, 1]}}},
        "objects": [{"name": "cube", "material": "m", "mesh": mesh or {"cube": {"size": 1.0}},
                     "transform": [{"matrix": matrix}]}]}


def pixels(mask):
    return {tuple(p) for p in np.argwhere(mask).tolist()}


@pytest.mark.parametrize("method", ["smooth", "pixel"])
def test_the_cube_edge_on_a_row_of_centres_is_a_seam(method):
    ref = render.render(cube_scene(TURN_X), method)
    assert pixels(ref.seam) == {(ROW, c) for c in COLS}
    out = render.excluded(ref, ref.coverage, method)
    # the two end pixels touch the silhouette: not interior, so not counted as excluded either
    assert pixels(out["face_seam"]) == {(ROW, c) for c in COLS[1:-1]}
    assert not out["flat_edge"].any()
    mask = render.comparable(ref, ref.coverage, method)
    interior = compare.interior_mask(ref.coverage)
    assert mask.sum() == interior.sum() - 9
    assert mask[ROW - 1, 11:20].all() and mask[ROW + 1, 11:20].all()  # its neighbours are compared


def test_an_upright_edge_through_centres_is_a_seam_too():
    ref = render.render(cube_scene(TURN_Y), "smooth")
    assert pixels(ref.seam) == {(r, 15) for r in COLS}


def test_mesa_takes_the_other_face_there_and_only_the_seam_is_left_out(gl):
    """The tie really differs: Mesa draws the other face along the whole edge, so without the
    rule these 9 interior pixels would fail; every other interior pixel is compared and agrees."""
    s = cube_scene(TURN_X)
    ref = render.render(s, "smooth")
    mesa, mesa_tri = gl.render(s, "smooth"), gl.triangle_ids(s)
    interior = compare.interior_mask(ref.coverage & (mesa[..., 3] > 0))
    other = interior & (mesa_tri != ref.triangle)
    assert pixels(other) == {(ROW, c) for c in COLS[1:-1]}
    assert compare.compare(ref.rgba, mesa, interior).max_error_255 > 10  # a false failure without the rule
    mask = render.comparable(ref, mesa[..., 3] > 0, "smooth")
    assert pixels(interior & ~mask) == pixels(other)
    assert compare.compare(ref.rgba, mesa, mask).max_error_255 <= 0.05


def test_flat_edges_are_their_own_rule():
    ref = render.render(cube_scene(TURN_X), "flat")
    out = render.excluded(ref, ref.coverage, "flat")
    assert not out["face_seam"].any()
    assert pixels(out["flat_edge"]) >= {(ROW, c) for c in COLS[1:-1]}


def test_a_shared_edge_of_one_colour_is_no_seam():
    """The same square front face drawn as two triangles sharing two vertices, and as two
    triangles with each vertex duplicated (same normal, same colour): their diagonal runs
    through pixel centres (it is an edge), but nothing there changes colour."""
    p = [[-0.5, -0.5, 0], [0.5, -0.5, 0], [0.5, 0.5, 0], [-0.5, 0.5, 0]]
    n = [[0, 0, 1]] * 4
    shared = {"inline": {"positions": p, "normals": n, "triangles": [[0, 1, 2], [0, 2, 3]]}}
    split = {"inline": {"positions": p[:3] + [p[0], p[2], p[3]], "normals": n + n[:2],
                        "triangles": [[0, 1, 2], [3, 4, 5]]}}
    identity = np.eye(4).tolist()
    for mesh in (shared, split):
        ref = render.render(cube_scene(identity, mesh), "smooth")
        assert ref.edge[10:21, 10:21].any()
        assert not ref.seam.any()


def test_points_are_told_apart_by_every_bit():
    """Equal clip rows share an id; rows differing in signs only (a sphere's (x, y) and (-x, -y),
    which a linear hash of the bits confuses) or in the sign of a zero do not."""
    rows = np.array([[0.25, -0.5, 0.75, 1.0], [-0.25, 0.5, 0.75, 1.0], [0.25, -0.5, 0.75, 1.0],
                     [0.0, 1.0, 2.0, 3.0], [-0.0, 1.0, 2.0, 3.0], [1e-300, 2.0, 3.0, 4.0]])
    point, shared = seams._points(rows)
    assert point[0] == point[2] and len(set(point.tolist())) == 5
    assert shared.tolist() == [True, False, True, False, False, False]
