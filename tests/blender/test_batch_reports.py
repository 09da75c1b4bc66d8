"""check over several inputs and a method matrix: report.json's provenance, summary.json, JUnit
XML, --resume, and check() from a script leaving the user's open file alone."""
import hashlib
import json
import platform
import tomllib
import xml.etree.ElementTree as ET
from pathlib import Path

from blender_helpers import require_bpy, scene_dict
from report_schema import strict_load, validate_tree

bpy = require_bpy()

from gl_lighting import checker, cli  # noqa: E402
from gl_lighting.version import VERSION  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
SPHERE = ROOT / "presets" / "scenes" / "redbook-5-2-sphere.json"
SPIN = ROOT / "presets" / "scenes" / "redbook-5-6-movelight-spin000.json"


def test_one_version_string():
    assert tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"] == VERSION
    assert tomllib.loads((ROOT / "blender_manifest.toml").read_text())["version"] == VERSION


def test_matrix_writes_reports_summary_and_junit(tmp_path, capsys):
    empty = tmp_path / "empty.json"
    empty.write_text(json.dumps(scene_dict(objects=[])))
    out, junit = tmp_path / "out", tmp_path / "junit.xml"
    # Blender's interpolated unit Normal: beyond the 0.5/255 tolerance per pixel (FAIL), within it per vertex
    rc = cli.main(["check", str(SPHERE), str(empty), "--method", "pixel,smooth", "--normal-source", "blender",
                   "--size", "40x40", "--out", str(out), "--junit", str(junit)])
    captured = capsys.readouterr()
    assert rc == 2  # some could not run (the empty scene) outranks some beyond tolerance
    assert captured.out.strip().splitlines()[-1] == "1 within tolerance, 1 beyond, 2 could not run"
    assert validate_tree(out) == 3  # two reports and the summary
    report = strict_load(out / "redbook-5-2-sphere" / "pixel-cycles" / "report.json")
    rdir = out / "redbook-5-2-sphere" / "pixel-cycles"
    assert report["format_version"] == 1 and report["kind"] == "check"
    assert report["versions"] == {"gl_lighting": VERSION, "python": platform.python_version(),
                                  "numpy": __import__("numpy").__version__, "blender": bpy.app.version_string}
    assert report["inputs"]["scene"]["sha256"] == hashlib.sha256(SPHERE.read_bytes()).hexdigest()
    assert (rdir / report["scene"]).resolve() == SPHERE.resolve()
    assert all((rdir / f).is_file() for f in report["files"].values())
    summary = strict_load(out / "summary.json")
    assert summary["complete"] and summary["counts"] == {"tasks": 4, "ok": 1, "fail": 1, "error": 2}
    rows = summary["tasks"]
    assert [(Path(r["task"]["input"]).name, r["task"]["method"], r["status"]) for r in rows] == [
        ("redbook-5-2-sphere.json", "pixel", "fail"), ("redbook-5-2-sphere.json", "smooth", "ok"),
        ("empty.json", "pixel", "error"), ("empty.json", "smooth", "error")]
    assert (out / rows[0]["report"]).resolve() == (rdir / "report.json").resolve()
    assert rows[0]["max_error_255"] == report["overall"]["max_error_255"] > 0.5
    assert "draws nothing" in rows[2]["error"]

    suite = ET.parse(junit).getroot().find("testsuite")
    assert (suite.get("tests"), suite.get("failures"), suite.get("errors")) == ("4", "1", "2")
    cases = suite.findall("testcase")
    assert [(Path(c.get("classname")).name, c.get("name")) for c in cases] == [
        ("redbook-5-2-sphere.json", "pixel cycles"), ("redbook-5-2-sphere.json", "smooth cycles"),
        ("empty.json", "pixel cycles"), ("empty.json", "smooth cycles")]
    failure = cases[0].find("failure")
    assert failure is not None and f"max {report['overall']['max_error_255']:.4f}/255 (tolerance 0.5)" in \
        failure.get("message")
    assert cases[1].find("failure") is None and cases[1].find("error") is None
    assert "draws nothing" in cases[2].find("error").get("message")


def test_resume_skips_unchanged_inputs_only(tmp_path, capsys):
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    a.write_bytes(SPHERE.read_bytes())
    b.write_bytes(SPIN.read_bytes())
    out = tmp_path / "out"
    args = ["check", str(a), str(b), "--method", "pixel", "--size", "32x32", "--out", str(out)]
    assert cli.main(args) == 0
    first = strict_load(out / "summary.json")["tasks"]
    d = json.loads(b.read_text())
    d["lights"][0]["diffuse"] = [0.5, 0.25, 1.0, 1.0]  # b's content changes: it is checked again
    b.write_text(json.dumps(d))
    capsys.readouterr()
    assert cli.main(args + ["--resume", str(out)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert any(line.startswith("[") and "a.json" in line and line.endswith("(resumed)") for line in lines)
    assert not any("b.json" in line and "(resumed)" in line for line in lines)
    rows = strict_load(out / "summary.json")["tasks"]
    assert [r["resumed"] for r in rows] == [True, False]
    assert rows[0]["max_error_255"] == first[0]["max_error_255"]
    assert rows[1]["task"]["key"] != first[1]["task"]["key"]
    capsys.readouterr()
    # another size is another input: nothing is resumed
    assert cli.main(args[:-4] + ["--size", "24x24", "--out", str(out), "--resume", str(out)]) == 0
    assert "(resumed)" not in capsys.readouterr().out


def test_check_from_a_script_keeps_the_open_file(factory_startup, tmp_path):
    bpy = factory_startup
    cube = bpy.data.objects["Cube"]
    cube.location = (0.5, -1.0, 2.0)
    before = {name: sorted(i.name for i in getattr(bpy.data, name))
              for name in ("scenes", "objects", "meshes", "materials", "node_groups", "lights", "cameras", "worlds")}
    result = checker.check(SPHERE, tmp_path / "o", method="pixel", size=(32, 32))
    assert result.ok and result.report["overall"]["max_error_255"] <= 0.5 and result.report["overall"]["pixels"] > 100
    after = {name: sorted(i.name for i in getattr(bpy.data, name)) for name in before}
    assert after == before
    assert bpy.context.scene.name == "Scene" and tuple(cube.location) == (0.5, -1.0, 2.0)
    assert cube.active_material.name == "Material" and bpy.context.scene.camera.name == "Camera"


def test_bad_batch_options_are_refused_before_rendering(tmp_path, capsys):
    out = tmp_path / "out"
    cases = [(["--method", "smooth,phong"], "--method = 'smooth,phong': 'phong' must be one of smooth, flat, pixel"),
             (["--engine", "cycles,workbench"], "--engine = 'cycles,workbench': 'workbench' must be one of cycles, eevee"),
             (["--jobs", "0"], "--jobs = 0: must be at least 1"),
             (["--junit", str(tmp_path)], f"--junit = {str(tmp_path)!r}: is a directory"),
             (["--junit", str(tmp_path / "no" / "j.xml")], "cannot be written: No such file or directory"),
             (["--resume", str(tmp_path / "none")], "is not a folder")]
    for extra, message in cases:
        assert cli.main(["check", str(SPHERE), str(SPIN), "--out", str(out), *extra]) == 2
        err = capsys.readouterr().err
        assert message in err, (extra, err)
    assert not out.exists()
    assert cli.main(["check", str(tmp_path / "*.json"), "--out", str(out)]) == 2
    assert "= 'a pattern': matches no scene file" in capsys.readouterr().err
