"""Per-draw state (scene format version 2): the file's rules, and the reference's answers
derived by hand from GL 2.1 §2.14.1 (lighting), §3.5.1 (culling) and Table 2.2 for small scenes
where each object draws with its own state."""
from __future__ import annotations

import copy
import json

import numpy as np
import pytest

from gl_lighting.core import render
from gl_lighting.core import scene as sc
from gl_lighting.core.state import GLStateError

BASE = {
    "format": "gl-lighting-scene", "version": 2, "viewport": [16, 16],
    "projection": {"ortho": [-1, 1, -1, 1, -10, 10]},
    "light_model": {"ambient": [0, 0, 0, 1]},
    "lights": [{"index": 0, "position": [0, 0, 1, 0], "diffuse": [1, 1, 1, 1], "specular": [0, 0, 0, 1]}],
    "materials": {"m": {"front": {"ambient": [0, 0, 0, 1], "diffuse": [0.5, 0.5, 0.5, 1]},
                        "back": {"ambient": [0, 0, 0, 1], "diffuse": [0.25, 0.25, 0.25, 1]}}},
}


def quad(z=0.0, normal=(0, 0, 1), cw=False, x=(-1, 1), y=(-1, 1)):
    """A screen-covering quad at depth z (two triangles, counter-clockwise seen from +z unless cw)."""
    pos = [[x[0], y[0], z], [x[1], y[0], z], [x[1], y[1], z], [x[0], y[1], z]]
    tris = [[0, 1, 2], [0, 2, 3]] if not cw else [[0, 2, 1], [0, 3, 2]]
    return {"inline": {"positions": pos, "normals": [list(normal)] * 4, "triangles": tris}}


def scene(objects, **top):
    d = copy.deepcopy(BASE)
    d.update(copy.deepcopy(top))
    d["objects"] = objects
    return sc.scene_from_dict(d)


def centre(img, x=8, y=8):
    return img.rgba[y, x, :3]


# --- lighting per draw ---------------------------------------------------------------------------

def test_a_light_respecified_between_draws_is_seen_in_two_places():
    # LIGHT0 directional along (0,0,1) for the left object; the right object's draw re-specifies
    # its position under a rotation of 60° about y: VP̂ = (sin 60°, 0, cos 60°), n = (0,0,1),
    # so n·VP̂ = 0.5 and the diffuse term is 0.5 · 0.5 = 0.25, against 0.5 on the left.
    img = render.render(scene([
        {"name": "left", "material": "m", "mesh": quad(x=(-1, 0))},
        {"name": "right", "material": "m", "mesh": quad(x=(0, 1)),
         "state": {"lights": {"0": {"transform": [{"rotate": [60, 0, 1, 0]}]}}}},
    ]))
    assert np.allclose(centre(img, 3), 0.5) and np.allclose(centre(img, 12), 0.25)


def test_lights_enabled_per_draw_and_a_light_only_one_draw_has():
    # left: LIGHT0 disabled for this draw, so only the scene ambient (0) and emission (0): black.
    # right: LIGHT1 exists only in this draw, diffuse (0, 1, 0), at (0,0,1,0): adds 0.5 green.
    img = render.render(scene([
        {"name": "left", "material": "m", "mesh": quad(x=(-1, 0)), "state": {"lights": {"0": {"enabled": False}}}},
        {"name": "right", "material": "m", "mesh": quad(x=(0, 1)),
         "state": {"lights": {"1": {"enabled": True, "diffuse": [0, 1, 0, 1], "position": [0, 0, 1, 0]}}}},
    ]))
    assert np.allclose(centre(img, 3), 0.0)
    assert np.allclose(centre(img, 12), [0.5, 1.0, 0.5])  # 0.5 (LIGHT0) + (0, 0.5, 0) (LIGHT1)


def test_lighting_off_for_one_draw_shows_its_colour_clamped():
    # GL_LIGHTING off: the current colour (1.5, 0.25, -1, 1), clamped to [0, 1] (§2.14.6).
    img = render.render(scene([
        {"name": "lit", "material": "m", "mesh": quad(x=(-1, 0))},
        {"name": "helper", "material": "m", "mesh": quad(x=(0, 1)), "color": [1.5, 0.25, -1, 1],
         "state": {"lighting": False}},
    ]))
    assert np.allclose(centre(img, 3), 0.5) and np.allclose(centre(img, 12), [1.0, 0.25, 0.0])


