"""Shape, geometry and geometry-property nodes (VRML97 / MPEG-4 BIFS)."""

from pyafx.scene.node import declare

TABLE = """
NODE Shape : SF3DNode SF2DNode SFShapeNode
  exposedField SFAppearanceNode appearance  NULL
  exposedField SFGeometryNode   geometry    NULL

NODE IndexedFaceSet : SFGeometryNode
  eventIn      MFInt32     set_colorIndex
  eventIn      MFInt32     set_coordIndex
  eventIn      MFInt32     set_normalIndex
  eventIn      MFInt32     set_texCoordIndex
  exposedField SFColorNode color            NULL
  exposedField SFCoordinateNode coord       NULL
  exposedField SFNormalNode normal          NULL
  exposedField SFTextureCoordinateNode texCoord NULL
  field        SFBool      ccw              TRUE
  field        MFInt32     colorIndex       []           [-1,+I)
  field        SFBool      colorPerVertex   TRUE
  field        SFBool      convex           TRUE
  field        MFInt32     coordIndex       []           [-1,+I)
  field        SFFloat     creaseAngle      0            [0,+I)
  field        MFInt32     normalIndex      []           [-1,+I)
  field        SFBool      normalPerVertex  TRUE
  field        SFBool      solid            TRUE
  field        MFInt32     texCoordIndex    []           [-1,+I)

NODE IndexedLineSet : SFGeometryNode
  eventIn      MFInt32     set_colorIndex
  eventIn      MFInt32     set_coordIndex
  exposedField SFColorNode color            NULL
  exposedField SFCoordinateNode coord       NULL
  field        MFInt32     colorIndex       []           [-1,+I)
  field        SFBool      colorPerVertex   TRUE
  field        MFInt32     coordIndex       []           [-1,+I)

NODE PointSet : SFGeometryNode
  exposedField SFColorNode color            NULL
  exposedField SFCoordinateNode coord       NULL

NODE Box : SFGeometryNode
  field        SFVec3f     size             2 2 2        (0,+I)
  field        SFBool      solid            TRUE

NODE Sphere : SFGeometryNode
  field        SFFloat     radius           1            (0,+I)
  field        SFBool      solid            TRUE

NODE Cylinder : SFGeometryNode
  field        SFBool      bottom           TRUE
  field        SFFloat     height           2            (0,+I)
  field        SFFloat     radius           1            (0,+I)
  field        SFBool      side             TRUE
  field        SFBool      top              TRUE
  field        SFBool      solid            TRUE

NODE Cone : SFGeometryNode
  field        SFFloat     bottomRadius     1            (0,+I)
  field        SFFloat     height           2            (0,+I)
  field        SFBool      side             TRUE
  field        SFBool      bottom           TRUE
  field        SFBool      solid            TRUE

NODE Coordinate : SFCoordinateNode
  exposedField MFVec3f     point            []

NODE Normal : SFNormalNode
  exposedField MFVec3f     vector           []

NODE Color : SFColorNode
  exposedField MFColor     color            []           [0,1]

NODE TextureCoordinate : SFTextureCoordinateNode
  exposedField MFVec2f     point            []

NODE Text : SFGeometryNode
  exposedField MFString    string           []
  exposedField SFFontStyleNode fontStyle    NULL
  exposedField MFFloat     length           []
  exposedField SFFloat     maxExtent        0
  field        SFBool      solid            FALSE

NODE FontStyle : SFFontStyleNode
  exposedField MFString    family           ["SERIF"]
  exposedField SFBool      horizontal       TRUE
  exposedField MFString    justify          ["BEGIN"]
  exposedField SFString    language         ""
  exposedField SFBool      leftToRight      TRUE
  exposedField SFFloat     size             1            (0,+I)
  exposedField SFFloat     spacing          1            [0,+I)
  exposedField SFString    style            "PLAIN"
  exposedField SFBool      topToBottom      TRUE
"""

declare(TABLE, family="geometry")
