"""X3D nodes that MPEG-4 lacks, and the X3D fields of nodes both have (ISO/IEC 19775-1).

Declared from the X3D abstract specification's node interfaces (field names,
access types, defaults and ranges as its "Interface" boxes give them), for the
nodes real X3D scenes use: Geometry2D, the triangle sets, LineSet, StaticGroup,
Metadata*, TextureProperties, FillProperties, key and string sensors and the
event utilities. X3D's ``metadata`` field is accepted on these nodes.

Nodes MPEG-4 also has keep their MPEG-4 interface and gain X3D's extra fields
(``Inline.load``, ``Appearance.fillProperties``, X3D ``LineProperties.linetype``,
``ImageTexture.textureProperties``, ...).
"""

from pyafx.scene.node import NODE_TYPES, declare

_META = "\n  exposedField SFMetadataNode metadata NULL\n"

_TRI = """
  exposedField SFColorNode color            NULL
  exposedField SFCoordinateNode coord       NULL
  exposedField SFNormalNode normal          NULL
  exposedField SFTextureCoordinateNode texCoord NULL
  field        SFBool      ccw              TRUE
  field        SFBool      colorPerVertex   TRUE
  field        SFBool      normalPerVertex  TRUE
  field        SFBool      solid            TRUE
""" + _META

_SEQUENCER = """
  eventIn      SFBool      next
  eventIn      SFBool      previous
  eventIn      SFFloat     set_fraction
  exposedField MFFloat     key              []
""" + _META

_METADATA = """
  exposedField SFString    name             ""
  exposedField SFString    reference        ""
""" + _META

