"""`blender -c gl_lighting ...`: the extension registers its command with Blender's command-line
API (bpy.utils.register_cli_command) in register() and removes it in unregister(). The bpy wheel
has no `-c` (that is the blender binary's argument parser, and no Blender binary is here), so
the registered callback is called with an argv, as Blender calls it: in this process with the
package registered, and in a throw-away Blender user folder with the extension installed from
its zip (bl_ext.user_default.gl_lighting), each running a real check."""
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from blender_helpers import require_bpy

bpy = require_bpy()

import gl_lighting  # noqa: E402
from gl_lighting.blender import cli_command  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
SPHERE = ROOT / "presets" / "scenes" / "redbook-5-2-sphere.json"
SCRIPTS = Path(bpy.utils.system_resource("SCRIPTS"))
BLENDER_EXT = SCRIPTS / "addons_core" / "bl_pkg" / "cli" / "blender_ext.py"


def registered_with_blender(capfd) -> bool:
    """Whether Blender holds a command 'gl_lighting': registering the id again warns of a duplicate
    (the probe is removed at once)."""
    capfd.readouterr()
    probe = bpy.utils.register_cli_command(cli_command.COMMAND, lambda argv: 0)
    bpy.utils.unregister_cli_command(probe)
    captured = capfd.readouterr()
    return 'registered duplicate command "gl_lighting"' in captured.out + captured.err


def test_register_adds_the_command_and_unregister_removes_it(capfd):
    assert cli_command.handle() is None and not registered_with_blender(capfd)
    gl_lighting.register()
    try:
        handle = cli_command.handle()
        assert handle is not None and registered_with_blender(capfd)
    finally:
        gl_lighting.unregister()
    assert cli_command.handle() is None and not registered_with_blender(capfd)
    with pytest.raises(ValueError, match="already been removed"):
        bpy.utils.unregister_cli_command(handle)


def test_the_command_runs_a_check(tmp_path, capfd):
    gl_lighting.register()
    try:
        out = tmp_path / "out"
        rc = cli_command.execute(["check", str(SPHERE), "--method", "pixel", "--size", "40x40", "--out", str(out)])
        printed = capfd.readouterr().out
        assert rc == 0 and "ok   redbook-5-2-sphere.json cycles pixel" in printed
        report = json.loads((out / "report.json").read_text())
        assert report["ok"] and report["overall"]["max_error_255"] <= 0.5 and report["overall"]["pixels"] > 400

        assert cli_command.execute(["check", "--help"]) == 0
        shown = capfd.readouterr().out
        assert shown.startswith("usage: blender -c gl_lighting check") and "exit status:" in shown
        assert cli_command.execute(["check", str(SPHERE), "--bogus"]) == 2
        assert "(see blender -c gl_lighting check --help)" in capfd.readouterr().err
        assert cli_command.execute(["check", str(SPHERE), "--jobs", "2", "--out", str(tmp_path / "j")]) == 2
        assert "error: --jobs 2: worker processes need a Python with the bpy wheel" in capfd.readouterr().err
        assert not (tmp_path / "j").exists()
    finally:
        gl_lighting.unregister()


INSTALLED = r"""
import json, sys
import bpy
zip_path, scene, out = sys.argv[-3:]
assert bpy.ops.extensions.package_install_files(filepath=zip_path, repo="user_default",
                                                enable_on_install=True) == {"FINISHED"}
import bl_ext.user_default.gl_lighting.addon.blender.cli_command as command
assert command.handle() is not None
probe = bpy.utils.register_cli_command("gl_lighting", lambda argv: 0)  # warns: the id is taken
bpy.utils.unregister_cli_command(probe)
rc = command.execute(["check", scene, "--size", "40x40", "--out", out])
print("CHECK-EXIT", rc, flush=True)
bpy.ops.preferences.addon_disable(module="bl_ext.user_default.gl_lighting")
assert command.handle() is None
print("DISABLED", flush=True)
"""


@pytest.mark.skipif(not BLENDER_EXT.exists(), reason="blender_ext.py is not in this bpy build")
def test_the_installed_extension_registers_and_runs_the_command(tmp_path):
    p = subprocess.run([sys.executable, str(BLENDER_EXT), "build", "--source-dir", str(ROOT), "--output-dir",
                        str(tmp_path)], capture_output=True, text=True)
    assert p.returncode == 0, p.stdout + p.stderr
    (zip_path,) = tmp_path.glob("*.zip")
    script = tmp_path / "installed.py"
    script.write_text(INSTALLED)
    env = dict(os.environ, BLENDER_USER_RESOURCES=str(tmp_path / "user"))
    env.pop("PYTHONPATH", None)  # the extension's own copy, not this checkout
    out = tmp_path / "out"
    p = subprocess.run([sys.executable, str(script), str(zip_path), str(SPHERE), str(out)], capture_output=True,
                       text=True, env=env, cwd=tmp_path, timeout=300)
    assert p.returncode == 0 and "DISABLED" in p.stdout, p.stdout[-3000:] + p.stderr[-3000:]
    assert "CHECK-EXIT 0" in p.stdout and 'registered duplicate command "gl_lighting"' in p.stdout + p.stderr
    report = json.loads((out / "report.json").read_text())
    assert report["ok"] and report["overall"]["pixels"] > 400 and report["method"] == "smooth"
