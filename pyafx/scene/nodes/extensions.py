"""Documented extensions of Castle Game Engine, x_ite and Titania, read as known nodes and fields.

Files written for those browsers use them freely; known here, they load without
the unknown-node warning, round-trip with their types, and validate. pyafx draws
what it can of them (an ``ImageTexture.alphaChannel`` of ``"NONE"`` is an opaque
texture to it as to Castle; nodes it cannot draw, like ``Teapot``, warn at render
time as any undrawn geometry does).

Sources (read for the interfaces, June 2026):

- Castle Game Engine, https://castle-engine.io/x3d_extensions.php and the
  per-component pages ``x3d_implementation_*_extensions.php``: ``Shape.shading``,
  ``Appearance.blendMode`` / ``normalMap`` / ``heightMap`` / ``alphaChannel``,
  ``BlendMode``, texture ``alphaChannel``, ``Fog.volumetric*``, ``Teapot``, ``Logger``,
  ``KambiNavigationInfo`` / ``NavigationInfo.timeOriginAtLoad`` / ``headBobbing*`` /
  ``headlightNode``, ``KambiInline``, primitive ``texCoord`` / ``slices`` / ``stacks`` /
  ``divisions``, ``Material.mirror``, ``MatrixTransform``, ``Plane``, ``Toggler``,
  ``Text3D``, ``ColorSetInterpolator``, ``VectorInterpolator``, ``Viewpoint.direction``
  / ``up`` / ``gravityUp``.
- x_ite, https://create3000.github.io/x_ite/ (components): ``BlendMode`` (as Castle's,
  used through ``Appearance.blendMode``), ``DepthMode`` / ``Appearance.depthMode``.
- Titania (create3000's editor, the same author as x_ite) writes x_ite's nodes.

Examples
--------
>>> from pyafx.scene.node import NODE_TYPES
>>> NODE_TYPES["Teapot"].fields["size"].default.tolist(), NODE_TYPES["Shape"].fields["shading"].default
([3.0, 3.0, 3.0], 'DEFAULT')
>>> "timeOriginAtLoad" in NODE_TYPES["KambiNavigationInfo"].fields
True
"""

from __future__ import annotations

from pyafx.scene.node import NODE_TYPES, NodeDecl, declare

#: New nodes (each with X3D's ``metadata``).
_NODES = """
NODE Teapot : SFGeometryNode [x3d]
  field        SFVec3f     size             3 3 3
  field        SFBool      solid            TRUE
  field        SFBool      manifold         FALSE
  exposedField SFTextureCoordinateNode texCoord NULL
  exposedField SFMetadataNode metadata      NULL

NODE Plane : SFGeometryNode [x3d]
  exposedField SFVec2f     size             2 2
  exposedField SFBool      solid            TRUE
  exposedField SFTextureCoordinateNode texCoord NULL
  exposedField SFMetadataNode metadata      NULL

NODE Text3D : SFGeometryNode [x3d]
  exposedField MFString    string           []
  exposedField SFFontStyleNode fontStyle    NULL
  exposedField MFFloat     length           []
  exposedField SFFloat     maxExtent        0
  exposedField SFFloat     depth            0.1
  exposedField SFBool      solid            TRUE
  exposedField SFMetadataNode metadata      NULL

NODE Logger : SF3DNode [x3d]
  exposedField SFInt32     level            1
  field        SFString    logFile          ""
  exposedField SFBool      enabled          TRUE
  eventIn      SFString    write
  exposedField SFMetadataNode metadata      NULL

NODE BlendMode : SFBlendModeNode [x3d]
  exposedField SFString    srcFactor        "src_alpha"
  exposedField SFString    destFactor       "one_minus_src_alpha"
  exposedField SFColor     color            1 1 1
  exposedField SFFloat     colorTransparency 0
  exposedField SFString    sourceColorFactor "SRC_ALPHA"
  exposedField SFString    sourceAlphaFactor "ONE"
  exposedField SFString    destinationColorFactor "ONE_MINUS_SRC_ALPHA"
  exposedField SFString    destinationAlphaFactor "ONE_MINUS_SRC_ALPHA"
  exposedField SFString    colorEquation    "FUNC_ADD"
  exposedField SFString    alphaEquation    "FUNC_ADD"
  exposedField SFColorRGBA blendColor       0 0 0 0
  exposedField SFMetadataNode metadata      NULL

NODE DepthMode : SFDepthModeNode [x3d]
  exposedField SFVec2f     polygonOffset    0 0
  exposedField SFVec2f     depthRange       0 1
  exposedField SFBool      depthTest        TRUE
  exposedField SFString    depthFunction    "LESS_EQUAL"
  exposedField SFBool      depthMask        TRUE
  exposedField SFMetadataNode metadata      NULL

NODE MatrixTransform : SF3DNode [x3d]
  eventIn      MF3DNode    addChildren
  eventIn      MF3DNode    removeChildren
  exposedField MF3DNode    children         []
  exposedField SFMatrix4f  matrix           1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1
  field        SFVec3f     bboxCenter       0 0 0
  field        SFVec3f     bboxSize         -1 -1 -1
  exposedField SFMetadataNode metadata      NULL

NODE Toggler : SF3DNode [x3d]
  exposedField SFBool      status           FALSE
  exposedField SFBool      notStatus        TRUE
  eventIn      SFBool      toggle
  eventIn      SFBool      set_status
  exposedField SFBool      enabled          TRUE
  eventOut     SFBool      changed
  eventOut     SFBool      on
  eventOut     SFBool      off
  exposedField SFMetadataNode metadata      NULL

NODE ColorSetInterpolator : SF3DNode [x3d]
  eventIn      SFFloat     set_fraction
  exposedField MFFloat     key              []
  exposedField MFColor     keyValue         []
  eventOut     MFColor     value_changed
  exposedField SFMetadataNode metadata      NULL

NODE VectorInterpolator : SF3DNode [x3d]
  eventIn      SFFloat     set_fraction
  exposedField MFFloat     key              []
  exposedField MFFloat     keyValue         []
  eventOut     MFFloat     value_changed
  exposedField SFMetadataNode metadata      NULL
"""

