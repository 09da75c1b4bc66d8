"""A saved .blend renders identically with the add-on unregistered and scripts disabled: the
trees, drivers (simple expressions) and GL data (ID properties) need no Python of ours."""
import numpy as np
import pytest

from blender_helpers import require_bpy, scene_dict

bpy = require_bpy()

import gl_lighting  # noqa: E402
from gl_lighting.blender.scene_io import exact_render, importer  # noqa: E402
from gl_lighting.core import scene as sc  # noqa: E402


@pytest.mark.parametrize("method", ["pixel", "smooth", "flat"])
def test_saved_file_renders_identically_without_the_add_on(tmp_path, method):
    gl_lighting.register()
    try:
        assert hasattr(bpy.types, "GL_LIGHTING_OT_compile")
        built = importer.build_scene(sc.scene_from_dict(scene_dict(light_model={"local_viewer": True})),
                                         method=method)
        before = exact_render.render(built.scene).rgba
        path = str(tmp_path / "gl.blend")
        bpy.ops.wm.save_as_mainfile(filepath=path)
    finally:
        gl_lighting.unregister()
    assert not hasattr(bpy.types, "GL_LIGHTING_OT_compile")
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.wm.open_mainfile(filepath=path, load_ui=False, use_scripts=False)
    after = exact_render.render(bpy.context.scene).rgba
    assert after.shape == before.shape and np.array_equal(after, before)
    assert (after[..., 3] > 0).sum() > 1000

    # still live: a light's colour edited in the reloaded file reaches the render through its driver
    light = bpy.data.objects["GL_LIGHT0"]
    light["gl_diffuse"] = [0.0, 0.0, 0.0, 1.0]
    edited = exact_render.render(bpy.context.scene).rgba
    assert np.abs(edited - before).max() > 0.01