def test_light_model_and_normalize_per_draw():
    # Normal (0, 0, 2) under an identity modelview: without GL_NORMALIZE n·VP̂ = 2 (diffuse
    # 0.5 · 2 = 1.0), with it 1 (0.5). The right draw also changes the scene ambient, to 0.4;
    # the material's ambient is 0, so that adds 0.4 · 0 = 0 and the value stays 0.5.
    objs = [{"name": "raw", "material": "m", "mesh": quad(normal=(0, 0, 2), x=(-1, 0))},
            {"name": "unit", "material": "m", "mesh": quad(normal=(0, 0, 2), x=(0, 1)),
             "state": {"normal_mode": "normalize", "light_model": {"ambient": [0.4, 0.4, 0.4, 1]}}}]
    img = render.render(scene(objs))
    assert np.allclose(centre(img, 3), 1.0) and np.allclose(centre(img, 12), 0.5)


# --- facing and culling ----------------------------------------------------------------------------

def test_front_face_cw_makes_a_clockwise_quad_front_facing():
    # A clockwise quad with two-sided lighting: under GL_CCW it is a back face (back material and
    # -n: (-n)·VP̂ = -1, black); under glFrontFace(GL_CW) it is a front face: 0.5.
    two = {"light_model": {"ambient": [0, 0, 0, 1], "two_side": True}}
    ccw = render.render(scene([{"name": "q", "material": "m", "mesh": quad(cw=True)}], **two))
    cw = render.render(scene([{"name": "q", "material": "m", "mesh": quad(cw=True), "state": {"front_face": "cw"}}],
                             **two))
    assert np.allclose(centre(ccw), 0.0) and not ccw.front[8, 8]
    assert np.allclose(centre(cw), 0.5) and cw.front[8, 8]


def test_a_culled_draw_writes_no_depth():
    # The first draw, nearer (z = 0.5 in object = eye space: GL's window depth is smaller),
    # faces the viewer and is culled with glCullFace(GL_FRONT): the second, behind it, shows.
    objs = [{"name": "near", "material": "m", "mesh": quad(z=0.5), "color": [1, 0, 0, 1],
             "state": {"cull_face": "front", "lighting": False}},
            {"name": "far", "material": "m", "mesh": quad(z=-0.5), "color": [0, 0, 1, 1], "state": {"lighting": False}}]
    img = render.render(scene(objs))
    assert np.allclose(centre(img), [0, 0, 1]) and img.object_id[8, 8] == 1
    objs[0]["state"]["cull_face"] = "back"  # a front face survives GL_BACK culling and hides the other
    assert np.allclose(centre(render.render(scene(objs))), [1, 0, 0])
    objs[0]["state"]["cull_face"] = "front_and_back"
    assert not render.render(scene(objs[:1])).coverage.any()


def test_draw_order_and_gl_less_across_objects():
    # Two draws at the same depth: GL_LESS keeps the first (the second fails depth == depth).
    objs = [{"name": f"o{k}", "mesh": quad(), "color": c, "state": {"lighting": False}}
            for k, c in enumerate(([1, 0, 0, 1], [0, 1, 0, 1]))]
    assert np.allclose(centre(render.render(scene(objs))), [1, 0, 0])


def test_shade_model_per_object_and_the_comparable_mask():
    # One flat, one smooth object: the image records each object's method, and only the flat
    # object's triangle edges are left out of comparisons.
    # square quads of 8 x 8 pixels: their diagonals pass through pixel centres
    objs = [{"name": "f", "material": "m", "mesh": quad(x=(-1, 0), y=(-1, 0)), "state": {"shade_model": "flat"}},
            {"name": "s", "material": "m", "mesh": quad(x=(0, 1), y=(-1, 0))}]
    img = render.render(scene(objs))
    assert img.methods == ("flat", "smooth")
    mask = render.comparable(img, img.coverage)
    diagonal_flat = img.edge & (img.object_id == 0)
    diagonal_smooth = img.edge & (img.object_id == 1)
    assert diagonal_flat.any() and not (mask & diagonal_flat).any()
    assert (mask & diagonal_smooth).any()


