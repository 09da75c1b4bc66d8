"""An import worked out and validated before anything is written (importer.write does the writing).

A scene file imported into a file that already holds the user's work must either land whole or
leave the file as it was. So everything that can be refused is refused here, reading Blender
data only: the scene file's meshes and transforms, where its camera and lights go, the GL
light indices against the GL lights already in the file, the file's own GL state that the
compile after the import will read (its GL lights, GL materials, per-vertex modifier slots),
and the collection the objects go into.

What an import may change besides adding objects is in ImportOptions. Its defaults are the
headless checker's: an empty file made to render the scene file exactly (its camera, world and
resolution, the file's GL light model). File ▸ Import passes the user's choices
(editing/operators.py), which by default leave the user's camera, world and render settings alone.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from ...core import state as st
from ...core.draw_state import DrawState
from ...core.meshes import Mesh
from ...core.scene import Scene, SceneLight, SceneObject
from .. import stored_state
from ..nodegen import compiler
from . import draw_state_io, space_mapping
from .space_mapping import UnsupportedError

LIGHT_MODEL_CHOICES = ("FILE", "KEEP", "AUTO")
CLASH_CHOICES = ("REFUSE", "REMAP")


class ImportRefused(st.GLStateError):
    """The scene file cannot go into this Blender file as asked; nothing was written."""


@dataclass(frozen=True)
class ImportOptions:
    collection: object = None     # where the new objects go; None = the scene's master collection
    set_camera: bool = True       # the imported camera becomes scene.camera (it does anyway when there is none)
    set_resolution: bool = True   # render resolution, percentage and pixel aspect from the viewport
    set_world: bool = True        # the scene's world becomes "GL black" (it does anyway when there is none)
    # the file's light model, global GL state and lighting method: FILE = written; KEEP = the
    # scene's own kept; AUTO = written unless the scene holds GL state already
    light_model: str = "FILE"
    # a scene-file light whose GL_LIGHTi is taken: REFUSE the import, or REMAP it to the next free index
    light_clash: str = "REFUSE"


@dataclass
class PlannedLight:
    light: st.Light  # with its final index
    source: SceneLight
    placement: space_mapping.LightPlacement


@dataclass
class PlannedObject:
    source: SceneObject
    mesh: Mesh
    matrix_world: np.ndarray
    draw_state: dict = field(default_factory=dict)  # the object's own draw-state properties
    # flat with triangles lacking their provoking vertex: every face, in order, as vertex lists
    # (the file's triangles, and those groups merged back into the quad or polygon they split)
    polygons: list | None = None


@dataclass
class ImportPlan:
    gl_scene: Scene
    scene: object
    options: ImportOptions
    collection: object
    method: str
    write_light_model: bool
    set_camera: bool
    set_world: bool
    placement: space_mapping.Placement
    camera_params: space_mapping.CameraParams
    lights: list[PlannedLight] = field(default_factory=list)
    placements: list[PlannedLight] = field(default_factory=list)  # of lights re-specified between draws
    objects: list[PlannedObject] = field(default_factory=list)
    remapped: dict[int, int] = field(default_factory=dict)  # the file's GL_LIGHTi -> the index it gets
    notes: list[str] = field(default_factory=list)  # what the import leaves as it was, for the report


def _object_states(s: Scene, final: dict, method: str, extra, pl,
                   base: DrawState | None = None) -> tuple[list[dict], list[PlannedLight]]:
    """Each object's draw-state properties (draw_state_io.py; against `base`, the state the
    Blender scene will give every object) and the light placements they point at (a
    gl_light<i>_placement value is an index into that list; draws seeing one light alike share a
    placement). Every method builds every per-draw state (per pixel: pixel_variants.PixelVariant)."""
    out, placements, known = [], [], {}
    for i, obj in enumerate(s.objects):
        props = draw_state_io.object_props(s, i, obj, lambda k: final.get(k, k), extra, base)
        for name, value in list(props.items()):
            if not name.endswith("_placement"):
                continue
            path, sl = value
            key = draw_state_io.placement_key(sl)
            if key not in known:
                known[key] = len(placements)
                placements.append(PlannedLight(dataclasses.replace(sl.light, index=final[sl.light.index]), sl,
                                               space_mapping.light_placement(s, pl, sl, path)))
            props[name] = known[key]
        if method == "pixel":  # per pixel there is no shade model to keep, as for the scene's
            props.pop("gl_shade_model", None)
        out.append(props)
    return out, placements


def _check_triangles(path: str, mesh: Mesh) -> None:
    t = mesh.triangles
    if len(t):
        bad = (t[:, 0] == t[:, 1]) | (t[:, 1] == t[:, 2]) | (t[:, 0] == t[:, 2])
        if bad.any():
            k = int(np.flatnonzero(bad)[0])
            raise UnsupportedError(f"{path}.mesh.triangles[{k}]", [int(v) for v in t[k]],
                                   "a triangle repeating a vertex cannot be a Blender face (unsupported geometry)")


def provoking_last(path: str, mesh: Mesh, flat: bool) -> tuple[Mesh, list | None]:
    """(the mesh with each triangle turned, cyclically so its winding is kept, to end with its
    provoking vertex (Mesh.provoking), the corner Blender's flat tree shows of a triangle;
    polygons or None). A triangle whose provoking vertex v it lacks (the exporter's split of a
    bent quad or a concave polygon) has no Blender triangle that shows it: drawn flat, the run of
    consecutive triangles provoked by v around it is merged back into the face it split, a quad
    ending with v (GL_QUADS' fourth corner) or a polygon starting with v (GL_POLYGON's first),
    which Blender splits again (importer.make_mesh checks it splits it into those very
    triangles). A run whose outline is not one simple loop through v is refused by
    `path`.provoking[t]. Smooth, the field plays no part."""
    if mesh.provoking is None:
        return mesh, None
    tris, prov = mesh.triangles, mesh.provoking
    at = tris == prov[:, None]
    missing = ~at.any(axis=1)
    k = np.where(missing, 2, np.argmax(at, axis=1))  # the provoking corner's place: 0, 1 or 2
    turn = (np.arange(3)[None, :] + k[:, None] + 1) % 3
    turned = dataclasses.replace(mesh, triangles=np.take_along_axis(tris, turn, axis=1), provoking=None)
    if not flat or not missing.any():
        return turned, None
    polygons, t, n = [], 0, len(tris)
    while t < n:
        end = t + 1
        while end < n and prov[end] == prov[t]:
            end += 1
        if not missing[t:end].any():
            polygons.extend(turned.triangles[t:end].tolist())
        else:
            polygons.append(_outline(path, tris[t:end], int(prov[t]), t + int(np.argmax(missing[t:end]))))
        t = end
    return turned, polygons


def _outline(path: str, tris: np.ndarray, v: int, first_missing: int) -> list[int]:
    """The corners of the face the triangles split, in their winding: the boundary edges (those
    used once) chained into one loop, turned so that v is last of a quad or first of a polygon."""
    def refuse(why):
        raise UnsupportedError(f"{path}.provoking[{first_missing}]", v,
                               f"not a corner of its triangle, and {why}: a Blender triangle lit flat shows one of "
                               "its own corners, so the import cannot show this vertex's colour (the reference "
                               "renders the file; import it smooth)")
    edges = {}
    for a, b, c in tris.tolist():
        for e in ((a, b), (b, c), (c, a)):
            edges[e] = edges.get(e, 0) + 1
    boundary = {a: b for (a, b) in edges if (b, a) not in edges}
    if len(boundary) != len([e for e in edges if (e[1], e[0]) not in edges]) or v not in boundary:
        refuse("its run of triangles provoked by the same vertex does not outline one face through it")
    loop = [v]
    while len(loop) <= len(boundary):
        nxt = boundary[loop[-1]]
        if nxt == v:
            break
        loop.append(nxt)
    if len(loop) != len(boundary) or len(loop) != len(tris) + 2:
        refuse("its run of triangles provoked by the same vertex is not one simple face")
    return loop[1:] + [v] if len(loop) == 4 else loop


def has_gl_state(scene) -> bool:
    """The scene holds GL state of its own (set up by an import, the panels or Apply)."""
    return scene.get(stored_state.GL_TAG) == "scene" or "gl_method" in scene or any(
        name in scene for name in stored_state.SCENE_PROPS)


def _light_model_differences(scene, s: Scene) -> list[str]:
    """The scene values (stored_state.SCENE_PROPS) in which the file's top level differs from the scene."""
    lm, cm = s.light_model, s.color_material
    wanted = {"gl_lighting": s.lighting, "gl_ambient": tuple(lm.ambient), "gl_local_viewer": lm.local_viewer,
              "gl_two_side": lm.two_side, "gl_color_control": lm.color_control, "gl_normal_mode": s.normal_mode,
              "gl_shade_model": s.shade_model, "gl_color_material": cm.enabled}
    if cm.enabled:
        wanted.update(gl_color_material_face=cm.face, gl_color_material_mode=cm.mode)
    return [name for name, value in wanted.items() if _plain(stored_state.read_scene_value(scene, name)) != value]


