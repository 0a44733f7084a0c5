"""Bounds of a scene's geometry, without tessellating: every Coordinate point, the
primitives' extents and DepthImageV2 viewpoints, parent transforms applied."""

from __future__ import annotations

import numpy as np

from pyafx.base.geometry import apply
from pyafx.scene.node import Node
from pyafx.scene.scene import Scene
from pyafx.scene.traverse import GROUPING_NODES, walk_transformed

__all__ = ["scene_bounds"]


def scene_bounds(scene: Scene, *, morph_points=None, dibr_points=None) -> tuple[list, list] | None:
    """Bounding box of every Coordinate point and DepthImageV2 viewpoint, parent transforms applied.

    Layers above the scene know more and may say so: ``morph_points(morph, matrix)``
    returns world points bounding a MorphShape over its animation (None: use its
    base shape), and ``dibr_points`` (``(N, 3)`` world positions of decoded DIBR
    samples) replaces the DepthImageV2 viewpoints.
    """
    pts: list[np.ndarray] = []
    if dibr_points is not None and len(dibr_points):
        pts.append(np.asarray(dibr_points, np.float64).reshape(-1, 3))

    def props(node: Node, m: np.ndarray, depth: int) -> None:
        """Points of a drawable's geometry (MorphShape targets do not count)."""
        if node is None or depth > 400:
            return
        t = node.decl.name
        if t == "Coordinate":
            p = node.get("point")
            if len(p):
                pts.append(apply(m, p))
            return
        if t in ("Box", "Sphere", "Cylinder", "Cone"):
            if t == "Box":
                h = node.get("size") / 2
            else:
                r = node.get("radius") if t != "Cone" else node.get("bottomRadius")
                hh = node.get("height") / 2 if t != "Sphere" else r
                h = np.array([r, hh, r])
            corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * h
            pts.append(apply(m, corners))
            return
        if t == "MorphShape" and morph_points is not None:
            p = morph_points(node, m)
            if p is not None:
                pts.append(np.asarray(p, np.float64).reshape(-1, 3))
                return
        for fname, _, child in node.children_nodes():
            if not (t == "MorphShape" and fname == "targetShapes"):
                props(child, m, depth + 1)

    for node, m, depth in walk_transformed(scene.roots):
        if node.decl.name == "DepthImageV2":
            if dibr_points is None:
                pts.append(apply(m, node.get("position")[None]))
        elif node.decl.name not in GROUPING_NODES:
            props(node, m, depth)
    if not pts:
        return None
    allp = np.concatenate(pts)
    allp = allp[np.isfinite(allp).all(axis=1)]
    if not len(allp):
        return None
    return allp.min(axis=0).tolist(), allp.max(axis=0).tolist()
