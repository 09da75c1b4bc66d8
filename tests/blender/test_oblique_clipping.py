"""Near/far planes oblique to the view that cut an object (GL 2.1 §2.11: GL clips every primitive
to −w ≤ z ≤ w): an oblique near plane through a ball (Lengyel's oblique near-plane matrix) and a
cabinet projection whose near/far planes cut the ball. Blender clips on planes perpendicular to
its camera, so the camera's range holds GL's whole view volume and the trees make the points GL
clips away transparent (nodegen/clipping.py); what lies behind them shows, as in GL's depth
buffer. Imported into the factory startup file; Cycles against the reference (per pixel, per
vertex smooth and flat) and against Mesa (per vertex, and per pixel with lighting off, where
both are GL's interpolated glColor); ordinary scenes get no clipping nodes."""
import numpy as np
import pytest

from blender_helpers import (rendered_before_and_after_reopening_without_the_add_on, require_bpy, scene_dict,
                             versus_reference)

bpy = require_bpy()

from gl_lighting.blender.scene_io import exact_render, exporter, importer  # noqa: E402
from gl_lighting.core import compare, render, scene as sc, transforms as T  # noqa: E402

TOL = 0.5  # /255

# z row = k·plane − w row, so z ≥ −w (GL's near test) is plane(e) ≥ 0: the plane through the
# ball's centre (0, 0, −3) with normal (0.4, 0, −1) keeps the ball's far, tilted half
PLANE = np.array([0.4, 0.0, -1.0, -3.0])
OBLIQUE_NEAR = T.frustum(-0.5, 0.5, -0.5, 0.5, 1.0, 20.0)
OBLIQUE_NEAR[2] = 0.1 * PLANE - OBLIQUE_NEAR[3]
# x_ndc = (x + z/2)/3: lines of sight along (−1/2, 0, 1); z_ndc = −20·(z + 5.48)/3: near/far planes
# z = −5.48 ± 0.15, oblique to them, through the ball at the eye's −5.48
CABINET = np.diag([1.0, 1.0, 60.0, 1.0]) @ (np.array([[1.0, 0, 0.5, 0], [0, 1.0, 0, 0], [0, 0, -0.1, 0],
                                                     [0, 0, 0, 3.0]]) / 3) @ T.translate(0.0, 0.0, 5.48)
BALL = {"sphere": {"radius": 1.0, "slices": 24, "stacks": 16}}
TWO_SIDED = {"two_side": True, "ambient": [0.1, 0.1, 0.1, 1.0]}

CASES = {
    # inside the cut the ball's inner (back) faces show, lit two-sided
    "oblique near plane through a ball": dict(
        projection={"matrix": OBLIQUE_NEAR.tolist()}, view=[], light_model=TWO_SIDED,
        objects=[{"name": "ball", "mesh": BALL, "material": "m", "transform": [{"translate": [0.0, 0.0, -3.0]}]}]),
    # a ball wholly before the near plane on one side: the ball behind it shows through the cut
    "oblique near plane, a ball behind": dict(
        projection={"matrix": OBLIQUE_NEAR.tolist()}, view=[], light_model={"local_viewer": True},
        objects=[{"name": "front", "mesh": BALL, "material": "m",
                  "transform": [{"translate": [-0.55, 0.0, -2.6]}, {"scale": [0.6, 0.6, 0.6]}]},
                 {"name": "back", "mesh": BALL, "material": "m",
                  "transform": [{"translate": [-0.4, 0.1, -5.0]}, {"scale": [1.2, 1.2, 1.2]}]}]),
    "cabinet cutting the ball": dict(projection={"matrix": CABINET.tolist()}, light_model=TWO_SIDED),
}


def _plain(d):
    """The same scene with P's z row made glFrustum's/glOrtho's own (perpendicular planes far away):
    the image GL would draw if it clipped nothing."""
    p = np.array(d["projection"]["matrix"])
    if p[3, :3].any():
        p[2] = 1.0001 * p[3]
        p[2, 3] -= 0.01
    else:
        p[2] = [0.0, 0.0, 0.0, 0.0]  # z_ndc = 0 would tie every depth: give it the view's own depth
        p[2, :3] = np.cross(p[0, :3], p[1, :3]) * -1e-3
    return dict(d, projection={"matrix": p.tolist()})


