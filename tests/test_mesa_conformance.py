"""The reference evaluator against Mesa's genuine fixed-function pipeline (OSMesa, llvmpipe).

Scenes: every bundled preset (presets/scenes/*.json) and N_RANDOM seeded random scenes
(random_scenes.py). For each:
- per vertex: Mesa's lit colour of every vertex (front face, mesa_gl.MesaGL.vertex_colors)
  against the evaluator's, clamped (the colours render.light_object feeds the rasteriser) and
  unclamped (evaluate.light_vertices' raw sums), within 0.01/255;
- images: render.render against Mesa's render, smooth and flat, on interior pixels (the 3x3
  erosion of the AND of both coverages) drawn from the same triangle by both rasterisers,
  within 0.05/255.
Where this Mesa departs from GL 2.1 the tolerance is not loosened: the affected vertices are
excluded by the named rules of mesa_gl.DEPARTURES / SCENE_DEPARTURES (computed from the scene
alone; each one proven on a hand-built scene in test_mesa_departures.py), and image pixels of
triangles touching an excluded vertex (for the face shown there) are excluded too. The last
tests print how much each rule excluded.

Set GL_LIGHTING_REQUIRE_MESA=1 (as CI should) to turn a missing OSMesa into a failure
instead of a skip.
"""
from __future__ import annotations

import collections
import pathlib

import numpy as np
import pytest

import mesa_gl
import random_scenes
from gl_lighting.core import compare, raster, render
from gl_lighting.core import evaluate as ev
from gl_lighting.core import scene as sc

ROOT = pathlib.Path(__file__).resolve().parents[1]
PRESETS = sorted((ROOT / "presets" / "scenes").glob("*.json"))
N_RANDOM = 200
VERTEX_TOL = 0.01 / 255
IMAGE_TOL = 0.05 / 255

CASES = [f"preset:{p.stem}" for p in PRESETS] + [f"seed:{k}" for k in range(N_RANDOM)]

# filled in as the tests run, printed by the summary tests at the end
STATS = {
    "vertex_max": {"clamped": 0.0, "unclamped": 0.0},
    "image_max": {"smooth": 0.0, "flat": 0.0},
    "vertices": 0,
    "excluded": collections.Counter(),       # front-face vertices per rule (per-vertex checks)
    "differing": collections.Counter(),      # ... of which Mesa really differs beyond tolerance
    "pixels": collections.Counter(),
    "cases": set(),                          # cases whose unclamped per-vertex check ran
}



_SCENES: dict[str, sc.Scene] = {}


def load_case(case: str) -> sc.Scene:
    if case not in _SCENES:
        kind, name = case.split(":", 1)
        if kind == "preset":
            _SCENES[case] = sc.load(ROOT / "presets" / "scenes" / f"{name}.json")
        else:
            _SCENES[case] = sc.scene_from_dict(random_scenes.random_scene(int(name)))
    return _SCENES[case]


def evaluator_vertex_colors(scene: sc.Scene, obj: sc.SceneObject, clamp: bool):
    """The evaluator's front-face (primary, secondary) per vertex: clamped, exactly what
    render.light_object hands the rasteriser; unclamped, evaluate.light_vertices' raw sums."""
    if clamp:
        return render.light_object(scene, obj, render.eye_lights(scene)).front
    mesh = obj.mesh()
    colors = render.object_colors(obj, mesh)
    if not scene.lighting:
        return np.asarray(colors, float), np.zeros((len(colors), 4))
    front, _ = render.materials(scene, obj, colors)
    mv = scene.object_modelview(obj)
    return ev.light_vertices(ev.eye_positions(mesh.positions, mv), ev.eye_normals(mesh.normals, mv, scene.normal_mode),
                             render.eye_lights(scene), scene.light_model, front)


def excluded_vertices(scene, obj, face="front") -> tuple[np.ndarray, dict[str, np.ndarray]]:
    rules = mesa_gl.departures(scene, obj, face)
    out = np.zeros(len(obj.mesh().positions), dtype=bool)
    for v in rules.values():
        out |= v
    return out, rules