# --- glMaterial per vertex ---------------------------------------------------------------------------

def test_material_per_vertex_smooth_and_flat():
    # One triangle; glMaterial(GL_FRONT, GL_DIFFUSE) before each vertex: 0.2, 0.4, 0.8, and
    # n·VP̂ = 1: the vertex colours are those values. Flat takes the last vertex (0.8) over the
    # triangle (Table 2.2); smooth interpolates (at the centroid: (0.2 + 0.4 + 0.8) / 3 under
    # an orthographic projection, where perspective correction is the identity).
    diffuse = [[0.2] * 3 + [1], [0.4] * 3 + [1], [0.8] * 3 + [1]]
    mesh = {"inline": {"positions": [[-1, -1, 0], [1, -1, 0], [0, 1, 0]], "normals": [[0, 0, 1]] * 3,
                       "triangles": [[0, 1, 2]], "materials": {"front": {"diffuse": diffuse}}}}
    d = dict(BASE, viewport=[3, 3], objects=[{"name": "t", "material": "m", "mesh": mesh}])
    d["projection"] = {"ortho": [-1.5, 1.5, -1.5, 1.5, -1, 1]}
    s = sc.scene_from_dict(d)
    lit = render.light_object(s, s.objects[0], render.eye_lights(s))
    np.testing.assert_allclose(lit.front[0][:, 0], [0.2, 0.4, 0.8])
    flat = render.render(s, "flat")
    assert np.allclose(flat.rgba[1, 1, :3], 0.8)
    smooth = render.render(s, "smooth")
    # pixel (1, 1) is the viewport's centre (0, 0): barycentrics (1/4, 1/4, 1/2) of this triangle
    assert np.allclose(smooth.rgba[1, 1, :3], 0.25 * 0.2 + 0.25 * 0.4 + 0.5 * 0.8)


def test_shininess_per_vertex():
    # Specular only (light specular 1, material specular 1, diffuse 0), infinite viewer: ĥ of
    # VP̂ = (0.6, 0, 0.8) and e = (0, 0, 1) is (0.6, 0, 1.8)/|·| = (1, 0, 3)/√10; n = (0,0,1):
    # n·ĥ = 3/√10. Per vertex shininess 1, 10, 128: (3/√10)^s.
    mesh = {"inline": {"positions": [[-1, -1, 0], [1, -1, 0], [0, 1, 0]], "normals": [[0, 0, 1]] * 3,
                       "triangles": [[0, 1, 2]], "materials": {"front": {"shininess": [1, 10, 128]}}}}
    d = dict(BASE, objects=[{"name": "t", "material": "m", "mesh": mesh}])
    d["lights"] = [{"index": 0, "position": [0.6, 0, 0.8, 0], "diffuse": [0, 0, 0, 1], "specular": [1, 1, 1, 1]}]
    d["materials"] = {"m": {"front": {"ambient": [0, 0, 0, 1], "diffuse": [0, 0, 0, 1], "specular": [1, 1, 1, 1]}}}
    s = sc.scene_from_dict(d)
    lit = render.light_object(s, s.objects[0], render.eye_lights(s))
    want = (3 / np.sqrt(10)) ** np.array([1.0, 10.0, 128.0])
    np.testing.assert_allclose(lit.front[0][:, 0], want, rtol=1e-12)


def test_colour_material_wins_over_a_per_vertex_material_it_tracks():
    mesh = {"inline": {"positions": [[-1, -1, 0], [1, -1, 0], [0, 1, 0]], "normals": [[0, 0, 1]] * 3,
                       "colors": [[0.1, 0.1, 0.1, 1]] * 3, "triangles": [[0, 1, 2]],
                       "materials": {"front": {"diffuse": [[0.9, 0.9, 0.9, 1]] * 3}}}}
    s = scene([{"name": "t", "material": "m", "mesh": mesh,
                "state": {"color_material": {"face": "front", "mode": "diffuse"}}}])
    lit = render.light_object(s.as_drawn(s.objects[0]), s.objects[0], render.eye_lights(s))
    np.testing.assert_allclose(lit.front[0][:, :3], 0.1)


# --- the file ------------------------------------------------------------------------------------

