"""The camera for a scene without a Viewpoint: a three-quarter view that sees its surface.

view3dscene and the three.js editor open a scene with no viewpoint looking at the
centre of its bounds from in front, a little from the side and from above, with
the headlight on. A fixed direction fails on flat models: a plate seen edge-on
from the front shows nothing (issue 27). :func:`choose_direction` therefore scores
a short list of directions, the three-quarter view from above first, by the share
of the surface area whose faces turn towards the eye, and keeps the first one
that sees at least three quarters of what the best one sees (a bumpy plate stays
in three-quarter view rather than flipping to a flat top view). :func:`fit_camera` then moves the eye along
that direction until the bounding box's corners fill the frame.

Occlusion is not modelled: the score is the front-facing area, which is what
decides between an unlit edge-on plate and a lit one.
"""

from __future__ import annotations

import numpy as np

from pyafx.base.geometry import rotation_from_matrix
from pyafx.draw.camera import Camera

__all__ = ["CANDIDATE_DIRECTIONS", "visible_fraction", "choose_direction", "fit_camera", "default_view"]


def _eye_dir(azimuth_deg: float, elevation_deg: float) -> np.ndarray:
    """Unit vector from the centre towards the eye (azimuth from +Z towards +X)."""
    a, e = np.radians(azimuth_deg), np.radians(elevation_deg)
    return np.array([np.sin(a) * np.cos(e), np.sin(e), np.cos(a) * np.cos(e)])


# Centre-to-eye directions in order of preference: the three-quarter view from above
# (front-right, 30° up) first, then its mirrors, then from below, then the axes.
CANDIDATE_DIRECTIONS: tuple[np.ndarray, ...] = tuple(
    [_eye_dir(a, 30.0) for a in (30.0, -30.0, 150.0, -150.0)]
    + [_eye_dir(a, -30.0) for a in (30.0, -30.0, 150.0, -150.0)]
    + [np.array(v, float) for v in ((0, 0, 1), (0, 1, 0), (0, -1, 0), (0, 0, -1), (1, 0, 0), (-1, 0, 0))])

# a face whose normal is this close to perpendicular to the view counts as unseen:
# it is drawn as a sliver, and the headlight leaves it dark
_GRAZING = 0.2
_SHARE_OF_BEST = 0.75   # a later direction wins only when the earlier ones see less than this share
_FILL = 0.9             # the bounds' corners fill 90 % of the shorter image side


def _faces(meshes, surfels):
    """Unit normals, areas and two-sidedness of every face (surfels count as discs)."""
    normals, areas, two_sided = [], [], []
    for m in meshes:
        p = np.asarray(m.positions, np.float64).reshape(-1, 3, 3)
        if not len(p):
            continue
        n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
        a = np.linalg.norm(n, axis=1)
        ok = np.isfinite(a) & (a > 0)
        normals.append(n[ok] / a[ok, None])
        areas.append(a[ok] / 2)
        two_sided.append(np.full(int(ok.sum()), not m.solid))
    for s in surfels:
        if not len(s):
            continue
        u, v = np.asarray(s.axis_u, np.float64), np.asarray(s.axis_v, np.float64)
        n = np.cross(u, v) if s.normals is None else np.asarray(s.normals, np.float64)
        ln = np.linalg.norm(n, axis=1)
        a = np.linalg.norm(np.cross(u, v), axis=1)
        ok = np.isfinite(ln) & (ln > 0) & np.isfinite(a)
        normals.append(n[ok] / ln[ok, None])
        areas.append(np.where(a[ok] > 0, a[ok], 1.0))
        two_sided.append(np.zeros(int(ok.sum()), bool))
    if not normals:
        return np.zeros((0, 3)), np.zeros(0), np.zeros(0, bool)
    return np.concatenate(normals), np.concatenate(areas), np.concatenate(two_sided)


def visible_fraction(meshes, surfels, eye_direction) -> float:
    """Share of the surface area facing an eye far along ``eye_direction``.

    Parameters
    ----------
    meshes : list of TriangleMesh
    surfels : list of Surfels
    eye_direction : (3,) array_like
        From the scene towards the eye.

    Returns
    -------
    float
        In [0, 1]; 0 when there is no surface.

    Examples
    --------
    >>> import numpy as np
    >>> from pyafx.drawables import TriangleMesh
    >>> floor = TriangleMesh(positions=np.array([[0, 0, 0], [1, 0, 0], [0, 0, -1]], np.float32))
    >>> visible_fraction([floor], [], (0, 1, 0)), visible_fraction([floor], [], (0, 0, 1))
    (1.0, 0.0)
    """
    n, a, two = _faces(meshes, surfels)
    if not a.sum() > 0:
        return 0.0
    d = np.asarray(eye_direction, np.float64)
    c = n @ (d / np.linalg.norm(d))
    c = np.where(two, np.abs(c), c)
    return float(a[c > _GRAZING].sum() / a.sum())


