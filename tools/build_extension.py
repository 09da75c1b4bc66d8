"""Build (and validate) the extension zip with Blender's own tool, without the development
environment: blender_ext.py needs only Python >= 3.11's standard library (tomllib, zipfile).

Where the tool comes from, first found wins: --blender-ext or $BLENDER_EXT (a blender_ext.py);
a Blender binary ($BLENDER, or `blender` on PATH), run as `blender --command extension ...`;
a bpy wheel already installed for this Python or in ./.venv. Usage:
    python3 tools/build_extension.py [--output-dir dist] [--blender-ext PATH]
"""
from __future__ import annotations

import argparse
import glob
import os
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TOOL = "addons_core/bl_pkg/cli/blender_ext.py"


def _version_key(path: str) -> tuple:
    part = Path(path).parts[-6]  # <site>/bpy/<major.minor>/scripts/addons_core/bl_pkg/cli/blender_ext.py
    return tuple(int(p) for p in part.split(".") if p.isdigit())


def find_wheel_tool() -> str | None:
    """blender_ext.py of the newest bpy on this Python's path or in the checkout's .venv."""
    sites = [p for p in sys.path if p] + glob.glob(str(ROOT / ".venv" / "lib" / "python3*" / "site-packages"))
    found = [f for site in sites for f in glob.glob(os.path.join(site, "bpy", "*", "scripts", TOOL))]
    return max(found, key=_version_key) if found else None


def commands(blender_ext: str | None) -> tuple[list[str], str]:
    """The command prefix that runs Blender's extension tool, and where it came from."""
    blender_ext = blender_ext or os.environ.get("BLENDER_EXT")
    if blender_ext:
        return [sys.executable, blender_ext], blender_ext
    binary = os.environ.get("BLENDER") or shutil.which("blender")
    if binary:
        return [binary, "--background", "--factory-startup", "--command", "extension"], binary
    tool = find_wheel_tool()
    if tool:
        return [sys.executable, tool], tool
    sys.exit("error: Blender's extension tool not found: install Blender (or set BLENDER=/path/to/blender), or "
             "pass --blender-ext /path/to/blender_ext.py (it is in a bpy wheel under "
             f"bpy/<version>/scripts/{TOOL})")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--output-dir", default=str(ROOT / "dist"))
    ap.add_argument("--blender-ext", help="path to Blender's blender_ext.py")
    args = ap.parse_args(argv)
    if sys.version_info < (3, 11):
        sys.exit(f"error: Python {sys.version.split()[0]}: Blender's extension tool needs Python >= 3.11 (tomllib)")
    cmd, source = commands(args.blender_ext)
    out = Path(args.output_dir)
    out.mkdir(parents=True, exist_ok=True)
    print(f"building with {source}")
    rc = subprocess.call(cmd + ["build", "--source-dir", str(ROOT), "--output-dir", str(out)])
    if rc:
        return rc
    manifest = (ROOT / "blender_manifest.toml").read_text()
    version = next(line.split('"')[1] for line in manifest.splitlines() if line.startswith("version"))
    return subprocess.call(cmd + ["validate", str(out / f"gl_lighting-{version}.zip")])


if __name__ == "__main__":
    sys.exit(main())
