"""DIBR authoring: meshes, scenes and point clouds → DepthImageV2 objects.

This is ``pyafx.make_dibr`` (also reachable as ``pyafx.pipeline.authoring.make``). It sits
above :mod:`pyafx.render` in the layer order because it captures its views with
the project's rasteriser (:mod:`pyafx.draw.capture`); the encoding arithmetic
itself is :mod:`pyafx.dibr.encode`, the inverse of :mod:`pyafx.dibr.camera`.

Layouts (``layout=``):

* ``"box"`` (default): the standard's BoxTexture, six orthographic SimpleTextureV2
  views on the faces of the bounding box, near/far fitted to it;
* ``"orbit:N"``: N perspective SimpleTextureV2 views around the object;
* ``"point"``: layered depth images (PointTextureV2) along the three axes, every
  surface on each ray up to ``layers``; ``"point:1"``: a single one along the
  axis that needs the fewest layers; ``"point:x|y|z"``: along that axis.

Colour and light (docs/dibr-make.md): a made object stores the source's
**albedo** (diffuse colour after texturing) and its normals, and is **lit at
render time** when the source is lit (any mesh with a Material); unlit sources
(and point clouds, whose colours are captured appearance) store their colour and
are drawn unlit. The choice is written as ``WorldInfo { info
"pyafx:dibr-lighting=lit" }`` (or ``=unlit``), which ``pyafx render`` reads, so a
mesh and its DIBR version look the same by default.
"""

from __future__ import annotations

import warnings

import re
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pyafx.dibr.camera import DepthCamera, depth_max
from pyafx.dibr.encode import (LIT, UNLIT, Lattice, axis_cameras, box_cameras, encode_views,
                          lighting_info, orbit_cameras, point_texture)
from pyafx.drawables import Surfels, TriangleMesh
from pyafx.base.errors import FormatError, PyafxError
from pyafx.base.geometry import rotation_from_matrix
from pyafx.draw.camera import Camera
from pyafx.draw.capture import capture_layers, capture_view
from pyafx.scene.node import Node
from pyafx.scene.scene import Scene

#: Neighbours used to estimate a point cloud's normals.
NORMAL_NEIGHBOURS = 10
#: zlib level of the view PNGs: level 1 writes the 18 images of a 6 × 512² BoxTexture
#: in a third of the time of Pillow's default 6, for files about a quarter larger
#: (docs/dibr-make.md, "Speed").
PNG_COMPRESS_LEVEL = 1


@dataclass
class PointSamples:
    """Points to encode: positions, optional RGBA colours and unit normals.

    Attributes
    ----------
    positions : (N, 3) float64
    colors : (N, 4) float32 or None
    normals : (N, 3) float32 or None
    """

    positions: np.ndarray
    colors: np.ndarray | None = None
    normals: np.ndarray | None = None

    @staticmethod
    def from_ply_columns(v: dict) -> "PointSamples":
        """From :func:`pyafx.formats.ply.load` columns: x y z, optional red green blue
        [alpha] (uchar or float), nx ny nz, or 3D Gaussian Splatting ``f_dc_*``."""
        from pyafx.formats.ply import SH_C0

        if not all(k in v for k in "xyz"):
            raise FormatError("the PLY vertices have no x, y, z properties")
        pos = np.stack([v["x"], v["y"], v["z"]], axis=1).astype(np.float64)
        col = None
        if all(k in v for k in ("red", "green", "blue")):
            names = ["red", "green", "blue"] + (["alpha"] if "alpha" in v else [])
            c = np.stack([v[k] for k in names], axis=1).astype(np.float32)
            if v["red"].dtype.kind in "ui":
                c /= 255.0 if v["red"].dtype.itemsize == 1 else 65535.0
            col = c if c.shape[1] == 4 else np.concatenate([c, np.ones((len(c), 1), np.float32)], 1)
        elif all(f"f_dc_{k}" in v for k in range(3)):
            c = 0.5 + SH_C0 * np.stack([v[f"f_dc_{k}"] for k in range(3)], axis=1)
            col = np.concatenate([np.clip(c, 0, 1), np.ones((len(c), 1))], 1).astype(np.float32)
        nrm = None
        if all(k in v for k in ("nx", "ny", "nz")):
            n = np.stack([v["nx"], v["ny"], v["nz"]], axis=1).astype(np.float64)
            ln = np.linalg.norm(n, axis=1)
            if np.all(ln > 1e-6):
                nrm = (n / ln[:, None]).astype(np.float32)
        return PointSamples(pos, col, nrm)


