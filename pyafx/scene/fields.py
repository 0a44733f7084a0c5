"""VRML97 / MPEG-4 BIFS field types and their numpy representation.

One table (:data:`FIELD_TYPES`) describes every type; conversion, equality,
finiteness checks and text formatting all read it.

Representation
--------------
======================  =====================================================
``SFBool``              ``bool``
``SFInt32``             ``int``
``SFFloat``/``SFTime``  ``float``
``SFVec2f`` … ``SFColorRGBA``  ``(k,) float32`` array
``SFString``            ``str``
``SFImage``             ``(H, W, C) uint8`` array, row 0 = **bottom** (VRML order)
``SFNode``              :class:`~pyafx.scene.node.Node` or ``None``
``MFBool``/``MFInt32``  ``(N,) bool`` / ``(N,) int32``
``MFFloat``             ``(N,) float32``; ``MFTime`` ``(N,) float64``
``MFVec3f`` …           ``(N, k) float32``
``MFString``            ``list[str]``; ``MFNode`` ``list[Node]``
======================  =====================================================
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class FieldType:
    """One VRML field type.

    Attributes
    ----------
    name : str
        ``'MFVec3f'``.
    kind : str
        ``'bool' 'int' 'float' 'string' 'node' 'image'``.
    width : int
        Numbers per value (3 for a Vec3f, 1 for scalars).
    multi : bool
        MF (list) type.
    dtype : numpy dtype or None
        Storage dtype of numeric values.
    """

    name: str
    kind: str
    width: int
    multi: bool
    dtype: np.dtype | None

    @property
    def numeric(self) -> bool:
        return self.kind in ("bool", "int", "float")

    @property
    def sf(self) -> "FieldType":
        """The single-valued type of an MF type (itself for SF types)."""
        return FIELD_TYPES["SF" + self.name[2:]] if self.multi else self


def _table() -> dict[str, FieldType]:
    rows = [
        # name       kind      width dtype
        ("Bool", "bool", 1, np.bool_),
        ("Int32", "int", 1, np.int32),
        ("Float", "float", 1, np.float32),
        ("Time", "float", 1, np.float64),
        ("Double", "float", 1, np.float64),     # X3D
        ("Vec2d", "float", 2, np.float64),      # X3D
        ("Vec3d", "float", 3, np.float64),      # X3D
        ("Vec4d", "float", 4, np.float64),      # X3D
        ("Matrix3f", "float", 9, np.float32),   # X3D (row major, as the file writes it)
        ("Matrix3d", "float", 9, np.float64),   # X3D
        ("Matrix4f", "float", 16, np.float32),  # X3D
        ("Matrix4d", "float", 16, np.float64),  # X3D
        ("Vec2f", "float", 2, np.float32),
        ("Vec3f", "float", 3, np.float32),
        ("Vec4f", "float", 4, np.float32),
        ("Rotation", "float", 4, np.float32),
        ("Color", "float", 3, np.float32),
        ("ColorRGBA", "float", 4, np.float32),
        ("String", "string", 1, None),
        ("Node", "node", 1, None),
    ]
    out: dict[str, FieldType] = {}
    for name, kind, width, dtype in rows:
        dt = np.dtype(dtype) if dtype is not None else None
        out["SF" + name] = FieldType("SF" + name, kind, width, False, dt)
        out["MF" + name] = FieldType("MF" + name, kind, width, True, dt)
    out["SFImage"] = FieldType("SFImage", "image", 1, False, np.dtype(np.uint8))
    # MPEG-4 Storage.storageList: references NODE.field, held as strings ("TR.translation").
    out["SFAttrRef"] = FieldType("SFAttrRef", "string", 1, False, None)
    out["MFAttrRef"] = FieldType("MFAttrRef", "string", 1, True, None)
    # MPEG-4 Conditional.buffer: a list of BIFS commands (scene.Command), run when activated.
    out["SFCommandBuffer"] = FieldType("SFCommandBuffer", "commands", 1, False, None)
    # A field no table declares, read liberally: its value kept as the file wrote it (RawValue).
    out["Opaque"] = FieldType("Opaque", "opaque", 1, False, None)
    return out


@dataclass(frozen=True)
class RawValue:
    """An unknown field's value, kept verbatim so a writer can give it back.

    Attributes
    ----------
    text : str
        The value's source text (``1 2 3``, ``[ "a" "b" ]``, an XML attribute's text).
    syntax : str
        ``'vrml'`` (BT, VRML97, X3D classic: one syntax for values) or ``'xml'``
        (X3D XML / XMT attribute text, no brackets, bare SFString).

    Examples
    --------
    >>> RawValue('[ "a" "b" ]').as_syntax("xml")
    '"a" "b"'
    >>> RawValue("true", "xml").as_syntax("vrml")
    'TRUE'
    >>> RawValue("1 2", "xml") == RawValue("1  2")
    True
    """

    text: str
    syntax: str = "vrml"

    def __eq__(self, other) -> bool:
        # the same value read from XML and from VRML text: equal when each says the same
        # in the other's syntax (white space aside)
        if not isinstance(other, RawValue):
            return NotImplemented
        if self.syntax == other.syntax:
            return self.text.split() == other.text.split()
        return self.as_syntax("vrml").split() == other.as_syntax("vrml").split()

    def __hash__(self) -> int:
        return hash(self.as_syntax("vrml").split().__repr__())

    def as_syntax(self, syntax: str) -> str:
        """The text for ``syntax``: verbatim in its own, converted as a reader would take it."""
        if syntax == self.syntax:
            return self.text
        t = self.text.strip()
        if syntax == "xml":
            if t.startswith("[") and t.endswith("]"):
                t = t[1:-1].strip()
            m = re.fullmatch(r'"((?:[^"\\]|\\.)*)"', t)
            if m:                        # one string: XML writes an SFString bare
                return re.sub(r"\\(.)", r"\1", m.group(1))
            return {"TRUE": "true", "FALSE": "false"}.get(t, t)
        # xml -> vrml
        if re.fullmatch(r"[-+0-9.eE,\s]+|true|false|TRUE|FALSE", t) and t:
            return {"true": "TRUE", "false": "FALSE"}.get(t, t)
        if t.startswith('"'):
            return "[" + t + "]"
        return quote_string(self.text)


#: Every field type by name.
FIELD_TYPES: dict[str, FieldType] = _table()

#: X3D access keywords → VRML97 ones.
ACCESS_ALIASES = {
    "inputOutput": "exposedField",
    "initializeOnly": "field",
    "inputOnly": "eventIn",
    "outputOnly": "eventOut",
}
ACCESS_X3D = {v: k for k, v in ACCESS_ALIASES.items()}


def field_type(name: str) -> tuple[FieldType, str | None]:
    """Resolve a type name as the MPEG-4 templates write it.

    ``SFTextureNode`` → (SFNode, ``'SFTextureNode'``); ``MF3DNode`` → (MFNode,
    ``'SF3DNode'``); plain types → (type, None).

    Examples
    --------
    >>> field_type("MF3DNode")[0].name, field_type("MF3DNode")[1]
    ('MFNode', 'SF3DNode')
    """
    if name in FIELD_TYPES:
        return FIELD_TYPES[name], None
    if name.endswith("Node") and name[:2] in ("SF", "MF"):
        return FIELD_TYPES[name[:2] + "Node"], "SF" + name[2:]
    raise KeyError(f"unknown field type {name!r}")


def empty_value(ft: FieldType):
    """The empty value of an MF type (``[]``) or ``None`` for SFNode."""
    if ft.kind == "node":
        return [] if ft.multi else None
    if ft.kind in ("string", "commands"):
        return []
    shape = (0,) if ft.width == 1 else (0, ft.width)
    return np.zeros(shape, ft.dtype)


def zero_value(ft: FieldType):
    """The value a field of type ``ft`` has when a file gives none: empty for MF types,
    FALSE / "" / 0 / zero vectors / an empty image for SF types, None for SFNode.

    Examples
    --------
    >>> zero_value(field_type("SFVec3f")[0]).tolist(), zero_value(field_type("MFInt32")[0]).tolist()
    ([0.0, 0.0, 0.0], [])
    """
    if ft.multi:
        return coerce(ft, [])
    if ft.kind in ("node", "opaque"):
        return None
    if ft.kind == "commands":
        return coerce(ft, [])
    if ft.kind == "bool":
        return coerce(ft, False)
    if ft.kind == "string":
        return coerce(ft, "")
    if ft.kind == "image":
        return coerce(ft, np.zeros((0, 0, 1), np.uint8))
    return coerce(ft, 0 if ft.width == 1 else [0] * ft.width)


# SFNode / MFNode values are Nodes, which pyafx.scene.node defines on top of this
# module; node.py hands its class and structural equality over when it is imported
# (:func:`bind_node_type`), so this module never imports node.py (no cycle).
_NODE_TYPE: list = []          # [Node class, nodes_equal] once bound


_COMMANDS_EQUAL: list = [lambda a, b: a is b]   # scene.py binds commands_equal


def bind_commands_equal(commands_equal) -> None:
    """Let SFCommandBuffer values compare command by command (called once by
    :mod:`pyafx.scene.scene`, which this module must not import)."""
    _COMMANDS_EQUAL[:] = [commands_equal]


def bind_node_type(node_class: type, nodes_equal) -> None:
    """Let SFNode / MFNode fields accept ``node_class`` and compare with ``nodes_equal``
    (called once by :mod:`pyafx.scene.node`)."""
    _NODE_TYPE[:] = [node_class, nodes_equal]


def _node_class() -> type:
    if not _NODE_TYPE:          # no Node can exist before pyafx.scene.node is imported
        return type("NoNodeYet", (), {})
    return _NODE_TYPE[0]


def coerce(ft: FieldType, value):
    """Convert a user-supplied value to the canonical representation of ``ft``.

    Raises ``TypeError``/``ValueError`` with a short reason when impossible.

    Examples
    --------
    >>> coerce(FIELD_TYPES["MFVec3f"], [[0, 0, 0], [1, 2, 3]]).shape
    (2, 3)
    >>> coerce(FIELD_TYPES["SFBool"], True)
    True
    """
    if ft.kind == "node":
        Node = _node_class()
        if ft.multi:
            items = [] if value is None else (list(value) if isinstance(value, (list, tuple)) else [value])
            for it in items:
                if not isinstance(it, Node):
                    raise TypeError(f"expected nodes, got {type(it).__name__}")
            return items
        if value is not None and not isinstance(value, Node):
            raise TypeError(f"expected a node or None, got {type(value).__name__}")
        return value
    if ft.kind == "opaque":
        if isinstance(value, str):
            return RawValue(value)
        if not isinstance(value, RawValue):
            raise TypeError(f"expected a RawValue, got {type(value).__name__}")
        return value
    if ft.kind == "commands":
        # kept as the same list object: a parser may fill a buffer after the file is read
        items = [] if value is None else value if isinstance(value, list) else list(value)
        if not all(hasattr(c, "kind") and hasattr(c, "target") for c in items):
            raise TypeError("expected a list of BIFS commands")
        return items
    if ft.kind == "string":
        if ft.multi:
            if isinstance(value, str):
                return [value]
            items = list(value)
            if not all(isinstance(s, str) for s in items):
                raise TypeError("expected strings")
            return items
        if not isinstance(value, str):
            raise TypeError(f"expected a string, got {type(value).__name__}")
        return value
    if ft.kind == "image":
        arr = np.asarray(value)
        if arr.ndim == 2:
            arr = arr[:, :, None]
        if arr.ndim != 3 or not (1 <= arr.shape[2] <= 4 or arr.size == 0):
            raise ValueError("SFImage must be an (H, W, C) array with C in 1..4")
        if arr.size == 0:  # an empty image has no components to keep ("0 0 0" in text)
            arr = np.zeros(arr.shape[:2] + (1,), np.uint8)
        return np.ascontiguousarray(arr, dtype=np.uint8)
    # numeric
    if not ft.multi:
        if ft.width == 1:
            if ft.kind == "bool":
                if not isinstance(value, (bool, np.bool_)):
                    raise TypeError(f"expected a boolean, got {value!r}")
                return bool(value)
            if ft.kind == "int":
                if isinstance(value, (bool, np.bool_)) or not float(value).is_integer():
                    raise TypeError(f"expected an integer, got {value!r}")
                v = int(value)
                if not -2**31 <= v < 2**31:
                    raise ValueError(f"{v} does not fit in 32 bits")
                return v
            # Stored at the field's precision so writing and re-reading is exact.
            return float(ft.dtype.type(value))
        arr = np.asarray(value, dtype=np.float64).reshape(-1)
        if arr.shape != (ft.width,):
            raise ValueError(f"{ft.name} needs {ft.width} numbers, got {arr.size}")
        return arr.astype(ft.dtype)
    arr = np.asarray(value)
    if ft.kind == "int":
        if arr.size and arr.dtype.kind == "f" and not np.all(np.mod(arr, 1) == 0):
            raise TypeError(f"{ft.name} needs integers")
        if arr.size and (arr.min() < -2**31 or arr.max() >= 2**31):
            raise ValueError(f"{ft.name} value does not fit in 32 bits")
    if ft.kind == "bool" and arr.size and arr.dtype != np.bool_:
        raise TypeError(f"{ft.name} needs booleans")
    arr = np.ascontiguousarray(arr, dtype=ft.dtype)
    if ft.width == 1:
        return arr.reshape(-1)
    if arr.size % ft.width:
        raise ValueError(f"{ft.name} needs a multiple of {ft.width} numbers, got {arr.size}")
    return arr.reshape(-1, ft.width)


_COMPARING: set[tuple[int, int]] = set()


def values_equal(ft: FieldType, a, b) -> bool:
    """Equality of two canonical values (nodes compared structurally)."""
    if ft.kind == "node":
        nodes_equal = _NODE_TYPE[1]
        if ft.multi:
            return len(a) == len(b) and all(nodes_equal(x, y) for x, y in zip(a, b))
        return nodes_equal(a, b)
    if ft.kind == "commands":
        commands_equal = _COMMANDS_EQUAL[0]     # bound by scene.py (which imports this module)
        # Conditionals may name each other (A's buffer re-routes to B, B's to A): a pair
        # already being compared counts as equal, so the comparison ends.
        key = (id(a), id(b))
        if key in _COMPARING:
            return True
        _COMPARING.add(key)
        try:
            return len(a) == len(b) and all(commands_equal(x, y) for x, y in zip(a, b))
        finally:
            _COMPARING.discard(key)
    if ft.kind in ("string", "opaque") or (ft.numeric and not ft.multi and ft.width == 1):
        return a == b
    a = np.asarray(a)
    b = np.asarray(b)
    return a.shape == b.shape and bool(np.array_equal(a, b))


def finite(ft: FieldType, value) -> bool:
    """True when a float-valued field holds no NaN or infinity."""
    if ft.kind != "float":
        return True
    return bool(np.all(np.isfinite(np.asarray(value, dtype=np.float64))))


def count(ft: FieldType, value) -> int:
    """Number of values in an MF field (1 for SF)."""
    if not ft.multi:
        return 1
    return len(value)


# ---------------------------------------------------------------- formatting
def format_floats(arr: np.ndarray) -> list[str]:
    """Shortest decimal strings that read back to exactly the same float32/float64.

    Tries 6 significant digits first (what most tools print), then more only
    for the values that need them.

    Examples
    --------
    >>> format_floats(np.array([0.1, 1.0, 1/3], np.float32))
    ['0.1', '1', '0.33333334']
    """
    flat = np.asarray(arr).reshape(-1)
    if flat.size == 0:
        return []
    digits = (6, 7, 8, 9) if flat.dtype == np.float32 else (6, 9, 12, 15, 17)
    # Python's own %-formatting and float() over a list: about twice numpy's char.mod
    # and string astype on large arrays (PointTexture colours), the same strings.
    vals = flat.tolist()
    out = list(map("%.6g".__mod__, vals))
    back = np.array(list(map(float, out)), np.float64).astype(flat.dtype)
    bad = np.flatnonzero((back != flat) & ~np.isnan(flat))
    for d in digits[1:]:
        if not len(bad):
            break
        redo = list(map(f"%.{d}g".__mod__, (vals[i] for i in bad)))
        for i, r in zip(bad.tolist(), redo):
            out[i] = r
        back = np.array(list(map(float, redo)), np.float64).astype(flat.dtype)
        bad = bad[back != flat[bad]]
    # NaN/inf keep Python's spelling ('nan', 'inf'); validation rejects them anyway.
    return out


def format_float(x: float, dtype=np.float32) -> str:
    """One float with round-trip precision for ``dtype``."""
    return format_floats(np.array([x], dtype=dtype))[0]


def quote_string(s: str) -> str:
    """A VRML string literal: double quotes, with ``"`` and ``\\`` escaped."""
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'
