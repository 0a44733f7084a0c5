"""X3D nodes that X3D MultiTexture scenes use (ISO/IEC 19775-1)."""

from ..node import declare

TABLE = """
NODE MultiTextureCoordinate : SFTextureCoordinateNode [x3d]
  exposedField MFTextureCoordinateNode texCoord []

NODE MultiTextureTransform : SFTextureTransformNode [x3d]
  exposedField MFTextureTransformNode textureTransform []

NODE TextureCoordinateGenerator : SFTextureCoordinateNode [x3d]
  exposedField SFString    mode             "SPHERE"
  exposedField MFFloat     parameter        []

NODE ColorRGBA : SFColorNode [x3d]
  exposedField MFColorRGBA color            []           [0,1]

NODE IndexedQuadSet : SFGeometryNode [x3d]
  eventIn      MFInt32     set_index
  exposedField SFColorNode color            NULL
  exposedField SFCoordinateNode coord       NULL
  exposedField SFNormalNode normal          NULL
  exposedField SFTextureCoordinateNode texCoord NULL
  field        SFBool      ccw              TRUE
  field        SFBool      colorPerVertex   TRUE
  field        SFBool      normalPerVertex  TRUE
  field        SFBool      solid            TRUE
  field        MFInt32     index            []           [0,+I)
"""

declare(TABLE, family="x3d")
