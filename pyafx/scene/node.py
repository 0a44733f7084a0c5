"""Nodes whose interfaces are data.

Every node type is declared once as a small table in the VRML interface syntax
(see :mod:`pyafx.scene.nodes`)::

    NODE MorphShape : SF3DNode SF2DNode SFShapeNode
      exposedField SFInt32     morphID      0    [0,1023]
      exposedField SFShapeNode baseShape    NULL
      exposedField MFShapeNode targetShapes []
      exposedField MFFloat     weights      []

Parsing, writing, defaults, ``repr``, range checks and node-type checks all read
these tables; there is no per-node code.
"""

from __future__ import annotations

import copy
import re
from collections import deque
from dataclasses import dataclass, field
from itertools import repeat
from typing import Any, Callable, Iterator

import numpy as np

from pyafx.base.errors import Location
from pyafx.scene.fields import (ACCESS_ALIASES, FIELD_TYPES, FieldType, bind_node_type, coerce, empty_value, field_type,
                     values_equal)


@dataclass(frozen=True)
class Range:
    """Closed/open numeric bounds for every number of a field's values."""

    lo: float
    hi: float
    lo_open: bool = False
    hi_open: bool = False

    def contains(self, arr) -> np.ndarray:
        a = np.asarray(arr, dtype=np.float64)
        ok_lo = a > self.lo if self.lo_open else a >= self.lo
        ok_hi = a < self.hi if self.hi_open else a <= self.hi
        return ok_lo & ok_hi

    def __str__(self) -> str:
        def f(x):
            return "-inf" if x == -np.inf else "+inf" if x == np.inf else f"{x:g}"
        return f"{'(' if self.lo_open else '['}{f(self.lo)}, {f(self.hi)}{')' if self.hi_open else ']'}"


@dataclass(frozen=True)
class EnumCodec:
    """Names ↔ integer codes for an MFInt32 field that X3D spells with strings."""

    name: str
    decode: Callable[[str], int]
    encode: Callable[[int], str]


@dataclass(frozen=True)
class FieldDecl:
    """One row of a node interface table (immutable: copies of a scene share it)."""

    def __deepcopy__(self, memo):
        return self

    access: str          # 'field' | 'exposedField' | 'eventIn' | 'eventOut'
    type: FieldType
    name: str
    default: Any
    ndt: str | None = None        # allowed node data type for SF/MFNode fields
    range: Range | None = None
    enum: EnumCodec | None = None
    always_write: bool = False    # written even when equal to the default
    url: bool = False             # an MPEG-4 URL (MFURL/SFURL): BT also writes OD ids as od:N or N
    unknown: bool = False         # read liberally: no table declares it (kept, written back, unused)

    @property
    def is_event(self) -> bool:
        return self.access in ("eventIn", "eventOut")

    @property
    def settable(self) -> bool:
        """May be changed at run time (ROUTE target, BIFS REPLACE command)."""
        return self.access in ("exposedField", "eventIn")


