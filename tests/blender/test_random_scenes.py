"""Every method in Blender (Cycles) against the reference on seeded random scenes: the same
generator as the Mesa conformance test (tests/random_scenes.py), so the reference itself is
checked against real GL on these scenes. Random scenes reach what hand-written cases miss
(negative colours, w ≠ 0, 1 lights, colour material on one face, several objects and
materials); they found that Blender's colour sockets clamp negative values to 0."""
import pytest

from blender_helpers import require_bpy

bpy = require_bpy()

import random_scenes  # noqa: E402
from gl_lighting.blender.scene_io import exact_render, importer  # noqa: E402
from gl_lighting.core import compare, render, scene as sc  # noqa: E402

N_SEEDS = 40
TOLERANCE_255 = 0.5


@pytest.mark.parametrize("method", ["smooth", "flat", "pixel"])
@pytest.mark.parametrize("seed", range(N_SEEDS))
def test_random_scene(seed, method):
    s = sc.scene_from_dict(random_scenes.random_scene(seed))
    importer.build_scene(s, method=method)
    blender = exact_render.render(bpy.context.scene)
    ref = render.render(s, method)
    mask = render.comparable(ref, blender.coverage, method)
    stats = compare.compare(blender.rgba, ref.rgba, mask)
    assert stats.max_error_255 <= TOLERANCE_255, (seed, method, stats)