def estimate_normals(points: np.ndarray, k: int = NORMAL_NEIGHBOURS, tree=None) -> np.ndarray:
    """Unit normals of a point cloud from its ``k`` nearest neighbours (scipy cKDTree):
    the smallest principal axis of each neighbourhood, turned away from the centroid
    (:func:`pyafx.dibr.normals.knn_normals`; ``tree``: a cKDTree of ``points``, reused).

    Examples
    --------
    >>> g = np.stack(np.meshgrid(np.arange(5.0), np.arange(5.0)), -1).reshape(-1, 2)
    >>> pts = np.concatenate([g, np.zeros((25, 1))], 1)
    >>> float(np.abs(estimate_normals(pts)[:, 2]).min().round(6))
    1.0
    """
    from pyafx.dibr.normals import knn_normals

    return knn_normals(points, k, tree)


def median_spacing(points: np.ndarray, sample: int = 100_000, tree=None) -> float:
    """Median distance from a point to its nearest neighbour (on up to ``sample`` points;
    ``tree``: a cKDTree of ``points``, reused)."""
    from scipy.spatial import cKDTree

    p = np.asarray(points, np.float64)
    tree = cKDTree(p) if tree is None else tree
    q = p if len(p) <= sample else p[np.random.default_rng(0).choice(len(p), sample, replace=False)]
    d, _ = tree.query(q, k=2, workers=-1)
    return float(np.median(d[:, 1]))


#: The neighbour whose distance sets a scattered point's splat radius
#: (:func:`splat_axes`); measured on random samples of a torus (docs/dibr-make.md).
SPLAT_NEIGHBOURS = 8


def splat_axes(points: np.ndarray, normals: np.ndarray, min_radius: float, *,
               k: int = SPLAT_NEIGHBOURS, tree=None, near: np.ndarray | None = None) -> np.ndarray:
    """``(N, 2, 3) float32``: two orthogonal tangent axes per point, each as long as the
    distance to the point's ``k``-th nearest neighbour (at least ``min_radius``).

    Examples
    --------
    >>> g = np.stack(np.meshgrid(np.arange(4.0), np.arange(4.0), [0.0]), -1).reshape(-1, 3)
    >>> ax = splat_axes(g, np.tile([0.0, 0.0, 1.0], (16, 1)), 0.1, k=1)
    >>> np.allclose(np.linalg.norm(ax, axis=2), 1.0), np.allclose(ax[:, :, 2], 0.0)
    (True, True)
    """
    from scipy.spatial import cKDTree

    p = np.asarray(points, np.float64)
    n = np.asarray(normals, np.float64)
    if near is not None and near.shape[1] > k:     # the normals' neighbour query had them
        kth = near[:, k]
    else:
        tree = cKDTree(p) if tree is None else tree
        rows = np.asarray(tree.indices)         # the tree's own order: 2.5x faster queries
        dist, _ = tree.query(p[rows], k=min(k + 1, len(p)), workers=-1)
        kth = np.empty(len(p))
        kth[rows] = np.atleast_2d(dist.T).T[:, -1]
    r = np.maximum(kth, float(min_radius))
    # t1 ⟂ n from the world axis least aligned with n; t2 = n × t1
    a = np.zeros_like(n)
    a[np.arange(len(n)), np.argmin(np.abs(n), axis=1)] = 1.0
    t1 = np.cross(n, a)
    t1 /= np.maximum(np.linalg.norm(t1, axis=1, keepdims=True), 1e-30)
    t2 = np.cross(n, t1)
    return (np.stack([t1, t2], axis=1) * r[:, None, None]).astype(np.float32)


