"""Independent computations for rendering tests: morph formula, geometry extents, silhouettes.

Nothing here calls the renderer's tessellation or morph evaluation: points come
straight from the node arrays (or a glTF file's accessors), so the tests compare
what is drawn with an answer computed another way.
"""

from __future__ import annotations

import base64
import json
from pathlib import Path

import numpy as np

from pyafx.scene.traverse import walk_transformed

#: Geometry nodes whose vertices are a ``coord`` Coordinate node's ``point``.
COORD_GEOMETRY = ("IndexedFaceSet", "IndexedLineSet", "PointSet", "IndexedQuadSet")


def morph(base: np.ndarray, targets: list[np.ndarray], weights) -> np.ndarray:
    """SPEC.md ADM1-1: ``M = B + Σᵢ (Tᵢ − B)·wᵢ``, written out as a loop on purpose."""
    out = np.array(base, np.float64)
    for t, w in zip(targets, weights):
        out += (np.asarray(t, np.float64) - base) * float(w)
    return out


def _coord(shape) -> np.ndarray | None:
    g = shape.get("geometry") if shape is not None else None
    if g is None or g.type_name not in COORD_GEOMETRY or g.get("coord") is None:
        return None
    return np.asarray(g.get("coord").get("point"), np.float64).reshape(-1, 3)


def morph_points(ms) -> np.ndarray:
    """World-independent vertices of a MorphShape at its current ``weights``, from the raw arrays."""
    base = _coord(ms.get("baseShape"))
    targets = [_coord(t) for t in ms.get("targetShapes")]
    return morph(base, [base if t is None else t for t in targets], ms.get("weights"))


def _primitive_corners(g) -> np.ndarray | None:
    """Corners of a box that contains a VRML primitive (object space)."""
    t = g.type_name
    if t == "Box":
        h = np.asarray(g.get("size"), np.float64) / 2
    elif t == "Sphere":
        h = np.full(3, float(g.get("radius")))
    elif t in ("Cone", "Cylinder"):
        r = float(g.get("bottomRadius") if t == "Cone" else g.get("radius"))
        h = np.array([r, float(g.get("height")) / 2, r])
    elif t == "Text":
        # the layout itself is tested against the font's metrics in test_common_nodes
        from pyafx.shapes.text import text_mesh

        return text_mesh(g).positions.astype(np.float64)
    else:
        return None
    return np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * h


def world_points(scene) -> np.ndarray:
    """World-space points whose projection bounds everything drawable (meshes, lines, points)."""
    out = []
    for node, m, _ in walk_transformed(scene.roots):
        if node.type_name == "MorphShape":
            p = morph_points(node)
        elif node.type_name == "Shape":
            p = _coord(node)
            if p is None and node.get("geometry") is not None:
                p = _primitive_corners(node.get("geometry"))
        else:
            continue
        if p is not None and len(p):
            out.append(p @ m[:3, :3].T + m[:3, 3])
    return np.concatenate(out) if out else np.zeros((0, 3))


def projected_box(camera, points) -> tuple[float, float, float, float]:
    """``(x0, y0, x1, y1)`` pixel bounds of the projected points, clipped to the image."""
    xy = camera.project(points)[:, :2]
    xy = xy[np.isfinite(xy).all(axis=1)]
    x0, y0 = np.clip(xy.min(axis=0), 0, [camera.width_px, camera.height_px])
    x1, y1 = np.clip(xy.max(axis=0), 0, [camera.width_px, camera.height_px])
    return float(x0), float(y0), float(x1), float(y1)


def drawn_box(mask: np.ndarray) -> tuple[int, int, int, int]:
    """``(x0, y0, x1, y1)`` of the drawn pixels (x1, y1 exclusive, like pixel edges)."""
    ys, xs = np.nonzero(mask)
    return int(xs.min()), int(ys.min()), int(xs.max()) + 1, int(ys.max()) + 1


def polygon_area(xy: np.ndarray) -> float:
    """Shoelace area of a simple polygon."""
    x, y = xy[:, 0], xy[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


# ------------------------------------------------------------------- glTF
_COMPONENTS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}
_DTYPES = {5126: np.float32, 5125: np.uint32, 5123: np.uint16, 5121: np.uint8}


class TinyGltf:
    """Just enough of glTF 2.0 to read float / index accessors (tightly packed or strided)."""

    def __init__(self, path: Path):
        path = Path(path)
        self.doc = json.loads(path.read_text())
        self.buffers = []
        for b in self.doc["buffers"]:
            uri = b["uri"]
            if uri.startswith("data:"):
                self.buffers.append(base64.b64decode(uri.split(",", 1)[1]))
            else:
                self.buffers.append((path.parent / uri).read_bytes())

    def accessor(self, i: int) -> np.ndarray:
        a = self.doc["accessors"][i]
        bv = self.doc["bufferViews"][a["bufferView"]]
        dt = np.dtype(_DTYPES[a["componentType"]])
        nc = _COMPONENTS[a["type"]]
        start = bv.get("byteOffset", 0) + a.get("byteOffset", 0)
        stride = bv.get("byteStride", dt.itemsize * nc)
        raw = np.frombuffer(self.buffers[bv["buffer"]], np.uint8)
        rows = [raw[start + k * stride: start + k * stride + dt.itemsize * nc].view(dt)
                for k in range(a["count"])]
        return np.array(rows).reshape(a["count"], nc) if nc > 1 else np.array(rows).reshape(-1)

    def linear_weights(self, animation: int, t: float) -> np.ndarray:
        """The weights a LINEAR ``weights`` channel prescribes at time ``t`` (clamped ends)."""
        s = self.doc["animations"][animation]["samplers"][0]
        times = self.accessor(s["input"]).astype(np.float64)
        vals = self.accessor(s["output"]).astype(np.float64).reshape(len(times), -1)
        return np.array([np.interp(t, times, vals[:, j]) for j in range(vals.shape[1])])


def quaternion_matrix(q) -> np.ndarray:
    """glTF ``(x, y, z, w)`` unit quaternion → 3×3 rotation matrix."""
    x, y, z, w = (float(v) for v in q)
    n = np.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
