"""The extension builds and validates with the bpy wheel's own blender_ext.py, and installs and
enables from the zip (bpy.ops.extensions.package_install_files) in a throw-away user directory
(BLENDER_USER_RESOURCES), where it runs as bl_ext.user_default.gl_lighting: relative imports,
registration, the panels and an operator, and a clean disable. The zip holds the add-on, the Red
Book scenes and the GPL text, and nothing of the tests; `make extension` needs no venv."""
import os
import shutil
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

from blender_helpers import require_bpy

bpy = require_bpy()

ROOT = Path(__file__).resolve().parents[2]
SCRIPTS = Path(bpy.utils.system_resource("SCRIPTS"))  # <bpy>/5.0/scripts
BLENDER_EXT = SCRIPTS / "addons_core" / "bl_pkg" / "cli" / "blender_ext.py"
TAGS = SCRIPTS / "modules" / "_bpy_internal" / "extensions" / "tags.py"

if not BLENDER_EXT.exists():
    pytest.skip(f"{BLENDER_EXT} is not in this bpy build", allow_module_level=True)


@pytest.fixture(scope="module")
def built_zip(tmp_path_factory):
    out = tmp_path_factory.mktemp("dist")
    p = subprocess.run([sys.executable, str(BLENDER_EXT), "build", "--source-dir", str(ROOT), "--output-dir", str(out)],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stdout + p.stderr
    zips = list(out.glob("*.zip"))
    assert len(zips) == 1, p.stdout
    return zips[0]


def test_build_and_validate(built_zip):
    p = subprocess.run([sys.executable, str(BLENDER_EXT), "validate", str(built_zip), "--valid-tags", str(TAGS)],
                       capture_output=True, text=True)
    assert p.returncode == 0 and "Success" in p.stdout, p.stdout + p.stderr
    names = zipfile.ZipFile(built_zip).namelist()
    assert "blender_manifest.toml" in names and "__init__.py" in names
    assert "addon/blender/editing/panels/property_tabs.py" in names and "addon/core/state.py" in names
    assert not any(n.startswith(("tests/", "docs/", ".git")) or "__pycache__" in n or ".egg-info" in n
                   for n in names), names


def tracked(*patterns):
    out = subprocess.run(["git", "ls-files", *patterns], cwd=ROOT, capture_output=True, text=True, check=True).stdout
    return set(out.split())


def test_zip_holds_the_addon_scenes_and_license_and_no_test_data(built_zip):
    """Exactly: the add-on's sources, presets/scenes, the preset libraries (presets/materials,
    presets/lights, and presets/spheres: the library check's), LICENSE, README, the manifest and the shim."""
    names = set(zipfile.ZipFile(built_zip).namelist())
    expected = (tracked("addon/*.py") | tracked("presets/scenes/*.json") | tracked("presets/materials/*.json")
                | tracked("presets/lights/*.json") | tracked("presets/spheres/*.json")
                | {"LICENSE", "README.md", "blender_manifest.toml", "__init__.py"})
    assert names == expected, (sorted(names - expected), sorted(expected - names))
    assert not any(n.startswith(("presets/stability/", "tests/", "tools/")) for n in names)
    gpl = zipfile.ZipFile(built_zip).read("LICENSE").decode()
    assert gpl == (ROOT / "LICENSE").read_text()
    assert gpl.lstrip().startswith("GNU GENERAL PUBLIC LICENSE") and "Version 3, 29 June 2007" in gpl
    assert "TERMS AND CONDITIONS" in gpl and "END OF TERMS AND CONDITIONS" in gpl


def test_manifest_says_what_it_needs():
    m = tomllib.loads((ROOT / "blender_manifest.toml").read_text())
    assert m["permissions"]["files"] and len(m["tagline"]) <= 64
    assert m["maintainer"] == "GL Lighting developers" and "example" not in m["maintainer"]
    assert m["license"] == ["SPDX:GPL-3.0-or-later"]
    # the oldest Blender the suite is run on (bpy 4.5 LTS): no older minimum than that
    assert tuple(int(v) for v in m["blender_version_min"].split(".")) >= (4, 5, 0)
    assert tuple(bpy.app.version) >= (4, 5, 0)


def test_make_extension_needs_only_a_python_and_blenders_tool(tmp_path):
    """`make extension` with a Python that has no bpy and no venv in a copy of the checkout: the
    tool named by BLENDER_EXT builds and validates the zip."""
    plain = shutil.which("python3")
    if plain is None:
        pytest.skip("no python3 on PATH")
    checkout = tmp_path / "checkout"
    shutil.copytree(ROOT, checkout, ignore=shutil.ignore_patterns(".venv", "dist", "__pycache__", ".git"))
    env = dict(os.environ, BLENDER_EXT=str(BLENDER_EXT))
    env.pop("PYTHONPATH", None)
    env.pop("VIRTUAL_ENV", None)
    p = subprocess.run(["make", "extension", f"PYTHON={plain}", f"DIST={tmp_path / 'out'}"], cwd=checkout,
                       capture_output=True, text=True, env=env, timeout=300)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "Success" in p.stdout and not (checkout / ".venv").exists()
    assert [z.name for z in (tmp_path / "out").glob("*.zip")] == ["gl_lighting-0.1.0.zip"]


INSTALL = r"""
import sys
import bpy
zip_path = sys.argv[-1]
assert bpy.ops.extensions.package_install_files(filepath=zip_path, repo="user_default",
                                                enable_on_install=True) == {"FINISHED"}
module = "bl_ext.user_default.gl_lighting"
assert module in bpy.context.preferences.addons, list(bpy.context.preferences.addons.keys())
for name in ("GL_LIGHTING_OT_apply", "GL_LIGHTING_OT_remove", "GL_LIGHTING_OT_setup_exact_render",
             "DATA_PT_gl_light", "MATERIAL_PT_gl_material", "SCENE_PT_gl_lighting", "VIEW3D_PT_gl_lights"):
    assert hasattr(bpy.types, name), name
bpy.ops.wm.read_homefile(use_empty=True)
bpy.ops.gl_lighting.light_add(index=0, directional=True)
bpy.ops.mesh.primitive_uv_sphere_add()
bpy.ops.gl_lighting.apply(scope="SELECTED")
mat = bpy.context.object.active_material
assert mat.node_tree.nodes["GL lighting"].node_tree.name == "GL smooth none L0d s0f shade", mat.node_tree.nodes[0].name
bpy.context.object.active_material.gl_material.front_shininess = 20.0  # live recompile in the extension
assert mat.node_tree.nodes["GL lighting"].node_tree.name == "GL smooth none L0d shade"
import importlib, os
cache = importlib.import_module(module + ".addon.blender.nodegen.group_cache")
assert "GL_LIGHTING_CACHE" not in os.environ
assert str(cache.folder()).startswith(bpy.utils.extension_path_user(module)), cache.folder()  # its own folder
bpy.ops.preferences.addon_disable(module=module)
assert not hasattr(bpy.types, "GL_LIGHTING_OT_apply") and not hasattr(bpy.types.Scene, "gl_state")
print("INSTALLED-AND-RAN")
"""


def test_install_enable_run_disable(built_zip, tmp_path):
    script = tmp_path / "install.py"
    script.write_text(INSTALL)
    env = dict(os.environ, BLENDER_USER_RESOURCES=str(tmp_path / "user"))
    env.pop("PYTHONPATH", None)
    env.pop("GL_LIGHTING_CACHE", None)  # the extension's own default
    p = subprocess.run([sys.executable, str(script), str(built_zip)], capture_output=True, text=True, env=env,
                       cwd=tmp_path, timeout=300)
    assert p.returncode == 0 and "INSTALLED-AND-RAN" in p.stdout, p.stdout[-3000:] + p.stderr[-3000:]
    assert (tmp_path / "user" / "extensions" / "user_default" / "gl_lighting" / "blender_manifest.toml").exists()