@dataclass
class NodeDecl:
    """A node type: its name, node data types and field table (in declaration order)."""

    name: str
    ndts: frozenset[str]
    fields: dict[str, FieldDecl]
    family: str = ""
    ignored: bool = False      # accepted and ignored with a warning (Text, FontStyle)
    x3d_only: bool = False
    #: For a node whose file declares more fields (a Script's interface) or an unresolved
    #: EXTERNPROTO: the registered declaration it extends (None: a registered type).
    base: "NodeDecl | None" = None

    # A registered type is one object for the whole process: copies and pickles of a
    # scene refer to it, so that ``dynamic`` and the identity of its rows (which tells a
    # file's declared fields from the table's) survive them.
    def __deepcopy__(self, memo):
        if not self.dynamic:
            return self
        new = copy.copy(self)
        new.fields = dict(self.fields)   # the rows themselves are immutable: shared
        memo[id(self)] = new
        return new

    def __reduce__(self):
        if not self.dynamic:
            return _registered_decl, (self.name,)
        # rows shared with the base are pickled by name, to be shared again when loaded
        base = self.base.fields if self.base is not None else {}
        rows = [f.name if base.get(f.name) is f else f for f in self.fields.values()]
        attrs = {k: v for k, v in vars(self).items() if k != "fields"}
        return _rebuilt_decl, (attrs, rows)

    @property
    def dynamic(self) -> bool:
        """Declared by the file it was read from, not registered in NODE_TYPES."""
        return NODE_TYPES.get(self.name) is not self

    @property
    def unknown(self) -> bool:
        """A node type no table declares, read liberally (kept and written back, never drawn)."""
        return self.family == "unknown"

    def unknown_fields(self) -> Iterator["FieldDecl"]:
        """Fields the file gave that no table declares (read liberally), in order."""
        return (f for f in self.fields.values() if f.unknown)

    def declared_fields(self) -> Iterator["FieldDecl"]:
        """Fields the file itself declared (a Script's interface), in order.

        A declaration may reuse a name the table also has (X3D 3 scripts declare the
        ``metadata`` X3D 4 gave Script; an interface field may be called ``field``): the
        file's row replaces the table's, so it is told apart by identity, not by name.
        """
        base = self.base.fields if self.base is not None else {}
        return (f for f in self.fields.values() if base.get(f.name) is not f)

    def data_fields(self) -> Iterator[FieldDecl]:
        """Fields that hold data (not pure events), in table order."""
        return (f for f in self.fields.values() if not f.is_event)


#: Node types whose instances declare fields of their own (``field SFFloat x 1`` in the
#: classic encodings, ``<field>`` in XML): a Script's interface, an X3D shader's uniforms.
EXTENSIBLE = frozenset({"Script", "ComposedShader", "PackagedShader", "ShaderProgram"})

def _registered_decl(name: str) -> "NodeDecl":
    """The process's registered declaration of ``name`` (what a pickled one becomes; in a
    fresh process, importing this module imports the ``pyafx`` package first, which fills
    :data:`NODE_TYPES`)."""
    return NODE_TYPES[name]


def _rebuilt_decl(attrs: dict, rows: list) -> "NodeDecl":
    """A pickled file-declared type: ``rows`` holds its own rows and, by name, its base's."""
    base = attrs["base"].fields if attrs.get("base") is not None else {}
    fields = {}
    for r in rows:
        f = base[r] if isinstance(r, str) else r
        fields[f.name] = f
    return NodeDecl(fields=fields, **attrs)


#: Every known node type by name (filled by :mod:`pyafx.scene.nodes`).
NODE_TYPES: dict[str, NodeDecl] = {}
#: Enum codecs by name (filled by the node families that use them).
ENUMS: dict[str, EnumCodec] = {}

_RANGE_RE = re.compile(r"([\[(])\s*([^,\s]+)\s*,\s*([^\])\s]+)\s*([\])])\s*$")


def _parse_bound(s: str) -> float:
    s = s.strip()
    if s in ("+I", "I", "+inf", "inf"):
        return np.inf
    if s in ("-I", "-inf"):
        return -np.inf
    return float(s)


def parse_default(ft: FieldType, text: str):
    """Parse a default value as written in an interface table (a tiny subset of VRML)."""
    text = text.strip()
    if ft.kind == "commands":
        return []
    if ft.kind == "node":
        if text not in ("NULL", "[]", ""):
            raise ValueError(f"node default must be NULL or [], got {text!r}")
        return empty_value(ft)
    if ft.kind == "string":
        items = re.findall(r'"((?:[^"\\]|\\.)*)"', text)
        items = [re.sub(r"\\(.)", r"\1", s) for s in items]
        return items if ft.multi else (items[0] if items else "")
    if ft.kind == "image":
        nums = [int(t, 0) for t in text.split()]
        w, h, c = nums[:3]
        return np.zeros((h, w, max(c, 1)), np.uint8)
    body = text.strip("[]").replace(",", " ").split()
    if ft.kind == "bool":
        vals = [t == "TRUE" for t in body]
    else:
        vals = [float(t) for t in body]
    if not ft.multi and ft.width == 1:
        return coerce(ft, vals[0] if ft.kind != "bool" else vals[0])
    return coerce(ft, np.array(vals, dtype=np.float64 if ft.kind != "bool" else bool))


