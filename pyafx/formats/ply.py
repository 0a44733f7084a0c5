"""PLY point files for decoded surfels: pyafx's own layout and the 3D Gaussian Splatting one.

``format="plain"`` (binary little-endian), one ``vertex`` per surfel::

    float x y z  nx ny nz       position, unit normal (0 0 0 where unknown)
    uchar red green blue alpha  colour
    float ux uy uz  vx vy vz    the cutoff-ellipse axes (Surfels.axis_u / axis_v)
    float radius                the ellipse's major semi-axis (for disc viewers)

``format="3dgs"``: the convention of Kerbl et al., "3D Gaussian Splatting" (2023),
that splat viewers read: ``x y z nx ny nz f_dc_0..2 opacity scale_0..2 rot_0..3``.
Colour is the degree-0 spherical-harmonic coefficient ``(c − ½)/C0`` with
``C0 = 0.28209479``, opacity a logit, scales ``log σ`` and rot a unit quaternion
``w x y z``. The surfel's Gaussian has σ = ½ of its cutoff axes (docs/standard.md §2.2); its
principal axes become scale_0/scale_1 and a thin third axis (``THIN_REL``·σ_min)
lies along the normal.

:func:`load` / :func:`loads` read any PLY whose ``vertex`` element has scalar
properties (binary either endianness, or ASCII); :func:`load_surfels` turns our
plain files back into :class:`~pyafx.drawables.Surfels`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pyafx.drawables import Surfels
from pyafx.base.geometry import quaternion_from_matrix  # noqa: F401  (re-exported: ply's old home)
from pyafx.base.errors import FormatError
from pyafx.base.io import atomic_write

#: SH band-0 constant 1/(2·sqrt(pi)).
SH_C0 = 0.28209479177387814
#: Thickness of a 3DGS splat along the normal, relative to its smaller in-plane σ.
THIN_REL = 0.01
#: The Gaussian's σ relative to the cutoff radius (docs/standard.md §2.2).
SIGMA_REL = 0.5

_PLAIN = [("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("nx", "<f4"), ("ny", "<f4"), ("nz", "<f4"),
          ("red", "u1"), ("green", "u1"), ("blue", "u1"), ("alpha", "u1"),
          ("ux", "<f4"), ("uy", "<f4"), ("uz", "<f4"), ("vx", "<f4"), ("vy", "<f4"), ("vz", "<f4"),
          ("radius", "<f4")]
_GS = ([(c, "<f4") for c in ("x", "y", "z", "nx", "ny", "nz", "f_dc_0", "f_dc_1", "f_dc_2",
                             "opacity")]
       + [(f"scale_{k}", "<f4") for k in range(3)] + [(f"rot_{k}", "<f4") for k in range(4)])
_PLY_TYPES = {"char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2",
              "int16": "i2", "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4",
              "uint": "u4", "uint32": "u4", "float": "f4", "float32": "f4", "double": "f8",
              "float64": "f8"}
_TYPE_NAMES = {"u1": "uchar", "f4": "float"}


# ------------------------------------------------------------------ geometry
def ellipse_axes(axis_u: np.ndarray, axis_v: np.ndarray):
    """Principal semi-axes of the ellipses ``{a·U + b·V : a² + b² <= 1}``.

    Parameters
    ----------
    axis_u, axis_v : (N, 3) float
        Spanning vectors (need not be orthogonal).

    Returns
    -------
    e1, e2 : (N, 3) float64
        Unit major / minor directions (e2 ⟂ e1; arbitrary but perpendicular where
        the ellipse is degenerate).
    s1, s2 : (N,) float64
        Semi-axis lengths, ``s1 >= s2 >= 0``.

    Examples
    --------
    >>> import numpy as np
    >>> e1, e2, s1, s2 = ellipse_axes(np.array([[0.0, 2, 0]]), np.array([[1.0, 0, 0]]))
    >>> e1.round(6).tolist(), s1.tolist(), s2.tolist()
    ([[0.0, 1.0, 0.0]], [2.0], [1.0])
    """
    U = np.asarray(axis_u, np.float64)
    V = np.asarray(axis_v, np.float64)
    a, b, c = (U * U).sum(1), (U * V).sum(1), (V * V).sum(1)
    # eigen-decomposition of the 2×2 Gram matrix [[a, b], [b, c]]
    half = np.sqrt(((a - c) / 2) ** 2 + b * b)
    l1 = np.maximum((a + c) / 2 + half, 0.0)
    l2 = np.maximum((a + c) / 2 - half, 0.0)
    alpha, beta = b, l1 - a
    norm = np.hypot(alpha, beta)
    tiny = norm <= 1e-12 * np.maximum(l1, 1e-300)
    alpha = np.where(tiny, (a >= c).astype(np.float64), alpha / np.where(tiny, 1, norm))
    beta = np.where(tiny, (a < c).astype(np.float64), beta / np.where(tiny, 1, norm))
    s1, s2 = np.sqrt(l1), np.sqrt(l2)
    e1 = alpha[:, None] * U + beta[:, None] * V
    e2 = -beta[:, None] * U + alpha[:, None] * V
    e1 = _unit_or(e1, np.broadcast_to([1.0, 0.0, 0.0], e1.shape))
    e2 = e2 - (e2 * e1).sum(1, keepdims=True) * e1          # exact orthogonality
    e2 = _unit_or(e2, _perpendicular(e1))
    return e1, e2, s1, s2


def _unit_or(v: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=1, keepdims=True)
    ok = n > 1e-20
    return np.where(ok, v / np.where(ok, n, 1.0), fallback)


def _perpendicular(e: np.ndarray) -> np.ndarray:
    """A unit vector ⟂ each row of e (crossed with its least-aligned coordinate axis)."""
    ax = np.zeros_like(e)
    ax[np.arange(len(e)), np.argmin(np.abs(e), axis=1)] = 1.0
    p = np.cross(e, ax)
    return p / np.maximum(np.linalg.norm(p, axis=1, keepdims=True), 1e-300)


# ------------------------------------------------------------------- writing
def _header(n: int, fields: list[tuple[str, str]], comment: str) -> bytes:
    lines = ["ply", "format binary_little_endian 1.0", f"comment {comment}", f"element vertex {n}"]
    lines += [f"property {_TYPE_NAMES[t.lstrip('<')]} {name}" for name, t in fields]
    lines.append("end_header")
    return ("\n".join(lines) + "\n").encode("ascii")


def _plain_records(s: Surfels) -> np.ndarray:
    rec = np.empty(len(s), np.dtype(_PLAIN))
    for k, c in enumerate("xyz"):
        rec[c] = s.positions[:, k]
        rec["u" + c] = s.axis_u[:, k]
        rec["v" + c] = s.axis_v[:, k]
        rec["n" + c] = s.normals[:, k] if s.normals is not None else 0.0
    rgba = np.clip(np.rint(s.colors * 255.0), 0, 255).astype(np.uint8)
    for k, c in enumerate(("red", "green", "blue", "alpha")):
        rec[c] = rgba[:, k]
    rec["radius"] = ellipse_axes(s.axis_u, s.axis_v)[2]
    return rec


def gaussian_records(s: Surfels) -> np.ndarray:
    """The 3DGS vertex records of ``s`` (a structured array with the fields of ``_GS``).

    Examples
    --------
    >>> import numpy as np
    >>> s = Surfels([[0, 0, 0]], [[0.5, 1, 0, 0.5]], [[0.2, 0, 0]], [[0, 0.1, 0]], [[0, 0, 1]])
    >>> r = gaussian_records(s)
    >>> [round(float(r[f][0]), 4) for f in ("f_dc_0", "opacity", "scale_0", "scale_1")]
    [0.0, 0.0, -2.3026, -2.9957]
    """
    e1, e2, s1, s2 = ellipse_axes(s.axis_u, s.axis_v)
    e3 = np.cross(e1, e2)
    if s.normals is not None:
        flip = (e3 * s.normals).sum(1) < 0          # the thin axis along +normal
        e2[flip] *= -1
        e3[flip] *= -1
    sig1, sig2 = SIGMA_REL * s1, SIGMA_REL * s2
    sig3 = THIN_REL * np.minimum(sig1, sig2)
    rec = np.empty(len(s), np.dtype(_GS))
    for k, c in enumerate("xyz"):
        rec[c] = s.positions[:, k]
        rec["n" + c] = s.normals[:, k] if s.normals is not None else 0.0
    for k in range(3):
        rec[f"f_dc_{k}"] = (s.colors[:, k] - 0.5) / SH_C0
    alpha = np.clip(s.colors[:, 3].astype(np.float64), 1e-6, 1 - 1e-6)
    rec["opacity"] = np.log(alpha / (1 - alpha))
    for k, sig in enumerate((sig1, sig2, sig3)):
        rec[f"scale_{k}"] = np.log(np.maximum(sig, 1e-30))
    q = quaternion_from_matrix(np.stack([e1, e2, e3], axis=2))      # columns = local axes
    for k in range(4):
        rec[f"rot_{k}"] = q[:, k]
    return rec


def dumps_surfels(surfels: Surfels, layout: str = "plain") -> bytes:
    """The PLY file of ``surfels`` as bytes (``layout``: ``"plain"`` or ``"3dgs"``).

    Examples
    --------
    >>> s = Surfels([[1, 2, 3]], [[1, 0, 0, 1]], [[0.1, 0, 0]], [[0, 0.1, 0]])
    >>> data = dumps_surfels(s)
    >>> data.splitlines()[3], len(data) - data.index(b"end_header\\n") - 11
    (b'element vertex 1', 56)
    """
    if layout == "plain":
        rec, fields, note = _plain_records(surfels), _PLAIN, "pyafx DIBR surfels"
    elif layout == "3dgs":
        rec, fields, note = gaussian_records(surfels), _GS, "pyafx DIBR surfels as 3D Gaussians"
    else:
        raise FormatError(f"unknown PLY layout {layout!r} (plain or 3dgs)")
    return _header(len(rec), fields, note) + rec.tobytes()


def dump_surfels(surfels: Surfels, path: Path | str, layout: str = "plain") -> None:
    """Write ``surfels`` to ``path`` atomically (see :func:`dumps_surfels`)."""
    data = dumps_surfels(surfels, layout)
    with atomic_write(path, "wb") as f:
        f.write(data)


# ------------------------------------------------------------------- reading
def loads_vertices(data: bytes, where: str = "<bytes>") -> dict[str, np.ndarray]:
    """The ``vertex`` properties of a PLY file: name → (N,) array. Errors start with
    ``where`` (the file name) and say the header line or the body's byte offset.

    Raises
    ------
    FormatError
        Not a PLY file, list properties in ``vertex``, or a body shorter than the
        header claims (checked before anything is allocated).

    Examples
    --------
    >>> loads_vertices(b"ply\\nformat ascii 1.0\\nelement vertex 2\\nproperty float x\\nend_header\\n1\\n2\\n")
    {'x': array([1., 2.], dtype=float32)}
    >>> loads_vertices(b"ply\\nformat ascii 1.0\\nelement vertex two\\nend_header\\n", "a.ply")
    Traceback (most recent call last):
    pyafx.base.errors.FormatError: a.ply: header line 3: cannot read 'element vertex two'
    """
    try:
        return _vertices(data, where)
    except FormatError as e:
        if e.message.startswith(f"{where}:"):
            raise
        raise FormatError(f"{where}: {e.message}") from None


def _vertices(data: bytes, where: str) -> dict[str, np.ndarray]:
    if not data.startswith(b"ply"):
        raise FormatError("not a PLY file (no 'ply' magic)")
    end = data.find(b"end_header")
    if end < 0:
        raise FormatError("PLY header has no end_header")
    nl = data.find(b"\n", end)
    if nl < 0:
        raise FormatError(f"byte {end}: end_header is the file's last line (no newline, no data)")
    body_at = nl + 1
    fmt = None
    elements: list[tuple[str, int, list[tuple[str, str]]]] = []
    for line_no, raw in enumerate(data[:end].decode("ascii", "replace").splitlines()[1:], start=2):
        w = raw.split()
        if not w or w[0] in ("comment", "obj_info"):
            continue
        try:
            if w[0] == "format":
                fmt = w[1]
            elif w[0] == "element":
                n = int(w[2])
                if n > 2**48:                   # past any file; the body checks say "ends early" below it
                    raise FormatError(f"header line {line_no}: element {w[1]!r} declares {n} items, more "
                                      f"than any file holds")
                elements.append((w[1], n, []))
            elif w[0] == "property":
                if not elements:
                    raise FormatError(f"header line {line_no}: PLY property before any element")
                if w[1] == "list":
                    elements[-1][2].append(("list", w[-1]))
                elif w[1] in _PLY_TYPES:
                    elements[-1][2].append((w[2], _PLY_TYPES[w[1]]))
                else:
                    raise FormatError(f"header line {line_no}: unknown PLY property type {w[1]!r}")
        except (IndexError, ValueError):
            raise FormatError(f"header line {line_no}: cannot read {raw.strip()!r}") from None
    for name, _, props in elements:
        names = [p for p, _ in props]
        if dup := sorted({p for p in names if names.count(p) > 1}):
            raise FormatError(f"element {name!r} declares property {dup[0]!r} more than once")
    if fmt not in ("ascii", "binary_little_endian", "binary_big_endian"):
        raise FormatError(f"unknown PLY format {fmt!r}")
    offset, lines = body_at, None
    for name, count, props in elements:
        if any(t == "list" for t, _ in props):
            if name == "vertex":
                raise FormatError("list properties in the vertex element are not supported")
            raise FormatError(f"element {name!r} before vertex has list properties (not supported)")
        if count < 0:
            raise FormatError(f"negative count for element {name!r}")
        if fmt == "ascii":
            if lines is None:
                lines = data[body_at:].split(b"\n")
            rows = lines[:count]
            lines = lines[count:]
            if len(rows) < count:
                raise FormatError(f"PLY body has {len(rows)} rows for {count} {name} elements")
            try:
                table = np.array([r.split() for r in rows], dtype=np.float64).reshape(count, len(props))
            except ValueError:
                raise FormatError(f"ascii body from byte {body_at}: the {name} rows are not "
                                  f"{len(props)} numbers each") from None
            cols = {p: table[:, k].astype(t) for k, (p, t) in enumerate(props)}
        else:
            order = "<" if fmt == "binary_little_endian" else ">"
            dt = np.dtype([(p, order + t) for p, t in props])
            need = count * dt.itemsize
            if offset + need > len(data):
                raise FormatError(f"PLY body ends early at byte offset {offset}: {count} {name} elements "
                                  f"need {need} bytes, {len(data) - offset} are left")
            arr = np.frombuffer(data, dt, count, offset)
            offset += need
            cols = {p: arr[p].astype(arr[p].dtype.newbyteorder("=")) for p, _ in props}
        if name == "vertex":
            return cols
    raise FormatError("PLY file has no vertex element")


def load_vertices(path: Path | str) -> dict[str, np.ndarray]:
    """:func:`loads_vertices` of a file."""
    from pyafx.base.io import read_bytes

    return loads_vertices(read_bytes(path), str(path))


def load_surfels(path: Path | str) -> Surfels:
    """Read a plain pyafx surfel PLY back (normals: None when all are zero).

    Examples
    --------
    >>> import tempfile, os
    >>> s = Surfels([[1, 2, 3]], [[1, 0, 0, 1]], [[0.1, 0, 0]], [[0, 0.1, 0]])
    >>> p = os.path.join(tempfile.mkdtemp(), "s.ply"); dump_surfels(s, p)
    >>> load_surfels(p).positions.tolist()
    [[1.0, 2.0, 3.0]]
    """
    v = load_vertices(path)
    missing = [n for n, _ in _PLAIN if n not in v]
    if missing:
        raise FormatError(f"{path}: not a pyafx surfel PLY (missing {', '.join(missing)})")
    def stack(*names):
        return np.stack([v[n] for n in names], axis=1)
    nrm = stack("nx", "ny", "nz")
    return Surfels(stack("x", "y", "z"),
                   stack("red", "green", "blue", "alpha").astype(np.float32) / 255.0,
                   stack("ux", "uy", "uz"), stack("vx", "vy", "vz"),
                   nrm if np.any(nrm) else None)


def _scene_surfels(scene, *, allow_outside: bool, where) -> Surfels:
    """The scene's DIBR samples at t = 0 (FormatError when there are none)."""
    from pyafx.dibr import decode

    surfels = decode(scene, 0.0, base_dir=scene.base_dir, allow_outside=allow_outside)
    if not len(surfels):
        raise FormatError(f"{where}: the scene has no DIBR samples to write as points")
    return surfels


# The codec contract (formats/registry.py): PLY is written from Scenes (their DIBR
# samples); it is not read back as a Scene, so there is no scene-level load/loads.
def dumps(scene, format: str | None = None, *, allow_outside: bool = False, layout: str = "plain") -> bytes:
    """The scene's DIBR samples at t = 0 as PLY bytes (:func:`dumps_surfels` writes
    :class:`~pyafx.drawables.Surfels`)."""
    return dumps_surfels(_scene_surfels(scene, allow_outside=allow_outside, where="scene"), layout)


def dump(scene, path: Path | str, format: str | None = None, *, allow_outside: bool = False,
         layout: str = "plain") -> None:
    """``pyafx convert scene.bt out.ply``: the scene's DIBR samples at t = 0 as PLY
    (:func:`dump_surfels` writes :class:`~pyafx.drawables.Surfels`)."""
    dump_surfels(_scene_surfels(scene, allow_outside=allow_outside, where=path), path, layout)


__all__ = ["dump", "dumps", "dump_surfels", "dumps_surfels", "load_vertices", "loads_vertices",
           "load_surfels", "gaussian_records", "ellipse_axes", "quaternion_from_matrix", "SH_C0",
           "THIN_REL", "SIGMA_REL"]
