"""Every MPEG-4 node not declared by hand, declared from the generated templates.

:mod:`.mpeg4_generated` holds all MPEG-4 BIFS node interfaces as GPAC's templates
give them. The hand tables (core, geometry, texture, morph, dibr) stay
authoritative where they exist: they carry docs/standard.md's decisions and the VRML97 /
X3D fields that MPEG-4 lacks. From the templates a hand-declared node only gains
what it lacks: node data types (``Group`` is also an ``SFTopNode``) and fields.

Template types that VRML text spells with another type are mapped: ``MFURL`` →
``MFString``, ``SFURL`` → ``SFString``, ``MFScript`` → ``MFString``;
``SFCommandBuffer`` (Conditional's buffer) and ``MFAttrRef`` (Storage.storageList,
``[TR.translation ...]`` held as strings) are their own field types.
"""

from __future__ import annotations

import dataclasses
import re

import numpy as np

from pyafx.scene.fields import field_type
from pyafx.scene.node import NODE_TYPES, FieldDecl, NodeDecl, Range, parse_default
from pyafx.scene.nodes import mpeg4_generated as gen

#: Template types with no text representation in pyafx (their fields are left out).
UNSUPPORTED_TYPES: frozenset[str] = frozenset()

_INT_INF = {"+I": str(2**31 - 1), "I": str(2**31 - 1), "-I": str(-2**31)}
_FLOAT_INF = {"+I": "inf", "I": "inf", "-I": "-inf"}


def _default_text(ft, text: str) -> str:
    """Template default → the interface-table syntax (``+I`` → a number, ``[ ]`` → ``[]``)."""
    if re.fullmatch(r"\[\s*\]", text):
        return "[]"
    subst = _INT_INF if ft.kind == "int" else _FLOAT_INF
    return " ".join(subst.get(w, w) for w in text.split())


def _range(b: gen.Bounds | None) -> Range | None:
    if b is None or (b.lo == -np.inf and b.hi == np.inf):
        return None
    return Range(b.lo, b.hi, b.lo_open, b.hi_open)


def field_decl(f: gen.FieldTemplate) -> FieldDecl:
    """The :class:`FieldDecl` of a template field row.

    Examples
    --------
    >>> fd = field_decl(gen.NODES["Transform2D"].field("rotationAngle"))
    >>> fd.access, fd.type.name, fd.default, str(fd.range)
    ('exposedField', 'SFFloat', 0.0, '[0, 6.28319]')
    """
    if f.type in ("SFCommandBuffer", "MFAttrRef"):
        ft, ndt = field_type(f.type)
    else:
        ft, ndt = field_type(f.type if f.is_node else f.vrml_type)
    default = None if f.default is None else parse_default(ft, _default_text(ft, f.default))
    return FieldDecl(f.kind, ft, f.name, default, ndt, _range(f.bounds), url=f.type in _URL_TYPES)


_URL_TYPES = ("MFURL", "SFURL")


def _declare_all() -> None:
    for t in gen.NODES.values():
        decl = NODE_TYPES.get(t.name)
        rows = [f for f in t.fields if f.type not in UNSUPPORTED_TYPES]
        if decl is None:
            NODE_TYPES[t.name] = NodeDecl(t.name, frozenset(t.ndts),
                                          {f.name: field_decl(f) for f in rows}, family="mpeg4")
            continue
        decl.ndts = decl.ndts | frozenset(t.ndts)
        for f in rows:
            if f.name not in decl.fields:
                decl.fields[f.name] = field_decl(f)
            elif f.type in _URL_TYPES:
                decl.fields[f.name] = dataclasses.replace(decl.fields[f.name], url=True)


_declare_all()