def declare(table: str, family: str = "", **flags) -> list[NodeDecl]:
    """Parse interface tables and register the node types they declare.

    Row syntax: ``access Type name default [range] [enum=NAME] [!write]``;
    a node header is ``NODE Name : NDT1 NDT2 ...`` (optionally ``[ignored]``,
    ``[x3d]``).

    Examples
    --------
    >>> d = declare('''
    ... NODE Demo_ : SF3DNode
    ...   exposedField SFFloat size 1 [0,+I]
    ... ''')[0]
    >>> d.fields["size"].default, str(d.fields["size"].range)
    (1.0, '[0, +inf]')
    >>> _ = NODE_TYPES.pop("Demo_")
    """
    decls: list[NodeDecl] = []
    current: NodeDecl | None = None
    for raw in table.splitlines():
        line = raw.split("#", 1)[0].rstrip() if "#" in raw and '"' not in raw else raw.rstrip()
        if not line.strip():
            continue
        words = line.split()
        if words[0] == "NODE":
            name = words[1]
            opts = set(w.strip("[]") for w in words if w.startswith("["))
            ndts = frozenset(w for w in words[3:] if not w.startswith("[")) | {"SFWorldNode"}
            current = NodeDecl(name, ndts, {}, family=family,
                               ignored="ignored" in opts, x3d_only="x3d" in opts, **flags)
            decls.append(current)
            NODE_TYPES[name] = current
            continue
        if current is None:
            raise ValueError(f"field row before NODE header: {raw!r}")
        access = ACCESS_ALIASES.get(words[0], words[0])
        ft, ndt = field_type(words[1])
        fname = words[2]
        rest = line.split(None, 3)[3] if len(words) > 3 else ""
        always = "!write" in rest
        rest = rest.replace("!write", "")
        enum = None
        m = re.search(r"enum=(\w+)", rest)
        if m:
            enum = ENUMS[m.group(1)]
            rest = rest[:m.start()] + rest[m.end():]
        rng = None
        m = _RANGE_RE.search(rest)
        if m and "," in m.group(0):
            rng = Range(_parse_bound(m.group(2)), _parse_bound(m.group(3)),
                        m.group(1) == "(", m.group(4) == ")")
            rest = rest[:m.start()]
        if access in ("eventIn", "eventOut"):
            default = None
        else:
            default = parse_default(ft, rest)
        current.fields[fname] = FieldDecl(access, ft, fname, default, ndt, rng, enum, always)
    return decls


@dataclass
class ProtoInstance:
    """A PROTO instance as written, kept on the root node of its expanded body.

    The scene graph holds the expansion (built-in nodes, so everything downstream
    works unchanged); writers use this to write ``Name { field value ... }`` back.

    Attributes
    ----------
    name : str
        The PROTO's name.
    interface : dict of FieldDecl
        The PROTO's interface, in declaration order.
    values : dict
        The field values the instance gave (the others take the interface defaults).
    is_map : dict
        Interface field → ``[(body node, field), ...]`` bound to it with IS (ROUTEs to
        the instance's own fields go there).
    """

    name: str
    interface: dict
    values: dict
    is_map: dict


@dataclass
class ProtoStructure:
    """A PROTO or EXTERNPROTO declaration as the BIFS writer codes it (14496-11 §8.6.3):
    the interface in order, then the URLs of an EXTERNPROTO or the body: its sub-PROTOs,
    nodes (parsed with the interface defaults) and ROUTEs, and which body fields are IS
    bound to which interface field.

    Attributes
    ----------
    name : str
    interface : dict of FieldDecl
    urls : list of str or None
        An EXTERNPROTO's URLs (None: a PROTO with a body).
    protos : list of ProtoStructure
        The body's own PROTO declarations.
    body : list of Node
    routes : list of Route
        The body's ROUTEs (ends on a nested instance's field keep it as their alias).
    is_map : dict
        Interface field → ``[(body node, field), ...]``; a nested instance's field is
        named on its root node.
    """

    name: str
    interface: dict
    urls: list[str] | None = None
    protos: list["ProtoStructure"] = field(default_factory=list)
    body: list[Node] = field(default_factory=list)
    routes: list = field(default_factory=list)
    is_map: dict = field(default_factory=dict)


