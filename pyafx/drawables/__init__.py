"""The renderer's two currencies: :class:`TriangleMesh` and :class:`Surfels`.

Everything drawable in a scene becomes one of these plain dataclasses of
contiguous numpy arrays. Renderers know nothing about nodes; nodes know nothing
about renderers.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np


def _f32(a, shape_tail: tuple[int, ...], name: str) -> np.ndarray:
    arr = np.ascontiguousarray(a, dtype=np.float32)
    if arr.ndim != 1 + len(shape_tail) or arr.shape[1:] != shape_tail:
        raise ValueError(f"{name} must have shape (N, {', '.join(map(str, shape_tail))}), got {arr.shape}")
    return arr


@dataclass
class Surfels:
    """Oriented, elliptical point samples (surface elements) in one frame.

    Attributes
    ----------
    positions : (N, 3) float32
        Sample centres.
    colors : (N, 4) float32
        RGBA in [0, 1]; alpha is 1 where the source has none.
    axis_u, axis_v : (N, 3) float32
        Tangent-frame splat axes. The ellipse ``{a*axis_u + b*axis_v : a²+b² <= 1}``
        is the kernel's cutoff; the Gaussian inside has σ = 1/2 of it (docs/standard.md §2.2).
    normals : (N, 3) float32 or None
        Unit normals where known.
    source : (N, 3) int32 or None
        ``(node index, pixel index, layer)`` of each sample, for debugging.
    """

    positions: np.ndarray
    colors: np.ndarray
    axis_u: np.ndarray
    axis_v: np.ndarray
    normals: np.ndarray | None = None
    source: np.ndarray | None = None

    def __post_init__(self) -> None:
        self.positions = _f32(self.positions, (3,), "positions")
        n = len(self.positions)
        self.colors = _f32(self.colors, (4,), "colors")
        self.axis_u = _f32(self.axis_u, (3,), "axis_u")
        self.axis_v = _f32(self.axis_v, (3,), "axis_v")
        if self.normals is not None:
            self.normals = _f32(self.normals, (3,), "normals")
        if self.source is not None:
            self.source = np.ascontiguousarray(self.source, dtype=np.int32).reshape(-1, 3)
        for name in ("colors", "axis_u", "axis_v", "normals", "source"):
            a = getattr(self, name)
            if a is not None and len(a) != n:
                raise ValueError(f"Surfels.{name} has {len(a)} rows, positions has {n}")

    def __len__(self) -> int:
        return len(self.positions)

    @staticmethod
    def empty() -> "Surfels":
        z3 = np.zeros((0, 3), np.float32)
        return Surfels(z3, np.zeros((0, 4), np.float32), z3, z3)

    @staticmethod
    def concatenate(items: list["Surfels"]) -> "Surfels":
        """Join several surfel sets into one (e.g. every view of a BoxTexture).

        Normals (and sources) are kept only when every part has them.
        """
        items = [s for s in items if len(s)] or [Surfels.empty()]
        def cat(name):
            parts = [getattr(s, name) for s in items]
            if any(p is None for p in parts):
                return None
            return np.concatenate(parts)
        return Surfels(cat("positions"), cat("colors"), cat("axis_u"), cat("axis_v"),
                       cat("normals"), cat("source"))

    def transformed(self, matrix: np.ndarray) -> "Surfels":
        """Apply a 4×4 affine transform (points, axes, and normals by the inverse transpose)."""
        m = np.asarray(matrix, dtype=np.float64)
        lin = m[:3, :3]
        pos = self.positions @ lin.T + m[:3, 3]
        au = self.axis_u @ lin.T
        av = self.axis_v @ lin.T
        nrm = None
        if self.normals is not None:
            nrm = self.normals @ np.linalg.inv(lin)
            nrm /= np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-30)
        return Surfels(pos, self.colors, au, av, nrm, self.source)


@dataclass
class Material:
    """VRML97 material terms for a mesh (all in [0, 1]); ``None`` on a mesh means unlit."""

    diffuse: tuple[float, float, float] = (0.8, 0.8, 0.8)
    ambient_intensity: float = 0.2
    specular: tuple[float, float, float] = (0.0, 0.0, 0.0)
    emissive: tuple[float, float, float] = (0.0, 0.0, 0.0)
    shininess: float = 0.2
    transparency: float = 0.0


@dataclass
class TriangleMesh:
    """Triangles with per-corner attributes, ready for rasterisation.

    Attributes are stored *per corner* (3 per triangle), which keeps VRML's
    per-face / per-vertex / indexed variants out of the rasteriser.

    Attributes
    ----------
    positions : (T*3, 3) float32
        Corner positions; triangle t uses rows 3t, 3t+1, 3t+2 (counter-clockwise front).
    normals : (T*3, 3) float32 or None
    colors : (T*3, 4) float32 or None
        Vertex / face colours (RGBA).
    texcoords : list of (T*3, 2) float32
        One set per texture stage (MultiTexture); one set serves all stages when short.
    material : Material or None
        ``None`` ⇒ unlit (VRML: no Material node).
    textures : list
        Texture stage descriptions, interpreted by ``render/shading.py``.
    solid : bool
        Back faces are culled when True.
    alpha_mode : {'AUTO', 'BLEND', 'MASK', 'OPAQUE'}
        X3D 4 ``Appearance.alphaMode``: MASK alpha-tests against ``alpha_cutoff``
        (kept fragments are opaque), OPAQUE ignores alpha; AUTO / BLEND blend.
    alpha_cutoff : float
        X3D ``Appearance.alphaCutoff`` (MASK only).
    """

    positions: np.ndarray
    normals: np.ndarray | None = None
    colors: np.ndarray | None = None
    texcoords: list = field(default_factory=list)
    material: Material | None = None
    textures: list = field(default_factory=list)
    solid: bool = True
    alpha_mode: str = "AUTO"
    alpha_cutoff: float = 0.5

    def __post_init__(self) -> None:
        self.positions = _f32(self.positions, (3,), "positions")
        if len(self.positions) % 3:
            raise ValueError("TriangleMesh.positions must have 3 rows per triangle")
        if self.normals is not None:
            self.normals = _f32(self.normals, (3,), "normals")
        if self.colors is not None:
            self.colors = _f32(self.colors, (4,), "colors")
        self.texcoords = [_f32(t, (2,), "texcoords") for t in self.texcoords]

    @property
    def n_triangles(self) -> int:
        return len(self.positions) // 3


def apply_points(matrix, p) -> np.ndarray:
    """``(N, 3)`` points moved by a 4×4 matrix, as float32."""
    m = np.asarray(matrix, np.float64)
    return (np.asarray(p, np.float64) @ m[:3, :3].T + m[:3, 3]).astype(np.float32)


@dataclass
class LineSet:
    """Unlit line segments (IndexedLineSet), for ``mesh_draw.draw_lines``.

    Attributes
    ----------
    positions : (2L, 3) float32
        Segment end points, 2 rows per segment.
    colors : (2L, 4) float32 or None
        Per end point RGBA; None ⇒ ``color``.
    color : (4,) RGBA
        One colour for all segments (VRML: the Material's emissiveColor).
    """

    positions: np.ndarray
    colors: np.ndarray | None = None
    color: tuple = (1.0, 1.0, 1.0, 1.0)

    def transformed(self, matrix: np.ndarray) -> "LineSet":
        """The same segments moved by a 4×4 matrix."""
        return replace(self, positions=apply_points(matrix, self.positions))


@dataclass
class PointCloud:
    """Unlit points (PointSet), for ``mesh_draw.draw_points``.

    Attributes
    ----------
    positions : (N, 3) float32
    colors : (N, 4) float32 or None
    color : (4,) RGBA used when ``colors`` is None.
    """

    positions: np.ndarray
    colors: np.ndarray | None = None
    color: tuple = (1.0, 1.0, 1.0, 1.0)

    def transformed(self, matrix: np.ndarray) -> "PointCloud":
        """The same points moved by a 4×4 matrix."""
        return replace(self, positions=apply_points(matrix, self.positions))
