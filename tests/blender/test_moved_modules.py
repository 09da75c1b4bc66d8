"""Scripts written against the Blender layer's old flat module names (before it was grouped into
nodegen/, scene_io/, editing/) still import, with a DeprecationWarning naming the new module."""
import importlib
import warnings

import pytest

from blender_helpers import require_bpy

require_bpy()

import gl_lighting.blender as layer  # noqa: E402

# old name -> new module, from git's record of the renames (git log --diff-filter=R addon/blender)
RENAMES = {
    "adopt": "editing.apply_remove", "compiler": "nodegen.compiler", "drivers": "nodegen.drivers",
    "equation": "nodegen.equation", "key": "nodegen.key", "live": "editing.live_updates",
    "mapping": "scene_io.space_mapping", "nodes": "nodegen.builder", "ops": "editing.operators",
    "props": "stored_state", "render_exact": "scene_io.exact_render", "rna": "editing.properties",
    "scene_export": "scene_io.exporter", "scene_import": "scene_io.importer", "stash": "nodegen.user_nodes",
    "uber": "nodegen.uber", "vertex": "nodegen.per_vertex", "ui": "editing.panels",
}


@pytest.mark.parametrize("old", sorted(RENAMES))
def test_old_name_is_the_new_module_with_a_warning(old):
    new = importlib.import_module(f"gl_lighting.blender.{RENAMES[old]}")
    with pytest.warns(DeprecationWarning, match=f"gl_lighting.blender.{old} is now gl_lighting.blender.{RENAMES[old]}"):
        assert getattr(layer, old) is new


def test_the_repro_scripts_import_line_works():
    # ../shared/repro/artist/repro_same_session.py and bl_common.py use these names and functions
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        from gl_lighting.blender import adopt, props, render_exact, scene_export, scene_import
    assert callable(adopt.apply) and callable(props.write_light) and callable(props.ensure_material)
    assert callable(scene_export.export_to_dict) and callable(scene_import.build_scene)
    assert callable(render_exact.render)


def test_unknown_names_still_fail():
    with pytest.raises(AttributeError, match="no attribute 'no_such_module'"):
        layer.no_such_module  # noqa: B018
    with pytest.raises(ImportError):
        from gl_lighting.blender import no_such_module  # noqa: F401
