"""Render a scene with the reference: light every vertex as GL does, rasterise, shade.

Methods:
- "smooth": per-vertex lighting, colours interpolated (GL_SMOOTH; what real GL shows);
- "flat": the provoking (last) vertex's colour over each triangle (GL_FLAT);
- "pixel": eye-space position and normal interpolated and lit per pixel. Not what GL does:
  a labelled deviation, for comparison with per-pixel node setups.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import compare, evaluate as ev, limits
from .meshes import mesh_size
from .state import GLStateError
from .raster import Fragments, interpolate, provoking, rasterize
from .scene import Scene, SceneObject

METHODS = ("smooth", "flat", "pixel")


@dataclass
class LitObject:
    eye_pos: np.ndarray  # (N,3)
    eye_normal: np.ndarray  # (N,3) after the normal mode
    clip: np.ndarray  # (N,4)
    tris: np.ndarray  # (T,3)
    colors: np.ndarray | None  # (N,4) glColor per vertex, for ColorMaterial
    front: tuple[np.ndarray, np.ndarray]  # clamped (primary, secondary) per vertex
    back: tuple[np.ndarray, np.ndarray]  # the colours back faces show


@dataclass
class Image:
    rgba: np.ndarray  # (H,W,4) float32, row 0 = top
    coverage: np.ndarray  # (H,W) bool
    object_id: np.ndarray  # (H,W) int, -1 where nothing was drawn
    # (H,W) bool: the pixel centre lies on an edge of its triangle (a barycentric below EDGE_BARY),
    # where the rasteriser's tie rule picks the triangle; a flat colour can jump there
    edge: np.ndarray | None = None


EDGE_BARY = 1e-5


def comparable(ref: "Image", coverage: np.ndarray, method: str) -> np.ndarray:
    """The pixels where another render can be held to the reference image `ref`: interior to
    both coverages (compare.interior_mask), and for flat shading not on a triangle edge, where
    the rasteriser's tie rule picks which flat colour shows."""
    mask = compare.interior_mask(ref.coverage & coverage)
    if method == "flat":
        mask &= ~ref.edge
    return mask


def eye_lights(scene: Scene) -> list[ev.EyeLight]:
    if not scene.lighting:
        return []
    out = []
    for i, sl in enumerate(scene.lights):
        if sl.light.enabled:
            e = ev.eye_light(sl.light, scene.light_modelview(sl, f"lights[{i}].transform"))
            if not np.isfinite(e.position).all():
                raise GLStateError(f"lights[{i}].position", list(sl.light.position),
                                   "times its modelview overflows float64 in eye space; use smaller values")
            out.append(e)
    return out


def memory_estimate(scene: Scene, size=None) -> int:
    """Bytes the reference needs at its peak for this scene (limits: measured per pixel, vertex, triangle)."""
    w, h = size or scene.viewport
    return w * h * limits.REFERENCE_BYTES_PER_PIXEL + _mesh_bytes(scene)


def _mesh_bytes(scene: Scene) -> int:
    return sum(limits.mesh_bytes(*mesh_size(f"objects[{i}].mesh", o.mesh_spec, validated=True))
               for i, o in enumerate(scene.objects))


def require_budget(scene: Scene, path: str = "viewport", value=None, extra_per_pixel: int = 0,
                   extra_per_object: int = 0) -> None:
    """Refuses a render whose estimate exceeds the memory budget, before anything is allocated;
    blamed on the image size (`path`) or on the objects, whichever costs more."""
    w, h = scene.viewport
    pixels = w * h * (limits.REFERENCE_BYTES_PER_PIXEL + extra_per_pixel)
    objects = _mesh_bytes(scene) + len(scene.objects) * extra_per_object
    what = f"a {w}x{h} render of {len(scene.objects)} object(s)"
    if objects > pixels:
        limits.require("objects", f"{len(scene.objects)} objects", pixels + objects, what)
    limits.require(path, list(scene.viewport) if value is None else value, pixels + objects, what)


def materials(scene: Scene, obj: SceneObject, colors) -> tuple[ev.FaceMaterial, ev.FaceMaterial]:
    pair = scene.material_pair(obj.material)
    cm = scene.color_material
    return ev.face_material(pair.front, "front", cm, colors), ev.face_material(pair.back, "back", cm, colors)


def object_colors(obj: SceneObject, mesh) -> np.ndarray:
    if mesh.colors is not None:
        return mesh.colors
    return np.tile(np.array(obj.color, dtype=float), (len(mesh.positions), 1))


def light_object(scene: Scene, obj: SceneObject, lights: list[ev.EyeLight]) -> LitObject:
    mesh = obj.mesh()
    mv = scene.object_modelview(obj)
    pos = ev.eye_positions(mesh.positions, mv)
    normal = ev.eye_normals(mesh.normals, mv, scene.normal_mode)
    homo = np.hstack([mesh.positions, np.ones((len(mesh.positions), 1))])
    clip = homo @ (scene.projection_matrix() @ mv).T
    colors = object_colors(obj, mesh)
    if not scene.lighting:  # unlit: the current colour, as GL does with GL_LIGHTING off
        c = (ev.clamp(colors), np.zeros_like(colors))
        return LitObject(pos, normal, clip, mesh.triangles, colors, c, c)
    front_mat, back_mat = materials(scene, obj, colors)
    front = tuple(map(ev.clamp, _finite_lit(scene, obj, ev.light_vertices(pos, normal, lights, scene.light_model,
                                                                          front_mat))))
    if scene.light_model.two_side:
        back = tuple(map(ev.clamp, _finite_lit(scene, obj, ev.light_vertices(pos, -normal, lights, scene.light_model,
                                                                             back_mat))))
    else:
        back = front  # one-sided lighting: back faces show the front colour
    return LitObject(pos, normal, clip, mesh.triangles, colors, front, back)


