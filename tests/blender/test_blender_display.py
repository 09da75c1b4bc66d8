"""What a Blender user sees around the GL state, from the factory startup file and in the same
session: Add ▸ Light ▸ GL Light; Use as GL Light sets the Blender light so that non-GL materials,
Solid view and Material Preview look like GL (type, color, energy, cone, no shadows); the
material's viewport color follows its GL diffuse; glColorMaterial in the Scene tab."""
import math

import pytest

from blender_helpers import require_bpy

bpy = require_bpy()

from gl_lighting.blender.editing import light_operators  # noqa: E402
from gl_lighting.blender.editing.panels import status  # noqa: E402
from gl_lighting.blender.scene_io import exact_render  # noqa: E402


@pytest.fixture(autouse=True)
def registered(addon):
    yield addon


class MenuLayout:
    def __init__(self):
        self.ops = []

    def operator(self, idname, text="", icon="NONE", **kwargs):
        self.ops.append((idname, text))


def test_add_menu_has_gl_light(factory_startup):
    assert light_operators._menu_light_add in bpy.types.VIEW3D_MT_light_add._dyn_ui_initialize()
    layout = MenuLayout()
    light_operators._menu_light_add(type("Menu", (), {"layout": layout})(), bpy.context)
    assert layout.ops == [("gl_lighting.light_add", "GL Light")]
    assert bpy.ops.gl_lighting.light_add() == {"FINISHED"}
    assert bpy.context.object.name == "GL_LIGHT0" and bpy.context.object["gl_index"] == 0


def test_use_as_gl_light_sets_the_blender_light(factory_startup):
    """The factory 'Light' (a 1000 W point) made GL_LIGHT0: positional, white, no attenuation, so
    the energy is 4π²r² (1 W lights a facing white diffuse surface at 1 m as 1/(4π²)) at its
    distance r to the origin; no shadows; a spot shows twice the cutoff and a soft edge."""
    obj = bpy.data.objects["Light"]
    bpy.context.view_layer.objects.active = obj
    assert bpy.ops.gl_lighting.light_make() == {"FINISHED"}
    data = obj.data
    r = obj.matrix_world.translation.length
    assert data.type == "POINT" and tuple(data.color) == pytest.approx((1.0, 1.0, 1.0))
    assert data.energy == pytest.approx(4 * math.pi ** 2 * r * r, rel=1e-5)
    assert not data.use_shadow
    gl = obj.gl_light
    gl.spot = True
    gl.spot_cutoff, gl.spot_exponent = 30.0, 8.0
    assert data.type == "SPOT" and math.degrees(obj.data.spot_size) == pytest.approx(60.0, abs=1e-4)
    half = math.degrees(math.acos(0.5 ** (1 / 8.0)))  # where cos^8 falls to 1/2: 23.8°
    assert obj.data.spot_blend == pytest.approx(1 - half / 30.0, abs=1e-6)
    gl.light_type = "DIRECTIONAL"
    assert obj.data.type == "SUN" and obj.data.energy == pytest.approx(math.pi)
    gl.diffuse_rgb = (2.0, 1.0, 0.0)  # beyond 1: the color keeps the hue, the energy the rest
    assert tuple(obj.data.color) == pytest.approx((1.0, 0.5, 0.0)) and obj.data.energy == pytest.approx(2 * math.pi)


def test_a_non_gl_material_is_lit_as_gl_would(factory_startup, tmp_path):
    """Cycles: a white Lambertian plane at the origin under the GL light's Blender light renders
    GL's diffuse term d_cl·d_m·(n·L) = cos θ (θ from +Z to the light), within 1%."""
    scene = bpy.context.scene
    bpy.data.objects["Cube"].hide_render = True
    light = bpy.data.objects["Light"]
    bpy.context.view_layer.objects.active = light
    bpy.ops.gl_lighting.light_make()
    bpy.ops.mesh.primitive_plane_add(size=4)
    plane = bpy.context.object
    mat = bpy.data.materials.new("white")
    nodes = mat.node_tree.nodes
    nodes.clear()
    diffuse = nodes.new("ShaderNodeBsdfDiffuse")
    diffuse.inputs["Color"].default_value = (1, 1, 1, 1)
    out = nodes.new("ShaderNodeOutputMaterial")
    mat.node_tree.links.new(diffuse.outputs[0], out.inputs[0])
    plane.data.materials.append(mat)
    cam = bpy.data.objects.new("top", bpy.data.cameras.new("top"))
    scene.collection.objects.link(cam)
    cam.location = (0.0, 0.0, 3.0)
    scene.camera = cam
    exact_render.configure(scene, "cycles")
    scene.world = None  # the factory world's grey would light the plane too
    scene.cycles.samples = 16
    scene.render.resolution_x = scene.render.resolution_y = 9
    px = exact_render.render(scene).rgba
    p = light.matrix_world.translation
    cos = p.z / p.length
    assert px[4, 4, 3] == pytest.approx(1.0)
    assert px[4, 4, :3] == pytest.approx([cos] * 3, rel=0.01)


def test_material_viewport_color_follows_the_gl_diffuse(factory_startup):
    cube = bpy.data.objects["Cube"]
    bpy.context.view_layer.objects.active = cube
    bpy.ops.gl_lighting.apply(scope="ACTIVE")
    mat = cube.active_material
    bpy.context.view_layer.update()
    # the GL diffuse taken from the factory Base Color 0.8 as its swatch shows it, sRGB-encoded
    # by hand: 1.055·0.8^(1/2.4) - 0.055 = 0.906332
    assert tuple(mat.diffuse_color) == pytest.approx((0.906332, 0.906332, 0.906332, 1.0), abs=1e-6)
    mat.gl_material.front_diffuse_rgb = (0.1, 0.6, 0.3)
    assert tuple(mat.diffuse_color) == pytest.approx((0.1, 0.6, 0.3, 1.0))
    mat["gl_front_diffuse"] = [1.5, -0.5, 0.25, 1.0]  # typed in Custom Properties: clamped as GL clamps
    mat.update_tag()
    bpy.context.view_layer.update()
    assert tuple(mat.diffuse_color) == pytest.approx((1.0, 0.0, 0.25, 1.0))


def test_color_material_ui_writes_the_stored_state_and_recompiles(factory_startup):
    bpy.ops.gl_lighting.light_add(index=0, directional=True)
    bpy.ops.mesh.primitive_plane_add(location=(3, 0, 0))
    plane = bpy.context.object
    bpy.ops.gl_lighting.apply(scope="ACTIVE")
    scene = bpy.context.scene
    mat = plane.active_material
    before = status.material_status(scene, mat).compiled
    gs = scene.gl_state
    gs.color_material = True
    gs.color_material_mode = "DIFFUSE"
    gs.color_material_face = "FRONT"
    assert (scene["gl_color_material"], scene["gl_color_material_mode"], scene["gl_color_material_face"]) == \
        (True, "diffuse", "front")
    st = status.material_status(scene, mat)
    assert not st.stale and st.compiled != before  # recompiled by itself
    assert gs.color_material_mode == "DIFFUSE" and gs.color_material_face == "FRONT"
