"""Tests of the Blender layer, run with Blender as a Python module (the bpy wheel).

Every module here starts with `bpy = require_bpy()` (blender_helpers.py): when `import bpy`
fails, for whatever reason, the whole folder is skipped, saying why. The autouse
fixture gives each test an empty file, as MolecularNodes' suite resets between tests.
"""
import pytest


@pytest.fixture(autouse=True)
def empty_blend():
    import bpy

    bpy.ops.wm.read_homefile(use_empty=True)
    yield bpy
    bpy.ops.wm.read_homefile(use_empty=True)


@pytest.fixture(scope="module")
def addon():
    """The add-on registered for a whole test module (RNA properties, operators, panels, handlers)."""
    import gl_lighting

    gl_lighting.register()
    yield gl_lighting
    gl_lighting.unregister()


@pytest.fixture
def factory_startup():
    """Blender's factory startup file (the Cube with its 'Material', the 'Light', the 'Camera'),
    what a new user starts from: use_factory_startup, so a startup.blend saved by the user plays
    no part (and the bpy module reads no user preferences). Tests using it look at the result in
    the same session, never after a save and reopen."""
    import bpy

    bpy.ops.wm.read_homefile(use_factory_startup=True)
    names = {o.name for o in bpy.data.objects}
    assert {"Cube", "Light", "Camera"} <= names and bpy.data.objects["Cube"].active_material.name == "Material"
    yield bpy


@pytest.fixture(autouse=True)
def reports_follow_the_schema(request):
    """Every report.json and summary.json a test leaves in its tmp_path follows docs/report.schema.json."""
    yield
    tmp = request.node.funcargs.get("tmp_path") if hasattr(request.node, "funcargs") else None
    if tmp is not None:
        from report_schema import validate_tree

        validate_tree(tmp)
