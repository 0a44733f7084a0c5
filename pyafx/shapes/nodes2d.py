"""MPEG-4 2D geometry (ISO/IEC 14496-11 §7.2.2) as flat shapes in the z = 0 plane.

Each geometry node becomes a :class:`Flat2D`: fill triangles, outline polylines,
loose points and optional per-vertex colours, all ``float64`` in the node's own
2D frame. :mod:`.scene2d` places them with the Transform2D matrices and turns
them into drawables.

Decisions (docs/decisions.md, "2D scenes in the 3D pipeline"): Circle is a
regular 64-gon; IndexedFaceSet2D faces are triangulated as fans (the field
``convex`` defaults to TRUE, GPAC's files use convex faces); Curve2D cubic
segments are flattened into 16 straight pieces each.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pyafx.scene.node import Node

#: Geometry node types this module turns into flat shapes.
GEOMETRY_2D = ("Rectangle", "Circle", "IndexedFaceSet2D", "IndexedLineSet2D", "PointSet2D", "Curve2D",
               "Text")

CIRCLE_SEGMENTS = 64
BEZIER_SEGMENTS = 16


@dataclass
class Flat2D:
    """A 2D geometry in its own frame.

    Attributes
    ----------
    triangles : (T, 3, 2) float64
        Filled area (counter-clockwise or not: 2D shapes are two-sided).
    triangle_colors : (T, 3, 3) float64 or None
        Per-corner RGB (IndexedFaceSet2D ``color``).
    outlines : list of (N, 2) float64
        Polylines; a closed outline repeats its first point at the end.
    points : (P, 2) float64
    point_colors : (P, 3) float64 or None
    texcoords : (T, 3, 2) float64 or None
        Texture coordinates of the triangle corners (default: the bounding box → 0..1).
    is_line : bool
        A line or point geometry (drawn with the line colour, never filled).
    """

    triangles: np.ndarray = field(default_factory=lambda: np.zeros((0, 3, 2)))
    triangle_colors: np.ndarray | None = None
    outlines: list = field(default_factory=list)
    points: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    point_colors: np.ndarray | None = None
    texcoords: np.ndarray | None = None
    is_line: bool = False


def affine_2d(node: Node) -> np.ndarray:
    """The 3×3 matrix a Transform2D / TransformMatrix2D applies to its children.

    Transform2D: ``T(translation) · T(center) · R(rotationAngle) · R(scaleOrientation)
    · S(scale) · R(−scaleOrientation) · T(−center)`` (the VRML Transform order, in 2D).

    Examples
    --------
    >>> t = Node("Transform2D", translation=[10, 0], rotationAngle=np.pi / 2)
    >>> (affine_2d(t) @ [1, 0, 1]).round(6).tolist()
    [10.0, 1.0, 1.0]
    """
    if node.decl.name == "TransformMatrix2D":
        m = np.eye(3)
        m[0] = [node.get("mxx"), node.get("mxy"), node.get("tx")]
        m[1] = [node.get("myx"), node.get("myy"), node.get("ty")]
        return m

    def tr(v):
        m = np.eye(3)
        m[:2, 2] = v
        return m

    def rot(a):
        c, s = np.cos(a), np.sin(a)
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

    c = np.asarray(node.get("center"), np.float64)
    so = float(node.get("scaleOrientation"))
    s = np.diag([*np.asarray(node.get("scale"), np.float64), 1.0])
    return (tr(np.asarray(node.get("translation"), np.float64)) @ tr(c) @ rot(float(node.get("rotationAngle")))
            @ rot(so) @ s @ rot(-so) @ tr(-c))


def _points(coord) -> np.ndarray:
    if coord is None:
        return np.zeros((0, 2))
    return np.asarray(coord.get("point"), np.float64).reshape(-1, 2)


def _split(index) -> list[list[int]]:
    """An MFInt32 index with −1 separators → runs (empty runs dropped)."""
    runs, cur = [], []
    for i in np.asarray(index, np.int64).tolist():
        if i < 0:
            if cur:
                runs.append(cur)
            cur = []
        else:
            cur.append(i)
    if cur:
        runs.append(cur)
    return runs


def _check(runs, n: int, node: Node, name: str) -> None:
    from pyafx.base.errors import ValidationError

    for r in runs:
        for i in r:
            if i >= n:
                raise ValidationError(f"{name} index {i} is out of range (0..{n - 1})", node.location,
                                      node.label())


def _ring(poly: np.ndarray) -> np.ndarray:
    return np.concatenate([poly, poly[:1]])


def _fan(poly: np.ndarray) -> np.ndarray:
    """A convex polygon ``(N, 2)`` → ``(N-2, 3, 2)`` fan triangles."""
    if len(poly) < 3:
        return np.zeros((0, 3, 2))
    k = np.arange(1, len(poly) - 1)
    return np.stack([np.repeat(poly[:1], len(k), axis=0), poly[k], poly[k + 1]], axis=1)


def _rectangle(node: Node) -> Flat2D:
    w, h = (float(v) / 2 for v in node.get("size"))
    poly = np.array([[-w, -h], [w, -h], [w, h], [-w, h]])
    return Flat2D(triangles=_fan(poly), outlines=[_ring(poly)])


def _circle(node: Node) -> Flat2D:
    r = float(node.get("radius"))
    a = np.arange(CIRCLE_SEGMENTS) * (2 * np.pi / CIRCLE_SEGMENTS)
    poly = np.stack([r * np.cos(a), r * np.sin(a)], axis=1)
    return Flat2D(triangles=_fan(poly), outlines=[_ring(poly)])


def _colors(node: Node) -> np.ndarray | None:
    c = node.get("color")
    if c is None:
        return None
    return np.asarray(c.get("color"), np.float64).reshape(-1, 3)


def _indexed_face_set(node: Node) -> Flat2D:
    pts = _points(node.get("coord"))
    runs = _split(node.get("coordIndex")) or ([list(range(len(pts)))] if len(pts) else [])
    _check(runs, len(pts), node, "coordIndex")
    colors = _colors(node)
    per_vertex = bool(node.get("colorPerVertex"))
    color_runs = _split(node.get("colorIndex"))
    tris, tcols, outlines = [], [], []
    for f, r in enumerate(runs):
        idx = np.asarray(r)
        t = _fan(pts[idx])
        tris.append(t)
        outlines.append(_ring(pts[idx]))
        if colors is not None and len(t):
            if per_vertex:
                ci = np.asarray(color_runs[f]) if f < len(color_runs) else idx
                ci = ci if len(ci) == len(idx) else idx
                _check([ci.tolist()], len(colors), node, "colorIndex")
                cv = colors[ci]
                k = np.arange(1, len(idx) - 1)
                tcols.append(np.stack([np.repeat(cv[:1], len(k), axis=0), cv[k], cv[k + 1]], axis=1))
            else:
                ci_flat = np.asarray(node.get("colorIndex"), np.int64)
                c = int(ci_flat[f]) if f < len(ci_flat) else f
                _check([[c]], len(colors), node, "colorIndex")
                tcols.append(np.repeat(colors[c][None, None], len(t), axis=0).repeat(3, axis=1))
    tri = np.concatenate(tris) if tris else np.zeros((0, 3, 2))
    tc = np.concatenate(tcols) if tcols and len(tcols) == sum(1 for t in tris if len(t)) else None
    return Flat2D(triangles=tri, triangle_colors=tc, outlines=outlines)


def _indexed_line_set(node: Node) -> Flat2D:
    pts = _points(node.get("coord"))
    runs = _split(node.get("coordIndex")) or ([list(range(len(pts)))] if len(pts) else [])
    _check(runs, len(pts), node, "coordIndex")
    return Flat2D(outlines=[pts[np.asarray(r)] for r in runs if len(r) >= 2], is_line=True)


def _point_set(node: Node) -> Flat2D:
    pts = _points(node.get("coord"))
    colors = _colors(node)
    if colors is not None and len(colors) < len(pts):
        colors = None
    return Flat2D(points=pts, point_colors=None if colors is None else colors[:len(pts)], is_line=True)


def _bezier(p0, p1, p2, p3) -> np.ndarray:
    t = np.linspace(0.0, 1.0, BEZIER_SEGMENTS + 1)[1:, None]
    u = 1 - t
    return u ** 3 * p0 + 3 * u * u * t * p1 + 3 * u * t * t * p2 + t ** 3 * p3


def curve_points(points, types) -> list[np.ndarray]:
    """Curve2D ``point`` and ``type`` → flattened polylines (one per moveTo).

    The first point starts the curve; then each type consumes points: 0 moveTo (1),
    1 lineTo (1), 2 curveTo (3: two control points and the end of a cubic Bézier),
    3 nextCurveTo (2: the second control point and the end; the first is the
    previous control point mirrored through the current point). Points left over
    after the types, or all of them when ``type`` is empty, are lineTo.

    Examples
    --------
    >>> [p.round(3).tolist() for p in curve_points([[0, 0], [1, 0], [1, 1]], [])]
    [[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]]
    >>> c = curve_points([[0, 0], [0, 1], [1, 1], [1, 0]], [2])[0]
    >>> c[0].tolist(), c[-1].tolist(), len(c) == 1 + BEZIER_SEGMENTS
    ([0.0, 0.0], [1.0, 0.0], True)
    """
    p = np.asarray(points, np.float64).reshape(-1, 2)
    if not len(p):
        return []
    curves, cur = [], [p[0]]
    last_ctrl = None
    i = 1
    for t in [int(v) for v in types]:
        need = {0: 1, 1: 1, 2: 3, 3: 2}.get(t, 1)
        if i + need > len(p):
            break
        here = cur[-1]
        if t == 0:
            if len(cur) > 1:
                curves.append(np.array(cur))
            cur = [p[i]]
            last_ctrl = None
        elif t == 2:
            seg = _bezier(here, p[i], p[i + 1], p[i + 2])
            cur.extend(seg)
            last_ctrl = p[i + 1]
        elif t == 3:
            c1 = 2 * here - last_ctrl if last_ctrl is not None else here
            seg = _bezier(here, c1, p[i], p[i + 1])
            cur.extend(seg)
            last_ctrl = p[i]
        else:
            cur.append(p[i])
            last_ctrl = None
        i += need
    cur.extend(p[i:])
    if len(cur) > 1:
        curves.append(np.array(cur))
    return curves


def _curve(node: Node) -> Flat2D:
    curves = curve_points(_points(node.get("point")), node.get("type"))
    tris = [_fan(c) for c in curves if len(c) >= 3]
    return Flat2D(triangles=np.concatenate(tris) if tris else np.zeros((0, 3, 2)), outlines=curves)


def _text(node: Node) -> Flat2D:
    from pyafx.shapes.text import text_mesh

    pos = text_mesh(node).positions
    return Flat2D(triangles=np.asarray(pos[:, :2], np.float64).reshape(-1, 3, 2))


_BUILDERS = {"Rectangle": _rectangle, "Circle": _circle, "IndexedFaceSet2D": _indexed_face_set,
             "IndexedLineSet2D": _indexed_line_set, "PointSet2D": _point_set, "Curve2D": _curve,
             "Text": _text}


def flat_geometry(node: Node) -> Flat2D | None:
    """A 2D geometry node → :class:`Flat2D` (None for a type this module does not draw).

    Examples
    --------
    >>> f = flat_geometry(Node("Rectangle", size=[4, 2]))
    >>> f.triangles.shape, f.outlines[0].min(axis=0).tolist()
    ((2, 3, 2), [-2.0, -1.0])
    """
    build = _BUILDERS.get(node.decl.name)
    return None if build is None else build(node)
