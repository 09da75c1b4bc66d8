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

import numpy as np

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
        # cos(90°) is 0 exactly; float64 cos would give 6e-17 and lose the boundary point
        return 0.0 if self.spot_cutoff == 90.0 else math.cos(math.radians(self.spot_cutoff))


def eye_light(light: Light, modelview: np.ndarray) -> EyeLight:
    """glLight(GL_POSITION) uses the whole modelview; GL_SPOT_DIRECTION only its upper 3×3
    (GL 2.1 p. 66: not the inverse transpose, whatever old man pages said)."""
    m = np.asarray(modelview, dtype=float)
    return EyeLight(np.array(light.ambient[:3]), np.array(light.diffuse[:3]), np.array(light.specular[:3]),
                    m @ np.array(light.position), _normalise(m[:3, :3] @ np.array(light.spot_direction)),
                    light.spot_exponent, light.spot_cutoff,
                    (light.constant_attenuation, light.linear_attenuation, light.quadratic_attenuation))


def _normalise(v: np.ndarray) -> np.ndarray:
    length = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.divide(v, length, out=np.zeros_like(v), where=length > 0)


def eye_normals(normals: np.ndarray, modelview: np.ndarray, mode: str) -> np.ndarray:
    """§2.11.3: n' = n · M⁻¹ (row vector), then GL_RESCALE_NORMAL or GL_NORMALIZE."""
    m = np.asarray(modelview, dtype=float)
    if np.linalg.det(m) == 0.0:
        return np.zeros_like(normals, dtype=float)
    inv = np.linalg.inv(m)[:3, :3]
    n = np.asarray(normals, dtype=float) @ inv
    if mode == "rescale":
        row = np.linalg.norm(inv[2])
        n = n * (1.0 / row if row > 1e-12 else 1.0)
    elif mode == "normalize":
        n = _normalise(n)
    return n


def eye_positions(positions: np.ndarray, modelview: np.ndarray) -> np.ndarray:
    """Eye-space points, w-divided (lighting is undefined for eye w = 0; those become 0)."""
    p = np.asarray(positions, dtype=float) @ modelview[:3, :3].T + modelview[:3, 3]
    w = np.asarray(positions, dtype=float) @ modelview[3, :3] + modelview[3, 3]
    if np.all(w == 1.0):
        return p
    return np.divide(p, w[:, None], out=np.zeros_like(p), where=w[:, None] != 0)


@dataclass
class FaceMaterial:
    """One face's material as arrays: (3,) constants, or (N,3) where ColorMaterial tracks glColor."""

    ambient: np.ndarray
    diffuse: np.ndarray
    specular: np.ndarray
    emission: np.ndarray
    alpha: np.ndarray | float  # the diffuse alpha, which becomes the lit colour's alpha
    shininess: float


def face_material(material: Material, face: str, color_material: ColorMaterial,
                  colors: np.ndarray | None = None) -> FaceMaterial:
    chans = {}
    alpha = material.diffuse[3]
    for name in ("ambient", "diffuse", "specular", "emission"):
        if colors is not None and color_material.tracks(face, name):
            chans[name] = np.asarray(colors, dtype=float)[:, :3]
            if name == "diffuse":
                alpha = np.asarray(colors, dtype=float)[:, 3]
        else:
            chans[name] = np.array(getattr(material, name)[:3])
    return FaceMaterial(alpha=alpha, shininess=material.shininess, **chans)


CHUNK = 4096  # vertices per pass: with every light at once the temporaries still fit in cache


@dataclass
class _LightBatch:
    """All lights as arrays over a light axis, so one numpy call serves every light.
    A directional light is a 'position' of its unit direction with positional = 0 (so VP is that
    direction everywhere and d = 1); no spot is cos_cutoff = -inf with exponent 0 (spot = 1);
    no attenuation is k = (1, 0, 0)."""

    xyz: np.ndarray  # (L,3,1): w-divided eye position, or the unit direction
    positional: np.ndarray  # (L,1,1) 1.0 or 0.0
    k: np.ndarray  # (3,L,1)
    spot_direction: np.ndarray  # (L,3,1)
    cos_cutoff: np.ndarray  # (L,1)
    spot_exponent: np.ndarray  # (L,1)
    spot_rows: np.ndarray  # indices of the lights with a cone
    colours: np.ndarray  # (3 terms, 3 RGB, L)

    @classmethod
    def of(cls, lights: list[EyeLight]) -> "_LightBatch":
        xyz = [light.position[:3] / light.position[3] if not light.directional else _normalise(light.position[:3])
               for light in lights]
        spot = [light.spot_cutoff != 180.0 for light in lights]
        k = [light.attenuation if not light.directional else (1.0, 0.0, 0.0) for light in lights]
        return cls(np.array(xyz).reshape(-1, 3, 1), np.array([[[0.0 if l.directional else 1.0]] for l in lights]),
                   np.array(k).T.reshape(3, -1, 1), np.array([l.spot_direction for l in lights]).reshape(-1, 3, 1),
                   np.array([[l.cos_cutoff if sp else -np.inf] for l, sp in zip(lights, spot)]),
                   np.array([[l.spot_exponent if sp else 0.0] for l, sp in zip(lights, spot)]),
                   np.flatnonzero(spot),
                   np.array([[l.ambient, l.diffuse, l.specular] for l in lights]).transpose(1, 2, 0))


