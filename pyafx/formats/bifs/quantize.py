"""Quantisation for a stated error (``pyafx convert --quantize auto --max-error E``).

MP4Box quantises only where the author wrote QuantizationParameter nodes, with the bits
they chose. :class:`QuantPlan` chooses them instead: for each quantisation category the
scene's values use (14496-11 Table 28: 3D/2D positions, colours, texture coordinates,
angles, scales, interpolator keys, normals, rotations, sizes), the range the values
span and the fewest bits that keep every decoded value within

- ``E ×`` the scene's bounding box (its largest extent) for positions and sizes,
- ``E ×`` the field's range for colours (``[0, 1]``), normals and rotations (unit
  vectors, compared as vectors / rotation matrices),
- ``E ×`` the values' own range for texture coordinates, angles, scales and keys.

The bits of a linear category follow from the half step, ``(max − min) / (2·(2ⁿ − 1)) ≤ tol``;
normals and rotations from the cube-face code's step (``π/4`` per unit of the coded
tangent). A category needing more than 24 bits is left as float32 (no gain, and float32
dequantisation could not hold the bound).

One QuantizationParameter goes first in the top node's children (it applies to every
following sibling and their subtrees); a top-level subtree holding many values (≥
:data:`SUBTREE_MIN_VALUES` numbers) whose positions span less than half the scene's gets
its own tighter QP just before it, ``isLocal TRUE`` (it applies to that node only).
Existing QuantizationParameter nodes of the scene graph are removed first (with a
warning): their bits were chosen for another purpose.

:meth:`QuantPlan.check` then decodes the written file and measures every value's error
per category; a category over its bound gets one more bit and the file is written again
(:func:`pyafx.formats.bifs_write.dumps` does this).

Examples
--------
>>> import pyafx
>>> s = pyafx.loads("Group { children [ Shape { geometry IndexedFaceSet { coord Coordinate { "
...                 "point [0 0 0, 10 0 0, 0 5 0] } coordIndex [0 1 2 -1] } } ] }")
>>> plan = QuantPlan(s, 1e-3)
>>> plan.bits[1], round(plan.tolerance[1], 6)
(10, 0.01)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from pyafx.scene.node import Node, walk
from pyafx.scene.nodes import mpeg4_generated as gen
from pyafx.scene.scene import Scene
from pyafx.formats.bifs.tables import QP_FIELDS, coding

#: Categories auto quantisation sets (3: draw order, 13/14: integers, are left alone).
CATEGORIES = (1, 2, 4, 5, 6, 7, 8, 9, 10, 11, 12)
NAMES = {1: "3D positions", 2: "2D positions", 4: "colours", 5: "texture coordinates", 6: "angles",
         7: "scales", 8: "keys", 9: "normals", 10: "rotations", 11: "sizes", 12: "2D sizes"}
#: Largest bit count worth quantising with (float32 dequantisation holds ~24 bits).
MAX_BITS = 24
#: Numbers a top-level subtree needs before it gets a QuantizationParameter of its own.
SUBTREE_MIN_VALUES = 3000
_QUANT_TYPES = {"SFFloat", "SFRotation", "SFVec2f", "SFVec3f", "SFColor"}
_WIDTH = {"SFFloat": 1, "SFVec2f": 2, "SFVec3f": 3, "SFColor": 3, "SFRotation": 4}


def _quant_fields(type_name: str):
    if type_name not in gen.NODES:
        return ()
    return tuple(f for f in coding(type_name).def_fields if f.quant in CATEGORIES and f.sf in _QUANT_TYPES)


def gather(roots, bad: set | None = None) -> dict[int, np.ndarray]:
    """Category → every value the nodes under ``roots`` hold in it, ``(n, k)`` float64
    (k = the category's vector width; normals and rotations as stored). ``bad`` receives
    the categories with a value outside its field's declared range."""
    out: dict[int, list[np.ndarray]] = {}
    for node in walk(roots):
        for f in _quant_fields(node.type_name):
            if f.name not in node.values:
                continue
            v = np.asarray(node.values[f.name], np.float64)
            if v.size == 0:
                continue
            b = f.bounds
            if b is not None and (np.any(v < b.lo) or np.any(v > b.hi)):
                # outside the field's own range: no quantiser holds it (the category stays float32)
                if bad is not None:
                    bad.add(f.quant)
            out.setdefault(f.quant, []).append(v.reshape(-1, _WIDTH[f.sf]))
    res = {}
    for c, parts in out.items():
        k = max(p.shape[1] for p in parts)
        res[c] = np.concatenate([np.pad(p, ((0, 0), (0, k - p.shape[1])), mode="edge") for p in parts])
    return res


def linear_bits(span: float, tol: float) -> int:
    """The fewest bits whose half step over ``span`` is within ``tol`` (at least 1).

    >>> linear_bits(1.0, 0.5 / 255), linear_bits(0.0, 1e-3)
    (8, 1)
    """
    if span <= 0:
        return 1
    return max(1, math.ceil(math.log2(span / (2 * tol) + 1)))


def sphere_bits(tol: float) -> int:
    """Bits of the cube-face code whose step keeps a unit vector within ``tol``: the
    coded value ``m = atan(t)·4/π`` has step ``1/(2ⁿ⁻¹ − 1)``, and ``|dt/dm| ≤ π/2``.

    >>> sphere_bits(1e-3)
    11
    """
    return max(2, math.ceil(math.log2(math.pi / 2 / (2 * tol) + 1)) + 1)


@dataclass
class QuantPlan:
    """The QuantizationParameter bits and ranges for a scene and a maximum error."""

    scene: Scene
    max_error: float
    bits: dict[int, int] = field(default_factory=dict)
    tolerance: dict[int, float] = field(default_factory=dict)
    scale: dict[int, float] = field(default_factory=dict)
    errors: dict[int, float] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    inserted: list[Node] = field(default_factory=list)
    extra: dict[int, int] = field(default_factory=dict)      # bits added by check → bump
    chosen: bool = True     # False: the unquantised file was no larger, and was written

    def __post_init__(self):
        if not (self.max_error > 0 and math.isfinite(self.max_error)):
            raise ValueError(f"max_error must be a positive number, not {self.max_error!r}")
        self.outside: set[int] = set()
        self.values = gather(self.scene.roots, self.outside)
        pos = self.values.get(1)
        pos2 = self.values.get(2)
        extent = 0.0
        for p in (pos, pos2):
            if p is not None:
                extent = max(extent, float(np.max(p.max(axis=0) - p.min(axis=0))))
        self.extent = extent if extent > 0 else 1.0
        for c, v in self.values.items():
            span = float(np.max(v.max(axis=0) - v.min(axis=0))) if c not in (9, 10) else 2.0
            if c in (1, 2, 11, 12):
                scale = self.extent
            elif c in (4, 9, 10):
                scale = 1.0
            else:
                scale = max(span, float(np.max(np.abs(v))), 1e-12)
            self.scale[c] = scale
            tol = self.max_error * scale
            self.tolerance[c] = tol
            self.bits[c] = self.bits_for(c, v)

    def bits_for(self, c: int, v: np.ndarray) -> int:
        if c in self.outside:
            return MAX_BITS + 1     # a value outside the field's range: this category stays float32
        return self._bits_for(c, v)

    def _bits_for(self, c: int, v: np.ndarray) -> int:
        """Bits of category ``c`` for the values ``v`` (0.9: room for float32 rounding; the span
        of the values' own range, or for categories sharing a QP range with another, of both)."""
        tol = 0.9 * self.tolerance[c]
        if c in (9, 10):
            return sphere_bits(tol) + self.extra.get(c, 0)
        group = [v] + [self.values[k] for k in self.values if k != c and QP_FIELDS[k][0] == QP_FIELDS[c][0]
                       and k not in (1, 2)] if c not in (1, 2) else [v]
        span = max(float(g.max()) for g in group) - min(float(g.min()) for g in group) if c not in (1, 2) else \
            float(np.max(v.max(axis=0) - v.min(axis=0)))
        return linear_bits(span, tol) + self.extra.get(c, 0)

    # --------------------------------------------------------------- nodes
    def qp_node(self, values: dict[int, np.ndarray], local: bool = False) -> Node:
        """A QuantizationParameter for ``values`` (category → values) with the plan's bits."""
        qp = Node("QuantizationParameter")
        if local:
            qp.set("isLocal", True)
        normal_bits = 0
        done: set[str] = set()
        for c, v in values.items():
            on, mn, mx, nb = QP_FIELDS[c]
            if c in (9, 10):
                n = self.bits_for(c, v)
                if n <= MAX_BITS:
                    normal_bits = max(normal_bits, n)
                continue
            if on in done:
                continue
            # categories sharing the QP's fields (11 and 12: sizeMin/Max): one range, the most bits
            group = [k for k in values if QP_FIELDS[k][0] == on]
            done.add(on)
            n = max(self.bits_for(k, values[k]) for k in group)
            if n > MAX_BITS or n <= 0:
                continue
            if c in (1, 2):
                lo, hi = v.min(axis=0)[:3 if c == 1 else 2], v.max(axis=0)[:3 if c == 1 else 2]
            else:
                lo = min(float(values[k].min()) for k in group)
                hi = max(float(values[k].max()) for k in group)
            qp.set(on, True)
            qp.set(mn, lo.astype(np.float32) if np.ndim(lo) else float(np.float32(lo)))
            qp.set(mx, hi.astype(np.float32) if np.ndim(hi) else float(np.float32(hi)))
            qp.set(nb, n)
        if normal_bits:
            qp.set("normalQuant", True)
            qp.set("normalNbBits", normal_bits)
        return qp

    def apply(self) -> None:
        """Put the QuantizationParameter nodes in the scene (removing the scene's own)."""
        self.remove()
        removed = 0
        for node in list(walk(self.scene.roots)):
            for name, fd in node.decl.fields.items():
                if fd.type.kind == "node" and fd.type.multi and name in node.values:
                    kids = node.values[name]
                    keep = [k for k in kids if k.type_name != "QuantizationParameter"]
                    if len(keep) != len(kids):
                        removed += len(kids) - len(keep)
                        node.values[name] = keep
        if removed:
            self.warnings.append(f"--quantize auto: {removed} QuantizationParameter node(s) of the scene "
                                 "replaced by the chosen ones")
        if not self.values or not self.scene.roots:
            return
        top = self.scene.roots[0]
        if "children" not in top.decl.fields:
            self.warnings.append(f"--quantize auto: the top node {top.type_name} has no children; not quantised")
            return
        kids = list(top.get("children"))
        new: list[Node] = [self.qp_node(self.values)]
        for k in kids:
            sub = gather([k])
            count = sum(v.size for v in sub.values())
            p = sub.get(1)
            if count >= SUBTREE_MIN_VALUES and p is not None and \
                    float(np.max(p.max(axis=0) - p.min(axis=0))) < 0.5 * self.extent:
                new.append(self.qp_node(sub, local=True))
            new.append(k)
        self.inserted = [n for n in new if n.type_name == "QuantizationParameter"]
        top.values["children"] = new

    def remove(self) -> None:
        """Take the plan's QuantizationParameter nodes out again."""
        if not self.inserted or not self.scene.roots:
            return
        top = self.scene.roots[0]
        ids = {id(n) for n in self.inserted}
        top.values["children"] = [k for k in top.get("children") if id(k) not in ids]
        self.inserted = []

    # --------------------------------------------------------------- check
    def check(self, decoded: Scene) -> list[int]:
        """Measure every value's error against ``decoded`` (the written file read back, its
        top node as written); the categories over their bound (:attr:`errors` holds the
        relative errors)."""
        worst: dict[int, float] = {}
        for a, b in zip(walk(self.scene.roots), walk(decoded.roots)):
            if a.type_name != b.type_name:
                raise ValueError(f"decoded graph differs: {a.type_name} read back as {b.type_name}")
            for f in _quant_fields(a.type_name):
                if f.name not in a.values:
                    continue
                va = np.asarray(a.values[f.name], np.float64).reshape(-1, _WIDTH[f.sf])
                vb = np.asarray(b.get(f.name), np.float64).reshape(-1, _WIDTH[f.sf])
                if va.shape != vb.shape:
                    worst[f.quant] = math.inf
                    continue
                if va.size == 0:
                    continue
                if f.quant == 9:
                    n = np.linalg.norm(va, axis=1, keepdims=True)
                    err = np.abs(va / np.where(n > 0, n, 1) - vb).max()
                elif f.quant == 10:
                    err = np.abs(rotation_matrices(va) - rotation_matrices(vb)).max()
                else:
                    err = np.abs(va - vb).max()
                worst[f.quant] = max(worst.get(f.quant, 0.0), float(err))
        self.errors = {c: e / self.scale.get(c, 1.0) for c, e in worst.items()}
        return [c for c, e in worst.items() if e > self.tolerance.get(c, 0.0) * (1 + 1e-9)]

    def bump(self, categories: list[int]) -> None:
        """One more bit for each of ``categories`` (their measured error was over the bound)."""
        for c in categories:
            self.extra[c] = self.extra.get(c, 0) + 1
            self.bits[c] = self.bits_for(c, self.values[c])

    def summary(self) -> str:
        """One line per category: bits, bound and the measured error."""
        parts = []
        for c in sorted(self.bits):
            n = self.bits[c]
            state = f"{n} bits" if n <= MAX_BITS else "float32 (over 24 bits)"
            err = self.errors.get(c)
            parts.append(f"{NAMES[c]}: {state}, max error {err:.2g}" if err is not None else f"{NAMES[c]}: {state}")
        return "; ".join(parts)


def rotation_matrices(rot: np.ndarray) -> np.ndarray:
    """Axis–angle rows → 3×3 rotation matrices (Rodrigues), to compare rotations whatever
    their axis sign or angle range.

    >>> rotation_matrices(np.array([[0, 0, 1, np.pi / 2]])).round(6)[0, 0].tolist()
    [0.0, -1.0, 0.0]
    """
    axis = rot[:, :3]
    n = np.linalg.norm(axis, axis=1, keepdims=True)
    k = np.where(n > 0, axis / np.where(n > 0, n, 1), np.array([0.0, 0.0, 1.0]))
    a = rot[:, 3][:, None, None]
    kx = np.zeros((len(rot), 3, 3))
    kx[:, 0, 1], kx[:, 0, 2], kx[:, 1, 2] = -k[:, 2], k[:, 1], -k[:, 0]
    kx[:, 1, 0], kx[:, 2, 0], kx[:, 2, 1] = k[:, 2], -k[:, 1], k[:, 0]
    return np.eye(3)[None] + np.sin(a) * kx + (1 - np.cos(a)) * (kx @ kx)


__all__ = ["QuantPlan", "gather", "linear_bits", "sphere_bits", "rotation_matrices", "CATEGORIES"]
