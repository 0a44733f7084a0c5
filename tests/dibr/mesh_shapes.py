"""Generated mesh scenes for the DIBR authoring tests and tools/dibr_quality.py.

Each function returns a Scene with one ``DEF NAME Shape`` of an IndexedFaceSet, built
here from closed-form surfaces (no pyafx geometry code): a sphere and a torus with
per-vertex colours (unlit: no Material), the torus also with the hard checker of
tools/make_examples.py, a textured box (Material + ImageTexture: lit), and a block
with a square well (a cavity six box views cannot see into).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pyafx.scene.node import Node
from pyafx.scene.scene import Scene


def smooth_colour(p: np.ndarray) -> np.ndarray:
    """A smooth colour field (…, 3) in [0, 1] (the one of tests/render/boxtexture.py)."""
    return np.clip(0.5 + 0.45 * np.stack([np.sin(3 * p[..., 0]), np.sin(3 * p[..., 1] + 1),
                                          np.cos(3 * p[..., 2])], -1), 0, 1)


def checker_colour(p: np.ndarray) -> np.ndarray:
    """tools/make_examples.py's torus checker (hard edges), (…, 3)."""
    k = (np.floor(p[..., 0] * 5) + np.floor(p[..., 1] * 5) + np.floor(p[..., 2] * 5)) % 2
    return np.where(k[..., None] > 0, [0.95, 0.75, 0.2], [0.15, 0.35, 0.8])


def _grid_faces(nu: int, nv: int, wrap_u: bool, wrap_v: bool) -> np.ndarray:
    """Quads (as two CCW triangles) of an nu × nv vertex grid, wrapped where asked."""
    cu = nu if wrap_u else nu - 1
    cv = nv if wrap_v else nv - 1
    i, j = np.meshgrid(np.arange(cu), np.arange(cv), indexing="ij")
    a = i * nv + j
    b = ((i + 1) % nu) * nv + j
    c = ((i + 1) % nu) * nv + (j + 1) % nv
    d = i * nv + (j + 1) % nv
    return np.stack([np.stack([a, b, c], -1), np.stack([a, c, d], -1)], -2).reshape(-1, 3)


def _shape(name: str, points: np.ndarray, tris: np.ndarray, colours=None, *, lit=False,
           texture=None, texcoords=None, normals=None) -> Node:
    idx = np.concatenate([tris, -np.ones((len(tris), 1), int)], 1).ravel()
    geo = dict(coord=Node("Coordinate", point=points.astype(np.float32)), coordIndex=idx, solid=True)
    if colours is not None:
        geo["color"] = Node("Color", color=colours.astype(np.float32))
    if normals is not None:
        geo["normal"] = Node("Normal", vector=normals.astype(np.float32))
    if texcoords is not None:
        geo["texCoord"] = Node("TextureCoordinate", point=texcoords.astype(np.float32))
    app = {}
    if lit:
        app["material"] = Node("Material")
    if texture is not None:
        app["texture"] = texture
    return Node("Shape", def_name=name, appearance=Node("Appearance", **app) if app else None,
                geometry=Node("IndexedFaceSet", **geo))


def sphere(n_u: int = 256, n_v: int = 128, colour=smooth_colour) -> Scene:
    """Unit sphere, vertex-coloured, unlit."""
    u = np.linspace(0, 2 * np.pi, n_u, endpoint=False)
    v = np.linspace(0, np.pi, n_v)
    U, V = np.meshgrid(u, v, indexing="ij")
    p = np.stack([np.sin(V) * np.sin(U), np.cos(V), np.sin(V) * np.cos(U)], -1).reshape(-1, 3)
    tris = _grid_faces(n_u, n_v, True, False)
    tris = tris[(tris[:, 0] != tris[:, 1]) & (tris[:, 1] != tris[:, 2])]
    # CCW seen from outside: (u, v) grid with v downward from the north pole
    tris = tris[:, ::-1]
    return Scene(roots=[_shape("SPHERE", p, tris, colour(p), normals=p)], format="bt")


def torus(n_u: int = 720, n_v: int = 360, R: float = 0.8, r: float = 0.35,
          colour=checker_colour, lit: bool = False) -> Scene:
    """Torus around Y (the analytic one of tests/render/boxtexture.py), vertex-coloured."""
    u = np.linspace(0, 2 * np.pi, n_u, endpoint=False)
    v = np.linspace(0, 2 * np.pi, n_v, endpoint=False)
    U, V = np.meshgrid(u, v, indexing="ij")
    rho = R + r * np.cos(V)
    p = np.stack([rho * np.sin(U), r * np.sin(V), rho * np.cos(U)], -1).reshape(-1, 3)
    n = np.stack([np.cos(V) * np.sin(U), np.sin(V), np.cos(V) * np.cos(U)], -1).reshape(-1, 3)
    tris = _grid_faces(n_u, n_v, True, True)
    return Scene(roots=[_shape("TORUS", p, tris, colour(p), normals=n, lit=lit)], format="bt")


