"""Blender's per-vertex and flat methods against real GL: Mesa's fixed-function pipeline (OSMesa,
llvmpipe) drawing the same scenes. Within 1/255 on interior pixels that both rasterisers drew
from the same triangle, leaving out triangles touching a vertex where this Mesa departs from
GL 2.1 (the named rules of tests/mesa_gl.py, each proven in test_mesa_departures.py).

Scenes: the bundled presets and the first 40 seeded random scenes of the Mesa conformance
test (two-sided, separate specular, local viewer, every normal mode, colour material...)."""
import pytest

from blender_helpers import require_bpy
from test_mesa_conformance import PRESETS, _excluded_triangles, _our_triangles, load_case

bpy = require_bpy()

import mesa_gl  # noqa: E402
from gl_lighting.blender.scene_io import exact_render, importer  # noqa: E402
from gl_lighting.core import compare  # noqa: E402

MESA_TOL_255 = 1.0
# left out: seeds whose every interior pixel touches a vertex under a departure rule (mostly
# shininess 0 under an attenuated or spot light), so nothing is left to compare
NOTHING_TO_COMPARE = {4, 14, 16, 18, 28}
SEEDS = [k for k in range(41) if k not in NOTHING_TO_COMPARE]
CASES = [f"preset:{p.stem}" for p in PRESETS] + [f"seed:{k}" for k in SEEDS]


def mesa_mask(scene, mesa_tri, interior):
    our_tri, our_front = _our_triangles(scene)
    ex = _excluded_triangles(scene)
    departed = interior & False
    t = our_tri.clip(0)
    for name in mesa_gl.RULE_NAMES:
        departed |= ((our_front & ex["front"][name][t]) | (~our_front & ex["back"][name][t])) & (our_tri >= 0)
    return interior & (mesa_tri == our_tri) & ~departed


@pytest.mark.parametrize("method", ["smooth", "flat"])
@pytest.mark.parametrize("case", CASES)
def test_blender_matches_mesa(gl, case, method):
    scene = load_case(case)
    importer.build_scene(scene, method=method)
    blender = exact_render.render(bpy.context.scene)
    mesa = gl.render(scene, method)
    mesa_tri = gl.triangle_ids(scene)
    interior = compare.interior_mask(blender.coverage & (mesa_tri >= 0))
    mask = mesa_mask(scene, mesa_tri, interior)
    assert mask.sum() >= 40, f"{int(mask.sum())} of {int(interior.sum())} interior pixels compared: too few"
    stats = compare.compare(blender.rgba, mesa, mask)
    assert stats.max_error_255 <= MESA_TOL_255, (case, method, stats)
