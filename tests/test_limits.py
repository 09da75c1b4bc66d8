"""The memory budget (docs/limits.md): requests that would exhaust memory are refused before
anything is allocated, with the estimate in the message; the budget can be raised."""
import json
import subprocess
import sys
import tracemalloc
from pathlib import Path

import pytest

from gl_lighting import cli
from gl_lighting.core import limits, meshes, scene as sc
from gl_lighting.core.state import GLStateError

ROOT = Path(__file__).resolve().parents[1]
SPHERE = ROOT / "presets" / "scenes" / "redbook-5-2-sphere.json"


def scene_with(mesh=None, **top) -> dict:
    d = json.loads(SPHERE.read_text())
    d["viewport"] = [32, 32]
    if mesh is not None:
        d["objects"][0]["mesh"] = mesh
    d.update(top)
    return d


def write(tmp_path, d, name="scene.json") -> Path:
    p = tmp_path / name
    p.write_text(json.dumps(d))
    return p


HUGE_MESHES = [
    ({"sphere": {"radius": 1, "slices": 10 ** 9, "stacks": 8}}, 7 * 10 ** 9 + 2, 14 * 10 ** 9),
    ({"sphere": {"radius": 1, "slices": 20000, "stacks": 20000}}, 20000 * 19999 + 2, 2 * 20000 * 19999),
    ({"plane": {"size": [1, 1], "divisions": [10 ** 5, 10 ** 5]}}, (10 ** 5 + 1) ** 2, 2 * 10 ** 10),
    ({"torus": {"inner": 0.2, "outer": 1, "sides": 10 ** 5, "rings": 10 ** 5}}, 10 ** 10, 2 * 10 ** 10),
]


@pytest.mark.parametrize("mesh, vertices, triangles", HUGE_MESHES)
def test_validate_refuses_huge_meshes_without_building_them(tmp_path, capsys, mesh, vertices, triangles):
    p = write(tmp_path, scene_with(mesh))
    tracemalloc.start()
    rc = cli.main(["validate", str(p)])
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    out = capsys.readouterr().out
    assert rc == 1 and out.startswith(f"error  {p}: objects[0].mesh = "), out
    # the counts are GLUT's: a sphere has slices·(stacks−1)+2 vertices and 2·slices·(stacks−1) triangles
    assert f"a mesh of {vertices} vertices and {triangles} triangles needs about " in out
    assert "more than the memory budget of 4.0 GiB" in out and "--memory-budget" in out
    assert peak < 5 << 20  # sized, not built: nothing near the estimate was allocated


def test_validate_of_a_large_valid_mesh_does_not_build_it(tmp_path, capsys):
    # 10⁶ vertices: within the budget (1.4 GiB estimated), and validate sizes it, nothing more
    p = write(tmp_path, scene_with({"sphere": {"radius": 1, "slices": 1000, "stacks": 1001}}))
    tracemalloc.start()
    rc = cli.main(["validate", str(p)])
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert rc == 0 and capsys.readouterr().out.startswith("ok ")
    assert peak < 5 << 20  # building it takes 190 MB


def test_mesh_size_is_what_is_built():
    for spec in ({"sphere": {"radius": 1, "slices": 7, "stacks": 5}}, {"torus": {"inner": 0.2, "outer": 1, "sides": 5,
                 "rings": 6}}, {"plane": {"size": [1, 2], "divisions": [3, 4]}}, {"cube": {"size": 1}}):
        m = meshes.mesh_from_spec("m", spec)
        assert meshes.mesh_size("m", spec) == (len(m.positions), len(m.triangles))


def test_render_of_a_16384_viewport_is_refused_at_once(tmp_path, capsys):
    p = write(tmp_path, scene_with(viewport=[16384, 16384]))
    rc = cli.main(["render", str(p), "--out", str(tmp_path / "x.npy")])
    err = capsys.readouterr().err
    assert rc == 2
    # 16384² pixels at 400 B each (the reference's measured peak per pixel, rounded up): 100 GiB
    assert err.strip() == ("error: viewport = [16384, 16384]: a 16384x16384 render of 1 object(s) needs about "
                           "100.0 GiB, more than the memory budget of 4.0 GiB (the default budget; raise it with "
                           "--memory-budget or GL_LIGHTING_MEMORY_BUDGET)")


