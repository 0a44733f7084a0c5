"""Lights and the VRML97 lighting equation, vectorised over pixels (or points).

ISO/IEC 14772-1 §4.14.4 (fog omitted — no Fog node reaches the renderer)::

    I_rgb = O_Ergb + Σ_i on_i · att_i · spot_i · I_Lrgb,i · (ambient_i + diffuse_i + specular_i)
    ambient_i  = I_ia · O_Drgb · O_a                (O_a = material ambientIntensity)
    diffuse_i  = I_i · O_Drgb · (N · L)
    specular_i = I_i · O_Srgb · (N · (L + V)/|L + V|) ^ (shininess · 128)
    att_i      = 1 / max(c1 + c2·dL + c3·dL², 1)    (point and spot lights; else 1)
    spot_i     = 1 if spotAngle <= beamWidth, 0 if spotAngle >= cutOffAngle,
                 else (spotAngle − cutOffAngle)/(beamWidth − cutOffAngle)
    on_i       = 1 if dL <= radius (point and spot lights), else 0

Choices where the standard is silent (documented in ``docs/decisions.md`` terms):

* ``N · L`` is clamped at 0, and the specular term is 0 where ``N · L <= 0``
  (no highlight on the unlit side); ``N · H`` is clamped at 0.
* ``beamWidth > cutOffAngle`` behaves as ``beamWidth = cutOffAngle`` (VRML97 says so).
* Two-sided lighting (non-solid geometry): the normal is flipped toward the viewer.
* The result is split into ``diffuse_lit`` (emissive + ambient + diffuse) and
  ``specular`` so MultiTexture's DIFFUSE and SPECULAR sources can use each.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial
from typing import Callable, Sequence

import numpy as np

from pyafx.drawables import Material
from pyafx.draw.camera import Camera


@dataclass
class DirectionalLight:
    """VRML DirectionalLight (world space); direction is where the light travels."""

    direction: tuple = (0.0, 0.0, -1.0)
    color: tuple = (1.0, 1.0, 1.0)
    intensity: float = 1.0
    ambient_intensity: float = 0.0
    on: bool = True


@dataclass
class PointLight:
    """VRML PointLight (world space)."""

    location: tuple = (0.0, 0.0, 0.0)
    color: tuple = (1.0, 1.0, 1.0)
    intensity: float = 1.0
    ambient_intensity: float = 0.0
    attenuation: tuple = (1.0, 0.0, 0.0)
    radius: float = 100.0
    on: bool = True


@dataclass
class SpotLight:
    """VRML SpotLight (world space); angles in radians."""

    location: tuple = (0.0, 0.0, 0.0)
    direction: tuple = (0.0, 0.0, -1.0)
    color: tuple = (1.0, 1.0, 1.0)
    intensity: float = 1.0
    ambient_intensity: float = 0.0
    attenuation: tuple = (1.0, 0.0, 0.0)
    radius: float = 100.0
    beam_width: float = 1.570796
    cut_off_angle: float = 0.785398
    on: bool = True


Light = DirectionalLight | PointLight | SpotLight


def headlight(camera: Camera) -> DirectionalLight:
    """The NavigationInfo headlight: a white directional light along the view axis.

    Examples
    --------
    >>> headlight(Camera()).direction
    (0.0, 0.0, -1.0)
    """
    d = camera.rotation @ np.array([0.0, 0.0, -1.0])
    return DirectionalLight(direction=tuple(float(v) for v in d), intensity=1.0, ambient_intensity=0.0)


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise dot product of (M, 3) arrays, or of (M, 3) with one (3,) vector."""
    if b.ndim == 1:
        return a @ b
    return np.einsum("ij,ij->i", a, b)


def _unit(v: np.ndarray) -> np.ndarray:
    v = np.asarray(v, np.float32)
    if v.ndim == 1:
        return v / np.float32(max(float(np.sqrt(v @ v)), 1e-30))
    return v / np.maximum(np.sqrt(_dot(v, v)), np.float32(1e-30))[:, None]