#: Extension fields of nodes the standard defines: ``(nodes, field rows)``.
_FIELDS = (
    (("Shape",), """
  exposedField SFString    shading          "DEFAULT"
  exposedField SFBool      render           TRUE
  exposedField SFString    collision        "DEFAULT"
"""),
    (("Appearance",), """
  exposedField SFBlendModeNode blendMode    NULL
  exposedField SFDepthModeNode depthMode    NULL
  exposedField SFTextureNode normalMap      NULL
  exposedField SFTextureNode heightMap      NULL
  exposedField SFFloat     heightMapScale   0.01
  exposedField SFBool      shadowCaster     TRUE
  exposedField MFNode      effects          []
  exposedField SFString    alphaChannel     "AUTO"
"""),
    (("ImageTexture", "MovieTexture", "PixelTexture", "ComposedCubeMapTexture", "ImageCubeMapTexture",
      "GeneratedCubeMapTexture", "ImageTexture3D", "PixelTexture3D", "ComposedTexture3D"), """
  field        SFString    alphaChannel     "AUTO"
"""),
    (("Fog", "LocalFog"), """
  exposedField SFBool      volumetric       FALSE
  exposedField SFVec3f     volumetricDirection 0 -1 0
  exposedField SFFloat     volumetricVisibilityStart 0
"""),
    (("NavigationInfo",), """
  field        SFBool      timeOriginAtLoad FALSE
  exposedField SFFloat     headBobbing      0.02
  exposedField SFTime      headBobbingTime  0.5
  exposedField SFNode      headlightNode    NULL
"""),
    (("Box",), """
  exposedField SFTextureCoordinateNode texCoord NULL
  exposedField SFInt32     divisions        -1
  field        SFBool      ccw              TRUE
"""),
    (("Cone", "Cylinder", "Sphere"), """
  exposedField SFTextureCoordinateNode texCoord NULL
  exposedField SFInt32     slices           -1
  exposedField SFInt32     stacks           -1
"""),
    (("Extrusion",), """
  exposedField SFTextureCoordinateNode texCoord NULL
"""),
    (("Material",), """
  exposedField SFFloat     mirror           0
"""),
    (("Viewpoint", "OrthoViewpoint"), """
  exposedField MFVec3f     direction        []
  exposedField MFVec3f     up               []
  exposedField SFVec3f     gravityUp        0 -1 0
"""),
)

#: Castle's old names of standard nodes, with extension fields: (name, node it extends, rows).
_RENAMED_NODES = (
    ("KambiNavigationInfo", "NavigationInfo", ""),
    ("KambiInline", "Inline", """
  exposedField MFString    replaceNames     []
  exposedField MFNode      replaceNodes     []
"""),
)


def _declare_all() -> None:
    declare(_NODES, family="extension")
    for names, rows in _FIELDS:
        for name in names:
            decl = NODE_TYPES.get(name)
            if decl is None:
                continue
            probe = declare(f"NODE Ext_{name}_ : SF3DNode\n" + rows, family="extension")[0]
            del NODE_TYPES[probe.name]
            for fname, fd in probe.fields.items():
                decl.fields.setdefault(fname, fd)
    for name, base, rows in _RENAMED_NODES:
        b = NODE_TYPES[base]
        extra = declare(f"NODE Ext_{name}_ : SF3DNode\n" + rows, family="extension")[0] if rows.strip() else None
        fields = dict(b.fields)
        if extra is not None:
            del NODE_TYPES[extra.name]
            fields.update(extra.fields)
        NODE_TYPES[name] = NodeDecl(name, b.ndts, fields, family="extension", x3d_only=True)


_declare_all()
