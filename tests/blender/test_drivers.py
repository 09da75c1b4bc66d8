"""The rig's drivers carry GL values exactly: a new driver's F-curve maps through keys (0, 0) and
(1, 1), which snapped values within ~1e-4 of a key (an attenuation of 1e-5 read as 0, a colour
of 0.99995 as 1); drive() removes the keys."""
import pytest

from blender_helpers import require_bpy, scene_dict

bpy = require_bpy()

from gl_lighting.blender.scene_io import importer  # noqa: E402
from gl_lighting.core import scene as sc  # noqa: E402


@pytest.mark.parametrize("method", ["pixel", "smooth"])
@pytest.mark.parametrize("value", [1e-30, 1e-5, 0.99995, 1.00004, 2.5])
def test_driven_values_are_not_snapped(method, value):
    lights = [{"index": 0, "position": [1.0, 2.0, 3.0, 1.0], "diffuse": [value, 0.5, 0.5, 1.0],
               "constant_attenuation": value}]
    built = importer.build_scene(sc.scene_from_dict(scene_dict(lights=lights)), method=method)
    rig = next(g for g in bpy.data.node_groups if g.get("gl_managed") == "rig")
    assert all(len(fc.keyframe_points) == 0 for fc in rig.animation_data.drivers)
    bpy.context.view_layer.update()
    ev = rig.evaluated_get(bpy.context.evaluated_depsgraph_get())
    k0 = ev.nodes["L0 k0"].outputs[0].default_value
    red = ev.nodes["L0 diffuse"].inputs[0].default_value
    assert k0 == pytest.approx(value, rel=1e-7) and red == pytest.approx(value, rel=1e-7)
    assert built.objects
