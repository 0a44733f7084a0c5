"""Textures: images in VRML orientation, mip pyramids, bilinear/trilinear sampling.

A :class:`Texture` holds an ``(H, W, 4) float32`` RGBA image in [0, 1] in **VRML
orientation**: row 0 of the array is the *bottom* of the picture (``t = 0``),
column 0 its left edge (``s = 0``). Texture coordinate ``(s, t)`` maps to the
continuous texel position ``(s·W, t·H)``; texel ``(i, j)`` has its centre at
``((i + 0.5)/W, (j + 0.5)/H)``.

Minification is handled with a mip pyramid (area-averaged levels, any size) and
trilinear filtering driven by the per-pixel texture-coordinate footprint
(screen derivatives of ``(s, t)``, which ``mesh_draw.py`` gets analytically from
the rasteriser's barycentric derivatives). The level of detail is the usual
``lod = log2(max(|∂(sW, tH)/∂x|, |∂(sW, tH)/∂y|))``.

:func:`texture_transform_matrix` implements VRML97 ``TextureTransform``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from pyafx.base.numba_cache import njit, prange  # numba itself: on first call

__all__ = ["Texture", "build_mip_pyramid", "texture_transform_matrix", "apply_texture_transform",
           "transform_derivatives"]


def _to_float_image(img) -> tuple[np.ndarray, int]:
    """Any grey / grey+alpha / RGB / RGBA array → ``((H, W, 4) float32, n_components)``."""
    a = np.asarray(img)
    if a.dtype == np.uint8:
        f = a.astype(np.float32) / 255.0
    elif a.dtype == np.uint16:
        f = a.astype(np.float32) / 65535.0
    elif a.dtype == np.bool_:
        f = a.astype(np.float32)
    elif np.issubdtype(a.dtype, np.integer):
        raise ValueError(f"integer images must be uint8 or uint16, got {a.dtype}")
    else:
        f = np.clip(np.nan_to_num(a.astype(np.float32), nan=0.0), 0.0, 1.0)
    if f.ndim == 2:
        f = f[:, :, None]
    if f.ndim != 3 or f.shape[2] not in (1, 2, 3, 4) or f.shape[0] < 1 or f.shape[1] < 1:
        raise ValueError(f"image must be (H, W) or (H, W, 1..4), got {a.shape}")
    n = f.shape[2]
    out = np.ones(f.shape[:2] + (4,), np.float32)
    if n <= 2:  # grey (and alpha): replicate intensity to RGB
        out[..., :3] = f[..., :1]
        if n == 2:
            out[..., 3] = f[..., 1]
    else:
        out[..., :n] = f
    return out, n


def _area_resize_axis(img: np.ndarray, n_new: int, axis: int) -> np.ndarray:
    """Exact box (area-average) resampling along one axis, any size ratio."""
    n = img.shape[axis]
    if n == n_new:
        return img
    x = np.moveaxis(img, axis, 0).astype(np.float64)
    S = np.concatenate([np.zeros((1,) + x.shape[1:]), np.cumsum(x, axis=0)])
    edges = np.linspace(0.0, n, n_new + 1)
    i = np.minimum(np.floor(edges).astype(int), n - 1)
    frac = (edges - i).reshape((-1,) + (1,) * (x.ndim - 1))
    # Integral of the piecewise-constant signal up to each edge.
    I = S[i] + frac * (S[i + 1] - S[i])
    out = (I[1:] - I[:-1]) * (n_new / n)
    return np.moveaxis(out.astype(np.float32), 0, axis)


def build_mip_pyramid(image: np.ndarray) -> list[np.ndarray]:
    """Mip levels of an ``(H, W, C)`` float image down to 1×1 (area-averaged).

    Level k has size ``(max(1, H >> k), max(1, W >> k))``.

    Examples
    --------
    >>> import numpy as np
    >>> levels = build_mip_pyramid(np.ones((8, 4, 4), np.float32))
    >>> [lv.shape[:2] for lv in levels]
    [(8, 4), (4, 2), (2, 1), (1, 1)]
    """
    levels = [np.ascontiguousarray(image, np.float32)]
    while levels[-1].shape[0] > 1 or levels[-1].shape[1] > 1:
        h, w = levels[-1].shape[:2]
        nh, nw = max(1, h // 2), max(1, w // 2)
        levels.append(_area_resize_axis(_area_resize_axis(levels[-1], nh, 0), nw, 1))
    return levels


@njit(cache=True, inline="always")
def _wrap_pair(i, n, repeat):
    """Texel indices ``(i, i + 1)`` wrapped (repeat) or clamped to ``[0, n)``.

    One integer division per pair, not two: the second index of a wrapped pair
    only ever steps over the last texel (a division costs more than the rest of
    the index arithmetic)."""
    if repeat:
        i0 = i % n
        if i0 < 0:
            i0 += n
        i1 = i0 + 1
        return i0, (0 if i1 == n else i1)
    return min(max(i, 0), n - 1), min(max(i + 1, 0), n - 1)


@njit(cache=True, inline="always")
def _bilinear(flat, off, w, h, s, t, rs, rt, out, m, weight):
    # continuous texel position; texel centres sit at integer + 0.5
    x = s * w - 0.5
    y = t * h - 0.5
    fx = np.floor(x); fy = np.floor(y)
    ax = x - fx; ay = y - fy
    i0, i1 = _wrap_pair(np.int64(fx), w, rs)
    j0, j1 = _wrap_pair(np.int64(fy), h, rt)
    w00 = (1 - ax) * (1 - ay) * weight; w10 = ax * (1 - ay) * weight
    w01 = (1 - ax) * ay * weight; w11 = ax * ay * weight
    r00 = off + j0 * w + i0; r10 = off + j0 * w + i1
    r01 = off + j1 * w + i0; r11 = off + j1 * w + i1
    for c in range(4):
        out[m, c] += (w00 * flat[r00, c] + w10 * flat[r10, c]
                      + w01 * flat[r01, c] + w11 * flat[r11, c])


@njit(cache=True, inline="always")
def _sample_one(flat, offs, widths, heights, s, t, d0, d1, d2, d3, use_lod, rs, rt, lod_bias,
                out, m):
    """Add the (tri)linear sample at ``(s, t)`` to ``out[m]`` (which starts at zero);
    ``d0..d3`` = ``(ds/dx, dt/dx, ds/dy, dt/dy)``. Shared by :func:`_sample_kernel`
    and the fused fragment shader (``pyafx.draw.fragment_shader``)."""
    if not (np.isfinite(s) and np.isfinite(t)):
        return
    if not rs:
        s = min(max(s, 0.0), 1.0)
    if not rt:
        t = min(max(t, 0.0), 1.0)
    n_lv = offs.shape[0]
    lod = 0.0
    if use_lod:
        W0 = widths[0]; H0 = heights[0]
        ax = d0 * W0; ay = d1 * H0
        bx = d2 * W0; by = d3 * H0
        rho2 = max(ax * ax + ay * ay, bx * bx + by * by)
        if rho2 > 1.0 and np.isfinite(rho2):
            lod = 0.5 * np.log2(rho2) + lod_bias
        lod = min(max(lod, 0.0), n_lv - 1.0)
    l0 = int(np.floor(lod))
    fr = lod - l0
    _bilinear(flat, offs[l0], widths[l0], heights[l0], s, t, rs, rt, out, m, 1.0 - fr)
    if fr > 0.0 and l0 + 1 < n_lv:
        _bilinear(flat, offs[l0 + 1], widths[l0 + 1], heights[l0 + 1], s, t, rs, rt, out, m, fr)


@njit(cache=True, parallel=True)
def _sample_kernel(flat, offs, widths, heights, uv, duv, use_lod, rs, rt, lod_bias):
    M = uv.shape[0]
    out = np.zeros((M, 4), np.float32)
    for m in prange(M):
        d0 = d1 = d2 = d3 = 0.0
        if use_lod:      # duv is a (1, 4) placeholder otherwise
            d0 = np.float64(duv[m, 0]); d1 = np.float64(duv[m, 1])
            d2 = np.float64(duv[m, 2]); d3 = np.float64(duv[m, 3])
        _sample_one(flat, offs, widths, heights, np.float64(uv[m, 0]), np.float64(uv[m, 1]),
                    d0, d1, d2, d3, use_lod, rs, rt, lod_bias, out, m)
    return out


@dataclass
class Texture:
    """An RGBA image for texturing, in VRML orientation (row 0 = bottom, ``t = 0``).

    Attributes
    ----------
    image : (H, W, 4) float32
        Straight RGBA in [0, 1]; grey images have R = G = B.
    repeat_s, repeat_t : bool
        Wrap (True) or clamp to the edge (False), per VRML ``repeatS``/``repeatT``.
    n_components : int
        1 grey, 2 grey+alpha, 3 RGB, 4 RGBA — the VRML97 texture/material rules
        (ISO/IEC 14772-1 Table 4.5) depend on it.

    Examples
    --------
    >>> import numpy as np
    >>> tex = Texture.from_array(np.array([[0, 255]], np.uint8))  # 1×2 grey
    >>> tex.sample([[0.25, 0.5], [0.5, 0.5]])[:, 0].round(3).tolist()
    [0.0, 0.5]
    """

    image: np.ndarray
    repeat_s: bool = True
    repeat_t: bool = True
    n_components: int = 4
    _packed: tuple | None = field(default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        img = np.ascontiguousarray(self.image, dtype=np.float32)
        if img.ndim != 3 or img.shape[2] != 4 or img.shape[0] < 1 or img.shape[1] < 1:
            raise ValueError(f"Texture.image must be (H, W, 4) float32 RGBA, got {img.shape} "
                             "(use Texture.from_array for grey / RGB / integer images)")
        self.image = img
        if self.n_components not in (1, 2, 3, 4):
            raise ValueError(f"n_components must be 1..4, got {self.n_components}")

    @staticmethod
    def from_array(img, repeat_s: bool = True, repeat_t: bool = True, *,
                   top_row_first: bool = False) -> "Texture":
        """Make a texture from a uint8 / uint16 / float array.

        Parameters
        ----------
        img : (H, W) or (H, W, C) array, C in 1..4
            uint8 (/255), uint16 (/65535) or float (clipped to [0, 1]).
        repeat_s, repeat_t : bool
        top_row_first : bool
            The array's row 0 is the *top* of the picture (as decoded from a
            PNG/JPEG); it is flipped into VRML orientation. Default False: the
            array is already bottom-row-first.

        Examples
        --------
        >>> import numpy as np
        >>> Texture.from_array(np.zeros((2, 3, 3), np.uint8)).n_components
        3
        """
        f, n = _to_float_image(img)
        if top_row_first:
            f = f[::-1]
        return Texture(np.ascontiguousarray(f), bool(repeat_s), bool(repeat_t), n)

    @property
    def has_alpha(self) -> bool:
        """True for grey+alpha and RGBA textures."""
        return self.n_components in (2, 4)

    @property
    def levels(self) -> list[np.ndarray]:
        """The mip pyramid (level 0 = :attr:`image`)."""
        return self._pack()[4]

    def _pack(self):
        if self._packed is None:
            lv = build_mip_pyramid(self.image)
            sizes = [l.shape[0] * l.shape[1] for l in lv]
            offs = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
            flat = np.concatenate([l.reshape(-1, 4) for l in lv]).astype(np.float32)
            widths = np.array([l.shape[1] for l in lv], np.int64)
            heights = np.array([l.shape[0] for l in lv], np.int64)
            self._packed = (flat, offs, widths, heights, lv)
        return self._packed

    def sample(self, uv, duv: np.ndarray | None = None, *, lod_bias: float = 0.0) -> np.ndarray:
        """Sample at texture coordinates; trilinear when a footprint is given.

        Parameters
        ----------
        uv : (M, 2) float
            ``(s, t)`` texture coordinates.
        duv : (M, 4) float, optional
            ``(ds/dx, dt/dx, ds/dy, dt/dy)`` per sample (screen derivatives).
            Without it: bilinear on level 0 (no minification filtering).
        lod_bias : float
            Added to the computed level of detail (negative = sharper).

        Returns
        -------
        (M, 4) float32
            RGBA.

        Examples
        --------
        >>> import numpy as np
        >>> tex = Texture.from_array(np.full((4, 4, 3), 255, np.uint8))
        >>> tex.sample([[0.5, 0.5]], [[0.1, 0, 0, 0.1]]).tolist()
        [[1.0, 1.0, 1.0, 1.0]]
        """
        flat, offs, widths, heights, _ = self._pack()
        uv = np.ascontiguousarray(uv, dtype=np.float32).reshape(-1, 2)
        if duv is None:
            d = np.zeros((1, 4), np.float32)
            use = False
        else:
            d = np.ascontiguousarray(duv, dtype=np.float32).reshape(-1, 4)
            use = True
            if len(d) != len(uv):
                raise ValueError("duv must have one row per uv")
        return _sample_kernel(flat, offs, widths, heights, uv, d, use,
                              self.repeat_s, self.repeat_t, float(lod_bias))


def texture_transform_matrix(center=(0.0, 0.0), rotation_rad: float = 0.0, scale=(1.0, 1.0),
                             translation=(0.0, 0.0)) -> np.ndarray:
    """3×3 matrix of a VRML97 ``TextureTransform`` acting on ``(s, t, 1)``.

    ISO/IEC 14772-1 §6.50: ``Tc' = -C × S × R × C × T × Tc`` — translate, then
    rotate and scale about the centre. (It transforms the *coordinates*, so a
    positive translation moves the picture the other way on the surface.)

    Parameters
    ----------
    center, scale, translation : (2,) float
    rotation_rad : float
        Counter-clockwise, about ``center``.

    Examples
    --------
    >>> import numpy as np
    >>> M = texture_transform_matrix(translation=(0.5, 0.0))
    >>> (M @ [0.25, 0.25, 1.0]).tolist()
    [0.75, 0.25, 1.0]
    """
    def tr(v):
        m = np.eye(3)
        m[:2, 2] = v
        return m
    c, s = np.cos(rotation_rad), np.sin(rotation_rad)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    S = np.diag([float(scale[0]), float(scale[1]), 1.0])
    C = np.asarray(center, np.float64)
    return tr(-C) @ S @ R @ tr(C) @ tr(np.asarray(translation, np.float64))


def apply_texture_transform(uv: np.ndarray, matrix: np.ndarray | None) -> np.ndarray:
    """Apply a 3×3 texture transform to ``(M, 2)`` coordinates (None ⇒ unchanged).

    Examples
    --------
    >>> apply_texture_transform([[0.5, 0.5]], texture_transform_matrix(scale=(2, 2))).tolist()
    [[1.0, 1.0]]
    """
    uv = np.asarray(uv, np.float32)
    if matrix is None:
        return uv
    m = np.asarray(matrix, np.float64)
    if np.allclose(m, np.eye(3)):
        return uv
    return (uv @ m[:2, :2].T.astype(np.float32) + m[:2, 2].astype(np.float32)).astype(np.float32)


def transform_derivatives(duv: np.ndarray, matrix: np.ndarray | None) -> np.ndarray:
    """Carry ``(M, 4)`` derivatives ``(ds/dx, dt/dx, ds/dy, dt/dy)`` through a texture transform."""
    if matrix is None:
        return duv
    A = np.asarray(matrix, np.float64)[:2, :2].astype(np.float32)
    out = np.empty_like(duv)
    out[:, 0:2] = duv[:, 0:2] @ A.T
    out[:, 2:4] = duv[:, 2:4] @ A.T
    return out