def build(d, method):
    s = sc.scene_from_dict(scene_dict(**d))
    built = importer.build_scene(s, method=method)
    bpy.data.objects["Cube"].hide_render = True
    return s, built


@pytest.mark.parametrize("method", ["pixel", "smooth", "flat"])
@pytest.mark.parametrize("name", list(CASES))
def test_cut_objects_match_the_reference(factory_startup, name, method):
    s, built = build(CASES[name], method)
    assert "gl_clip_z" in built.camera and "gl_clip_w" in built.camera
    blender = exact_render.render(bpy.context.scene)
    ref, mask, stats = versus_reference(blender, s, method)
    assert int((blender.coverage != ref.coverage).sum()) < 0.03 * ref.coverage.sum()
    print(name, method, stats)
    assert mask.sum() > 300 and stats.max_error_255 <= TOL, stats
    # not vacuous: GL's clipping changes many of the compared pixels
    unclipped = render.render(sc.scene_from_dict(scene_dict(**_plain(CASES[name]))), method)
    changed = mask & (np.abs(unclipped.rgba - ref.rgba).max(axis=2) > 2 / 255)
    assert changed.sum() > 100, int(changed.sum())


@pytest.mark.parametrize("name", list(CASES))
def test_cut_objects_match_mesa_per_vertex(factory_startup, gl, name):
    s, _ = build(CASES[name], "smooth")
    blender = exact_render.render(bpy.context.scene)
    mesa, mesa_tri, ours, both = _versus_mesa(gl, s, blender, "smooth")
    assert not (compare.interior_mask(blender.coverage) & (mesa_tri < 0)).any()
    mask = both & (mesa_tri == ours.triangle) & render.comparable(ours, blender.coverage, "smooth")
    stats = compare.compare(blender.rgba, mesa, mask)
    print(name, stats)
    assert mask.sum() > 300 and stats.max_error_255 <= TOL, stats


def _versus_mesa(gl, s, blender, method):
    """Mesa's image of `s` (GL's own per-vertex lighting), its triangle per pixel, the reference
    by `method`, and the pixels interior to both Blender's and Mesa's coverage, where GL keeps
    what Blender shows: inside both, the same triangle (all but 1 %)."""
    mesa, mesa_tri, ours = gl.render(s, "smooth"), gl.triangle_ids(s), render.render(s, method)
    both = compare.interior_mask(blender.coverage) & compare.interior_mask(mesa_tri >= 0)
    assert int((both & (mesa_tri != ours.triangle)).sum()) < 0.01 * both.sum()
    return mesa, mesa_tri, ours, both


def _coloured_ball(d):
    """The case's objects unlit, showing per-vertex glColor: GL's per-pixel output is then its
    interpolated colour, which the per-pixel trees reproduce too (no lighting model between)."""
    out = dict(d, lighting=False, objects=[])
    base = sc.scene_from_dict(scene_dict(**d))
    for o, src in zip(base.objects, d.get("objects") or scene_dict()["objects"]):
        m = o.mesh()
        pos = np.asarray(m.positions, dtype=float)
        colours = np.c_[0.5 + 0.4 * np.sin(3 * pos), np.ones(len(pos))]
        out["objects"].append(dict(src, mesh={"inline": {"positions": pos.tolist(), "normals": np.asarray(m.normals).tolist(),
                                                         "triangles": np.asarray(m.triangles).tolist(),
                                                         "colors": colours.tolist()}}))
    return out


@pytest.mark.parametrize("name", list(CASES))
def test_cut_unlit_colours_per_pixel_match_mesa(factory_startup, gl, name):
    d = _coloured_ball(CASES[name])
    s, built = build(d, "pixel")
    assert "gl_clip_z" in built.camera
    blender = exact_render.render(bpy.context.scene)
    mesa, mesa_tri, ours, both = _versus_mesa(gl, s, blender, "pixel")
    mask = both & (mesa_tri == ours.triangle)
    stats = compare.compare(blender.rgba, mesa, mask)
    print(name, stats)
    assert mask.sum() > 300 and stats.max_error_255 <= TOL, stats


