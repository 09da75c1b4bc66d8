"""check on a cube whose edge lies on a row of pixel centres (tests/test_seam_ties.py works the
pixels out by hand): Cycles shows the other face along that row, so without the "face_seam"
rule the valid scene failed (138.8/255); the rule leaves out those 9 interior pixels, counts them
in report.json, and every other interior pixel is still held to the tolerance."""
import json

import numpy as np

from blender_helpers import require_bpy

bpy = require_bpy()

from gl_lighting import cli  # noqa: E402
from gl_lighting.blender.scene_io import exact_render  # noqa: E402
from gl_lighting.core import compare, render  # noqa: E402
from test_seam_ties import COLS, ROW, TURN_X, cube_dict, cube_scene  # noqa: E402


def test_the_seam_is_left_out_and_counted(tmp_path):
    s = cube_scene(TURN_X)
    path = tmp_path / "cube.json"
    path.write_text(json.dumps(cube_dict(TURN_X)))
    assert cli.main(["check", str(path), "--out", str(tmp_path / "out")]) == 0
    report = json.loads((tmp_path / "out" / "report.json").read_text())
    assert report["coverage"]["seam_ties_excluded"] == 9 and report["coverage"]["edge_ties_excluded"] == 0
    assert report["ok"] and report["overall"]["max_error_255"] <= report["tolerance_255"]

    ref = render.render(s, "smooth")
    blender = exact_render.read_exr(str(tmp_path / "out" / "blender.exr"))
    interior = compare.interior_mask(ref.coverage & (blender[..., 3] > 0))
    assert report["coverage"]["interior"] == interior.sum() - 9
    seam = np.zeros_like(interior)
    seam[ROW, COLS[1]:COLS[-1]] = True
    assert compare.compare(blender, ref.rgba, seam).max_error_255 > 10  # the other face: a real tie
    assert compare.compare(blender, ref.rgba, interior & ~seam).max_error_255 <= report["tolerance_255"]