def vertex_errors(mesa, ours, clamp: bool) -> np.ndarray:
    """Per-vertex max error over primary RGBA and secondary RGB, in units of the tolerance's
    scale: absolute for clamped colours; for unclamped sums, relative above magnitude 1
    (float32 cannot hold 0.01/255 on a sum of 1e4, and GL asks for 1 part in 10^5)."""
    (mp, ms), (ep, es) = mesa, ours
    scale_p = 1.0 if clamp else np.maximum(1.0, np.abs(ep))
    scale_s = 1.0 if clamp else np.maximum(1.0, np.abs(es[:, :3]))
    err = np.maximum((np.abs(mp - ep) / scale_p).max(axis=1), (np.abs(ms[:, :3] - es[:, :3]) / scale_s).max(axis=1))
    return np.where(np.isnan(err), np.inf, err)


# --- per vertex --------------------------------------------------------------------------------

@pytest.mark.parametrize("clamp", [True, False], ids=["clamped", "unclamped"])
@pytest.mark.parametrize("case", CASES)
def test_vertex_colors_match_mesa(gl, case, clamp):
    scene = load_case(case)
    failures = []
    if not clamp:
        STATS["cases"].add(case)
    for obj in scene.objects:
        ex, rules = excluded_vertices(scene, obj)
        err = vertex_errors(gl.vertex_colors(scene, obj, clamp), evaluator_vertex_colors(scene, obj, clamp), clamp)
        if not clamp:  # counted on the unclamped pass, where clamping cannot hide a difference
            STATS["vertices"] += len(err)
            for name, flagged in rules.items():
                STATS["excluded"][name] += int(flagged.sum())
                STATS["differing"][name] += int((flagged & (err > VERTEX_TOL)).sum())
        kept = err[~ex]
        if len(kept):
            key = "clamped" if clamp else "unclamped"
            STATS["vertex_max"][key] = max(STATS["vertex_max"][key], float(kept.max()))
        for i in np.flatnonzero(~ex & (err > VERTEX_TOL))[:5]:
            failures.append(f"{obj.name} vertex {i}: error {err[i] * 255:.4g}/255")
    assert not failures, f"{case}: Mesa and the evaluator differ beyond 0.01/255 at " + "; ".join(failures)


def test_secondary_alpha_matches_mesa_separate_specular(gl):
    scene = sc.scene_from_dict({
        "format": "gl-lighting-scene", "version": 1,
        "light_model": {"color_control": "separate_specular"},
        "lights": [{"index": 0}],
        "materials": {"m": {"front": {"specular": [1, 1, 1, 1], "shininess": 10}}},
        "objects": [{"name": "s", "material": "m", "mesh": {"sphere": {"radius": 1, "slices": 6, "stacks": 4}}}]})
    obj = scene.objects[0]
    mesa_sec = gl.vertex_colors(scene, obj, clamp=False)[1]
    ours_sec = evaluator_vertex_colors(scene, obj, clamp=False)[1]
    assert np.all(mesa_sec[:, 3] == 1.0)  # the harness: Mesa writes (specular, 1)
    np.testing.assert_array_equal(ours_sec[:, 3], mesa_sec[:, 3])


# --- images --------------------------------------------------------------------------------------

def _our_triangles(scene: sc.Scene):
    """Our rasteriser's triangle per pixel and facing, over render.render's stacking of all
    objects' triangles (the same call render.render makes)."""
    lit = [render.light_object(scene, o, render.eye_lights(scene)) for o in scene.objects]
    offsets = np.cumsum([0] + [len(o.eye_pos) for o in lit])
    tris = np.vstack([o.tris + off for o, off in zip(lit, offsets)])
    frags = raster.rasterize(np.vstack([o.clip for o in lit]), tris, *scene.viewport)
    w, h = scene.viewport
    tri = np.full(w * h, -1)
    tri[frags.pixel] = frags.tri
    front = np.zeros(w * h, dtype=bool)
    front[frags.pixel] = frags.front
    return tri.reshape(h, w), front.reshape(h, w)


