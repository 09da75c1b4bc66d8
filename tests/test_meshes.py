"""Generated meshes: GLUT's counts and parametrisation, outward CCW winding, unit normals."""
import math
import time

import numpy as np
import pytest

from gl_lighting.core import meshes


def geometric_normals(mesh):
    p = mesh.positions[mesh.triangles]
    return np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])


@pytest.mark.parametrize("mesh", [meshes.sphere(1.0, 20, 16), meshes.sphere(2.0, 5, 2), meshes.torus(0.275, 0.85, 8, 15),
                                  meshes.cube(1.0), meshes.plane(2, 3, 4, 5)], ids=["sphere", "sphere-2-stacks", "torus",
                                                                                     "cube", "plane"])
def test_counter_clockwise_seen_from_outside(mesh):
    g = geometric_normals(mesh)
    n = mesh.normals[mesh.triangles].sum(axis=1)
    assert np.all(np.einsum("ij,ij->i", g, n) > 0)
    assert np.allclose(np.linalg.norm(mesh.normals, axis=1), 1)


def test_glut_sphere_20_by_16():
    m = meshes.sphere(1.0, 20, 16)
    # two poles and 15 rings of 20; fans of 20 at each pole and 14 bands of 20 quads
    assert len(m.positions) == 2 + 15 * 20
    assert len(m.triangles) == 20 + 14 * 20 * 2 + 20
    assert np.allclose(m.positions[0], [0, 0, 1]) and np.allclose(m.positions[-1], [0, 0, -1])
    # ring 1 sits at polar angle pi/16; freeglut walks the slices clockwise: slice 1 is at -18°
    r = math.sin(math.pi / 16)
    assert np.allclose(m.positions[2], [r * math.cos(-math.pi / 10), r * math.sin(-math.pi / 10), math.cos(math.pi / 16)])
    assert np.allclose(m.normals, m.positions)


def test_glut_torus():
    m = meshes.torus(0.275, 0.85, 8, 15)
    assert len(m.positions) == 8 * 15 and len(m.triangles) == 2 * 8 * 15
    # side 0 of every ring lies on the outer equator: distance outer + inner from the axis
    assert np.allclose(np.hypot(m.positions[::8, 0], m.positions[::8, 1]), 0.85 + 0.275)
    assert np.allclose(m.positions[:, 2].max(), 0.275 * math.sin(math.radians(360 / 8 * 2)))


def test_plane_and_cube():
    p = meshes.plane(2, 4, 2, 1)
    assert len(p.positions) == 6 and len(p.triangles) == 4
    assert np.allclose(p.positions.min(0), [-1, -2, 0]) and np.allclose(p.positions.max(0), [1, 2, 0])
    c = meshes.cube(2)
    assert len(c.positions) == 24 and len(c.triangles) == 12
    assert np.allclose(np.abs(c.positions), 1)


def test_a_shape_built_again_from_its_parameters_is_the_same_shape_and_cannot_be_written():
    # two objects sharing a sphere share its arrays, read-only: a write into the first is refused
    # (it would change the second), and a Mesh of its own lets the first take other arrays
    spec = {"sphere": {"radius": 2.0, "slices": 6, "stacks": 4}}
    first = meshes.mesh_from_spec("objects[0].mesh", spec)
    for a in (first.positions, first.normals, first.triangles):
        with pytest.raises(ValueError, match="read-only"):
            a[:] = 0
    first.positions = np.zeros_like(first.positions)
    again = meshes.mesh_from_spec("objects[1].mesh", {"sphere": {"radius": 2.0, "slices": 6, "stacks": 4}})
    assert np.allclose(np.linalg.norm(again.positions, axis=1), 2.0)  # every vertex on the radius-2 sphere
    assert len(again.positions) == 6 * 3 + 2 and len(again.triangles) == 2 * 6 * 3  # GLUT's counts
    assert np.allclose(again.positions[0], [0.0, 0.0, 2.0])  # the +z pole first
    assert again.triangles.max() == len(again.positions) - 1
    other = meshes.mesh_from_spec("objects[2].mesh", {"sphere": {"radius": 1.0, "slices": 6, "stacks": 4}})
    assert np.allclose(np.linalg.norm(other.positions, axis=1), 1.0)  # another radius: another mesh


def test_two_threads_asking_for_one_shape_at_once_get_it_built_once(monkeypatch):
    """The check's reference runs on a thread beside Blender's import (checker._start_reference):
    both ask for each generated shape, and the cache builds it once."""
    import threading

    from gl_lighting.core import meshes as m

    monkeypatch.setattr(m, "_CACHE", {})
    built = []
    real = m._plan

    def counting_plan(path, spec):
        vertices, triangles, build = real(path, spec)

        def slow_build():
            built.append(path)
            time.sleep(0.05)  # long enough for the other thread to ask meanwhile
            return build()
        return vertices, triangles, slow_build
    monkeypatch.setattr(m, "_plan", counting_plan)
    spec = {"sphere": {"radius": 1.0, "slices": 12, "stacks": 6}}
    got = [None, None]

    def ask(i):
        got[i] = m.mesh_from_spec(f"objects[{i}].mesh", spec)
    threads = [threading.Thread(target=ask, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(built) == 1
    assert len(got[0].positions) == len(got[1].positions) == 2 + 12 * 5  # poles + 5 rings of 12 (glutSolidSphere)
    # one build, shared read-only by both meshes (each a Mesh of its own)
    assert got[0] is not got[1] and got[0].positions is got[1].positions and not got[0].positions.flags.writeable


def test_warming_builds_only_what_the_cache_keeps(monkeypatch):
    """The checker warms the cache before it forks its reference; a shape the cache would drop
    (here: a plane of 2 x 4 x 4 triangles = 25 vertices x 48 + 32 x 24 = 1968 bytes, against a
    cache of 2000 bytes holding one) is left to be built where it is used, not built and dropped."""
    from gl_lighting.core import meshes as m

    monkeypatch.setattr(m, "_CACHE", {})
    monkeypatch.setattr(m, "CACHE_BYTES", 2000)
    built = []
    real = m.plane
    monkeypatch.setattr(m, "plane", lambda *args: built.append(args) or real(*args))
    a = {"plane": {"size": [1, 1], "divisions": [4, 4]}}
    b = {"plane": {"size": [2, 2], "divisions": [4, 4]}}
    m.warm([("objects[a].mesh", a), ("objects[a2].mesh", a), ("objects[b].mesh", b)])
    assert built == [(1, 1, 4, 4)]  # a once; b would not fit beside it
    m.mesh_from_spec("objects[a].mesh", a)
    assert len(built) == 1  # from the cache


def test_a_million_vertex_plane_is_built_once_for_blender_and_the_reference(monkeypatch):
    """A check asks for each shape twice; a 1M-vertex plane's arrays (96 MB) fit the cache although
    the memory estimate of rendering it (limits.mesh_bytes, 1.5 GB) does not."""
    from gl_lighting.core import meshes as m

    monkeypatch.setattr(m, "_CACHE", {})
    built = []
    real = m.plane

    def counting_plane(*args):
        built.append(args)
        return real(*args)
    monkeypatch.setattr(m, "plane", counting_plane)
    spec = {"plane": {"size": [3.6, 3.6], "divisions": [999, 999]}}
    first = m.mesh_from_spec("objects[0].mesh", spec)
    again = m.mesh_from_spec("objects[0].mesh", spec)
    assert len(built) == 1
    assert len(again.positions) == 1000 * 1000 and len(again.triangles) == 2 * 999 * 999
    assert first.triangles is again.triangles and not again.triangles.flags.writeable  # shared, not copied