TABLE = (
    "NODE LineSet : SFGeometryNode [x3d]" + _META + """
  exposedField SFColorNode color            NULL
  exposedField SFCoordinateNode coord       NULL
  exposedField MFInt32     vertexCount      []           [2,+I)
"""
    + "NODE TriangleSet : SFGeometryNode [x3d]" + _TRI
    + "NODE TriangleFanSet : SFGeometryNode [x3d]" + _TRI + """
  exposedField MFInt32     fanCount         []           [3,+I)
"""
    + "NODE TriangleStripSet : SFGeometryNode [x3d]" + _TRI + """
  exposedField MFInt32     stripCount       []           [3,+I)
"""
    + "NODE IndexedQuadSet : SFGeometryNode [x3d]" + _TRI + """
  eventIn      MFInt32     set_index
  field        MFInt32     index            []           [0,+I)
"""
    + "NODE IndexedTriangleSet : SFGeometryNode [x3d]" + _TRI + """
  eventIn      MFInt32     set_index
  field        MFInt32     index            []           [0,+I)
"""
    + "NODE IndexedTriangleFanSet : SFGeometryNode [x3d]" + _TRI + """
  eventIn      MFInt32     set_index
  field        MFInt32     index            []           [-1,+I)
"""
    + "NODE IndexedTriangleStripSet : SFGeometryNode [x3d]" + _TRI + """
  eventIn      MFInt32     set_index
  field        MFInt32     index            []           [-1,+I)
"""
    + "NODE Rectangle2D : SFGeometryNode [x3d]" + _META + """
  field        SFVec2f     size             2 2          (0,+I)
  field        SFBool      solid            FALSE
"""
    + "NODE Circle2D : SFGeometryNode [x3d]" + _META + """
  field        SFFloat     radius           1            (0,+I)
"""
    + "NODE Disk2D : SFGeometryNode [x3d]" + _META + """
  field        SFFloat     innerRadius      0            [0,+I)
  field        SFFloat     outerRadius      1            (0,+I)
  field        SFBool      solid            FALSE
"""
    + "NODE Arc2D : SFGeometryNode [x3d]" + _META + """
  field        SFFloat     endAngle         1.5707964    [-6.2831854,6.2831854]
  field        SFFloat     radius           1            (0,+I)
  field        SFFloat     startAngle       0            [-6.2831854,6.2831854]
"""
    + "NODE ArcClose2D : SFGeometryNode [x3d]" + _META + """
  field        SFString    closureType      "PIE"
  field        SFFloat     endAngle         1.5707964    [-6.2831854,6.2831854]
  field        SFFloat     radius           1            (0,+I)
  field        SFBool      solid            FALSE
  field        SFFloat     startAngle       0            [-6.2831854,6.2831854]
"""
    + "NODE Polyline2D : SFGeometryNode [x3d]" + _META + """
  field        MFVec2f     lineSegments     []
"""
    + "NODE Polypoint2D : SFGeometryNode [x3d]" + _META + """
  exposedField MFVec2f     point            []
"""
    + "NODE TriangleSet2D : SFGeometryNode [x3d]" + _META + """
  exposedField MFVec2f     vertices         []
  field        SFBool      solid            FALSE
"""
    + "NODE StaticGroup : SF3DNode [x3d]" + _META + """
  field        MF3DNode    children         []
  field        SFVec3f     bboxCenter       0 0 0
  field        SFVec3f     bboxSize         -1 -1 -1
"""
    + "NODE MetadataBoolean : SFMetadataNode [x3d]" + _METADATA + """
  exposedField MFBool      value            []
"""
    + "NODE MetadataDouble : SFMetadataNode [x3d]" + _METADATA + """
  exposedField MFDouble    value            []
"""
    + "NODE MetadataFloat : SFMetadataNode [x3d]" + _METADATA + """
  exposedField MFFloat     value            []
"""
    + "NODE MetadataInteger : SFMetadataNode [x3d]" + _METADATA + """
  exposedField MFInt32     value            []
"""
    + "NODE MetadataString : SFMetadataNode [x3d]" + _METADATA + """
  exposedField MFString    value            []
"""
    + "NODE MetadataSet : SFMetadataNode [x3d]" + _METADATA + """
  exposedField MFMetadataNode value         []
"""
    + "NODE TextureProperties : SFTexturePropertiesNode [x3d]" + _META + """
  exposedField SFFloat     anisotropicDegree 1           [1,+I)
  exposedField SFColorRGBA borderColor      0 0 0 0      [0,1]
  exposedField SFInt32     borderWidth      0            [0,1]
  exposedField SFString    boundaryModeS    "REPEAT"
  exposedField SFString    boundaryModeT    "REPEAT"
  exposedField SFString    boundaryModeR    "REPEAT"
  exposedField SFString    magnificationFilter "FASTEST"
  exposedField SFString    minificationFilter "FASTEST"
  exposedField SFString    textureCompression "FASTEST"
  exposedField SFFloat     texturePriority  0            [0,1]
  field        SFBool      generateMipMaps  FALSE
"""
    + "NODE FillProperties : SFFillPropertiesNode [x3d]" + _META + """
  exposedField SFBool      filled           TRUE
  exposedField SFColor     hatchColor       1 1 1        [0,1]
  exposedField SFBool      hatched          TRUE
  exposedField SFInt32     hatchStyle       1            [0,+I)
"""
    + "NODE KeySensor : SF3DNode [x3d]" + _META + """
  exposedField SFBool      enabled          TRUE
  eventOut     SFInt32     actionKeyPress
  eventOut     SFInt32     actionKeyRelease
  eventOut     SFBool      altKey
  eventOut     SFBool      controlKey
  eventOut     SFBool      isActive
  eventOut     SFString    keyPress
  eventOut     SFString    keyRelease
  eventOut     SFBool      shiftKey
"""
    + "NODE StringSensor : SF3DNode [x3d]" + _META + """
  exposedField SFBool      deletionAllowed  TRUE
  exposedField SFBool      enabled          TRUE
  eventOut     SFString    enteredText
  eventOut     SFString    finalText
  eventOut     SFBool      isActive
"""
    + "NODE BooleanFilter : SF3DNode [x3d]" + _META + """
  eventIn      SFBool      set_boolean
  eventOut     SFBool      inputFalse
  eventOut     SFBool      inputNegate
  eventOut     SFBool      inputTrue
"""
    + "NODE BooleanToggle : SF3DNode [x3d]" + _META + """
  eventIn      SFBool      set_boolean
  exposedField SFBool      toggle           FALSE
"""
    + "NODE BooleanTrigger : SF3DNode [x3d]" + _META + """
  eventIn      SFTime      set_triggerTime
  eventOut     SFBool      triggerTrue
"""
    + "NODE BooleanSequencer : SF3DNode [x3d]" + _SEQUENCER + """
  exposedField MFBool      keyValue         []
  eventOut     SFBool      value_changed
"""
    + "NODE IntegerSequencer : SF3DNode [x3d]" + _SEQUENCER + """
  exposedField MFInt32     keyValue         []
  eventOut     SFInt32     value_changed
"""
    + "NODE IntegerTrigger : SF3DNode [x3d]" + _META + """
  eventIn      SFBool      set_boolean
  exposedField SFInt32     integerKey       -1
  eventOut     SFInt32     triggerValue
"""
    + "NODE TimeTrigger : SF3DNode [x3d]" + _META + """
  eventIn      SFBool      set_boolean
  eventOut     SFTime      triggerTime
"""
)

#: X3D fields of nodes MPEG-4 also has: (node, rows).
EXTRA_FIELDS = {
    "Inline": """
  exposedField SFBool      load             TRUE
  field        SFVec3f     bboxCenter       0 0 0
  field        SFVec3f     bboxSize         -1 -1 -1
""",
    "Appearance": """
  exposedField SFFillPropertiesNode fillProperties NULL
  exposedField SFLinePropertiesNode lineProperties NULL
""",
    "LineProperties": """
  exposedField SFBool      applied          TRUE
  exposedField SFInt32     linetype         1            [1,+I)
  exposedField SFFloat     linewidthScaleFactor 0
""",
    "ImageTexture": "  field        SFTexturePropertiesNode textureProperties NULL\n",
    "PixelTexture": "  field        SFTexturePropertiesNode textureProperties NULL\n",
    "MovieTexture": "  field        SFTexturePropertiesNode textureProperties NULL\n",
}


def _extend() -> None:
    for name, rows in EXTRA_FIELDS.items():
        tmp = declare(f"NODE X3dExtra_{name} : SFWorldNode\n{rows}")[0]
        NODE_TYPES.pop(tmp.name)
        decl = NODE_TYPES[name]
        for fname, fd in tmp.fields.items():
            decl.fields.setdefault(fname, fd)


declare(TABLE, family="x3d")
_extend()
