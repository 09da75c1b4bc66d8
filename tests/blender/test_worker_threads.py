"""A batch worker's render uses the share of the cores it was given (GL_LIGHTING_THREADS, set by
`check --jobs N` for its local workers), and leaves the scene's own thread setting as it was."""
from __future__ import annotations

import numpy as np
import pytest

from blender_helpers import require_bpy

bpy = require_bpy()

from gl_lighting.blender.scene_io import exact_render  # noqa: E402
from gl_lighting.core import parallel  # noqa: E402


def _render_seeing_threads(scene):
    seen = []

    def pre(s, *_):
        if s.name == scene.name:  # not the sampler's calibration renders, in a scene of their own
            seen.append((s.render.threads_mode, s.render.threads))
    bpy.app.handlers.render_pre.append(pre)
    try:
        rendered = exact_render.render(scene)
    finally:
        bpy.app.handlers.render_pre.remove(pre)
    return seen, rendered


@pytest.fixture
def factory_scene():
    bpy.ops.wm.read_homefile(use_factory_startup=True)
    scene = bpy.context.scene
    scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = 32, 32, 100
    return scene


def test_a_budget_fixes_the_render_threads_for_the_render_only(factory_scene, monkeypatch):
    monkeypatch.setenv(parallel.THREADS_ENV, "1")
    seen, rendered = _render_seeing_threads(factory_scene)
    assert seen == [("FIXED", 1)]
    assert factory_scene.render.threads_mode == "AUTO"  # the factory file's, back after the render
    assert rendered.rgba.shape == (32, 32, 4) and np.isfinite(rendered.rgba).all()


def test_without_a_budget_the_scene_keeps_its_threads(factory_scene, monkeypatch):
    monkeypatch.delenv(parallel.THREADS_ENV, raising=False)
    seen, _ = _render_seeing_threads(factory_scene)
    assert seen == [("AUTO", factory_scene.render.threads)]
