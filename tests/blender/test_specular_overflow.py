"""Shininess 120 on unnormalised normals (GL_NORMALIZE off, normals of length 5): (n·ĥ)^120 is
up to 5^120 = 7.5e83, past float32 (3.4e38). GL's colour is the float64 reference's: the sum
clamped to [0, 1] (GL 2.1 §2.14.8), and 0·x = 0 (§2.1.1) where a factor is exactly 0 (f, a spot
outside its cone, a specular colour of 0). Blender's pow is float32: without the bound of
nodegen/equation.py (POW_BOUND) the pixels came out black (inf) or NaN. Factory startup file,
Cycles exact render, every method, against the reference; against Mesa where Mesa stays finite."""
import copy

import numpy as np
import pytest

from blender_helpers import QUAD, build_and_render, require_bpy, scene_dict

bpy = require_bpy()

from gl_lighting.blender.nodegen import equation  # noqa: E402
from gl_lighting.core import compare, scene as sc  # noqa: E402

TOL_255 = 0.5
WHITE = [1.0, 1.0, 1.0, 1.0]


def _scene(light=None, spec_m=WHITE, normal_mode="none", length=5.0):
    d = scene_dict(version=2, normal_mode=normal_mode)
    d["viewport"] = [48, 48]
    d["view"] = [{"look_at": {"eye": [0.0, 0.0, 3.0], "center": [0.0, 0.0, 0.0], "up": [0.0, 1.0, 0.0]}}]
    d["light_model"] = {"ambient": [0.0, 0.0, 0.0, 1.0]}
    d["lights"] = [dict({"index": 0, "position": [0.0, 0.0, 1.0, 0.0], "ambient": [0.0, 0.0, 0.0, 1.0],
                         "diffuse": [0.1, 0.1, 0.1, 1.0], "specular": WHITE}, **(light or {}))]
    quad = copy.deepcopy(QUAD)
    quad["inline"]["normals"] = [[0.0, 0.0, length]] * 4
    d["materials"] = {"m": {"front": {"ambient": [0.0, 0.0, 0.0, 1.0], "diffuse": [0.05, 0.05, 0.05, 1.0],
                                      "specular": spec_m, "shininess": 120.0}}}
    d["objects"] = [{"name": "q", "mesh": quad, "material": "m"}]
    return d


# name: (scene changes, GL's colour at the centre, by hand: f·att·spot·(n·ĥ)^120·s_l·s_cm + diffuse)
CASES = {
    # n·ĥ = 5 at the centre: 5^120·1·1 saturates: white
    "saturates": ({}, 1.0),
    # a specular product of 1e-3 under an attenuation of 1/2: 7.5e83·5e-4 still saturates
    "small product": ({"light": {"specular": [1e-3] * 3 + [1.0], "position": [0.0, 0.0, 1.0, 1.0],
                                 "constant_attenuation": 2.0}}, 1.0),
    # s_cm = 0: 0·x = 0, the diffuse alone: 0.05·0.1·(n·VP̂ = 5) = 0.025
    "material specular 0": ({"spec_m": [0.0, 0.0, 0.0, 1.0]}, 0.025),
    # s_l = 0: as above
    "light specular 0": ({"light": {"specular": [0.0, 0.0, 0.0, 1.0]}}, 0.025),
    # the centre outside a 10° spot cone aimed away: spot factor 0, everything 0
    "spot factor 0": ({"light": {"position": [0.0, 0.0, 2.0, 1.0], "spot_direction": [1.0, 0.0, 0.0],
                                 "spot_cutoff": 10.0}}, 0.0),
    # the light slightly behind the surface: f = 0 (n·VP̂ < 0) while n·ĥ = 3.3 (3.3^120 = 1.6e62)
    "f = 0": ({"light": {"position": [1.0, 0.0, -0.14, 0.0]}}, 0.0),
}
MESA_FINITE = {"saturates", "small product"}  # elsewhere Mesa's float32 gives inf·0 = NaN (below)


