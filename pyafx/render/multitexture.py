"""MultiTexture: the per-pixel stage combiner (docs/standard.md §3), table driven.

Stage ``k`` combines ``Arg1`` = texture k's colour with ``Arg2`` = its source
(default: the previous stage's result; for stage 0 the lit material / vertex
colour) by ``mode[k]``, applies ``function[k]`` and clamps to [0, 1].

Codes (docs/standard.md §3 decision — the X3D table order, 0-based):

* modes: 0 MODULATE … 19 DOTPRODUCT3 (:data:`MODE_NAMES`); an MFInt32 value
  ``v >= 256`` carries a separate alpha mode: ``rgb = v & 255``,
  ``alpha = (v >> 8) − 1`` (:func:`encode_mode` / :func:`decode_mode`);
  X3D strings ``"MODULATE"``, ``"SUBTRACT / REPLACE"``, ``"ADD,MODULATE"`` parse
  with :func:`parse_mode_string`;
* sources: 0 ``""`` (previous), 1 DIFFUSE, 2 SPECULAR, 3 FACTOR;
* functions: 0 ``""``, 1 COMPLEMENT, 2 ALPHAREPLICATE.

The stage description (:class:`MultiTextureSpec`, :class:`TextureStage`, the
code helpers) is data in :mod:`pyafx.drawables.multitexture_spec`, re-exported here.

Every mode is one row of :data:`_MODES` — an RGB formula and, where the alpha
column of the SPEC table differs, an alpha formula — evaluated by the single
function :func:`combine_stage`.
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import Callable, Sequence

import numpy as np

from pyafx.base.errors import ValidationError

# The codes are data declared once in a neutral module (docs/standard.md §3) that the node
# tables read too; this module re-exports them under its historical names.
from pyafx.drawables.multitexture_codes import FUNCTION_CODEC, FUNCTION_NAMES, MODE_NAMES, SOURCE_CODEC, SOURCE_NAMES, join_mode, split_mode
# the stage description (data, read by the node adapters too) lives one layer down
from pyafx.drawables.multitexture_spec import *  # noqa: F401,F403  (historical home of these names)
from pyafx.drawables.multitexture_spec import (DOTPRODUCT3, FUNCTION_ALPHAREPLICATE, FUNCTION_COMPLEMENT, FUNCTION_NONE,
                                 MODE, MODULATE, OFF, SOURCE_DIFFUSE, SOURCE_FACTOR, SOURCE_PREVIOUS,
                                 SOURCE_SPECULAR, MultiTextureSpec, TextureStage, as_spec, decode_mode,
                                 encode_mode, parse_function_string, parse_mode_string,
                                 parse_source_string)
from pyafx.drawables.texture import Texture  # noqa: F401


# Each formula gets (x1, x2, e, c): x1/x2 are Arg1/Arg2 restricted to the channel
# slice c (RGB = 0:3, alpha = 3:4), e holds per-pixel (M, 1) weights:
# a1 (Arg1 alpha), d (diffuse alpha), f (factor alpha), pa (previous alpha),
# prev (previous RGBA) and dot (DOTPRODUCT3's value, computed only when used).
_Formula = Callable[[np.ndarray, np.ndarray, SimpleNamespace, slice], np.ndarray]


def _blend(w: str) -> _Formula:
    return lambda x1, x2, e, c: x1 * getattr(e, w) + x2 * (1.0 - getattr(e, w))


_PRODUCT: _Formula = lambda x1, x2, e, c: x1 * x2
#: code → (rgb formula, alpha formula or None for "same formula on alpha")
_MODES: tuple[tuple[_Formula, _Formula | None], ...] = (
    (_PRODUCT, None),                                                    # 0 MODULATE
    (lambda x1, x2, e, c: x1, None),                                     # 1 REPLACE
    (lambda x1, x2, e, c: 2.0 * x1 * x2, None),                          # 2 MODULATE2X
    (lambda x1, x2, e, c: 4.0 * x1 * x2, None),                          # 3 MODULATE4X
    (lambda x1, x2, e, c: x1 + x2, None),                                # 4 ADD
    (lambda x1, x2, e, c: x1 + x2 - 0.5, None),                          # 5 ADDSIGNED
    (lambda x1, x2, e, c: 2.0 * (x1 + x2 - 0.5), None),                  # 6 ADDSIGNED2X
    (lambda x1, x2, e, c: x1 - x2, None),                                # 7 SUBTRACT
    (lambda x1, x2, e, c: x1 + (1.0 - x1) * x2, None),                   # 8 ADDSMOOTH
    (_blend("d"), None),                                                 # 9 BLENDDIFFUSEALPHA
    (_blend("a1"), None),                                                # 10 BLENDTEXTUREALPHA
    (_blend("f"), None),                                                 # 11 BLENDFACTORALPHA
    (_blend("pa"), None),                                                # 12 BLENDCURRENTALPHA
    (lambda x1, x2, e, c: x1 + e.a1 * x2, _PRODUCT),                     # 13 MODULATEALPHA_ADDCOLOR
    (lambda x1, x2, e, c: x1 + (1.0 - e.a1) * x2, _PRODUCT),             # 14 MODULATEINVALPHA_ADDCOLOR
    (lambda x1, x2, e, c: (1.0 - x1) * x2 + e.a1, _PRODUCT),             # 15 MODULATEINVCOLOR_ADDALPHA
    (lambda x1, x2, e, c: e.prev[:, c], None),                           # 16 OFF
    (lambda x1, x2, e, c: x1, None),                                     # 17 SELECTARG1
    (lambda x1, x2, e, c: x2, None),                                     # 18 SELECTARG2
    (lambda x1, x2, e, c: np.broadcast_to(e.dot, x1.shape), None),       # 19 DOTPRODUCT3
)
assert len(_MODES) == len(MODE_NAMES)


def _col(v, M: int) -> np.ndarray:
    """Scalar or (M,) → (M, 1) float32 column."""
    return np.broadcast_to(np.asarray(v, np.float32).reshape(-1, 1), (M, 1))


def combine_stage(arg1: np.ndarray, arg2: np.ndarray, mode: int, function: int = 0, *,
                  previous: np.ndarray | None = None, diffuse_alpha=1.0,
                  factor_alpha: float = 1.0) -> np.ndarray:
    """Combine one MultiTexture stage for M pixels.

    Parameters
    ----------
    arg1 : (M, 4) float32
        Texture colour (RGBA).
    arg2 : (M, 4) float32
        Source colour (previous result, diffuse, specular, factor or the
        encoded camera vector).
    mode : int
        MFInt32 mode value (may carry a separate alpha mode, see :func:`decode_mode`).
    function : int
        0 none, 1 COMPLEMENT (RGB ← 1 − RGB), 2 ALPHAREPLICATE (RGB ← alpha).
    previous : (M, 4) float32, optional
        Previous stage result (OFF, BLENDCURRENTALPHA); default ``arg2``.
    diffuse_alpha : float or (M,) float
        ``d`` of BLENDDIFFUSEALPHA.
    factor_alpha : float
        ``f`` of BLENDFACTORALPHA (the node's ``alpha``).

    Returns
    -------
    (M, 4) float32 in [0, 1].

    Examples
    --------
    >>> import numpy as np
    >>> a = np.array([[0.5, 0.5, 0.5, 1.0]], np.float32)
    >>> combine_stage(a, a, MODE["ADD"]).tolist()
    [[1.0, 1.0, 1.0, 1.0]]
    >>> combine_stage(a, a, MODE["MODULATE"], FUNCTION_COMPLEMENT).tolist()
    [[0.75, 0.75, 0.75, 1.0]]
    """
    A1 = np.asarray(arg1, np.float32).reshape(-1, 4)
    A2 = np.asarray(arg2, np.float32).reshape(-1, 4)
    M = len(A1)
    prev = A2 if previous is None else np.asarray(previous, np.float32).reshape(-1, 4)
    rgb_mode, alpha_mode = decode_mode(mode)
    e = SimpleNamespace(a1=A1[:, 3:4], d=_col(diffuse_alpha, M), f=_col(factor_alpha, M),
                        pa=prev[:, 3:4], prev=prev, dot=None)
    if DOTPRODUCT3 in (rgb_mode, alpha_mode):
        # dot3 on [0,1]-encoded vectors: each argument decodes as 2x − 1
        e.dot = np.einsum("ij,ij->i", 2.0 * A1[:, :3] - 1.0, 2.0 * A2[:, :3] - 1.0)[:, None]
    out = np.empty((M, 4), np.float32)
    rgb_f = _MODES[rgb_mode][0]
    out[:, :3] = rgb_f(A1[:, :3], A2[:, :3], e, slice(0, 3))
    alpha_f = _MODES[alpha_mode][1] or _MODES[alpha_mode][0]
    out[:, 3:4] = alpha_f(A1[:, 3:4], A2[:, 3:4], e, slice(3, 4))
    if function == FUNCTION_COMPLEMENT:
        out[:, :3] = 1.0 - out[:, :3]
    elif function == FUNCTION_ALPHAREPLICATE:
        out[:, :3] = out[:, 3:4]
    elif function != FUNCTION_NONE:
        raise ValidationError(f"MultiTexture function code {function} is not in 0..2")
    return np.clip(out, 0.0, 1.0, out=out)


def _camera_vector_color(v, M: int) -> np.ndarray:
    u = np.asarray(v, np.float32)
    u = u / max(float(np.linalg.norm(u)), 1e-30)
    out = np.ones((M, 4), np.float32)
    out[:, :3] = 0.5 * u + 0.5
    return out


def run_stages(spec: MultiTextureSpec, texture_colors: Sequence[np.ndarray],
               diffuse: np.ndarray, specular: np.ndarray | None = None) -> np.ndarray:
    """Run every stage of ``spec`` over M pixels.

    Parameters
    ----------
    spec : MultiTextureSpec
    texture_colors : list of (M, 4) float32
        Arg1 of each stage (sampled texture colour; white for an empty slot).
    diffuse : (M, 4) float32
        The DIFFUSE source: lit material or vertex colour, with material alpha.
    specular : (M, 3) float32, optional
        The SPECULAR source (alpha 1); zeros when unlit.

    Returns
    -------
    (M, 4) float32 in [0, 1].

    Examples
    --------
    >>> import numpy as np
    >>> spec = MultiTextureSpec([TextureStage(mode=MODE["ADD"]), TextureStage(mode=MODE["SUBTRACT"])])
    >>> t = np.full((1, 4), 0.25, np.float32); d = np.full((1, 4), 0.5, np.float32)
    >>> run_stages(spec, [t, t], d).tolist()   # (0.25 + 0.5) then 0.25 − 0.75
    [[0.0, 0.0, 0.0, 0.0]]
    """
    D = np.asarray(diffuse, np.float32).reshape(-1, 4)
    M = len(D)
    prev = D
    factor = np.empty((M, 4), np.float32)
    factor[:, :3] = np.asarray(spec.color, np.float32)
    factor[:, 3] = spec.alpha

    def source_color(code: int) -> np.ndarray:
        if code == SOURCE_PREVIOUS:
            return prev
        if code == SOURCE_DIFFUSE:
            return D
        if code == SOURCE_SPECULAR:
            out = np.ones((M, 4), np.float32)
            out[:, :3] = 0.0 if specular is None else specular
            return out
        if code == SOURCE_FACTOR:
            return factor
        raise ValidationError(f"MultiTexture source code {code} is not in 0..3")

    for k, stage in enumerate(spec.stages):
        A1 = np.asarray(texture_colors[k], np.float32).reshape(-1, 4)
        rgb_mode, alpha_mode = decode_mode(stage.mode)
        if rgb_mode == OFF and alpha_mode == OFF:
            continue
        if stage.camera_vector is not None and DOTPRODUCT3 in (rgb_mode, alpha_mode):
            A2 = _camera_vector_color(stage.camera_vector, M)
        else:
            # a source value >= 256 names separate RGB and alpha sources (X3D
            # "DIFFUSE / FACTOR"), encoded like separate modes (scene/nodes/texture.py)
            rgb_src, alpha_src = split_mode(stage.source)
            A2 = source_color(rgb_src)
            if alpha_src != rgb_src:
                A2 = np.concatenate([A2[:, :3], source_color(alpha_src)[:, 3:4]], axis=1)
        prev = combine_stage(A1, A2, stage.mode, stage.function, previous=prev,
                             diffuse_alpha=D[:, 3], factor_alpha=spec.alpha)
    return np.clip(prev, 0.0, 1.0)
