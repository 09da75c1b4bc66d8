"""A generated shape's edges, written for Blender instead of found by it (core/grid_edges.py):
the edges Blender's calc_edges would find, checked here against the triangles themselves and
against counts worked by hand (Euler's V - E + F: 2 for a sphere, 0 for a torus, 1 for a plane)."""
import dataclasses

import numpy as np
import pytest

from gl_lighting.core import meshes

SHAPES = {
    "sphere 3x2": (meshes.sphere(1.0, 3, 2), 3 * 3 * 1),
    "sphere 3x3": (meshes.sphere(1.0, 3, 3), 3 * 3 * 2),
    "sphere 20x16": (meshes.sphere(1.0, 20, 16), 3 * 20 * 15),
    "sphere 7x9": (meshes.sphere(0.5, 7, 9), 3 * 7 * 8),
    "torus 3x3": (meshes.torus(0.2, 1.0, 3, 3), 3 * 3 * 3),
    "torus 8x15": (meshes.torus(0.275, 0.85, 8, 15), 3 * 8 * 15),
    "torus 5x4": (meshes.torus(0.3, 1.0, 5, 4), 3 * 5 * 4),
    "plane 1x1": (meshes.plane(1, 1, 1, 1), 1 * 2 + 1 * 2 + 1),
    "plane 4x5": (meshes.plane(2, 3, 4, 5), 4 * 6 + 5 * 5 + 4 * 5),
    "plane 1x6": (meshes.plane(1, 2, 1, 6), 1 * 7 + 6 * 2 + 6),
}


def corner_pairs(triangles):
    """(3T, 2): each corner and the next corner of its triangle."""
    t = np.asarray(triangles)
    return np.stack([t.ravel(), t[:, [1, 2, 0]].ravel()], axis=1)


@pytest.mark.parametrize("name", SHAPES)
def test_the_edges_are_the_triangles_sides_each_once_and_each_corner_names_its_own(name):
    mesh, count = SHAPES[name]
    edges, corner_edges = mesh.known_edges.of(mesh.triangles)
    assert edges.dtype == np.int32 and corner_edges.dtype == np.int32
    assert edges.shape == (count, 2) and corner_edges.shape == mesh.triangles.shape
    sides = {tuple(sorted(p)) for p in corner_pairs(mesh.triangles).tolist()}
    as_pairs = [tuple(sorted(e)) for e in edges.tolist()]
    assert len(set(as_pairs)) == len(as_pairs) == len(sides) and set(as_pairs) == sides
    # corner k of a triangle owns the edge to corner k+1, as Blender's corner_edge does
    owned = np.sort(edges[corner_edges.ravel()], axis=1)
    assert np.array_equal(owned, np.sort(corner_pairs(mesh.triangles), axis=1))
    assert len(mesh.positions) - count + len(mesh.triangles) == {"sphere": 2, "torus": 0, "plane": 1}[name.split()[0]]


def test_the_one_cell_plane_by_hand():
    mesh = meshes.plane(1, 1, 1, 1)
    assert mesh.triangles.tolist() == [[0, 1, 2], [1, 3, 2]]  # vertices 0 1 on row 0, 2 3 on row 1
    edges, corner_edges = mesh.known_edges.of(mesh.triangles)
    assert edges.tolist() == [[0, 1], [2, 3], [0, 2], [1, 3], [1, 2]]  # along the rows, across, the diagonal
    assert corner_edges.tolist() == [[0, 4, 2], [3, 1, 4]]  # 0→1, 1→2, 2→0; 1→3, 3→2, 2→1


def test_other_triangles_and_shapes_without_a_grid_get_no_edges_and_blender_finds_them():
    sphere = meshes.sphere(1.0, 8, 6)
    turned = dataclasses.replace(sphere, triangles=sphere.triangles[:, [1, 2, 0]])
    assert turned.known_edges.of(turned.triangles) is None  # the edges were made for the other array
    assert sphere.known_edges.of(sphere.triangles.copy()) is None
    assert meshes.cube(1.0).known_edges is None
    inline = meshes.mesh_from_spec("m", {"inline": {"positions": [[0, 0, 0], [1, 0, 0], [0, 1, 0]],
                                                    "normals": [[0, 0, 1]] * 3, "triangles": [[0, 1, 2]]}})
    assert inline.known_edges is None


def test_a_shape_from_the_cache_hands_out_edges_of_its_own_triangles():
    spec = {"plane": {"size": [1.0, 1.0], "divisions": [3, 2]}}
    a, b = meshes.mesh_from_spec("a", spec), meshes.mesh_from_spec("b", spec)
    assert a.triangles is b.triangles
    ea, ca = a.known_edges.of(a.triangles)
    eb, cb = b.known_edges.of(b.triangles)
    assert np.array_equal(ea, eb) and np.array_equal(ca, cb) and ea is not eb  # made afresh, never shared
