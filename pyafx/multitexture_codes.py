"""MultiTexture's integer codes for ``mode``, ``source`` and ``function`` (AFX Amd 1
4.5.5; docs/standard.md §3, X3D table order, 0-based).

One neutral home, read both by the node tables (:mod:`pyafx.scene.nodes.texture`,
which decode X3D strings to these codes) and by the drawing code
(:mod:`pyafx.draw.multitexture`); it imports nothing from pyafx.
"""

from __future__ import annotations

__all__ = ["MODE_NAMES", "SOURCE_NAMES", "FUNCTION_NAMES", "split_mode", "join_mode",
           "decode_mode", "encode_mode", "name_codec", "SOURCE_CODEC",
           "FUNCTION_CODEC"]

#: MultiTexture.mode names; the index is the integer code (docs/standard.md §3).
MODE_NAMES = (
    "MODULATE", "REPLACE", "MODULATE2X", "MODULATE4X", "ADD", "ADDSIGNED", "ADDSIGNED2X",
    "SUBTRACT", "ADDSMOOTH", "BLENDDIFFUSEALPHA", "BLENDTEXTUREALPHA", "BLENDFACTORALPHA",
    "BLENDCURRENTALPHA", "MODULATEALPHA_ADDCOLOR", "MODULATEINVALPHA_ADDCOLOR",
    "MODULATEINVCOLOR_ADDALPHA", "OFF", "SELECTARG1", "SELECTARG2", "DOTPRODUCT3",
)
#: MultiTexture.source names ("" = previous stage).
SOURCE_NAMES = ("", "DIFFUSE", "SPECULAR", "FACTOR")
#: MultiTexture.function names ("" = none).
FUNCTION_NAMES = ("", "COMPLEMENT", "ALPHAREPLICATE")


def split_mode(code: int) -> tuple[int, int]:
    """``(rgb_mode, alpha_mode)`` of an MFInt32 mode value.

    A value ≥ 256 encodes rgb = v & 255 and alpha = (v >> 8) − 1 (docs/standard.md §3).

    Examples
    --------
    >>> split_mode(7), split_mode(join_mode(7, 1))
    ((7, 7), (7, 1))
    """
    code = int(code)
    if code >= 256:
        return code & 255, (code >> 8) - 1
    return code, code


def join_mode(rgb: int, alpha: int) -> int:
    """Inverse of :func:`split_mode`; a plain code when both parts agree."""
    return rgb if rgb == alpha else ((alpha + 1) << 8) | rgb


def decode_mode(text: str) -> int:
    """X3D mode string → code: ``"MODULATE"``, ``"SUBTRACT / REPLACE"``, ``"ADD,OFF"``.

    Examples
    --------
    >>> decode_mode("SUBTRACT / REPLACE") == join_mode(7, 1)
    True
    """
    parts = [p.strip().upper() for p in text.replace(",", "/").split("/")]
    if len(parts) > 2 or not all(parts):
        raise ValueError(f"invalid MultiTexture mode {text!r}")
    try:
        codes = [MODE_NAMES.index(p) for p in parts]
    except ValueError:
        raise ValueError(f"unknown MultiTexture mode {text!r} (known: {', '.join(MODE_NAMES)})") from None
    return join_mode(codes[0], codes[-1])


def encode_mode(code: int) -> str:
    rgb, alpha = split_mode(code)
    if not (0 <= rgb < len(MODE_NAMES) and 0 <= alpha < len(MODE_NAMES)):
        raise ValueError(f"MultiTexture mode code {code} out of range")
    return MODE_NAMES[rgb] if rgb == alpha else f"{MODE_NAMES[rgb]} / {MODE_NAMES[alpha]}"


def name_codec(name: str, names: tuple[str, ...]):
    """Codec for source/function: a name, or ``"RGB / ALPHA"`` (X3D as Castle reads it;
    an empty part means the default), encoded like separate alpha modes. Returns ``(decode, encode)``."""
    def one(part: str, text: str) -> int:
        t = part.strip().upper()
        if t not in names:
            raise ValueError(f"unknown MultiTexture {name} {text!r} (known: "
                             f"{', '.join(repr(n) for n in names)})")
        return names.index(t)

    def decode(text: str) -> int:
        parts = text.replace(",", "/").split("/")
        if len(parts) > 2:
            raise ValueError(f"invalid MultiTexture {name} {text!r}")
        codes = [one(p, text) for p in parts]
        return join_mode(codes[0], codes[-1])

    def encode(code: int) -> str:
        rgb, alpha = split_mode(code)
        if not (0 <= rgb < len(names) and 0 <= alpha < len(names)):
            raise ValueError(f"MultiTexture {name} code {code} out of range")
        return names[rgb] if rgb == alpha else f"{names[rgb]} / {names[alpha]}"

    return decode, encode


#: ``(decode, encode)`` of MultiTexture.source and .function strings.
SOURCE_CODEC = name_codec("source", SOURCE_NAMES)
FUNCTION_CODEC = name_codec("function", FUNCTION_NAMES)
