"""Read GL state back from a Blender scene: Blender → a gl_lighting Scene (addon/core/scene.py).

The inverse of importer, for scenes authored in the panels as well as imported ones:

- Camera → viewport, projection and view. The projection is Blender's own viewplane
  (BKE_camera_params_compute_viewplane: sensor fit, lens, shifts, pixel aspect, clipping) as
  glFrustum / glOrtho parameters; the view is the inverse of the GL eye's frame (the camera,
  scale removed, moved forward by its `gl_eye_offset`), written as a matrix step.
- Meshes → inline meshes, triangulated in GL order: Blender's loop triangles (the ones Cycles
  renders; faces keep their winding, so a counter-clockwise face is a GL front face); an
  object lit flat has each face as a fan ending with GL's provoking vertex of GL_QUADS /
  GL_POLYGON instead, or, where that fan is not the face (non-planar, concave), Blender's own
  triangles of the face with the face's provoking vertex in the mesh's `provoking` field
  (flat_faces.py). A mesh
  that came from a scene file (mesh["gl_normals"] = "scene") keeps one GL vertex per Blender
  vertex and its exact GL normals (attribute gl_normal); any other mesh gets one GL vertex per
  distinct (vertex, corner normal) pair, with Blender's corner normals, which is what Apply
  gave its trees. An object with several GL materials becomes one scene object per material.
  The modelling transform is the object's world matrix.
- GL light objects → lights with their placement: a light parented to the scene camera is
  specified in eye space (it rides with the eye, as the Red Book's Example 5-7); any other in
  world space. Position = the world location (w = 1) or the object's +Z axis (w = 0); spot
  direction = the object's rotation of gl_spot_direction.
- GL materials → materials (front and back); the scene's light model, GL_LIGHTING, the normal
  mode, the shade model and the clear colour from the scene's custom properties.

What cannot be exported is refused with the field and the reason (no camera, a mirrored
camera, a GL material on a non-mesh); what is left out (objects without a GL material,
hidden objects) is listed in ExportResult.warnings.
"""
from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass, field

import bpy
import numpy as np

from ...core import state as st
from ...core.scene import Scene, SceneLight, SceneObject
from .. import stored_state
from ...core import transforms
from . import draw_state_io, flat_faces, space_mapping
from .space_mapping import UnsupportedError


@dataclass
class ExportResult:
    scene: Scene
    warnings: list = field(default_factory=list)
    objects: dict = field(default_factory=dict)  # scene object name -> (Blender object name, material name)
    materials: dict = field(default_factory=dict)  # scene material name -> Blender material name


def _m(matrix) -> np.ndarray:
    return np.array([list(row) for row in matrix], dtype=np.float64)


def _rotation(m3: np.ndarray) -> np.ndarray:
    """The nearest rotation (polar decomposition): scale and float32 round-off removed, so the
    view is rigid to float64 precision."""
    u, _, vt = np.linalg.svd(m3)
    r = u @ vt
    if np.linalg.det(r) < 0:
        raise UnsupportedError("camera.matrix_world", "mirrored", "a mirrored camera has no GL view (unsupported)")
    return r


def eye_matrix(scene) -> np.ndarray:
    """World-from-eye of the GL eye: the camera without scale, moved forward by gl_eye_offset."""
    cam = scene.camera
    m = _m(cam.matrix_world)
    out = np.eye(4)
    out[:3, :3] = _rotation(m[:3, :3])
    out[:3, 3] = m[:3, 3]
    return out @ _camera_from_eye(cam)


def _camera_from_eye(cam) -> np.ndarray:
    """camera_from_eye: the GL eye frame in the camera's, gl_eye_offset in front of it, or (a general
    projection, space_mapping.projection_camera) at gl_eye_position with +Z along gl_eye_axis
    (its x and y axes are free: lighting only sees the origin and +Z, and the projection
    written takes the same frame, so the image is the camera's)."""
    frame = stored_state.read_eye_frame(cam)
    out = np.eye(4)
    if frame is None:
        out[2, 3] = -(stored_state.read_eye_offset(cam) if cam.data.type == "ORTHO" else 0.0)
        return out
    pos, axis = frame
    out[:3, :3] = space_mapping.frame_with_z(np.array(axis, dtype=np.float64))
    out[:3, 3] = pos
    return out