def _case(name):
    changes, centre = CASES[name]
    return _scene(**changes), centre


@pytest.mark.parametrize("method", ["pixel", "smooth", "flat"])
@pytest.mark.parametrize("name", list(CASES))
def test_overflowing_pow_renders_as_gl(factory_startup, name, method):
    d, centre = _case(name)
    bpy.data.objects["Cube"].hide_render = True
    _, blender, ref, mask, stats = build_and_render(d, method=method)
    assert mask.sum() > 500 and np.isfinite(blender.rgba).all()
    assert stats.max_error_255 <= TOL_255, (name, method, stats)
    assert np.abs(ref.rgba[24, 24, :3] - centre).max() < 1e-6  # the reference is GL's, by hand
    assert np.abs(blender.rgba[24, 24, :3] - centre).max() * 255 <= TOL_255


@pytest.mark.parametrize("name", sorted(MESA_FINITE))
def test_overflowing_pow_matches_mesa(factory_startup, gl, name):
    d, centre = _case(name)
    bpy.data.objects["Cube"].hide_render = True
    _, blender, _, mask, _ = build_and_render(d, method="smooth")
    mesa = gl.render(sc.scene_from_dict(d), "smooth")
    assert compare.compare(blender.rgba, mesa, mask).max_error_255 <= TOL_255
    assert np.abs(mesa[24, 24, :3] - centre).max() * 255 <= TOL_255


def test_mesa_departs_where_a_zero_meets_the_overflow(gl):
    """Mesa's float32 pow overflows too and its inf·0 is NaN, which its clamp makes 1: white
    where GL's 0·x = 0 gives the diffuse alone. A Mesa departure (GL 2.1 §2.1.1 leaves overflow
    unspecified for float32 implementations; the reference is float64), so those cases are
    compared with the reference only."""
    d, centre = _case("material specular 0")
    mesa = gl.render(sc.scene_from_dict(d), "smooth")
    assert np.abs(mesa[24, 24, :3] - 1.0).max() < 1e-6 and centre == 0.025


def _pow_bounds(tree):
    """The bounded bases clamp(n·ĥ, 0, P^(1/s)) (equation.POW_BOUND): a Clamp whose max is 2^(64/s),
    Math POWER of 2 and 64/s of the Shininess input."""
    def bound_of_shininess(sock):
        if not sock.links:
            return False
        pw = sock.links[0].from_node
        if pw.bl_idname != "ShaderNodeMath" or pw.operation != "POWER" or pw.inputs[0].default_value != 2.0:
            return False
        div = pw.inputs[1].links[0].from_node
        return (div.operation == "DIVIDE" and div.inputs[0].default_value == 64.0
                and div.inputs[1].links[0].from_socket.name == "Front shininess")
    return sum(1 for n in tree.nodes if n.bl_idname == "ShaderNodeClamp" and n.clamp_type == "MINMAX"
               and bound_of_shininess(n.inputs["Max"]))


@pytest.mark.parametrize("normal_mode, bounds", [("none", 1), ("rescale", 1), ("normalize", 0)])
def test_the_bound_is_there_only_where_normals_can_exceed_length_one(factory_startup, normal_mode, bounds):
    bpy.data.objects["Cube"].hide_render = True
    build_and_render(_scene(normal_mode=normal_mode, length=1.0), method="pixel")
    groups = [g for g in bpy.data.node_groups if g.bl_idname == "ShaderNodeTree" and "GL pixel" in g.name]
    assert groups and all(_pow_bounds(g) == bounds for g in groups), [g.name for g in groups]


def test_the_bound_is_the_square_root_of_float32s_largest():
    assert equation.POW_BOUND == 2.0 ** 64
    # in float64: numpy 2 keeps float32 * a Python float in float32, where 2^128 is inf
    assert float(np.float32(equation.POW_BOUND)) ** 2 < float(np.finfo(np.float32).max) * 1.0001
