"""Generate ``pyafx/scene/nodes/mpeg4_generated.py`` from the MPEG-4 node templates.

The templates (``tools/data/mpeg4-node-templates/templatesN.txt``, LGPL-2.1, from
GPAC) declare every MPEG-4 BIFS node, one file per BIFS version, in VRML PROTO
syntax with annotations in comments::

    PROTO Transform [ #%NDT=SFWorldNode,SF3DNode  %COD=N
    exposedField SFVec3f  scale  1 1 1  #%b=(0,+I)  #%q=7  #%a=11
    ...
    ] { }

``#%NDT=`` lists the node data types the node belongs to, ``%b`` the bounds of
every number of a field, ``%q`` its quantisation category (``%q=13 N``: linear
quantisation on N bits) and ``%a`` its animation category.

Usage::

    python tools/gen_mpeg4_nodes.py            # rewrite the module
    python tools/gen_mpeg4_nodes.py --check    # exit 1 when it is out of date

The output is deterministic (no dates), so the test suite can compare the
checked-in module with what this script writes.
"""

from __future__ import annotations

import argparse
import math
import re
import sys
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TEMPLATES = ROOT / "tools" / "data" / "mpeg4-node-templates"
OUTPUT = ROOT / "pyafx" / "scene" / "nodes" / "mpeg4_generated.py"
VERSIONS = range(1, 11)

_KINDS = ("field", "exposedField", "eventIn", "eventOut")
_PROTO = re.compile(r"^PROTO\s+(\w+)\s*\[\s*#\s*%NDT=([\w,\s]*?)\s*%COD=(\w)")
_BOUNDS = re.compile(r"%b=\s*([\[(])\s*([^,\s]+)\s*,\s*([^\])\s]+)\s*([\])])")
_QUANT = re.compile(r"%q=(\d+)(?:[ \t]+(\d+))?")
_ANIM = re.compile(r"%a=(\d+)")


@dataclass
class Field:
    kind: str
    type: str
    name: str
    default: str | None
    quant: int
    quant_bits: int
    anim: int
    bounds: tuple | None


@dataclass
class NodeT:
    name: str
    version: int
    ndts: tuple[str, ...]
    coding: str
    fields: list[Field]


class TemplateError(ValueError):
    pass


def _bound(text: str) -> float:
    t = text.strip()
    if t in ("+I", "I"):
        return math.inf
    if t == "-I":
        return -math.inf
    return float(t)


def _field(line: str, where: str) -> Field:
    body, _, notes = line.partition("#")
    notes = "#" + notes if notes else ""
    words = body.split()
    if len(words) < 3 or words[0] not in _KINDS:
        raise TemplateError(f"{where}: not a field row: {line!r}")
    kind, ftype, name = words[:3]
    default = " ".join(words[3:]) if kind in ("field", "exposedField") else None
    if default == "":
        raise TemplateError(f"{where}: field {name} has no default")
    q = _QUANT.search(notes)
    a = _ANIM.search(notes)
    b = _BOUNDS.search(notes)
    bounds = None
    if b:
        bounds = (_bound(b.group(2)), _bound(b.group(3)), b.group(1) == "(", b.group(4) == ")")
    return Field(kind, ftype, name, default,
                 int(q.group(1)) if q else 0,
                 int(q.group(2)) if q and q.group(2) else 0,
                 int(a.group(1)) if a else 0,
                 bounds)


def parse_templates(text: str, version: int, filename: str = "") -> list[NodeT]:
    """The nodes of one templates file, in file order (the order that gives node codes)."""
    nodes: list[NodeT] = []
    current: NodeT | None = None
    for lineno, raw in enumerate(text.splitlines(), 1):
        line = raw.strip()
        where = f"{filename}:{lineno}"
        if current is None:
            if line.startswith("PROTO"):
                m = _PROTO.match(line)
                if not m:
                    raise TemplateError(f"{where}: unreadable PROTO header: {line!r}")
                ndts = tuple(n.strip() for n in m.group(2).split(",") if n.strip())
                current = NodeT(m.group(1), version, ndts, m.group(3), [])
            continue
        if line.startswith("]"):
            nodes.append(current)
            current = None
        elif line and not line.startswith("#"):
            current.fields.append(_field(line, where))
    if current is not None:
        raise TemplateError(f"{filename}: PROTO {current.name} is not closed")
    return nodes


def load_all(folder: Path = TEMPLATES) -> list[NodeT]:
    nodes: list[NodeT] = []
    seen: set[str] = set()
    for v in VERSIONS:
        path = folder / f"templates{v}.txt"
        for n in parse_templates(path.read_text(encoding="latin-1"), v, path.name):
            if n.name in seen:
                raise TemplateError(f"{path.name}: node {n.name} declared twice")
            seen.add(n.name)
            nodes.append(n)
    return nodes


def _num(x: float) -> str:
    if x == math.inf:
        return "_INF"
    if x == -math.inf:
        return "-_INF"
    return repr(float(x))