def _plain(v):
    return tuple(v) if hasattr(v, "__len__") and not isinstance(v, str) else v


def _scene_base(scene, s: Scene) -> DrawState:
    """The state the Blender scene gives an object without draw state of its own, when an import
    keeps the scene's light model: its glLightModel, lighting, shade model, normal mode and
    colour material; the file's lights (imported as the scene's), front face and culling."""
    r = {name: _plain(stored_state.read_scene_value(scene, name)) for name in stored_state.SCENE_PROPS}
    return dataclasses.replace(
        s.base_state(), lighting=r["gl_lighting"], shade_model=r["gl_shade_model"], normal_mode=r["gl_normal_mode"],
        light_model=st.LightModel(r["gl_ambient"], r["gl_local_viewer"], r["gl_two_side"], r["gl_color_control"]),
        color_material=st.ColorMaterial(r["gl_color_material"], r["gl_color_material_face"],
                                        r["gl_color_material_mode"]))


def _check_scene_compiles(scene, method: str) -> list:
    """What compile_scene will read of the user's GL state, read now, so that it cannot fail
    after the import has written: the scene's settings, its GL lights (valid, unique indices),
    its GL materials' shininess. (A user's own modifier named like ours is no obstacle: ours is
    known by its tree.) Returns the GL lights."""
    stored_state.read_scene(scene)
    lights = stored_state.scene_lights(scene)
    for mat in compiler.scene_materials(scene):
        for face in stored_state.FACES:
            stored_state.material_shininess(mat, face)
    return lights


