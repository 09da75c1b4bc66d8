"""`python -m gl_lighting check`: the one-line summary, the exit codes and the clear errors."""
import json
import subprocess
import sys
from pathlib import Path

import pytest

from blender_helpers import QUAD, require_bpy, scene_dict

bpy = require_bpy()

from gl_lighting import cli  # noqa: E402
from gl_lighting.blender.scene_io import exact_render, importer, space_mapping  # noqa: E402
from gl_lighting.core import scene as sc  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
SPHERE = ROOT / "presets" / "scenes" / "redbook-5-2-sphere.json"


def write(tmp_path, d, name="scene.json"):
    p = tmp_path / name
    p.write_text(json.dumps(d))
    return p


def test_cli_check_end_to_end(tmp_path):
    out = tmp_path / "out"
    p = subprocess.run([sys.executable, "-m", "gl_lighting", "check", str(SPHERE), "--method", "pixel", "--size", "64x64",
                        "--out", str(out)], capture_output=True, text=True, cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    # the summary is the last line; bpy 5.3 may log a colour-management line before it
    lines = [line for line in p.stdout.strip().splitlines() if "color_management" not in line]
    assert len(lines) == 1 and lines[0].startswith("ok   redbook-5-2-sphere.json cycles pixel (per-pixel: a deviation from GL) 64x64: max ")
    report = json.loads((out / "report.json").read_text())
    assert report["ok"] and report["overall"]["max_error_255"] <= 0.5
    assert set(report["seconds"]) >= {"build", "compile", "render", "reference", "compare"}
    # one directional light without GL_NORMALIZE: 27 nodes, test_structure.NODE_COUNTS derives them
    # (the material's products and the specular bound 2^(64/s) among them, constants Cycles folds)
    assert report["compile"]["groups"]["GL pixel none L0d"]["nodes"] == 27
    assert (out / "side_by_side.png").stat().st_size > 0 and (out / "blender.exr").exists()


def test_beyond_tolerance_exits_1(tmp_path, capsys):
    rc = cli.main(["check", str(SPHERE), "--method", "pixel", "--size", "48x48", "--normal-source", "blender", "--out", str(tmp_path)])
    assert rc == 1 and capsys.readouterr().out.startswith("FAIL ")


@pytest.mark.parametrize("change, message", [
    (dict(lights=[]), "no enabled GL light"),
    (dict(projection={"matrix": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 0, 0], [0, 0, 0, 1]]}),
     "is singular"),
    (dict(projection={"frustum": [-1, 1, -1, 1, 20, 1]}), "GL_LESS keeps the farthest surface"),
    (dict(objects=[{"name": "bad", "mesh": {"inline": dict(QUAD["inline"], triangles=[[0, 1, 1]])}}]),
     "unsupported geometry"),
    (dict(objects=[]), "draws nothing"),
])
def test_clear_errors_exit_2(tmp_path, capsys, change, message):
    rc = cli.main(["check", str(write(tmp_path, scene_dict(**change))), "--method", "pixel", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert rc == 2 and message in err, err


def test_per_pixel_is_never_the_silent_default(tmp_path, capsys):
    # the preset says GL_SMOOTH: checked per vertex unless per-pixel is asked for
    assert cli.main(["check", str(SPHERE), "--size", "32x32", "--out", str(tmp_path)]) == 0
    assert " cycles smooth 32x32: " in capsys.readouterr().out
    assert json.loads((tmp_path / "report.json").read_text())["method"] == "smooth"
    assert cli.main(["check", str(SPHERE), "--size", "32x32", "--method", "vertex", "--out", str(tmp_path)]) == 0
    assert " cycles smooth 32x32: " in capsys.readouterr().out


def test_bad_size(tmp_path, capsys):
    assert cli.main(["check", str(SPHERE), "--size", "64by64", "--out", str(tmp_path)]) == 2
    assert "--size 64by64: must be WIDTHxHEIGHT" in capsys.readouterr().err


def test_no_camera_is_a_clear_error():
    with pytest.raises(exact_render.RenderError, match="no camera"):
        exact_render.render(bpy.context.scene)


def test_frustum_recovered_from_a_matrix():
    s = sc.scene_from_dict(scene_dict(projection={"frustum": [-0.3, 0.5, -0.2, 0.4, 1.0, 20.0]}))
    f = space_mapping.frustum_of(s.projection_matrix())
    assert (f.ortho, f.left, f.right, f.bottom, f.top) == (False, pytest.approx(-0.3), pytest.approx(0.5),
                                                           pytest.approx(-0.2), pytest.approx(0.4))
    assert (f.near, f.far) == (pytest.approx(1.0), pytest.approx(20.0))
    m = scene_dict(projection={"matrix": s.projection_matrix().tolist()})
    built = importer.build_scene(sc.scene_from_dict(m), method="pixel")
    cam = built.camera.data
    assert cam.type == "PERSP" and cam.sensor_fit == "HORIZONTAL"
    assert cam.shift_x == pytest.approx(0.1 / 0.8) and cam.clip_start == pytest.approx(1.0)


def test_several_scenes_show_progress_and_a_count(tmp_path, capsys):
    presets = sorted(SPHERE.parent.glob("redbook-5-6-movelight-spin0*.json"))[:2]
    rc = cli.main(["check", *map(str, presets), "--method", "pixel", "--size", "32x32", "--out", str(tmp_path)])
    out = capsys.readouterr().out.strip().splitlines()
    out = [line for line in out if "color_management" not in line]
    assert rc == 0
    assert out[0].startswith(f"[1/2] ok   {presets[0].name}") and out[1].startswith(f"[2/2] ok   {presets[1].name}")
    assert out[-1] == "2 within tolerance, 0 beyond, 0 could not run"
    for p in presets:
        assert (tmp_path / p.stem / "report.json").exists()


def test_one_bad_scene_among_several_is_reported_and_the_rest_run(tmp_path, capsys):
    bad = write(tmp_path, scene_dict(objects=[]), "empty.json")
    rc = cli.main(["check", str(bad), str(SPHERE), "--method", "pixel", "--size", "32x32", "--out", str(tmp_path / "o")])
    captured = capsys.readouterr()
    assert rc == 2 and "[1/2] error:" in captured.err and "draws nothing" in captured.err
    assert "1 within tolerance, 0 beyond, 1 could not run" in captured.out
