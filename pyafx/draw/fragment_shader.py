"""The fused fragment shader: interpolate, texture, light in one pass per fragment.

For a lit mesh with no texture or one VRML97 texture (ISO/IEC 14772-1 Table 4.5),
:func:`shade_fused` computes each visible fragment's colour in one parallel numba
loop: interpolate position, normal, vertex colour and texture coordinates (and the
coordinates' screen derivatives) at the fragment, take the trilinear texture sample
(the texture kernel's own :func:`~pyafx.drawables.texture._sample_one`), apply the
texture-to-material rule and the VRML97 lighting equation of
:mod:`pyafx.draw.shading` for every light, clamp. This is what a GPU's fragment
shader does after the depth test; the staged path
(:func:`pyafx.draw.mesh_draw.shade_fragments_staged`: one kernel or numpy
expression per attribute, sample and light, each a pass over all fragments with
its own temporaries) stays as its slow twin and as the general path for
MultiTexture (issue 25: the staged lighting alone took 235 ms of a 678 ms frame
of 600k fragments, the fused shader all of it in about 50).

Lights and the material are packed into float64 rows (:func:`pack_lights`,
:func:`pack_material`) so that one compiled signature serves every scene.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from pyafx.base.numba_cache import njit, parallel_chunks, prange  # numba itself: on first call
from pyafx.draw.shading import DirectionalLight, Light, SpotLight
from pyafx.drawables import Material
from pyafx.drawables.texture import Texture, _sample_one

__all__ = ["pack_lights", "pack_material", "shade_fused"]

#: Columns of a packed light row (:func:`pack_lights`).
_KIND, _RGB, _INTENSITY, _AMBIENT, _VEC, _ATT, _RADIUS, _SPOT_DIR, _BEAM, _CUT = 0, 1, 4, 5, 6, 9, 12, 13, 16, 17
LIGHT_COLUMNS = 18
#: Light kinds in column 0.
DIRECTIONAL, POINT, SPOT = 0.0, 1.0, 2.0


def pack_lights(lights: Sequence[Light]) -> np.ndarray:
    """The lights that are on as ``(K, 18) float64`` rows for the fused shader.

    Row: kind (0 directional, 1 point, 2 spot), colour (3), intensity, ambient
    intensity, the unit vector toward a directional light or the location (3),
    attenuation (3), radius, the spot's unit direction (3), beam width clamped to
    the cut-off angle (VRML97: a wider beam is the cut-off), cut-off angle.

    Examples
    --------
    >>> (pack_lights([DirectionalLight(direction=(0, 0, -2))])[0, 6:9] + 0.0).tolist()
    [0.0, 0.0, 1.0]
    """
    rows = []
    for light in lights:
        if not light.on:
            continue
        r = np.zeros(LIGHT_COLUMNS)
        r[_RGB:_RGB + 3] = light.color
        r[_INTENSITY] = light.intensity
        r[_AMBIENT] = light.ambient_intensity
        if isinstance(light, DirectionalLight):
            r[_KIND] = DIRECTIONAL
            d = -np.asarray(light.direction, np.float64)
            r[_VEC:_VEC + 3] = d / max(float(np.linalg.norm(d)), 1e-30)
        else:
            r[_KIND] = SPOT if isinstance(light, SpotLight) else POINT
            r[_VEC:_VEC + 3] = light.location
            r[_ATT:_ATT + 3] = light.attenuation
            r[_RADIUS] = light.radius
            if isinstance(light, SpotLight):
                s = np.asarray(light.direction, np.float64)
                r[_SPOT_DIR:_SPOT_DIR + 3] = s / max(float(np.linalg.norm(s)), 1e-30)
                r[_CUT] = light.cut_off_angle
                r[_BEAM] = min(float(light.beam_width), float(light.cut_off_angle))
        rows.append(r)
    return np.array(rows, np.float64).reshape(-1, LIGHT_COLUMNS)


def pack_material(material: Material) -> np.ndarray:
    """``(13,) float64``: emissive (3), diffuse (3), specular (3), ambient intensity,
    specular exponent (shininess × 128), 1 − transparency, 1 if any specular colour.

    Examples
    --------
    >>> pack_material(Material(shininess=0.5, transparency=0.25))[10:].tolist()
    [64.0, 0.75, 0.0]
    """
    spec = np.asarray(material.specular, np.float64)
    return np.concatenate([material.emissive, material.diffuse, spec,
                           [material.ambient_intensity, material.shininess * 128.0,
                            1.0 - material.transparency, float(np.any(spec > 0))]]).astype(np.float64)


@njit(cache=True, inline="always")
def _lerp(attr, i, c, b1, b2):
    a0 = np.float64(attr[i, c])
    return a0 + (np.float64(attr[i + 1, c]) - a0) * b1 + (np.float64(attr[i + 2, c]) - a0) * b2


@njit(cache=True, inline="always")
def _unit3(x, y, z):
    # one division and three products, not three divisions (within 1 ulp of x / n)
    inv = 1.0 / max(np.sqrt(x * x + y * y + z * z), 1e-30)
    return x * inv, y * inv, z * inv


@njit(cache=True, parallel=True)
def _shade_kernel(sel, prim, bary, dbary, pos, nrm, cols, uvs, flat, offs, widths, heights, tt,
                  flags, lod_bias, mat, lights, eye, view_dir, out):
    # flags: has_colors, has_texture, n_components, repeat_s, repeat_t, use_lod,
    #        two_sided, orthographic (0/1 each; n_components 1..4)
    has_c = flags[0] != 0
    has_t = flags[1] != 0
    n_comp = flags[2]
    rs = flags[3] != 0
    rt = flags[4] != 0
    use_lod = flags[5] != 0
    two_sided = flags[6] != 0
    ortho = flags[7] != 0
    want_spec = mat[12] != 0.0
    exponent32 = np.float32(mat[10])
    for m in prange(sel.shape[0]):
        p = sel[m]
        i = 3 * np.int64(prim[p])
        b1 = np.float64(bary[p, 0])
        b2 = np.float64(bary[p, 1])
        # O_D and alpha (Table 4.5): vertex colour or material diffuse, then the texture
        if has_c:
            br = _lerp(cols, i, 0, b1, b2); bg = _lerp(cols, i, 1, b1, b2)
            bb = _lerp(cols, i, 2, b1, b2)
            alpha = mat[11] * _lerp(cols, i, 3, b1, b2)
        else:
            br = mat[3]; bg = mat[4]; bb = mat[5]
            alpha = mat[11]
        if has_t:
            s0 = _lerp(uvs, i, 0, b1, b2)
            t0 = _lerp(uvs, i, 1, b1, b2)
            s = tt[0, 0] * s0 + tt[0, 1] * t0 + tt[0, 2]
            t = tt[1, 0] * s0 + tt[1, 1] * t0 + tt[1, 2]
            d0 = d1 = d2 = d3 = 0.0
            if use_lod:
                es1 = np.float64(uvs[i + 1, 0]) - uvs[i, 0]; es2 = np.float64(uvs[i + 2, 0]) - uvs[i, 0]
                et1 = np.float64(uvs[i + 1, 1]) - uvs[i, 1]; et2 = np.float64(uvs[i + 2, 1]) - uvs[i, 1]
                sx = es1 * dbary[p, 0] + es2 * dbary[p, 1]; tx = et1 * dbary[p, 0] + et2 * dbary[p, 1]
                sy = es1 * dbary[p, 2] + es2 * dbary[p, 3]; ty = et1 * dbary[p, 2] + et2 * dbary[p, 3]
                d0 = tt[0, 0] * sx + tt[0, 1] * tx; d1 = tt[1, 0] * sx + tt[1, 1] * tx
                d2 = tt[0, 0] * sy + tt[0, 1] * ty; d3 = tt[1, 0] * sy + tt[1, 1] * ty
            for c in range(4):
                out[m, c] = 0.0
            _sample_one(flat, offs, widths, heights, s, t, d0, d1, d2, d3, use_lod, rs, rt, lod_bias,
                        out, m)
            if n_comp >= 3:         # RGB(A) replaces the diffuse colour
                br = np.float64(out[m, 0]); bg = np.float64(out[m, 1]); bb = np.float64(out[m, 2])
            else:                   # intensity modulates it
                g = np.float64(out[m, 0])
                br *= g; bg *= g; bb *= g
            if n_comp == 2 or n_comp == 4:
                alpha = np.float64(out[m, 3])
        # geometry at the fragment
        px = _lerp(pos, i, 0, b1, b2); py = _lerp(pos, i, 1, b1, b2); pz = _lerp(pos, i, 2, b1, b2)
        nx, ny, nz = _unit3(_lerp(nrm, i, 0, b1, b2), _lerp(nrm, i, 1, b1, b2), _lerp(nrm, i, 2, b1, b2))
        if ortho:
            vx = view_dir[0]; vy = view_dir[1]; vz = view_dir[2]
        else:
            vx, vy, vz = _unit3(eye[0] - px, eye[1] - py, eye[2] - pz)
        if two_sided and nx * vx + ny * vy + nz * vz < 0.0:
            nx = -nx; ny = -ny; nz = -nz
        dr = mat[0]; dg = mat[1]; db = mat[2]
        sr = 0.0; sg = 0.0; sb = 0.0
        for k in range(lights.shape[0]):
            kind = lights[k, 0]
            if kind == 0.0:
                lx = lights[k, 6]; ly = lights[k, 7]; lz = lights[k, 8]
                factor = 1.0
            else:
                tx_ = lights[k, 6] - px; ty_ = lights[k, 7] - py; tz_ = lights[k, 8] - pz
                dl = np.sqrt(tx_ * tx_ + ty_ * ty_ + tz_ * tz_)
                inv = 1.0 / max(dl, 1e-30)
                lx = tx_ * inv; ly = ty_ * inv; lz = tz_ * inv
                factor = 1.0 / max(lights[k, 9] + (lights[k, 10] + lights[k, 11] * dl) * dl, 1.0)
                if dl > lights[k, 12]:
                    factor = 0.0
                if kind == 2.0:
                    cosang = -(lx * lights[k, 13] + ly * lights[k, 14] + lz * lights[k, 15])
                    angle = np.arccos(min(max(cosang, -1.0), 1.0))
                    beam = lights[k, 16]; cut = lights[k, 17]
                    if angle >= cut:
                        factor = 0.0
                    elif angle > beam:         # cut > beam here
                        factor *= (angle - cut) / (beam - cut)
                if factor == 0.0:
                    continue
            nl = nx * lx + ny * ly + nz * lz
            kd = (max(nl, 0.0) * lights[k, 4] + lights[k, 5] * mat[9]) * factor
            dr += kd * br * lights[k, 1]; dg += kd * bg * lights[k, 2]; db += kd * bb * lights[k, 3]
            if want_spec and nl > 0.0:
                hx, hy, hz = _unit3(lx + vx, ly + vy, lz + vz)
                nh = max(nx * hx + ny * hy + nz * hz, 0.0)
                # float32 pow (powf) costs half of float64's; the staged path is float32 too
                sp = np.float64(np.float32(nh) ** exponent32) * lights[k, 4] * factor
                sr += sp * mat[6] * lights[k, 1]; sg += sp * mat[7] * lights[k, 2]
                sb += sp * mat[8] * lights[k, 3]
        out[m, 0] = min(max(dr + sr, 0.0), 1.0)
        out[m, 1] = min(max(dg + sg, 0.0), 1.0)
        out[m, 2] = min(max(db + sb, 0.0), 1.0)
        out[m, 3] = min(max(alpha, 0.0), 1.0)


def shade_fused(sel: np.ndarray, prim: np.ndarray, bary: np.ndarray, dbary: np.ndarray | None, *,
                positions: np.ndarray, normals: np.ndarray, colors: np.ndarray | None,
                texcoords: np.ndarray | None, texture: Texture | None, transform: np.ndarray | None,
                material: Material, lights: Sequence[Light], eye, view_dir=None,
                two_sided: bool = False, lod_bias: float = 0.0) -> np.ndarray:
    """Lit (and textured) colour of the fragments at pixels ``sel``: straight RGBA in [0, 1].

    Parameters
    ----------
    sel : (M,) int
        The fragments: indices into ``prim`` / ``bary`` / ``dbary`` (flat pixel
        indices of a G-buffer, or ``arange(M)`` for gathered planes).
    prim : (P,) int32
        Triangle per pixel.
    bary, dbary : (P, 2) and (P, 4) float32
        Perspective-correct ``(b1, b2)`` and their screen derivatives (None: no mip
        filtering).
    positions, normals : (T*3, 3) float32
        Per corner, world space.
    colors : (T*3, 4) float32 or None
        Per-corner RGBA (replaces the material's diffuse colour and scales its alpha).
    texcoords, texture, transform
        One VRML97 texture, its per-corner ``(s, t)`` and its 3×3 TextureTransform
        (None: identity); ``texture`` None: untextured.
    material : Material
    lights : sequence of lights (world space; the headlight included if on)
    eye : (3,) eye position; ``view_dir`` the forward axis for orthographic cameras.
    two_sided : bool
        Flip normals facing away from the viewer (non-solid geometry).

    Returns
    -------
    (M, 4) float32

    Examples
    --------
    >>> import numpy as np
    >>> P = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32)
    >>> N = np.tile(np.float32([0, 0, 1]), (3, 1))
    >>> rgba = shade_fused(np.array([0]), np.array([0], np.int32), np.float32([[0.2, 0.2]]), None,
    ...                    positions=P, normals=N, colors=None, texcoords=None, texture=None,
    ...                    transform=None, material=Material(diffuse=(1, 0.5, 0)),
    ...                    lights=[DirectionalLight()], eye=(0, 0, 5))
    >>> rgba.round(3).tolist()
    [[1.0, 0.5, 0.0, 1.0]]
    """
    sel = np.ascontiguousarray(sel, np.int64)
    prim = np.ascontiguousarray(prim, np.int32).reshape(-1)
    bary = np.ascontiguousarray(bary, np.float32).reshape(-1, 2)
    use_lod = dbary is not None and texture is not None
    dbary = (np.ascontiguousarray(dbary, np.float32).reshape(-1, 4) if use_lod
             else np.zeros((1, 4), np.float32))
    f32 = lambda a, c: np.ascontiguousarray(a, np.float32).reshape(-1, c)
    cols = f32(colors, 4) if colors is not None else np.zeros((1, 4), np.float32)
    if texture is not None:
        flat, offs, widths, heights, _ = texture._pack()
        uvs = f32(texcoords, 2)
        n_comp, rs, rt = texture.n_components, texture.repeat_s, texture.repeat_t
    else:
        flat, offs = np.zeros((1, 4), np.float32), np.zeros(1, np.int64)
        widths = heights = np.ones(1, np.int64)
        uvs, n_comp, rs, rt = np.zeros((1, 2), np.float32), 4, False, False
    tt = np.eye(3) if transform is None else np.asarray(transform, np.float64)
    flags = np.array([colors is not None, texture is not None, n_comp, rs, rt, use_lod, two_sided,
                      view_dir is not None], np.int64)
    if view_dir is not None:
        v = -np.asarray(view_dir, np.float64)
        vd = v / max(float(np.linalg.norm(v)), 1e-30)
    else:
        vd = np.zeros(3)
    out = np.empty((len(sel), 4), np.float32)
    args = (sel, prim, bary, dbary, f32(positions, 3), f32(normals, 3), cols, uvs, flat, offs,
            widths, heights, np.ascontiguousarray(tt), flags, float(lod_bias), pack_material(material),
            pack_lights(lights), np.asarray(eye, np.float64).reshape(3), vd, out)
    with parallel_chunks(4096):     # fragments cost unevenly; a loaded machine too
        _shade_kernel(*args)
    return out
