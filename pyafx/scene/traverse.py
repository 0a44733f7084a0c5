"""Walking the scene graph with world transforms.

One place knows how grouping nodes compose matrices and which of their children
are visible, so the summary, the renderer and the DIBR decoder agree on where
things are (VRML97 §6 / ISO/IEC 14772-1):

- ``Group``, ``OrderedGroup``, ``Transform``, ``Collision`` (drawn as a group; its
  ``proxy`` is never drawn), ``Anchor``, ``StaticGroup``, ``Layer3D`` and
  ``Billboard`` draw all their ``children``;
- ``Switch`` draws ``choice[whichChoice]`` (X3D: ``children``), nothing when out of range;
- ``LOD`` draws one ``level`` (X3D: ``children``), chosen by the viewer's distance to
  ``center`` in the LOD's frame against ``range`` (level 0 when there is no viewer
  or no range);
- ``Billboard`` turns its local Z towards the viewer about ``axisOfRotation``
  (screen-aligned when the axis is zero);
- ``Inline`` draws the roots of the file it names, through a caller-supplied loader.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Iterator

import numpy as np

from pyafx.base.geometry import rotation_matrix, transform_matrix
from pyafx.scene.node import Node

#: Nodes whose children (per :func:`children_of`) are drawn.
GROUPING_NODES = ("Group", "OrderedGroup", "Transform", "Collision", "Anchor", "StaticGroup",
                  "Layer3D", "Billboard", "Switch", "LOD", "Inline")


@dataclass(frozen=True)
class Viewer:
    """Where the scene is seen from, for LOD and Billboard (world space).

    Attributes
    ----------
    position : (3,) float
        Eye position.
    up : (3,) float
        The camera's up vector (screen-aligned Billboards).
    """

    position: tuple = (0.0, 0.0, 10.0)
    up: tuple = (0.0, 1.0, 0.0)


def _field(node: Node, *names: str):
    for n in names:
        if n in node.decl.fields:
            return node.get(n)
    return []


def _local(m: np.ndarray, point) -> np.ndarray:
    """A world point in the frame whose object → world matrix is ``m``."""
    p = np.append(np.asarray(point, np.float64), 1.0)
    return (np.linalg.inv(m) @ p)[:3]


def lod_level(node: Node, m: np.ndarray, viewer: Viewer | None) -> int:
    """Index of the LOD level to draw (VRML97 §6.26): the first i with d < range[i].

    Examples
    --------
    >>> lod = Node("LOD", range=[10.0, 20.0])
    >>> [lod_level(lod, np.eye(4), Viewer(position=(0, 0, z))) for z in (5, 15, 25)]
    [0, 1, 2]
    """
    ranges = np.asarray(node.get("range"), np.float64)
    if viewer is None or not len(ranges):
        return 0
    d = float(np.linalg.norm(_local(m, viewer.position) - np.asarray(node.get("center"), np.float64)))
    return int(np.searchsorted(ranges, d, side="right"))


def billboard_matrix(node: Node, m: np.ndarray, viewer: Viewer | None) -> np.ndarray:
    """The rotation a Billboard applies to its children (VRML97 §6.6), as a 4×4 matrix.

    With an axis, local Z turns about it towards the viewer; with a zero axis, local Z
    points at the viewer and local Y along the viewer's up vector.

    Examples
    --------
    >>> b = Node("Billboard", axisOfRotation=[0, 1, 0])
    >>> r = billboard_matrix(b, np.eye(4), Viewer(position=(10, 0, 0)))
    >>> (r[:3, :3] @ [0, 0, 1]).round(6).tolist()
    [1.0, 0.0, 0.0]
    """
    if viewer is None:
        return np.eye(4)
    to_eye = _local(m, viewer.position)
    axis = np.asarray(node.get("axisOfRotation"), np.float64)
    out = np.eye(4)
    n_axis = np.linalg.norm(axis)
    if n_axis == 0:
        z = to_eye / max(np.linalg.norm(to_eye), 1e-30)
        up = np.linalg.inv(m[:3, :3]) @ np.asarray(viewer.up, np.float64)
        x = np.cross(up, z)
        if np.linalg.norm(x) < 1e-12:
            return out
        x /= np.linalg.norm(x)
        out[:3, :3] = np.stack([x, np.cross(z, x), z], axis=1)
        return out
    a = axis / n_axis
    v = to_eye - a * (to_eye @ a)          # the eye direction in the plane ⟂ axis
    if np.linalg.norm(v) < 1e-12:
        return out                          # looking along the axis: undefined, keep as is
    z0 = np.array([0.0, 0.0, 1.0]) - a * a[2]
    if np.linalg.norm(z0) < 1e-12:
        return out                          # the axis is local Z: nothing to turn
    z0 /= np.linalg.norm(z0)
    v /= np.linalg.norm(v)
    angle = np.arctan2(np.cross(z0, v) @ a, z0 @ v)
    out[:3, :3] = rotation_matrix((*a, angle))
    return out


def children_of(node: Node, m: np.ndarray | None = None, viewer: Viewer | None = None,
                inline: Callable[[Node], list] | None = None) -> list:
    """The children of a grouping node that are drawn now (see the module docstring).

    Parameters
    ----------
    node : Node
    m : (4, 4) float, optional
        The node's parent frame (object → world), for LOD distances.
    viewer : Viewer, optional
    inline : callable, optional
        ``Inline node -> list of root nodes``; without it an Inline draws nothing.

    Examples
    --------
    >>> a, b = Node("Shape"), Node("Shape")
    >>> children_of(Node("Switch", choice=[a, b], whichChoice=1)) == [b]
    True
    """
    t = node.decl.name
    if t == "Switch":
        items = list(_field(node, "choice", "children"))
        k = int(node.get("whichChoice"))
        return [items[k]] if 0 <= k < len(items) else []
    if t == "LOD":
        items = list(_field(node, "level", "children"))
        k = lod_level(node, np.eye(4) if m is None else m, viewer)
        return [items[min(k, len(items) - 1)]] if items else []
    if t == "Inline":
        return list(inline(node)) if inline is not None else []
    return list(_field(node, "children"))


def transform_of(node: Node, m: np.ndarray | None = None, viewer: Viewer | None = None) -> np.ndarray:
    """The 4×4 matrix a node applies to its children (identity for plain groups).

    Examples
    --------
    >>> import pyafx
    >>> t = pyafx.Node("Transform", translation=[1, 2, 3])
    >>> transform_of(t)[:3, 3].tolist()
    [1.0, 2.0, 3.0]
    """
    t = node.decl.name
    if t == "Transform":
        return transform_matrix(node.get("translation"), node.get("rotation"), node.get("scale"),
                                node.get("scaleOrientation"), node.get("center"))
    if t == "Billboard":
        return billboard_matrix(node, np.eye(4) if m is None else m, viewer)
    return np.eye(4)


@dataclass
class Visit:
    """One node met by :func:`walk`: its parent frame, depth and enclosing groups.

    ``scope`` holds the ids of the grouping nodes above the node (outermost first);
    VRML97 scopes a DirectionalLight to its parent group's descendants.
    """

    node: Node
    matrix: np.ndarray
    depth: int
    scope: tuple


def walk(roots, *, viewer: Viewer | None = None, inline: Callable[[Node], list] | None = None,
         max_depth: int = 400) -> Iterator[Visit]:
    """Every node under the grouping nodes, depth first in file order.

    Grouping nodes are yielded and descended; other nodes are yielded, not entered
    (their node fields — geometry, textures — are the caller's business).
    """
    stack = [(r, np.eye(4), 0, ()) for r in reversed(list(roots)) if r is not None]
    while stack:
        node, m, depth, scope = stack.pop()
        yield Visit(node, m, depth, scope)
        if node.decl.name in GROUPING_NODES and depth < max_depth:
            inner = m @ transform_of(node, m, viewer)
            inner_scope = scope + (id(node),)
            for child in reversed(children_of(node, m, viewer, inline)):
                if child is not None:
                    stack.append((child, inner, depth + 1, inner_scope))


def walk_transformed(roots, max_depth: int = 400, *, viewer: Viewer | None = None,
                     inline: Callable[[Node], list] | None = None) -> Iterator[tuple[Node, np.ndarray, int]]:
    """``(node, world matrix of its parent frame, depth)`` for every node under grouping nodes.

    The matrix is the frame the node lives in (for a Transform: *before* its own
    transform). See :func:`walk`.
    """
    for v in walk(roots, viewer=viewer, inline=inline, max_depth=max_depth):
        yield v.node, v.matrix, v.depth
