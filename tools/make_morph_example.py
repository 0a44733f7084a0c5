"""Generate pyafx/examples/morph_blob.glb: a smooth sphere morphing through a weight track.

Run from the repository root: ``python tools/make_morph_example.py``. The output is
deterministic. The file is written with plain json/struct (not pyafx's writer), so
reading it exercises pyafx's glTF import independently.

The mesh is a UV sphere (48 × 24 quads) with two morph targets, both with NORMAL
deltas: "flower" (r = 1 + 0.3·cos 6φ·sin⁴θ, six petals around the equator) and
"box" (a rounded cube, |x|⁴ + |y|⁴ + |z|⁴ = 1). A LINEAR animation visits
sphere → flower → box → sphere in 3 s, so every in-between shape appears.
"""

from __future__ import annotations

import json
import struct
from pathlib import Path

import numpy as np

OUT = Path(__file__).resolve().parent.parent / "pyafx" / "examples" / "morph_blob.glb"
N_LON, N_LAT = 48, 24


def sphere_grid() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unit-sphere directions ``(V, 3)``, polar angle θ and azimuth φ ``(V,)``, triangles ``(T, 3)``."""
    theta = np.linspace(0.0, np.pi, N_LAT + 1)
    phi = np.linspace(0.0, 2 * np.pi, N_LON + 1)
    T, P = np.meshgrid(theta, phi, indexing="ij")
    d = np.stack([np.sin(T) * np.sin(P), np.cos(T), np.sin(T) * np.cos(P)], -1).reshape(-1, 3)
    idx = np.arange((N_LAT + 1) * (N_LON + 1)).reshape(N_LAT + 1, N_LON + 1)
    a, b, c, e = idx[:-1, :-1], idx[1:, :-1], idx[1:, 1:], idx[:-1, 1:]
    tris = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, e], -1).reshape(-1, 3)])
    # drop the degenerate triangles at the poles
    pts = d
    area = np.linalg.norm(np.cross(pts[tris[:, 1]] - pts[tris[:, 0]], pts[tris[:, 2]] - pts[tris[:, 0]]), axis=1)
    return d, T.ravel(), P.ravel(), tris[area > 1e-9]


def smooth_normals(pts: np.ndarray, tris: np.ndarray) -> np.ndarray:
    """Area-weighted vertex normals, shared across the seam (vertices at one position agree)."""
    key = np.unique(np.round(pts, 6), axis=0, return_inverse=True)[1].ravel()
    fn = np.cross(pts[tris[:, 1]] - pts[tris[:, 0]], pts[tris[:, 2]] - pts[tris[:, 0]])
    acc = np.zeros((key.max() + 1, 3))
    for k in range(3):
        np.add.at(acc, key[tris[:, k]], fn)
    n = acc[key]
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def shapes():
    d, theta, phi, tris = sphere_grid()
    base = d.copy()
    flower = d * (1 + 0.3 * np.cos(6 * phi) * np.sin(theta) ** 4)[:, None]
    box = d / (np.sum(d ** 4, axis=1) ** 0.25)[:, None]
    return [base, flower, box], tris


def main() -> None:
    (base, *targets), tris = shapes()
    # counter-clockwise seen from outside (glTF front faces)
    c = np.cross(base[tris[:, 1]] - base[tris[:, 0]], base[tris[:, 2]] - base[tris[:, 0]])
    if np.mean(np.einsum("ij,ij->i", c, base[tris[:, 0]])) < 0:
        tris = tris[:, [0, 2, 1]]
    nb = smooth_normals(base, tris)
    blob = bytearray()
    views, accessors = [], []

    def add(arr: np.ndarray, ctype: int, typ: str, minmax: bool = False, target: int | None = None) -> int:
        data = np.ascontiguousarray(arr).tobytes()
        while len(blob) % 4:
            blob.append(0)
        bv = {"buffer": 0, "byteOffset": len(blob), "byteLength": len(data)}
        if target:
            bv["target"] = target
        views.append(bv)
        blob.extend(data)
        acc = {"bufferView": len(views) - 1, "componentType": ctype, "count": len(arr), "type": typ}
        if minmax:
            acc["min"] = [float(v) for v in np.min(arr, 0)]
            acc["max"] = [float(v) for v in np.max(arr, 0)]
        accessors.append(acc)
        return len(accessors) - 1

    f32 = lambda a: np.asarray(a, "<f4")
    attrs = {"POSITION": add(f32(base), 5126, "VEC3", True, 34962),
             "NORMAL": add(f32(nb), 5126, "VEC3", target=34962)}
    tgts = []
    for t in targets:
        nt = smooth_normals(t, tris)
        tgts.append({"POSITION": add(f32(t - base), 5126, "VEC3", True, 34962),
                     "NORMAL": add(f32(nt - nb), 5126, "VEC3", target=34962)})
    indices = add(np.asarray(tris.ravel(), "<u2"), 5123, "SCALAR", target=34963)
    times = f32([0.0, 1.0, 2.0, 3.0])
    weights = f32([[0, 0], [1, 0], [0, 1], [0, 0]]).ravel()
    t_acc = add(times[:, None], 5126, "SCALAR", True)
    w_acc = add(weights[:, None], 5126, "SCALAR")
    doc = {
        "asset": {"version": "2.0", "generator": "pyafx tools/make_morph_example.py"},
        "scene": 0, "scenes": [{"nodes": [0]}],
        "nodes": [{"name": "Blob", "mesh": 0, "rotation": [0.0, float(np.sin(0.3)), 0.0, float(np.cos(0.3))]}],
        "materials": [{"name": "clay", "pbrMetallicRoughness": {
            "baseColorFactor": [0.86, 0.42, 0.18, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.6}}],
        "meshes": [{"name": "BLOB", "weights": [0.0, 0.0], "extras": {"targetNames": ["FLOWER", "BOX"]},
                    "primitives": [{"attributes": attrs, "indices": indices, "material": 0,
                                    "targets": tgts}]}],
        "animations": [{"name": "sphere-flower-box", "samplers": [
            {"input": t_acc, "output": w_acc, "interpolation": "LINEAR"}],
            "channels": [{"sampler": 0, "target": {"node": 0, "path": "weights"}}]}],
        "accessors": accessors, "bufferViews": views, "buffers": [{"byteLength": len(blob)}],
    }
    while len(blob) % 4:
        blob.append(0)
    js = json.dumps(doc, separators=(",", ":")).encode()
    js += b" " * (-len(js) % 4)
    body = struct.pack("<II", len(js), 0x4E4F534A) + js + struct.pack("<II", len(blob), 0x004E4942) + bytes(blob)
    OUT.write_bytes(struct.pack("<III", 0x46546C67, 2, 12 + len(body)) + body)
    print(f"wrote {OUT} ({OUT.stat().st_size} bytes, {len(base)} vertices, {len(tris)} triangles)")


if __name__ == "__main__":
    main()