def choose_direction(meshes, surfels) -> np.ndarray:
    """The centre-to-eye direction a scene without a Viewpoint is framed from.

    The first of :data:`CANDIDATE_DIRECTIONS` whose :func:`visible_fraction` is
    sees at least 3/4 of the area the best one sees.

    Examples
    --------
    >>> import numpy as np
    >>> from pyafx.drawables import TriangleMesh
    >>> ceiling = TriangleMesh(positions=np.array([[0, 0, 0], [0, 0, -1], [1, 0, 0]], np.float32))
    >>> bool(choose_direction([ceiling], [])[1] < 0)     # seen from below
    True
    """
    scores = [visible_fraction(meshes, surfels, d) for d in CANDIDATE_DIRECTIONS]
    best = max(scores)
    for d, s in zip(CANDIDATE_DIRECTIONS, scores):
        if s >= best * _SHARE_OF_BEST:
            return d.copy()
    return CANDIDATE_DIRECTIONS[0].copy()


def _look_rotation(eye_direction: np.ndarray) -> np.ndarray:
    """Camera-to-world rotation looking along ``-eye_direction`` with +Y up (−Z up from the top)."""
    back = eye_direction / np.linalg.norm(eye_direction)
    up = np.array([0.0, 1.0, 0.0])
    if abs(back @ up) > 0.999:
        up = np.array([0.0, 0.0, -1.0 if back[1] > 0 else 1.0])
    x = np.cross(up, back)
    x /= np.linalg.norm(x)
    return np.stack([x, np.cross(back, x), back], 1)


def fit_camera(bounds, eye_direction, width_px: int, height_px: int, fov_rad: float = np.pi / 4) -> Camera:
    """A perspective camera looking at the centre of ``bounds`` from ``eye_direction``,
    as near as lets every corner of the box fill 90 % of the frame.

    Examples
    --------
    >>> import numpy as np
    >>> c = fit_camera((np.zeros(3), np.ones(3)), (0, 0, 1), 64, 64)
    >>> xy = c.project([[0, 0, 1], [1, 1, 1]])[:, :2]
    >>> bool(xy.min() >= 3.1 and xy.max() <= 60.9)
    True
    """
    lo, hi = (np.array([-1.0, -1, -1]), np.array([1.0, 1, 1])) if bounds is None else bounds
    lo, hi = np.asarray(lo, np.float64), np.asarray(hi, np.float64)
    center = (lo + hi) / 2
    radius = max(float(np.linalg.norm(hi - lo)) / 2, 1e-6)
    R = _look_rotation(np.asarray(eye_direction, np.float64))
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    local = (corners - center) @ R              # camera axes: x right, y up, z towards the eye
    short = min(width_px, height_px)
    tan_y = np.tan(fov_rad / 2) * height_px / short * _FILL
    tan_x = np.tan(fov_rad / 2) * width_px / short * _FILL
    # a corner at camera depth dist - z projects inside when |x| <= (dist - z) tan_x
    dist = float(np.max(local[:, 2] + np.maximum(np.abs(local[:, 0]) / tan_x, np.abs(local[:, 1]) / tan_y)))
    dist = max(dist, float(local[:, 2].max()) + radius * 0.05, radius * 1e-3)
    eye = center + R[:, 2] * dist
    return Camera(position=tuple(float(v) for v in eye), orientation=tuple(float(v) for v in rotation_from_matrix(R)),
                  fov_rad=fov_rad, width_px=width_px, height_px=height_px,
                  near=max(dist - radius * 1.5, dist * 1e-3), far=dist + radius * 1.5)


def default_view(bounds, meshes, surfels, width_px: int, height_px: int) -> Camera:
    """The camera for a scene with no Viewpoint: :func:`choose_direction`, then :func:`fit_camera`.

    Examples
    --------
    >>> import numpy as np
    >>> from pyafx.drawables import TriangleMesh
    >>> floor = TriangleMesh(positions=np.array([[0, 0, 0], [1, 0, 0], [0, 0, -1]], np.float32))
    >>> cam = default_view((np.array([0, 0, -1.0]), np.array([1, 0, 0.0])), [floor], [], 32, 32)
    >>> bool(cam.position[1] > 0)                     # from above
    True
    """
    return fit_camera(bounds, choose_direction(meshes, surfels), width_px, height_px)
