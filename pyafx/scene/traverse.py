"""Walking the scene graph with world transforms.

One place knows how grouping nodes compose matrices (VRML97 Transform), so the
summary, the renderer and the DIBR decoder agree on where things are.
"""

from __future__ import annotations

from typing import Iterator

import numpy as np

from ..geometry import transform_matrix
from .node import Node

#: Nodes whose ``children`` are drawn (in the order given).
GROUPING_NODES = ("Group", "OrderedGroup", "Transform")


def transform_of(node: Node) -> np.ndarray:
    """The 4×4 matrix a node applies to its children (identity for non-Transforms).

    Examples
    --------
    >>> import pyafx
    >>> t = pyafx.Node("Transform", translation=[1, 2, 3])
    >>> transform_of(t)[:3, 3].tolist()
    [1.0, 2.0, 3.0]
    """
    if node.decl.name != "Transform":
        return np.eye(4)
    return transform_matrix(node.get("translation"), node.get("rotation"), node.get("scale"),
                            node.get("scaleOrientation"), node.get("center"))


def walk_transformed(roots, max_depth: int = 400) -> Iterator[tuple[Node, np.ndarray, int]]:
    """``(node, world matrix of its parent frame, depth)`` for every node under grouping nodes.

    The matrix is the frame the node lives in (for a Transform: *before* its own
    transform). Grouping nodes are descended; other nodes are yielded, not entered
    (their node fields — geometry, textures — are the caller's business).
    """
    stack = [(r, np.eye(4), 0) for r in reversed(list(roots)) if r is not None]
    while stack:
        node, m, depth = stack.pop()
        yield node, m, depth
        if node.decl.name in GROUPING_NODES and depth < max_depth:
            inner = m @ transform_of(node)
            for child in reversed(node.get("children")):
                if child is not None:
                    stack.append((child, inner, depth + 1))
