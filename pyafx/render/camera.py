"""The view camera: VRML Viewpoint semantics, perspective or orthographic.

Screen convention (used by every rasteriser in ``render/``): pixel (x, y) has its
centre at ``(x + 0.5, y + 0.5)``, x to the right, **y down from the top row**, so
an image array ``img[y, x]`` is what you see. Depth stored in buffers is the
positive distance along the view axis (camera-space ``-z``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pyafx.base.geometry import rotation_matrix


@dataclass
class Camera:
    """A pinhole (or orthographic) camera looking down its local −Z, +Y up.

    Parameters
    ----------
    position : (3,) world position of the eye.
    orientation : (4,) VRML axis-angle rotation of the default view (−Z forward).
    fov_rad : float
        Perspective: the full view angle across the **shorter** image side
        (VRML Viewpoint.fieldOfView).
    width_px, height_px : int
        Image size.
    near, far : float
        Clip distances (positive).
    orthographic : bool
    ortho_size : float
        Orthographic: the world extent across the shorter image side.

    Examples
    --------
    >>> cam = Camera(position=(0, 0, 10), width_px=64, height_px=64)
    >>> xyd = cam.project([[0.0, 0.0, 0.0]])
    >>> xyd.round(3).tolist()
    [[32.0, 32.0, 10.0]]
    """

    position: tuple = (0.0, 0.0, 10.0)
    orientation: tuple = (0.0, 0.0, 1.0, 0.0)
    fov_rad: float = np.pi / 4
    width_px: int = 512
    height_px: int = 512
    near: float = 0.1
    far: float = 1000.0
    orthographic: bool = False
    ortho_size: float = 2.0

    @property
    def rotation(self) -> np.ndarray:
        """3×3 camera-to-world rotation."""
        return rotation_matrix(self.orientation)

    def view_matrix(self) -> np.ndarray:
        """4×4 world→camera matrix."""
        R = self.rotation
        m = np.eye(4)
        m[:3, :3] = R.T
        m[:3, 3] = -R.T @ np.asarray(self.position, dtype=np.float64)
        return m

    @property
    def focal_px(self) -> float:
        """Perspective focal length in pixels (same on both axes: square pixels)."""
        short = min(self.width_px, self.height_px)
        return 0.5 * short / np.tan(0.5 * self.fov_rad)

    @property
    def px_per_unit(self) -> float:
        """Orthographic scale: pixels per world unit."""
        return min(self.width_px, self.height_px) / self.ortho_size

    def project(self, points_world) -> np.ndarray:
        """World points ``(N, 3)`` → ``(N, 3)`` float64 ``(x_px, y_px, depth)``.

        Points behind the eye (depth <= 0) get NaN screen coordinates in perspective.
        """
        p = np.asarray(points_world, dtype=np.float64).reshape(-1, 3)
        v = self.view_matrix()
        pc = p @ v[:3, :3].T + v[:3, 3]
        depth = -pc[:, 2]
        cx, cy = 0.5 * self.width_px, 0.5 * self.height_px
        if self.orthographic:
            s = self.px_per_unit
            x = cx + pc[:, 0] * s
            y = cy - pc[:, 1] * s
        else:
            f = self.focal_px
            with np.errstate(divide="ignore", invalid="ignore"):
                inv = np.where(depth > 0, 1.0 / depth, np.nan)
            x = cx + f * pc[:, 0] * inv
            y = cy - f * pc[:, 1] * inv
        return np.stack([x, y, depth], axis=1)

    def unproject(self, xs_px, ys_px, depth) -> np.ndarray:
        """World points seen at the centres of pixels ``(xs_px, ys_px)`` at view depth
        ``depth`` — the inverse of :meth:`project` at pixel centres.

        Parameters
        ----------
        xs_px, ys_px : (M,) int
            Pixel columns and rows (row 0 at the top); the centre is at +0.5.
        depth : (M,) float
            Positive distance along the view axis.

        Returns
        -------
        (M, 3) float64

        Examples
        --------
        >>> cam = Camera(position=(0, 0, 10), width_px=64, height_px=48)
        >>> p = cam.unproject(np.array([3, 40]), np.array([7, 30]), np.array([10.0, 2.5]))
        >>> cam.project(p).round(9).tolist()
        [[3.5, 7.5, 10.0], [40.5, 30.5, 2.5]]
        """
        x = np.asarray(xs_px, np.float64) + 0.5 - 0.5 * self.width_px
        y = np.asarray(ys_px, np.float64) + 0.5 - 0.5 * self.height_px
        z = np.asarray(depth, np.float64)
        if self.orthographic:
            s = self.px_per_unit
            pc = np.stack([x / s, -y / s, -z], axis=1)
        else:
            f = self.focal_px
            pc = np.stack([x / f * z, -y / f * z, -z], axis=1)
        return pc @ self.rotation.T + np.asarray(self.position, np.float64)

    def ray_directions(self) -> np.ndarray:
        """Unit world-space view direction through every pixel centre, ``(H, W, 3)``.

        Orthographic cameras return the constant view axis.
        """
        R = self.rotation
        if self.orthographic:
            d = R @ np.array([0.0, 0.0, -1.0])
            return np.broadcast_to(d, (self.height_px, self.width_px, 3)).copy()
        ys, xs = np.mgrid[0:self.height_px, 0:self.width_px] + 0.5
        f = self.focal_px
        dc = np.stack([(xs - 0.5 * self.width_px) / f, -(ys - 0.5 * self.height_px) / f,
                       -np.ones_like(xs)], axis=-1)
        dw = dc @ R.T
        return dw / np.linalg.norm(dw, axis=-1, keepdims=True)

    def with_size(self, width_px: int, height_px: int) -> "Camera":
        """The same camera at another image size."""
        from dataclasses import replace
        return replace(self, width_px=int(width_px), height_px=int(height_px))