def view_vectors(positions: np.ndarray, eye, view_dir=None) -> np.ndarray:
    """Unit vectors from surface points toward the viewer, ``(M, 3) float32``.

    ``view_dir`` (the camera's forward axis) is used instead of ``eye`` for
    orthographic cameras, where every view ray is parallel.
    """
    if view_dir is not None:
        v = -np.asarray(view_dir, np.float32)
        v = v / max(float(np.linalg.norm(v)), 1e-30)
        return np.broadcast_to(v, positions.shape).astype(np.float32)
    return _unit(np.asarray(eye, np.float32) - positions).astype(np.float32)


def light_vrml97(positions: np.ndarray, normals: np.ndarray, view: np.ndarray,
                 material: Material, lights: Sequence[Light],
                 diffuse_color: np.ndarray | None = None, *,
                 two_sided: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Evaluate the VRML97 lighting equation at M surface points.

    Parameters
    ----------
    positions : (M, 3) float32
        World-space surface points.
    normals : (M, 3) float32
        Surface normals (renormalised here).
    view : (M, 3) float32
        Unit vectors toward the viewer (:func:`view_vectors`).
    material : Material
    lights : sequence of DirectionalLight / PointLight / SpotLight
    diffuse_color : (M, 3) float32, optional
        Per-point ``O_Drgb`` replacing ``material.diffuse`` (vertex colour,
        RGB texture, intensity × colour — VRML97 Table 4.5).
    two_sided : bool
        Flip normals that face away from the viewer.

    Returns
    -------
    diffuse_lit : (M, 3) float32
        Emissive + ambient + diffuse terms (unclamped).
    specular : (M, 3) float32
        Specular term (unclamped).

    Examples
    --------
    >>> import numpy as np
    >>> from pyafx.drawables import Material
    >>> p = np.zeros((1, 3), np.float32); n = np.array([[0, 0, 1]], np.float32)
    >>> d, s = light_vrml97(p, n, n, Material(diffuse=(1, 0.5, 0)), [DirectionalLight()])
    >>> d.round(3).tolist(), s.tolist()
    ([[1.0, 0.5, 0.0]], [[0.0, 0.0, 0.0]])
    """
    P = np.asarray(positions, np.float32).reshape(-1, 3)
    M = len(P)
    N = _unit(np.asarray(normals, np.float32).reshape(-1, 3))
    V = np.asarray(view, np.float32).reshape(-1, 3)
    if two_sided:
        N = N * np.where(_dot(N, V) < 0, np.float32(-1), np.float32(1))[:, None]
    OD = (np.broadcast_to(np.asarray(material.diffuse, np.float32), (M, 3)) if diffuse_color is None
          else np.asarray(diffuse_color, np.float32).reshape(-1, 3))
    OS = np.asarray(material.specular, np.float32)
    Oa = np.float32(material.ambient_intensity)
    exponent = np.float32(material.shininess * 128.0)
    diffuse = np.empty((M, 3), np.float32)
    diffuse[:] = np.asarray(material.emissive, np.float32)
    specular = np.zeros((M, 3), np.float32)
    want_spec = bool(np.any(OS > 0))
    for light in lights:
        if not light.on:
            continue
        IL = np.asarray(light.color, np.float32)
        if isinstance(light, DirectionalLight):
            L = _unit(-np.asarray(light.direction, np.float32))  # (3,): the same everywhere
            factor = None  # on · att · spot = 1 everywhere
        else:
            to_light = np.asarray(light.location, np.float32) - P
            dL = np.sqrt(_dot(to_light, to_light))
            L = to_light / np.maximum(dL, np.float32(1e-30))[:, None]
            c1, c2, c3 = (np.float32(a) for a in light.attenuation)
            factor = np.float32(1) / np.maximum(c1 + (c2 + c3 * dL) * dL, np.float32(1))
            factor[dL > light.radius] = 0
            if isinstance(light, SpotLight):
                factor *= _spot_factor(L, light)
            if not np.any(factor):
                continue
        NL = _dot(N, L)
        # per-point scalar of the ambient + diffuse terms, times O_D and I_L below
        k = np.maximum(NL, np.float32(0)) * np.float32(light.intensity)
        k += np.float32(light.ambient_intensity) * Oa
        if factor is not None:
            k *= factor
        diffuse += (k[:, None] * OD) * IL
        if want_spec:
            Hv = _unit(L + V)
            NH = np.maximum(_dot(N, Hv), np.float32(0))
            sp = np.power(NH, exponent)
            sp[NL <= 0] = 0
            sp *= np.float32(light.intensity)
            if factor is not None:
                sp *= factor
            specular += sp[:, None] * (OS * IL)
    return diffuse, specular


def _spot_factor(L: np.ndarray, light: SpotLight) -> np.ndarray:
    """VRML97 spot term: 1 inside the beam, 0 beyond the cut-off, linear between."""
    S = _unit(np.asarray(light.direction, np.float64))
    angle = np.arccos(np.clip(-(L @ S), -1.0, 1.0))
    cut = float(light.cut_off_angle)
    beam = min(float(light.beam_width), cut)
    out = np.where(angle <= beam, 1.0, 0.0)
    if cut > beam:
        mid = (angle > beam) & (angle < cut)
        out = np.where(mid, (angle - cut) / (beam - cut), out)
    out = np.where(angle >= cut, 0.0, out)
    return out.astype(np.float32)


#: Material used to light DIBR samples: their colour is the diffuse colour,
#: VRML's default ambientIntensity 0.2, no specular, no emission.
POINT_MATERIAL = Material(diffuse=(1.0, 1.0, 1.0), ambient_intensity=0.2,
                          specular=(0.0, 0.0, 0.0), emissive=(0.0, 0.0, 0.0), shininess=0.2)


def shade_points(positions: np.ndarray, normals: np.ndarray, colors: np.ndarray,
                 lights: Sequence[Light], eye, material: Material = POINT_MATERIAL) -> np.ndarray:
    """Light captured-colour samples (DIBR surfels), two-sided.

    The sample colour is used as ``O_Drgb`` with :data:`POINT_MATERIAL`
    (ambientIntensity 0.2, no specular); alpha is kept. Usable as the splatter's
    ``shade`` callback through :func:`make_point_shader`.

    Parameters
    ----------
    positions : (N, 3) float32
    normals : (N, 3) float32
    colors : (N, 4) float32
    lights : sequence of lights
    eye : (3,) world-space eye position

    Returns
    -------
    (N, 4) float32, RGB clamped to [0, 1].

    Examples
    --------
    >>> import numpy as np
    >>> c = shade_points(np.zeros((1, 3)), [[0, 0, 1]], [[1, 1, 1, 1]],
    ...                  [DirectionalLight(direction=(0, 0, -1))], eye=(0, 0, 5))
    >>> c.round(3).tolist()
    [[1.0, 1.0, 1.0, 1.0]]
    """
    P = np.asarray(positions, np.float32).reshape(-1, 3)
    C = np.asarray(colors, np.float32).reshape(-1, 4)
    V = view_vectors(P, eye)
    d, s = light_vrml97(P, normals, V, material, lights, C[:, :3], two_sided=True)
    out = np.empty_like(C)
    out[:, :3] = np.clip(d + s, 0.0, 1.0)
    out[:, 3] = C[:, 3]
    return out


def make_point_shader(lights: Sequence[Light], eye) -> Callable:
    """``shade(positions, normals, colors) -> colors`` for ``splat.py``.

    Examples
    --------
    >>> shade = make_point_shader([DirectionalLight()], eye=(0, 0, 5))
    >>> shade([[0, 0, 0]], [[0, 0, 1]], [[0.5, 0.5, 0.5, 1]]).round(2).tolist()
    [[0.5, 0.5, 0.5, 1.0]]
    """
    return partial(shade_points, lights=list(lights), eye=eye)