def test_check_size_16384_is_refused_before_blender_starts(tmp_path, capsys):
    # refused before bpy is imported: the same in a Python without Blender
    rc = cli.main(["check", str(SPHERE), "--size", "16384x16384", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert rc == 2
    # (400 + 200) B per pixel: the reference and Blender's share (and the 20×16 sphere's 0.5 MB)
    assert err.startswith("error: --size = '16384x16384': a 16384x16384 render of 1 object(s) needs about 150.0 GiB")
    assert not (tmp_path / "o").exists()


def test_the_budget_can_be_lowered_and_raised(tmp_path, capsys, monkeypatch):
    p = write(tmp_path, scene_with(viewport=[64, 64]))  # 64² · 400 B + 302 · 800 B + 600 · 400 B = 2.02 MiB
    rc = cli.main(["render", str(p), "--out", str(tmp_path / "x.npy"), "--memory-budget", "1M"])
    assert rc == 2 and "needs about 2.0 MiB, more than the memory budget of 1.0 MiB (--memory-budget;" \
        in capsys.readouterr().err
    monkeypatch.setenv("GL_LIGHTING_MEMORY_BUDGET", "1M")
    assert cli.main(["render", str(p), "--out", str(tmp_path / "x.npy")]) == 2
    assert "budget of 1.0 MiB (GL_LIGHTING_MEMORY_BUDGET;" in capsys.readouterr().err
    assert cli.main(["render", str(p), "--out", str(tmp_path / "x.npy"), "--memory-budget", "3M"]) == 0
    monkeypatch.setenv("GL_LIGHTING_MEMORY_BUDGET", "lots")
    assert cli.main(["render", str(p), "--out", str(tmp_path / "x.npy")]) == 2
    assert "GL_LIGHTING_MEMORY_BUDGET = 'lots': must be a size in bytes" in capsys.readouterr().err
    assert cli.main(["render", str(p), "--out", str(tmp_path / "x.npy"), "--memory-budget", "0"]) == 2
    assert "--memory-budget = '0': must be > 0" in capsys.readouterr().err


def test_a_scene_of_many_objects_is_summed(tmp_path):
    obj = {"mesh": {"sphere": {"radius": 1, "slices": 1000, "stacks": 501}}}  # 0.5 M vertices and 1 M triangles, 0.75 GiB each
    d = scene_with(objects=[dict(obj, name=f"o{i}") for i in range(8)])
    with pytest.raises(GLStateError, match=r"^objects = '8 objects': all meshes together \(4000016 vertices, "
                                           r"8000000 triangles\) needs about 6\.0 GiB"):
        sc.scene_from_dict(d)


def test_parse_bytes():
    assert limits.parse_bytes("x", "4G") == 4 << 30 and limits.parse_bytes("x", "512MiB") == 512 << 20
    assert limits.parse_bytes("x", "1000") == 1000 and limits.parse_bytes("x", "1.5k") == 1536


def test_the_cli_subprocess_refuses_quietly(tmp_path):
    r = subprocess.run([sys.executable, "-m", "gl_lighting", "validate", str(write(tmp_path, scene_with(
        HUGE_MESHES[0][0])))], capture_output=True, text=True, timeout=60)
    assert r.returncode == 1 and r.stderr == "" and "needs about 10.2 TiB" in r.stdout


def test_check_of_many_objects_counts_blender_objects(tmp_path, capsys):
    # 30000 cubes: 0.7 GB for the reference, but 200 kB each in Blender (1000 cubes measured 171 MB)
    d = scene_with(objects=[{"name": f"c{i}", "mesh": {"cube": {"size": 0.01}}} for i in range(30000)])
    rc = cli.main(["check", str(write(tmp_path, d)), "--size", "16x16", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert rc == 2 and err.startswith("error: objects = '30000 objects': a 16x16 render of 30000 object(s) needs "
                                      "about 6.3 GiB, more than the memory budget of 4.0 GiB"), err
    assert sc.load(tmp_path / "scene.json")  # valid, and within the budget for the reference alone