def detect_lattice(points: np.ndarray, tol_rel: float = 1e-3) -> tuple[np.ndarray, float] | None:
    """The pixel lattice ``origin + (k + ½)·h`` that a decoded DIBR object's samples lie
    on (two of three coordinates of every box-view sample), or None.

    A lattice is accepted when one spacing ``h`` (the commonest gap between coordinate
    values that at least three points share) puts at least half of the points on it on
    every axis.
    """
    p = np.asarray(points, np.float64)
    if len(p) < 16:
        return None
    hs, phases = [], []
    for a in range(3):
        u, mult = np.unique(p[:, a].astype(np.float32), return_counts=True)
        # lattice values are shared by a whole image column; depths rarely repeat
        u = u[mult >= 3].astype(np.float64)
        if len(u) < 3:
            return None
        ext = float(u[-1] - u[0])
        gaps = np.diff(u)
        gaps = gaps[gaps > 1e-4 * ext]            # float32 copies of one value differ by ~1e-7
        if not len(gaps):
            return None
        key = np.rint(gaps / (1e-5 * ext)).astype(np.int64)
        vals, cnt = np.unique(key, return_counts=True)
        hs.append(float(np.median(gaps[key == vals[np.argmax(cnt)]])))
    h = float(np.median(hs))
    if max(hs) - min(hs) > tol_rel * h:
        return None
    origin = np.empty(3)
    for a in range(3):
        frac = (p[:, a] / h - 0.5) % 1.0
        hist, edges = np.histogram(frac, bins=1000, range=(0.0, 1.0))
        b = int(np.argmax(hist))
        near = np.abs(((frac - edges[b] + 0.5) % 1.0) - 0.5) < 2e-3
        # circular mean: the phase may sit on the 0/1 wrap
        z = np.exp(2j * np.pi * frac[near]).mean() if near.any() else np.exp(2j * np.pi * edges[b])
        phase = float(np.angle(z) / (2 * np.pi)) % 1.0
        res = np.abs(((frac - phase + 0.5) % 1.0) - 0.5)
        if np.mean(res < tol_rel) < 0.5:
            return None
        origin[a] = phase * h
    return origin, h


# ------------------------------------------------------------------ sources
def _scene_meshes(scene: Scene, time_s: float) -> list[TriangleMesh]:
    """The scene's triangle meshes at ``time_s`` (world space), as the renderer prepares them."""
    from pyafx.pipeline.prepare import prepare

    return [m for m in prepare(scene, float(time_s), size=(64, 64)).meshes if m.n_triangles]


def _def_name(scene: Scene | None, fallback: str) -> str:
    if scene is not None:
        named = [r.def_name for r in scene.roots if getattr(r, "def_name", None)]
        if len(named) == 1:
            return named[0]
        for n in scene.nodes():
            if n.def_name and n.decl.name in ("Transform", "Group", "Shape"):
                return n.def_name
    name = re.sub(r"[^A-Za-z0-9_]", "_", fallback).upper() or "OBJECT"
    return name if not name[0].isdigit() else "_" + name


