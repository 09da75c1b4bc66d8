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


def light_vertices(pos: np.ndarray, normal: np.ndarray, lights: list[EyeLight], model: LightModel,
                   mat: FaceMaterial) -> tuple[np.ndarray, np.ndarray]:
    """Unclamped (primary, secondary) RGBA per vertex for one face. Under GL_SINGLE_COLOR the
    specular terms go into the primary colour and the secondary is (0,0,0,alpha 0)."""
    n_vert = len(pos)
    prim = np.broadcast_to(mat.emission + mat.ambient * np.array(model.ambient[:3]), (n_vert, 3)).copy()
    spec = np.zeros((n_vert, 3))
    to_eye = _normalise(-pos) if model.local_viewer else None
    for light in lights:
        vp, att = _light_vector(pos, light)
        spot = _spot(vp, light)
        factor = None if spot is None and np.isscalar(att) else att * (1.0 if spot is None else spot)
        ndl = np.maximum(np.einsum("ij,ij->i", normal, vp) if vp.ndim == 2 else normal @ vp, 0.0)
        half = _normalise(vp + (to_eye if to_eye is not None else np.array([0.0, 0.0, 1.0])))
        ndh = np.maximum(np.einsum("ij,ij->i", normal, half) if half.ndim == 2 else normal @ half, 0.0)
        # f_i of eq. 2.2, and 0⁰ = 1 (§2.1.1) through numpy's power
        specular_coef = np.where(ndl > 0.0, np.power(ndh, mat.shininess), 0.0)
        amb = mat.ambient * light.ambient
        dif = mat.diffuse * light.diffuse
        lit = amb + ndl[:, None] * dif
        s = specular_coef[:, None] * (mat.specular * light.specular)
        if factor is not None:
            factor = np.broadcast_to(factor, (n_vert,))[:, None]
            lit, s = factor * lit, factor * s
        prim += lit
        spec += s
    alpha = np.broadcast_to(np.asarray(mat.alpha, dtype=float), (n_vert,))[:, None]
    if model.color_control == "separate_specular":
        return np.hstack([prim, alpha]), np.hstack([spec, np.zeros((n_vert, 1))])
    return np.hstack([prim + spec, alpha]), np.zeros((n_vert, 4))


def _light_vector(pos: np.ndarray, light: EyeLight):
    """VP̂ (unit vector from the vertex to the light) and the distance attenuation."""
    if light.directional:
        return _normalise(light.position[:3]), 1.0
    vp = light.position[:3] / light.position[3] - pos
    d2 = np.einsum("ij,ij->i", vp, vp)
    d = np.sqrt(d2)
    vp = np.divide(vp, d[:, None], out=np.zeros_like(vp), where=d[:, None] > 0)
    k0, k1, k2 = light.attenuation
    if (k0, k1, k2) == (1.0, 0.0, 0.0):
        return vp, 1.0
    denom = k0 + k1 * d + k2 * d2
    att = np.divide(1.0, denom, out=np.zeros_like(denom), where=denom > 0)
    return vp, att


def _spot(vp: np.ndarray, light: EyeLight):
    """Eq. 2.5; it applies to directional lights too (GL has no exemption for w = 0)."""
    if light.spot_cutoff == 180.0:
        return None
    cos_spot = np.maximum(-(vp @ light.spot_direction), 0.0)
    return np.where(cos_spot >= light.cos_cutoff, np.power(cos_spot, light.spot_exponent), 0.0)


def clamp(colors: np.ndarray) -> np.ndarray:
    """§2.14.6: lit colours are clamped to [0, 1] only after the whole sum."""
    return np.clip(colors, 0.0, 1.0)