def _excluded_triangles(scene: sc.Scene) -> dict[str, dict[str, np.ndarray]]:
    """{face: {rule: per stacked triangle, does it touch a vertex the rule excludes}}. One-sided
    lighting shows the front colour on back faces too."""
    flags = {"front": collections.defaultdict(list), "back": collections.defaultdict(list)}
    for obj in scene.objects:
        tris = obj.mesh().triangles
        for face in ("front", "back"):
            shown = face if scene.light_model.two_side else "front"
            for name, ex in mesa_gl.departures(scene, obj, shown).items():
                flags[face][name].append(ex[tris].any(axis=1))
    return {face: {name: np.concatenate(v) for name, v in rules.items()} for face, rules in flags.items()}


_TRIANGLE_IDS: dict[str, tuple] = {}


@pytest.mark.parametrize("shade", ["smooth", "flat"])
@pytest.mark.parametrize("case", CASES)
def test_image_matches_mesa(gl, case, shade):
    scene = load_case(case)
    if case not in _TRIANGLE_IDS:
        _TRIANGLE_IDS[case] = (gl.triangle_ids(scene), *_our_triangles(scene), _excluded_triangles(scene))
    mesa_tri, our_tri, our_front, ex_tri = _TRIANGLE_IDS[case]
    ours = render.render(scene, shade)
    mesa = gl.render(scene, shade)
    both = ours.coverage & (mesa_tri >= 0)
    interior = compare.interior_mask(both)
    same_triangle = mesa_tri == our_tri  # a pixel centre on a shared edge may go either way
    t = np.maximum(our_tri, 0)
    departed = np.zeros_like(interior)
    for name in mesa_gl.RULE_NAMES:
        by_rule = np.where(our_front, ex_tri["front"][name][t], ex_tri["back"][name][t]) & (our_tri >= 0)
        STATS["pixels"][f"rule: {name}"] += int((interior & same_triangle & by_rule).sum())
        departed |= by_rule
    mask = interior & same_triangle & ~departed
    STATS["pixels"]["interior"] += int(interior.sum())
    STATS["pixels"]["compared"] += int(mask.sum())
    STATS["pixels"]["other triangle in Mesa"] += int((interior & ~same_triangle).sum())
    stats = compare.compare(ours.rgba, mesa, mask, channels=4)
    STATS["image_max"][shade] = max(STATS["image_max"][shade], stats.max_error_255 / 255)
    assert stats.max_error_255 <= IMAGE_TOL * 255, (
        f"{case} {shade}: max error {stats.max_error_255:.4g}/255 over {stats.pixels} interior pixels")


# --- summaries (run last) ------------------------------------------------------------------------

def test_bundled_presets_present():
    if not PRESETS:
        pytest.skip("no bundled presets/scenes/*.json found: only the random scenes were compared")


def test_departure_rules_are_live():
    """Print what each rule excluded; and require the generator to reach the departures that
    are not mere float ties, so the exclusions are known to be doing real work."""
    if not STATS["vertices"]:
        pytest.skip("the per-vertex tests did not run")
    lines = [f"{STATS['vertices']} front-face vertices compared; excluded per rule (of which Mesa really differs):"]
    for name in mesa_gl.DEPARTURES:
        lines.append(f"  {name}: {STATS['excluded'][name]} ({STATS['differing'][name]})")
    lines.append(f"max kept vertex error: clamped {STATS['vertex_max']['clamped'] * 255:.3g}/255, "
                 f"unclamped {STATS['vertex_max']['unclamped'] * 255:.3g}/255 (relative above 1)")
    lines.append(f"images (smooth + flat): max error smooth {STATS['image_max']['smooth'] * 255:.3g}/255, "
                 f"flat {STATS['image_max']['flat'] * 255:.3g}/255; interior pixels:")
    lines += [f"  {k}: {v}" for k, v in STATS["pixels"].items()]
    print("\n" + "\n".join(lines))
    if STATS["cases"] >= {f"seed:{k}" for k in range(200)}:  # only a full run can promise coverage
        for name in ("shininess-0 specular under attenuated or spot lights", "pow(0,0) on llvmpipe",
                     "90-degree spot back half-space"):
            assert STATS["differing"][name] > 0, f"no random scene reached the departure {name!r}"
