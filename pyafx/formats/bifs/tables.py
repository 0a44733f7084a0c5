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


#: Quantisation category → (QP on-flag, min, max, bit-count fields of QuantizationParameter)
#: (14496-11 §8.8.3.2, Table 28); categories 9 and 10 (normals, rotations) have no bounds.
QP_FIELDS = {
    1: ("position3DQuant", "position3DMin", "position3DMax", "position3DNbBits"),
    2: ("position2DQuant", "position2DMin", "position2DMax", "position2DNbBits"),
    3: ("drawOrderQuant", "drawOrderMin", "drawOrderMax", "drawOrderNbBits"),
    4: ("colorQuant", "colorMin", "colorMax", "colorNbBits"),
    5: ("textureCoordinateQuant", "textureCoordinateMin", "textureCoordinateMax", "textureCoordinateNbBits"),
    6: ("angleQuant", "angleMin", "angleMax", "angleNbBits"),
    7: ("scaleQuant", "scaleMin", "scaleMax", "scaleNbBits"),
    8: ("keyQuant", "keyMin", "keyMax", "keyNbBits"),
    9: ("normalQuant", None, None, "normalNbBits"),
    10: ("normalQuant", None, None, "normalNbBits"),
    11: ("sizeQuant", "sizeMin", "sizeMax", "sizeNbBits"),
    12: ("sizeQuant", "sizeMin", "sizeMax", "sizeNbBits"),
}


def quantize_linear(values, lo, hi, nbits: int):
    """Linear quantisation, the inverse of the decoder's ``dequantize``:
    ``round((v − lo)·(2^nbits − 1)/(hi − lo))`` per column (14496-11 §8.8.3.4).

    Returns ``(codes as uint64, None)``, or ``(None, flat index of the first value
    outside [lo, hi])``; values within float32 rounding of a bound are clamped to it.

    Examples
    --------
    >>> quantize_linear([[0.0], [0.5], [1.0]], [0.0], [1.0], 2)[0].ravel().tolist()
    [0, 2, 3]
    >>> quantize_linear([[2.0]], [0.0], [1.0], 2)[1]
    0
    """
    import numpy as np

    v = np.asarray(values, np.float64)
    lo = np.asarray(lo, np.float64)
    hi = np.asarray(hi, np.float64)
    top = (1 << nbits) - 1
    span = hi - lo
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        return None, 0
    slack = np.maximum(np.abs(span), np.maximum(np.abs(lo), np.abs(hi))) * 1e-6 + 1e-30
    bad = (v < lo - slack) | (v > hi + slack) | ~np.isfinite(v)
    if bad.any():
        return None, int(np.flatnonzero(bad.reshape(-1))[0])
    if top == 0:
        return np.zeros(v.shape, np.uint64), None
    safe = np.where(span > 0, span, 1.0)
    q = np.floor((v - lo) * top / safe + 0.5)
    q = np.where(span > 0, q, 0.0)
    return np.clip(q, 0, top).astype(np.uint64), None


def unit_sphere_codes(rows, nbits: int, ncomp: int):
    """Unit vectors (normals: ``ncomp`` 2; quaternions: 3) as the cube-face code of
    §8.8.3.6: per row ``(direction, orientation, [component codes])``, the inverse of the
    decoder's ``_unit_sphere``: the largest component picks the face, the others are
    coded as ``atan(c / c_face)·4/π`` in ``nbits`` bits with the sign around the middle code.

    Examples
    --------
    >>> list(unit_sphere_codes([[0.0, 0.0, 1.0]], 8, 2))
    [(1, 2, [128, 128])]
    """
    import math

    import numpy as np

    a = np.asarray(rows, np.float64).reshape(-1, ncomp + 1)
    half = 1 << (nbits - 1) if nbits else 0
    top = (1 << (nbits - 1)) - 1 if nbits else 0
    for v in a:
        norm = math.sqrt(float(v @ v))
        v = v / norm if norm > 0 else np.eye(ncomp + 1)[-1]
        orient = int(np.argmax(np.abs(v)))
        direction = 1 if v[orient] >= 0 else -1
        if ncomp == 3 and direction < 0:
            v, direction = -v, 1        # q and −q are one rotation
        codes = []
        for i in range(ncomp):
            t = v[(orient + i + 1) % (ncomp + 1)] / v[orient]
            m = math.atan(t) * 4 / math.pi
            mag = min(top, int(math.floor(abs(m) * top + 0.5)))
            codes.append(half + (mag if m >= 0 else -mag))
        yield direction, orient, codes
