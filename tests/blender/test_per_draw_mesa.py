"""Blender's per-object draw state against real GL: the supported per-draw random scenes
(per_draw_supported.py) rendered in Cycles and by Mesa's fixed-function pipeline, which sets
each object's state before drawing it. Compared on interior pixels both rasterisers drew from
the same triangle, leaving out triangles under the named Mesa departures computed with each
object's own state (test_mesa_per_draw._excluded), within 0.5/255."""
import numpy as np
import pytest

from blender_helpers import require_bpy

bpy = require_bpy()

from per_draw_supported import per_draw_scene_with_lights, supported_per_draw_scene  # noqa: E402
from test_mesa_per_draw import _excluded  # noqa: E402
from gl_lighting.blender.scene_io import exact_render, importer  # noqa: E402
from gl_lighting.core import compare, render, scene as sc  # noqa: E402

TOLERANCE_255 = 0.5
SEEDS = range(40)


@pytest.mark.parametrize("seed", SEEDS)
def test_per_draw_scene_in_blender_matches_mesa(gl, seed):
    compare_with_mesa(gl, seed, sc.scene_from_dict(supported_per_draw_scene(seed)))


@pytest.mark.parametrize("seed", SEEDS)
def test_per_draw_scene_with_light_overrides_in_blender_matches_mesa(gl, seed):
    """Lights re-specified between draws (placements) and lights only some draws have, as Mesa
    draws them: glLight called again under the draw's modelview before the draw."""
    compare_with_mesa(gl, seed, sc.scene_from_dict(per_draw_scene_with_lights(seed)))


def compare_with_mesa(gl, seed, scene):
    """Blender against Mesa on the pixels both draw with one triangle, outside the departure rules."""
    importer.build_scene(scene)
    blender = exact_render.render(bpy.context.scene)
    ours = render.render(scene)
    mesa = gl.render(scene)
    mesa_tri = gl.triangle_ids(scene)
    interior = compare.interior_mask(blender.coverage & (mesa_tri >= 0))
    ex = _excluded(scene)
    t = np.maximum(ours.triangle, 0)
    departed = np.where(ours.front, ex["front"][t], ex["back"][t]) & (ours.triangle >= 0)
    # flat objects: pixel centres on a triangle edge are the tie rule's, as in every flat comparison
    mask = interior & (mesa_tri == ours.triangle) & ~departed & render.comparable(ours, blender.coverage, None)
    if mask.sum() < 20:
        pytest.skip(f"seed {seed}: {int(mask.sum())} pixels left outside the departure rules")
    stats = compare.compare(blender.rgba, mesa, mask)
    assert stats.max_error_255 <= TOLERANCE_255, (seed, stats)
