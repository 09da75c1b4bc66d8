"""Meshes as GL would draw them: positions, per-vertex normals, triangles in drawing order.

The generated shapes follow GLUT's parametrisation (freeglut's glutSolidSphere and
glutSolidTorus), so "a 20×16 sphere" means the same vertices and normals as in the Red Book.
Triangles are counter-clockwise seen from outside, and each quad of a strip is split as a
GL_TRIANGLE_STRIP would split it, so the last vertex of each triangle (GL's provoking vertex
for flat shading) is the one a strip would use.
"""
from __future__ import annotations

import math
import threading
from dataclasses import dataclass, replace

import numpy as np

from . import grid_edges, limits
from .state import FLOAT_MAX, GLStateError, check_number, check_range, check_vector

VERTEX_MATERIAL_CHANNELS = ("ambient", "diffuse", "specular", "emission", "shininess")


@dataclass
class Mesh:
    positions: np.ndarray  # (N,3)
    normals: np.ndarray  # (N,3)
    triangles: np.ndarray  # (T,3) int
    colors: np.ndarray | None = None  # (N,4) current colour per vertex (glColor), for ColorMaterial
    # glMaterial between glVertex calls: face ("front"/"back") -> channel -> (N,4), or (N,) for
    # shininess; the value current at each vertex
    vertex_materials: dict | None = None
    # (T,) the vertex each triangle shows lit flat, when not its last: a quad's or polygon's
    # provoking corner (GL 2.1 Table 2.2) for the triangles of a split GL_TRIANGLES cannot express
    provoking: np.ndarray | None = None
    # a generated shape's edges, made on request for Blender's import (core/grid_edges.py)
    known_edges: grid_edges.KnownEdges | None = None

    def provoking_vertices(self) -> np.ndarray:
        """(T,) each triangle's provoking vertex: the `provoking` field, else its last (GL_TRIANGLES)."""
        return self.triangles[:, 2] if self.provoking is None else self.provoking


