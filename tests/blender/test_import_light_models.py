"""Two scene files whose glLightModel differs, imported one after the other into the factory
startup file (File ▸ Import, Light Model: Unless Set, the default), looked at in the same
session. The first sets the scene's light model; the second keeps it, as the option says, and
its objects carry their file's light model, shade model and normal mode as their own draw state
(per-object state, docs/scene-format.md "Per-draw state"), so every object is drawn as in its
own file. Checked against the reference evaluator rendering a scene file written by hand that
says the same in GL's terms: the first file's state at the top level, the second file's object
drawn after glLightModel / glShadeModel / glEnable(GL_NORMALIZE) calls (a state override)."""
import copy
import json

import pytest

from blender_helpers import require_bpy, scene_dict

bpy = require_bpy()

from gl_lighting.blender import stored_state  # noqa: E402
from gl_lighting.blender.scene_io import exact_render  # noqa: E402
from gl_lighting.core import compare, render, scene as sc  # noqa: E402

LIGHT0 = {"index": 0, "position": [1.0, 2.0, 3.0, 0.0], "ambient": [0.05, 0.05, 0.05, 1.0],
          "diffuse": [0.5, 0.45, 0.4, 1.0], "specular": [0.6, 0.6, 0.6, 1.0]}
BALL = {"sphere": {"radius": 0.8, "slices": 16, "stacks": 12}}
# the second file's glLightModel, glShadeModel and normal mode, each unlike the first file's
SECOND = {"light_model": {"ambient": [0.4, 0.3, 0.2, 1.0], "local_viewer": True,
                          "color_control": "separate_specular"},
          "shade_model": "flat", "normal_mode": "normalize"}


@pytest.fixture(autouse=True)
def registered(addon):
    yield addon


def first_file() -> dict:
    return scene_dict(lights=[LIGHT0], objects=[{"name": "first ball", "mesh": BALL, "material": "m",
                                                  "transform": [{"translate": [-1.0, 0.0, 0.0]}]}])


def second_file() -> dict:
    # the same light, so that the second file's light is the first's (its index remapped
    # would light the first file's ball too): only the light model and its kin differ
    return scene_dict(lights=[], objects=[{"name": "second ball", "mesh": BALL, "material": "m",
                                           "transform": [{"translate": [1.0, 0.0, 0.0]},
                                                         {"scale": [1.0, 1.4, 1.0]}]}], **SECOND)


def by_hand() -> dict:
    """Both balls in one file as GL would draw them: the first file's state, then the second's
    set before the second ball's draw."""
    d = dict(first_file(), version=2)  # per-draw state
    d["objects"] += copy.deepcopy(second_file()["objects"])
    d["objects"][1]["state"] = copy.deepcopy(SECOND)
    return d


def write(tmp_path, name, d):
    path = tmp_path / name
    path.write_text(json.dumps(d))
    return str(path)


def test_a_second_file_with_another_light_model_is_drawn_as_in_its_file(factory_startup, tmp_path, capfd):
    scene = bpy.context.scene
    assert bpy.ops.import_scene.gl_lighting(filepath=write(tmp_path, "first.json", first_file()),
                                            set_camera=True, set_resolution=True, set_world=True) == {"FINISHED"}
    assert tuple(scene["gl_ambient"]) == pytest.approx((0.1, 0.1, 0.1, 1.0))  # the first file's, written
    capfd.readouterr()
    assert bpy.ops.import_scene.gl_lighting(filepath=write(tmp_path, "second.json", second_file())) == {"FINISHED"}
    out = capfd.readouterr().out  # headless, Blender prints an operator's reports
    assert ("kept this scene's GL light model; the file's differs in gl_ambient, gl_local_viewer, "
            "gl_color_control, gl_normal_mode, gl_shade_model: its 1 object(s) carry the file's as their own "
            "draw state, so they are drawn as in the file") in out
    # the scene keeps the first file's; the first ball has no state of its own, the second its file's
    assert tuple(scene["gl_ambient"]) == pytest.approx((0.1, 0.1, 0.1, 1.0))
    assert not scene["gl_local_viewer"] and scene["gl_shade_model"] == "smooth"
    first, second = bpy.data.objects["first ball"], bpy.data.objects["second ball"]
    assert not [k for k in first.keys() if k in stored_state.OBJECT_PROPS]
    assert tuple(second["gl_ambient"]) == pytest.approx((0.4, 0.3, 0.2, 1.0))
    assert (second["gl_local_viewer"], second["gl_color_control"], second["gl_shade_model"],
            second["gl_normal_mode"]) == (True, "separate_specular", "flat", "normalize")
    assert "gl_two_side" not in second  # the same in both files: as the scene

    bpy.data.objects["Cube"].hide_render = True  # the factory Cube is no GL object
    rendered = exact_render.render(scene)
    s = sc.scene_from_dict(by_hand())
    ref = render.render(s, None)  # each object by its own shade model
    mask = render.comparable(ref, rendered.coverage, None)
    stats = compare.compare(rendered.rgba, ref.rgba, mask)
    print("two light models vs the reference:", stats)
    assert stats.pixels > 1000 and stats.max_error_255 <= 0.5, stats
    # and not as the first file would have drawn the second ball: the difference is visible
    kept = render.render(sc.scene_from_dict(dict(by_hand(), objects=[dict(o, state=None) for o in by_hand()["objects"]])),
                         None)
    assert abs(kept.rgba - ref.rgba)[mask].max() * 255 > 20


def test_from_file_replaces_the_light_model_and_says_what_it_changes(factory_startup, tmp_path, capfd):
    """Light Model: From File on the second import: the scene takes its light model, as the
    option says, and the report names the GL objects already there that now draw with it."""
    assert bpy.ops.import_scene.gl_lighting(filepath=write(tmp_path, "first.json", first_file())) == {"FINISHED"}
    capfd.readouterr()
    assert bpy.ops.import_scene.gl_lighting(filepath=write(tmp_path, "second.json", second_file()),
                                            light_model="FILE") == {"FINISHED"}
    out = capfd.readouterr().out
    assert ("replaced this scene's GL light model with the file's (they differ in gl_ambient, gl_local_viewer, "
            "gl_color_control, gl_normal_mode, gl_shade_model): the 1 GL object(s) already in the scene are drawn "
            "with the file's (Light Model: Unless Set or Keep Scene's keeps theirs)") in out
    assert tuple(bpy.context.scene["gl_ambient"]) == pytest.approx((0.4, 0.3, 0.2, 1.0))
    assert "gl_ambient" not in bpy.data.objects["second ball"]
