"""Appearance, material and texture nodes, and MultiTexture (AFX Amd 1, 4.5.5).

MultiTexture's ``mode``, ``source`` and ``function`` are MFInt32 in MPEG-4 and
MFString in X3D. The codes (docs/standard.md §3, X3D table order, 0-based) are declared
once in :mod:`pyafx.drawables.multitexture_codes`; the X3D strings are decoded to them on reading and encoded back when
writing X3D.
"""

from pyafx.scene.node import ENUMS, EnumCodec, declare

# The codes live in one neutral module read by both the node tables and the renderer.
from pyafx.drawables.multitexture_codes import (  # noqa: E402,F401  (re-exported)
    FUNCTION_NAMES, MODE_NAMES, SOURCE_NAMES, FUNCTION_CODEC, SOURCE_CODEC, decode_mode, encode_mode, join_mode,
    split_mode)


ENUMS["mode"] = EnumCodec("mode", decode_mode, encode_mode)
ENUMS["source"] = EnumCodec("source", *SOURCE_CODEC)
ENUMS["function"] = EnumCodec("function", *FUNCTION_CODEC)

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
