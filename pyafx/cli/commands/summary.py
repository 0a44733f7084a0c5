"""A scene summary (what ``pyafx info`` prints): node counts, DEF names, bounds, AFX nodes.

DepthImageV2 details come from :func:`pyafx.dibr.describe_depth_image`, imported only
when the scene has one (so ``pyafx info`` of a mesh scene does not load numba).
"""

from __future__ import annotations

from collections import Counter

import numpy as np

from pyafx.drawables.multitexture_codes import MODE_NAMES, split_mode
from pyafx.scene.node import Node
from pyafx.scene.nodes import AFX_NODES
from pyafx.scene.fields import format_floats
from pyafx.scene.bounds import scene_bounds
from pyafx.scene.scene import Scene

def file_format(scene) -> str:
    """What the file is, by its extension (``'mp4'`` for a BIFS scene read from an MP4,
    ``'x3dv'`` for X3D classic); the scene's own format when it has no file."""
    from pyafx.base.errors import FormatError
    from pyafx.formats.registry import codec_for_path

    if scene.path is not None:
        try:
            return codec_for_path(scene.path).name
        except FormatError:
            pass
    return scene.format


def _floats(arr) -> list[float]:
    """float32 values as the short decimals they were written as (0.9875, not 0.98750001)."""
    return [float(t) for t in format_floats(np.asarray(arr, np.float32))]


def _mode_name(code: int) -> str:
    rgb, alpha = split_mode(code)
    def n(c):
        return MODE_NAMES[c] if 0 <= c < len(MODE_NAMES) else f"<invalid {c}>"
    return n(rgb) if rgb == alpha else f"{n(rgb)} / {n(alpha)}"


def _describe_builtin(node: Node, scene: Scene) -> dict:
    t = node.decl.name
    if t == "MorphShape":
        base = node.get("baseShape")
        geo = base.get("geometry") if base is not None and "geometry" in base.decl.fields else None
        coord = geo.get("coord") if geo is not None and "coord" in geo.decl.fields else None
        return {"morphID": node.get("morphID"), "targets": len(node.get("targetShapes")),
                "weights": _floats(node.get("weights")),
                "geometry": geo.decl.name if geo is not None else None,
                "points": len(coord.get("point")) if coord is not None else 0}
    if t == "DepthImageV2":
        tex = node.get("diTexture")
        return {"projection": "orthographic" if node.get("orthographic") else "perspective",
                "position": _floats(node.get("position")),
                "orientation": _floats(node.get("orientation")),
                "fieldOfView": _floats(node.get("fieldOfView")),
                "near": node.get("nearPlane"), "far": node.get("farPlane"),
                "splatMinMax": _floats(node.get("splatMinMax")),
                "diTexture": tex.decl.name if tex is not None else None}
    if t == "PointTextureV2":
        return {"width": node.get("width"), "height": node.get("height"),
                "depthNbBits": node.get("depthNbBits"),
                "depth_values": int(len(node.get("depth")) - node.get("width") * node.get("height")),
                "colors": len(node.get("color")),
                "normals": node.get("normal") is not None,
                "splats": len(node.get("splatU")) > 0}
    if t == "SimpleTextureV2":
        return {k: (node.get(k).decl.name if node.get(k) is not None else None)
                for k in ("texture", "depth", "normal", "splatU", "splatV")}
    if t == "MultiTexture":
        return {"textures": len(node.get("texture")),
                "modes": [_mode_name(c) for c in node.get("mode").tolist()],
                "sources": node.get("source").tolist(), "functions": node.get("function").tolist(),
                "transparent": node.get("transparent")}
    return {}


def weight_range(scene: Scene, morph: Node) -> tuple[np.ndarray, np.ndarray]:
    """``(low, high)`` per target: every weight ``morph`` takes — its field, the BIFS
    commands that replace it, the keys of the weight tracks driving it. (LINEAR and
    STEP tracks stay within their keys; CUBICSPLINE's in-between overshoot is not
    counted.)"""
    from pyafx.scene.timeline import tracks

    rows = [np.asarray(morph.get("weights"), np.float64)]
    for b in scene.commands:
        for c in b.commands:
            if c.target is morph and c.field == "weights" and c.value is not None:
                rows.append(np.asarray(c.value, np.float64))
    for bnd in tracks(scene):
        if bnd.target is morph:
            v = np.asarray(bnd.track.values, np.float64)
            rows.extend(v[1::3] if bnd.track.interpolation == "cubicspline" else v)
    n = len(morph.get("targetShapes"))
    rows = [r for r in rows if r.shape == (n,)]
    if not rows:
        return np.zeros(n), np.zeros(n)
    w = np.stack(rows)
    return w.min(axis=0), w.max(axis=0)