def projection(scene) -> tuple[tuple[int, int], dict]:
    """(viewport, projection) from the camera, following BKE_camera_params_compute_viewplane."""
    cam = scene.camera.data
    r = scene.render
    w = max(1, round(r.resolution_x * r.resolution_percentage / 100))
    h = max(1, round(r.resolution_y * r.resolution_percentage / 100))
    xasp, yasp = float(r.pixel_aspect_x), float(r.pixel_aspect_y)
    ycor = yasp / xasp
    fit = cam.sensor_fit
    sensor = float(cam.sensor_height) if fit == "VERTICAL" else float(cam.sensor_width)
    if fit == "AUTO":
        fit = "HORIZONTAL" if xasp * w >= yasp * h else "VERTICAL"
    viewfac = w if fit == "HORIZONTAL" else ycor * h
    ortho = cam.type == "ORTHO"
    if cam.type not in ("ORTHO", "PERSP"):
        raise UnsupportedError("camera.type", cam.type, "GL projections are perspective or orthographic "
                                                        "(panoramic cameras are unsupported)")
    near, far = float(cam.clip_start), float(cam.clip_end)
    pixsize = (float(cam.ortho_scale) if ortho else sensor * near / float(cam.lens)) / viewfac
    dx, dy = float(cam.shift_x) * viewfac, float(cam.shift_y) * viewfac
    left, right = (-0.5 * w + dx) * pixsize, (0.5 * w + dx) * pixsize
    bottom, top = (-0.5 * ycor * h + dy) * pixsize, (0.5 * ycor * h + dy) * pixsize
    if stored_state.read_eye_frame(scene.camera) is not None:  # the camera's own box, seen from the GL eye
        own = (transforms.ortho if ortho else transforms.frustum)(left, right, bottom, top, near, far)
        rows = stored_state.read_clip_rows(scene.camera)
        if rows is not None:  # oblique near/far planes: P's own z row, scaled as the box's w row
            z, w_row = (np.array(r, dtype=np.float64) for r in rows)
            own[2] = z * (np.dot(own[3], w_row) / np.dot(w_row, w_row))
        shear = space_mapping.shear_matrix(stored_state.read_shear(scene.camera))  # a skew: after the box
        return (w, h), {"matrix": (own @ shear @ _camera_from_eye(scene.camera)).tolist()}
    if ortho:
        offset = stored_state.read_eye_offset(scene.camera)
        return (w, h), {"ortho": [left, right, bottom, top, near - offset, far - offset]}
    return (w, h), {"frustum": [left, right, bottom, top, near, far]}


def _light(scene, obj, world_from_eye: np.ndarray) -> SceneLight:
    r = {name: stored_state.read_light_value(obj, name) for name in stored_state.LIGHT_PROPS}  # validated
    m = _m(obj.matrix_world)
    rot = _rotation(m[:3, :3]) if abs(np.linalg.det(m[:3, :3])) > 0 else np.eye(3)
    d = np.array(r["gl_spot_direction"], dtype=np.float64)
    length = np.linalg.norm(d)
    spot = rot @ (d / length) if length > 0 else np.zeros(3)
    if r["gl_directional"]:
        pos = np.append(rot[:, 2], 0.0)
    else:
        pos = np.append(m[:3, 3], 1.0)
    where = "world"
    if scene.camera is not None and obj.parent == scene.camera:
        where = "eye"  # GL_POSITION set under an identity modelview: it rides with the eye
        eye_from_world = np.linalg.inv(world_from_eye)
        pos = eye_from_world @ pos
        spot = eye_from_world[:3, :3] @ spot
    light = st.Light(index=r["gl_index"], enabled=r["gl_enabled"], ambient=r["gl_ambient"], diffuse=r["gl_diffuse"],
                     specular=r["gl_specular"], position=tuple(float(v) for v in pos),
                     spot_direction=tuple(float(v) for v in spot), spot_exponent=r["gl_spot_exponent"],
                     spot_cutoff=r["gl_spot_cutoff"], constant_attenuation=r["gl_constant_attenuation"],
                     linear_attenuation=r["gl_linear_attenuation"],
                     quadratic_attenuation=r["gl_quadratic_attenuation"])
    return SceneLight(light, where, [])


