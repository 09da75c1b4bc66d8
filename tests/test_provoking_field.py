"""A mesh's optional per-triangle provoking vertex (docs/scene-format.md, `provoking`): the vertex
whose colour a triangle shows lit flat (GL 2.1 §2.14.7), in place of its last one, for the
triangles of a quad's or polygon's split that lack its provoking corner (Table 2.2: a quad's
fourth vertex, a polygon's first). Loader errors name the path; load → save → load is equal;
files without it load and save unchanged; the reference's flat raster uses it, checked by hand
and against Mesa drawing glBegin(GL_QUADS) / glBegin(GL_POLYGON), whose split is the file's."""
import copy
import json

import numpy as np
import pytest

from gl_lighting.core import compare, render, scene as sc
from gl_lighting.core.state import GLStateError

# a square with corner 1 lifted: GL_QUADS (0, 1, 2, 3) split 0-2, as Mesa splits it
BENT = [[-1.0, -1.0, 0.0], [1.0, -1.0, 0.7], [1.0, 1.0, 0.0], [-1.0, 1.0, 0.0]]


def _scene(mesh, shade_model="flat", lighting=True, normal_mode="normalize"):
    return {"format": "gl-lighting-scene", "version": 2, "viewport": [64, 64],
            "shade_model": shade_model, "lighting": lighting, "normal_mode": normal_mode,
            "projection": {"perspective": [40.0, None, 1.0, 20.0]},
            "view": [{"look_at": {"eye": [0.5, -1.0, 4.0], "center": [0.0, 0.0, 0.0], "up": [0.0, 1.0, 0.0]}}],
            "lights": [{"index": 0, "position": [1.0, 2.0, 3.0, 1.0], "diffuse": [0.7, 0.6, 0.5, 1.0],
                        "specular": [0.3, 0.3, 0.3, 1.0]}],
            "materials": {"m": {"front": {"diffuse": [0.8, 0.7, 0.6, 1.0], "specular": [0.4, 0.4, 0.4, 1.0],
                                          "shininess": 20.0}}},
            "objects": [{"name": "q", "mesh": {"inline": mesh}, "material": "m"}]}


def _quad(provoking=(3, 3), colors=None):
    rng = np.random.default_rng(3)
    normals = (np.array([[0.0, 0.0, 1.0]] * 4) + rng.uniform(-0.4, 0.4, (4, 3))).tolist()
    m = {"positions": BENT, "normals": normals, "triangles": [[0, 1, 2], [0, 2, 3]]}
    if provoking is not None:
        m["provoking"] = list(provoking)
    if colors is not None:
        m["colors"] = colors
    return m


def test_each_triangle_shows_its_provoking_vertex_by_hand():
    """Lighting off, vertex 3 red and the others blue: flat, both triangles are red (vertex 3's,
    GL_QUADS' fourth), though triangle (0, 1, 2) lacks it; without the field that one is blue."""
    colours = [[0.0, 0.0, 1.0, 1.0]] * 3 + [[1.0, 0.0, 0.0, 1.0]]
    img = render.render(sc.scene_from_dict(_scene(_quad(colors=colours), lighting=False)), None)
    drawn = img.coverage & ~img.edge
    assert drawn.sum() > 300 and np.allclose(img.rgba[drawn][:, :3], [1.0, 0.0, 0.0])
    plain = render.render(sc.scene_from_dict(_scene(_quad(provoking=None, colors=colours), lighting=False)), None)
    first = plain.coverage & ~plain.edge & (plain.triangle == 0)
    assert first.sum() > 100 and np.allclose(plain.rgba[first][:, :3], [0.0, 0.0, 1.0])
    smooth = render.render(sc.scene_from_dict(_scene(_quad(colors=colours), "smooth", lighting=False)), None)
    assert np.array_equal(smooth.rgba, render.render(sc.scene_from_dict(
        _scene(_quad(provoking=None, colors=colours), "smooth", lighting=False)), None).rgba)  # smooth: unused


