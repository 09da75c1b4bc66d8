"""Scene files with a per-triangle provoking vertex (`provoking`) imported into the factory
startup file: a triangle whose provoking vertex is one of its corners is turned (its winding
kept) so that Blender's flat tree, which shows a triangle's last corner, shows it; one whose
provoking vertex it lacks is refused by path when drawn flat, before anything is written."""
import numpy as np
import pytest

from blender_helpers import require_bpy

bpy = require_bpy()

from gl_lighting.blender.scene_io import exact_render, importer  # noqa: E402
from gl_lighting.blender.scene_io.space_mapping import UnsupportedError  # noqa: E402
from gl_lighting.core import compare, render, scene as sc  # noqa: E402
from test_provoking_field import _quad, _scene  # noqa: E402


def _flat_error(d):
    s = sc.scene_from_dict(d)
    importer.build_scene(s)
    bpy.data.objects["Cube"].hide_render = True
    blender = exact_render.render(bpy.context.scene)
    ref = render.render(s, None)
    mask = render.comparable(ref, blender.coverage, None)
    assert mask.sum() > 300 and int((blender.coverage != ref.coverage).sum()) == 0
    return compare.compare(blender.rgba, ref.rgba, mask).max_error_255


def test_provoking_corners_are_turned_last(factory_startup):
    # triangle 0 shows its first corner, triangle 1 its second: each a corner of its own
    d = _scene(_quad(provoking=(0, 2)))
    assert _flat_error(d) <= 0.5
    me = bpy.data.objects["q"].data
    assert [list(p.vertices)[-1] for p in me.polygons] == [0, 2]
    plain = _scene(_quad(provoking=None))
    assert np.abs(render.render(sc.scene_from_dict(d), None).rgba
                  - render.render(sc.scene_from_dict(plain), None).rgba).max() * 255 > 2  # it shows


def test_triangles_lacking_their_provoking_vertex_are_merged_back_into_their_quad(factory_startup):
    """A bent quad split 0-2, both triangles showing vertex 3 (what the exporter writes): flat, the
    two are one Blender quad (0, 1, 2, 3) again, which Blender splits 0-2 and shows corner 3 of."""
    d = _scene(_quad(provoking=(3, 3)))
    assert _flat_error(d) <= 0.5
    me = bpy.data.objects["q"].data
    assert [list(p.vertices) for p in me.polygons] == [[0, 1, 2, 3]]


@pytest.mark.parametrize("split, merged", [
    ([[1, 2, 3], [1, 3, 4], [1, 4, 0]], True),    # Blender's own split of the 5-gon (0, 1, 2, 3, 4)
    ([[0, 1, 2], [2, 3, 4], [0, 2, 4]], False),   # another split: Blender would not split it so
])
def test_a_pentagon_is_merged_back_with_its_first_corner(factory_startup, split, merged):
    """A bent pentagon split into triangles two of which lack vertex 0, all showing it (GL_POLYGON's
    first): flat, one Blender 5-gon starting with 0 when Blender splits it into those very
    triangles; otherwise refused by path, before the object is kept."""
    from test_provoking_field import _cases
    mesh, _faces = _cases()["bent pentagon"]
    mesh = dict(mesh, provoking=[0, 0, 0], triangles=split)
    if not merged:
        with pytest.raises(UnsupportedError) as e:
            importer.build_scene(sc.scene_from_dict(_scene(mesh)))
        assert e.value.path == "objects[q].mesh.inline.provoking" and "Blender splits" in str(e.value)
        assert "q" not in bpy.data.objects and "q" not in bpy.data.meshes
        return
    assert _flat_error(_scene(mesh)) <= 0.5
    assert [list(p.vertices) for p in bpy.data.objects["q"].data.polygons] == [[0, 1, 2, 3, 4]]


def test_a_provoking_vertex_outside_any_face_is_refused_flat(factory_startup):
    m = _quad(provoking=None)
    m["triangles"], m["provoking"] = [[0, 1, 2]], [3]  # vertex 3 outlines no face with (0, 1, 2)
    before = set(bpy.data.objects.keys()), set(bpy.data.meshes.keys())
    with pytest.raises(UnsupportedError) as e:
        importer.build_scene(sc.scene_from_dict(_scene(m)))
    assert e.value.path == "objects[0].mesh.inline.provoking[0]" and "not a corner of its triangle" in str(e.value)
    assert (set(bpy.data.objects.keys()), set(bpy.data.meshes.keys())) == before
    importer.build_scene(sc.scene_from_dict(_scene(m, shade_model="smooth")))  # smooth: the field plays no part
    assert "q" in bpy.data.objects
