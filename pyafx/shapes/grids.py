"""ElevationGrid and Extrusion (VRML97 §6.18, §6.20) as IndexedFaceSets.

Both are regular grids of quads, so each builds the equivalent IndexedFaceSet
(points, coordIndex, explicit texture coordinates, the node's colour and normal
nodes) and lets :mod:`.tessellate` do the rest: triangulation, creaseAngle
normals, per-face / per-vertex attributes, ``ccw`` and ``solid`` behave exactly as
for a hand-written IndexedFaceSet.
"""

from __future__ import annotations

import numpy as np

from pyafx.base.errors import ValidationError
from pyafx.base.geometry import rotation_matrix
from pyafx.scene.node import Node


def elevation_grid_ifs(node: Node) -> Node:
    """The IndexedFaceSet equal to an ElevationGrid.

    Vertex (i, j) is at ``(i·xSpacing, height[i + j·xDimension], j·zSpacing)``;
    texture coordinates run 0..1 along x (s) and z (t).

    Examples
    --------
    >>> g = Node("ElevationGrid", xDimension=3, zDimension=2, xSpacing=0.5, zSpacing=2,
    ...          height=[0, 1, 0, 0, 1, 0])
    >>> f = elevation_grid_ifs(g)
    >>> f.get("coord").get("point").max(axis=0).tolist(), len(f.get("coordIndex")) // 5
    ([1.0, 1.0, 2.0], 2)
    """
    nx, nz = int(node.get("xDimension")), int(node.get("zDimension"))
    h = np.asarray(node.get("height"), np.float64)
    if nx < 0 or nz < 0:
        raise ValidationError(f"ElevationGrid.xDimension/zDimension must not be negative, got {nx}, {nz}")
    if len(h) < nx * nz:
        raise ValidationError(f"ElevationGrid.height has {len(h)} values, xDimension×zDimension = {nx * nz} "
                              "are needed")
    dx, dz = float(node.get("xSpacing")), float(node.get("zSpacing"))
    j, i = np.mgrid[0:nz, 0:nx]
    pts = np.stack([i * dx, h[: nx * nz].reshape(nz, nx), j * dz], axis=-1).reshape(-1, 3)
    tc = np.stack([i / max(nx - 1, 1), j / max(nz - 1, 1)], axis=-1).reshape(-1, 2)
    # grid rows are z (j), columns x (i): quad corners (i,j) (i,j+1) ... face +Y when ccw
    ci = _grid_quads_xz(nx, nz) if nx > 1 and nz > 1 else np.zeros(0, np.int64)
    tex = node.get("texCoord")
    return Node("IndexedFaceSet", coord=Node("Coordinate", point=pts.astype(np.float32)), coordIndex=ci,
                texCoord=tex if tex is not None else Node("TextureCoordinate", point=tc.astype(np.float32)),
                color=node.get("color"), normal=node.get("normal"),
                colorPerVertex=node.get("colorPerVertex"), normalPerVertex=node.get("normalPerVertex"),
                ccw=node.get("ccw"), solid=node.get("solid"), creaseAngle=node.get("creaseAngle"),
                convex=True)


def _grid_quads_xz(nx: int, nz: int) -> np.ndarray:
    """Quads of the x-by-z grid, wound so the +Y side is the front (VRML97 §6.18)."""
    j, i = np.mgrid[0:nz - 1, 0:nx - 1]
    a = j * nx + i
    q = np.stack([a, a + nx, a + nx + 1, a + 1, -np.ones_like(a)], axis=-1)
    return q.reshape(-1).astype(np.int64)


def _spine_frames(spine: np.ndarray) -> np.ndarray:
    """The spine-aligned cross-section plane axes (X, Y, Z) per spine point, VRML97 §6.18.1.

    Returns ``(n, 3, 3)``: columns X, Y, Z.
    """
    n = len(spine)
    closed = n > 2 and np.allclose(spine[0], spine[-1])
    ys = np.zeros((n, 3))
    zs = np.zeros((n, 3))
    for k in range(n):
        if closed and k in (0, n - 1):
            prev, nxt = spine[-2], spine[1]
        else:
            prev = spine[max(k - 1, 0)]
            nxt = spine[min(k + 1, n - 1)]
        y = nxt - prev
        ys[k] = y / np.linalg.norm(y) if np.linalg.norm(y) > 1e-12 else np.nan
        if closed and k in (0, n - 1):
            z = np.cross(spine[1] - spine[0], spine[-2] - spine[0])
        elif 0 < k < n - 1:
            z = np.cross(spine[k + 1] - spine[k], spine[k - 1] - spine[k])
        else:
            z = np.full(3, np.nan)      # open ends: taken from the neighbour below
        zs[k] = z / np.linalg.norm(z) if np.linalg.norm(z) > 1e-12 else np.nan
    # Y: undefined (coincident points) → the nearest defined one; all undefined → +Y
    ok = ~np.isnan(ys[:, 0])
    if not ok.any():
        ys[:] = (0.0, 1.0, 0.0)
    else:
        idx = np.where(ok)[0]
        for k in range(n):
            if not ok[k]:
                ys[k] = ys[idx[np.argmin(abs(idx - k))]]
    zok = ~np.isnan(zs[:, 0])
    if not zok.any():
        # collinear spine: the rotation taking +Y to the spine direction, applied to +Z
        y = ys[0]
        axis = np.cross([0.0, 1.0, 0.0], y)
        s, c = np.linalg.norm(axis), y[1]
        r = rotation_matrix((*axis / s, np.arctan2(s, c))) if s > 1e-12 else (
            np.eye(3) if c > 0 else rotation_matrix((1.0, 0.0, 0.0, np.pi)))
        zs[:] = r @ np.array([0.0, 0.0, 1.0])
    else:
        first = np.where(zok)[0][0]
        for k in range(n):
            if not zok[k]:
                zs[k] = zs[k - 1] if k > 0 and zok[k - 1] or k > first else zs[first]
                zok[k] = True
        for k in range(1, n):            # keep Z on one side (§6.18.1: flip if it turns over)
            if zs[k] @ zs[k - 1] < 0:
                zs[k] = -zs[k]
    xs = np.cross(ys, zs)
    return np.stack([xs, ys, zs], axis=-1)


