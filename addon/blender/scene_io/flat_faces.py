"""Flat-shaded Blender faces as scene-file triangles that keep GL's provoking vertex.

Lit flat, a Blender face takes the colour of GL's provoking vertex of its primitive (GL 2.1
§2.14.7, Table 2.2; nodegen/per_vertex.py): a triangle's last corner, a quad's fourth
(GL_QUADS), an n-gon's first (GL_POLYGON). A scene file's triangle shows its last vertex's
colour, so where it can each face is written as a fan around its provoking corner c, every
triangle ending with c and keeping the face's winding (a file any GL_TRIANGLES reader draws):

- triangle (0, 1, 2);
- quad (0, 1, 3), (1, 2, 3): the diagonal 1-3 (Blender splits 0-2 unless 0-2 lies outside);
- n-gon (1, 2, 0), (2, 3, 0), ... (n-2, n-1, 0).

Where Blender's own triangles of a face all have the provoking corner (a quad it splits 1-3
itself, whatever its shape; an n-gon its ear clipping fans from corner 0) they are the fan, and
the face is exact as it is. Otherwise the fan covers exactly what Blender's triangles cover when
the face is planar and every fan triangle turns the face's way (then the fan's winding numbers
add up to the face's: no overlap, no gap); a flat face has one colour, so its split shows
nowhere. Otherwise (a non-planar quad Blender splits 0-2, whose depth and silhouette depend on
the diagonal; a concave face the fan would leave; a flat Subdivision Surface's bent quads) the
face is written as the triangles Blender renders it with (its loop triangles), each given the
face's provoking corner in the mesh's `provoking` field (docs/scene-format.md), since some of
those triangles lack that corner.
"""
from __future__ import annotations

import numpy as np


def indices(collection, attr: str, n: int) -> np.ndarray:
    """n values of an index property (Blender's are UNSIGNED 32-bit) as int64: read as uint32, the
    property's own type, foreach_get fills the buffer whole; into int64 (or int32) it goes one
    Python integer at a time (a million loops' vertex_index: 1.64 s against 0.45 s, a million
    triangles' loops 0.98 s against 0.007 s, load ~3)."""
    out = np.empty(n, dtype=np.uint32)
    collection.foreach_get(attr, out)
    return out.astype(np.int64)


# a face is planar when every corner lies within this fraction of the face's size (its longest
# distance from corner 0) of its plane: the two splits of a quad then differ in depth by at
# most that, far below what separates distinct surfaces, and float32 coordinates of a planar
# face (a UV sphere's, a cylinder's) stay well inside it
PLANAR_TOL = 1e-5
# the fan may not fold back: the fan triangles' areas add up to the face's within this fraction
FOLD_TOL = 1e-6


def provoking_fans(me, pos: np.ndarray, loop_vert: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """((T, 3) loop indices, (T,) material index, (T,) provoking loop) of mesh `me` (positions
    `pos`, each loop's vertex `loop_vert`), in face order: each face as a fan ending with its provoking corner, or, where that fan
    is not the face Blender renders, Blender's own triangles of the face with its provoking corner."""
    nf = len(me.polygons)
    start, total, mat = (indices(me.polygons, name, nf) for name in ("loop_start", "loop_total", "material_index"))
    counts = np.maximum(total - 2, 0)
    face = np.repeat(np.arange(nf), counts)
    j = np.arange(len(face)) - np.repeat(np.cumsum(counts) - counts, counts)
    n = total[face]
    ngon = n > 4
    a = np.where(ngon, j + 1, j)
    c = np.where(ngon, 0, n - 1)
    tri = start[face][:, None] + np.stack([a, a + 1, c], axis=1)
    own_loops, own_face = _blender_triangles(me)
    corner = start + np.where(total > 4, 0, total - 1)  # each face's provoking loop
    same = _blender_fans(own_loops, own_face, corner, nf)
    own = _not_the_fan(pos[loop_vert], tri, face, start, total, same)
    if not own.any():
        return tri, mat[face], tri[:, 2]
    keep = ~own[face]
    mine = own[own_face]
    tri = np.concatenate([tri[keep], own_loops[mine]])
    face = np.concatenate([face[keep], own_face[mine]])
    order = np.argsort(face, kind="stable")  # GL draws the faces in order
    tri, face = tri[order], face[order]
    return tri, mat[face], np.where(own[face], corner[face], tri[:, 2])


def _blender_triangles(me) -> tuple[np.ndarray, np.ndarray]:
    """((T, 3) loops, (T,) polygon) of the triangles Blender renders the mesh with."""
    me.calc_loop_triangles()
    nt = len(me.loop_triangles)
    loops = indices(me.loop_triangles, "loops", nt * 3)
    poly = indices(me.loop_triangles, "polygon_index", nt)
    return loops.reshape(-1, 3), poly


def _blender_fans(loops: np.ndarray, poly: np.ndarray, corner: np.ndarray, nf: int) -> np.ndarray:
    """Per face: every triangle Blender renders it with has the provoking corner, so Blender's
    triangles are the fan itself (a quad Blender splits 1-3, whatever its shape)."""
    has = (loops == corner[poly][:, None]).any(axis=1)
    out = np.ones(nf, dtype=bool)
    np.logical_and.at(out, poly, has)
    return out


def _not_the_fan(corner_pos: np.ndarray, tri: np.ndarray, face: np.ndarray, start, total,
                 same: np.ndarray) -> np.ndarray:
    """(F,) the faces whose fan would cover other pixels or depths than Blender's triangles: not
    planar, or a fan that folds back (a concave face)."""
    nf = len(total)
    out = np.zeros(nf, dtype=bool)
    big = (total[face] > 3) & ~same[face]
    if not big.any():
        return out
    tri, face = tri[big], face[big]
    p = corner_pos[tri]
    cross = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    normal = np.zeros((nf, 3))
    np.add.at(normal, face, cross)
    folded = np.zeros(nf)
    np.add.at(folded, face, np.linalg.norm(cross, axis=1))
    area = np.linalg.norm(normal, axis=1)
    bad_fold = folded > area * (1.0 + FOLD_TOL) + 1e-30
    # distance of every corner of a face from the plane through its corner 0
    faces = np.flatnonzero((total > 3) & ~same)
    corner_face = np.repeat(faces, total[faces])
    k = total[faces]
    corner = np.repeat(start[faces], k) + np.arange(k.sum()) - np.repeat(np.cumsum(k) - k, k)
    unit = np.divide(normal, area[:, None], out=np.zeros_like(normal), where=area[:, None] > 0)
    rel = corner_pos[corner] - corner_pos[start[corner_face]]
    off = np.zeros(nf)
    np.maximum.at(off, corner_face, np.abs(np.einsum("ij,ij->i", rel, unit[corner_face])))
    size = np.zeros(nf)
    np.maximum.at(size, corner_face, np.linalg.norm(rel, axis=1))
    return ((off > PLANAR_TOL * size) | bad_fold) & ~same
