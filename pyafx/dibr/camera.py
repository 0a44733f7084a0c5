"""The DepthImageV2 reference camera: pixel (i, j) + depth value d  ↔  3-D point.

Everything here is the docs/standard.md §2 arithmetic, in numpy, float64, one small named
function per step so each line can be checked against the text:

* pixel centres ``u = (i + ½)/W``, ``v = (j + ½)/H``, with j the row from the
  **bottom** (VRML image order);
* depth value → distance to the plane through the viewpoint parallel to the near
  plane, AMD1-2: ``dist = near + (1 − (d − 1)/(d_max − 1))·(far − near)``;
* camera space (looking down −Z), ``z = −dist``:
  orthographic ``x = (u − ½)·fovX``, ``y = (v − ½)·fovY`` (fieldOfView is the
  width and height of the view volume); perspective
  ``x = (2u − 1)·tan(fovX/2)·dist``, ``y = (2v − 1)·tan(fovY/2)·dist``;
* local (the DepthImageV2's parent frame) ``= position + R(orientation)·p``.

The decoder's compiled kernel (:mod:`pyafx.dibr.decode`) repeats these few lines
per sample; the tests compare it with this module, which is the readable twin.
:meth:`DepthCamera.local_to_pixel` is the exact inverse, for encoders and tests.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pyafx.base.errors import ValidationError
from pyafx.base.geometry import affine, rotation_matrix
from pyafx.scene.dibr_rules import depth_max  # noqa: F401  (re-exported: its historical home)


def dist_from_depth(d, near: float, far: float, d_max: int) -> np.ndarray:
    """AMD1-2: depth value(s) → distance from the viewpoint plane.

    ``d = 1`` is the far plane and ``d = d_max`` the near plane. With
    ``d_max = 1`` (PointTextureV2 ``depthNbBits 0``) the ratio ``(d − 1)/(d_max − 1)``
    is 0/0; we take it as 0 there, so ``d = 1`` lies on the far plane (the
    projection plane).

    Examples
    --------
    >>> dist_from_depth([1, 255], 10.0, 100.0, 255).tolist()
    [100.0, 10.0]
    """
    d = np.asarray(d, dtype=np.float64)
    return near + (1.0 - (d - 1.0) / max(d_max - 1, 1)) * (far - near)


def depth_from_dist(dist, near: float, far: float, d_max: int) -> np.ndarray:
    """Inverse of :func:`dist_from_depth` (unrounded, float64).

    Examples
    --------
    >>> depth_from_dist([100.0, 10.0], 10.0, 100.0, 255).tolist()
    [1.0, 255.0]
    """
    dist = np.asarray(dist, dtype=np.float64)
    return 1.0 + (1.0 - (dist - near) / (far - near)) * max(d_max - 1, 1)


@dataclass(frozen=True)
class DepthCamera:
    """One DepthImageV2 view, sized to its image.

    Attributes
    ----------
    position : (3,) float64
        Viewpoint in the local frame.
    rotation : (3, 3) float64
        ``R(orientation)``: camera axes (x right, y up, −z viewing) as columns.
    fov : (2,) float64
        Perspective: full view angles (rad). Orthographic: width and height.
    near, far : float
        Distances of the near and far planes.
    orthographic : bool
    width_px, height_px : int
        Image size (W, H).
    d_max : int
        Largest depth value (see :func:`depth_max`).

    Examples
    --------
    >>> cam = DepthCamera.from_fields(position=(0, 0, 10), orientation=(0, 0, 1, 0),
    ...                               fov=(2.0, 2.0), near=1.0, far=11.0, orthographic=True,
    ...                               width_px=2, height_px=2, d_max=255)
    >>> cam.pixel_to_local([0], [0], [255]).round(6).tolist()   # bottom-left pixel, near plane
    [[-0.5, -0.5, 9.0]]
    """

    position: np.ndarray
    rotation: np.ndarray
    fov: np.ndarray
    near: float
    far: float
    orthographic: bool
    width_px: int
    height_px: int
    d_max: int

    @staticmethod
    def from_fields(*, position, orientation, fov, near: float, far: float, orthographic: bool,
                    width_px: int, height_px: int, d_max: int) -> "DepthCamera":
        """Build from DepthImageV2 field values (orientation as axis-angle)."""
        return DepthCamera(np.asarray(position, np.float64).reshape(3),
                           rotation_matrix(orientation), np.asarray(fov, np.float64).reshape(2),
                           float(near), float(far), bool(orthographic), int(width_px),
                           int(height_px), int(d_max))

    @staticmethod
    def from_node(node, width_px: int, height_px: int, d_max: int, path: str = "") -> "DepthCamera":
        """Build from a DepthImageV2 node, checking what the arithmetic needs.

        Raises
        ------
        ValidationError
            ``nearPlane >= farPlane``, a non-positive plane or view size, or a
            perspective angle of π or more — naming ``path`` and the field.
        """
        near, far = float(node.get("nearPlane")), float(node.get("farPlane"))
        fov = np.asarray(node.get("fieldOfView"), np.float64)
        ortho = bool(node.get("orthographic"))
        loc = node.location
        if not (np.isfinite(near) and np.isfinite(far) and 0.0 <= near < far):
            raise ValidationError(f"nearPlane ({near:g}) must be at least 0 and less than farPlane "
                                  f"({far:g})", loc, f"{path}.farPlane")
        if not (np.all(np.isfinite(fov)) and np.all(fov > 0)) or (not ortho and np.any(fov >= np.pi)):
            rule = "positive" if ortho else "in (0, pi)"
            raise ValidationError(f"fieldOfView {fov[0]:g} {fov[1]:g} must be {rule} for a "
                                  f"{'orthographic' if ortho else 'perspective'} view", loc,
                                  f"{path}.fieldOfView")
        return DepthCamera.from_fields(position=node.get("position"),
                                       orientation=node.get("orientation"), fov=fov, near=near,
                                       far=far, orthographic=ortho, width_px=width_px,
                                       height_px=height_px, d_max=d_max)

    # ------------------------------------------------------------------ frames
    @property
    def matrix(self) -> np.ndarray:
        """4×4 camera → local matrix (``local = position + R·p``)."""
        return affine(self.rotation, self.position)

    @property
    def view_axis(self) -> np.ndarray:
        """(3,) unit viewing direction (camera −Z) in the local frame."""
        return -self.rotation[:, 2]

    @property
    def scale(self) -> np.ndarray:
        """(2,) ``fov`` (orthographic) or ``tan(fov/2)`` (perspective): the per-axis factor."""
        return self.fov if self.orthographic else np.tan(self.fov / 2.0)

    # ----------------------------------------------------------------- forward
    def pixel_centre_uv(self, i, j) -> tuple[np.ndarray, np.ndarray]:
        """Normalised pixel centres ``u = (i + ½)/W``, ``v = (j + ½)/H`` (j from the bottom)."""
        return ((np.asarray(i, np.float64) + 0.5) / self.width_px,
                (np.asarray(j, np.float64) + 0.5) / self.height_px)

    def pixel_to_camera(self, i, j, dist) -> np.ndarray:
        """(N, 3) float64 camera-space points of pixels (i, j) at distances ``dist``."""
        u, v = self.pixel_centre_uv(i, j)
        dist = np.asarray(dist, np.float64)
        sx, sy = self.scale
        if self.orthographic:
            x, y = (u - 0.5) * sx, (v - 0.5) * sy
        else:
            x, y = (2.0 * u - 1.0) * sx * dist, (2.0 * v - 1.0) * sy * dist
        return np.stack(np.broadcast_arrays(x, y, -dist), axis=-1).reshape(-1, 3)

    def frustum_corners(self) -> np.ndarray:
        """(8, 3) float64 local-frame corners of the view volume: the image's outer
        edges (not the pixel centres) on the near and the far plane.

        Every sample this view can decode lies inside them, so their box bounds the
        view without reading its images (``pyafx info``, issue 25).

        Examples
        --------
        >>> cam = DepthCamera.from_fields(position=(0, 0, 10), orientation=(0, 0, 1, 0),
        ...                               fov=(2.4, 2.4), near=8.0, far=12.0, orthographic=True,
        ...                               width_px=4, height_px=4, d_max=255)
        >>> c = cam.frustum_corners(); c.min(axis=0).tolist(), c.max(axis=0).tolist()
        ([-1.2, -1.2, -2.0], [1.2, 1.2, 2.0])
        """
        u = np.array([0.0, 1.0, 0.0, 1.0])
        v = np.array([0.0, 0.0, 1.0, 1.0])
        sx, sy = self.scale
        corners = []
        for dist in (self.near, self.far):
            if self.orthographic:
                x, y = (u - 0.5) * sx, (v - 0.5) * sy
            else:
                x, y = (2.0 * u - 1.0) * sx * dist, (2.0 * v - 1.0) * sy * dist
            corners.append(np.stack([x, y, np.full(4, -dist)], axis=1))
        return np.concatenate(corners) @ self.rotation.T + self.position

    def dist(self, d) -> np.ndarray:
        """AMD1-2 with this view's near, far and d_max."""
        return dist_from_depth(d, self.near, self.far, self.d_max)

    def pixel_to_local(self, i, j, d) -> np.ndarray:
        """(N, 3) float64 local-frame points of pixels (i, j) with depth values ``d``."""
        return self.pixel_to_camera(i, j, self.dist(d)) @ self.rotation.T + self.position

    def pixel_spacing(self, dist) -> np.ndarray:
        """(N, 2) float64 pixel spacing ``(hx, hy)`` at ``dist`` (docs/standard.md §2.2: the footprint).

        Orthographic ``fovX/W, fovY/H``; perspective ``2·dist·tan(fov/2)/W`` (and /H).
        """
        dist = np.atleast_1d(np.asarray(dist, np.float64))
        size = np.array([self.width_px, self.height_px], np.float64)
        if self.orthographic:
            return np.broadcast_to(self.fov / size, (len(dist), 2)).copy()
        return 2.0 * dist[:, None] * self.scale[None, :] / size[None, :]

    def view_directions(self, local_points) -> np.ndarray:
        """(N, 3) unit directions from the viewpoint towards the points (local frame)."""
        p = np.asarray(local_points, np.float64).reshape(-1, 3)
        if self.orthographic:
            return np.broadcast_to(self.view_axis, p.shape).copy()
        w = p - self.position
        return w / np.linalg.norm(w, axis=1, keepdims=True)

    # ----------------------------------------------------------------- inverse
    def local_to_pixel(self, points) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Inverse of :meth:`pixel_to_local`: ``(i, j, d)`` as float64 (unrounded).

        ``i, j`` are continuous pixel coordinates whose integer parts name the pixel
        (the centre of pixel (i, j) maps back to exactly i, j); ``d`` is the depth
        value before quantisation.

        Examples
        --------
        >>> cam = DepthCamera.from_fields(position=(0, 0, 0), orientation=(0, 1, 0, 0.3),
        ...                               fov=(0.8, 0.6), near=1, far=9, orthographic=False,
        ...                               width_px=64, height_px=48, d_max=65535)
        >>> p = cam.pixel_to_local([10], [40], [1234])
        >>> [round(float(x), 6) for x in np.concatenate(cam.local_to_pixel(p))]
        [10.0, 40.0, 1234.0]
        """
        # einsum, not ``@``: a threaded BLAS gemm with an inner size of 3 runs up to 20×
        # slower on a loaded machine (spinning threads), and encoding calls this on
        # every sample
        q = np.einsum("ni,ij->nj", np.asarray(points, np.float64).reshape(-1, 3) - self.position,
                      self.rotation)
        dist = -q[:, 2]
        sx, sy = self.scale
        if self.orthographic:
            u, v = q[:, 0] / sx + 0.5, q[:, 1] / sy + 0.5
        else:
            u, v = (q[:, 0] / (sx * dist) + 1.0) / 2.0, (q[:, 1] / (sy * dist) + 1.0) / 2.0
        d = depth_from_dist(dist, self.near, self.far, self.d_max)
        return u * self.width_px - 0.5, v * self.height_px - 0.5, d

    def quantum(self) -> float:
        """Distance between consecutive depth values: ``(far − near)/(d_max − 1)``."""
        return (self.far - self.near) / max(self.d_max - 1, 1)