def light_vertices(pos: np.ndarray, normal: np.ndarray, lights: list[EyeLight], model: LightModel,
                   mat: FaceMaterial) -> tuple[np.ndarray, np.ndarray]:
    """Unclamped (primary, secondary) RGBA per vertex for one face. Under GL_SINGLE_COLOR the
    specular terms go into the primary colour and the secondary is (0,0,0,0)."""
    n_vert = len(pos)
    sums = np.zeros((3, 3, n_vert))  # (ambient, diffuse, specular) light sums, RGB, per vertex
    if lights:
        batch = _LightBatch.of(lights)
        for lo in range(0, n_vert, CHUNK):
            hi = min(lo + CHUNK, n_vert)
            sums[:, :, lo:hi] = _light_sums(np.ascontiguousarray(pos[lo:hi].T, dtype=float),
                                            np.ascontiguousarray(normal[lo:hi].T, dtype=float), batch,
                                            model.local_viewer, mat.shininess)
    amb, dif, spe = (sums[i].T for i in range(3))
    prim = mat.emission + mat.ambient * np.array(model.ambient[:3]) + mat.ambient * amb + mat.diffuse * dif
    spec = mat.specular * spe
    alpha = np.broadcast_to(np.asarray(mat.alpha, dtype=float), (n_vert,))[:, None]
    if model.color_control == "separate_specular":
        return np.hstack([prim, alpha]), np.hstack([spec, np.zeros((n_vert, 1))])
    return np.hstack([prim + spec, alpha]), np.zeros((n_vert, 4))


def _light_sums(pos: np.ndarray, normal: np.ndarray, b: _LightBatch, local_viewer: bool,
                shininess: float) -> np.ndarray:
    """Σ over lights of att·spot·{a_l, (n⊙VP̂)·d_l, f·(n⊙ĥ)^s·s_l}, before the material
    multiplies them. pos and normal are (3, n); per-light arrays are (L, n).

    The half vector is never built: with unit VP̂ and e (the eye direction),
    n·ĥ = (n·VP̂ + n·e) / ‖VP̂ + e‖ and ‖VP̂ + e‖² = ‖VP̂‖² + 2 VP̂·e + ‖e‖², where each ‖·‖² is 1,
    or 0 for the zero vectors of the zero-length policy."""
    vp = b.xyz - b.positional * pos[None]  # (L,3,n): unnormalised vertex-to-light vectors
    d2 = vp[:, 0] ** 2 + vp[:, 1] ** 2 + vp[:, 2] ** 2
    d = np.sqrt(d2)
    inv_d = (d > 0) / np.maximum(d, 1e-300)  # 0 at the light itself: the zero-vector policy
    denom = b.k[0] + b.k[1] * d + b.k[2] * d2
    factor = (denom > 0) / np.maximum(denom, 1e-300)  # attenuation; 0 where the denominator is 0
    if len(b.spot_rows):
        r = b.spot_rows
        s = b.spot_direction[r]
        cos_spot = np.maximum(-(s[:, 0] * vp[r, 0] + s[:, 1] * vp[r, 1] + s[:, 2] * vp[r, 2]) * inv_d[r], 0.0)
        # eq. 2.5 for directional lights too (GL has no exemption for w = 0); 0⁰ = 1 (§2.1.1)
        factor[r] *= _power(cos_spot, b.spot_exponent[r]) * (cos_spot >= b.cos_cutoff[r])
    n_vp = (vp[:, 0] * normal[0] + vp[:, 1] * normal[1] + vp[:, 2] * normal[2]) * inv_d
    if local_viewer:
        eye = _normalise_columns(-pos)
        n_e = eye[0] * normal[0] + eye[1] * normal[1] + eye[2] * normal[2]
        e_len2 = (eye[0] != 0) | (eye[1] != 0) | (eye[2] != 0)
        vp_e = (vp[:, 0] * eye[0] + vp[:, 1] * eye[1] + vp[:, 2] * eye[2]) * inv_d
    else:
        n_e, e_len2, vp_e = normal[2], 1.0, vp[:, 2] * inv_d
    h_len2 = (inv_d > 0) + 2.0 * vp_e + e_len2
    # a half vector shorter than 1e-12 counts as zero: n·h would be all rounding error
    ndh = np.maximum(n_vp + n_e, 0.0) * ((h_len2 > 1e-24) / np.sqrt(np.maximum(h_len2, 1e-24)))
    ndl = np.maximum(n_vp, 0.0)
    coef = _power(ndh, np.float64(shininess)) * (ndl > 0.0)  # f_i of eq. 2.2
    return np.stack([b.colours[0] @ factor, b.colours[1] @ (factor * ndl), b.colours[2] @ (factor * coef)])


def _power(base: np.ndarray, exponent: np.ndarray) -> np.ndarray:
    """base ≥ 0 to the exponent, with 0⁰ = 1 (§2.1.1). Bases below 10^(-300/exponent) are raised
    to that floor, so results stay ≥ 1e-300: pow of 0 or results in the denormal range run
    10 to 40 times slower, and an error of 1e-300 is no error at all."""
    with np.errstate(divide="ignore"):
        floor = np.where(exponent > 0, 10.0 ** (-300.0 / np.maximum(exponent, 1e-300)), 0.0)
    return np.power(np.maximum(base, floor), exponent)


def _normalise_columns(v: np.ndarray) -> np.ndarray:
    length = np.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    return np.divide(v, length, out=np.zeros_like(v), where=length > 0)


def clamp(colors: np.ndarray) -> np.ndarray:
    """§2.14.6: lit colours are clamped to [0, 1] only after the whole sum."""
    return np.clip(colors, 0.0, 1.0)
