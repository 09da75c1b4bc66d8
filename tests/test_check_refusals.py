"""`check` refusals made before Blender is started (no bpy needed): the arguments, --out, the
scene's content; and report.json as strict JSON whatever the numbers."""
import json
import math
from pathlib import Path

import pytest

from gl_lighting import checker, cli

ROOT = Path(__file__).resolve().parents[1]
SPHERE = ROOT / "presets" / "scenes" / "redbook-5-2-sphere.json"


def check(capsys, *args):
    rc = cli.main(["check", *map(str, args)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and err[0].startswith("error: "), (rc, err)
    return err[0]


@pytest.mark.parametrize("tol", ["0", "-1", "nan", "inf", "-0"])
def test_tolerance_must_be_finite_and_positive(tmp_path, capsys, tol):
    line = check(capsys, SPHERE, "--tolerance", tol, "--out", tmp_path / "o")
    assert line == f"error: --tolerance = {float(tol)}: must be a finite number > 0 (the max error in 1/255)"
    assert not (tmp_path / "o").exists()


def test_out_an_existing_file_or_unwritable(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("keep")
    assert "error: --out = " in check(capsys, SPHERE, "--size", "16x16", "--out", f)
    assert f.read_text() == "keep"
    assert "cannot be written" in check(capsys, SPHERE, "--size", "16x16", "--out", "/sys/gl-lighting-check")
    assert "cannot be written" in check(capsys, SPHERE, "--size", "16x16", "--out", f / "sub")


def test_a_mesh_without_triangles_is_refused_not_failed(tmp_path, capsys):
    d = json.loads(SPHERE.read_text())
    d["objects"].append({"name": "points", "mesh": {"inline": {"positions": [[0, 0, 0]], "normals": [[0, 0, 1]],
                                                                "triangles": []}}})
    p = tmp_path / "s.json"
    p.write_text(json.dumps(d))
    line = check(capsys, p, "--size", "16x16", "--out", tmp_path / "o")
    assert line.startswith("error: objects[1].mesh = 'points': has no triangles, so nothing of it is drawn")


def test_report_is_strict_json(tmp_path):
    report = {"overall": {"psnr": math.inf, "max_error_255": math.nan}, "objects": {"a": {"p": [1.0, -math.inf]}}}
    checker.write_report(tmp_path, report)
    text = (tmp_path / "report.json").read_text()
    assert json.loads(text, parse_constant=lambda c: pytest.fail(f"{c} in report.json")) == \
        {"overall": {"psnr": None, "max_error_255": None}, "objects": {"a": {"p": [1.0, None]}}}


def test_report_folder_names_stay_single_names():
    assert [checker.report_dir_name(n) for n in ("a/b.json", "..json", "...json", ".json", "x..json")] == \
        ["b", "___json", "____json", ".json", "x."]


@pytest.mark.parametrize("option, value, rule", [
    ("--size", "9" * 5000 + "x1", "must be WIDTHxHEIGHT"),
    ("--method", "x" * 3000, "must be one of smooth, flat, pixel"),
    ("--memory-budget", "9" * 400, "must be at most 2^60 bytes"),
])
def test_long_option_values_are_quoted_short(tmp_path, capsys, option, value, rule):
    line = check(capsys, SPHERE, option, value, "--out", tmp_path / "o")
    assert line.startswith(f"error: {option}") and rule in line and f"({len(value)} characters)" in line
    assert len(line) < 250