class ProtoNames(list):
    """An ``INSERTPROTO`` command's value as a binary scene's reader gives it: the names of
    the PROTOs it declares, with their :class:`ProtoStructure` (``structures``) for writers."""

    def __init__(self, names=(), structures=()):
        super().__init__(names)
        self.structures = list(structures)


def _copy_default(v):
    if isinstance(v, np.ndarray):
        return v.copy()
    if isinstance(v, list):
        return list(v)
    return v


class Node:
    """A scene-graph node: a type from :data:`NODE_TYPES` plus explicitly set fields.

    Unset fields read as their declared default. Field values are held in the
    canonical form of :mod:`pyafx.scene.fields` (numpy arrays for numeric lists).

    Parameters
    ----------
    type_name : str
        A declared node type.
    def_name : str, optional
        The DEF name.
    **fields
        Field values, converted with :func:`~pyafx.scene.fields.coerce`.

    Examples
    --------
    >>> import pyafx.scene.nodes  # registers the node tables
    >>> m = Node("MorphShape", def_name="FACE", weights=[0.25, 0.75])
    >>> m.weights.dtype, m.morphID
    (dtype('float32'), 0)
    >>> m
    Node('MorphShape', def_name='FACE', weights=[0.25 0.75])
    """

    __slots__ = ("decl", "values", "def_name", "location", "field_locations", "proto_name", "proto",
                 "__weakref__")

    def __init__(self, type_name: "str | NodeDecl", def_name: str | None = None, **fields):
        decl = type_name if isinstance(type_name, NodeDecl) else NODE_TYPES.get(type_name)
        if decl is None:
            raise KeyError(f"unknown node type {type_name!r}")
        object.__setattr__(self, "decl", decl)
        object.__setattr__(self, "values", {})
        object.__setattr__(self, "def_name", def_name)
        object.__setattr__(self, "location", None)
        object.__setattr__(self, "field_locations", {})
        object.__setattr__(self, "proto_name", None)
        # The root of an expanded PROTO instance: the instance as the file wrote it.
        object.__setattr__(self, "proto", None)
        for k, v in fields.items():
            self.set(k, v)

    @property
    def type_name(self) -> str:
        return self.decl.name

    def field_decl(self, name: str) -> FieldDecl:
        try:
            return self.decl.fields[name]
        except KeyError:
            raise AttributeError(f"{self.decl.name} has no field {name!r}") from None

    def get(self, name: str):
        """The field's value (its default when unset)."""
        v = self.values.get(name, _MISSING)
        if v is _MISSING:
            fd = self.field_decl(name)
            if fd.is_event:
                raise AttributeError(f"{self.decl.name}.{name} is an {fd.access}, it holds no value")
            return _copy_default(fd.default)
        return v

    def set(self, name: str, value, location: Location | None = None) -> None:
        """Set a field, converting ``value`` to its canonical form."""
        fd = self.field_decl(name)
        if fd.is_event:
            raise AttributeError(f"{self.decl.name}.{name} is an {fd.access}, it cannot hold a value")
        self.values[name] = coerce(fd.type, value)
        if location is not None:
            self.field_locations[name] = location

    def is_set(self, name: str) -> bool:
        return name in self.values

    def __getattr__(self, name: str):
        if name.startswith("__"):
            raise AttributeError(name)
        if name in _LAZY_SLOTS:
            # A slot :func:`trusted_nodes` left unset: its default, kept from now on.
            v = {} if name in ("values", "field_locations") else None
            object.__setattr__(self, name, v)
            return v
        return self.get(name)

    def __setattr__(self, name: str, value) -> None:
        if name in Node.__slots__:
            object.__setattr__(self, name, value)
        else:
            self.set(name, value)

    def children_nodes(self) -> Iterator[tuple[str, int | None, "Node"]]:
        """``(field name, index or None, child)`` for every node-valued field value."""
        for name, fd in self.decl.fields.items():
            if fd.type.kind != "node" or name not in self.values:
                continue
            v = self.values[name]
            if fd.type.multi:
                for i, c in enumerate(v):
                    yield name, i, c
            elif v is not None:
                yield name, None, v

    def label(self) -> str:
        """``MorphShape 'FACE'`` — the type with its DEF name, for node paths."""
        return f"{self.decl.name} '{self.def_name}'" if self.def_name else self.decl.name

    def __repr__(self) -> str:
        parts = [repr(self.decl.name)]
        if self.def_name:
            parts.append(f"def_name={self.def_name!r}")
        for name, v in self.values.items():
            if isinstance(v, np.ndarray):
                s = np.array2string(v.reshape(-1) if v.ndim <= 2 and v.size <= 12 else v,
                                    threshold=12, edgeitems=3, separator=" ")
                if v.size > 12:
                    s = f"<{v.dtype} array {v.shape}>"
            elif isinstance(v, Node):
                s = v.label()
            elif isinstance(v, list) and v and isinstance(v[0], Node):
                s = f"[{len(v)} nodes]"
            else:
                s = repr(v)
            parts.append(f"{name}={s}")
        return f"Node({', '.join(parts)})"


