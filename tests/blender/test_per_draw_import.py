"""Until the Blender layer builds per-draw state, importing a scene that uses it is refused with
the path, before anything is written; a version 2 file without per-draw state imports as before."""
import copy

import pytest

from blender_helpers import require_bpy, scene_dict

bpy = require_bpy()

from gl_lighting.blender.scene_io import importer  # noqa: E402
from gl_lighting.blender.scene_io.space_mapping import UnsupportedError  # noqa: E402
from gl_lighting.core import scene as sc  # noqa: E402


def _v2(**changes):
    d = copy.deepcopy(scene_dict())
    d["version"] = 2
    d.update(changes)
    return d


@pytest.mark.parametrize("change, path", [
    (lambda d: d["objects"][0].update(state={"shade_model": "flat"}), "objects[0].state"),
    (lambda d: d.update(cull_face="back"), "cull_face"),
    (lambda d: d.update(front_face="cw"), "front_face"),
])
def test_per_draw_scene_refused_before_anything_is_written(change, path):
    d = _v2()
    change(d)
    before = {k: len(getattr(bpy.data, k)) for k in ("objects", "meshes", "materials", "cameras", "lights", "worlds")}
    with pytest.raises(UnsupportedError) as e:
        importer.build_scene(sc.scene_from_dict(d))
    assert e.value.path == path and "not built in Blender yet" in str(e.value)
    assert before == {k: len(getattr(bpy.data, k)) for k in before}


def test_a_state_equal_to_the_top_level_imports():
    d = _v2(states={"same": {}})
    d["objects"][0]["state"] = "same"
    built = importer.build_scene(sc.scene_from_dict(d))
    assert built.objects
