"""What every report.json and summary.json records besides the figures: the format version,
the versions of what produced it, the inputs' content hashes, and paths relative to the output
folder, so a report moved with its folder still names its files (docs/report.schema.json)."""
from __future__ import annotations

import hashlib
import os
import platform
from pathlib import Path

import numpy as np

from .version import VERSION

FORMAT_VERSION = 1  # raised when a field changes meaning or goes away; new fields keep it
SCHEMA = Path(__file__).resolve().parent.parent / "docs" / "report.schema.json"


def sha256_file(path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def versions() -> dict:
    """The project, Python and numpy, and Blender's if bpy is already imported (never imported
    here: a summary written by a client without bpy says "blender": null)."""
    import sys

    bpy = sys.modules.get("bpy")
    return {"gl_lighting": VERSION, "python": platform.python_version(), "numpy": np.__version__,
            "blender": bpy.app.version_string if bpy is not None else None}


def relative(path, out) -> str:
    """`path` as seen from the folder `out` (POSIX separators)."""
    return Path(os.path.relpath(Path(path).resolve(), Path(out).resolve())).as_posix()


def stamp(report: dict, out, inputs: dict) -> dict:
    """Adds the provenance fields; `inputs` maps a role ("scene", "blend") to a file."""
    report["format_version"] = FORMAT_VERSION
    report["kind"] = "check"
    report["versions"] = versions()
    report["inputs"] = {role: {"path": relative(p, out), "sha256": sha256_file(p)} for role, p in inputs.items()}
    return report
