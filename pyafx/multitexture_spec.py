"""The MultiTexture description a :class:`~pyafx.drawables.TriangleMesh` carries.

Plain data, below both the node adapters (:mod:`pyafx.shapes.appearance` builds
it from MultiTexture nodes) and the drawing code (:mod:`pyafx.draw.multitexture`
runs its stages): :class:`TextureStage`, :class:`MultiTextureSpec`,
:func:`as_spec`, and the MFInt32 mode / source / function codes (docs/standard.md §3,
declared in :mod:`pyafx.drawables.multitexture_codes`) with their X3D string parsers.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from pyafx.base.errors import ValidationError
from pyafx.drawables.multitexture_codes import FUNCTION_CODEC, MODE_NAMES, SOURCE_CODEC, join_mode, split_mode
from pyafx.drawables.multitexture_codes import decode_mode as _parse_mode_text
from pyafx.drawables.texture import Texture

__all__ = ["MODE", "MODULATE", "OFF", "DOTPRODUCT3", "SOURCE_PREVIOUS", "SOURCE_DIFFUSE",
           "SOURCE_SPECULAR", "SOURCE_FACTOR", "FUNCTION_NONE", "FUNCTION_COMPLEMENT",
           "FUNCTION_ALPHAREPLICATE", "encode_mode", "decode_mode", "parse_mode_string",
           "parse_source_string", "parse_function_string", "TextureStage", "MultiTextureSpec", "as_spec"]

MODE = {name: code for code, name in enumerate(MODE_NAMES)}
MODULATE, OFF, DOTPRODUCT3 = MODE["MODULATE"], MODE["OFF"], MODE["DOTPRODUCT3"]
SOURCE_PREVIOUS, SOURCE_DIFFUSE, SOURCE_SPECULAR, SOURCE_FACTOR = range(4)
FUNCTION_NONE, FUNCTION_COMPLEMENT, FUNCTION_ALPHAREPLICATE = range(3)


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
    """``(rgb_mode, alpha_mode)`` of an MFInt32 mode value (docs/standard.md §3), validated.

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
        Texture transform (:func:`~pyafx.drawables.texture.texture_transform_matrix`).
    camera_vector : (3,) or None
        DOTPRODUCT3's Arg2 when given (encoded as 0.5·v + 0.5, docs/standard.md §3).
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
