"""Flat-shaded Blender faces as scene-file triangles that keep GL's provoking vertex.

Lit flat, a Blender face takes the colour of GL's provoking vertex of its primitive (GL 2.1
§2.14.7, Table 2.2; nodegen/per_vertex.py): a triangle's last corner, a quad's fourth
(GL_QUADS), an n-gon's first (GL_POLYGON). A scene file holds GL_TRIANGLES, whose flat colour is
each triangle's last vertex, so each face is written as a fan around its provoking corner c,
every triangle ending with c and keeping the face's winding:

- triangle (0, 1, 2);
- quad (0, 1, 3), (1, 2, 3): the diagonal 1-3 (Blender splits 0-2 unless 0-2 lies outside);
- n-gon (1, 2, 0), (2, 3, 0), ... (n-2, n-1, 0).

Where Blender's own triangles of a face all have the provoking corner (a quad it splits 1-3
itself, whatever its shape; an n-gon its ear clipping fans from corner 0) they are the fan, and
the face is exact as it is. Otherwise the fan covers exactly what Blender's triangles cover when
the face is planar and every fan triangle turns the face's way (then the fan's winding numbers
add up to the face's: no overlap, no gap); a flat face has one colour, so its split shows
nowhere. Otherwise (a non-planar quad Blender splits 0-2, whose depth and silhouette depend on
the diagonal; a concave face the fan would leave) the triangles Blender renders have no
scene-file equivalent, and the face is refused by name.
"""
from __future__ import annotations

import numpy as np

from .space_mapping import UnsupportedError

# a face is planar when every corner lies within this fraction of the face's size (its longest
# distance from corner 0) of its plane: the two splits of a quad then differ in depth by at
# most that, far below what separates distinct surfaces, and float32 coordinates of a planar
# face (a UV sphere's, a cylinder's) stay well inside it
PLANAR_TOL = 1e-5
# the fan may not fold back: the fan triangles' areas add up to the face's within this fraction
FOLD_TOL = 1e-6


def provoking_fans(me, pos: np.ndarray, path: str) -> tuple[np.ndarray, np.ndarray]:
    """((T, 3) loop indices, (T,) material index) of mesh `me` (positions `pos`), each face as a
    fan ending with its provoking corner; UnsupportedError naming `path`.polygons[i] for a face
    whose fan is not the face Blender renders."""
    nf = len(me.polygons)
    start = np.empty(nf, dtype=np.int64)
    total = np.empty(nf, dtype=np.int64)
    mat = np.empty(nf, dtype=np.int64)
    me.polygons.foreach_get("loop_start", start)
    me.polygons.foreach_get("loop_total", total)
    me.polygons.foreach_get("material_index", mat)
    loop_vert = np.empty(len(me.loops), dtype=np.int64)
    me.loops.foreach_get("vertex_index", loop_vert)
    counts = np.maximum(total - 2, 0)
    face = np.repeat(np.arange(nf), counts)
    j = np.arange(len(face)) - np.repeat(np.cumsum(counts) - counts, counts)
    n = total[face]
    ngon = n > 4
    a = np.where(ngon, j + 1, j)
    c = np.where(ngon, 0, n - 1)
    tri = start[face][:, None] + np.stack([a, a + 1, c], axis=1)
    _check(pos[loop_vert], tri, face, start, total, path, _blender_fans(me, start, total))
    return tri, mat[face]


def _blender_fans(me, start: np.ndarray, total: np.ndarray) -> np.ndarray:
    """Per face: every triangle Blender renders it with has the provoking corner, so Blender's
    triangles are the fan itself (a quad Blender splits 1-3, whatever its shape)."""
    me.calc_loop_triangles()
    nt = len(me.loop_triangles)
    loops = np.empty(nt * 3, dtype=np.int64)
    me.loop_triangles.foreach_get("loops", loops)
    poly = np.empty(nt, dtype=np.int64)
    me.loop_triangles.foreach_get("polygon_index", poly)
    provoking = start + np.where(total > 4, 0, total - 1)
    has = (loops.reshape(-1, 3) == provoking[poly][:, None]).any(axis=1)
    out = np.ones(len(start), dtype=bool)
    np.logical_and.at(out, poly, has)
    return out


def _check(corner_pos: np.ndarray, tri: np.ndarray, face: np.ndarray, start, total, path: str,
           same: np.ndarray) -> None:
    big = (total[face] > 3) & ~same[face]
    if not big.any():
        return
    tri, face = tri[big], face[big]
    p = corner_pos[tri]
    cross = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    nf = len(total)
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
    bad_plane = (off > PLANAR_TOL * size) & ~same
    bad_fold &= ~same
    for i in np.flatnonzero(bad_plane | bad_fold)[:1]:
        kind = "quad (GL_QUADS)" if total[i] == 4 else f"{total[i]}-gon (GL_POLYGON)"
        corner_name = "fourth" if total[i] == 4 else "first"
        if bad_plane[i]:
            value = f"a non-planar {kind}: a corner {off[i]:.3g} off its plane (face size {size[i]:.3g})"
            why = ("Blender renders it with its own triangles (a quad split 0-2), whose depth and silhouette "
                   "differ from the fan's through the provoking corner")
        else:
            value = f"a concave {kind}"
            why = f"the fan of triangles ending with its {corner_name} corner would cover other pixels than the face"
        raise UnsupportedError(
            f"{path}.polygons[{i}]", value,
            f"lit flat, a face shows its {corner_name} corner's colour (GL_FLAT, Table 2.2), and a scene file's "
            f"triangle shows its own last vertex's: {why}, so no scene-file triangles reproduce it; make the face "
            "planar and convex, triangulate it (Face > Triangulate Faces), or check --method smooth")
