"""GL_COLOR_MATERIAL in the Blender layer: the current colour (the mesh's gl_color attribute,
from per-vertex colours or the object's colour) replaces exactly the tracked material channels
of the tracked faces, interpolated per pixel as the reference's per-pixel method does."""
import json
from dataclasses import replace

import numpy as np
import pytest

from blender_helpers import require_bpy, scene_dict

bpy = require_bpy()

from gl_lighting import checker  # noqa: E402
from gl_lighting.blender import stored_state
from gl_lighting.blender.nodegen import compiler
from gl_lighting.blender.scene_io import exporter, importer  # noqa: E402
from gl_lighting.blender.nodegen.key import StateKey  # noqa: E402
from gl_lighting.core import scene as sc  # noqa: E402
from gl_lighting.core import state as st  # noqa: E402

TOLERANCE_255 = 0.5
MAX_ERRORS = {}  # case -> measured max error, /255 (printed with -s)


def grid(n=6, size=2.6):
    """A bumpy n×n plane (normals tilted per vertex) with a different colour at every vertex."""
    t = np.linspace(-size / 2, size / 2, n)
    pos, nor, col = [], [], []
    for j, y in enumerate(t):
        for i, x in enumerate(t):
            pos.append([x, y, 0.0])
            v = np.array([0.35 * np.sin(2.1 * x + 0.4), 0.3 * np.cos(1.7 * y), 1.0])
            nor.append((v / np.linalg.norm(v)).tolist())
            col.append([0.2 + 0.7 * i / (n - 1), 0.85 - 0.6 * j / (n - 1), 0.3 + 0.4 * ((i + j) % 3) / 2, 1.0])
    tris = []
    for j in range(n - 1):
        for i in range(n - 1):
            a = j * n + i
            tris += [[a, a + 1, a + n + 1], [a, a + n + 1, a + n]]
    return {"inline": {"positions": pos, "normals": nor, "triangles": tris, "colors": col}}


# one plane showing its front face, one turned to show its back face; plus a ball whose
# colour is the object's (glColor without per-vertex colours)
OBJECTS = [
    {"name": "front", "mesh": grid(), "material": "m", "transform": [{"translate": [-1.5, 0.0, 0.0]},
                                                                      {"rotate": [-20.0, 1.0, 0.0, 0.0]}]},
    {"name": "back", "mesh": grid(), "material": "m", "transform": [{"translate": [1.5, 0.0, 0.0]},
                                                                     {"rotate": [160.0, 0.0, 1.0, 0.2]}]},
    {"name": "ball", "mesh": {"sphere": {"radius": 0.6, "slices": 12, "stacks": 8}}, "material": "m",
     "color": [0.3, 0.8, 0.6, 1.0], "transform": [{"translate": [0.0, 1.6, -0.5]}]},
]
VIEW = [{"look_at": {"eye": [0.0, 1.0, 7.0], "center": [0.0, 0.3, 0.0], "up": [0.0, 1.0, 0.0]}}]


def cm_scene(face, mode, two_side=False, **changes):
    d = scene_dict(objects=OBJECTS, view=VIEW, viewport=[128, 96],
                   light_model={"ambient": [0.1, 0.1, 0.1, 1.0], "two_side": two_side}, **changes)
    if face is not None:
        d["color_material"] = {"face": face, "mode": mode}
    return d


CASES = {
    **{f"{mode}-front_and_back": (("front_and_back", mode, False)) for mode in st.COLOR_MATERIAL_MODES},
    **{f"{mode}-{face}-two-sided": (face, mode, True)
       for face in ("front", "back", "front_and_back") for mode in ("ambient_and_diffuse", "specular", "emission")},
}


def run_check(tmp_path, d):
    path = tmp_path / "scene.json"
    path.write_text(json.dumps(d))
    return checker.check(path, tmp_path / "out", method="pixel")


@pytest.mark.parametrize("name", list(CASES))
def test_matches_reference(tmp_path, name):
    face, mode, two_side = CASES[name]
    res = run_check(tmp_path, cm_scene(face, mode, two_side))
    o = res.report["overall"]
    MAX_ERRORS[name] = o["max_error_255"]
    print(f"{name}: max {o['max_error_255']:.5f}/255 over {o['pixels']} pixels")
    assert o["pixels"] > 1500
    assert res.ok and o["max_error_255"] <= TOLERANCE_255, o
    for obj in ("front", "back", "ball"):
        assert res.report["objects"][obj]["pixels"] > 100, obj
        assert res.report["objects"][obj]["max_error_255"] <= TOLERANCE_255, (obj, res.report["objects"][obj])


def test_colour_material_changes_the_image(tmp_path):
    """The comparison has teeth: the colours really reach the image (not the material's)."""
    from gl_lighting.core import render

    on = render.render(sc.scene_from_dict(cm_scene("front_and_back", "ambient_and_diffuse")), "pixel")
    off = render.render(sc.scene_from_dict(cm_scene(None, None)), "pixel")
    assert np.abs(on.rgba[..., :3] - off.rgba[..., :3]).max() * 255 > 20


def compiled_group(d):
    importer.build_scene(sc.scene_from_dict(d), method="pixel")
    mat = bpy.data.materials["m"]
    return StateKey.from_json(mat[compiler.KEY_PROP]), mat.node_tree.nodes[compiler.MATERIAL_NODE].node_tree