def _grid_triangles(rows: int, cols: int, wrap_cols: bool, index) -> np.ndarray:
    """Triangles of a (rows+1)×cols vertex grid, two per cell, strip order, CCW when row i+1
    lies 'after' row i and column j+1 lies counter-clockwise of column j. `index(i, j)` maps
    grid coordinates (arrays) to vertex numbers."""
    ncols = cols if wrap_cols else cols - 1
    i, j = np.meshgrid(np.arange(rows), np.arange(ncols), indexing="ij")
    a, b = index(i, j), index(i, (j + 1) % cols)
    c, d = index(i + 1, j), index(i + 1, (j + 1) % cols)
    cells = np.empty((rows, ncols, 2, 3), np.int64)  # written in place: nested np.stack copied it all twice
    for k, v in enumerate((a, c, b, b, c, d)):
        cells[:, :, k // 3, k % 3] = v
    return cells.reshape(-1, 3)


def sphere(radius: float, slices: int, stacks: int) -> Mesh:
    """glutSolidSphere: poles on ±z, `slices` around z, `stacks` from +z to −z."""
    theta = -2 * math.pi * np.arange(slices) / slices  # freeglut walks the slices clockwise
    phi = math.pi * np.arange(1, stacks) / stacks
    ring = np.stack([np.outer(np.sin(phi), np.cos(theta)), np.outer(np.sin(phi), np.sin(theta)),
                     np.outer(np.cos(phi), np.ones(slices))], axis=-1).reshape(-1, 3)
    unit = np.vstack([[0, 0, 1], ring, [0, 0, -1]]).astype(float)
    top, bottom = 0, len(unit) - 1

    def at(i, j):  # ring i of stacks-1 rings
        return 1 + i * slices + j

    j = np.arange(slices)
    nxt = (j + 1) % slices
    # clockwise slices seen from +z: CCW outward is (top, j+1, j) at the top, (j, j+1, bottom) below
    top_fan = np.stack([np.full(slices, top), at(0, nxt), at(0, j)], axis=1)
    body = _grid_triangles(stacks - 2, slices, True, at)[:, [0, 2, 1]]  # clockwise slices flip the grid
    bottom_fan = np.stack([at(stacks - 2, j), at(stacks - 2, nxt), np.full(slices, bottom)], axis=1)
    tris = np.vstack([top_fan, body, bottom_fan]).astype(np.int64)

    def edges():
        n = sum(grid_edges.grid_counts(stacks - 2, slices, True, False))
        edges, corners = np.empty((n + 2 * slices, 2), np.int32), np.empty((len(tris), 3), np.int32)
        grid_edges.grid(stacks - 2, slices, True, False, 1, slices, True, edges[:n], corners[slices:-slices])
        edges[n:n + slices, 0], edges[n:n + slices, 1] = top, at(0, j)
        edges[n + slices:, 0], edges[n + slices:, 1] = at(stacks - 2, j), bottom
        top_spoke, bottom_spoke, last_ring = n, n + slices, (stacks - 2) * slices
        corners[:slices] = np.stack([top_spoke + nxt, j, top_spoke + j], axis=1)
        corners[-slices:] = np.stack([last_ring + j, bottom_spoke + nxt, bottom_spoke + j], axis=1)
        return edges, corners

    return Mesh(unit * radius, unit.copy(), tris, known_edges=grid_edges.KnownEdges(tris, edges))


def torus(inner: float, outer: float, sides: int, rings: int) -> Mesh:
    """glutSolidTorus: tube radius `inner`, centre-line radius `outer`, around the z axis."""
    psi = 2 * math.pi * np.arange(rings) / rings
    phi = -2 * math.pi * np.arange(sides) / sides
    cpsi, spsi = np.cos(psi)[:, None], np.sin(psi)[:, None]
    cphi, sphi = np.cos(phi)[None, :], np.sin(phi)[None, :]
    normals = np.stack([cpsi * cphi, spsi * cphi, np.broadcast_to(sphi, (rings, sides))], axis=-1)
    r = outer + inner * cphi
    positions = np.stack([cpsi * r, spsi * r, np.broadcast_to(inner * sphi, (rings, sides))], axis=-1)
    tris = _grid_triangles(rings, sides, True, lambda i, j: (i % rings) * sides + j)
    tris = tris[:, [0, 2, 1]]  # phi runs clockwise about the tube

    def edges():
        return grid_edges.grid(rings, sides, True, True, 0, sides, reversed_winding=True)

    return Mesh(positions.reshape(-1, 3), normals.reshape(-1, 3), tris,
                known_edges=grid_edges.KnownEdges(tris, edges))


def cube(size: float) -> Mesh:
    """glutSolidCube: an axis-aligned cube centred at the origin, flat normals per face."""
    h = size / 2
    positions, normals, tris = [], [], []
    for axis in range(3):
        for sign in (1.0, -1.0):
            n = np.zeros(3)
            n[axis] = sign
            u = np.zeros(3)
            u[(axis + 1) % 3] = 1.0
            v = np.cross(n, u)
            base = len(positions)
            for du, dv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                positions.append(h * (n + du * u + dv * v))
                normals.append(n)
            tris += [(base, base + 1, base + 2), (base, base + 2, base + 3)]
    return Mesh(np.array(positions), np.array(normals), np.array(tris, dtype=np.int64))


def plane(width: float, height: float, nx: int, ny: int) -> Mesh:
    """A subdivided rectangle in z = 0 centred at the origin, normal +z (a tessellated floor)."""
    xs = np.linspace(-width / 2, width / 2, nx + 1)
    ys = np.linspace(-height / 2, height / 2, ny + 1)
    gx, gy = np.meshgrid(xs, ys)  # row i = y index
    positions = np.stack([gx, gy, np.zeros_like(gx)], axis=-1).reshape(-1, 3)
    normals = np.tile([0.0, 0.0, 1.0], (len(positions), 1))
    tris = _grid_triangles(ny, nx + 1, False, lambda i, j: i * (nx + 1) + j)
    tris = tris[:, [0, 2, 1]]  # rows run along +y: (a, b, c) must be CCW seen from +z

    def edges():
        return grid_edges.grid(ny, nx + 1, False, False, 0, nx + 1, reversed_winding=True)

    return Mesh(positions, normals, tris, known_edges=grid_edges.KnownEdges(tris, edges))


# --- scene-file mesh specs ----------------------------------------------------------------------

def _positive(path, value):
    value = check_number(path, value)
    if value <= 0:
        raise GLStateError(path, value, "must be > 0")
    return value


def _count(path, value, lo):
    if isinstance(value, bool) or not isinstance(value, int) or value < lo:
        raise GLStateError(path, value, f"must be a whole number >= {lo}", exact=True)
    return value


def _keys(path, spec, required, optional=()):
    if not isinstance(spec, dict):
        raise GLStateError(path, spec, "must be an object")
    for k in spec:
        if k not in required and k not in optional:
            raise GLStateError(f"{path}.{k}", spec[k], "unknown key; allowed: " + ", ".join(list(required) + list(optional)))
    for k in required:
        if k not in spec:
            raise GLStateError(f"{path}.{k}", None, "is required")


# generated shapes last built, by their parameters: a scene's objects often share one shape, and a
# check builds each object's mesh twice (for Blender and for the reference); held to a few entries
# and CACHE_BYTES of their arrays in all (a 1M-vertex plane's are 96 MB), handed out read-only
# (a copy of the plane's took 0.18 s of a check, fresh pages); one
# lock, held while a shape is built, so that the check's reference (on a thread of its own,
# parallel.Background) and its Blender import, asking for the same shape at once, build it once
_CACHE: dict = {}
_CACHE_LOCK = threading.RLock()
CACHE_ENTRIES, CACHE_BYTES = 4, 256 << 20


def mesh_from_spec(path: str, spec) -> Mesh:
    """The mesh, after its size is held to the memory budget (docs/limits.md), in a Mesh of its
    own. A shape from the cache shares the cache's arrays, which are read-only: every mesh of that
    shape holds them, so numpy refuses a write into one."""
    return replace(_shape(path, spec))


def warm(specs) -> None:
    """Build now, into the cache, the generated shapes among these (path, spec) pairs, as many
    distinct ones as it holds. For the checker, before it forks its reference: the child reads
    the parent's arrays, and a shape is built once, not in both processes at the same time (a
    1M-vertex plane: 0.45 s of each's CPU). Stops at the first the cache would not keep (too many
    or too big): a shape built here and dropped would only be built again where it is used."""
    keys, total = set(), 0
    for path, spec in specs:
        key = _key(spec)
        if key is None or key in keys:
            continue
        vertices, triangles, _ = _plan(path, spec)
        total += _own_bytes(vertices, triangles)
        if len(keys) == CACHE_ENTRIES or total > CACHE_BYTES:
            return
        keys.add(key)
        _shape(path, spec)


def _key(spec):
    (kind, arg), = spec.items()
    if kind == "inline":
        return None
    return kind, tuple(sorted((k, tuple(v) if isinstance(v, list) else v) for k, v in arg.items()))


def _own_bytes(vertices: int, triangles: int) -> int:
    """A shape's own arrays (float64 positions and normals, int64 triangles), not the memory
    estimate of rendering it (limits.mesh_bytes), which holds everything a render needs besides."""
    return vertices * 48 + triangles * 24


def _shape(path: str, spec) -> Mesh:
    """The mesh: the cache's own (its arrays read-only) where the shape is one the cache keeps."""
    vertices, triangles, build = _plan(path, spec)
    estimate = limits.mesh_bytes(vertices, triangles)
    limits.require(path, spec, estimate, f"a mesh of {vertices} vertices and {triangles} triangles")
    key = _key(spec)
    if key is None or _own_bytes(vertices, triangles) > CACHE_BYTES:
        return build()
    with _CACHE_LOCK:
        mesh = _CACHE.pop(key, None)
        if mesh is None:
            mesh = build()
            for a in (mesh.positions, mesh.normals, mesh.triangles):
                a.flags.writeable = False
        _CACHE[key] = mesh  # the most recent last
        while len(_CACHE) > CACHE_ENTRIES or sum(_nbytes(m) for m in _CACHE.values()) > CACHE_BYTES:
            del _CACHE[next(iter(_CACHE))]
    return mesh


def _nbytes(m: Mesh) -> int:
    return m.positions.nbytes + m.normals.nbytes + m.triangles.nbytes


def mesh_size(path: str, spec, validated: bool = False) -> tuple[int, int]:
    """(vertices, triangles) of a spec, checked but not built (`validate` and the loader);
    validated=True: a spec the loader already checked, only counted."""
    if validated and isinstance(spec, dict) and "inline" in spec:
        return len(spec["inline"]["positions"]), len(spec["inline"]["triangles"])
    vertices, triangles, _ = _plan(path, spec)
    return vertices, triangles


def _plan(path: str, spec):
    """Validates a spec; returns its vertex and triangle counts and a function that builds it."""
    if not isinstance(spec, dict) or len(spec) != 1:
        raise GLStateError(path, spec, "must be an object with one key: sphere, torus, cube, plane or inline")
    (kind, arg), = spec.items()
    p = f"{path}.{kind}"
    if kind == "sphere":
        _keys(p, arg, ("radius", "slices", "stacks"))
        r = _positive(f"{p}.radius", arg["radius"])
        sl, st = _count(f"{p}.slices", arg["slices"], 3), _count(f"{p}.stacks", arg["stacks"], 2)
        return sl * (st - 1) + 2, 2 * sl * (st - 1), lambda: sphere(r, sl, st)
    if kind == "torus":
        _keys(p, arg, ("inner", "outer", "sides", "rings"))
        inner, outer = _positive(f"{p}.inner", arg["inner"]), _positive(f"{p}.outer", arg["outer"])
        sides, rings = _count(f"{p}.sides", arg["sides"], 3), _count(f"{p}.rings", arg["rings"], 3)
        return sides * rings, 2 * sides * rings, lambda: torus(inner, outer, sides, rings)
    if kind == "cube":
        _keys(p, arg, ("size",))
        size = _positive(f"{p}.size", arg["size"])
        return 24, 12, lambda: cube(size)
    if kind == "plane":
        _keys(p, arg, ("size", "divisions"))
        w, h = check_vector(f"{p}.size", arg["size"], 2)
        if w <= 0 or h <= 0:
            raise GLStateError(f"{p}.size", arg["size"], "must be two numbers > 0")
        d = arg["divisions"]
        if not isinstance(d, list) or len(d) != 2:
            raise GLStateError(f"{p}.divisions", d, "must be [nx, ny]")
        nx, ny = _count(f"{p}.divisions[0]", d[0], 1), _count(f"{p}.divisions[1]", d[1], 1)
        return (nx + 1) * (ny + 1), 2 * nx * ny, lambda: plane(w, h, nx, ny)
    if kind == "inline":
        mesh = _inline(p, arg)  # its size is the file's: the file-size cap bounds it
        return len(mesh.positions), len(mesh.triangles), lambda: mesh
    raise GLStateError(path, kind, "unknown mesh; allowed: sphere, torus, cube, plane, inline")


def _inline(p, arg) -> Mesh:
    _keys(p, arg, ("positions", "normals", "triangles"), ("colors", "materials", "provoking"))
    pos = _vectors(f"{p}.positions", arg["positions"], 3)
    nrm = _vectors(f"{p}.normals", arg["normals"], 3)
    if len(nrm) != len(pos):
        raise GLStateError(f"{p}.normals", f"{len(nrm)} normals", f"must have one normal per position ({len(pos)})")
    tris = _indices(f"{p}.triangles", arg["triangles"], len(pos))
    colors = None
    if "colors" in arg:
        colors = _vectors(f"{p}.colors", arg["colors"], 4)
        if len(colors) != len(pos):
            raise GLStateError(f"{p}.colors", f"{len(colors)} colours", f"must have one colour per position ({len(pos)})")
    materials = _vertex_materials(f"{p}.materials", arg["materials"], len(pos)) if "materials" in arg else None
    provoking = _provoking(f"{p}.provoking", arg["provoking"], len(tris), len(pos)) if "provoking" in arg else None
    return Mesh(pos, nrm, tris, colors, materials, provoking)


def _provoking(path, value, triangles: int, count: int) -> np.ndarray:
    """One vertex index per triangle: the vertex whose colour it shows lit flat (docs/scene-format.md)."""
    items = _list(path, value)
    if len(items) != triangles:
        raise GLStateError(path, f"{len(items)} indices", f"must have one vertex index per triangle ({triangles})")
    for i, k in enumerate(items):
        if not isinstance(k, int) or isinstance(k, bool):
            raise GLStateError(f"{path}[{i}]", k, "must be a vertex index", exact=True)
        if not 0 <= k < count:
            raise GLStateError(f"{path}[{i}]", k, f"must be in [0, {count - 1}]")
    return np.array(items, dtype=np.int64).reshape(-1)


def _vertex_materials(p, arg, n: int) -> dict:
    """{"front": {channel: one value per vertex}, "back": {...}}: glMaterial(face, ...) called
    before each glVertex; a face or channel left out keeps the object's material."""
    _keys(p, arg, (), ("front", "back"))
    out = {}
    for face, chans in arg.items():
        _keys(f"{p}.{face}", chans, (), VERTEX_MATERIAL_CHANNELS)
        out[face] = {}
        for ch, values in chans.items():
            q = f"{p}.{face}.{ch}"
            if ch == "shininess":
                values = np.array([check_range(f"{q}[{i}]", v, 0, 128) for i, v in enumerate(_list(q, values))])
            else:
                values = _vectors(q, values, 4)
            if len(values) != n:
                raise GLStateError(q, f"{len(values)} values", f"must have one value per position ({n})")
            out[face][ch] = values
    return out


def _vectors(path, value, n) -> np.ndarray:
    """(len, n) floats. Checked as whole arrays when every item is a plain list of n numbers in
    range (a 60 MiB inline mesh in seconds, not minutes); otherwise item by item, for the message."""
    items = _list(path, value)
    if all(type(v) is list and len(v) == n for v in items):
        flat = [x for v in items for x in v]
        if set(map(type, flat)) <= {int, float}:
            try:
                arr = np.array(flat, dtype=float)
            except OverflowError:  # an int beyond float64: the item-by-item check names it
                arr = None
            if arr is not None and np.isfinite(arr).all() and np.abs(arr).max(initial=0.0) <= FLOAT_MAX:
                return arr.reshape(-1, n)
    return np.array([check_vector(f"{path}[{i}]", v, n) for i, v in enumerate(items)], dtype=float).reshape(-1, n)


def _indices(path, value, count) -> np.ndarray:
    items = _list(path, value)
    if all(type(t) is list and len(t) == 3 for t in items):
        flat = [k for t in items for k in t]
        if set(map(type, flat)) <= {int}:
            try:
                arr = np.array(flat, dtype=np.int64)
            except OverflowError:
                arr = None
            if arr is not None and (arr.size == 0 or (arr.min() >= 0 and arr.max() < count)):
                return arr.reshape(-1, 3)
    for i, t in enumerate(items):
        if not isinstance(t, list) or len(t) != 3 or not all(isinstance(k, int) and not isinstance(k, bool) for k in t):
            raise GLStateError(f"{path}[{i}]", t, "must be 3 vertex indices", exact=True)
        for k in t:
            if not 0 <= k < count:
                raise GLStateError(f"{path}[{i}]", t, f"indices must be in [0, {count - 1}]")
    return np.array(items, dtype=np.int64).reshape(-1, 3)


def _list(path, value):
    if not isinstance(value, list):
        raise GLStateError(path, value, "must be a list")
    return value
