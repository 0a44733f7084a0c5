"""BIFS v2 PROTO coding (ISO/IEC 14496-11 §8.6.3, §8.7.2): the interface rows, and
what an instance of a declared PROTO needs from the decoder.

A PROTO declaration codes its interface (event type, field type, name, default) and
then either the URLs of an EXTERNPROTO or its body: sub-PROTOs, nodes and ROUTEs,
where a node's field may be ``IS`` bound to an interface field. The decoder keeps the
body as a bit range and decodes it again for every instance with the instance's
values bound to the IS fields: the scene graph holds the expansion, as the text
readers build it (:class:`pyafx.scene.node.ProtoInstance` on its root).

Examples
--------
>>> f = ProtoField("field", 37, "size")
>>> f.type, f.sf, f.multi, f.decl.type.name
('MFVec3f', 'SFVec3f', True, 'MFVec3f')
"""

from __future__ import annotations

from dataclasses import dataclass, field

from pyafx.scene.fields import FIELD_TYPES
from pyafx.scene.node import FieldDecl

#: The 6-bit field type codes of PROTO and Script interfaces (GPAC's numbering, as its
#: encoder writes them): SF types 0–14, MF types 32 + the SF code, MFURL 50, MFScript 51.
FIELD_CODES = {0: "SFBool", 1: "SFFloat", 2: "SFTime", 3: "SFInt32", 4: "SFString", 5: "SFVec3f",
               6: "SFVec2f", 7: "SFColor", 8: "SFRotation", 9: "SFImage", 10: "SFNode", 11: "SFVec4f",
               12: "SFURL", 13: "SFScript", 14: "SFCommandBuffer", 45: "SFAttrRef", 46: "MFAttrRef",
               50: "MFURL", 51: "MFScript"}
FIELD_CODES.update({32 + k: "MF" + v[2:] for k, v in list(FIELD_CODES.items()) if k <= 11})
#: Field type name → its 6-bit code (the inverse of ``FIELD_CODES``, for the encoder).
FIELD_TYPE_CODES = {t: code for code, t in FIELD_CODES.items()}
#: PROTO interface event types (2 bits) and Script field kinds (2 bits).
PROTO_ACCESS = ("field", "exposedField", "eventIn", "eventOut")
SCRIPT_ACCESS = ("field", "eventIn", "eventOut")



def field_code(decl: FieldDecl) -> int:
    """The 6-bit field type code of an interface field (the inverse of :data:`FIELD_CODES`;
    a URL-typed MFString is MFURL, 50, as GPAC codes it).

    >>> from pyafx.scene.fields import FIELD_TYPES
    >>> mf, url = FIELD_TYPES["MFVec3f"], FIELD_TYPES["MFString"]
    >>> field_code(FieldDecl("field", mf, "p", None)), field_code(FieldDecl("field", url, "u", None, url=True))
    (37, 50)
    """
    name = decl.type.name
    if getattr(decl, "url", False) and name in ("SFString", "MFString"):
        name = "SFURL" if name == "SFString" else "MFURL"
    code = FIELD_TYPE_CODES.get(name)
    if code is None:
        raise ValueError(f"field type {name} has no BIFS interface code")
    return code


class ProtoField:
    """An interface row, with the attributes the field decoder asks of a template field
    (:class:`~pyafx.formats.bifs.tables.FieldCoding`): no quantisation, SFWorldNode for nodes."""

    __slots__ = ("name", "kind", "type", "sf", "multi", "is_node", "ndt", "quant", "quant_bits", "anim",
                 "bounds", "decl")

    def __init__(self, access: str, code: int, name: str, default=None):
        t = FIELD_CODES.get(code)
        if t is None:
            raise ValueError(f"field type code {code} is not a BIFS field type")
        self.name, self.kind, self.type = name, access, t
        self.sf = "SF" + t[2:]
        self.multi = t.startswith("MF")
        self.is_node = self.sf == "SFNode"
        self.ndt = "SFWorldNode" if self.is_node else None
        self.quant = self.quant_bits = self.anim = 0
        self.bounds = None
        stored = {"SFURL": "SFString", "MFURL": "MFString", "SFScript": "SFString",
                  "MFScript": "MFString"}.get(t, t)
        if stored not in FIELD_TYPES:           # MFImage: in the code table, in no node's interface
            raise ValueError(f"field type {t} (code {code}) is not a type an interface field can have")
        self.decl = FieldDecl(access, FIELD_TYPES[stored], name, default,
                              "SFWorldNode" if self.is_node else None, url=t in ("SFURL", "MFURL"))

    @property
    def is_event(self) -> bool:
        return self.kind in ("eventIn", "eventOut")

    def __repr__(self) -> str:
        return f"ProtoField({self.kind} {self.type} {self.name})"


def mode_fields(fields: list[ProtoField], mode: str) -> list[ProtoField]:
    """An interface's rows in a coding mode: ``all``, ``def`` (field, exposedField),
    ``in`` (eventIn, exposedField), ``out`` (eventOut, exposedField).

    >>> rows = [ProtoField("eventIn", 1, "a"), ProtoField("exposedField", 1, "b"), ProtoField("field", 1, "c")]
    >>> [f.name for f in mode_fields(rows, "def")], [f.name for f in mode_fields(rows, "in")]
    (['b', 'c'], ['a', 'b'])
    """
    keep = {"all": PROTO_ACCESS, "def": ("field", "exposedField"), "in": ("eventIn", "exposedField"),
            "out": ("eventOut", "exposedField")}[mode]
    return [f for f in fields if f.kind in keep]


@dataclass
class BifsProto:
    """A decoded PROTO or EXTERNPROTO declaration.

    Attributes
    ----------
    proto_id, name :
        The id instances name it by; its name (``Proto<i>`` without useNames, as GPAC).
    fields : list of ProtoField
        The interface, in order; ``decl.default`` holds each field's coded default.
    urls : list of str or None
        An EXTERNPROTO's URLs (None: a PROTO with a body).
    data, body_bit, au_name, use_names :
        Where the body lies (the access unit or command buffer it came in), to decode it
        again per instance.
    """

    proto_id: int
    name: str
    fields: list[ProtoField] = field(default_factory=list)
    urls: list[str] | None = None
    data: bytes = b""
    body_bit: int = 0
    au_name: str = ""
    use_names: bool = False
    structure: object = None        # the ProtoStructure writers code (pyafx.scene.node)
    qp_state: tuple = (None, [])    # the QuantizationParameter state where it is declared

    @property
    def interface(self) -> dict[str, FieldDecl]:
        return {f.name: f.decl for f in self.fields}


__all__ = ["field_code", "ProtoField", "BifsProto", "FIELD_CODES", "FIELD_TYPE_CODES", "PROTO_ACCESS", "SCRIPT_ACCESS",
           "mode_fields"]
