"""X3D nodes that X3D MultiTexture scenes use (ISO/IEC 19775-1).

The other X3D nodes MPEG-4 lacks are in :mod:`.x3d_components`.
"""

from pyafx.scene.node import declare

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
"""

declare(TABLE, family="x3d")
