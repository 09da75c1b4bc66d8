"""Per-draw state against Mesa's real fixed-function pipeline: N seeded random scenes of 2-5
objects, each drawn with its own state (random_scenes.random_per_draw_scene: shade model, normal
mode, lighting on/off, colour material, two-sided, local viewer, separate specular, light
enables, a light re-specified under another modelview, front face, culling, glMaterial per
vertex). Mesa draws them as a program would: before each object its state is set and every
light specified again under its modelview.

Images are compared per object's own shade model on interior pixels (the 3x3 erosion of both
coverages) drawn from the same triangle by both rasterisers, within 0.05/255, the tolerance of
test_mesa_conformance.py; the named Mesa departures (mesa_gl.DEPARTURES) are excluded per
object, computed with that object's state.
"""
from __future__ import annotations

import collections

import numpy as np
import pytest

import mesa_gl
import random_scenes
from gl_lighting.core import compare, render
from gl_lighting.core import scene as sc

N_RANDOM = 200
IMAGE_TOL = 0.05 / 255
STATS = {"max": 0.0, "pixels": collections.Counter(), "features": collections.Counter()}


def _excluded(scene: sc.Scene) -> dict[str, np.ndarray]:
    """{face: per stacked triangle, does it touch a vertex some departure rule excludes}, each
    object's rules computed with the state it was drawn with."""
    out = {"front": [], "back": []}
    for obj in scene.objects:
        view = mesa_gl.drawn(scene, obj)
        tris = obj.mesh().triangles
        for face in ("front", "back"):
            shown = face if view.light_model.two_side else "front"
            bad = np.zeros(len(tris), dtype=bool)
            for ex in mesa_gl.departures(view, obj, shown).values():
                bad |= ex[tris].any(axis=1)
            out[face].append(bad)
    return {face: np.concatenate(v) for face, v in out.items()}


def _features(scene: sc.Scene) -> set[str]:
    seen = set()
    top = scene.base_state()
    for obj in scene.objects:
        d = scene.draw_state(obj)
        seen |= {f"{k}={getattr(d, k)}" for k in ("shade_model", "normal_mode", "lighting", "front_face",
                                                  "cull_face") if getattr(d, k) != getattr(top, k)}
        if d.light_model != top.light_model:
            seen.add("light_model")
        if d.color_material != top.color_material:
            seen.add("color_material")
        if d.lights != top.lights:
            seen.add("lights")
        if obj.mesh().vertex_materials:
            seen.add("vertex materials")
    return seen


@pytest.mark.parametrize("seed", range(N_RANDOM))
def test_per_draw_image_matches_mesa(gl, seed):
    scene = sc.scene_from_dict(random_scenes.random_per_draw_scene(seed))
    assert len({repr(scene.draw_state(o)) for o in scene.objects}) >= 1
    ours = render.render(scene)
    mesa = gl.render(scene)
    mesa_tri = gl.triangle_ids(scene)
    interior = compare.interior_mask(ours.coverage & (mesa_tri >= 0))
    same = mesa_tri == ours.triangle
    ex = _excluded(scene)
    t = np.maximum(ours.triangle, 0)
    departed = np.where(ours.front, ex["front"][t], ex["back"][t]) & (ours.triangle >= 0)
    mask = interior & same & ~departed
    STATS["pixels"]["interior"] += int(interior.sum())
    STATS["pixels"]["compared"] += int(mask.sum())
    STATS["pixels"]["departure rules"] += int((interior & same & departed).sum())
    STATS["pixels"]["other triangle in Mesa"] += int((interior & ~same).sum())
    STATS["features"].update(_features(scene))
    stats = compare.compare(ours.rgba, mesa, mask, channels=4)
    STATS["max"] = max(STATS["max"], stats.max_error_255)
    assert stats.max_error_255 <= IMAGE_TOL * 255, (
        f"seed {seed}: max error {stats.max_error_255:.4g}/255 over {stats.pixels} pixels; methods {ours.methods}")


def test_per_draw_coverage_summary():
    """Printed at the end; and every kind of per-draw change must have been drawn somewhere."""
    if not STATS["pixels"]["compared"]:
        pytest.skip("the per-draw image tests did not run")
    print(f"\nper-draw scenes: max error {STATS['max']:.3g}/255; pixels {dict(STATS['pixels'])}")
    print("state changes drawn (objects):", dict(sorted(STATS["features"].items())))
    kinds = {k.split("=")[0] for k in STATS["features"]}
    for needed in ("shade_model", "normal_mode", "lighting", "front_face", "cull_face", "light_model",
                   "color_material", "lights", "vertex materials"):
        assert needed in kinds, f"no random per-draw scene changed {needed}"
