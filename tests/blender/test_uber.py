"""The uber build (compile_scene(build="uber")): one group with every feature on, the baseline
the specialised groups are measured against (tests/bench/bench_addon.py). It must compute the
same image as the specialised group, in Cycles to float32 rounding, on every case of
test_exactness; and it must stay one shared group whatever the state."""
import numpy as np
import pytest

from blender_helpers import require_bpy, scene_dict

bpy = require_bpy()

from test_exactness import CASES, EXACT  # noqa: E402

from gl_lighting.blender.nodegen import builder, compiler
from gl_lighting.blender.scene_io import exact_render, importer  # noqa: E402
from gl_lighting.blender.nodegen.key import LightKey, StateKey  # noqa: E402
from gl_lighting.core import compare, render, scene as sc  # noqa: E402

UBER_NODES = 270  # frames excluded: 8 × 28 per light + surface 33 + viewer 3 + sum 10


def build(d, mode):
    s = sc.scene_from_dict(d)
    built = importer.build_scene(s, compile=False, method="pixel")
    comp = compiler.compile_scene(built.scene, build=mode)
    return s, built, comp


LIT_CASES = [name for name in CASES if CASES[name].get("lighting", True)]


@pytest.mark.parametrize("name", LIT_CASES)
def test_uber_computes_the_specialised_image(name):
    s, built, comp = build(scene_dict(**CASES[name]), "uber")
    assert list(comp.groups) == ["GL pixel uber"] and comp.groups["GL pixel uber"]["nodes"] == UBER_NODES
    uber = exact_render.render(built.scene).rgba
    compiler.compile_scene(built.scene)  # the same scene, specialised
    special = exact_render.render(built.scene).rgba
    ref = render.render(s, "pixel")
    mask = compare.interior_mask(ref.coverage & (uber[..., 3] > 0))
    assert compare.compare(uber, ref.rgba, mask).max_error_255 <= EXACT
    assert np.array_equal(uber[..., 3], special[..., 3])
    assert np.abs(uber - special).max() * 255 < 2e-3  # float32 rounding of the extra exact steps


def test_one_uber_group_for_every_key_and_a_fixed_interface():
    d = scene_dict()
    d["materials"]["matte"] = {"front": {"diffuse": [0.5, 0.5, 0.5, 1.0]}}  # shininess 0: another key
    d["objects"].append(dict(d["objects"][0], name="other", material="matte"))
    s, built, comp = build(d, "uber")
    assert len({k for k in comp.keys.values()}) == 2 and list(comp.groups) == ["GL pixel uber"]
    group = bpy.data.node_groups["GL pixel uber"]
    inputs = [i.name for i in group.interface.items_tree if i.item_type == "SOCKET" and i.in_out == "INPUT"]
    assert inputs == [name for name, _ in compiler.uber_group_inputs()]
    assert all(f"L{i} w" in inputs and f"L{i} spot cos cutoff" in inputs and f"L{i} k2" in inputs for i in range(8))
    assert sum(builder.count_nodes(group).values()) == UBER_NODES
    assert "gl_state_key" not in group  # never found as a specialised group


def test_specialised_build_is_unchanged_and_finds_its_own_rig():
    d = scene_dict()
    s, built, comp = build(d, "uber")
    uber_rig = comp.rig
    spec = compiler.compile_scene(built.scene)
    assert spec.rig != uber_rig and spec.rig_rebuilt and spec.rewired == ["m"]
    key = StateKey(lights=(LightKey(0, directional=True), LightKey(1, spot=True, attenuated=True)))
    assert list(spec.groups) == [key.name()]
    again = compiler.compile_scene(built.scene, build="uber")
    assert again.rig == uber_rig and not again.rig_rebuilt and again.rewired == ["m"]
    assert not again.groups["GL pixel uber"]["created"]


def test_structure_edits_rebuild_only_the_uber_rig():
    """The uber point: a light becoming directional or losing its cone, or a light-model flag,
    changes numbers fed to the same group (the rig is rebuilt, the group is not)."""
    s, built, comp = build(scene_dict(), "uber")
    group = bpy.data.node_groups["GL pixel uber"]
    pointer = group.as_pointer()
    light1 = next(o for o in built.lights if o["gl_index"] == 1)
    light1["gl_spot_cutoff"] = 180.0  # no cone: a number for the uber group, even without a rebuild
    a = exact_render.render(built.scene).rgba
    built.scene["gl_two_side"] = True
    light1["gl_directional"] = True
    res = compiler.compile_scene(built.scene, build="uber")
    assert res.rig_rebuilt and not res.groups["GL pixel uber"]["created"]
    assert bpy.data.node_groups["GL pixel uber"].as_pointer() == pointer
    b = exact_render.render(built.scene).rgba
    assert np.abs(a - b).max() > 0.01
    compiler.compile_scene(built.scene)  # the specialised image of the edited state
    assert np.abs(exact_render.render(built.scene).rgba - b).max() * 255 < 2e-3


def test_uber_refuses_blender_normals_and_unknown_builds():
    s = sc.scene_from_dict(scene_dict())
    built = importer.build_scene(s, compile=False, method="pixel")
    with pytest.raises(ValueError, match="normal_source 'gl'"):
        compiler.compile_scene(built.scene, normal_source="blender", build="uber")
    with pytest.raises(ValueError, match="must be one of specialised, uber"):
        compiler.compile_scene(built.scene, build="generic")
