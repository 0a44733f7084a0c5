"""Every X3D 4.0 node, from Web3D's own definitions (:mod:`.x3d4_generated`), with
pyafx's MPEG-4 differences written out here by hand.

The hand tables (core, geometry, texture, x3d, x3d_components ...) and the MPEG-4
templates (:mod:`.mpeg4`) stay authoritative for the nodes they declare; from X3D 4.0
a node they declare gains only the fields it lacks (``metadata`` everywhere,
``Appearance.alphaMode``, ``Material.emissiveTexture`` ...). A node they do not
declare is declared from X3D 4.0 (family ``'x3d4'``): read, validated for types and
written back, and drawn where pyafx draws its type.

The differences, all of them:

- :data:`RENAMED`: X3D 4.0 names of fields that X3D 3 and MPEG-4 call otherwise
  (``Switch.children`` is ``choice``, ``LOD.children`` is ``level``); readers store
  them under the MPEG-4 name (:func:`field_alias`), writers write that name.
- :data:`MPEG4_WINS`: nodes MPEG-4 also defines, differently (MPEG-4's 2D
  ``Layout`` has an SFVec2f ``size``, X3D's Layout an MFFloat one): a field both
  have with different types keeps MPEG-4's type.
- X3D's abstract node types map onto pyafx's node data types (:data:`NDT_OF`), so a
  field of a hand table accepts the X3D nodes that belong there.
- Fields whose X3D type pyafx has no representation for (:data:`UNSUPPORTED_TYPES`)
  are left out: a file that sets one gets the unknown-field warning.

Examples
--------
>>> from pyafx.scene.node import NODE_TYPES
>>> NODE_TYPES["PhysicalMaterial"].family, "SFMaterialNode" in NODE_TYPES["PhysicalMaterial"].ndts
('x3d4', True)
>>> field_alias("Switch", "children"), "metadata" in NODE_TYPES["Box"].fields
('choice', True)
"""

from __future__ import annotations

from pyafx.scene.fields import ACCESS_ALIASES, FIELD_TYPES, field_type
from pyafx.scene.node import NODE_TYPES, FieldDecl, NodeDecl, parse_default
from pyafx.scene.nodes.x3d4_generated import NODES

#: X3D 4.0 field names → the name pyafx (MPEG-4, X3D 3) stores the value under.
RENAMED: dict[tuple[str, str], str] = {
    ("Switch", "children"): "choice",
    ("LOD", "children"): "level",
    # X3D 3's names of the cube map faces (X3D 4.0 adds "Texture"); Castle and x_ite read both
    **{("ComposedCubeMapTexture", side): side + "Texture"
       for side in ("back", "bottom", "front", "left", "right", "top")},
}
#: Where a field both define has different types, MPEG-4's is kept (the nodes here).
MPEG4_WINS = frozenset({"Layout", "NurbsCurve2D", "Sound", "Text", "FontStyle"})
#: X3D types pyafx holds no value of.
UNSUPPORTED_TYPES = frozenset({"MFQuaternion", "SFQuaternion", "MFImage"})
#: X3D abstract node type → pyafx node data type (the first match in a node's ancestry wins).
NDT_OF = {
    "X3DGeometryNode": "SFGeometryNode",
    "X3DAppearanceNode": "SFAppearanceNode",
    "X3DMaterialNode": "SFMaterialNode",
    "X3DTextureNode": "SFTextureNode",
    "X3DTextureTransformNode": "SFTextureTransformNode",
    "X3DTextureCoordinateNode": "SFTextureCoordinateNode",
    "X3DCoordinateNode": "SFCoordinateNode",
    "X3DNormalNode": "SFNormalNode",
    "X3DColorNode": "SFColorNode",
    "X3DFontStyleNode": "SFFontStyleNode",
    "X3DChildNode": "SF3DNode",
    "X3DShapeNode": "SFShapeNode",
    "X3DViewpointNode": "SFViewpointNode",
    "X3DBackgroundNode": "SFBackground3DNode",
    "X3DViewportNode": "SFViewportNode",
}
_METADATA = ("MetadataBoolean", "MetadataInteger", "MetadataFloat", "MetadataDouble", "MetadataString",
             "MetadataSet")
#: X3D containerField defaults, by node (the XML reader's default for a child element).
CONTAINER_FIELD: dict[str, str] = {name: cf for name, (_, cf, _) in NODES.items()}


def field_alias(node_type: str, name: str) -> str:
    """The name a field given as ``name`` on a ``node_type`` is stored under."""
    return RENAMED.get((node_type, name), name)


def _ndts(bases) -> frozenset:
    out = {"SFWorldNode"}
    out.update(NDT_OF[b] for b in bases if b in NDT_OF)
    if any(b == "X3DMetadataObject" for b in bases):
        out.add("SFMetadataNode")
    return frozenset(out)


def _field_ndt(ftype: str, accepts: tuple) -> str | None:
    """A node field's node data type: the one pyafx NDT its accepted X3D types share, else any."""
    if set(accepts) <= set(_METADATA) and accepts:
        return "SFMetadataNode"
    ndts = {NDT_OF.get(a) for a in accepts}
    if len(ndts) == 1 and None not in ndts:
        return ndts.pop()
    return None


def _decl(row) -> FieldDecl | None:
    fname, ftype, access, default, _origin, accepts = row
    if ftype in UNSUPPORTED_TYPES or ftype not in FIELD_TYPES:
        return None
    ft, _ = field_type(ftype)
    acc = ACCESS_ALIASES.get(access, access)
    value = None if acc in ("eventIn", "eventOut") else parse_default(ft, default)
    return FieldDecl(acc, ft, fname, value, _field_ndt(ftype, accepts) if ft.kind == "node" else None)


def _declare_all() -> None:
    for name, (bases, _cf, rows) in NODES.items():
        decl = NODE_TYPES.get(name)
        if decl is None:
            fields = {}
            for row in rows:
                fd = _decl(row)
                if fd is not None:
                    fields[fd.name] = fd
            NODE_TYPES[name] = NodeDecl(name, _ndts(bases), fields, family="x3d4", x3d_only=True)
            continue
        decl.ndts = decl.ndts | _ndts(bases)
        for row in rows:
            fname = row[0]
            if RENAMED.get((name, fname), fname) != fname or fname in decl.fields:
                continue
            fd = _decl(row)
            if fd is not None and not (name in MPEG4_WINS and fname in decl.fields):
                decl.fields[fname] = fd


_declare_all()

__all__ = ["RENAMED", "MPEG4_WINS", "UNSUPPORTED_TYPES", "NDT_OF", "CONTAINER_FIELD", "field_alias"]