def _vectors(collection, attr: str, n: int, width: int) -> np.ndarray:
    out = np.empty(n * width, dtype=np.float32)
    collection.foreach_get(attr, out)
    return out.reshape(n, width).astype(np.float64)


def _mesh_parts(obj, depsgraph, flat: bool = False) -> list[tuple[int, dict]]:
    """[(material slot index, inline mesh spec)] of an object, triangulated in GL order: as Blender
    renders it (its loop triangles), or, flat, each face as a fan whose triangles all end with
    GL's provoking vertex of the face, or as its loop triangles given that vertex (flat_faces.py)."""
    me_orig = obj.data
    exact = me_orig.get(stored_state.MESH_NORMALS_PROP) == "scene"
    ev = obj.evaluated_get(depsgraph)
    me = ev.to_mesh()
    try:
        pos = _vectors(me.vertices, "co", len(me.vertices), 3)
        loop_vert = flat_faces.indices(me.loops, "vertex_index", len(me.loops))
        prov_l = None  # flat: each triangle's provoking loop (flat_faces.provoking_fans)
        unsheared = me.attributes.get(stored_state.ATTR_POSITION)  # a skewed projection's: the vertices GL was given
        if unsheared is not None and unsheared.domain == "POINT" and unsheared.data_type == "FLOAT_VECTOR":
            pos = _vectors(unsheared.data, "vector", len(me.vertices), 3)
        if flat:
            tri_l, mat_index, prov_l = flat_faces.provoking_fans(me, pos, loop_vert)
            tri_v = loop_vert[tri_l]
        else:
            me.calc_loop_triangles()
            nt = len(me.loop_triangles)
            tri_v, tri_l, mat_index = (flat_faces.indices(me.loop_triangles, name, nt * k)
                                       for name, k in (("vertices", 3), ("loops", 3), ("material_index", 1)))
            tri_v, tri_l = tri_v.reshape(-1, 3), tri_l.reshape(-1, 3)
        colour_attr = me.attributes.get(stored_state.ATTR_COLOR_GIVEN) or me.attributes.get(stored_state.ATTR_COLOR)
        colours = None
        if colour_attr is not None and colour_attr.domain == "POINT":
            colours = _vectors(colour_attr.data, "color", len(me.vertices), 4)
        per_vertex = {}  # glMaterial per vertex: (face, channel) -> values per Blender vertex
        for face in stored_state.FACES:
            for ch in stored_state.VERTEX_MATERIAL_CHANNELS:
                a = me.attributes.get(stored_state.vertex_material_attribute(face, ch))
                if a is not None and a.domain == "POINT":
                    shin = ch == "shininess"
                    per_vertex[(face, ch)] = _vectors(a.data, "value" if shin else "color", len(me.vertices),
                                                      1 if shin else 4)
        normal_attr = me.attributes.get(stored_state.ATTR_NORMAL)
        if exact and normal_attr is not None and normal_attr.domain == "POINT":
            normals = _vectors(normal_attr.data, "vector", len(me.vertices), 3)
            vert_of = None
            prov_v = None if prov_l is None else loop_vert[prov_l]
        else:
            # the normals the trees read: Apply's gl_normal as the modifiers before ours left it
            # (interpolated over a subdivision or a bevel), else Blender's own corner normals
            if normal_attr is not None and normal_attr.domain == "CORNER":
                corner = _vectors(normal_attr.data, "vector", len(me.loops), 3)
            elif normal_attr is not None and normal_attr.domain == "POINT":
                corner = _vectors(normal_attr.data, "vector", len(me.vertices), 3)[loop_vert]
            else:
                corner = _vectors(me.corner_normals, "vector", len(me.loops), 3)
            # one GL vertex per distinct (vertex, normal), in order of first use by the triangles
            # (a provoking corner is a corner of one of its face's triangles: no vertex of its own)
            used_l = tri_l.ravel() if prov_l is None else np.concatenate([tri_l.ravel(), prov_l])
            keys = np.concatenate([loop_vert[:, None].astype(np.float64), corner], axis=1)[used_l]
            _, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
            order = np.argsort(first)
            rank = np.empty_like(order)
            rank[order] = np.arange(len(order))
            gl_index = rank[inverse.ravel()]
            prov_v = None if prov_l is None else gl_index[tri_l.size:]
            gl_index = gl_index[:tri_l.size]
            corners = used_l[first[order]]
            vert_of = loop_vert[corners]
            normals = corner[corners]
            pos = pos[vert_of]
            if colours is not None:
                colours = colours[vert_of]
            per_vertex = {k: v[vert_of] for k, v in per_vertex.items()}
            tri_v = gl_index.reshape(-1, 3)
        parts = []
        for slot in sorted(set(mat_index.tolist())):
            tris = tri_v[mat_index == slot]
            prov = None if prov_v is None else prov_v[mat_index == slot]
            used = np.unique(tris)
            remap = np.full(len(pos), -1, dtype=np.int64)
            remap[used] = np.arange(len(used))
            spec = {"positions": pos[used].tolist(), "normals": normals[used].tolist(),
                    "triangles": remap[tris].tolist()}
            if prov is not None and (prov != tris[:, 2]).any():  # a triangle lacking its face's corner
                spec["provoking"] = remap[prov].tolist()
            if colours is not None:
                spec["colors"] = colours[used].tolist()
            for (face, ch), values in per_vertex.items():
                v = values[used]
                spec.setdefault("materials", {}).setdefault(face, {})[ch] = (
                    v[:, 0].tolist() if ch == "shininess" else v.tolist())
            parts.append((slot, spec))
        return parts
    finally:
        ev.to_mesh_clear()


