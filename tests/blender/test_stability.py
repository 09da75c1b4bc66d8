"""The Blender methods over every edge case of presets/stability (tests/bench/stability.py, which
also writes docs/stability.md): no NaN or Inf in any image, and each method within its
tolerance of the reference image of its kind (Cycles 0.5/255, EEVEE 1/255), the reference
following docs/reference-policies.md where the spec leaves a case undefined."""
import sys
from pathlib import Path

import pytest

from blender_helpers import require_bpy

bpy = require_bpy()

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))
import stability  # noqa: E402

RUNS = [("cycles", "smooth"), ("cycles", "flat"), ("cycles", "pixel"), ("eevee", "smooth")]


@pytest.mark.parametrize("engine,method", RUNS)
@pytest.mark.parametrize("case", stability.CASES, ids=lambda p: p.stem)
def test_edge_case(case, engine, method):
    if engine == "eevee":
        from gl_lighting.blender.scene_io import exact_render

        exact_render.require_engine("eevee")
    row = stability.evaluate(case, engine, method)
    assert row["non_finite"] == 0, row
    assert row["pixels"] > 0, row
    assert row["status"] == "ok", row