def morph_range_points(scene: Scene, morph: Node, matrix: np.ndarray) -> np.ndarray | None:
    """World points bounding ``morph`` over :func:`weight_range`: per vertex and axis the
    extremes of ``B + Σ wᵢ·Dᵢ``, which is linear in each weight, so they lie at the
    weights' ends (None when its geometry has no Coordinate).

    Read from the compiled model's deltas in numpy: no kernel runs, so ``pyafx info``
    does not import numba (issue 25)."""
    from pyafx.base.errors import PyafxError
    from pyafx.base.geometry import apply
    from pyafx.morph import compile_morph

    try:
        model = compile_morph(morph)             # validates; deltas in numpy
    except PyafxError:
        return None                             # an invalid morph: validate says why
    geo = model.base_shape.get("geometry")
    coord = geo.get("coord") if geo is not None and "coord" in geo.decl.fields else None
    if coord is None:
        return None
    base = apply(matrix, coord.get("point"))
    ch = next((c for c in model.channels
               if c.field == "point" and model.base_nodes[c.node_index] is coord), None)
    lo, hi = base.copy(), base.copy()
    if ch is None or not len(base):
        return np.concatenate([lo, hi])
    lo_w, hi_w = weight_range(scene, morph)
    linear = np.asarray(matrix, np.float64)[:3, :3]
    n = len(base)
    for row, ti in enumerate(ch.dense_targets):   # world delta = linear part · Dᵢ
        d = ch.dense[row].reshape(n, 3).astype(np.float64) @ linear.T
        lo += np.minimum(lo_w[ti] * d, hi_w[ti] * d)
        hi += np.maximum(lo_w[ti] * d, hi_w[ti] * d)
    if ch.sp_rows.size:
        erow = np.repeat(ch.sp_rows, np.diff(ch.sp_ptr))
        d = ch.sp_vals.astype(np.float64) @ linear.T
        wl, wh = lo_w[ch.sp_target][:, None], hi_w[ch.sp_target][:, None]
        np.add.at(lo, erow, np.minimum(wl * d, wh * d))
        np.add.at(hi, erow, np.maximum(wl * d, wh * d))
    return np.concatenate([lo, hi])


def dibr_frustum_points(scene: Scene, warnings_: list[str]) -> np.ndarray | None:
    """World corners of every DepthImageV2's view volume (near to far plane, the
    image's edges): a box that holds every sample the scene's DIBR can decode, found
    without reading a depth image (issue 25: ``info`` decodes nothing, loads no
    kernel). None without DepthImageV2; a view whose camera fields are invalid
    counts by its viewpoint, with a warning (``validate`` says more)."""
    from pyafx.base.errors import PyafxError
    from pyafx.base.geometry import apply
    from pyafx.dibr.camera import DepthCamera
    from pyafx.scene.traverse import walk_transformed

    pts, seen = [], False
    for node, m, _ in walk_transformed(scene.roots):
        if node.decl.name != "DepthImageV2":
            continue
        seen = True
        try:
            local = DepthCamera.from_node(node, 1, 1, 255, node.label()).frustum_corners()
        except PyafxError as e:
            warnings_.append(f"bounds use the viewpoint of {node.label()} only: {e}")
            local = np.asarray(node.get("position"), np.float64)[None]
        pts.append(apply(m, local))
    return np.concatenate(pts) if seen else None


def _unknown(scene: Scene, nodes: list) -> dict:
    """What was read liberally: unknown node types and ``Type.field`` names with their
    counts, and the ROUTEs kept unrun."""
    types = Counter(n.decl.name for n in nodes if n.decl.unknown)
    fields = Counter(f"{n.decl.name}.{fd.name}" for n in nodes if not n.decl.unknown
                     for fd in n.decl.unknown_fields() if fd.name in n.values)
    routes = [f"{a if isinstance(a, str) else a.label()}.{r.from_field} TO "
              f"{b if isinstance(b, str) else b.label()}.{r.to_field}"
              for r in scene.kept_routes for a, b in [(r.from_node, r.to_node)]]
    return {"nodes": dict(sorted(types.items())), "fields": dict(sorted(fields.items())), "routes": routes}


def summarize(scene: Scene) -> dict:
    """A JSON-ready summary of ``scene``.

    Examples
    --------
    >>> import pyafx
    >>> s = pyafx.loads('#VRML V2.0 utf8\\nDEF B Shape { geometry Box { } }')
    >>> d = summarize(s); d["nodes"], d["defs"], d["bounds"]
    ({'Box': 1, 'Shape': 1}, ['B'], ([-1.0, -1.0, -1.0], [1.0, 1.0, 1.0]))
    """
    from pyafx.cli.commands.animations import animations, file_contents

    nodes = list(scene.nodes())
    warnings_ = list(scene.warnings)
    counts, routes = file_contents(scene)     # with the nodes reading made into weight tracks
    afx = []
    for n in nodes:
        if n.decl.name in AFX_NODES:
            d = {"type": n.decl.name, "def": n.def_name}
            if n.location is not None and n.location.line is not None:
                d["line"] = n.location.line
            d.update(_describe_builtin(n, scene))
            if n.decl.name == "DepthImageV2":
                from pyafx.dibr import describe_depth_image  # numba: only for DIBR scenes

                d.update(describe_depth_image(n, scene))
            afx.append(d)
    return {
        "file": str(scene.path) if scene.path else None,
        "format": file_format(scene),
        "nodes": dict(sorted(counts.items())),
        "total_nodes": sum(counts.values()),
        "defs": sorted(n.def_name for n in nodes if n.def_name),
        "routes": routes,
        "animations": animations(scene),
        "commands": sum(len(b.commands) for b in scene.commands),
        "command_times_ms": [b.time_ms for b in scene.commands],
        "bounds": scene_bounds(scene, morph_points=lambda n, m: morph_range_points(scene, n, m),
                               dibr_points=dibr_frustum_points(scene, warnings_)),
        "afx": afx,
        "unknown": _unknown(scene, nodes),
        "warnings": warnings_,
        "container": scene.container,
    }
