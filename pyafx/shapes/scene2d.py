"""An MPEG-4 2D scene laid out as drawables on the z = 0 plane.

A scene whose top level is 2D (Transform2D, Layer2D, Background2D, Shapes with 2D
geometry or Material2D, under plain Group / OrderedGroup nodes) is drawn flat in
front of an orthographic camera (``pyafx.pipeline.prepare``). This module decides
whether a scene is such a scene (:func:`is_2d_scene`), how big it is
(:func:`scene_size_2d`, from the BIFSConfig) and turns it into unlit
:class:`~pyafx.drawables.TriangleMesh` / :class:`~pyafx.drawables.PointCloud`
in draw order (:func:`layout_2d`): each later shape lies a little nearer the
camera, so it is drawn on top (MPEG-4 2D painter's order).

Coordinates: with ``pixelMetric`` TRUE one unit is one pixel, the origin at the
image centre, y up; otherwise the scene width spans 2 units (−1..1) and the
height keeps the aspect (docs/decisions.md, "2D scenes in the 3D pipeline").
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pyafx.drawables import PointCloud, TriangleMesh
from pyafx.scene.node import Node
from pyafx.scene.scene import Descriptor, Scene
from pyafx.shapes.appearance import ShapeContext, resolve_appearance
from pyafx.shapes.nodes2d import GEOMETRY_2D, Flat2D, affine_2d, flat_geometry

#: Top-level node types that make a scene 2D.
_2D_TOP = {"Transform2D", "TransformMatrix2D", "Layer2D", "Background2D", "Form", "Layout", "PathLayout"}
#: Top-level node types that make a scene 3D (then the 3D renderer draws it).
_3D_TOP = {"Transform", "Viewpoint", "Background", "Billboard", "LOD", "Collision", "DepthImageV2",
           "MorphShape", "Inline", "DirectionalLight", "PointLight", "SpotLight", "Fog", "NavigationInfo",
           "Layer3D"}
#: Groups whose children a 2D scene draws as they are.
_PLAIN_GROUPS = {"Group", "OrderedGroup", "Anchor", "Layer2D", "Form", "Layout"}
#: Not visual: never named in the "not drawn" warning.
_SILENT_SUFFIXES = ("Sensor", "Sensor2D", "Interpolator", "Interpolator2D", "Animator", "Animator2D")
_SILENT = {"WorldInfo", "Script", "Conditional", "Valuator", "TimeSensor", "AudioSource", "Sound2D",
           "Sound", "AudioClip", "MediaControl", "MediaSensor", "InputSensor", "TermCap", "QuantizationParameter",
           "ROUTE", "Background2D", "EnvironmentTest", "KeyNavigator", "ServerCommand",
           "AnimationStream"}
#: Strokes thinner than this many units get no joins (they would not show).
_MIN_JOIN = 0.0
#: Depth step between successive shapes (units along the view axis).
Z_STEP = 1e-3


@dataclass
class Plane2D:
    """A 2D scene ready to draw: drawables on the z = 0 plane (z grows with draw order).

    Attributes
    ----------
    meshes : list of TriangleMesh
    points : list of PointCloud
    background : (4,) RGBA or None
        The first Background2D's ``backColor`` (opaque).
    warnings : list of str
    n_layers : int
        Shapes placed; the last one lies at ``z = (n_layers - 1) * Z_STEP``.
    """

    meshes: list = field(default_factory=list)
    points: list = field(default_factory=list)
    background: tuple | None = None
    warnings: list = field(default_factory=list)
    n_layers: int = 0


def _bifs_config(iod) -> Descriptor | None:
    """The first descriptor holding ``pixelMetric`` in the IOD tree (the BIFSConfig)."""
    stack = [iod]
    while stack:
        d = stack.pop()
        if isinstance(d, Descriptor):
            if d.get("pixelMetric") is not None or d.type_name == "BIFSConfig":
                return d
            stack.extend(v for _, v in reversed(d.items))
        elif isinstance(d, list):
            stack.extend(reversed(d))
    return None


def scene_size_2d(scene: Scene) -> tuple[bool, tuple[int, int] | None]:
    """``(pixel_metric, (width_px, height_px) or None)`` from the scene's BIFSConfig.

    No BIFSConfig: pixel metric, no size; a BIFSConfig without ``pixelMetric``: FALSE.

    Examples
    --------
    >>> import pyafx
    >>> from pyafx.examples import EXAMPLES_DIR
    >>> s = pyafx.load(EXAMPLES_DIR / "ifs.bt")
    >>> scene_size_2d(s)
    (False, (400, 400))
    """
    cfg = _bifs_config(scene.iod) if scene.iod is not None else None
    if cfg is None:
        return True, None
    # a BIFSConfig that leaves pixelMetric out has it FALSE (the bit's zero), as GPAC's
    # bifs-2D-shapes-pointset2D.bt, whose points at ±0.25 are normalised, shows
    metric = str(cfg.get("pixelMetric", "false")).strip().lower() in ("true", "1")
    try:
        w, h = int(str(cfg.get("pixelWidth", "0"))), int(str(cfg.get("pixelHeight", "0")))
    except ValueError:
        return metric, None
    return metric, ((w, h) if w > 0 and h > 0 else None)


def default_size_2d(scene: Scene) -> tuple[int, int]:
    """The image size for a 2D scene: the BIFSConfig pixelWidth × pixelHeight, else 512 × 512."""
    return scene_size_2d(scene)[1] or (512, 512)


def view_2d(scene: Scene, width_px: int, height_px: int) -> tuple[float, float]:
    """``(ortho_size, units_per_scene_px)`` showing a 2D scene in a ``width_px × height_px`` image.

    ``ortho_size`` is the world extent across the image's shorter side (what an
    orthographic :class:`~pyafx.draw.camera.Camera` takes) such that the scene's own
    rectangle (its declared size in pixels with ``pixelMetric``, else 2 units across the
    width) fits the image, aspect kept, centred; ``units_per_scene_px`` converts line
    widths (in the scene's pixels) to scene units.

    Examples
    --------
    >>> import pyafx
    >>> s = pyafx.loads("OrderedGroup { children [ Transform2D { } ] }", format="bt")
    >>> view_2d(s, 200, 100)
    (100.0, 1.0)
    """
    metric, declared = scene_size_2d(scene)
    dw, dh = declared if declared is not None else (width_px, height_px)
    world_w, world_h = (float(dw), float(dh)) if metric else (2.0, 2.0 * dh / dw)
    px_per_unit = min(width_px / world_w, height_px / world_h)
    return min(width_px, height_px) / px_per_unit, (1.0 if metric else 2.0 / dw)


def _top_level(roots) -> list[Node]:
    out, stack = [], [r for r in reversed(list(roots)) if r is not None]
    while stack:
        n = stack.pop()
        if n.decl.name in ("Group", "OrderedGroup", "Switch"):
            stack.extend(c for c in reversed(list(n.get("children") if "children" in n.decl.fields
                                                  else n.get("choice"))) if c is not None)
        else:
            out.append(n)
    return out


def _is_2d_shape(n: Node) -> bool:
    if n.decl.name != "Shape":
        return False
    g, app = n.get("geometry"), n.get("appearance")
    mat = app.get("material") if app is not None and "material" in app.decl.fields else None
    if mat is not None:
        return mat.decl.name == "Material2D"
    return g is not None and g.decl.name in GEOMETRY_2D and g.decl.name != "Text"


def is_2d_scene(scene: Scene) -> bool:
    """True when the scene's top level holds 2D nodes and no 3D ones.

    Examples
    --------
    >>> import pyafx
    >>> is_2d_scene(pyafx.loads("OrderedGroup { children [ Transform2D { } ] }", format="bt"))
    True
    >>> is_2d_scene(pyafx.loads("Group { children [ Transform { } Transform2D { } ] }", format="bt"))
    False
    """
    top = _top_level(scene.roots)
    if any(n.decl.name in _3D_TOP or (n.decl.name == "Shape" and not _is_2d_shape(n)) for n in top):
        return False
    return any(n.decl.name in _2D_TOP or _is_2d_shape(n) for n in top)


def _to3d(m: np.ndarray, xy: np.ndarray, z: float) -> np.ndarray:
    """2D points ``(..., 2)`` through the 3×3 affine ``m`` → ``(..., 3)`` float32 at height z."""
    p = xy @ m[:2, :2].T + m[:2, 2]
    return np.concatenate([p, np.full(p.shape[:-1] + (1,), z)], axis=-1).astype(np.float32)


def _stroke(lines: list, width: float) -> np.ndarray:
    """Polylines → ``(T, 3, 2)`` triangles of quads ``width`` wide along each segment."""
    quads = []
    for pl in lines:
        a, b = pl[:-1], pl[1:]
        d = b - a
        n = np.linalg.norm(d, axis=1)
        keep = n > 0
        a, b, d, n = a[keep], b[keep], d[keep], n[keep]
        if not len(a):
            continue
        off = np.stack([-d[:, 1], d[:, 0]], axis=1) / n[:, None] * (width / 2)
        c0, c1, c2, c3 = a - off, b - off, b + off, a + off
        quads.append(np.stack([c0, c1, c2], axis=1))
        quads.append(np.stack([c0, c2, c3], axis=1))
        # round-ish joins: an octagon at each inner vertex (and where a closed ring meets)
        closed = len(pl) > 2 and np.allclose(pl[0], pl[-1])
        joints = pl[:-1] if closed else pl[1:-1]
        if width > 1.5 * _MIN_JOIN and len(joints):
            a8 = np.arange(8) * (np.pi / 4)
            ring = np.stack([np.cos(a8), np.sin(a8)], axis=1) * (width / 2)
            k = np.arange(1, 7)
            octa = np.stack([np.repeat(ring[:1], 6, axis=0), ring[k], ring[k + 1]], axis=1)
            quads.append((joints[:, None, None, :] + octa[None]).reshape(-1, 3, 2))
    return np.concatenate(quads) if quads else np.zeros((0, 3, 2))


@dataclass
class _Look:
    fill: tuple | None           # RGBA, or None: not filled
    line: tuple | None           # RGBA of the outline, or None
    line_width_px: float
    textures: list


def _look(shape: Node, ctx: ShapeContext, warn) -> _Look:
    app = shape.get("appearance")
    mat = app.get("material") if app is not None and "material" in app.decl.fields else None
    textures = []
    if app is not None and app.get("texture") is not None:
        textures = resolve_appearance(Node("Appearance", texture=app.get("texture")), ctx).textures
    if mat is None:
        return _Look((1.0, 1.0, 1.0, 1.0), None, 1.0, textures)
    if mat.decl.name != "Material2D":
        r = resolve_appearance(app, ctx)
        return _Look((*r.material.emissive, 1 - r.material.transparency) if r.material else (1.0, 1, 1, 1),
                     None, 1.0, textures)
    alpha = 1.0 - float(mat.get("transparency"))
    color = (*np.asarray(mat.get("emissiveColor"), float).tolist(), alpha)
    filled = bool(mat.get("filled"))
    props = mat.get("lineProps")
    if props is not None:
        if props.decl.name not in ("LineProperties", "XLineProperties"):
            warn(f"{props.decl.name} line properties are not drawn")
            return _Look(color if filled else None, None, 1.0, textures)
        lc = (*np.asarray(props.get("lineColor"), float).tolist(),
              1.0 - float(props.get("transparency")) if "transparency" in props.decl.fields else alpha)
        style = int(props.get("lineStyle")) if "lineStyle" in props.decl.fields else 0
        if style != 0:
            warn("dashed and dotted lineStyle values are drawn as solid lines")
        return _Look(color if filled else None, lc, float(props.get("width")), textures)
    # MPEG-4: an unfilled Material2D without lineProps outlines in emissiveColor, 1 px wide
    return _Look(color if filled else None, None if filled else color, 1.0, textures)


def layout_2d(scene: Scene, ctx: ShapeContext, units_per_px: float = 1.0) -> Plane2D:
    """Every drawable of a 2D scene, in draw order, on the z = 0 plane (see the module doc).

    Parameters
    ----------
    scene : Scene
        The scene at the frame's time.
    ctx : ShapeContext
        Textures (base directory, cache); its warnings are joined to the result's.
    units_per_px : float
        Scene units per image pixel (line widths are in pixels).

    Examples
    --------
    >>> import pyafx
    >>> s = pyafx.loads("OrderedGroup { children [ Transform2D { translation 10 0 children [ "
    ...                 "Shape { appearance Appearance { material Material2D { filled TRUE } } "
    ...                 "geometry Rectangle { size 4 2 } } ] } ] }", format="bt")
    >>> p = layout_2d(s, ShapeContext())
    >>> p.meshes[0].positions.min(axis=0).tolist(), p.meshes[0].colors[0].round(2).astype(float).round(2).tolist()
    ([8.0, -1.0, 0.0], [0.8, 0.8, 0.8, 1.0])
    """
    out = Plane2D()
    not_drawn: dict[str, None] = {}
    first_background: list = [None]
    warned: dict[str, None] = {}

    def warn(msg: str) -> None:
        warned.setdefault(msg)

    def emit(tris: np.ndarray, m: np.ndarray, rgba, colors=None, textures=(), texcoords=None) -> None:
        if not len(tris):
            return
        z = out.n_layers * Z_STEP
        out.n_layers += 1
        pos = _to3d(m, tris, z).reshape(-1, 3)
        if colors is not None:
            cols = np.concatenate([colors.reshape(-1, 3), np.full((len(pos), 1), rgba[3])], axis=1)
        else:
            cols = np.tile(np.asarray(rgba, np.float32), (len(pos), 1))
        normals = np.tile(np.array([[0.0, 0.0, 1.0]], np.float32), (len(pos), 1))
        if textures:
            lo, hi = tris.reshape(-1, 2).min(axis=0), tris.reshape(-1, 2).max(axis=0)
            tc = texcoords.reshape(-1, 2) if texcoords is not None else \
                (tris.reshape(-1, 2) - lo) / np.maximum(hi - lo, 1e-30)
            out.meshes.append(TriangleMesh(pos, normals=normals, texcoords=[tc], textures=list(textures),
                                           solid=False))
        else:
            out.meshes.append(TriangleMesh(pos, normals=normals, colors=cols, solid=False))

    def shape(node: Node, m: np.ndarray) -> None:
        g = node.get("geometry")
        if g is None:
            return
        flat: Flat2D | None = flat_geometry(g)
        if flat is None:
            warn(f"{g.decl.name} geometry is not drawn in a 2D scene")
            return
        look = _look(node, ctx, warn)
        if flat.is_line:
            rgba = look.line or look.fill or (1.0, 1.0, 1.0, 1.0)
            if len(flat.points):
                z = out.n_layers * Z_STEP
                out.n_layers += 1
                pc = None if flat.point_colors is None else np.concatenate(
                    [flat.point_colors, np.full((len(flat.points), 1), rgba[3])], axis=1)
                out.points.append(PointCloud(_to3d(m, flat.points, z), colors=pc, color=tuple(rgba)))
            emit(_stroke(flat.outlines, max(look.line_width_px, 1.0) * units_per_px), m, rgba)
            return
        if look.fill is not None or look.textures:
            emit(flat.triangles, m, look.fill or (1.0, 1.0, 1.0, 1.0), flat.triangle_colors, look.textures,
                 flat.texcoords)
        if look.line is not None and g.decl.name != "Text":
            emit(_stroke(flat.outlines, max(look.line_width_px, 1.0) * units_per_px), m, look.line)

    def visit(node: Node, m: np.ndarray, depth: int) -> None:
        t = node.decl.name
        if depth > 400:
            return
        if t == "Shape":
            shape(node, m)
            return
        if t == "Background2D":
            if out.background is None and depth <= 2:
                out.background = (*np.asarray(node.get("backColor"), float).tolist(), 1.0)
                if len(node.get("url")):
                    warn("Background2D url images are not drawn (its backColor is)")
            elif out.background is not None and node is not first_background[0]:
                warn("Background2D nodes after the first (or inside layers) are not drawn")
            if first_background[0] is None:
                first_background[0] = node
            return
        if t in ("Transform2D", "TransformMatrix2D"):
            inner = m @ affine_2d(node)
        elif t in _PLAIN_GROUPS:
            inner = m
            if t in ("Form", "Layout"):
                warn(f"{t} nodes are not laid out: their children are drawn where they stand")
            if t == "Layer2D" and node.get("background") is not None:
                visit(node.get("background"), m, depth + 1)
        elif t == "Switch":
            items = list(node.get("choice") if "choice" in node.decl.fields else node.get("children"))
            k = int(node.get("whichChoice"))
            if 0 <= k < len(items) and items[k] is not None:
                visit(items[k], m, depth + 1)
            return
        else:
            if t not in _SILENT and not t.endswith(_SILENT_SUFFIXES):
                not_drawn.setdefault(t)
            return
        children = [c for c in node.get("children") if c is not None]
        if t == "OrderedGroup":
            order = np.asarray(node.get("order"), np.float64)
            if len(order) == len(children) and len(children):
                children = [children[i] for i in np.argsort(order, kind="stable")]
        for c in children:
            visit(c, inner, depth + 1)

    for r in scene.roots:
        if r is not None:
            visit(r, np.eye(3), 0)
    out.warnings = list(warned) + [f"{t} nodes (and what they hold) are not drawn in a 2D scene"
                                   for t in not_drawn] + list(ctx.warnings)
    return out