def _indices(s: Scene, existing: list, clash: str, extra=()) -> dict[int, int]:
    """The file's GL_LIGHTi -> the index it is imported as (GL 2.1 §2.14.1: one light per index);
    `extra`: (path, light) of lights only some draws have (draw_state_io.extra_lights)."""
    taken = {l.index: l.obj.name for l in existing}
    wanted = [(f"lights[{i}]", sl.light.index) for i, sl in enumerate(s.lights)]
    wanted += [(path, sl.light.index) for path, sl in extra]
    final: dict[int, int] = {}
    occupied = set(taken) | {index for _p, index in wanted}
    for where, index in wanted:
        if index not in taken:
            final[index] = index
            continue
        i = where  # the path of the light whose index is taken
        if clash == "REFUSE":
            raise ImportRefused(f"{where}.index" if where.startswith("lights[") else where, index,
                                f"GL_LIGHT{index} is already {taken[index]!r} in this file; each GL light index may "
                                "appear once (import with Light Index Clash: Next Free Index to remap it)")
        new = next(k for k in range(len(occupied) + 1) if k not in occupied)
        if new >= st.MAX_GL_LIGHTS and not s.beyond_gl:
            raise ImportRefused(f"{i}.index" if i.startswith("lights[") else i, index,
                                f"GL_LIGHT{index} is already {taken[index]!r} in this file and GL has lights "
                                f"0..{st.MAX_GL_LIGHTS - 1}, all in use: no free index to remap it to")
        occupied.add(new)
        final[index] = new
    return final