def extrusion_ifs(node: Node) -> Node:
    """The IndexedFaceSet equal to an Extrusion (sides, then begin and end caps).

    Each cross-section point (x, z) is scaled by ``scale[k]``, rotated by
    ``orientation[k]`` and placed in the spine-aligned plane at ``spine[k]``.
    Texture coordinates: s along the cross-section, t along the spine (both by
    length, 0..1); caps map the cross-section's bounding square to 0..1.

    Examples
    --------
    >>> f = extrusion_ifs(Node("Extrusion"))        # the default: a 2 × 1 × 2 box
    >>> p = f.get("coord").get("point")
    >>> p.min(axis=0).tolist(), p.max(axis=0).tolist()
    ([-1.0, 0.0, -1.0], [1.0, 1.0, 1.0])
    """
    cs = np.asarray(node.get("crossSection"), np.float64).reshape(-1, 2)
    spine = np.asarray(node.get("spine"), np.float64).reshape(-1, 3)
    if len(cs) < 2 or len(spine) < 2:
        return Node("IndexedFaceSet")
    n, m = len(spine), len(cs)
    scale = np.asarray(node.get("scale"), np.float64).reshape(-1, 2)
    orient = np.asarray(node.get("orientation"), np.float64).reshape(-1, 4)
    scale = scale if len(scale) else np.ones((1, 2))
    orient = orient if len(orient) else np.array([[0.0, 0.0, 1.0, 0.0]])
    frames = _spine_frames(spine)
    pts = np.zeros((n, m, 3))
    for k in range(n):
        sc = scale[min(k, len(scale) - 1)]
        o = orient[min(k, len(orient) - 1)]
        local = np.stack([cs[:, 0] * sc[0], np.zeros(m), cs[:, 1] * sc[1]], axis=1)
        local = local @ rotation_matrix(o).T
        pts[k] = spine[k] + local @ frames[k].T
    pts = pts.reshape(-1, 3)
    # sides: rows are spine points, columns cross-section points
    k, j = np.mgrid[0:n - 1, 0:m - 1]
    a = k * m + j
    sides = np.stack([a, a + 1, a + m + 1, a + m, -np.ones_like(a)], axis=-1).reshape(-1)
    seg_cs = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(cs, axis=0), axis=1))])
    seg_sp = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(spine, axis=0), axis=1))])
    s = seg_cs / seg_cs[-1] if seg_cs[-1] > 0 else np.linspace(0, 1, m)
    t = seg_sp / seg_sp[-1] if seg_sp[-1] > 0 else np.linspace(0, 1, n)
    tc = [np.stack(np.broadcast_arrays(s[None, :], t[:, None]), axis=-1).reshape(-1, 2)]
    tci = [sides]
    index = [sides]
    closed_cs = np.allclose(cs[0], cs[-1])
    cap_n = m - 1 if closed_cs else m
    if cap_n >= 3:
        lo, hi = cs[:cap_n].min(axis=0), cs[:cap_n].max(axis=0)
        size = max(float((hi - lo).max()), 1e-30)
        cap_tc = (cs[:cap_n] - lo) / size
        base = len(tc[0])
        tc.append(cap_tc)
        ring = np.arange(cap_n)
        # the cross-section runs counter-clockwise seen from +Y (along the spine): the end
        # cap faces along the spine as given, the begin cap against it (reversed)
        if node.get("beginCap"):
            index.append(np.append(ring[::-1], -1))
            tci.append(np.append(base + ring[::-1], -1))
        if node.get("endCap"):
            index.append(np.append((n - 1) * m + ring, -1))
            tci.append(np.append(base + ring, -1))
    return Node("IndexedFaceSet", coord=Node("Coordinate", point=pts.astype(np.float32)),
                coordIndex=np.concatenate(index), texCoordIndex=np.concatenate(tci),
                texCoord=Node("TextureCoordinate", point=np.concatenate(tc).astype(np.float32)),
                ccw=node.get("ccw"), solid=node.get("solid"), convex=node.get("convex"),
                creaseAngle=node.get("creaseAngle"))