def _field_src(f: Field) -> str:
    b = "None" if f.bounds is None else \
        f"_B({_num(f.bounds[0])}, {_num(f.bounds[1])}, {f.bounds[2]}, {f.bounds[3]})"
    return (f"        _F({f.kind!r}, {f.type!r}, {f.name!r}, {f.default!r}, "
            f"{f.quant}, {f.quant_bits}, {f.anim}, {b}),\n")


def render(nodes: list[NodeT]) -> str:
    """The text of the generated module."""
    out = [_HEADER]
    out.append("NODES: dict[str, NodeTemplate] = {\n")
    for n in nodes:
        out.append(f"    {n.name!r}: _N({n.name!r}, {n.version}, {n.ndts!r}, {n.coding!r}, (\n")
        out.extend(_field_src(f) for f in n.fields)
        out.append("    )),\n")
    out.append("}\n\n")
    # NDT lists: file order of the version's templates, filtered by membership.
    ndt_order: list[str] = []
    for n in nodes:
        for d in n.ndts:
            if d not in ndt_order:
                ndt_order.append(d)
    out.append("#: ``(ndt, version)`` → node names in node-code order.\n")
    out.append("NDT_NODES: dict[tuple[str, int], tuple[str, ...]] = {\n")
    for d in ndt_order:
        for v in VERSIONS:
            names = tuple(n.name for n in nodes if n.version == v and d in n.ndts)
            if names:
                out.append(f"    ({d!r}, {v}): (\n")
                for i in range(0, len(names), 4):
                    out.append("        " + " ".join(f"{x!r}," for x in names[i:i + 4]) + "\n")
                out.append("    ),\n")
    out.append("}\n")
    out.append(_FOOTER)
    return "".join(out)


_HEADER = '''\
# GENERATED by tools/gen_mpeg4_nodes.py from tools/data/mpeg4-node-templates/
# templates1.txt ... templates10.txt -- DO NOT EDIT; rerun the generator.
#
# The node interfaces below are facts taken from the MPEG-4 BIFS node templates
# distributed with GPAC (https://github.com/gpac/gpac,
# applications/generators/MPEG4/), which are licensed under the GNU Lesser General
# Public License version 2.1 (see tools/data/mpeg4-node-templates/COPYING).
"""Every MPEG-4 BIFS node interface, version by version, as data.

This module is generated; its API is stable.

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
>>> node_code("SFGeometryNode", 1, "Box"), ndt_bits("SFGeometryNode", 1)
(2, 5)
>>> node_from_code("SFGeometryNode", 1, 2)
'Box'
"""

from __future__ import annotations

import math
from typing import NamedTuple

_INF = math.inf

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

_N = NodeTemplate
_F = FieldTemplate
_B = Bounds

'''

_FOOTER = '''

def reserved_codes(version: int) -> int:
    """Codes at the start of a version's NDT table that name no node (1; 2 in version 2)."""
    return 2 if version == 2 else 1


def ndt_bits(ndt: str, version: int) -> int:
    """Bits of a node code in ``ndt``'s table of ``version`` (0 when the table is empty)."""
    count = len(NDT_NODES.get((ndt, version), ()))
    if not count:
        return 0
    return max(1, math.ceil(math.log2(count + reserved_codes(version))))


def node_code(ndt: str, version: int, name: str) -> int:
    """The code of node ``name`` in ``ndt``'s table of ``version`` (``KeyError`` if absent)."""
    names = NDT_NODES.get((ndt, version), ())
    if name not in names:
        raise KeyError(f"{name} is not in the {ndt} table of BIFS version {version}")
    return names.index(name) + reserved_codes(version)


def node_from_code(ndt: str, version: int, code: int) -> str | None:
    """The node of ``code`` in ``ndt``'s table of ``version``; ``None`` for a reserved or unused code."""
    i = code - reserved_codes(version)
    names = NDT_NODES.get((ndt, version), ())
    return names[i] if 0 <= i < len(names) else None


def ndts() -> tuple[str, ...]:
    """Every node data type that has a node, in first-use order."""
    return tuple(dict.fromkeys(d for d, _ in NDT_NODES))


__all__ = ["NODES", "NDT_NODES", "NodeTemplate", "FieldTemplate", "Bounds",
           "reserved_codes", "ndt_bits", "node_code", "node_from_code", "ndts"]
'''


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="exit 1 when the module is out of date")
    ap.add_argument("--templates", type=Path, default=TEMPLATES)
    ap.add_argument("--output", type=Path, default=OUTPUT)
    args = ap.parse_args(argv)
    text = render(load_all(args.templates))
    if args.check:
        current = args.output.read_text(encoding="utf-8") if args.output.exists() else ""
        if current != text:
            print(f"{args.output} is out of date: run python tools/gen_mpeg4_nodes.py")
            return 1
        print(f"{args.output} is up to date")
        return 0
    args.output.write_text(text, encoding="utf-8")
    print(f"wrote {args.output} ({text.count(chr(10))} lines)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
