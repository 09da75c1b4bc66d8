"""The edges of the generated shapes, as Blender's meshes store them (bpy-free).

A Blender mesh holds its edges (vertex pairs) and, for each face corner, the edge from that
corner to the next one of its face. Given faces alone, Blender finds both with hash maps over
every corner (`Mesh.update(calc_edges=True)`): 0.3-0.5 s of the import of a 1M-vertex plane
on this project's 2-core machine, and as long again in the second core's time. The shapes of
core/meshes.py are grids, and a grid's edges follow from its rows and columns, so they are
written out here in a few array operations (for shapes of 2,048 triangles and more: below,
Blender's own search is the quicker); meshes from a file (inline) are left to Blender.

Numbering, for a grid of `rows` cells by `cells` = cols (wrapped) or cols - 1 cells per row:
the edges along each vertex row first, then those between rows (one per column), then each
cell's diagonal from its corner (i, j+1) to (i+1, j): the diagonal a GL_TRIANGLE_STRIP's
split draws (meshes._grid_triangles).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np


@dataclass(frozen=True)
class KnownEdges:
    """How to make the edges of one triangle array (the very array, not an equal one): `make()`
    returns (edges (E, 2), corner_edges (T, 3)), int32, corner k of a triangle owning the edge to
    its corner k+1 (mod 3)."""
    triangles: np.ndarray
    make: Callable[[], tuple[np.ndarray, np.ndarray]]

    def of(self, triangles: np.ndarray):
        """(edges, corner_edges) of `triangles`, or None where they are not the array these were
        made for (a mesh whose triangles were replaced, as import_plan.provoking_last does)."""
        return self.make() if triangles is self.triangles else None


def grid(rows: int, cols: int, wrap_cols: bool, wrap_rows: bool, first: int, row_stride: int,
         reversed_winding: bool = False, edges_out: np.ndarray | None = None, corners_out: np.ndarray | None = None):
    """(edges, corner_edges) of meshes._grid_triangles(rows, cols, wrap_cols, index) for the
    vertex numbering index(i, j) = first + (i mod rows, where wrap_rows) * row_stride + j: per
    cell (a, c, b) then (b, c, d), a = (i, j), b = (i, j+1), c = (i+1, j), d = (i+1, j+1);
    reversed_winding: of those triangles drawn (x, z, y) instead of (x, y, z), whose corners'
    edges x→z, z→y, y→x are the unreversed e2, e1, e0. wrap_rows: vertex row `rows` is row 0
    again (a torus). Written into edges_out / corners_out where given. Every value is a row's
    term plus a column's, added straight into the output (no array of the grid's size besides).
    Wrapped, cols and rows must be >= 3: fewer would give two edges one vertex pair."""
    cells = cols if wrap_cols else cols - 1
    vertex_rows = rows if wrap_rows else rows + 1
    n_along, n_across, n_diagonal = grid_counts(rows, cols, wrap_cols, wrap_rows)
    edges = np.empty((n_along + n_across + n_diagonal, 2), np.int32) if edges_out is None else edges_out
    corner = np.empty((rows * cells * 2, 3), np.int32) if corners_out is None else corners_out
    i = np.arange(vertex_rows + 1, dtype=np.int32)[:, None]
    row = first + (i % rows if wrap_rows else i) * row_stride  # index(i, 0), rows 0 .. vertex_rows
    j, jc = np.arange(cells, dtype=np.int32), np.arange(cols, dtype=np.int32)
    jn = (j + 1) % cols
    along = edges[:n_along].reshape(vertex_rows, cells, 2)
    np.add(row[:vertex_rows], j, out=along[..., 0])
    np.add(row[:vertex_rows], jn, out=along[..., 1])
    across = edges[n_along:n_along + n_across].reshape(rows, cols, 2)
    np.add(row[:rows], jc, out=across[..., 0])
    np.add(row[1:rows + 1], jc, out=across[..., 1])
    diagonal = edges[n_along + n_across:].reshape(rows, cells, 2)
    np.add(row[:rows], jn, out=diagonal[..., 0])
    np.add(row[1:rows + 1], j, out=diagonal[..., 1])

    i = i[:rows]
    terms = (  # (the row's term, the column's) of each corner's edge: a→c, c→b, b→a, b→c, c→d, d→b
        (n_along + i * cols, j),  # across, column j
        (n_along + n_across + i * cells, j),  # the cell's diagonal
        (i * cells, j),  # along row i
        (n_along + n_across + i * cells, j),
        (((i + 1) % vertex_rows) * cells, j),  # along row i+1
        (n_along + i * cols, jn))  # across, column j+1
    out = corner.reshape(rows, cells, 2, 3)
    order = (2, 1, 0) if reversed_winding else (0, 1, 2)
    for k, (r, c) in enumerate(terms):
        np.add(r, c, out=out[:, :, k // 3, order[k % 3]])
    return edges, corner


def grid_counts(rows: int, cols: int, wrap_cols: bool, wrap_rows: bool) -> tuple[int, int, int]:
    """(along rows, across rows, diagonals): how many edges grid() makes of each."""
    cells = cols if wrap_cols else cols - 1
    return (rows if wrap_rows else rows + 1) * cells, rows * cols, rows * cells
