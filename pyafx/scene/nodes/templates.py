"""The MPEG-4 BIFS node templates' API: what a template row is, and node codes.

The data are generated (:mod:`.mpeg4_generated`, by ``tools/gen_mpeg4_nodes.py``);
this module, written by hand, declares their types; :mod:`.node_codes` numbers
the nodes of each node data type's table.

Data
----
``NODES[name]`` → :class:`NodeTemplate` ``(name, version, ndts, coding, fields)``:

- ``version``: the BIFS version that introduced the node (the templates file
  number: ``templatesN.txt`` holds the nodes of BIFS version N, as GPAC numbers
  its NDT tables ``NDT_V1`` … ``NDT_V10``).
- ``ndts``: the node data types the node belongs to, in template order
  (``#%NDT=``), ``SFWorldNode`` included.
- ``coding``: ``'N'`` normal BIFS node coding, ``'S'`` special (Script).
- ``fields``: :class:`FieldTemplate` rows in declaration order (the "all" field
  index is the position in this tuple).

:class:`FieldTemplate` ``(kind, type, name, default, quant, quant_bits, anim, bounds)``:

- ``kind``: ``'field' 'exposedField' 'eventIn' 'eventOut'``.
- ``type``: the template's type name verbatim (``'SFVec3f'``, ``'MF3DNode'``,
  ``'MFURL'``, ``'SFCommandBuffer'``, ...); ``vrml_type`` gives the plain VRML
  type (``'MFNode'``, ``'MFString'``) and ``ndt`` the node data type of a node
  field (``'SF3DNode'`` for ``MF3DNode``).
- ``default``: the default as written in the template (``'0 0 1 0'``, ``'[]'``,
  ``'NULL'``), ``None`` for events.
- ``quant``: ``%q`` quantisation category (0 none … 15), ``quant_bits`` the bit
  count of category 13 (linear), else 0.
- ``anim``: ``%a`` animation category (0 = not animatable).
- ``bounds``: :class:`Bounds` ``(lo, hi, lo_open, hi_open)`` from ``%b`` (±inf for
  ``I``), or ``None``.

``NDT_NODES[(ndt, version)]`` → node names in node-code order: the order in which
the nodes appear in that version's templates file. Within a version's table a
node's code is ``index + reserved_codes(version)`` (code 0 escapes to the next
version's table; in version 2 code 1 is also reserved, for PROTOs), and a code
takes ``ndt_bits(ndt, version)`` bits.

Examples
--------
>>> from pyafx.scene.nodes.mpeg4_generated import NODES, NDT_NODES
>>> t = NODES["Transform"]
>>> t.version, t.ndts
(1, ('SFWorldNode', 'SF3DNode'))
>>> f = t.field("scale")
>>> f.kind, f.type, f.default, f.quant, f.anim, f.bounds
('exposedField', 'SFVec3f', '1 1 1', 7, 11, Bounds(lo=0.0, hi=inf, lo_open=True, hi_open=True))
>>> [f.name for f in t.fields_in_mode("dyn")]
['center', 'rotation', 'scale', 'scaleOrientation', 'translation']
>>> NDT_NODES[("SFDepthTextureNode", 7)]
('PointTextureV2', 'SimpleTextureV2')
"""

from __future__ import annotations

from typing import NamedTuple


#: Template-only type names → the VRML97 type that holds them in text.
_PLAIN = {"SFURL": "SFString", "MFURL": "MFString", "SFCommandBuffer": "SFString",
          "MFScript": "MFString", "SFScript": "SFString"}


class Bounds(NamedTuple):
    """``%b`` bounds of every number of a field's values."""

    lo: float
    hi: float
    lo_open: bool
    hi_open: bool


class FieldTemplate(NamedTuple):
    """One field row of a node template."""

    kind: str
    type: str
    name: str
    default: str | None
    quant: int
    quant_bits: int
    anim: int
    bounds: Bounds | None

    @property
    def is_node(self) -> bool:
        """SF/MF node field (``SF3DNode``, ``MFAudioNode``, ...)."""
        return self.type.endswith("Node") and self.type[:2] in ("SF", "MF")

    @property
    def vrml_type(self) -> str:
        """The VRML97 field type: ``MF3DNode`` → ``MFNode``, ``MFURL`` → ``MFString``."""
        if self.is_node:
            return self.type[:2] + "Node"
        return _PLAIN.get(self.type, self.type)

    @property
    def ndt(self) -> str | None:
        """Node data type allowed in a node field (``MF3DNode`` → ``SF3DNode``)."""
        return "SF" + self.type[2:] if self.is_node else None


class NodeTemplate(NamedTuple):
    """One node of the templates."""

    name: str
    version: int
    ndts: tuple[str, ...]
    coding: str
    fields: tuple[FieldTemplate, ...]

    def field(self, name: str) -> FieldTemplate:
        """The field called ``name`` (``KeyError`` when absent)."""
        for f in self.fields:
            if f.name == name:
                return f
        raise KeyError(f"{self.name} has no field {name!r}")

    def fields_in_mode(self, mode: str) -> tuple[FieldTemplate, ...]:
        """The fields coded in BIFS mode ``mode``, in order; the position is the mode's index.

        ``'all'`` every row; ``'def'`` field and exposedField; ``'in'`` eventIn and
        exposedField; ``'out'`` eventOut and exposedField; ``'dyn'`` rows with an
        animation category.
        """
        kinds = _MODES.get(mode)
        if mode == "dyn":
            return tuple(f for f in self.fields if f.anim)
        if kinds is None:
            raise ValueError(f"unknown field coding mode {mode!r} (all, def, in, out, dyn)")
        return tuple(f for f in self.fields if f.kind in kinds)


_MODES = {
    "all": ("field", "exposedField", "eventIn", "eventOut"),
    "def": ("field", "exposedField"),
    "in": ("eventIn", "exposedField"),
    "out": ("eventOut", "exposedField"),
    "dyn": (),
}


__all__ = ["NodeTemplate", "FieldTemplate", "Bounds"]