def colour_attributes(group):
    return [n for n in group.nodes if n.bl_idname == "ShaderNodeAttribute" and n.attribute_name == stored_state.ATTR_COLOR]


def test_key_differs_with_colour_material():
    off, _ = compiled_group(cm_scene(None, None))
    bpy.ops.wm.read_homefile(use_empty=True)
    on, _ = compiled_group(cm_scene("front_and_back", "diffuse"))
    assert off != on and off.to_json() != on.to_json() and off.name() != on.name()
    assert "color_material" not in off.to_json()  # disabled: the key text of before
    assert on.color_material_face == "front" and on.color_material_mode == "diffuse"  # one-sided: front only
    assert on.name().endswith("cm:f:d")


def test_key_is_canonical():
    base = StateKey(lights=(), two_side=False)
    assert StateKey(color_material_face="back", color_material_mode="ambient").canonical() == \
        StateKey().canonical()  # one-sided: GL_BACK tracks nothing visible
    assert StateKey(lighting=False, color_material_face="front", color_material_mode="diffuse").canonical() == \
        StateKey(lighting=False).canonical()
    assert StateKey(color_material_face="front", color_material_mode="specular").canonical() == base.canonical()
    assert StateKey(color_material_face="front_and_back",
                    color_material_mode="ambient_and_diffuse").canonical().color_material_mode == "ambient"


@pytest.mark.parametrize("face, mode, two_side, tracked", [
    ("front_and_back", "ambient_and_diffuse", False, {"Front ambient", "Front diffuse"}),
    ("front", "specular", True, {"Front specular"}),
    ("back", "emission", True, {"Back emission"}),
    ("front_and_back", "diffuse", True, {"Front diffuse", "Back diffuse"}),
])
def test_structure(face, mode, two_side, tracked):
    """One Attribute node reading gl_color when colour material is on, none when it is off; the
    tracked channels are no longer group inputs (nor driven from the material)."""
    key_off, off = compiled_group(cm_scene(None, None, two_side))
    inputs_off = {i.name for i in off.interface.items_tree if getattr(i, "in_out", None) == "INPUT"}
    n_off = len([n for n in off.nodes if n.bl_idname != "NodeFrame"])
    attrs_off = len(colour_attributes(off))
    bpy.ops.wm.read_homefile(use_empty=True)
    key_on, on = compiled_group(cm_scene(face, mode, two_side))
    inputs_on = {i.name for i in on.interface.items_tree if getattr(i, "in_out", None) == "INPUT"}
    n_on = len([n for n in on.nodes if n.bl_idname != "NodeFrame"])
    assert attrs_off == 0
    assert len(colour_attributes(on)) == 1
    # one Attribute more; one-sided, the key L0d L1psa without glColor multiplies the material into
    # each light's colours (test_structure.NODE_COUNTS): with a channel from glColor those 8 products
    # go (e + a, 3 per light, the directional light's ambient Add) and the sums after the lights come
    # back, 1 more for the directional light (a_cs + a_l), 2 for the spot (w·(n·VP̂), w·coef for 3
    # terms, not 1 for its whole colour) and 3 in GL_SUM (e + a, + d·Σ, + s·Σ before the clamp)
    products = 0 if two_side else -8 + 1 + 2 + 3
    assert n_on == n_off + 1 + products
    assert inputs_off - inputs_on == tracked and inputs_on <= inputs_off
    assert replace(key_on, color_material_face="", color_material_mode="") == key_off


def test_per_object_colour_is_written_for_every_vertex():
    importer.build_scene(sc.scene_from_dict(cm_scene("front_and_back", "diffuse")), method="pixel")
    me = bpy.data.objects["ball"].data
    a = me.attributes[stored_state.ATTR_COLOR]
    assert a.domain in ("POINT", "CORNER") and a.data_type == "FLOAT_COLOR"
    values = np.empty(len(a.data) * 4, dtype=np.float32)
    a.data.foreach_get("color", values)
    assert np.allclose(values.reshape(-1, 4), [0.3, 0.8, 0.6, 1.0])


def test_scene_props_and_export_round_trip():
    importer.build_scene(sc.scene_from_dict(cm_scene("back", "specular", two_side=True)), method="pixel")
    scene = bpy.context.scene
    assert scene["gl_color_material"] is True or scene["gl_color_material"] == 1
    assert scene["gl_color_material_face"] == "back" and scene["gl_color_material_mode"] == "specular"
    assert stored_state.read_scene(scene).color_material == st.ColorMaterial(True, "back", "specular")
    exported = exporter.export_scene(scene).scene
    assert exported.color_material == st.ColorMaterial(True, "back", "specular")
    # disabling it in the scene's props is read by the compiler: the key drops it
    stored_state.write_scene_value(scene, "gl_color_material", False)
    res = compiler.compile_scene(scene)
    assert not res.keys["m"].color_material_face
    assert not colour_attributes(bpy.data.materials["m"].node_tree.nodes[compiler.MATERIAL_NODE].node_tree)
    assert not exporter.export_scene(scene).scene.color_material.enabled


def test_uber_build_refuses_colour_material():
    importer.build_scene(sc.scene_from_dict(cm_scene("front", "diffuse")), compile=False, method="pixel")
    with pytest.raises(ValueError, match="GL_COLOR_MATERIAL"):
        compiler.compile_scene(bpy.context.scene, build="uber")
