"""BIFS node codes: a node's number in its node data type's table, version by version.

The tables are the generated :data:`~pyafx.scene.nodes.mpeg4_generated.NDT_NODES`
(the node order of each version's templates file); the numbering rules are these.

Examples
--------
>>> node_code("SFGeometryNode", 1, "Box"), ndt_bits("SFGeometryNode", 1)
(2, 5)
>>> [ndt_bits("SFDepthTextureNode", v) for v in (1, 2, 5)]   # no node, none, two
[0, 1, 2]
>>> node_from_code("SFGeometryNode", 1, 2)
'Box'
>>> node_from_code("SFGeometryNode", 1, 0) is None     # code 0 escapes to the next version
True
"""

from __future__ import annotations

import math

from pyafx.scene.nodes.mpeg4_generated import NDT_NODES


def reserved_codes(version: int) -> int:
    """Codes at the start of a version's NDT table that name no node (1; 2 in version 2)."""
    return 2 if version == 2 else 1


def ndt_bits(ndt: str, version: int) -> int:
    """Bits of a node code in ``ndt``'s table of ``version``.

    The codes are the reserved ones plus one per node, so a table with no node takes
    0 bits in version 1 (only the escape, code 0) and 1 bit in version 2 (the escape
    and the PROTO code).
    """
    count = len(NDT_NODES.get((ndt, version), ())) + reserved_codes(version)
    return math.ceil(math.log2(count))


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


__all__ = ["reserved_codes", "ndt_bits", "node_code", "node_from_code", "ndts"]
