"""MPEG-4's Valuator node (ISO/IEC 14496-11, 9.4.2.116) as the timeline evaluates it.

A Valuator turns a value received on one of its ``in*`` events into every
``out*`` type. Each input element gives a 4-vector (x, y, z, q) — an SFVec3f /
SFColor / MFVec3f element fills x, y, z and leaves q = 0; a scalar fills all four
(the standard: "for all components i of output.i, input.i shall take the value of
the scalar input"); then component i becomes ``Factor_i · input_i + Offset_i``,
and with ``Sum`` TRUE every component becomes their sum. MF outputs carry one
element per input element: ``outMFFloat`` takes the x components. This is what
GPAC's ``src/scenegraph/mpeg4_valuator.c`` computes (that file, read through the
project's search tool, is the one public implementation; the standard's clause is
summarised there), and what ``docs/mpeg4-export.md`` relies on for weight tracks.

Examples
--------
>>> import pyafx.scene.nodes
>>> from pyafx.scene.node import Node
>>> v = Node("Valuator", Factor1=2, Offset1=0.5)
>>> valuator_outputs(v, "inMFVec3f", [[1, 7, 7], [3, 7, 7]])["outMFFloat"].tolist()
[2.5, 6.5]
"""

from __future__ import annotations

import numpy as np

from pyafx.scene.fields import coerce
from pyafx.scene.node import Node

#: Input types whose elements fill x, y, z (q stays 0); 4-wide ones fill all four.
_WIDTHS = {"Vec2f": 2, "Vec3f": 3, "Color": 3, "Rotation": 4, "Vec4f": 4}


def _as_vec4(type_suffix: str, value) -> np.ndarray:
    """``(N, 4) float64`` input elements (scalars replicated to all four components)."""
    arr = np.asarray(value, dtype=np.float64)
    w = _WIDTHS.get(type_suffix)
    if w is None:  # Float, Int32, Bool, Time: a scalar per element
        arr = arr.reshape(-1, 1)
        return np.repeat(arr, 4, axis=1)
    arr = arr.reshape(-1, w)
    out = np.zeros((len(arr), 4))
    out[:, :w] = arr
    return out


def valuator_outputs(node: Node, in_field: str, value) -> dict[str, object]:
    """Every ``out*`` event value of a Valuator receiving ``value`` on ``in_field``.

    Parameters
    ----------
    node : Node
        A Valuator (its Factor1..4, Offset1..4 and Sum are read).
    in_field : str
        ``'inMFVec3f'``, ``'inSFFloat'``, ...
    value
        The event's value in canonical form.

    Returns
    -------
    dict
        Output event name → value (canonical form of that event's type).
    """
    multi = in_field.startswith("inMF")
    suffix = in_field[4:]
    if suffix == "String":  # strings: not used by pyafx's scenes
        return {}
    v = _as_vec4(suffix, value)
    fac = np.array([node.get(f"Factor{i}") for i in range(1, 5)], np.float64)
    off = np.array([node.get(f"Offset{i}") for i in range(1, 5)], np.float64)
    out = v * fac + off
    if suffix in ("Vec2f",):
        out[:, 2:] = off[2:]
    elif suffix in ("Vec3f", "Color"):
        out[:, 3] = off[3]
    if node.get("Sum"):
        out[:] = out.sum(axis=1, keepdims=True)
    first = out[0] if len(out) else np.zeros(4)
    res: dict[str, object] = {}
    for fname, fd in node.decl.fields.items():
        if fd.access != "eventOut" or not fname.startswith("out"):
            continue
        t = fd.type
        w = t.width
        if t.multi:
            src = out if multi else out[:1]
            vals = src[:, 0] if w == 1 else src[:, :w]
        else:
            vals = first[0] if w == 1 else first[:w]
        if t.kind == "bool":
            vals = vals != 0
        elif t.kind == "int":
            vals = np.trunc(vals)
        elif t.kind not in ("float",):
            continue
        try:
            res[fname] = coerce(t, vals if t.multi or w > 1 else vals.item())
        except (TypeError, ValueError):
            continue
    return res


__all__ = ["valuator_outputs"]