def test_export_writes_the_oblique_planes_back(factory_startup):
    """The exported projection is the camera's box seen from the GL eye with P's own z row
    (gl_clip_z scaled as the box's w row): its reference image is the imported scene's."""
    s, _ = build(CASES["oblique near plane through a ball"], "pixel")
    out = sc.scene_from_dict(exporter.export_to_dict(bpy.context.scene))
    a, b = render.render(s, "pixel"), render.render(out, "pixel")
    mask = render.comparable(a, b.coverage, "pixel")
    assert (a.coverage == b.coverage).all()
    assert mask.sum() > 300 and compare.compare(b.rgba, a.rgba, mask).max_error_255 < 0.05


def test_a_saved_file_clips_the_same_without_the_add_on(factory_startup, tmp_path):
    before, after = rendered_before_and_after_reopening_without_the_add_on(
        tmp_path, lambda: build(CASES["cabinet cutting the ball"], "pixel"))
    assert np.array_equal(after, before)


def _our_nodes(scene):
    from gl_lighting.blender import stored_state

    groups = [g for g in bpy.data.node_groups if stored_state.is_own(g, "lighting")]
    mats = [m for m in bpy.data.materials if m.node_tree is not None and "gl_state_key" in m]
    return groups, mats


@pytest.mark.parametrize("method", ["pixel", "smooth"])
def test_ordinary_projections_get_no_clipping_nodes(factory_startup, method):
    """A glFrustum scene: no group has a Clipped output or a GL_CLIP frame, each material is the
    four nodes of the design (rig per pixel, group, Emission, Output; per vertex no rig); under
    an oblique near plane the group gains the clip nodes and the material a Transparent BSDF and
    a Mix Shader, nothing else."""
    build(dict(CASES["oblique near plane through a ball"], projection={"frustum": [-0.5, 0.5, -0.5, 0.5, 1.0, 20.0]}),
          method)
    groups, mats = _our_nodes(bpy.context.scene)
    assert groups and not any("Clipped" in g.interface.items_tree for g in groups)
    assert not any(n.label == "GL_CLIP" for g in groups for n in g.nodes)
    assert all(len(m.node_tree.nodes) == (4 if method == "pixel" else 3) for m in mats)
    assert "gl_clip_z" not in bpy.context.scene.camera
    sizes = {g.get("gl_state_key"): len(g.nodes) for g in groups}

    bpy.ops.wm.read_homefile(use_factory_startup=True)
    build(CASES["oblique near plane through a ball"], method)
    groups, mats = _our_nodes(bpy.context.scene)
    shaded = [g for g in groups if g.bl_idname == "ShaderNodeTree"]
    assert shaded and all("Clipped" in g.interface.items_tree for g in shaded)
    compared = 0
    for g in shaded:  # the same key without clip: +1 frame, Vector Transform, 2 dots, 2 adds, |z|, −, >;
        # the per-vertex shade group had no Geometry or Group Input node yet
        plain = g.get("gl_state_key").replace(',"clip":true', "")
        assert plain != g.get("gl_state_key")
        if plain in sizes:
            compared += 1
            assert len(g.nodes) - sizes[plain] == 9 + (2 if method != "pixel" else 0)
    assert compared
    assert all(len(m.node_tree.nodes) == (4 if method == "pixel" else 3) + 2 for m in mats)


@pytest.mark.parametrize("name", list(CASES))
def test_eevee_clips_too(factory_startup, name):
    """EEVEE (visual parity, 1/255: half floats): the Transparent BSDF where GL clips."""
    ok, detail = exact_render.egl_status()
    if not ok:
        pytest.skip(detail)
    s, _ = build(CASES[name], "pixel")
    blender = exact_render.render(bpy.context.scene, engine="eevee")
    ref = render.render(s, "pixel")
    mask = render.comparable(ref, blender.coverage, "pixel")
    stats = compare.compare(blender.rgba, ref.rgba, mask)
    assert mask.sum() > 300 and stats.max_error_255 <= 1.0, stats
