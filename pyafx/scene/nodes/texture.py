"""Appearance, material and texture nodes, and MultiTexture (AFX Amd 1, 4.5.5).

MultiTexture's ``mode``, ``source`` and ``function`` are MFInt32 in MPEG-4 and
MFString in X3D. The codes (SPEC.md §3, X3D table order, 0-based) are declared
here once; the X3D strings are decoded to them on reading and encoded back when
writing X3D.
"""

from ..node import ENUMS, EnumCodec, declare

#: MultiTexture.mode names; the index is the integer code (SPEC.md §3).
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

    A value ≥ 256 encodes rgb = v & 255 and alpha = (v >> 8) − 1 (SPEC.md §3).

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


def _simple_codec(name: str, names: tuple[str, ...]) -> EnumCodec:
    """Codec for source/function: a name, or ``"RGB / ALPHA"`` (X3D as Castle reads it;
    an empty part means the default), encoded like separate alpha modes."""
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

    return EnumCodec(name, decode, encode)


ENUMS["mode"] = EnumCodec("mode", decode_mode, encode_mode)
ENUMS["source"] = _simple_codec("source", SOURCE_NAMES)
ENUMS["function"] = _simple_codec("function", FUNCTION_NAMES)

TABLE = """
NODE Appearance : SFAppearanceNode
  exposedField SFMaterialNode material      NULL
  exposedField SFTextureNode  texture       NULL
  exposedField SFTextureTransformNode textureTransform NULL
  exposedField SFString    alphaMode        "AUTO"
  exposedField SFFloat     alphaCutoff      0.5          [0,1]

NODE Material : SFMaterialNode
  exposedField SFFloat     ambientIntensity 0.2          [0,1]
  exposedField SFColor     diffuseColor     0.8 0.8 0.8  [0,1]
  exposedField SFColor     emissiveColor    0 0 0        [0,1]
  exposedField SFFloat     shininess        0.2          [0,1]
  exposedField SFColor     specularColor    0 0 0        [0,1]
  exposedField SFFloat     transparency     0            [0,1]

NODE ImageTexture : SFTextureNode
  exposedField MFString    url              []
  field        SFBool      repeatS          TRUE
  field        SFBool      repeatT          TRUE

NODE PixelTexture : SFTextureNode
  exposedField SFImage     image            0 0 0
  field        SFBool      repeatS          TRUE
  field        SFBool      repeatT          TRUE

NODE MovieTexture : SFTextureNode
  exposedField SFBool      loop             FALSE
  exposedField SFFloat     speed            1
  exposedField SFTime      startTime        0
  exposedField SFTime      stopTime         0
  exposedField MFString    url              []
  field        SFBool      repeatS          TRUE
  field        SFBool      repeatT          TRUE
  eventOut     SFTime      duration_changed
  eventOut     SFBool      isActive

NODE TextureTransform : SFTextureTransformNode
  exposedField SFVec2f     center           0 0
  exposedField SFFloat     rotation         0
  exposedField SFVec2f     scale            1 1
  exposedField SFVec2f     translation      0 0

NODE MultiTexture : SFTextureNode
  exposedField SFFloat     alpha            1            [0,1]
  exposedField SFColor     color            1 1 1        [0,1]
  exposedField MFInt32     function         []           enum=function
  exposedField MFInt32     mode             []           enum=mode
  exposedField MFInt32     source           []           enum=source
  exposedField MFTextureNode texture        []
  exposedField MFVec3f     cameraVector     []
  exposedField SFBool      transparent      FALSE
"""

declare(TABLE, family="texture")
