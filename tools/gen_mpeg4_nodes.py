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

``NODES[name]`` → :class:`~pyafx.scene.nodes.templates.NodeTemplate`;
``NDT_NODES[(ndt, version)]`` → node names in node-code order. The types are
written by hand in :mod:`pyafx.scene.nodes.templates`, which documents them; the
node-code rules (``node_code``, ``ndt_bits`` ...) in :mod:`pyafx.scene.nodes.node_codes`.

>>> NODES["Transform"].version, NDT_NODES[("SFDepthTextureNode", 7)]
(1, ('PointTextureV2', 'SimpleTextureV2'))
"""

from __future__ import annotations

from pyafx.scene.nodes.templates import Bounds, FieldTemplate, NodeTemplate

_INF = float("inf")
_N = NodeTemplate
_F = FieldTemplate
_B = Bounds

'''

_FOOTER = '''
__all__ = ["NODES", "NDT_NODES", "NodeTemplate", "FieldTemplate", "Bounds"]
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