@contextmanager
def render_settings(scene):
    """The modifier stacks as Cycles renders them, for the duration: each modifier shown as it
    is in renders, subdivision at its render level (Simplify's cap included). A default
    Subdivision Surface shows level 1 in the viewport and renders level 2, and the GL state
    checked must be the one rendered. Everything is put back afterwards."""
    saved = []
    cap = scene.render.simplify_subdivision_render if scene.render.use_simplify else None
    try:
        for obj in scene.objects:
            for mod in getattr(obj, "modifiers", ()):
                values = {"show_viewport": mod.show_render}
                if mod.type in ("SUBSURF", "MULTIRES"):
                    values["levels"] = mod.render_levels if cap is None else min(mod.render_levels, cap)
                old = {k: getattr(mod, k) for k in values}
                if old != values:
                    saved.append((mod, old))
                    for k, v in values.items():
                        setattr(mod, k, v)
        yield
    finally:
        for mod, old in reversed(saved):
            for k, v in old.items():
                setattr(mod, k, v)


def flat_objects(scene, method: str | None = None) -> set:
    """Names of the objects lit flat when `scene` is compiled by `method` (None: its own), as
    nodegen's draw keys decide: per pixel none; with per-object draw state each object's own
    glShadeModel (else the scene's); otherwise every object when the method is flat."""
    from ..nodegen import compiler, draw_keys

    method = method or stored_state.scene_method(scene)
    objects = compiler.scene_mesh_objects(scene)
    if method == "pixel":
        return set()
    if any(draw_keys.has_overrides(o) for o in objects):
        settings = stored_state.read_scene(scene)
        shade = stored_state.read_scene_value(scene, "gl_shade_model")
        return {o.name for o in objects if stored_state.object_draw(o, settings, shade).shade_model == "flat"}
    return {o.name for o in objects} if method == "flat" else set()


