"""Resource budgets (docs/limits.md): what a request may cost before anything is allocated.

A scene file can ask for far more than a machine has (a 10⁹-slice sphere, a 16384² viewport):
the memory a request needs is estimated from its sizes alone and refused, with the estimate in
the message, when it exceeds the budget. The per-item costs were measured on the reference's
peaks (tests/bench/memory.py) and rounded up.
"""
from __future__ import annotations

import os
import re

from .state import GLStateError

MEMORY_ENV = "GL_LIGHTING_MEMORY_BUDGET"
DEFAULT_MEMORY_BUDGET = 4 << 30  # fits a machine of 8 GiB with room for the interpreter and Blender
SCENE_FILE_ENV = "GL_LIGHTING_MAX_SCENE_BYTES"
DEFAULT_MAX_SCENE_BYTES = 64 << 20  # parsed JSON takes ~10x its text: 64 MiB of text is ~1 GiB in Python
MAX_NESTING = 64  # a scene file's deepest natural value (an inline normal) is 6 levels down

# peak bytes of the reference (measured: 378 B per covered pixel per pixel, 297 smooth, 225 flat;
# 1.4-1.55 GB for a 10⁶-vertex grid mesh with its 2·10⁶ triangles, built and rendered)
REFERENCE_BYTES_PER_PIXEL = 400
BYTES_PER_VERTEX = 800
BYTES_PER_TRIANGLE = 400
# Blender's side of a check, per pixel, on top of the reference: Cycles' buffers, the EXR read back,
# the comparison's float64 copies, the side-by-side (measured: a 2048² check of the sphere peaks at
# 1.6 GB from 0.45 GB at 256², ~290 B per pixel for everything together)
BLENDER_BYTES_PER_PIXEL = 200
# and per object: a Blender object, its mesh and modifier (measured: 1000 cubes add 171 MB to a check)
BLENDER_BYTES_PER_OBJECT = 200_000

_override: int | None = None

_UNITS = {"": 1, "k": 1 << 10, "m": 1 << 20, "g": 1 << 30, "t": 1 << 40}


def parse_bytes(path: str, text: str) -> int:
    """'4G', '512M', '1.5g', '1000000' (bytes); binary units."""
    m = re.fullmatch(r"\s*(\d+(?:\.\d+)?)\s*([kKmMgGtT]?)i?[bB]?\s*", str(text))
    if not m:
        raise GLStateError(path, text, "must be a size in bytes, e.g. 4G, 512M or 1000000")
    number = float(m.group(1))
    if number > 1 << 60:  # beyond any machine (and float("9" * 400) is inf)
        raise GLStateError(path, text, "must be at most 2^60 bytes")
    value = int(number * _UNITS[m.group(2).lower()])
    if value <= 0:
        raise GLStateError(path, text, "must be > 0")
    return value


def set_memory_budget(value: int | None) -> None:
    """The --memory-budget option: overrides the environment for this process."""
    global _override
    _override = value


def memory_budget() -> tuple[int, str]:
    """The budget in bytes and where it came from (for the message)."""
    if _override is not None:
        return _override, "--memory-budget"
    if os.environ.get(MEMORY_ENV):
        return parse_bytes(MEMORY_ENV, os.environ[MEMORY_ENV]), MEMORY_ENV
    return DEFAULT_MEMORY_BUDGET, "the default budget"


def max_scene_bytes() -> int:
    if os.environ.get(SCENE_FILE_ENV):
        return parse_bytes(SCENE_FILE_ENV, os.environ[SCENE_FILE_ENV])
    return DEFAULT_MAX_SCENE_BYTES


def show_bytes(n: int) -> str:
    if n >= 1 << 60:  # a 10⁴⁰⁰-slice sphere: no float holds the estimate
        return f"more than {1 << 20} TiB"
    for unit, size in (("TiB", 1 << 40), ("GiB", 1 << 30), ("MiB", 1 << 20), ("KiB", 1 << 10)):
        if n >= size:
            return f"{n / size:.1f} {unit}"
    return f"{int(n)} B"


def mesh_bytes(vertices: int, triangles: int) -> int:
    return vertices * BYTES_PER_VERTEX + triangles * BYTES_PER_TRIANGLE


def require(path: str, value, estimate: int, what: str) -> None:
    """Refuse a request whose estimated memory exceeds the budget."""
    budget, source = memory_budget()
    if estimate > budget:
        raise GLStateError(path, value, f"{what} needs about {show_bytes(estimate)}, more than the memory budget "
                                        f"of {show_bytes(budget)} ({source}; raise it with --memory-budget or "
                                        f"{MEMORY_ENV})")
