"""`python -m gl_lighting`: the commands a headless user runs."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np

from gl_lighting.core import imageio

ROOT = Path(__file__).resolve().parents[1]
SPHERE = ROOT / "presets" / "scenes" / "redbook-5-2-sphere.json"


def run(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "gl_lighting", *map(str, args)], capture_output=True, text=True, cwd=cwd)


def test_render_npy_is_float32_hw4_top_row_first(tmp_path):
    out = tmp_path / "sphere.npy"
    r = run("render", SPHERE, "--engine", "reference", "--out", out)
    assert r.returncode == 0, r.stderr
    img = np.load(out)
    assert img.dtype == np.float32 and img.shape == (256, 256, 4)
    # the light comes from (1, 1, 1): the upper right is brighter than the lower left
    assert img[90, 166, 0] > img[166, 90, 0] > 0
    assert np.all(img[0, 0] == 0)  # clear colour in the corner


def test_render_png_round_trips(tmp_path):
    out = tmp_path / "sphere.png"
    assert run("render", SPHERE, "--method", "flat", "--out", out).returncode == 0
    png = imageio.read_png(out)
    npy = tmp_path / "sphere.npy"
    run("render", SPHERE, "--method", "flat", "--out", npy)
    assert np.array_equal(png, imageio.to_8bit(np.load(npy)))


def test_per_pixel_is_labelled(tmp_path):
    r = run("render", SPHERE, "--method", "pixel", "--out", tmp_path / "p.png")
    assert r.returncode == 0 and "deviation from GL" in r.stdout


def test_bad_scene_exits_2_with_the_rule(tmp_path):
    bad = json.loads(SPHERE.read_text())
    bad["lights"][0]["spot_cutoff"] = 95
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(bad))
    r = run("render", path, "--out", tmp_path / "x.png")
    assert r.returncode == 2
    assert "lights[0].spot_cutoff = 95: must be in [0, 90] or exactly 180 (GL_INVALID_VALUE)" in r.stderr
    assert not (tmp_path / "x.png").exists()


def test_missing_file_and_bad_suffix(tmp_path):
    r = run("render", tmp_path / "nope.json", "--out", tmp_path / "x.png")
    assert r.returncode == 2 and "no such file" in r.stderr
    r = run("render", SPHERE, "--out", tmp_path / "x.jpg")
    assert r.returncode == 2 and "--out" in r.stderr and ".png or .npy" in r.stderr


def test_validate_and_demo(tmp_path):
    r = run("validate", *sorted((ROOT / "presets" / "scenes").glob("*.json")))
    assert r.returncode == 0 and r.stdout.count("ok") >= 10
    r = run("demo", "--out", tmp_path / "demo")
    assert r.returncode == 0, r.stderr
    try:
        import bpy  # noqa: F401
    except ImportError:  # the reference alone
        assert (tmp_path / "demo" / "redbook-5-2-sphere.png").stat().st_size > 1000
    else:  # the checker: a report and the side-by-side
        assert "report: " in r.stdout and (tmp_path / "demo" / "side_by_side.png").stat().st_size > 1000
        # and the bundled material library, pointing at its contact sheet
        sheet = tmp_path / "demo" / "library" / "contact_sheet.png"
        assert f"contact sheet (reference | Blender): {sheet}" in r.stdout and sheet.stat().st_size > 1000
        assert "redbook-teapots.json: 24 materials x smooth x cycles: 24 within tolerance, 0 beyond" in r.stdout


def test_check_help_gives_the_exit_codes():
    r = run("check", "--help")
    assert r.returncode == 0
    text = " ".join(r.stdout.split())
    assert "0 every check within tolerance" in text and "1 some check beyond tolerance" in text
    assert "2 some check could not run" in text and "--jobs N" in text and "--scheduler ADDRESS" in text