def export_scene(scene=None, depsgraph=None, method: str | None = None) -> ExportResult:
    """`method`: the method the scene is compiled by (None: its own, stored_state.scene_method);
    the faces of objects lit flat by it are written through their provoking vertex (flat_faces)."""
    scene = scene or bpy.context.scene
    if scene.camera is None or scene.camera.type != "CAMERA":
        raise UnsupportedError("scene.camera", None if scene.camera is None else scene.camera.name,
                               "a GL frame needs a camera (the projection and the view come from it)")
    (depsgraph or bpy.context.evaluated_depsgraph_get()).update()  # world matrices of parented objects
    viewport, proj = projection(scene)
    world_from_eye = eye_matrix(scene)
    s = Scene(viewport=viewport, projection=proj, view=[{"matrix": np.linalg.inv(world_from_eye).tolist()}])
    settings = stored_state.read_scene(scene)
    s.lighting = settings.lighting
    s.light_model = st.LightModel(ambient=stored_state.read_scene_value(scene, "gl_ambient"),
                                  local_viewer=settings.local_viewer, two_side=settings.two_side,
                                  color_control="separate_specular" if settings.separate_specular else "single")
    s.normal_mode = settings.normal_mode
    s.color_material = settings.color_material
    s.shade_model = st.check_choice("scene.gl_shade_model", stored_state.read_scene_value(scene, "gl_shade_model"),
                                    st.SHADE_MODELS)
    s.clear_color = stored_state.read_scene_value(scene, "gl_clear_color")
    res = ExportResult(s)
    s.lights = [_light(scene, l.obj, world_from_eye) for l in stored_state.scene_lights(scene)]
    s.beyond_gl = any(sl.light.index >= st.MAX_GL_LIGHTS for sl in s.lights) or len(s.lights) > st.MAX_GL_LIGHTS
    s.lights.sort(key=lambda sl: sl.light.index)
    names = {}
    flat = flat_objects(scene, method)
    with render_settings(scene):  # the meshes as Cycles renders them
        graph = depsgraph or bpy.context.evaluated_depsgraph_get()
        graph.update()
        for obj in scene.objects:
            slots = [sl.material for sl in getattr(obj, "material_slots", ())]
            gl_slots = [i for i, m in enumerate(slots) if stored_state.is_gl_material(m)]
            if not gl_slots:
                if obj.type == "MESH":
                    res.warnings.append(f"objects[{obj.name!r}]: no GL material, left out")
                continue
            if obj.type != "MESH":
                raise UnsupportedError(f"objects[{obj.name!r}].type", obj.type, "GL lighting needs mesh normals: only "
                                                                                   "mesh objects can be exported")
            if obj.hide_render or not obj.visible_get():
                res.warnings.append(f"objects[{obj.name!r}]: hidden, left out")
                continue
            stored_state.check_mesh_attributes(obj)
            matrix = _m(obj.matrix_world)
            for slot, spec in _mesh_parts(obj, graph, obj.name in flat):
                mat = slots[slot] if slot < len(slots) else None
                if not stored_state.is_gl_material(mat):
                    res.warnings.append(f"objects[{obj.name!r}]: faces with material slot {slot} have no GL material, "
                                        "left out")
                    continue
                name = "default" if mat.name == "GL default" else mat.name
                if name not in s.materials:
                    s.materials[name] = stored_state.read_material(mat)
                    res.materials[name] = mat.name
                    names[mat.name] = name
                oname = obj.name if len(gl_slots) == 1 else f"{obj.name}.{mat.name}"
                colour = (1.0, 1.0, 1.0, 1.0)
                cols = spec.get("colors")
                if cols is not None and np.all(np.asarray(cols) == np.asarray(cols)[0]):
                    colour = tuple(float(c) for c in cols[0])
                    del spec["colors"]
                placed = {i: _light(scene, l.obj, world_from_eye)
                          for i, l in stored_state.object_placements(obj).items()}
                state = draw_state_io.override(stored_state.read_object_state(obj), settings.color_material,
                                               {sl.light.index for sl in s.lights}, placed)
                s.objects.append(SceneObject(oname, {"inline": spec}, name, [{"matrix": matrix.tolist()}], colour,
                                             state))
                res.objects[oname] = (obj.name, mat.name)
    s.states = draw_state_io.name_states(s.objects)
    s.description = f"exported from Blender scene {scene.name!r}"
    return res


def export_to_dict(scene=None) -> dict:
    from ...core.scene import scene_from_dict, scene_to_dict

    d = scene_to_dict(export_scene(scene).scene)
    scene_from_dict(d)  # everything exported is a valid scene file
    return d

