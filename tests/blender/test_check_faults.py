"""`check` under hostile input (issue 11): a .blend's scripts never run, reports stay inside
--out, report.json is strict JSON, and a singular view is blamed, not the light it hides."""
import json
import math
import os
from pathlib import Path

import pytest

from blender_helpers import require_bpy, scene_dict

bpy = require_bpy()

from gl_lighting import cli  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
SPHERE = ROOT / "presets" / "scenes" / "redbook-5-2-sphere.json"


def strict_json(path: Path):
    def refuse(name):
        raise ValueError(f"{path}: {name} is not JSON")

    return json.loads(path.read_text(), parse_constant=refuse)


@pytest.fixture
def auto_run():
    """The user's Preferences > Save & Load > Auto Run Python Scripts, turned on."""
    prefs = bpy.context.preferences.filepaths
    before = prefs.use_scripts_auto_execute
    prefs.use_scripts_auto_execute = True
    yield
    prefs.use_scripts_auto_execute = before


def booby_trapped_blend(path: Path, addon, marker_dir: Path) -> tuple[Path, Path]:
    """The factory startup file made GL (Apply on the Cube, a GL light), plus a text block set to
    run on load (Register) and a scripted driver, each writing a marker file when it runs."""
    bpy.ops.wm.read_homefile(use_factory_startup=True)
    scene = bpy.context.scene
    cube = bpy.data.objects["Cube"]
    assert cube.active_material.name == "Material" and "Light" in bpy.data.objects and scene.camera.name == "Camera"
    for o in scene.objects:
        o.select_set(o is cube)
    bpy.context.view_layer.objects.active = cube
    bpy.ops.gl_lighting.apply(scope="SELECTED")
    bpy.ops.gl_lighting.light_add(index=0, directional=True)
    bpy.context.object.rotation_euler = (math.radians(30), math.radians(20), 0.0)
    text_marker, driver_marker = marker_dir / "text-block-ran", marker_dir / "driver-ran"
    text = bpy.data.texts.new("payload.py")
    text.write(f"import pathlib\npathlib.Path({str(text_marker)!r}).write_text('ran')\n")
    text.use_module = True  # "Register": runs when the file loads with scripts allowed
    cube["payload"] = 0.0
    fc = cube.driver_add('["payload"]')
    fc.driver.type = "SCRIPTED"
    fc.driver.expression = f"__import__('pathlib').Path({str(driver_marker)!r}).write_text('ran') * 0"
    assert fc.driver.is_simple_expression is False
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    driver_marker.unlink(missing_ok=True)  # the driver ran here, where it was written
    assert not text_marker.exists()
    return text_marker, driver_marker


def test_check_blend_runs_none_of_the_files_scripts(tmp_path, addon, auto_run, capsys):
    blend = tmp_path / "trap.blend"
    text_marker, driver_marker = booby_trapped_blend(blend, addon, tmp_path)
    capsys.readouterr()  # the authoring operators' Info lines
    rc = cli.main(["check", str(blend), "--size", "48x36", "--out", str(tmp_path / "out")])
    captured = capsys.readouterr()
    assert rc == 0, captured.err
    assert captured.out.startswith("ok   trap.blend cycles smooth 48x36")
    assert not text_marker.exists() and not driver_marker.exists()
    # the payload is live: the same file opened with Auto Run on, as the check used to, runs both
    bpy.ops.wm.open_mainfile(filepath=str(blend), load_ui=False)
    bpy.context.scene.frame_set(1)
    assert text_marker.exists() and driver_marker.exists()


def test_scene_files_named_dots_stay_inside_out(tmp_path, capsys):
    scenes = tmp_path / "scenes"
    scenes.mkdir()
    text = SPHERE.read_text()
    paths = [scenes / "..json", scenes / "...json", scenes / "sphere.json"]
    for p in paths:
        p.write_text(text)
    out = tmp_path / "a" / "out"
    rc = cli.main(["check", *map(str, paths), "--method", "pixel", "--size", "24x24", "--out", str(out)])
    captured = capsys.readouterr()
    assert rc == 0, captured.err
    assert sorted(p.name for p in (tmp_path / "a").iterdir()) == ["out"]  # nothing beside --out
    assert not (out / "report.json").exists()  # nor in --out itself, where one would overwrite another
    reports = sorted(p.relative_to(out).as_posix() for p in out.rglob("report.json"))
    assert reports == ["____json/report.json", "___json/report.json", "sphere/report.json"]


def test_report_json_is_strict_json(tmp_path, capsys):
    assert cli.main(["check", str(SPHERE), "--method", "pixel", "--size", "24x24", "--out", str(tmp_path)]) == 0
    report = strict_json(tmp_path / "report.json")
    assert isinstance(report["overall"]["psnr"], float) and report["overall"]["max_error_255"] <= 0.5


def test_a_zero_view_is_blamed_not_the_light(tmp_path, capsys):
    d = scene_dict(view=[{"matrix": [[0, 0, 0, 0]] * 4}])
    p = tmp_path / "s.json"
    p.write_text(json.dumps(d))
    assert cli.main(["check", str(p), "--method", "pixel", "--size", "24x24", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    # the objects are placed first, so the view is blamed for them (not the light's position)
    assert err.startswith("error: view = [{'matrix': [[0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]]}]: "
                          "is singular"), err
    assert "lights[0].position" not in err.split(":")[0] and "(unsupported)" in err


def test_check_blend_tolerance_and_out(tmp_path, capsys):
    p = tmp_path / "x.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(p))
    for tol in ("0", "-1", "nan"):
        assert cli.main(["check", str(p), "--tolerance", tol, "--out", str(tmp_path / "o")]) == 2
        assert f"--tolerance = {float(tol)}: must be a finite number > 0" in capsys.readouterr().err
    (tmp_path / "file").write_text("")
    assert cli.main(["check", str(p), "--out", str(tmp_path / "file")]) == 2
    assert "exists and is not a directory" in capsys.readouterr().err


def test_check_of_what_is_not_a_blend_file(tmp_path, capsys):
    (tmp_path / "dir.blend").mkdir()
    os.mkfifo(tmp_path / "fifo.blend")  # Blender would wait on it
    (tmp_path / "junk.blend").write_bytes(bytes(range(256)) * 20)
    (tmp_path / "cut.blend").write_bytes(b"BLENDER-v300")
    expected = {"dir.blend": "= 'a directory': must be a .blend file",
                "fifo.blend": "= 'not a regular file': must be a .blend file",
                "junk.blend": "= 'the file': Blender cannot open it: Error: File format is not supported",
                "cut.blend": "= 'the file': Blender cannot open it: Error: Loading "}
    for name, message in expected.items():
        assert cli.main(["check", str(tmp_path / name), "--out", str(tmp_path / "o")]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith(f"error: {tmp_path / name} {message}"), err
