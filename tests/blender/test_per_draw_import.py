"""The import builds per-object draw state from a version 2 file (shade model, normal mode,
lighting, colour material, the light model, light enables, front face) as the objects' own ID
properties, and refuses with the path, before anything is written, what Blender does not build
yet: per-vertex glMaterial lit per pixel (per-object state and culling lit per pixel:
test_pixel_draw_states.py; lights re-specified between
draws: test_light_placements.py; glMaterial per vertex: test_vertex_materials.py; culling under
a projection matrix: test_matrix_culling.py)."""
import copy


from blender_helpers import require_bpy, scene_dict

bpy = require_bpy()

from gl_lighting.blender import stored_state  # noqa: E402
from gl_lighting.blender.scene_io import importer  # noqa: E402
from gl_lighting.core import scene as sc  # noqa: E402


def _v2(**changes):
    d = copy.deepcopy(scene_dict())
    d["version"] = 2
    d.update(changes)
    return d


PER_VERTEX_MATERIAL = {"inline": {"positions": [[-1, -1, 0], [1, -1, 0], [1, 1, 0]], "normals": [[0, 0, 1]] * 3,
                                  "triangles": [[0, 1, 2]], "materials": {"front": {"shininess": [1.0, 2.0, 3.0]}}}}


def test_per_vertex_material_lit_per_pixel_is_read_from_the_mesh_attribute():
    """glMaterial per vertex per pixel: the attribute the import writes (values from the file) is
    what the material's group node reads, by an Attribute node, in place of the driver."""
    d = _v2()
    d["objects"][0].update(mesh=PER_VERTEX_MATERIAL)
    built = importer.build_scene(sc.scene_from_dict(d), method="pixel")
    me = built.objects[0].data
    a = me.attributes["gl_vertex_front_shininess"]
    assert (a.domain, [v.value for v in a.data]) == ("POINT", [1.0, 2.0, 3.0])
    nodes = built.objects[0].active_material.node_tree.nodes
    attr = nodes["GL lighting vertex 0"]
    assert (attr.attribute_type, attr.attribute_name) == ("GEOMETRY", "gl_vertex_front_shininess")
    assert nodes["GL lighting"].inputs["Front shininess"].links[0].from_node == attr


def test_object_state_is_written_on_the_object():
    d = _v2(states={"faceted": {"shade_model": "flat", "light_model": {"two_side": True},
                                "lights": {"1": {"enabled": False}}}})
    d["objects"][0]["state"] = "faceted"
    built = importer.build_scene(sc.scene_from_dict(d))
    obj = built.objects[0]
    assert (obj["gl_shade_model"], bool(obj["gl_two_side"]), bool(obj["gl_light1_enabled"])) == ("flat", True, False)
    assert stored_state.read_scene_value(built.scene, "gl_shade_model") == "smooth"
    assert {k for k in obj.keys() if k in stored_state.OBJECT_PROPS} == {"gl_shade_model", "gl_two_side",
                                                                        "gl_light1_enabled"}


def test_a_top_level_front_face_and_culling_go_on_every_object():
    built = importer.build_scene(sc.scene_from_dict(_v2(front_face="cw", cull_face="front")))
    assert [(o["gl_front_face"], o["gl_cull_face"]) for o in built.objects] == [("cw", "front")]


def test_a_state_equal_to_the_top_level_imports():
    d = _v2(states={"same": {}})
    d["objects"][0]["state"] = "same"
    built = importer.build_scene(sc.scene_from_dict(d))
    assert built.objects
