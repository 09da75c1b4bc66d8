"""Render a scene with the reference: light every vertex as GL does, rasterise, shade.

Methods, per object (by default the shade model of the state it was drawn with):
- "smooth": per-vertex lighting, colours interpolated (GL_SMOOTH; what real GL shows);
- "flat": the provoking (last) vertex's colour over each triangle (GL_FLAT);
- "pixel": eye-space position and normal interpolated and lit per pixel. Not what GL does:
  a labelled deviation, for comparison with per-pixel node setups.

Objects are drawn in order into one depth buffer (GL_LESS), each lit, culled and faced with its
own draw state (draw_state.py).
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from . import compare, evaluate as ev, limits, seams
from .lazy import Later, Lazy, pending
from .meshes import mesh_size
from .parallel import in_chunks, map_threads
from .raster import CHUNK, CULL_BACK, CULL_FRONT, Fragments, interpolate, provoking, rasterize
from .scene import Scene, SceneObject
from .state import GLStateError

METHODS = ("smooth", "flat", "pixel")
CULL_BITS = {None: 0, "back": CULL_BACK, "front": CULL_FRONT, "front_and_back": CULL_BACK | CULL_FRONT}


@dataclass
class LitObject:
    eye_pos: np.ndarray  # (N,3)
    eye_normal: np.ndarray  # (N,3) after the normal mode
    clip: np.ndarray  # (N,4)
    tris: np.ndarray  # (T,3)
    colors: np.ndarray | None  # (N,4) glColor per vertex, for ColorMaterial
    front: tuple[np.ndarray, np.ndarray]  # clamped (primary, secondary) per vertex
    back: tuple[np.ndarray, np.ndarray]  # the colours back faces show
    vertex_materials: dict | None = None  # Mesh.vertex_materials
    provoking: np.ndarray | None = None  # (T,) Mesh.provoking: each triangle's flat vertex, else its last


class Image:
    """A reference render: its colours, and masks of what was drawn where. The masks are computed
    on first read (a colour-only render, as `gl_lighting render`, never pays for them); resolve()
    computes those left, on the threads, and a pickled Image carries them all.

    rgba: (H,W,4) float32, row 0 = top; coverage: (H,W) bool; object_id: (H,W) int, -1 where
    nothing was drawn; edge: (H,W) bool, the pixel centre lies on an edge of its triangle (a
    barycentric below EDGE_BARY), where the rasteriser's tie rule picks the triangle, so a flat
    colour can jump there; triangle: (H,W) int, the triangle drawn, in all objects' order, -1
    none; front: (H,W) bool, that triangle faced front; methods: the method of each object;
    seam: (H,W) bool, the pixel centre lies on an edge (as `edge`) that faces of different
    colours share, as at a cube's edges: which face shows there is up to each rasteriser's tie
    rule. Any mask may be given as a lazy.Later. Until its masks are computed an Image keeps
    the render's fragments and their setup (for a 512² image about 10 MB beside its 4 MB of
    colours): resolve() lets them go."""

    MASKS = ("coverage", "object_id", "edge", "triangle", "front", "seam")
    coverage, object_id, edge, triangle, front, seam = (Lazy() for _ in MASKS)

    def __init__(self, rgba: np.ndarray, coverage, object_id, edge=None, triangle=None, front=None,
                 methods: tuple = (), seam=None):
        self.rgba, self.methods = rgba, methods
        self.coverage, self.object_id, self.edge, self.triangle, self.front, self.seam = \
            coverage, object_id, edge, triangle, front, seam

    def resolve(self) -> "Image":
        """Every mask computed now, side by side on the threads."""
        names = pending(self, self.MASKS)
        map_threads(lambda name: getattr(self, name), names)
        return self

    def __getstate__(self):
        self.resolve()
        return {"rgba": self.rgba, "methods": self.methods, **{n: getattr(self, n) for n in self.MASKS}}

    def __setstate__(self, state):
        self.__init__(**state)

    def __repr__(self):
        h, w = self.rgba.shape[:2]
        return f"Image({w}x{h}, methods={self.methods!r}, pending={pending(self, self.MASKS)!r})"


EDGE_BARY = 1e-5
SEAM_COLOUR = 1e-9  # vertex colours (or, per pixel, normals) closer than this are one colour


def excluded(ref: "Image", coverage: np.ndarray, method: str | None = None) -> dict[str, np.ndarray]:
    """The pixels interior to both coverages (compare.interior_mask) that a comparison with the
    reference image `ref` leaves out, by rule; the rules never overlap:
    - "flat_edge": where an object is flat shaded (`method`, or by default each object's own),
      a pixel centre on a triangle edge, where the rasteriser's tie rule picks which flat colour
      shows;
    - "face_seam": elsewhere, a pixel centre on an edge shared by faces of different colours
      (Image.seam, a cube's edges): GL's rule for samples on an edge (§3.5.1) is only that
      neighbours do not both take them, so the reference, Mesa and Blender can show either."""
    interior = compare.interior_mask(ref.coverage & coverage)
    flat = np.zeros_like(interior)
    if method == "flat":
        flat = ref.edge
    elif method is None and "flat" in ref.methods:
        by_object = np.array([m == "flat" for m in ref.methods] + [False])  # index -1: nothing drawn
        flat = ref.edge & by_object[ref.object_id]
    seam = ref.seam if ref.seam is not None else np.zeros_like(interior)
    return {"flat_edge": interior & flat, "face_seam": interior & seam & ~flat}


def comparable(ref: "Image", coverage: np.ndarray, method: str | None = None) -> np.ndarray:
    """The pixels where another render can be held to the reference image `ref`: interior to
    both coverages, less those `excluded` names."""
    mask = compare.interior_mask(ref.coverage & coverage)
    for rule in excluded(ref, coverage, method).values():
        mask &= ~rule
    return mask


def eye_lights(scene: Scene) -> list[ev.EyeLight]:
    """The enabled lights of the scene's top-level state, in eye coordinates."""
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


def materials(scene: Scene, obj: SceneObject, colors, vertex: dict | None = None
              ) -> tuple[ev.FaceMaterial, ev.FaceMaterial]:
    pair = scene.material_pair(obj.material)
    cm = scene.color_material
    vertex = vertex or {}
    return (ev.face_material(pair.front, "front", cm, colors, vertex.get("front")),
            ev.face_material(pair.back, "back", cm, colors, vertex.get("back")))


def object_colors(obj: SceneObject, mesh, dtype=float) -> np.ndarray:
    """(N, 4) each vertex's current colour: the mesh's own, else the object's glColor."""
    if mesh.colors is not None:
        return np.asarray(mesh.colors, dtype=dtype)
    return np.full((len(mesh.positions), 4), obj.color, dtype=dtype)


def light_object(scene: Scene, obj: SceneObject, lights: list[ev.EyeLight], index: int | None = None) -> LitObject:
    """`obj` lit with the top-level state of `scene` (for an object with its own state, pass
    scene.as_drawn(obj), and its index in the whole scene for messages)."""
    if index is None:  # names are unique in a scene, and a one-state view keeps them
        index = next((i for i, o in enumerate(scene.objects) if o.name == obj.name), 0)
    mesh = obj.mesh()
    mv = scene.object_modelview(obj)
    pos = ev.eye_positions(mesh.positions, mv)
    normal = ev.eye_normals(mesh.normals, mv, scene.normal_mode)
    mvp = scene.projection_matrix() @ mv
    clip = ev.rows_times(np.asarray(mesh.positions, dtype=float), mvp[:, :3].T) + mvp[:, 3]
    colors = object_colors(obj, mesh)
    if not scene.lighting:  # unlit: the current colour, as GL does with GL_LIGHTING off
        c = (ev.clamp(colors), np.zeros_like(colors))
        return LitObject(pos, normal, clip, mesh.triangles, colors, c, c, mesh.vertex_materials, mesh.provoking)
    front_mat, back_mat = materials(scene, obj, colors, mesh.vertex_materials)
    front = tuple(map(ev.clamp, _finite_lit(index, obj, ev.light_vertices(pos, normal, lights, scene.light_model,
                                                                            front_mat))))
    if scene.light_model.two_side:
        back = tuple(map(ev.clamp, _finite_lit(index, obj, ev.light_vertices(pos, -normal, lights, scene.light_model,
                                                                               back_mat))))
    else:
        back = front  # one-sided lighting: back faces show the front colour
    return LitObject(pos, normal, clip, mesh.triangles, colors, front, back, mesh.vertex_materials, mesh.provoking)


def color_sum(primary: np.ndarray, secondary: np.ndarray) -> np.ndarray:
    """§3.9: RGB of the secondary colour is added, alpha is the primary's; the framebuffer
    holds [0, 1] (fixed-point colour buffers clamp)."""
    out = primary.copy()
    out[..., :3] = np.clip(primary[..., :3] + secondary[..., :3], 0.0, 1.0)
    return out


def _state_key(obj: SceneObject):
    return obj.state if isinstance(obj.state, str) or obj.state is None else id(obj.state)


def drawn_views(scene: Scene) -> list[Scene]:
    """Per object, the one-state scene it was drawn with (shared by objects of one state)."""
    cache: dict = {}
    out = []
    for obj in scene.objects:
        key = _state_key(obj)
        if key not in cache:
            cache[key] = scene if obj.state is None else scene.as_drawn(obj)
        out.append(cache[key])
    return out


def render(scene: Scene, method=None) -> Image:
    """method: None (each object's shade model), one of METHODS for every object, or a
    sequence of them, one per object."""
    require_budget(scene)
    with np.errstate(over="ignore", invalid="ignore"):  # ±inf clamps to GL's answer; NaN is refused below
        return _render(scene, method)


def _render(scene: Scene, method) -> Image:
    views = drawn_views(scene)
    if method is None:
        methods = tuple(v.shade_model for v in views)
    elif isinstance(method, str):
        methods = (method,) * len(views)
    else:
        methods = tuple(method)
    for m in set(methods):
        if m not in METHODS:
            raise ValueError(f"method = {m!r}: must be one of {', '.join(METHODS)}")
    if len(methods) != len(views):
        raise ValueError(f"method: {len(methods)} methods for {len(views)} objects")
    lights = {}
    for v in views:
        if id(v) not in lights:
            lights[id(v)] = eye_lights(v)
    obj_lights = [lights[id(v)] for v in views]
    lit = [light_object(v, obj, ls, i) for i, (v, obj, ls) in enumerate(zip(views, scene.objects, obj_lights))]
    w, h = scene.viewport
    offsets = np.cumsum([0] + [len(o.eye_pos) for o in lit])
    tris = np.vstack([o.tris + off for o, off in zip(lit, offsets)]) if lit else np.zeros((0, 3), np.int64)
    tri_obj = np.concatenate([np.full(len(o.tris), i) for i, o in enumerate(lit)]) if lit else np.zeros(0, int)
    clip = np.vstack([o.clip for o in lit]) if lit else np.zeros((0, 4))
    flat_vertex = None  # each triangle's provoking vertex where a mesh gives its own (Mesh.provoking)
    if any(o.provoking is not None for o in lit):
        flat_vertex = np.concatenate([(o.tris[:, 2] if o.provoking is None else o.provoking) + off
                                      for o, off in zip(lit, offsets)])
    cw = np.array([v.front_face == "cw" for v in views], dtype=bool)[tri_obj] if lit else None
    cull = np.array([CULL_BITS[v.cull_face] for v in views], dtype=np.int8)[tri_obj] if lit else None
    frags = rasterize(clip, tris, w, h, cw if cw is not None and cw.any() else None,
                      cull if cull is not None and cull.any() else None)

    # each fragment's object, made where it is needed (several methods, a mask, an error's message)
    frag_obj = functools.cache(lambda: tri_obj[frags.tri])
    values = np.empty((len(frags.pixel), 4))
    for m in set(methods):
        members = np.array([mm == m for mm in methods])
        sel = members[frag_obj()] if len(set(methods)) > 1 else np.ones(len(frags.pixel), bool)
        if m == "pixel":
            unlit = np.array([not v.lighting for v in views])
            per_vertex = sel & unlit[frag_obj()]  # lighting off: the interpolated current colour
            values[per_vertex] = _shade_per_vertex(lit, tris, frags.subset(per_vertex), interpolate)
            sel = sel & ~per_vertex
            values[sel] = _shade_per_pixel(scene, views, lit, tris, tri_obj, frags.subset(sel), obj_lights)
        else:
            # smooth colours go to a float32 image: rounded once, from float64, by the shading itself
            shade = (lambda f, t, v: provoking(f, t, v, flat_vertex)) if m == "flat" else \
                functools.partial(interpolate, dtype=np.float32)
            if len(set(methods)) == 1:  # every fragment: no subset copies
                values = _shade_per_vertex(lit, tris, frags, shade)
            else:
                values[sel] = _shade_per_vertex(lit, tris, frags.subset(sel), shade)
    _refuse_not_a_number(scene, values, frag_obj)
    return _image(scene, frags, values, frag_obj, methods, lambda: seams.on_seams(
        _seam_colours(lit, [m == "pixel" for m in methods]), tris, clip, frags, EDGE_BARY, SEAM_COLOUR))


def _image(scene: Scene, frags: Fragments, values: np.ndarray, frag_obj, methods: tuple, seam_of) -> Image:
    """The Image of these fragments and their (K, 4) colours; `frag_obj()` gives each fragment's
    object, `seam_of()` the fragments on seams. The colours are made now, each mask when first
    read."""
    w, h = scene.viewport
    pixel = frags.pixel

    def scatter(fill, values, dtype=None):
        def make():
            out = np.full(h * w, fill, dtype)
            if len(pixel):
                out[pixel] = values()
            return out.reshape(h, w)
        return Later(make)

    def edge():
        b = frags.bary
        return np.minimum(np.minimum(b[:, 0], b[:, 1]), b[:, 2]) < EDGE_BARY

    # np.tile, not a broadcast store: numpy broadcasts a (4,) row into (N, 4) several times slower
    rgba = np.tile(np.array(scene.clear_color, dtype=np.float32), (h * w, 1))
    items = rgba.view("V16").ravel()

    def put(lo, hi):  # each pixel's four float32 as one 16-byte item: a 1-D scatter, ~4x faster than one of rows
        items[pixel[lo:hi]] = np.ascontiguousarray(values[lo:hi], np.float32).view("V16").ravel()
    in_chunks(put, len(pixel), CHUNK)
    return Image(rgba.reshape(h, w, 4), Later(frags.coverage), scatter(-1, frag_obj), scatter(False, edge),
                 scatter(-1, lambda: frags.tri), scatter(False, lambda: frags.front), methods,
                 scatter(False, seam_of))


OVERFLOW_RULE = ("its lighting overflows float64 (a term beyond ±1.8e308): its material, the light colours, "
                 "attenuation or distances multiply too far (docs/limits.md); use smaller values")


def _finite_lit(index: int, obj: SceneObject, colours: tuple) -> tuple:
    """Unclamped lit colours. Once a term overflows, the sum is ±inf or NaN whatever the exact
    sum was (+inf - inf may even come out +inf from BLAS): no clamp can give GL's answer back."""
    if not all(np.isfinite(c).all() for c in colours):
        raise GLStateError(f"objects[{index}]", obj.name, OVERFLOW_RULE)
    return colours


def _refuse_not_a_number(scene: Scene, values: np.ndarray, obj_of) -> None:
    """The last guard: nothing but finite colours reaches a pixel (obj_of(): each fragment's object)."""
    if np.isfinite(values.sum()):  # one pass when all is well (a sum of finite [0, 1] values is finite)
        return
    bad = ~np.isfinite(values).all(axis=1)
    if bad.any():
        i = int(obj_of()[np.argmax(bad)])
        raise GLStateError(f"objects[{i}]", scene.objects[i].name, OVERFLOW_RULE)


def _shade_per_vertex(lit, tris, frags: Fragments, pick) -> np.ndarray:
    """Front and back colours, interpolated or provoked in one pass. The colour sum (§3.9) is
    taken at the vertices: it is linear, so interpolating primary + secondary equals summing
    the interpolated colours (to rounding), and it halves what is interpolated."""
    if not lit or not len(frags.pixel):
        return np.zeros((0, 4))
    two_faces = any(o.back is not o.front for o in lit)
    columns = [np.vstack([_vertex_sum(*o.front) for o in lit])]
    if two_faces:
        columns.append(np.vstack([_vertex_sum(*o.back) for o in lit]))
    values = pick(frags, tris, np.hstack(columns))  # (K, 4) or (K, 8)
    if two_faces:
        values = np.where(frags.front[:, None], values[:, :4], values[:, 4:])
    # alpha too (it is a clamped vertex alpha interpolated, in [0, 1] but for rounding): the
    # whole contiguous array goes ~10x faster than its (K, 3) view; np.clip costs more. (On
    # float32 values the same as clamping before rounding: rounding is monotone, 0 and 1 exact.)
    return np.minimum(np.maximum(values, 0.0, out=values), 1.0, out=values)


def _seam_colours(lit, per_pixel: list[bool]) -> np.ndarray:
    """Per vertex, what a face shows near it: its front and back colours, and for objects lit
    per pixel its eye normal too."""
    attrs = [np.vstack([_vertex_sum(*o.front) for o in lit])]
    if any(o.back is not o.front for o in lit):
        attrs.append(np.vstack([_vertex_sum(*o.back) for o in lit]))
    if any(per_pixel):
        attrs.append(np.vstack([o.eye_normal * p for o, p in zip(lit, per_pixel)]))
    return np.hstack(attrs)


def _vertex_sum(primary: np.ndarray, secondary: np.ndarray) -> np.ndarray:
    out = primary.copy()
    out[:, :3] += secondary[:, :3]
    return out


def _shade_per_pixel(scene, views, lit, tris, tri_obj, frags: Fragments, obj_lights) -> np.ndarray:
    out = np.zeros((len(frags.pixel), 4))
    if not len(frags.pixel):
        return out
    pos = interpolate(frags, tris, np.vstack([o.eye_pos for o in lit]))
    normal = interpolate(frags, tris, np.vstack([o.eye_normal for o in lit]))
    colors = interpolate(frags, tris, np.vstack([o.colors for o in lit]))
    obj_of = tri_obj[frags.tri]
    offsets = np.cumsum([0] + [len(o.eye_pos) for o in lit])
    for i in np.unique(obj_of):
        view, obj, mine = views[i], scene.objects[i], obj_of == i
        vertex = _interpolated_materials(frags.subset(mine), tris, lit[i], offsets[i], offsets[-1])
        for front in (True, False):
            sel = mine & (frags.front == front)
            if not sel.any():
                continue
            n = normal[sel]
            if view.normal_mode == "normalize":
                n = ev._normalise(n)
            rows = sel[mine]
            front_mat, back_mat = materials(view, obj, colors[sel],
                                            {f: {c: v[rows] for c, v in ch.items()} for f, ch in vertex.items()})
            use_back = view.light_model.two_side and not front
            mat, n = (back_mat, -n) if use_back else (front_mat, n)
            prim, sec = _finite_lit(i, obj, ev.light_vertices(pos[sel], n, obj_lights[i], view.light_model, mat))
            out[sel] = color_sum(ev.clamp(prim), ev.clamp(sec))
    return out


def _interpolated_materials(frags: Fragments, tris, lit: LitObject, offset: int, total: int) -> dict:
    """An object's per-vertex glMaterial values at its fragments, interpolated as the normal is."""
    out = {}
    for face, chans in (lit.vertex_materials or {}).items():
        out[face] = {}
        for ch, values in chans.items():
            full = np.zeros((total,) + values.shape[1:])
            full[offset:offset + len(values)] = values
            v = interpolate(frags, tris, full.reshape(total, -1))
            out[face][ch] = v[:, 0] if values.ndim == 1 else v
    return out
