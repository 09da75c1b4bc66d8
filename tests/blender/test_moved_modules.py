"""Scripts written against the Blender layer's old flat module names (before it was grouped into
nodegen/, scene_io/, editing/) still import, with a DeprecationWarning naming the new module."""
import importlib
import warnings

import pytest

from blender_helpers import require_bpy

require_bpy()

import gl_lighting.blender as layer  # noqa: E402

# the old flat names, from git's record of the renames (git log --diff-filter=R -- addon/blender)
OLD = ("adopt compiler drivers equation key live mapping nodes ops props render_exact rna scene_export "
       "scene_import stash uber vertex ui").split()


@pytest.mark.parametrize("old", OLD)
def test_old_name_is_a_module_of_the_layer_with_a_warning_naming_it(old):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        module = getattr(layer, old)
    assert module.__name__.startswith("gl_lighting.blender.") and module.__name__.count(".") >= 2
    assert importlib.import_module(module.__name__) is module
    assert [str(w.message) for w in caught if w.category is DeprecationWarning] == [
        f"gl_lighting.blender.{old} is now {module.__name__}"]


def test_the_repro_scripts_import_line_works():
    # ../shared/repro/artist/repro_same_session.py and bl_common.py use these names and functions
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        from gl_lighting.blender import adopt, props, render_exact, scene_export, scene_import
    assert callable(adopt.apply) and callable(props.write_light) and callable(props.ensure_material)
    assert callable(scene_export.export_to_dict) and callable(scene_import.build_scene)
    assert callable(render_exact.render)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        from gl_lighting.blender import key, stash
    assert stash.__name__.endswith("nodegen.user_nodes") and key.__name__.endswith("nodegen.key")


def test_unknown_names_still_fail():
    with pytest.raises(AttributeError, match="no attribute 'no_such_module'"):
        layer.no_such_module  # noqa: B018
    with pytest.raises(ImportError):
        from gl_lighting.blender import no_such_module  # noqa: F401
