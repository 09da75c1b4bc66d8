"""The GL 2.1 §2.14.1 lighting equation, vectorised over vertices, in float64 eye coordinates.

Where GL leaves a result undefined this module picks one policy (docs/reference-policies.md):
- normalising a zero-length vector gives the zero vector (a zero normal, a vertex exactly at a
  positional light, a zero spot direction, a zero half vector), as Mesa's software path does;
- an attenuation denominator k0 + k1·d + k2·d² of 0 gives attenuation 0 (that light adds
  nothing), as Blender's safe division and Blender Internal's "Inverse Coefficients" do;
- a singular modelview gives zero normals.
So every output is finite for finite input.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .parallel import cores, in_chunks
from .state import ColorMaterial, Light, LightModel, Material


@dataclass
class EyeLight:
    """A light with its position and spot direction already taken to eye coordinates."""

    ambient: np.ndarray  # (3,)
    diffuse: np.ndarray
    specular: np.ndarray
    position: np.ndarray  # (4,) eye coordinates, as GL stores it
    spot_direction: np.ndarray  # (3,) M_u · d, normalised (ŝ in eq. 2.5)
    spot_exponent: float
    spot_cutoff: float
    attenuation: tuple[float, float, float]

    @property
    def directional(self) -> bool:
        return self.position[3] == 0.0

    @property
    def cos_cutoff(self) -> float:
        """cos of the cutoff, less 1e-12: a point exactly on the cone is inside (eq. 2.5's ≥),
        and float64 rounding of its cosine (say 0.7071067811865475 against cos 45° =
        0.7071067811865476) must not put it outside. cos 90° is taken as 0 exactly."""
        return (0.0 if self.spot_cutoff == 90.0 else math.cos(math.radians(self.spot_cutoff))) - 1e-12


def eye_light(light: Light, modelview: np.ndarray) -> EyeLight:
    """glLight(GL_POSITION) uses the whole modelview; GL_SPOT_DIRECTION only its upper 3×3
    (GL 2.1 p. 66: not the inverse transpose, whatever old man pages said)."""
    m = np.asarray(modelview, dtype=float)
    return EyeLight(np.array(light.ambient[:3]), np.array(light.diffuse[:3]), np.array(light.specular[:3]),
                    m @ np.array(light.position), _normalise(m[:3, :3] @ np.array(light.spot_direction)),
                    light.spot_exponent, light.spot_cutoff,
                    (light.constant_attenuation, light.linear_attenuation, light.quadratic_attenuation))


def _normalise(v: np.ndarray, axis: int = -1) -> np.ndarray:
    """Unit vectors along `axis`; a zero vector stays zero (the reference's zero-length policy)."""
    length = np.linalg.norm(v, axis=axis, keepdims=True)
    return np.divide(v, length, out=np.zeros_like(v), where=length > 0)


def rows_times(rows: np.ndarray, matrix: np.ndarray) -> np.ndarray:
    """rows (N,k) @ matrix (k,j) or (k,), the k products of each summed in order, without BLAS:
    OpenBLAS takes a gemv over ~9k elements (a vertex row times a 3-vector, at 10k vertices)
    or a gemm over 262k products to its own threads, which then spin for 30-40 ms (measured):
    on two cores that takes one from the chunk threads for a whole 512² render."""
    return np.einsum("nk,k...->n...", rows, matrix)


def inverse_upper(m: np.ndarray) -> np.ndarray | None:
    """The upper-left 3×3 of M⁻¹ for a 4×4 M, or None where M is singular. Plain float arithmetic,
    not LAPACK: numpy's inv and det of a 4×4 wake OpenBLAS's threads, which then spin in
    sched_yield for ~50 ms (a whole core, measured) after every render's first call, on the core
    the render's second thread wanted. An affine M (last row 0 0 0 1), the usual modelview, has
    for it the inverse of its own upper 3×3, by cofactors (as Mesa's invert_matrix_3d); any
    other is inverted whole by Gauss-Jordan elimination with partial pivoting."""
    a = [[float(v) for v in row] for row in np.asarray(m, dtype=float).reshape(4, 4)]
    if a[3] == [0.0, 0.0, 0.0, 1.0]:
        (p, q, r), (s, t, u), (v, w, x) = a[0][:3], a[1][:3], a[2][:3]
        cof = [t * x - u * w, u * v - s * x, s * w - t * v]  # first column of the cofactors
        det = p * cof[0] + q * cof[1] + r * cof[2]
        if det == 0.0:
            return None
        adj = [[cof[0], r * w - q * x, q * u - r * t],
               [cof[1], p * x - r * v, r * s - p * u],
               [cof[2], q * v - p * w, p * t - q * s]]
        return np.array(adj) / det
    inv = [[float(i == j) for j in range(4)] for i in range(4)]
    for col in range(4):
        pivot = max(range(col, 4), key=lambda i: abs(a[i][col]))
        if a[pivot][col] == 0.0:
            return None
        a[col], a[pivot], inv[col], inv[pivot] = a[pivot], a[col], inv[pivot], inv[col]
        scale = 1.0 / a[col][col]
        a[col] = [e * scale for e in a[col]]
        inv[col] = [e * scale for e in inv[col]]
        for i in range(4):
            if i != col and a[i][col] != 0.0:
                f = a[i][col]
                a[i] = [e - f * g for e, g in zip(a[i], a[col])]
                inv[i] = [e - f * g for e, g in zip(inv[i], inv[col])]
    return np.array(inv)[:3, :3]


def eye_normals(normals: np.ndarray, modelview: np.ndarray, mode: str) -> np.ndarray:
    """§2.11.3: n' = n · M⁻¹ (row vector), then GL_RESCALE_NORMAL or GL_NORMALIZE."""
    inv = inverse_upper(modelview)
    if inv is None:
        return np.zeros_like(normals, dtype=float)
    n = rows_times(np.asarray(normals, dtype=float), inv)
    if mode == "rescale":
        row = np.linalg.norm(inv[2])
        n = n * (1.0 / row if row > 1e-12 else 1.0)
    elif mode == "normalize":
        n = _normalise(n)
    return n


def eye_positions(positions: np.ndarray, modelview: np.ndarray) -> np.ndarray:
    """Eye-space points, w-divided (lighting is undefined for eye w = 0; those become 0)."""
    positions = np.asarray(positions, dtype=float)
    p = rows_times(positions, modelview[:3, :3].T) + modelview[:3, 3]
    w = rows_times(positions, modelview[3, :3]) + modelview[3, 3]
    if np.all(w == 1.0):
        return p
    return np.divide(p, w[:, None], out=np.zeros_like(p), where=w[:, None] != 0)


@dataclass
class FaceMaterial:
    """One face's material as arrays: (3,) constants, or (N,3) where it varies per vertex
    (ColorMaterial tracking glColor, or glMaterial between vertices); shininess a float or (N,)."""

    ambient: np.ndarray
    diffuse: np.ndarray
    specular: np.ndarray
    emission: np.ndarray
    alpha: np.ndarray | float  # the diffuse alpha, which becomes the lit colour's alpha
    shininess: float | np.ndarray

    def rows(self, idx: np.ndarray, shininess: float) -> "FaceMaterial":
        """The material of the vertices idx, with one shininess."""
        return FaceMaterial(*(c[idx] if c.ndim == 2 else c for c in (self.ambient, self.diffuse, self.specular,
                                                                       self.emission)),
                            self.alpha[idx] if np.ndim(self.alpha) else self.alpha, shininess)


def face_material(material: Material, face: str, color_material: ColorMaterial,
                  colors: np.ndarray | None = None, vertex: dict | None = None) -> FaceMaterial:
    """`vertex`: this face's per-vertex glMaterial values (Mesh.vertex_materials[face]). Where
    ColorMaterial tracks a channel, the current colour wins, as when glColor is the last call
    before each glVertex (the colour updates the tracked material at every call)."""
    vertex = vertex or {}
    chans = {}
    alpha = vertex["diffuse"][:, 3] if "diffuse" in vertex else material.diffuse[3]
    for name in ("ambient", "diffuse", "specular", "emission"):
        if colors is not None and color_material.tracks(face, name):
            chans[name] = np.asarray(colors, dtype=float)[:, :3]
            if name == "diffuse":
                alpha = np.asarray(colors, dtype=float)[:, 3]
        elif name in vertex:
            chans[name] = vertex[name][:, :3]
        else:
            chans[name] = np.array(getattr(material, name)[:3])
    shininess = vertex.get("shininess", material.shininess)
    return FaceMaterial(alpha=alpha, shininess=shininess, **chans)


CHUNK = 12288  # vertices per pass: smaller chunks keep more in cache but cost more in numpy calls (measured: 8 lights, 1M vertices)


@dataclass
class _LightBatch:
    """Lights as arrays over a light axis, so one numpy call serves several lights: positional
    lights (L,...) and directional ones, whose VP̂ and spot factor are the same at every vertex
    and so are computed once here, as Mesa does. No spot is cos_cutoff = -inf with exponent 0
    (spot = 1); no attenuation is k = (1, 0, 0)."""

    xyz: np.ndarray  # (L,3,1) w-divided eye positions of the positional lights
    k: np.ndarray  # (3,L,1)
    spot_direction: np.ndarray  # (L,3,1)
    cos_cutoff: np.ndarray  # (L,1)
    spot_exponent: np.ndarray  # (L,1)
    spots: int  # the positional lights with a cone, which come first
    colours: np.ndarray  # (3 terms, 3 RGB, L)
    dir_vp: np.ndarray  # (D,3) VP̂ of the directional lights
    dir_spot: np.ndarray  # (D,1) their constant spot factor
    dir_colours: np.ndarray  # (3, 3, D)

    @cached_property
    def all_colours(self) -> np.ndarray:
        """(3 terms, 3 RGB, D + L): directional lights first, as _light_terms stacks them."""
        return np.concatenate([self.dir_colours, self.colours], axis=2)

    # What every chunk would otherwise test again (a numpy call costs microseconds; a chunk
    # makes about a hundred of them):
    @cached_property
    def attenuated(self) -> bool:
        """Some positional light has k other than (1, 0, 0)."""
        return bool(np.any(self.k[1:] != 0) or np.any(self.k[0] != 1))

    @cached_property
    def vp_len2(self) -> np.ndarray:
        """(D + L, 1) ‖VP̂‖² as far as it is known per light: 0 for a directional light at
        (0, 0, 0, 0), else 1 (a positional light's is 0 only at the light itself)."""
        return np.concatenate([np.any(self.dir_vp != 0, axis=1, keepdims=True), np.ones((len(self.xyz), 1))])

    @cached_property
    def unit_vp(self) -> bool:
        return bool(np.all(self.vp_len2 == 1.0))

    @classmethod
    def of(cls, lights: list[EyeLight]) -> "_LightBatch":
        # lights with a cone first, so their rows are a slice (a view, not a copy)
        pos = sorted((l for l in lights if not l.directional), key=lambda l: l.spot_cutoff == 180.0)
        dirs = [l for l in lights if l.directional]
        cone = [l.spot_cutoff != 180.0 for l in pos]
        dir_vp = np.array([_normalise(l.position[:3]) for l in dirs]).reshape(-1, 3)
        dir_spot = [_spot_factor(-(l.spot_direction @ vp), l) for l, vp in zip(dirs, dir_vp)]
        return cls(np.array([l.position[:3] / l.position[3] for l in pos]).reshape(-1, 3, 1),
                   np.array([l.attenuation for l in pos]).reshape(-1, 3).T.reshape(3, -1, 1),
                   np.array([l.spot_direction for l in pos]).reshape(-1, 3, 1),
                   np.array([[l.cos_cutoff if c else -np.inf] for l, c in zip(pos, cone)]).reshape(-1, 1),
                   np.array([[l.spot_exponent if c else 0.0] for l, c in zip(pos, cone)]).reshape(-1, 1),
                   sum(cone), _colours(pos), dir_vp, np.array(dir_spot).reshape(-1, 1), _colours(dirs))


def _colours(lights) -> np.ndarray:
    return np.array([[l.ambient, l.diffuse, l.specular] for l in lights]).reshape(-1, 3, 3).transpose(1, 2, 0)


def _spot_factor(cos_axis: float, light: EyeLight) -> float:
    """Eq. 2.5 for one direction; 0⁰ = 1 (§2.1.1)."""
    if light.spot_cutoff == 180.0:
        return 1.0
    cos_spot = max(cos_axis, 0.0)
    return cos_spot ** light.spot_exponent if cos_spot >= light.cos_cutoff else 0.0


def light_vertices(pos: np.ndarray, normal: np.ndarray, lights: list[EyeLight], model: LightModel,
                   mat: FaceMaterial) -> tuple[np.ndarray, np.ndarray]:
    """Unclamped (primary, secondary) RGBA per vertex (N,4) for one face. Under GL_SINGLE_COLOR
    the specular terms go into the primary colour and the secondary is (0,0,0,1)."""
    if np.ndim(mat.shininess):  # glMaterial(GL_SHININESS) per vertex: one pass per value
        return _by_shininess(pos, normal, lights, model, mat)
    n_vert = len(pos)
    separate = model.color_control == "separate_specular"
    # channels first: every row the loop writes is contiguous. Two arrays, not one (2, 4, N), and
    # every row written by the chunks (on their threads) and nowhere else: fresh memory costs a
    # page fault per 4 KiB at its first write (~3 µs each on a VM, a tenth of the time at 1M
    # vertices), and glibc reuses freed blocks of up to 32 MiB (1M vertices' 4 rows) where it maps
    # larger ones afresh at every call
    prim_out, sec_out = np.empty((4, n_vert)), np.empty((4, n_vert))
    alpha = mat.alpha if np.ndim(mat.alpha) else None
    pos, normal = np.asarray(pos, dtype=float), np.asarray(normal, dtype=float)
    batch = _LightBatch.of(lights) if lights else None
    scene_ambient = np.array(model.ambient[:3])

    constant = all(c.ndim == 1 for c in (mat.ambient, mat.diffuse, mat.specular, mat.emission))
    if batch is not None and constant:
        # the material folded into the light colours: (3 RGB, 3 terms · L), one product per chunk
        weights = (batch.all_colours * np.stack([mat.ambient, mat.diffuse, mat.specular])[:, :, None])
        weights = weights.transpose(1, 0, 2).reshape(3, -1)
        n_lights = len(lights)

    def chunk(lo, hi):
        a, d, s, e = (_chunk_of(c, lo, hi) for c in (mat.ambient, mat.diffuse, mat.specular, mat.emission))
        prim = e + a * scene_ambient[:, None]
        prim_out[3, lo:hi] = mat.alpha if alpha is None else alpha[lo:hi]
        sec_out[3, lo:hi] = 1.0  # c_sec's alpha is 1 (§2.14.1); it never reaches a pixel (the colour sum adds RGB)
        if not separate or batch is None:
            sec_out[:3, lo:hi] = 0.0
        if batch is None:
            prim_out[:3, lo:hi] = prim
            return
        # a chunk's transpose stays in cache; transposing whole arrays up front costs more
        terms = _light_terms(np.ascontiguousarray(pos[lo:hi].T), np.ascontiguousarray(normal[lo:hi].T),
                             batch, model.local_viewer, mat.shininess)
        if constant:
            # einsum, not matmul: for (3, 3L) x (3L, n) OpenBLAS wakes its own threads, which
            # fight the chunk threads (10 times slower on a loaded machine, measured)
            flat = terms.reshape(-1, hi - lo)
            if separate:
                np.einsum("ij,jn->in", weights[:, 2 * n_lights:], flat[2 * n_lights:], out=sec_out[:3, lo:hi])
                flat, w = flat[:2 * n_lights], weights[:, :2 * n_lights]
            else:
                w = weights
            lit = np.einsum("ij,jn->in", w, flat, out=prim_out[:3, lo:hi])
            lit += prim
            return
        amb, dif, spe = np.matmul(batch.all_colours, terms)
        prim = prim + a * amb + d * dif
        if separate:
            np.multiply(s, spe, out=sec_out[:3, lo:hi])
        else:
            prim += s * spe
        prim_out[:3, lo:hi] = prim
    # a mesh smaller than two chunks still goes over every thread, in pieces of 2048 or more
    in_chunks(chunk, n_vert, min(CHUNK, max(2048, -(-n_vert // cores()))))
    return prim_out.T, sec_out.T


def _by_shininess(pos, normal, lights, model, mat: FaceMaterial) -> tuple[np.ndarray, np.ndarray]:
    pos, normal = np.asarray(pos, dtype=float), np.asarray(normal, dtype=float)
    out = np.empty((2, len(pos), 4))
    for s in np.unique(mat.shininess):
        idx = np.flatnonzero(mat.shininess == s)
        out[0, idx], out[1, idx] = light_vertices(pos[idx], normal[idx], lights, model, mat.rows(idx, float(s)))
    return out[0], out[1]


def _chunk_of(colour: np.ndarray, lo: int, hi: int) -> np.ndarray:
    """A material colour as (3, 1) for a constant, or (3, n) where it varies per vertex."""
    return colour[:, None] if colour.ndim == 1 else colour[lo:hi].T


def _light_terms(pos: np.ndarray, normal: np.ndarray, b: _LightBatch, local_viewer: bool,
                 shininess: float) -> np.ndarray:
    """Per light l and vertex the weights att·spot·{1, (n⊙VP̂), f·(n⊙ĥ)^s} of a_l, d_l and s_l
    (eq. 2.1), before the light and material colours multiply them: (3 terms, L, n). pos and
    normal are (3, n). All lights share (L, n) arrays, directional ones in the first rows, so
    the half vector, the power and the colour sums run once over all of them; each dot product
    is one einsum pass (x, y, z summed in that order, as a loop would). The zero-length guards
    of the module's policy cost a pass only where a zero length occurs."""
    n_dir, n = len(b.dir_vp), pos.shape[1]
    if local_viewer:
        inv_len = _reciprocal(np.sqrt(np.einsum("kn,kn->n", pos, pos)))
        eye = pos * -inv_len  # ê = -p/‖p‖, zero at the eye itself
        n_e = np.einsum("kn,kn->n", eye, normal)
        e_len2 = 1.0 if inv_len.min() > 0.0 else inv_len > 0.0
    else:
        eye, n_e, e_len2 = None, normal[2], 1.0
    n_vp, vp_e = np.empty((2, n_dir + len(b.xyz), n))
    terms = np.empty((3, n_dir + len(b.xyz), n))  # att·spot, its product with n·VP̂, the specular weight
    factor = terms[0]
    vp_len2, unit_vp = b.vp_len2, b.unit_vp  # ‖VP̂‖²: 1, or 0 for a zero vector
    if n_dir:
        # einsum, not matmul: one directional light makes it a gemv (see rows_times)
        np.einsum("lk,kn->ln", b.dir_vp, normal, out=n_vp[:n_dir])
        if eye is None:
            vp_e[:n_dir] = b.dir_vp[:, 2:]
        else:
            np.einsum("lk,kn->ln", b.dir_vp, eye, out=vp_e[:n_dir])
        factor[:n_dir] = b.dir_spot
    if len(b.xyz):
        vp = b.xyz - pos[None]  # (L,3,n): unnormalised vertex-to-light vectors
        d2 = np.einsum("lkn,lkn->ln", vp, vp)
        d = np.sqrt(d2)
        att = factor[n_dir:]
        if b.attenuated:
            np.multiply(d2, b.k[2], out=att)
            att += np.multiply(d, b.k[1], out=d2)
            att += b.k[0]
            _reciprocal(att)  # attenuation; 0 where the denominator is 0
        else:
            att[:] = 1.0
        inv_d = _reciprocal(d)  # 0 at the light itself: the zero-vector policy
        if inv_d.min() == 0.0:
            vp_len2, unit_vp = np.concatenate([np.broadcast_to(vp_len2[:n_dir], (n_dir, n)), inv_d > 0]), False
        if b.spots:
            cos_spot = np.einsum("lkn,lk->ln", vp[:b.spots], b.spot_direction[:b.spots, :, 0])
            cos_spot *= inv_d[:b.spots]
            np.negative(cos_spot, out=cos_spot)
            np.maximum(cos_spot, 0.0, out=cos_spot)
            for j in range(b.spots):  # eq. 2.5
                inside = cos_spot[j] >= b.cos_cutoff[j]
                if b.spot_exponent[j, 0] == 0.0:  # 0⁰ = 1 (§2.1.1): the cone alone
                    att[j] *= inside
                    continue
                spot = _power(cos_spot[j], b.spot_exponent[j, 0])
                spot *= inside
                att[j] *= spot
        np.einsum("lkn,kn->ln", vp, normal, out=n_vp[n_dir:])
        n_vp[n_dir:] *= inv_d
        if eye is None:
            np.multiply(vp[:, 2], inv_d, out=vp_e[n_dir:])
        else:
            np.einsum("lkn,kn->ln", vp, eye, out=vp_e[n_dir:])
            vp_e[n_dir:] *= inv_d
    _specular_terms(terms, n_vp, vp_e, vp_len2 if not unit_vp else 1.0, n_e, e_len2, shininess)
    return terms


def _reciprocal(x: np.ndarray) -> np.ndarray:
    """1/x in place where x > 0, else 0 (x ≥ 0: lengths and attenuation denominators)."""
    if x.min() > 0.0:
        return np.divide(1.0, x, out=x)
    good = x > 0
    np.divide(good, np.maximum(x, 1e-300, out=x), out=x)
    return x


def _specular_terms(terms, n_vp, vp_e, vp_len2, n_e, e_len2, shininess: float) -> None:
    """Fills terms[1] = att·spot·(n·VP̂)⁺ and terms[2] = att·spot·f·(n·ĥ)^s from n·VP̂ and
    VP̂·e per light and vertex (terms[0] holds att·spot). n_vp and vp_e are overwritten.

    The half vector is never built: with unit VP̂ and e (the eye direction),
    n·ĥ = (n·VP̂ + n·e) / ‖VP̂ + e‖ and ‖VP̂ + e‖² = ‖VP̂‖² + 2 VP̂·e + ‖e‖², where each ‖·‖² is 1,
    or 0 for the zero vectors of the zero-length policy."""
    factor = terms[0]
    h_len2 = np.multiply(vp_e, 2.0, out=vp_e)
    if np.ndim(e_len2) == 0 and np.ndim(vp_len2) == 0:  # both 1: the common case
        h_len2 += 2.0
    else:
        h_len2 += vp_len2
        h_len2 += e_len2
    # a half vector shorter than 1e-12 counts as zero: n·h would be all rounding error
    ndh = n_vp + n_e
    np.maximum(ndh, 0.0, out=ndh)
    # (n·ĥ)^s = ((n·VP̂ + n·e)² / ‖VP̂ + e‖²)^(s/2) where s/2 is a whole number or s none: no
    # square root (4-5 times a product's cost here), and a product fewer in the powering; the
    # squared base is rounded twice, as the root and quotient were, so the error stays ~s ulp
    halve = float(shininess) != int(shininess) or int(shininess) % 2 == 0
    if halve:
        ndh *= ndh
    big = h_len2.min() > 1e-24
    if not big:
        ndh *= h_len2 > 1e-24
        np.maximum(h_len2, 1e-24, out=h_len2)
    ndh /= h_len2 if halve else np.sqrt(h_len2, out=h_len2)
    ndl = np.maximum(n_vp, 0.0, out=n_vp)
    coef = _power(ndh, shininess / 2 if halve else shininess)
    coef *= ndl > 0.0  # f_i of eq. 2.2
    np.multiply(coef, factor, out=terms[2])
    np.multiply(factor, ndl, out=terms[1])


def _power(base: np.ndarray, exponent) -> np.ndarray:
    """base ≥ 0 to a scalar exponent ≥ 0, with 0⁰ = 1 (§2.1.1), without libm's scalar pow
    (14 ns an element here; it was 40 % of the lighting's time).

    Bases below 10^(-300/exponent) are first raised to that floor, so every result, and every
    partial power on the way, stays ≥ 1e-300: no denormals (10 to 40 times slower), and an error
    of 1e-300 is none. An integer exponent k (GL's shininess and spot exponents usually are) goes
    by binary powering: at most 2·log₂k products, each rounded once, so the relative error is
    about (k-1)·2⁻⁵³ at most (1.4e-14 at GL's largest, 128). Any other goes as exp(e·ln b): ln b is within
    one ulp, so e·ln b = y is off by at most (|y| + 1)·2⁻⁵², and exp by one more ulp; results
    lie in [1e-300, 1] (bases ≤ 1: cosines) where |y| ≤ 691, a relative error below 1.6e-13.
    GL asks for about 1e-5 (§2.1.1)."""
    e = float(exponent)
    if e == 0.0:
        return np.ones_like(base)
    b = np.maximum(base, 10.0 ** (-300.0 / e))
    k = int(e)
    if k != e or k > 1 << 16:
        with np.errstate(divide="ignore"):  # a floor of 0 (tiny e): ln 0 = -inf, and exp gives 0
            np.log(b, out=b)
        b *= e
        return np.exp(b, out=b)
    out = None
    while True:  # b holds base^(2^i); out collects the set bits of k
        if k & 1:
            if out is None:
                out = b  # b is squared into a new array below
            else:
                out *= b
        k >>= 1
        if not k:
            return out
        b = b * b if b is out else np.multiply(b, b, out=b)


def clamp(colors: np.ndarray) -> np.ndarray:
    """§2.14.6: lit colours are clamped to [0, 1] only after the whole sum."""
    return np.clip(colors, 0.0, 1.0)