def test_load_save_load_is_equal_and_keeps_the_field(tmp_path):
    first = sc.scene_from_dict(_scene(_quad()))
    sc.save(first, tmp_path / "a.json")
    again = sc.load(tmp_path / "a.json")
    assert again == first and sc.scene_to_dict(again) == sc.scene_to_dict(first)
    assert json.loads((tmp_path / "a.json").read_text())["objects"][0]["mesh"]["inline"]["provoking"] == [3, 3]
    assert np.array_equal(again.objects[0].mesh().provoking, [3, 3])


def test_a_file_without_the_field_is_unchanged(tmp_path):
    d = _scene(_quad(provoking=None))
    s = sc.scene_from_dict(d)
    assert s.objects[0].mesh().provoking is None
    assert "provoking" not in sc.scene_to_dict(s)["objects"][0]["mesh"]["inline"]
    assert np.array_equal(s.objects[0].mesh().provoking_vertices(), [2, 3])


@pytest.mark.parametrize("value, path, rule", [
    ([3], "provoking", "must have one vertex index per triangle (2)"),
    ([3, 4], "provoking[1]", "must be in [0, 3]"),
    ([3, -1], "provoking[1]", "must be in [0, 3]"),
    ([3, 2.0], "provoking[1]", "must be a vertex index"),
    ([3, True], "provoking[1]", "must be a vertex index"),
    ("3", "provoking", "must be a list"),
])
def test_bad_provoking_values_are_refused_by_path(value, path, rule):
    m = _quad()
    m["provoking"] = value
    with pytest.raises(GLStateError) as e:
        sc.scene_from_dict(_scene(m)).objects[0].mesh()
    assert e.value.path == f"objects[0].mesh.inline.{path}" and rule in str(e.value), str(e.value)


def test_the_json_schema_takes_the_field():
    jsonschema = pytest.importorskip("jsonschema")
    from pathlib import Path
    schema = json.loads((Path(__file__).resolve().parents[1] / "docs" / "scene.schema.json").read_text())
    jsonschema.validate(_scene(_quad()), schema)
    bad = _scene(_quad())
    bad["objects"][0]["mesh"]["inline"]["provoking"] = [3, -1]
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(bad, schema)


# (inline mesh, the GL primitives Mesa draws: GL_QUADS / GL_POLYGON, whose split is the triangles')
PENTAGON = [[0.0, -1.2, 0.3], [1.2, -0.3, -0.2], [0.7, 1.1, 0.4], [-0.7, 1.1, -0.3], [-1.2, -0.3, 0.2]]


def _cases():
    quad = _quad()
    rng = np.random.default_rng(5)
    pn = (np.array([[0.0, 0.0, 1.0]] * 5) + rng.uniform(-0.4, 0.4, (5, 3))).tolist()
    pent = {"positions": PENTAGON, "normals": pn, "triangles": [[0, 1, 2], [0, 2, 3], [0, 3, 4]],
            "provoking": [0, 0, 0]}  # GL_POLYGON's fan from vertex 0, each showing vertex 0
    return {"bent quad": (quad, [[0, 1, 2, 3]]), "bent pentagon": (pent, [[0, 1, 2, 3, 4]])}


@pytest.mark.parametrize("name", list(_cases()))
@pytest.mark.parametrize("normal_mode", ["normalize", "none"])
def test_the_reference_matches_mesa_drawing_the_polygon(gl, name, normal_mode):
    mesh, faces = _cases()[name]
    s = sc.scene_from_dict(_scene(mesh, normal_mode=normal_mode))
    ref = render.render(s, None)
    mesa = gl.render(s, "flat", faces={0: faces})
    mask = render.comparable(ref, ref.coverage, "flat") & compare.interior_mask(mesa[..., 3] > 0)
    assert mask.sum() > 300
    stats = compare.compare(ref.rgba, mesa, mask)
    assert stats.max_error_255 <= 0.05, stats
    # GL_TRIANGLES (each its last vertex) would differ: the field is what makes them agree
    plain = copy.deepcopy(mesh)
    del plain["provoking"]
    other = render.render(sc.scene_from_dict(_scene(plain, normal_mode=normal_mode)), None)
    assert np.abs(other.rgba - mesa)[mask].max() * 255 > 2


def test_mesa_refuses_to_draw_the_field_as_triangles(gl):
    with pytest.raises(ValueError, match="provoking"):
        gl.render(sc.scene_from_dict(_scene(_quad())), "flat")
