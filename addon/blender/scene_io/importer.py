"""Build a Blender scene from a gl_lighting Scene (addon/core/scene.py); docs/blender-mapping.md.

- Meshes: the GL vertices and triangles in drawing order (one Blender vertex per GL vertex, so
  winding and attributes map one to one), smooth shaded, with custom normals = the scene's
  normals for display, and the exact GL normals as attributes for the lighting trees.
- Objects: their modelling transform (Blender world = GL world when the view is rigid).
- Materials: GL material values as custom properties, compiled by compiler.compile_scene.
- Lights: Blender light objects (SUN / POINT / SPOT for display, energy 0: they light nothing
  in Blender) carrying the GL parameters; a light specified in eye space is parented to the
  camera, so it rides with it as in the Red Book's Example 5-7.
- Camera: the GL projection and viewport exactly (space_mapping.camera_params).

An import is worked out and validated first (import_plan.py), then written; a failure while
writing leaves the file as it was (rollback.py). import_plan.ImportOptions says what besides
new objects it may change (the scene's camera, world, resolution, GL light model).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import bpy
import numpy as np
from mathutils import Matrix

from ...core import render as core_render
from ...core.scene import Scene
from ..nodegen import compiler
from . import flat_faces, import_plan, rollback, space_mapping
from .. import stored_state
from .import_plan import ImportOptions, ImportPlan, ImportRefused  # noqa: F401 (the importer's API)
from .space_mapping import UnsupportedError

BLACK_WORLD = "GL black"


@dataclass
class ImportResult:
    scene: object
    camera: object
    objects: list = field(default_factory=list)  # Blender objects, in the GL scene's object order
    lights: list = field(default_factory=list)
    placements: list = field(default_factory=list)  # placements of lights re-specified between draws
    materials: dict = field(default_factory=dict)  # GL material name -> Blender material
    placement: space_mapping.Placement | None = None
    camera_params: space_mapping.CameraParams | None = None
    compile: compiler.CompileResult | None = None
    seconds: dict = field(default_factory=dict)
    remapped: dict = field(default_factory=dict)  # the file's GL_LIGHTi -> the index it was imported as
    notes: list = field(default_factory=list)  # what was kept or changed besides the new objects


def black_world():
    world = bpy.data.worlds.get(BLACK_WORLD) or bpy.data.worlds.new(BLACK_WORLD)
    bg = next((n for n in stored_state.node_tree(world).nodes if n.bl_idname == "ShaderNodeBackground"), None)
    if bg is not None:  # a new world's Background is 0.05 grey, not black
        bg.inputs["Color"].default_value = (0.0, 0.0, 0.0, 1.0)
        bg.inputs["Strength"].default_value = 0.0
    world.color = (0.0, 0.0, 0.0)
    return world


def make_camera(collection, pl: space_mapping.Placement, cp: space_mapping.CameraParams, name: str = "GL camera"):
    data = bpy.data.cameras.new(name)
    data.type = "ORTHO" if cp.ortho else "PERSP"
    data.sensor_fit = "HORIZONTAL"
    data.sensor_width = cp.sensor_width
    data.lens = cp.lens
    if cp.ortho:
        data.ortho_scale = cp.ortho_scale
    data.shift_x, data.shift_y = cp.shift_x, cp.shift_y
    data.clip_start, data.clip_end = cp.clip_start, cp.clip_end
    obj = bpy.data.objects.new(name, data)
    collection.objects.link(obj)
    obj.matrix_world = Matrix(pl.camera_matrix(cp).tolist())
    if cp.general:
        stored_state.write_camera(obj, cp.eye_offset, cp.eye_position, cp.eye_axis, cp.clip_rows, cp.shear)
    else:
        stored_state.write_camera(obj, cp.eye_offset)
    return obj


def set_resolution(scene, cp: space_mapping.CameraParams) -> None:
    """The GL viewport as the render size (GL's pixels may be non-square: the pixel aspect)."""
    r = scene.render
    r.resolution_x, r.resolution_y = cp.resolution
    r.resolution_percentage = 100
    r.pixel_aspect_x, r.pixel_aspect_y = cp.pixel_aspect


def make_light(collection, pl_light: import_plan.PlannedLight, camera, placement: bool = False):
    """A GL light object; placement: a placement of the light that some draws see instead of the
    scene's GL_LIGHTi (stored_state.PLACEMENT_PROP)."""
    light, sl, lp = pl_light.light, pl_light.source, pl_light.placement
    kind = "SUN" if lp.directional else ("SPOT" if light.spot else "POINT")
    name = f"GL_LIGHT{light.index} placement" if placement else f"GL_LIGHT{light.index}"
    data = bpy.data.lights.new(name, kind)
    data.energy = 0.0  # GL lights light nothing in Blender: the lighting groups do the work
    data.color = tuple(min(max(c, 0.0), 1.0) for c in light.diffuse[:3])
    if kind == "SPOT":
        data.spot_size = math.radians(min(max(2 * light.spot_cutoff, 1.0), 180.0))
        data.spot_blend = 0.0
        data.show_cone = True
    if hasattr(data, "shadow_soft_size"):
        data.shadow_soft_size = 0.0
    obj = bpy.data.objects.new(name, data)
    collection.objects.link(obj)
    obj.visible_camera = False
    world = Matrix(lp.matrix_world.tolist())
    if sl.specified_in == "eye" and not sl.transform:
        obj.parent = camera  # moves with the viewpoint, as a light set under an identity modelview does
        obj.matrix_parent_inverse = Matrix.Identity(4)
        obj.matrix_basis = camera.matrix_world.inverted() @ world
    else:
        obj.matrix_world = world
    stored_state.write_light(obj, light, lp.directional, lp.spot_direction_local, placement=placement)
    return obj


def _set_matrix(obj, m: np.ndarray) -> None:
    """matrix_world = m exactly; shear (not loc/rot/scale) goes into a parent inverse matrix."""
    target = Matrix(m.tolist())
    obj.matrix_world = target
    got = np.array(obj.matrix_world)
    if np.abs(got - m).max() > 1e-9 * max(1.0, np.abs(m).max()):
        obj.matrix_basis = Matrix.Identity(4)
        empty = bpy.data.objects.new(f"{obj.name} shear", None)
        for coll in obj.users_collection:
            coll.objects.link(empty)
        obj.parent = empty
        obj.matrix_parent_inverse = target


def _fill_triangles(me, positions: np.ndarray, triangles: np.ndarray, polygons: list | None = None,
                    edges: tuple | None = None) -> None:
    """What Mesh.from_pydata(positions, [], triangles) writes, from the arrays themselves:
    from_pydata goes through a Python tuple of every coordinate and index, most of the import
    of a big mesh. Coordinates are rounded to float32 as Blender stores them either way.
    `polygons` (import_plan.provoking_last): the faces as vertex lists instead. `edges`: the
    triangles' (edges, corner_edges) where known (a generated shape's, core/grid_edges.py),
    written instead of Blender finding them (calc_edges: 0.3-0.5 s of a 1M-vertex plane)."""
    if polygons is None:
        t, corner_count = len(triangles), 3 * len(triangles)
        loop_start = np.arange(0, corner_count, 3, dtype=np.uint32)
    else:
        sizes = np.array([len(f) for f in polygons], dtype=np.int64)
        t, corner_count = len(sizes), int(sizes.sum())
        loop_start = (np.cumsum(sizes) - sizes).astype(np.uint32)
    me.vertices.add(len(positions))
    me.loops.add(corner_count)
    me.polygons.add(t)
    # the "position" attribute takes the array as one copy; MeshVertex.co is set one vertex at a
    # time (0.1 s for a million vertices)
    me.attributes["position"].data.foreach_set("vector", np.ascontiguousarray(positions, dtype=np.float32).ravel())
    # as unsigned 32-bit integers, the property's own type (UNSIGNED): foreach_set then takes the
    # buffer whole; a signed array is read back one Python integer at a time (2M faces: 0.28 s
    # against 0.006 s, ~1.0 G instructions of a 1M-vertex check)
    me.polygons.foreach_set("loop_start", loop_start)
    corners = np.ascontiguousarray(triangles if polygons is None else
                                   np.concatenate([np.asarray(f) for f in polygons]) if t else [], dtype=np.int32).ravel()
    corner_vert = me.attributes.get(".corner_vert")  # Blender 4.0+; MeshLoop.vertex_index sets one at a time
    if corner_vert is not None:
        corner_vert.data.foreach_set("value", corners)
    else:
        me.loops.foreach_set("vertex_index", corners)
    if edges is not None and polygons is None:
        _set_edges(me, *edges)
        me.update()
    elif t:
        me.update(calc_edges=True)


def _set_edges(me, edges: np.ndarray, corner_edges: np.ndarray) -> None:
    me.edges.add(len(edges))
    edges = np.ascontiguousarray(edges, dtype=np.int32).ravel()
    corner_edges = np.ascontiguousarray(corner_edges, dtype=np.int32).ravel()
    edge_verts, corner_edge = me.attributes.get(".edge_verts"), me.attributes.get(".corner_edge")
    if edge_verts is not None and corner_edge is not None:  # Blender 4.0+: whole arrays
        edge_verts.data.foreach_set("value", edges)
        corner_edge.data.foreach_set("value", corner_edges)
    else:
        me.edges.foreach_set("vertices", edges)
        me.loops.foreach_set("edge_index", corner_edges)


def _split_as_the_file(me, triangles: np.ndarray) -> bool:
    """Blender splits the merged faces into exactly the file's triangles (as vertex sets)."""
    me.calc_loop_triangles()
    got = flat_faces.indices(me.loop_triangles, "vertices", len(me.loop_triangles) * 3)
    return len(got) == triangles.size and np.array_equal(
        np.unique(np.sort(got.reshape(-1, 3), axis=1), axis=0), np.unique(np.sort(triangles, axis=1), axis=0))


# triangles from which a generated shape's edges are written rather than found by Blender: below,
# calc_edges is the quicker (a 10x8 sphere's 140: 0.05 against 0.15 ms; 2,320: 0.26 against 0.20)
KNOWN_EDGES_FROM = 2048


def make_mesh(name: str, obj, mesh, matrix_world: np.ndarray, polygons: list | None = None):
    me = bpy.data.meshes.new(name)
    known = None if (polygons is not None or mesh.known_edges is None or len(mesh.triangles) < KNOWN_EDGES_FROM) \
        else mesh.known_edges.of(mesh.triangles)
    _fill_triangles(me, mesh.positions, mesh.triangles, polygons, known)
    n = len(mesh.positions)
    if polygons is not None and not _split_as_the_file(me, mesh.triangles):
        bpy.data.meshes.remove(me)
        raise UnsupportedError(f"objects[{obj.name}].mesh.inline.provoking", "triangles lacking their provoking vertex",
                               "Blender splits the quads and polygons they come from otherwise, so lit flat no Blender "
                               "face shows them as the file does (the reference renders the file; import it smooth)")
    if len(me.vertices) != n or len(me.polygons) != (len(mesh.triangles) if polygons is None else len(polygons)):
        raise UnsupportedError(f"objects[{obj.name}].mesh", f"{len(mesh.triangles)} triangles",
                               "Blender did not keep every vertex and triangle (unsupported geometry)")
    normals = np.asarray(mesh.normals, dtype=float)
    for attr_name, values in ((stored_state.ATTR_NORMAL, normals),
                              (stored_state.ATTR_NORMAL_UNIT, space_mapping.unit_normal_weights(normals, matrix_world))):
        a = me.attributes.new(attr_name, "FLOAT_VECTOR", "POINT")
        a.data.foreach_set("vector", values.astype(np.float32).ravel())
    a = me.attributes.new(stored_state.ATTR_COLOR, "FLOAT_COLOR", "POINT")
    a.data.foreach_set("color", np.ascontiguousarray(core_render.object_colors(obj, mesh, np.float32)).ravel())
    for face, channels in (mesh.vertex_materials or {}).items():  # glMaterial per vertex
        for ch, values in channels.items():
            name = stored_state.vertex_material_attribute(face, ch)
            if ch == "shininess":
                a = me.attributes.new(name, "FLOAT", "POINT")
                a.data.foreach_set("value", np.asarray(values, dtype=np.float32).ravel())
            else:
                a = me.attributes.new(name, "FLOAT_COLOR", "POINT")
                a.data.foreach_set("color", np.asarray(values, dtype=np.float32).ravel())
    me[stored_state.MESH_NORMALS_PROP] = "scene"
    me.shade_smooth()
    length = space_mapping.row_lengths(normals)
    if np.all(length > 0):  # custom normals, for display and other renderers
        # rounded to float32 as they are divided, as Blender stores them: no float64 copy first
        set_custom_normals(me, np.divide(normals, length, out=np.empty(normals.shape, np.float32), casting="same_kind"))
    return me


def set_custom_normals(me, unit: np.ndarray) -> None:
    """Per-vertex custom normals. Blender 4.5+ keeps them as given in a float "custom_normal"
    point attribute (free normals), written from the array; before, they go through
    normals_split_custom_set_from_vertices, which takes a Python list (seconds for a
    million vertices) and stores them in each corner's fan space as 16-bit integers."""
    if bpy.app.version >= (4, 5, 0):
        a = me.attributes.new("custom_normal", "FLOAT_VECTOR", "POINT")
        a.data.foreach_set("vector", np.ascontiguousarray(unit, dtype=np.float32).ravel())
    else:
        me.normals_split_custom_set_from_vertices(unit.tolist())


def set_world(scene) -> str | None:
    """The GL black world on the scene; a world that would be left without users gets a fake
    user, so saving does not lose it. Returns a note saying so, if any."""
    old, world = scene.world, black_world()
    scene.world = world
    if old is not None and old != world and old.users == 0:
        old.use_fake_user = True
        return f"world {old.name!r} replaced by {world.name!r} (kept with a fake user)"
    return None


def write(p: ImportPlan, *, normal_source: str = "gl", compile: bool = True) -> ImportResult:
    """Write a validated import (import_plan.plan); on any failure the file is left as it was."""
    scene, s, coll = p.scene, p.gl_scene, p.collection
    t0 = time.perf_counter()
    with rollback.restored_on_error(scene):
        if p.write_light_model:
            stored_state.write_scene(scene, s)
            stored_state.write_method(scene, p.method)
        else:
            stored_state.ensure_scene(scene)  # the values the rig's drivers read
        notes = list(p.notes)
        if p.set_world:
            note = set_world(scene)
            if note:
                notes.append(note)
        camera = make_camera(coll, p.placement, p.camera_params)
        if p.set_camera:
            scene.camera = camera
        if p.options.set_resolution:
            set_resolution(scene, p.camera_params)
        res = ImportResult(scene, camera, placement=p.placement, camera_params=p.camera_params,
                           remapped=dict(p.remapped), notes=notes)
        for planned in p.lights:
            res.lights.append(make_light(coll, planned, camera))
        placements = [make_light(coll, planned, camera, placement=True) for planned in p.placements]
        res.placements = placements
        for name in dict.fromkeys(o.material for o in s.objects):
            mat = bpy.data.materials.new(name if name != "default" else "GL default")
            stored_state.node_tree(mat).nodes.clear()  # a new material's Principled BSDF is ours, not a user's
            stored_state.write_material(mat, s.material_pair(name))
            res.materials[name] = mat
        for planned in p.objects:
            obj = planned.source
            me = make_mesh(obj.name, obj, planned.mesh, planned.matrix_world, planned.polygons)
            me.materials.append(res.materials[obj.material])
            bobj = bpy.data.objects.new(obj.name, me)
            coll.objects.link(bobj)
            _set_matrix(bobj, planned.matrix_world)
            bobj[stored_state.GL_TAG] = "object"
            for name, value in planned.draw_state.items():
                if name.endswith("_placement"):
                    bobj[name] = placements[value]
                else:
                    stored_state.write_object_value(bobj, name, value)
            res.objects.append(bobj)
        res.seconds["build"] = time.perf_counter() - t0
        if compile:
            res.compile = compiler.compile_scene(scene, method=p.method, normal_source=normal_source)
            res.seconds["compile"] = res.compile.seconds
    return res


def build_scene(s: Scene, scene=None, *, method: str | None = None, normal_source: str = "gl",
                compile: bool = True, options: ImportOptions = ImportOptions()) -> ImportResult:
    """Populate `scene` (default: the context scene) from the GL scene, compiled by `method`
    (default: GL's own, per vertex with the scene's shade model; "pixel" on request). The
    default options make an empty file render the scene file exactly: its camera, world,
    resolution and light model; a GL light index already in use is refused."""
    scene = scene or bpy.context.scene
    return write(import_plan.plan(s, scene, options, method), normal_source=normal_source, compile=compile)