def test_named_states_keep_a_thousand_draws_small_and_round_trip():
    states = {"faceted": {"shade_model": "flat"}, "helper": {"lighting": False},
              "open": {"light_model": {"two_side": True}, "cull_face": None}}
    objects = [{"name": f"o{k}", "mesh": {"cube": {"size": 0.1}}, "state": ("faceted", "helper", "open")[k % 3]}
               for k in range(1000)]
    s = scene(objects, states=states)
    text = json.dumps(sc.scene_to_dict(s))
    per_object = len(json.dumps(sc.scene_to_dict(s)["objects"][0]))
    assert len(text) < 1000 * (per_object + 2) + 4000  # the states are written once, not per object
    again = sc.scene_from_dict(json.loads(text))
    assert again == s
    assert again.draw_state(again.objects[1]).lighting is False
    assert again.draw_state(again.objects[0]).shade_model == "flat"
    assert again.draw_state(again.objects[2]).light_model.two_side is True


def test_version_1_files_load_unchanged_and_save_as_version_2(tmp_path):
    v1 = dict(copy.deepcopy(BASE), version=1, objects=[{"name": "q", "material": "m", "mesh": quad()}])
    s = sc.scene_from_dict(v1)
    assert s.objects[0].state is None and s.states == {} and s.cull_face is None and s.front_face == "ccw"
    sc.save(s, tmp_path / "s.json")
    saved = json.loads((tmp_path / "s.json").read_text())
    assert saved["version"] == 2 and saved["states"] == {} and saved["objects"][0]["state"] is None
    assert sc.load(tmp_path / "s.json") == s
    assert np.array_equal(render.render(s).rgba, render.render(sc.load(tmp_path / "s.json")).rgba)


@pytest.mark.parametrize("change, message", [
    (lambda d: d["objects"][0].update(state={"normal_mode": "norm"}),
     "objects[0].state.normal_mode = 'norm': must be one of 'none', 'rescale', 'normalize' (GL_INVALID_ENUM)"),
    (lambda d: d["objects"][0].update(state="nope"),
     "objects[0].state = 'nope': must name an entry of states"),
    (lambda d: d.update(states={"s": {"lights": {"0": {"spot_cutoff": 95}}}}),
     "states.s.lights.0.spot_cutoff = 95: must be in [0, 90] or exactly 180 (GL_INVALID_VALUE)"),
    (lambda d: d.update(states={"s": {"lights": {"9": {"enabled": True}}}}),
     "states.s.lights.9 = '9': GL has lights 0..7"),
    (lambda d: d.update(states={"s": {"lights": {"01": {}}}}),
     "states.s.lights.01 = '01': light keys are GL light numbers"),
    (lambda d: d.update(states={"s": {"lights": {"0": {"index": 3}}}}),
     "states.s.lights.0.index = 3: the entry's key is its GL light number"),
    (lambda d: d.update(states={"s": {"cull_face": "sides"}}),
     "states.s.cull_face = 'sides': must be one of 'front', 'back', 'front_and_back' (GL_INVALID_ENUM)"),
    (lambda d: d.update(states={"s": {"light_model": {"two_side": "yes"}}}),
     "states.s.light_model.two_side = 'yes': must be true or false"),
    (lambda d: d.update(front_face="left"), "front_face = 'left': must be one of 'ccw', 'cw' (GL_INVALID_ENUM)"),
    (lambda d: d.update(version=1, states={}), "states = {}: per-draw state needs \"version\": 2"),
    (lambda d: d["objects"][0]["mesh"]["inline"].update(materials={"front": {"diffuse": [[1, 1, 1, 1]]}}),
     "objects[0].mesh.inline.materials.front.diffuse = '1 values': must have one value per position (4)"),
    (lambda d: d["objects"][0]["mesh"]["inline"].update(materials={"front": {"shininess": [1, 2, 3, 200]}}),
     "objects[0].mesh.inline.materials.front.shininess[3] = 200: must be in [0, 128] (GL_INVALID_VALUE)"),
])
def test_bad_per_draw_state_names_the_path(change, message):
    d = dict(copy.deepcopy(BASE), objects=[{"name": "q", "material": "m", "mesh": quad()}])
    change(d)
    with pytest.raises(GLStateError) as e:
        sc.scene_from_dict(d)
    assert str(e.value).startswith(message), str(e.value)
