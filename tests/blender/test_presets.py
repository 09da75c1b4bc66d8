"""Every bundled preset through the checker (Cycles, per pixel) within 0.5/255 on interior pixels."""
import json
from pathlib import Path

import pytest

from blender_helpers import require_bpy

require_bpy()

from gl_lighting import checker  # noqa: E402
from gl_lighting.core import imageio  # noqa: E402

PRESETS = sorted((Path(__file__).resolve().parents[2] / "presets" / "scenes").glob("*.json"))


@pytest.mark.parametrize("path", PRESETS, ids=[p.stem for p in PRESETS])
def test_preset_matches_reference_per_pixel(path, tmp_path):
    s = json.loads(path.read_text())
    w, h = s.get("viewport", [256, 256])
    size = (96, round(96 * h / w))
    result = checker.check(path, tmp_path, method="pixel", size=size, reset=False)
    overall = result.report["overall"]
    assert result.ok, result.summary()
    assert overall["max_error_255"] <= 0.5
    assert overall["pixels"] > 0.1 * size[0] * size[1]  # a real comparison, not a sliver
    assert result.report["coverage"]["differ"] <= 2  # same silhouettes (pixel centres, same rules)
    report = json.loads((tmp_path / "report.json").read_text())
    assert report["ok"] and set(report["objects"]) == {o["name"] for o in s["objects"]}
    png = imageio.read_png(tmp_path / "side_by_side.png")
    assert png.shape == (size[1], 3 * size[0] + 4, 3)
