"""The Python API from a script in a user's session (docs/python-api.md): check() leaves the
user's open file as it was (its path, objects, a text block, custom properties, modifiers, the
frame), check_blend() refuses to replace it unless asked, and reset=True replaces it as
documented. Starts from the factory startup file, saved as the user's own file."""
import json
from pathlib import Path

import pytest

from blender_helpers import require_bpy

bpy = require_bpy()

from gl_lighting import checker  # noqa: E402
from gl_lighting.checker import CheckError  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
SPHERE = ROOT / "presets" / "scenes" / "redbook-5-2-sphere.json"


def user_file(path):
    """The factory startup file with a user's work in it, saved, then edited further (unsaved)."""
    bpy.ops.wm.read_homefile(use_factory_startup=True)
    cube = bpy.data.objects["Cube"]
    cube.modifiers.new("Bevel", "BEVEL")
    cube["note"] = "mine"
    bpy.data.texts.new("notes.txt").write("keep me")
    bpy.context.scene.frame_set(7)
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    cube.location = (0.5, -1.0, 2.0)  # unsaved work


def state():
    cube = bpy.data.objects["Cube"]
    return {"file": bpy.data.filepath, "dirty": bpy.data.is_dirty, "scene": bpy.context.scene.name,
            "frame": bpy.context.scene.frame_current, "objects": sorted(o.name for o in bpy.data.objects),
            "materials": sorted(m.name for m in bpy.data.materials), "scenes": sorted(s.name for s in bpy.data.scenes),
            "text": bpy.data.texts["notes.txt"].as_string(), "note": cube["note"],
            "modifiers": [m.name for m in cube.modifiers], "location": tuple(cube.location),
            "material": cube.active_material.name, "camera": bpy.context.scene.camera.name}


def test_check_keeps_the_users_open_file(tmp_path):
    user_file(tmp_path / "mine.blend")
    before = state()
    # (bpy 5.3 no longer marks the file dirty for a property set from Python: state() compares it)
    assert before["frame"] == 7 and before["location"] == (0.5, -1.0, 2.0)
    result = checker.check(SPHERE, tmp_path / "o", method="smooth", size=(32, 32))
    assert result.ok and json.loads((tmp_path / "o" / "report.json").read_text())["ok"]
    assert state() == before


def test_check_blend_replaces_the_open_file_only_when_asked(tmp_path):
    other = tmp_path / "other.blend"
    bpy.ops.wm.read_homefile(use_factory_startup=True)
    bpy.ops.wm.save_as_mainfile(filepath=str(other))
    user_file(tmp_path / "mine.blend")
    before = state()
    with pytest.raises(CheckError, match=r"opens the \.blend in place of the open file, which would be lost; "
                                         r"pass replace_file=True"):
        checker.check_blend(other, tmp_path / "o")
    assert state() == before and not (tmp_path / "o").exists()


def test_reset_true_replaces_the_open_file(tmp_path):
    user_file(tmp_path / "mine.blend")
    result = checker.check(SPHERE, tmp_path / "o", method="smooth", size=(32, 32), reset=True)
    assert result.ok
    assert "Cube" not in bpy.data.objects and "notes.txt" not in bpy.data.texts and bpy.data.filepath == ""


def test_the_docs_example_runs(tmp_path, monkeypatch, capsys):
    text = (ROOT / "docs" / "python-api.md").read_text()
    example = text.split("```python\n")[1].split("```")[0]
    monkeypatch.chdir(tmp_path)
    exec(compile(example, "docs/python-api.md", "exec"), {})
    assert json.loads((tmp_path / "build" / "api-example" / "report.json").read_text())["ok"]
    assert "ok   redbook-5-2-sphere.json cycles smooth 64x64" in capsys.readouterr().out
