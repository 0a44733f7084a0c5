"""GPAC's extended replace command (BT ``XREPLACE``, BIFS extended update 7), as data.

``XREPLACE N.f BY value`` is a field replacement that may also

* take its index from another node's field at run time: ``N.f[M.g]``;
* replace a field of the MFNode child at the index: ``N.children[i].g``;
* take its value from another node's field at run time: ``BY M.g``.

A :class:`~pyafx.scene.scene.Command` of kind ``'xreplace'`` holds ``target``/``field``,
``index`` (None: the whole field; -1: the last value), ``index_from``, ``child_field`` and
``value`` or ``value_from``. The rules here (how a field value becomes an index, which
child a command names, the type of its value) are GPAC's (``gf_sg_command_apply`` and its
BT loader) and are shared by the BT / XMT-A readers, the BIFS coder and the timeline.
"""

from __future__ import annotations

import math
from typing import Callable

from pyafx.scene.fields import FieldType
from pyafx.scene.node import Node

#: How a node is seen at run time (the timeline passes its overlay's current copy).
Current = Callable[[Node], Node]


def _same(node: Node) -> Node:
    return node


def index_value(node: Node, field: str) -> int:
    """The index a field's value gives (GPAC's rule): an SFBool 0/1, a non-negative
    SFInt32 itself, a non-negative SFFloat/SFTime its floor, anything else 0.

    Examples
    --------
    >>> import pyafx.scene.nodes  # registers the node tables
    >>> index_value(Node("Switch", whichChoice=2), "whichChoice")
    2
    >>> index_value(Node("Switch", whichChoice=-1), "whichChoice")
    0
    """
    ft = node.decl.fields[field].type.name
    v = node.get(field)
    if ft == "SFBool":
        return 1 if v else 0
    if ft == "SFInt32":
        return int(v) if v >= 0 else 0
    if ft in ("SFFloat", "SFTime"):
        return int(math.floor(float(v))) if v >= 0 else 0
    return 0


def is_indexed(c) -> bool:
    """Whether the command names one value of its MF field (a fixed or a run-time index).

    Examples
    --------
    >>> import pyafx.scene.nodes  # registers the node tables
    >>> from pyafx.scene.scene import Command
    >>> is_indexed(Command("xreplace", Node("Coordinate2D"), "point")), \\
    ...     is_indexed(Command("xreplace", Node("Coordinate2D"), "point", -1))
    (False, True)
    """
    return c.index is not None or c.index_from is not None


def position(c, current: Current = _same) -> int | None:
    """The index the command acts at (-1: the last), None for the whole field.

    Examples
    --------
    >>> import pyafx.scene.nodes  # registers the node tables
    >>> from pyafx.scene.scene import Command
    >>> sw = Node("Switch", whichChoice=3)
    >>> position(Command("xreplace", Node("Coordinate2D"), "point", index_from=(sw, "whichChoice")))
    3
    """
    if c.index_from is not None:
        node, field = c.index_from
        return index_value(current(node), field)
    return c.index


def child(c, current: Current = _same) -> Node | None:
    """The MFNode child whose ``child_field`` the command replaces (GPAC: a negative
    position is the last child), None when there is none at that position.

    Examples
    --------
    >>> import pyafx.scene.nodes  # registers the node tables
    >>> from pyafx.scene.scene import Command
    >>> g = Node("OrderedGroup", children=[Node("TouchSensor"), Node("Transform2D")])
    >>> child(Command("xreplace", g, "children", -1, child_field="translation")).type_name
    'Transform2D'
    """
    kids = current(c.target).get(c.field) or []
    pos = position(c, current)
    if not kids or pos is None:
        return None
    if pos < 0:
        return kids[-1]
    return kids[pos] if pos < len(kids) else None


def value_type(c, current: Current = _same) -> FieldType:
    """The type of the command's value: the child's field, one value of an indexed MF
    field, or the whole field.

    Examples
    --------
    >>> import pyafx.scene.nodes  # registers the node tables
    >>> from pyafx.scene.scene import Command
    >>> c = Command("xreplace", Node("Coordinate2D"), "point", 1)
    >>> value_type(c).name
    'SFVec2f'
    """
    if c.child_field is not None:
        kid = child(c, current)
        if kid is None:
            raise ValueError(f"{c.target.label()}.{c.field} has no child at index {position(c, current)}")
        return kid.decl.fields[c.child_field].type
    ft = c.target.decl.fields[c.field].type
    return ft.sf if is_indexed(c) else ft