def textured_box(folder: Path, n_px: int = 64) -> Scene:
    """A 2 × 1.4 × 1 box, lit (Material), with a smooth RGB ImageTexture on every face."""
    from pyafx.media.images import save_image

    s = (np.arange(n_px) + 0.5) / n_px
    S, T = np.meshgrid(s, s)
    img = np.stack([0.5 + 0.4 * np.sin(2 * np.pi * S), 0.5 + 0.4 * np.cos(3 * np.pi * T),
                    0.5 + 0.3 * np.sin(2 * np.pi * (S + T))], -1)
    folder.mkdir(parents=True, exist_ok=True)
    save_image(folder / "box_texture.png", (img * 255 + 0.5).astype(np.uint8))
    hx, hy, hz = 1.0, 0.7, 0.5
    corners = np.array([[x, y, z] for x in (-hx, hx) for y in (-hy, hy) for z in (-hz, hz)])
    # faces as corner index quads, counter-clockwise seen from outside
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    pts, tris, tcs = [], [], []
    for q in quads:
        base = len(pts)
        pts.extend(corners[list(q)])
        tcs.extend([[0, 0], [1, 0], [1, 1], [0, 1]])
        tris.extend([[base, base + 1, base + 2], [base, base + 2, base + 3]])
    tex = Node("ImageTexture", url=["box_texture.png"])
    shape = _shape("BOX", np.array(pts, float), np.array(tris), lit=True, texture=tex,
                   texcoords=np.array(tcs, float))
    shape.geometry.texCoordIndex = np.concatenate([np.array(tris), -np.ones((len(tris), 1), int)], 1).ravel()
    return Scene(roots=[shape], format="bt", path=folder / "box.bt")


def cavity_block(n: int = 48) -> Scene:
    """A 2 × 1.6 × 2 block with a 1 × 1.2 × 1 square well open at the top (+Y),
    vertex-coloured with the smooth field, unlit; every face subdivided n × n."""
    H, h, W, w = 0.8, 0.4, 1.0, 0.5          # half height / well floor y; half widths
    pts, tris = [], []

    def quad(o, a, b):
        """Subdivided quad o + s·a + t·b, s, t in [0, 1], CCW seen from the a × b side."""
        o, a, b = (np.asarray(x, float) for x in (o, a, b))
        s = np.linspace(0, 1, n + 1)
        S, T = np.meshgrid(s, s, indexing="ij")
        grid = o + S[..., None] * a + T[..., None] * b
        base = len(pts)
        pts.extend(grid.reshape(-1, 3))
        f = _grid_faces(n + 1, n + 1, False, False) + base
        tris.extend(f)

    # outer box: bottom, four sides (outward), top ring around the well
    quad((-W, -H, -W), (2 * W, 0, 0), (0, 0, 2 * W))          # bottom, facing -Y
    quad((-W, -H, W), (2 * W, 0, 0), (0, 2 * H, 0))           # +Z
    quad((W, -H, -W), (-2 * W, 0, 0), (0, 2 * H, 0))          # -Z
    quad((W, -H, W), (0, 0, -2 * W), (0, 2 * H, 0))           # +X
    quad((-W, -H, -W), (0, 0, 2 * W), (0, 2 * H, 0))          # -X
    for o, a, b in [((-W, H, W), (2 * W, 0, 0), (0, 0, -(W - w))),        # top ring, +Y
                    ((-W, H, -w), (2 * W, 0, 0), (0, 0, -(W - w))),
                    ((-W, H, w), (W - w, 0, 0), (0, 0, -2 * w)),
                    ((w, H, w), (W - w, 0, 0), (0, 0, -2 * w))]:
        quad(o, a, b)
    # the well: floor (+Y) and four inner walls facing inwards
    quad((-w, -h, w), (2 * w, 0, 0), (0, 0, -2 * w))
    quad((-w, -h, -w), (2 * w, 0, 0), (0, H + h, 0))          # wall at z = -w, facing +Z
    quad((w, -h, w), (-2 * w, 0, 0), (0, H + h, 0))           # wall at z = +w, facing -Z
    quad((-w, -h, w), (0, 0, -2 * w), (0, H + h, 0))          # wall at x = -w, facing +X
    quad((w, -h, -w), (0, 0, 2 * w), (0, H + h, 0))           # wall at x = +w, facing -X
    p = np.array(pts)
    t = np.array(tris)
    return Scene(roots=[_shape("CAVITY", p, t, smooth_colour(p))], format="bt")
