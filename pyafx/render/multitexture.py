"""MultiTexture: the per-pixel stage combiner (SPEC.md §3), table driven.

Stage ``k`` combines ``Arg1`` = texture k's colour with ``Arg2`` = its source
(default: the previous stage's result; for stage 0 the lit material / vertex
colour) by ``mode[k]``, applies ``function[k]`` and clamps to [0, 1].

Codes (SPEC.md §3 decision — the X3D table order, 0-based):

* modes: 0 MODULATE … 19 DOTPRODUCT3 (:data:`MODE_NAMES`); an MFInt32 value
  ``v >= 256`` carries a separate alpha mode: ``rgb = v & 255``,
  ``alpha = (v >> 8) − 1`` (:func:`encode_mode` / :func:`decode_mode`);
  X3D strings ``"MODULATE"``, ``"SUBTRACT / REPLACE"``, ``"ADD,MODULATE"`` parse
  with :func:`parse_mode_string`;
* sources: 0 ``""`` (previous), 1 DIFFUSE, 2 SPECULAR, 3 FACTOR;
* functions: 0 ``""``, 1 COMPLEMENT, 2 ALPHAREPLICATE.

Every mode is one row of :data:`_MODES` — an RGB formula and, where the alpha
column of the SPEC table differs, an alpha formula — evaluated by the single
function :func:`combine_stage`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Callable, Sequence

import numpy as np

from ..errors import ValidationError
from .texture import Texture

# The codes are data declared once in a neutral module (SPEC.md §3) that the node
# tables read too; this module re-exports them under its historical names.
from ..multitexture_codes import FUNCTION_CODEC, FUNCTION_NAMES, MODE_NAMES, SOURCE_CODEC, SOURCE_NAMES, join_mode, split_mode
from ..multitexture_codes import decode_mode as _parse_mode_text

MODE = {name: code for code, name in enumerate(MODE_NAMES)}
MODULATE, OFF, DOTPRODUCT3 = MODE["MODULATE"], MODE["OFF"], MODE["DOTPRODUCT3"]
SOURCE_PREVIOUS, SOURCE_DIFFUSE, SOURCE_SPECULAR, SOURCE_FACTOR = range(4)
FUNCTION_NONE, FUNCTION_COMPLEMENT, FUNCTION_ALPHAREPLICATE = range(3)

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


def encode_mode(rgb_mode: int, alpha_mode: int | None = None) -> int:
    """MFInt32 value for an RGB mode and an optional separate alpha mode.

    Examples
    --------
    >>> encode_mode(7), encode_mode(7, 1), decode_mode(encode_mode(7, 1))
    (7, 519, (7, 1))
    """
    for m in (rgb_mode, alpha_mode):
        if m is not None and not 0 <= int(m) < len(MODE_NAMES):
            raise ValidationError(f"MultiTexture mode code {m} is not in 0..{len(MODE_NAMES) - 1}")
    return join_mode(int(rgb_mode), int(rgb_mode if alpha_mode is None else alpha_mode))


def decode_mode(value: int) -> tuple[int, int]:
    """``(rgb_mode, alpha_mode)`` of an MFInt32 mode value (SPEC.md §3), validated.

    Examples
    --------
    >>> decode_mode(4), decode_mode((1 + 1) << 8 | 7)
    ((4, 4), (7, 1))
    """
    rgb, alpha = split_mode(value)
    for m in (rgb, alpha):
        if not 0 <= m < len(MODE_NAMES):
            raise ValidationError(f"MultiTexture mode value {value} decodes to unknown mode {m}")
    return rgb, alpha


def _parse(decode, text: str, what: str) -> int:
    try:
        return decode(text)
    except ValueError as e:
        raise ValidationError(str(e)) from None


def parse_mode_string(text: str) -> int:
    """X3D mode string → MFInt32 code (``"SUBTRACT / REPLACE"``, ``"A,B"`` = RGB, alpha).

    Examples
    --------
    >>> parse_mode_string("MODULATE"), parse_mode_string("SUBTRACT / REPLACE")
    (0, 519)
    >>> parse_mode_string("add,modulate") == encode_mode(4, 0)
    True
    """
    return _parse(_parse_mode_text, text, "mode")


def parse_source_string(text: str) -> int:
    """X3D source string → code (``""`` 0, DIFFUSE 1, SPECULAR 2, FACTOR 3).

    Examples
    --------
    >>> parse_source_string(""), parse_source_string("FACTOR")
    (0, 3)
    """
    return _parse(SOURCE_CODEC[0], text, "source")


def parse_function_string(text: str) -> int:
    """X3D function string → code (``""`` 0, COMPLEMENT 1, ALPHAREPLICATE 2).

    Examples
    --------
    >>> parse_function_string("ALPHAREPLICATE")
    2
    """
    return _parse(FUNCTION_CODEC[0], text, "function")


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


@dataclass
class TextureStage:
    """One MultiTexture stage.

    Attributes
    ----------
    texture : Texture or None
        ``None`` (an empty slot) samples as opaque white.
    mode : int
        MFInt32 mode value (:func:`encode_mode`); default MODULATE.
    source : int
        0 previous, 1 DIFFUSE, 2 SPECULAR, 3 FACTOR.
    function : int
        0 none, 1 COMPLEMENT, 2 ALPHAREPLICATE.
    texcoord_index : int
        Which ``TriangleMesh.texcoords`` set this stage reads (the last set
        serves when there are fewer; VRML's MultiTextureCoordinate).
    transform : (3, 3) float64 or None
        Texture transform (:func:`~pyafx.render.texture.texture_transform_matrix`).
    camera_vector : (3,) or None
        DOTPRODUCT3's Arg2 when given (encoded as 0.5·v + 0.5, SPEC.md §3).
    """

    texture: Texture | None = None
    mode: int = MODULATE
    source: int = SOURCE_PREVIOUS
    function: int = FUNCTION_NONE
    texcoord_index: int = 0
    transform: np.ndarray | None = None
    camera_vector: tuple | None = None


@dataclass
class MultiTextureSpec:
    """What ``TriangleMesh.textures`` holds: ``[MultiTextureSpec]`` (or ``[]``).

    Attributes
    ----------
    stages : list of TextureStage
    color : (3,) float
        FACTOR colour (the node's ``color``).
    alpha : float
        FACTOR alpha (the node's ``alpha``).
    transparent : bool
        True ⇒ the combined alpha is used for blending; False ⇒ the material /
        vertex alpha is.
    vrml97 : bool
        True for a plain ImageTexture / PixelTexture / MovieTexture: the one stage
        follows VRML97 Table 4.5 (texture replaces or modulates the *diffuse
        colour inside* the lighting equation) rather than combining after
        lighting. Built by :meth:`single`.

    Examples
    --------
    >>> import numpy as np
    >>> t = Texture.from_array(np.ones((2, 2, 3), np.float32))
    >>> spec = MultiTextureSpec.from_fields([t, t], mode=["MODULATE", "ADD / REPLACE"])
    >>> [decode_mode(s.mode) for s in spec.stages]
    [(0, 0), (4, 1)]
    """

    stages: list = field(default_factory=list)
    color: tuple = (1.0, 1.0, 1.0)
    alpha: float = 1.0
    transparent: bool = False
    vrml97: bool = False

    @staticmethod
    def single(texture: Texture, transform: np.ndarray | None = None,
               texcoord_index: int = 0) -> "MultiTextureSpec":
        """A VRML97 single texture (ImageTexture / PixelTexture) as a one-stage spec."""
        return MultiTextureSpec([TextureStage(texture, MODULATE, transform=transform,
                                              texcoord_index=texcoord_index)], vrml97=True)

    @staticmethod
    def from_fields(textures: Sequence, mode: Sequence = (), source: Sequence = (),
                    function: Sequence = (), color=(1.0, 1.0, 1.0), alpha: float = 1.0,
                    transparent: bool = False, camera_vector: Sequence = (),
                    transforms: Sequence | None = None,
                    texcoord_indices: Sequence | None = None) -> "MultiTextureSpec":
        """Build from the node's fields; ints (MFInt32) or X3D strings accepted.

        Missing ``mode`` entries mean MODULATE, missing ``source``/``function``
        entries mean ``""``; extra entries are ignored.
        """
        def code(values, k, parse, default):
            if k >= len(values):
                return default
            v = values[k]
            return parse(v) if isinstance(v, str) else int(v)
        stages = []
        for k, tex in enumerate(textures):
            m = code(mode, k, parse_mode_string, MODULATE)
            decode_mode(m)  # validates
            stages.append(TextureStage(
                texture=tex, mode=m,
                source=code(source, k, parse_source_string, SOURCE_PREVIOUS),
                function=code(function, k, parse_function_string, FUNCTION_NONE),
                texcoord_index=(int(texcoord_indices[k]) if texcoord_indices is not None
                                and k < len(texcoord_indices) else k),
                transform=(transforms[k] if transforms is not None and k < len(transforms) else None),
                camera_vector=(tuple(camera_vector[k]) if k < len(camera_vector) else None)))
        return MultiTextureSpec(stages, tuple(color), float(alpha), bool(transparent))

    @property
    def uses_specular(self) -> bool:
        """True when some stage takes SPECULAR as its source."""
        return any(s.source == SOURCE_SPECULAR for s in self.stages)


def as_spec(textures) -> MultiTextureSpec | None:
    """Normalise ``TriangleMesh.textures`` to one spec (or None for untextured).

    Accepts ``[]``, ``[MultiTextureSpec]``, ``[Texture]`` (a VRML97 single
    texture) or a list of :class:`TextureStage`.

    Examples
    --------
    >>> as_spec([]) is None
    True
    """
    if textures is None or len(textures) == 0:
        return None
    first = textures[0]
    if isinstance(first, MultiTextureSpec):
        return first
    if isinstance(first, Texture) and len(textures) == 1:
        return MultiTextureSpec.single(first)
    if all(isinstance(s, TextureStage) for s in textures):
        return MultiTextureSpec(list(textures))
    if all(isinstance(s, Texture) or s is None for s in textures):
        return MultiTextureSpec.from_fields(list(textures))
    raise TypeError("TriangleMesh.textures must hold a MultiTextureSpec, Textures or TextureStages")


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