_MISSING = object()
#: Slots that :func:`trusted_nodes` leaves unset (``Node.__getattr__`` gives their defaults).
_LAZY_SLOTS = frozenset({"values", "def_name", "location", "field_locations", "proto_name", "proto"})
_SLOT = {name: Node.__dict__[name].__set__ for name in Node.__slots__ if name != "__weakref__"}


def reader_node(decl: NodeDecl, def_name: str | None, location: Location | None) -> Node:
    """``Node(decl, def_name)`` with its location, every slot set, for text readers that
    make one per node of a file (``Node()`` routes each slot through ``object.__setattr__``
    and checks its type argument; here ``decl`` is a declaration already).

    Examples
    --------
    >>> import pyafx.scene.nodes  # registers the node tables
    >>> n = reader_node(NODE_TYPES["Box"], "B", None)
    >>> n.def_name, n.values, n.field_locations, n.proto, nodes_equal(n, Node("Box"))
    ('B', {}, {}, None, True)
    """
    n = _new_node(Node)
    _set_decl(n, decl)
    _set_values(n, {})
    _set_def_name(n, def_name)
    _set_location(n, location)
    _set_field_locations(n, {})
    _set_proto_name(n, None)
    _set_proto(n, None)
    return n


_new_node = object.__new__
(_set_decl, _set_values, _set_def_name, _set_location, _set_field_locations, _set_proto_name,
 _set_proto) = (_SLOT[k] for k in ("decl", "values", "def_name", "location", "field_locations", "proto_name",
                                   "proto"))


def trusted_nodes(decls: list[NodeDecl], def_names: dict[int, str] | None = None) -> list[Node]:
    """Nodes built in bulk for decoders that make many thousands of small ones (BIFS).

    ``Node(...)`` sets seven slots and converts every value; this sets the type only,
    and the DEF names ``def_names`` gives (node index → name). The other slots read as
    their defaults until first set (``values``: a new empty dict); give the nodes their
    fields with :func:`trusted_values`.

    Examples
    --------
    >>> import pyafx.scene.nodes  # registers the node tables
    >>> a, b = trusted_nodes([NODE_TYPES["Sphere"]] * 2, {0: "B"})
    >>> trusted_values([b], [{"radius": 2.0}])
    >>> a.def_name, a.location, a.values, b.type_name, b.radius, b.def_name
    ('B', None, {}, 'Sphere', 2.0, None)
    """
    nodes = list(map(object.__new__, repeat(Node, len(decls))))
    deque(map(_SLOT["decl"], nodes, decls), 0)
    if def_names:
        set_name = _SLOT["def_name"]
        for i, name in def_names.items():
            set_name(nodes[i], name)
    return nodes