def color_sum(primary: np.ndarray, secondary: np.ndarray) -> np.ndarray:
    """§3.9: RGB of the secondary colour is added, alpha is the primary's; the framebuffer
    holds [0, 1] (fixed-point colour buffers clamp)."""
    out = primary.copy()
    out[..., :3] = np.clip(primary[..., :3] + secondary[..., :3], 0.0, 1.0)
    return out


def render(scene: Scene, method: str | None = None) -> Image:
    method = method or scene.shade_model
    if method not in METHODS:
        raise ValueError(f"method = {method!r}: must be one of {', '.join(METHODS)}")
    require_budget(scene)
    with np.errstate(over="ignore", invalid="ignore"):  # ±inf clamps to GL's answer; NaN is refused below
        return _render(scene, method)


def _render(scene: Scene, method: str) -> Image:
    lights = eye_lights(scene)
    lit = [light_object(scene, obj, lights) for obj in scene.objects]
    w, h = scene.viewport
    offsets = np.cumsum([0] + [len(o.eye_pos) for o in lit])
    tris = np.vstack([o.tris + off for o, off in zip(lit, offsets)]) if lit else np.zeros((0, 3), np.int64)
    tri_obj = np.concatenate([np.full(len(o.tris), i) for i, o in enumerate(lit)]) if lit else np.zeros(0, int)
    clip = np.vstack([o.clip for o in lit]) if lit else np.zeros((0, 4))
    frags = rasterize(clip, tris, w, h)

    rgba = np.broadcast_to(np.array(scene.clear_color, dtype=np.float64), (h * w, 4)).copy()
    if method == "pixel" and scene.lighting:
        values = _shade_per_pixel(scene, lit, tris, tri_obj, frags, lights)
    else:
        values = _shade_per_vertex(lit, tris, frags, provoking if method == "flat" else interpolate)
    _refuse_not_a_number(scene, values, tri_obj[frags.tri])
    rgba[frags.pixel] = values
    object_id = np.full(h * w, -1)
    object_id[frags.pixel] = tri_obj[frags.tri]
    edge = np.zeros(h * w, dtype=bool)
    edge[frags.pixel] = frags.bary.min(axis=1) < EDGE_BARY
    return Image(rgba.reshape(h, w, 4).astype(np.float32), frags.coverage(), object_id.reshape(h, w),
                 edge.reshape(h, w))


OVERFLOW_RULE = ("its lighting overflows float64 (a term beyond ±1.8e308): its material, the light colours, "
                 "attenuation or distances multiply too far (docs/limits.md); use smaller values")


def _finite_lit(scene: Scene, obj: SceneObject, colours: tuple) -> tuple:
    """Unclamped lit colours. Once a term overflows, the sum is ±inf or NaN whatever the exact
    sum was (+inf - inf may even come out +inf from BLAS): no clamp can give GL's answer back."""
    if not all(np.isfinite(c).all() for c in colours):
        i = scene.objects.index(obj)
        raise GLStateError(f"objects[{i}]", obj.name, OVERFLOW_RULE)
    return colours


def _refuse_not_a_number(scene: Scene, values: np.ndarray, obj_of: np.ndarray) -> None:
    """The last guard: nothing but finite colours reaches a pixel."""
    bad = ~np.isfinite(values).all(axis=1)
    if bad.any():
        i = int(obj_of[np.argmax(bad)])
        raise GLStateError(f"objects[{i}]", scene.objects[i].name, OVERFLOW_RULE)


def _shade_per_vertex(lit, tris, frags: Fragments, pick) -> np.ndarray:
    """Front and back (primary, secondary) colours, interpolated or provoked in one pass."""
    if not lit:
        return np.zeros((0, 4))
    two_faces = any(o.back is not o.front for o in lit)
    columns = [np.vstack([np.hstack(o.front) for o in lit])]
    if two_faces:
        columns.append(np.vstack([np.hstack(o.back) for o in lit]))
    values = pick(frags, tris, np.hstack(columns))  # (K, 8) or (K, 16)
    if two_faces:
        values = np.where(frags.front[:, None], values[:, :8], values[:, 8:])
    return color_sum(values[:, :4], values[:, 4:8])


def _shade_per_pixel(scene, lit, tris, tri_obj, frags: Fragments, lights) -> np.ndarray:
    if not lit:  # a scene of no objects: the clear colour only
        return np.zeros((0, 4))
    pos = interpolate(frags, tris, np.vstack([o.eye_pos for o in lit]))
    normal = interpolate(frags, tris, np.vstack([o.eye_normal for o in lit]))
    if scene.normal_mode == "normalize":
        normal = ev._normalise(normal)
    colors = interpolate(frags, tris, np.vstack([o.colors for o in lit]))
    out = np.zeros((len(frags.pixel), 4))
    obj_of = tri_obj[frags.tri]
    two_side = scene.light_model.two_side
    for i, obj in enumerate(scene.objects):
        for front in (True, False):
            sel = (obj_of == i) & (frags.front == front)
            if not sel.any():
                continue
            front_mat, back_mat = materials(scene, obj, colors[sel])
            use_back = two_side and not front
            mat, n = (back_mat, -normal[sel]) if use_back else (front_mat, normal[sel])
            prim, sec = _finite_lit(scene, obj, ev.light_vertices(pos[sel], n, lights, scene.light_model, mat))
            out[sel] = color_sum(ev.clamp(prim), ev.clamp(sec))
    return out