def _bounds(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    p = np.asarray(points, np.float64).reshape(-1, 3)
    p = p[np.all(np.isfinite(p), axis=1)]
    if not len(p):
        raise PyafxError("the source has no finite geometry to encode")
    return p.min(axis=0), p.max(axis=0)


def render_camera(cam: DepthCamera) -> Camera:
    """The renderer's camera seeing exactly the pixel centres of a square-pixel DIBR view."""
    o = tuple(float(x) for x in rotation_from_matrix(cam.rotation))
    pos = tuple(float(x) for x in cam.position)
    near = max(cam.near * 0.5, 1e-6 * max(cam.far, 1e-6))
    far = cam.far * 1.5 + 1e-6
    if cam.orthographic:
        return Camera(position=pos, orientation=o, width_px=cam.width_px, height_px=cam.height_px,
                      near=near, far=far, orthographic=True, ortho_size=float(cam.fov.min()))
    short = 0 if cam.width_px <= cam.height_px else 1
    return Camera(position=pos, orientation=o, fov_rad=float(cam.fov[short]), width_px=cam.width_px,
                  height_px=cam.height_px, near=near, far=far)


def _parse_layout(layout: str) -> tuple[str, object]:
    m = re.fullmatch(r"(box)|orbit:(\d+)|(point)(?::(1|x|y|z))?", layout.strip().lower())
    if not m:
        raise PyafxError(f"unknown layout {layout!r}: use box, orbit:N, point, point:1 or point:x|y|z")
    if m.group(1):
        return "box", None
    if m.group(2) is not None:
        n = int(m.group(2))
        if not 1 <= n <= 256:
            raise PyafxError(f"orbit:{n}: the number of views must be 1..256")
        return "orbit", n
    return "point", m.group(4) or "3"


# ------------------------------------------------------------------ make
def make(source, folder: Path | str | None = None, *, name: str | None = None, layout: str | None = None,
         resolution: int | None = None, depth_bits: int = 16,
         maps=("color", "depth", "normal"), layers: int | None = None, time_s: float = 0.0,
         lighting: str | None = None, prefix: str | None = None) -> Scene:
    """Encode a mesh, scene or point cloud as a DIBR object.

    Parameters
    ----------
    source : Scene, TriangleMesh, list of TriangleMesh, PointSamples, Surfels, or path
        A scene (or its file: .bt .wrl .x3d .gltf ...) or a point-cloud ``.ply``.
    folder : path, optional
        Where the images go (the returned scene's ``path`` is ``folder/name.bt``, so
        its relative URLs resolve). Default: a new temporary folder.
    name : str, optional
        DEF name of the object's group (views are ``NAME_front`` …); default the
        source's own DEF name, else its file name.
    layout : str, optional
        ``box`` | ``orbit:N`` | ``point`` | ``point:1`` | ``point:x|y|z``. Default:
        ``box`` for meshes, ``point`` for point clouds.
    resolution : int, optional
        Pixels along the longest side of a view. Default 256 for meshes; for point
        clouds the lattice the points lie on, else the median point spacing.
    depth_bits : int
        8 or 16 for SimpleTextureV2 depth images; 2..31 for PointTextureV2.
    maps : iterable of {"color", "depth", "normal", "splat"}
        SimpleTextureV2 maps to write.
    layers : int, optional
        Most surfaces kept per ray (point layouts): default every surface (meshes)
        and every point (point clouds).
    lighting : {"lit", "unlit"}, optional
        Override the colour-and-light rule (default: lit when the source is lit).
    prefix : str, optional
        Stem of the image file names and of ``scene.path`` (default: the name, lower case).

    Returns
    -------
    Scene
        ``WorldInfo`` (with the lighting mark), the source's Viewpoints, Background,
        Fog and NavigationInfo, and ``Group DEF NAME`` holding the DepthImageV2 nodes
        (in a Group beside the source's lights, when it has any);
        ``pyafx.dump(scene, scene.path)`` writes the BT.

    Examples
    --------
    >>> import pyafx, numpy as np
    >>> s = pyafx.loads('#VRML V2.0 utf8\\nDEF BALL Shape { appearance Appearance { '
    ...                 'material Material { } } geometry Sphere { } }')
    >>> out = make(s, layout="box", resolution=32)
    >>> [n.def_name for n in out.roots[1].get("children")][:2], out.roots[0].get("info")
    (['BALL_front', 'BALL_back'], ['pyafx:dibr-lighting=lit'])
    >>> img = pyafx.render(out, size=(32, 32))
    >>> float(img[16, 16, 3])
    1.0
    """
    scene_in: Scene | None = None
    stem = "object"
    if isinstance(source, (str, Path)):
        path = Path(source)
        stem = path.stem
        if path.suffix.lower() == ".ply":
            from pyafx.formats import ply

            source = PointSamples.from_ply_columns(ply.load_vertices(path))
        else:
            from pyafx.formats import load

            source = load(path)
    if isinstance(source, Surfels):
        source = PointSamples(source.positions.astype(np.float64), source.colors, source.normals)
    layout = layout or ("point" if isinstance(source, PointSamples) else "box")
    kind, arg = _parse_layout(layout)
    if isinstance(source, Scene):
        scene_in = source
        if source.path is not None:
            stem = Path(source.path).stem
        meshes = _scene_meshes(source, time_s)
        if not meshes:
            raise PyafxError("the scene has no meshes to encode (DIBR objects are not re-encoded; "
                             "decode them with `pyafx dibr points` and encode the PLY)")
        n_dibr = sum(1 for n in source.nodes() if n.decl.name == "DepthImageV2")
        if n_dibr:
            warnings.warn(f"the scene's {n_dibr} DepthImageV2 node(s) are left out: dibr make encodes "
                          f"its meshes (decode DIBR objects with `pyafx dibr points` and encode the PLY)",
                          stacklevel=2)
        source = meshes
    if isinstance(source, TriangleMesh):
        source = [source]
    name = name or _def_name(scene_in, stem)
    folder = Path(folder) if folder is not None else Path(tempfile.mkdtemp(prefix="pyafx-dibr-"))
    folder.mkdir(parents=True, exist_ok=True)
    prefix = re.sub(r"[^A-Za-z0-9_.-]", "_", prefix or name.lower())

    if isinstance(source, PointSamples):
        if kind != "point":
            raise PyafxError(f"a point cloud is encoded with --layout point (got {layout!r})")
        nodes = encode_point_cloud(source, resolution=resolution, depth_bits=depth_bits, axes=arg,
                                   def_prefix=name, max_layers=layers)
        rule = lighting or UNLIT
    else:
        meshes = list(source)
        rule = lighting or (LIT if any(m.material is not None for m in meshes) else UNLIT)
        res = int(resolution or 256)
        _check_bits(kind, depth_bits)
        if kind == "point":
            nodes = encode_mesh_layers(meshes, res, depth_bits=depth_bits, axes=arg,
                                       max_layers=layers, def_prefix=name, time_s=time_s)
        else:
            lo, hi = _bounds(np.concatenate([m.positions for m in meshes]))
            cams = (box_cameras(lo, hi, res, depth_bits) if kind == "box"
                    else orbit_cameras(lo, hi, arg, res, depth_bits))
            want = set(maps) | ({"normal"} if rule == LIT else set())
            nodes = encode_meshes(meshes, cams, folder, maps=want, prefix=prefix, def_prefix=name,
                                  time_s=time_s)
    info = Node("WorldInfo", title=f"DIBR {layout} of {name} (pyafx dibr make)",
                info=[lighting_info(rule)])
    lights, bindables = _environment(scene_in, time_s) if scene_in is not None else ([], [])
    group = Node("Group", def_name=name, children=nodes)
    # the source's lights beside the object's group: a DirectionalLight lights its siblings
    top = Node("Group", children=lights + [group]) if lights else group
    return Scene(roots=[info, *bindables, top], format="bt", path=folder / f"{prefix}.bt")


#: Scene nodes a made object keeps from its source so that it is seen as the source
#: was: its lights (they light the made samples) and its bindable nodes.
_BINDABLE = ("Viewpoint", "Background", "Fog", "NavigationInfo")
_LIGHTS = ("DirectionalLight", "PointLight", "SpotLight")


def _environment(scene: Scene, time_s: float) -> tuple[list[Node], list[Node]]:
    """The source's lights, their positions and directions in world space (placed beside
    the made views, so a DirectionalLight lights them all), and its Viewpoints,
    Background, Fog and NavigationInfo (Viewpoints in a Transform with their world
    matrix), as copies."""
    from pyafx.base.geometry import apply, decompose_matrix
    from pyafx.scene.timeline import scene_at
    from pyafx.scene.traverse import walk_transformed

    lights: list[Node] = []
    bindables: list[Node] = []
    seen: set[str] = set()
    for node, m, _ in walk_transformed(scene_at(scene, float(time_s)).roots):
        t = node.decl.name
        if t in _LIGHTS:
            values = dict(node.values)
            if "location" in node.decl.fields:
                values["location"] = apply(m, np.asarray(node.get("location"), np.float64)[None])[0]
            if "direction" in node.decl.fields:
                d = np.asarray(m, np.float64)[:3, :3] @ np.asarray(node.get("direction"), np.float64)
                values["direction"] = d / max(float(np.linalg.norm(d)), 1e-30)
            lights.append(Node(t, node.def_name, **values))
        elif t == "Viewpoint":
            vp = Node(t, node.def_name, **node.values)
            if np.allclose(m, np.eye(4)):
                bindables.append(vp)
            else:
                tr, rot, sc = decompose_matrix(m)
                bindables.append(Node("Transform", translation=tr, rotation=rot, scale=sc, children=[vp]))
        elif t in _BINDABLE and t not in seen:      # the first one is the bound one
            seen.add(t)
            bindables.append(Node(t, node.def_name, **node.values))
    return lights, bindables


def _check_bits(kind: str, bits: int) -> None:
    if kind == "point":
        if not 2 <= bits <= 32:
            raise PyafxError(f"--depth-bits {bits}: a PointTextureV2 holds 2..32 bits")
    elif bits not in (8, 16):
        raise PyafxError(f"--depth-bits {bits}: SimpleTextureV2 depth images are 8 or 16 bits")


def capture_views(meshes: list[TriangleMesh], cameras: list[tuple[str, DepthCamera]], *,
                  time_s: float = 0.0):
    """Per view: (dist, colour, normal) buffers in VRML order (row 0 = bottom)."""
    dist, col, nrm = [], [], []
    for _, cam in cameras:
        cap = capture_view(meshes, render_camera(cam), time_s=time_s)
        d, c, n = cap.dense(cam.width_px, cam.height_px, bottom_up=True)
        dist.append(d)
        col.append(c)
        nrm.append(n)
    return dist, col, nrm


def encode_meshes(meshes, cameras, folder: Path, *, maps, prefix: str, def_prefix: str,
                  time_s: float = 0.0) -> list[Node]:
    """Capture, encode and write the SimpleTextureV2 views; returns their nodes."""
    from pyafx.media.images import save_image

    dist, col, nrm = capture_views(meshes, cameras, time_s=time_s)
    views = encode_views(cameras, dist, col, nrm, maps=maps, prefix=prefix, def_prefix=def_prefix)
    for v in views:
        for fname, img in v.images.items():
            save_image(folder / fname, img, compress_level=PNG_COMPRESS_LEVEL)
    return [v.node for v in views]


def _axes(spec: str, counts_by_axis=None) -> tuple[int, ...]:
    if spec == "3":
        return (0, 1, 2)
    if spec in "xyz":
        return ("xyz".index(spec),)
    return (int(np.argmin(counts_by_axis)),)


def encode_mesh_layers(meshes, resolution: int, *, depth_bits: int = 16, axes: str = "3",
                       max_layers: int | None = None, def_prefix: str = "OBJECT",
                       time_s: float = 0.0) -> list[Node]:
    """Layered depth images of meshes along the lattice axes (PointTextureV2 nodes);
    ``max_layers`` None keeps every surface on each ray."""
    lo, hi = _bounds(np.concatenate([m.positions for m in meshes]))
    lat = Lattice.around(lo, hi, resolution)
    cams = axis_cameras(lat, (0, 1, 2), depth_bits)
    # the all-fragments scan finds every surface anyway: a cap only drops samples
    # (MorphStressTest's bars need 16 layers along x; a cap of 8 left 48% of them out)
    k = int(max_layers) if max_layers is not None else 1 << 30
    caps = [capture_layers(meshes, render_camera(c), k, time_s=time_s) for _, c in cams]
    if axes == "1":
        # fewest layers: the axis whose deepest pixel has the fewest surfaces
        chosen = _axes("1", [int(c.layer.max()) if len(c.layer) else 0 for c in caps])
    else:
        chosen = _axes(axes)
    nodes = []
    for a in chosen:
        (nm, cam), cap = cams[a], caps[a]
        x = cap.pixel % cam.width_px
        y = cap.pixel // cam.width_px
        node, _ = point_texture(cam, x, cam.height_px - 1 - y, cap.dist, cap.color, cap.normal,
                                max_layers, def_name=f"{def_prefix}_{nm}")
        nodes.append(node)
    return nodes


def encode_point_cloud(pc: PointSamples, *, resolution: int | None = None, depth_bits: int = 16,
                       axes: str = "3", def_prefix: str = "OBJECT",
                       max_layers: int | None = None) -> list[Node]:
    """Bin a point cloud into layered depth images (PointTextureV2 nodes).

    The grid is the lattice the points already lie on (a decoded DIBR object: then
    every point keeps its lateral position exactly), else a square grid whose pixel
    is the median point spacing (or ``resolution`` pixels along the longest side).
    With ``axes="3"`` each point goes to the axis on whose lattice it lies (else the
    one its normal faces most), so each sample is stored once; ``"1"``: all points
    along the axis that needs the fewest layers.
    """
    _check_bits("point", depth_bits)
    p = np.asarray(pc.positions, np.float64)
    if not len(p):
        raise PyafxError("the point cloud is empty")
    from scipy.spatial import cKDTree

    tree = cKDTree(p) if pc.normals is None else None   # reused for the spacing
    near = None                                          # (N, k) neighbour distances, if known
    if pc.normals is not None:
        normals = pc.normals
    else:
        from pyafx.dibr.normals import knn_normals

        normals, near = knn_normals(p, NORMAL_NEIGHBOURS, tree, distances=True)
    lo, hi = _bounds(p)
    lat_found = detect_lattice(p) if resolution is None else None
    if lat_found is not None:
        o, h = lat_found
        # the lattice's cells over the padded bounds, origin on the lattice
        k_lo = np.floor((lo - o) / h - 0.5).astype(int) - 1
        k_hi = np.ceil((hi - o) / h - 0.5).astype(int) + 1
        lat = Lattice(o + k_lo * h, h, tuple(int(c) for c in (k_hi - k_lo + 1)))
    else:
        if resolution is None:
            h = median_spacing(p, tree=tree)
            resolution = int(np.ceil(float((hi - lo).max()) / max(h, 1e-12))) + 2
        lat = Lattice.around(lo, hi, int(resolution))
    # Off a lattice, a pixel's footprint does not cover the gaps between scattered
    # points: each sample gets splat axes in its tangent plane as long as the distance
    # to its SPLAT_NEIGHBOURS-th neighbour (at least a pixel), so the splats close up.
    splat = None if lat_found is not None else splat_axes(p, normals, lat.h, tree=tree, near=near)
    cams = axis_cameras(lat, (0, 1, 2), depth_bits)
    # lateral residual of every point on each axis' lattice
    frac = ((p - lat.origin) / lat.h - 0.5) % 1.0
    off = np.abs(((frac + 0.5) % 1.0) - 0.5)                         # (N, 3)
    lateral = np.stack([np.maximum(off[:, 1], off[:, 2]), np.maximum(off[:, 0], off[:, 2]),
                        np.maximum(off[:, 0], off[:, 1])], axis=1)   # per view axis
    on_lattice = lateral < 1e-3
    facing = np.abs(np.asarray(normals, np.float64))
    if axes == "3":
        best = np.where(on_lattice.any(axis=1), np.argmax(on_lattice, axis=1),
                        np.argmax(facing, axis=1))
    else:
        if axes == "1":
            layers_needed = []
            for a, (_, cam) in enumerate(cams):
                i, j = _pixel_of(cam, p)
                pix = j * cam.width_px + i
                layers_needed.append(int(np.bincount(pix).max()))
            a_best = int(np.argmin(layers_needed))
        else:
            a_best = "xyz".index(axes)
        best = np.full(len(p), a_best)
    nodes = []
    for a, (nm, cam) in enumerate(cams):
        sel = np.flatnonzero(best == a)
        if not len(sel):
            continue
        i, j = _pixel_of(cam, p[sel])
        dist = (p[sel] - cam.position) @ cam.view_axis
        node, _ = point_texture(cam, i, j, dist, None if pc.colors is None else pc.colors[sel],
                                normals[sel], max_layers, def_name=f"{def_prefix}_{nm}",
                                splat=None if splat is None else splat[sel])
        nodes.append(node)
    return nodes


def _pixel_of(cam: DepthCamera, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    i, j, _ = cam.local_to_pixel(points)
    return (np.clip(np.floor(i + 0.5), 0, cam.width_px - 1).astype(np.int64),
            np.clip(np.floor(j + 0.5), 0, cam.height_px - 1).astype(np.int64))


__all__ = ["make", "PointSamples", "estimate_normals", "median_spacing", "detect_lattice",
           "render_camera", "capture_views", "encode_meshes", "encode_mesh_layers",
           "encode_point_cloud"]