def trusted_values(nodes: list[Node], values: list[dict]) -> None:
    """Give each node its field dict, values already in canonical form (no ``coerce``,
    not copied): the second half of :func:`trusted_nodes`.

    Examples
    --------
    >>> import pyafx.scene.nodes  # registers the node tables
    >>> (m,) = trusted_nodes([NODE_TYPES["Material"]])
    >>> trusted_values([m], [{"shininess": 0.5}])
    >>> m.shininess, m.transparency
    (0.5, 0.0)
    """
    deque(map(_SLOT["values"], nodes, values), 0)


def nodes_equal(a: Node | None, b: Node | None, _memo: set | None = None) -> bool:
    """Structural equality: same types and equal effective field values, recursively.

    DEF names are not compared (a writer may rename shared nodes).
    """
    if a is None or b is None:
        return a is b
    if a.decl is not b.decl and not _same_interface(a.decl, b.decl):
        return False
    memo = _memo if _memo is not None else set()
    key = (id(a), id(b))
    if key in memo:
        return True
    memo.add(key)
    for name, fd in a.decl.fields.items():
        if fd.is_event:
            continue
        if name not in a.values and name not in b.values:
            continue
        va, vb = a.get(name), b.get(name)
        if fd.type.kind == "node":
            if fd.type.multi:
                if len(va) != len(vb) or not all(nodes_equal(x, y, memo) for x, y in zip(va, vb)):
                    return False
            elif not nodes_equal(va, vb, memo):
                return False
        elif not values_equal(fd.type, va, vb):
            return False
    return True


def _same_interface(a: NodeDecl, b: NodeDecl) -> bool:
    """Two file-declared interfaces (Scripts, EXTERNPROTOs) of the same name and rows."""
    if a.name != b.name or not (a.dynamic and b.dynamic) or list(a.fields) != list(b.fields):
        return False
    return all((x.access, x.type) == (y.access, y.type) for x, y in zip(a.fields.values(), b.fields.values()))


def walk(roots, *, unique: bool = True) -> Iterator[Node]:
    """Every node reachable from ``roots`` (depth first; each shared node once)."""
    seen: set[int] = set()
    stack = list(reversed([r for r in roots if r is not None]))
    while stack:
        n = stack.pop()
        if unique:
            if id(n) in seen:
                continue
            seen.add(id(n))
        yield n
        kids = [c for _, _, c in n.children_nodes()]
        stack.extend(reversed(kids))


def field_location(node: Node, fname: str | None):
    """Where ``node.fname`` was written (its own file:line:col), else where the node was.

    The one rule for placing an error on a field, so the validator and the decoders
    name the same place for the same problem.
    """
    return (node.field_locations.get(fname) if fname else None) or node.location


def node_data_type_ok(fd: FieldDecl, child: Node) -> bool:
    """May ``child`` be a value of node field ``fd``?"""
    return fd.ndt is None or fd.ndt in child.decl.ndts


def out_of_place(fd: FieldDecl, child: Node) -> bool:
    """Is ``child`` a value of ``fd`` that takes no part in evaluating or drawing: a node of
    a type read liberally (kept as text), or of a type the field does not allow (an
    Appearance as a ``coord``)? Readers keep both, for writing back, with a warning.

    Examples
    --------
    >>> shape = Node(NODE_TYPES["Shape"])
    >>> out_of_place(shape.decl.fields["geometry"], Node(NODE_TYPES["Box"]))
    False
    >>> out_of_place(shape.decl.fields["geometry"], Node(NODE_TYPES["Appearance"]))
    True
    """
    return child.decl.unknown or not node_data_type_ok(fd, child)


def any_out_of_place(roots) -> bool:
    """Whether a node under ``roots`` holds an :func:`out_of_place` child."""
    for n in walk(roots):
        for fname, _idx, child in n.children_nodes():
            fd = n.decl.fields.get(fname)
            if fd is not None and out_of_place(fd, child):
                return True
    return False


bind_node_type(Node, nodes_equal)

__all__ = ["Node", "field_location", "NodeDecl", "FieldDecl", "ProtoInstance", "ProtoStructure", "ProtoNames", "Range", "EnumCodec",
           "NODE_TYPES", "ENUMS",
           "declare", "nodes_equal", "trusted_nodes", "trusted_values", "walk", "node_data_type_ok",
           "out_of_place", "any_out_of_place", "FIELD_TYPES"]
