"""BIFS coding tables, derived from the MPEG-4 node templates.

The templates (:mod:`pyafx.scene.nodes.mpeg4_generated`, generated from GPAC's
LGPL-2.1 template files) give each node's BIFS version, NDT memberships and field
rows with ``%q``/``%a``/``%b``. From them this module derives, per node, what the
decoder needs (ISO/IEC 14496-11 §8.8):

- the field lists of the four coding modes and the bits of an index in each:
  DEF (field + exposedField), IN (eventIn + exposedField), OUT (eventOut +
  exposedField), DYN (animatable); an index takes ``bitsize(count - 1)`` bits;
- each NDT's node codes per version (code 0 escapes to the next version's table,
  in version 2 code 1 names a PROTO) — :func:`ndt_bits` and :func:`node_name`;
- each field's quantisation category, bit count (category 13) and bounds.

Examples
--------
>>> c = coding("Transform")
>>> [f.name for f in c.def_fields][:3], c.def_bits
(['center', 'children', 'rotation'], 3)
>>> c.in_bits, c.out_bits
(3, 3)
>>> ndt_bits("SFGeometryNode", 1), node_name("SFGeometryNode", 1, 2)
(5, 'Box')
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

from pyafx.scene.nodes import mpeg4_generated as gen
from pyafx.scene.nodes import node_codes

#: The last BIFS version whose tables exist (a code-0 escape past it is an error).
LAST_VERSION = max(n.version for n in gen.NODES.values())


def bit_size(n: int) -> int:
    """Bits needed to write the unsigned integer ``n`` (0 for 0).

    >>> [bit_size(i) for i in (0, 1, 2, 3, 4, 255, 256)]
    [0, 1, 2, 2, 3, 8, 9]
    """
    return int(n).bit_length()


class FieldCoding:
    """A template field row with what the decoder asks of it precomputed (the SF type,
    node-ness, NDT), since it asks for every value it decodes."""

    __slots__ = ("name", "kind", "type", "sf", "multi", "is_node", "ndt", "quant", "quant_bits", "anim",
                 "bounds")

    def __init__(self, f: gen.FieldTemplate):
        self.name, self.kind, self.type = f.name, f.kind, f.type
        self.sf = "SF" + f.type[2:]
        self.multi = f.type.startswith("MF")
        self.is_node, self.ndt = f.is_node, f.ndt
        self.quant, self.quant_bits, self.anim, self.bounds = f.quant, f.quant_bits, f.anim, f.bounds

    def __repr__(self) -> str:
        return f"FieldCoding({self.kind} {self.type} {self.name})"


@dataclass(frozen=True)
class NodeCoding:
    """A node's field lists per coding mode and their index bits."""

    name: str
    version: int
    fields: tuple[FieldCoding, ...]
    def_fields: tuple[FieldCoding, ...]
    in_fields: tuple[FieldCoding, ...]
    out_fields: tuple[FieldCoding, ...]
    dyn_fields: tuple[FieldCoding, ...]

    @property
    def def_bits(self) -> int:
        return bit_size(len(self.def_fields) - 1) if self.def_fields else 0

    @property
    def in_bits(self) -> int:
        return bit_size(len(self.in_fields) - 1) if self.in_fields else 0

    @property
    def out_bits(self) -> int:
        return bit_size(len(self.out_fields) - 1) if self.out_fields else 0

    @property
    def dyn_bits(self) -> int:
        return bit_size(len(self.dyn_fields) - 1) if self.dyn_fields else 0

    def child_field(self) -> FieldCoding | None:
        """The field a NodeInsertion command inserts into (``children``)."""
        for f in self.fields:
            if f.name == "children" and f.is_node:
                return f
        return None


@lru_cache(maxsize=None)
def coding(name: str) -> NodeCoding:
    """The coding tables of MPEG-4 node ``name`` (``KeyError`` if it is not one)."""
    t = gen.NODES[name]
    rows = {f.name: FieldCoding(f) for f in t.fields}

    def mode(m):
        return tuple(rows[f.name] for f in t.fields_in_mode(m))
    return NodeCoding(name, t.version, tuple(rows.values()), mode("def"), mode("in"), mode("out"), mode("dyn"))


@lru_cache(maxsize=None)
def ndt_bits(ndt: str, version: int) -> int:
    """Bits of a node code in ``ndt``'s table of BIFS ``version``.

    Version 2 reserves code 1 for PROTO instances in *every* NDT, so a version-2
    table with no node still takes 1 bit (0 = escape, 1 = PROTO), as GPAC's
    tables have it; other empty tables take 0 bits (their code is always the escape).

    >>> ndt_bits("SFDepthTextureNode", 1), ndt_bits("SFDepthTextureNode", 2), ndt_bits("SFDepthTextureNode", 5)
    (0, 1, 2)
    """
    return node_codes.ndt_bits(ndt, version)


@lru_cache(maxsize=None)
def node_name(ndt: str, version: int, code: int) -> str | None:
    """The node that ``code`` names in ``ndt``'s table of ``version`` (None: unused code)."""
    return node_codes.node_from_code(ndt, version, code)


def ndt_size(ndt: str, version: int) -> int:
    """How many nodes ``ndt``'s table of ``version`` lists."""
    return len(gen.NDT_NODES.get((ndt, version), ()))


def is_mpeg4_node(name: str) -> bool:
    return name in gen.NODES