def plan(s: Scene, scene, options: ImportOptions = ImportOptions(), method: str | None = None) -> ImportPlan:
    """Validate the import of `s` into `scene` and work out every value it writes; writes nothing.
    Refusals are GLStateErrors naming the field, the value and the rule."""
    if options.light_model not in LIGHT_MODEL_CHOICES:
        raise ImportRefused("light_model", options.light_model, f"must be one of {', '.join(LIGHT_MODEL_CHOICES)}")
    if options.light_clash not in CLASH_CHOICES:
        raise ImportRefused("light_clash", options.light_clash, f"must be one of {', '.join(CLASH_CHOICES)}")
    collection = options.collection if options.collection is not None else scene.collection
    if collection.library is not None or getattr(collection, "override_library", None) is not None:
        raise ImportRefused("collection", collection.name, "is linked from another file: objects cannot be added "
                                                           "to it; make another collection active")
    if collection != scene.collection and collection not in scene.collection.children_recursive:
        raise ImportRefused("collection", collection.name, f"is not in scene {scene.name!r}")

    objects = []
    pl = space_mapping.placement(s)
    for i, obj in enumerate(s.objects):
        flat = method == "flat" or (method is None and s.draw_state(obj).shade_model == "flat")
        mesh, polygons = provoking_last(f"objects[{i}].mesh.inline", obj.mesh(), flat)
        _check_triangles(f"objects[{i}]", mesh)
        objects.append(PlannedObject(obj, mesh, space_mapping.object_matrix(s, pl, obj), polygons=polygons))
    cp = space_mapping.camera_params(s)
    placements = [space_mapping.light_placement(s, pl, sl) for sl in s.lights]

    write_model = options.light_model == "FILE" or (options.light_model == "AUTO" and not has_gl_state(scene))
    if write_model:
        method = method or s.shade_model
        st.check_choice("method", method, ("smooth", "flat", "pixel"))
    else:
        method = method or stored_state.scene_method(scene)
    existing = _check_scene_compiles(scene, method)
    extra = draw_state_io.extra_lights(s)
    final = _indices(s, existing, options.light_clash, extra)
    # the objects are drawn as in their file whoever's light model the scene keeps: where the
    # file's differs from the scene's, each object carries the file's as its own draw state
    differ = _light_model_differences(scene, s) if has_gl_state(scene) else []
    states, light_placements = _object_states(s, final, method, extra, pl,
                                              None if write_model else _scene_base(scene, s))
    placements += [space_mapping.light_placement(s, pl, sl, path) for path, sl in extra]

    p = ImportPlan(s, scene, options, collection, method, write_model,
                   set_camera=options.set_camera or scene.camera is None,
                   set_world=options.set_world or scene.world is None, placement=pl, camera_params=cp,
                   objects=objects)
    for planned, props in zip(p.objects, states):
        planned.draw_state = props
    for sl, lp in zip(list(s.lights) + [sl for _path, sl in extra], placements):
        p.lights.append(PlannedLight(dataclasses.replace(sl.light, index=final[sl.light.index]), sl, lp))
    p.placements = light_placements
    p.remapped = {old: new for old, new in final.items() if old != new}
    if differ and not write_model:
        p.notes.append(f"kept this scene's GL light model; the file's differs in {', '.join(differ)}: its "
                       f"{len(s.objects)} object(s) carry the file's as their own draw state, so they are drawn "
                       "as in the file")
    elif differ:
        mats = set(compiler.scene_materials(scene))
        others = [o for o in scene.objects if o.type == "MESH" and any(sl.material in mats for sl in o.material_slots)]
        if others:
            p.notes.append(f"replaced this scene's GL light model with the file's (they differ in {', '.join(differ)}): "
                           f"the {len(others)} GL object(s) already in the scene are drawn with the file's (Light "
                           "Model: Unless Set or Keep Scene's keeps theirs)")
    if not p.set_camera:
        p.notes.append(f"kept the active camera {scene.camera.name!r}")
    if not options.set_resolution:
        r = scene.render
        if (r.resolution_x, r.resolution_y) != tuple(cp.resolution):
            p.notes.append(f"kept the render resolution {r.resolution_x}x{r.resolution_y} (the file's viewport is "
                           f"{cp.resolution[0]}x{cp.resolution[1]})")
    if not p.set_world:
        p.notes.append(f"kept the world {scene.world.name!r}")
    return p
