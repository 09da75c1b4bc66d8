"""Scene files: round trips, strictness, and the Red Book's three light placements."""
import json
import re
from pathlib import Path

import numpy as np
import pytest

from gl_lighting.core import scene as sc
from gl_lighting.core.state import GLStateError

ROOT = Path(__file__).resolve().parents[1]
PRESETS = sorted((ROOT / "presets" / "scenes").glob("*.json"))


def base(**extra):
    return {"format": "gl-lighting-scene", "version": 1, **extra}


def test_presets_exist():
    names = {p.stem for p in PRESETS}
    assert {"redbook-5-2-sphere", "redbook-5-3-spotlight", "redbook-5-7-headlight-front"} <= names
    assert sum(n.startswith("redbook-5-6-movelight-spin") for n in names) >= 3


@pytest.mark.parametrize("path", PRESETS, ids=lambda p: p.stem)
def test_load_save_load_is_equal(path, tmp_path):
    first = sc.load(path)
    sc.save(first, tmp_path / "again.json")
    second = sc.load(tmp_path / "again.json")
    assert first == second
    assert sc.scene_to_dict(first) == sc.scene_to_dict(second)


@pytest.mark.parametrize("path", PRESETS, ids=lambda p: p.stem)
def test_presets_match_the_json_schema(path):
    jsonschema = pytest.importorskip("jsonschema")
    schema = json.loads((ROOT / "docs" / "scene.schema.json").read_text())
    jsonschema.validate(json.loads(path.read_text()), schema)
    saved = sc.scene_to_dict(sc.load(path))
    jsonschema.validate(json.loads(json.dumps(saved)), schema)


@pytest.mark.parametrize("data, where", [
    (base(colour=[0, 0, 0, 0]), "colour"),
    (base(light_model={"two_sided": True}), "light_model.two_sided"),
    (base(objects=[{"mesh": {"cube": {"size": 1}}, "shading": "flat"}]), "objects[0].shading"),
    (base(objects=[{"mesh": {"sphere": {"radius": 1, "slices": 8, "stacks": 8, "smooth": True}}}]),
     "objects[0].mesh.sphere.smooth"),
    (base(materials={"m": {"front": {"shine": 3}}}), "materials.m.front.shine"),
])
def test_unknown_keys_are_errors(data, where):
    with pytest.raises(GLStateError, match="^" + re.escape(where) + " = .*unknown key"):
        sc.scene_from_dict(data)


def test_errors_for_objects_and_meshes():
    with pytest.raises(GLStateError, match=r"objects\[0\]\.material = 'gold': must name an entry of materials"):
        sc.scene_from_dict(base(objects=[{"mesh": {"cube": {"size": 1}}, "material": "gold"}]))
    with pytest.raises(GLStateError, match=r"objects\[0\]\.mesh\.sphere\.slices = 2: must be a whole number >= 3"):
        sc.scene_from_dict(base(objects=[{"mesh": {"sphere": {"radius": 1, "slices": 2, "stacks": 4}}}]))
    with pytest.raises(GLStateError, match=r"objects\[0\]\.mesh\.inline\.triangles\[0\] = \[0, 1, 5\]"):
        sc.scene_from_dict(base(objects=[{"mesh": {"inline": {
            "positions": [[0, 0, 0], [1, 0, 0], [0, 1, 0]], "normals": [[0, 0, 1]] * 3, "triangles": [[0, 1, 5]]}}}]))
    with pytest.raises(GLStateError, match=r"^format = None"):
        sc.scene_from_dict({"version": 1})
    with pytest.raises(GLStateError, match=r"viewport = \[0, 10\]"):
        sc.scene_from_dict(base(viewport=[0, 10]))


def test_invalid_json_names_the_place(tmp_path):
    p = tmp_path / "bad.json"
    p.write_text('{"format": "gl-lighting-scene",\n "version": 1,,}')
    with pytest.raises(GLStateError, match=r"line 2 column 15.: is not valid JSON"):
        sc.load(p)


def test_three_placements_of_a_light():
    view = [{"translate": [0, 0, -5]}]
    s = sc.scene_from_dict(base(view=view, lights=[
        {"position": [0, 0, 0, 1], "specified_in": "eye"},
        {"position": [1, 1, 1, 1], "specified_in": "world"},
        {"position": [0, 0, 1.5, 1], "transform": [{"rotate": [90, 1, 0, 0]}]},
    ]))
    eye, world, moved = (np.array(sl.light.position) for sl in s.lights)
    assert np.allclose(s.light_modelview(s.lights[0]) @ eye, [0, 0, 0, 1])  # rides with the eye
    assert np.allclose(s.light_modelview(s.lights[1]) @ world, [1, 1, -4, 1])  # fixed in the world
    # glTranslate(0,0,-5); glRotate(90, 1,0,0): (0,0,1.5) -> (0,-1.5,0) -> (0,-1.5,-5)
    assert np.allclose(s.light_modelview(s.lights[2]) @ moved, [0, -1.5, -5, 1])


def test_perspective_aspect_null_is_the_viewport_aspect():
    s = sc.scene_from_dict(base(viewport=[200, 100], projection={"perspective": [90, None, 1, 3]}))
    assert np.isclose(s.projection_matrix()[0, 0], 0.5)  # f / aspect = 1 / 2
