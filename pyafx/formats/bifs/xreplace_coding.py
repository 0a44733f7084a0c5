"""The BIFS coding of GPAC's extended replace (extended update 7, BT ``XREPLACE``), one
definition read and written.

After the extended update type, GPAC's ``BE_XReplace`` / ``BM_XReplace`` code (N: node id
bits; IN / DEF: field index bits of that node in that mode)::

    N  target node id             IN  target field
    MF field only:   1 indexed     then, if indexed:  1 dynamic index
                        dynamic:  N index node id, DEF its field
                        fixed:    2 position type (0: 16-bit position, 2: first, 3: last)
    MFNode only:     1 child field  then, if set:  IN field of the child (its own table)
    1 value from a node field      then, if set:  N node id, DEF its field (the command ends)
    otherwise the value: one SF value when indexed (no child field), else a whole field
    of the replaced field's type

As GPAC's encoder, a child field's value is coded with the parent's field context: no
quantisation (the children field has no category) and an SFNode value under the
parent field's node data type. The child a command names is found as
:func:`pyafx.scene.xreplace.child` finds it (GPAC's decoder takes the last child when the
index is dynamic, and forgets a fixed index once a child field is read: its own encoder's
output comes back wrong there; pyafx reads back what the encoder wrote).
"""

from __future__ import annotations

import copy
from typing import Any, Protocol

from pyafx.scene import xreplace
from pyafx.scene.node import Node
from pyafx.scene.scene import Command
from pyafx.formats.bifs.tables import coding

#: The extended update type of XREPLACE.
XREPLACE_TYPE = 7


class Coder(Protocol):
    """What :func:`code` asks of the decoder or the encoder: each call reads a value
    (and returns it) or writes the one given (and returns it)."""

    def flag(self, what: str, value: bool) -> bool: ...
    def node(self, what: str, node: Node | None) -> Node: ...
    def field(self, node: Node, name: str | None, mode: str, what: str) -> Any: ...
    def position(self, index: int | None, what: str) -> int: ...
    def value(self, node: Node, row, value, whole: bool, what: str) -> Any: ...
    def error(self, message: str) -> Exception: ...


def code(io: Coder, c: Command | None) -> Command:
    """Code one XREPLACE after its type byte: ``c`` is the command written (None when
    reading); returns the command read (or ``c`` rebuilt, when writing).

    Examples
    --------
    ``XREPLACE S.whichChoice BY 2`` with 1-bit node ids: insertion 00, extended update 01,
    type 7 (8 bits), node id 0, IN field 1 (whichChoice), no value from a node (0), the
    SFInt32 2 (32 bits), then the frame's continue bit 0:

    >>> import pyafx
    >>> from pyafx.formats.bifs.encoder import BifsEncoder
    >>> from pyafx.formats.bifs.descriptors import BifsConfig
    >>> s = pyafx.loads("DEF S Switch { whichChoice 1 } AT 0 { XREPLACE S.whichChoice BY 2 }", format="bt")
    >>> c = s.commands[0].commands[0]
    >>> au = BifsEncoder(BifsConfig(node_id_bits=1), {id(c.target): 0}, {}).encode([c], [])
    >>> bits = "".join(f"{b:08b}" for b in au)
    >>> bits[:12], bits[12:15], int(bits[15:47], 2), bits[47:]
    ('000100000111', '010', 2, '0')
    """
    given = c if c is not None else Command("xreplace")
    target = io.node("XREPLACE target node", given.target)
    if target.proto is not None:
        raise io.error(f"XREPLACE of {target.label()}: a PROTO instance's field is not coded by pyafx")
    f = io.field(target, given.field, "in", "XREPLACE field")
    out = Command("xreplace", target, f.name)
    if f.multi:
        if io.flag("XREPLACE indexed", xreplace.is_indexed(given)):
            if io.flag("XREPLACE dynamic index", given.index_from is not None):
                src = given.index_from or (None, None)
                n = io.node("XREPLACE index node", src[0])
                out.index_from = (n, io.field(n, src[1], "def", "XREPLACE index field").name)
            else:
                out.index = io.position(given.index, "XREPLACE position")
    if f.multi and f.is_node and io.flag("XREPLACE child field", given.child_field is not None):
        kid = xreplace.child(out)
        if kid is None:
            raise io.error(f"XREPLACE {target.label()}.{f.name}: no child at index {xreplace.position(out)}")
        if kid.proto is not None:
            raise io.error(f"XREPLACE of {kid.label()}: a PROTO instance's field is not coded by pyafx")
        out.child_field = io.field(kid, given.child_field, "in", "XREPLACE child field").name
    if io.flag("XREPLACE value from a node field", given.value_from is not None):
        src = given.value_from or (None, None)
        n = io.node("XREPLACE value node", src[0])
        out.value_from = (n, io.field(n, src[1], "def", "XREPLACE value field").name)
        return out
    if out.child_field is not None:
        kid = xreplace.child(out)
        row = copy.copy(next(r for r in coding(kid.type_name).fields if r.name == out.child_field))
        row.quant, row.ndt = 0, f.ndt      # the parent field's context, as GPAC's encoder codes it
        out.value = io.value(target, row, given.value, True, "XREPLACE child field value")
    else:
        out.value = io.value(target, f, given.value, not xreplace.is_indexed(out), "XREPLACE value")
    return out
