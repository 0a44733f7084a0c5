"""Depth image-based representation, version 2 (AFX Amd 1, 4.5.4).

Defaults are the standard's (docs/standard.md §2.1), not GPAC's; ``fieldOfView`` and
``splatMinMax`` are always written so no reader's defaults change a file's meaning.
"""

from pyafx.scene.node import declare

TABLE = """
NODE DepthImageV2 : SF3DNode SFDepthImageNode
  exposedField SFVec3f     position         0 0 10
  exposedField SFRotation  orientation      0 0 1 0
  exposedField SFVec2f     fieldOfView      0.785398 0.785398  (0,+I)  !write
  exposedField SFFloat     nearPlane        10           (0,+I)
  exposedField SFFloat     farPlane         100          (0,+I)
  field        SFVec2f     splatMinMax      0.1115 0.9875      !write
  exposedField SFBool      orthographic     TRUE
  field        SFDepthTextureNode diTexture NULL

NODE SimpleTextureV2 : SFDepthTextureNode
  field        SFTextureNode texture        NULL
  field        SFTextureNode depth          NULL
  field        SFTextureNode normal         NULL
  field        SFTextureNode splatU         NULL
  field        SFTextureNode splatV         NULL

NODE PointTextureV2 : SFDepthTextureNode
  field        SFInt32     width            256          [1,+I)
  field        SFInt32     height           256          [1,+I)
  field        SFInt32     depthNbBits      7            [0,31]
  field        MFInt32     depth            []           [0,+I)
  field        MFColor     color            []           [0,1]
  field        SFNormalNode normal          NULL
  field        MFVec3f     splatU           []
  field        MFVec3f     splatV           []
"""

declare(TABLE, family="dibr")
