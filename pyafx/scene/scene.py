"""The :class:`Scene`: root nodes, ROUTEs, timed BIFS commands and file header data."""

from __future__ import annotations

import numpy as np

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator

from pyafx.base.errors import Location
from pyafx.scene.fields import bind_commands_equal, coerce, values_equal
from pyafx.scene import xreplace
from pyafx.scene.node import Node, nodes_equal, walk


@dataclass
class Route:
    """``ROUTE from_node.from_field TO to_node.to_field``."""

    from_node: Node
    from_field: str
    to_node: Node
    to_field: str
    location: Location | None = None
    name: str | None = None     # BT ``DEF R1 ROUTE ...``: commands can name it
    #: ``(PROTO instance, its field)`` as the file wrote an end that the parser took
    #: through the instance to the body field IS'd to it (writers write this back).
    from_alias: tuple | None = None
    to_alias: tuple | None = None


@dataclass
class KeptRoute:
    """A ROUTE read liberally that names an event no table declares (or a DEF name no
    node has): kept so writers give it back, never run.

    Each end is a node (or, when no DEF defined it, the name as written) and a field.
    """

    from_node: "Node | str"
    from_field: str
    to_node: "Node | str"
    to_field: str
    location: Location | None = None
    name: str | None = None
    reason: str = ""
    #: Valid but not run by pyafx (an end on a PROTO field its body binds to nothing, an
    #: event relay the expansion has no node for): validation warns, not errs.
    inert: bool = False


@dataclass
class Command:
    """One BIFS command of a timed block (``AT <ms> { ... }``).

    Attributes
    ----------
    kind : str
        ``'replace_field'`` (``REPLACE N.f BY value``), ``'replace_indexed'``
        (``REPLACE N.f[i] BY value``), ``'replace_node'`` (``REPLACE N BY node``),
        ``'insert'`` (``INSERT AT N.f[i] node``; index -1 appends, as ``APPEND TO``),
        ``'delete'`` (``DELETE N``), ``'delete_indexed'`` (``DELETE N.f[i]``),
        ``'insert_route'`` / ``'delete_route'``, ``'replace_scene'``, ``'xreplace'``
        (GPAC's extended replace ``XREPLACE N.f[i].g BY value``: see :mod:`pyafx.scene.xreplace`;
        ``index`` None replaces the whole field, -1 its last value).
    target : Node or None
        The node named by the command.
    field : str or None
    index : int or None
    value : Any
        The field value (canonical form), a node, a Route, or a Scene body.
    """

    kind: str
    target: Node | None = None
    field: str | None = None
    index: int | None = None
    value: Any = None
    location: Location | None = None
    route_name: str | None = None
    #: ``(PROTO instance, its field)`` as the file wrote a target that the parser took
    #: through the instance to the body field IS'd to it (writers write this back).
    target_alias: tuple | None = None
    #: ``'xreplace'``: ``(node, field)`` whose value at run time is the index (``N.f[M.g]``)
    index_from: tuple | None = None
    #: ``'xreplace'``: the field of the MFNode child at the index that is replaced (``N.f[i].g``)
    child_field: str | None = None
    #: ``'xreplace'``: ``(node, field)`` whose value at run time is the new value (``BY M.g``);
    #: ``value`` is then None
    value_from: tuple | None = None


@dataclass
class CommandBlock:
    """Commands that apply together at ``time_ms`` (milliseconds of scene time)."""

    time_ms: float
    commands: list[Command]
    location: Location | None = None
    stream_id: int | None = None   # BT ``AT 0 IN 5``: the scene stream (ES id) carrying it
    rap: bool = False              # BT ``RAP AT ...``: a random access point


@dataclass
class Descriptor:
    """An MPEG-4 object descriptor in BT text (``InitialObjectDescriptor { ... }``).

    Kept as an ordered tree of ``(key, value)`` items, where a value is a raw token
    string, a nested :class:`Descriptor`, or a list of descriptors / tokens, so it
    can be written back unchanged.
    """

    type_name: str
    items: list[tuple[str, Any]] = field(default_factory=list)

    def get(self, key: str, default=None):
        for k, v in self.items:
            if k.lower() == key.lower():
                return v
        return default

    def canonical(self):
        """A form two spellings of one descriptor share: keys case-folded (BT has both
        ``ES_ID`` and ``es_id``), a single nested descriptor the same as a list of one,
        numbers by value. Used to compare descriptors read from BT and from XMT-A.

        Examples
        --------
        >>> a = Descriptor("ObjectDescriptor", [("objectDescriptorID", "10"),
        ...                                     ("esDescr", [Descriptor("ES_Descriptor", [("ES_ID", "20")])])])
        >>> b = Descriptor("ObjectDescriptor", [("objectDescriptorID", "10"),
        ...                                     ("esDescr", Descriptor("ES_Descriptor", [("es_id", "20")]))])
        >>> a.canonical() == b.canonical()
        True
        """
        return (self.type_name, tuple((k.lower(), _canonical_value(v)) for k, v in self.items))


@dataclass
class Scene:
    """A parsed scene.

    Attributes
    ----------
    roots : list of Node
        Top-level nodes, in file order.
    routes : list of Route
    commands : list of CommandBlock
        Timed BIFS commands (BT), sorted by time as read.
    format : str
        The codec it was read from, named as the file extension: ``'bt'``, ``'xmt'``,
        ``'wrl'`` (VRML97), ``'x3dv'`` (X3D classic), ``'x3d'`` (X3D XML), ``'gltf'``;
        an MP4's BIFS scene reads as ``'bt'``. :attr:`is_x3d` tells the X3D node set.
    path : Path or None
        The file it came from (URLs resolve relative to its folder).
    x3d_version, profile, components, metas :
        X3D header statements (kept for writing back).
    iod : Descriptor or None
        The BT ``InitialObjectDescriptor``.
    warnings : list of str
        Things accepted but ignored (``Text`` nodes, dropped commands, ...).
    protos : list of str
        The file's top-level PROTO and EXTERNPROTO declarations, as written (written back
        before the nodes, so instances read back the same).
    proto_structures : list of ProtoStructure
        The top-level declarations a binary scene (MP4) codes, decoded (interface, body,
        IS bindings): what the BIFS writer codes when there is no text.
    weight_tracks : list
        Keyframed MorphShape weights (:mod:`pyafx.scene.timeline` bindings), e.g. from glTF.
    container : dict or None
        What a binary container said beyond the scene (MP4: profiles, streams,
        access-unit times), for ``pyafx info``.
    """

    roots: list[Node] = field(default_factory=list)
    routes: list[Route] = field(default_factory=list)
    commands: list[CommandBlock] = field(default_factory=list)
    format: str = "wrl"
    path: Path | None = None
    x3d_version: str = "3.0"
    profile: str | None = None
    components: list[tuple[str, str]] = field(default_factory=list)
    metas: list[tuple[str, str]] = field(default_factory=list)
    iod: Descriptor | None = None
    warnings: list[str] = field(default_factory=list)
    weight_tracks: list = field(default_factory=list)
    protos: list[str] = field(default_factory=list)
    proto_structures: list = field(default_factory=list)
    container: dict | None = None
    #: ROUTEs naming unknown events, read liberally (kept, written back, not run).
    kept_routes: list = field(default_factory=list)
    #: X3D ``UNIT category name factor`` statements, as ``(category, name, factor text)``.
    units: list = field(default_factory=list)
    #: X3D ``IMPORT`` / ``EXPORT`` statements, as written (``IMPORT I.A AS B``).
    import_export: list = field(default_factory=list)

    @property
    def is_x3d(self) -> bool:
        """Read from X3D (classic ``.x3dv`` or XML ``.x3d``): X3D's node set and rules."""
        return self.format in ("x3dv", "x3d")

    @property
    def base_dir(self) -> Path:
        """The folder URLs in the scene are relative to."""
        return self.path.parent if self.path is not None else Path.cwd()

    def nodes(self) -> Iterator[Node]:
        """Every node of the scene graph (each shared node once), depth first.

        Nodes that only appear in timed commands are included after the graph.
        """
        yield from walk(self.roots + [c.value for b in self.commands for c in b.commands
                                      if isinstance(c.value, Node)])

    def defs(self) -> dict[str, Node]:
        """DEF name → node, for every named node."""
        return {n.def_name: n for n in self.nodes() if n.def_name}

    def find(self, def_name: str) -> Node:
        """The node with this DEF name (``KeyError`` if none)."""
        d = self.defs()
        if def_name not in d:
            raise KeyError(f"no node named {def_name!r} (DEF names: {', '.join(sorted(d)) or 'none'})")
        return d[def_name]

    def __eq__(self, other: object) -> bool:
        """Same graph, routes, commands and weight tracks (values exactly; DEF names not)."""
        if not isinstance(other, Scene):
            return NotImplemented
        if len(self.roots) != len(other.roots) or not all(
                nodes_equal(a, b) for a, b in zip(self.roots, other.roots)):
            return False
        if len(self.routes) != len(other.routes):
            return False
        for a, b in zip(self.routes, other.routes):
            if (a.from_field, a.to_field) != (b.from_field, b.to_field) or not (
                    nodes_equal(a.from_node, b.from_node) and nodes_equal(a.to_node, b.to_node)):
                return False
        if len(self.commands) != len(other.commands):
            return False
        for ba, bb in zip(self.commands, other.commands):
            if (ba.time_ms, ba.stream_id, ba.rap) != (bb.time_ms, bb.stream_id, bb.rap) or \
                    len(ba.commands) != len(bb.commands):
                return False
            if not all(commands_equal(ca, cb) for ca, cb in zip(ba.commands, bb.commands)):
                return False
        if [_kept_key(r) for r in self.kept_routes] != [_kept_key(r) for r in other.kept_routes]:
            return False
        if (self.units, self.import_export) != (other.units, other.import_export):
            return False
        return _tracks_equal(self.weight_tracks, other.weight_tracks)

    __hash__ = None  # mutable


def _kept_key(r: KeptRoute) -> tuple:
    def end(n):
        return n if isinstance(n, str) else n.decl.name
    return end(r.from_node), r.from_field, end(r.to_node), r.to_field


def _tracks_equal(a: list, b: list) -> bool:
    """Keyframed weights (glTF animations) bound to the same MorphShapes with the same keys."""
    if len(a) != len(b):
        return False
    for ta, tb in zip(a, b):
        ka, kb = ta.track, tb.track
        if ta.animation != tb.animation or ka.interpolation != kb.interpolation or \
                not nodes_equal(ta.target, tb.target) or \
                not (np.array_equal(ka.times_s, kb.times_s) and np.array_equal(ka.values, kb.values)):
            return False
    return True


def _canonical_value(v):
    if isinstance(v, Descriptor):
        return (v.canonical(),)
    if isinstance(v, list):
        return tuple(x for item in v for x in (_canonical_value(item) if isinstance(item, Descriptor)
                                               else (_canonical_value(item),)))
    text = str(v).strip()
    try:
        return int(text, 0)
    except ValueError:
        return text.lower() if text.lower() in ("true", "false") else text


def commands_equal(a: Command, b: Command) -> bool:
    """Same kind, field, index, target (structurally) and value."""
    if (a.kind, a.field, a.index, a.child_field) != (b.kind, b.field, b.index, b.child_field):
        return False
    for x, y in ((a.index_from, b.index_from), (a.value_from, b.value_from)):
        if (x is None) != (y is None) or x is not None and (x[1] != y[1] or not nodes_equal(x[0], y[0])):
            return False
    if a.kind == "xreplace":
        return nodes_equal(a.target, b.target) and _xreplace_values_equal(a, b)
    return nodes_equal(a.target, b.target) and _command_values_equal(a, b)


def _xreplace_values_equal(a: Command, b: Command) -> bool:
    va, vb = a.value, b.value
    if va is None or vb is None:
        return va is vb
    ft = xreplace.value_type(a)
    if ft.kind == "node":
        if ft.multi:
            return len(va) == len(vb) and all(nodes_equal(x, y) for x, y in zip(va, vb))
        return nodes_equal(va, vb)
    try:
        return values_equal(ft, coerce(ft, va), coerce(ft, vb))
    except Exception:
        return False


def _command_values_equal(a: Command, b: Command) -> bool:
    va, vb = a.value, b.value
    if va is None or vb is None:
        return va is vb
    if isinstance(va, Route) or isinstance(vb, Route):
        return (isinstance(va, Route) and isinstance(vb, Route) and va.from_field == vb.from_field
                and va.to_field == vb.to_field and nodes_equal(va.from_node, vb.from_node)
                and nodes_equal(va.to_node, vb.to_node))
    if isinstance(va, Node) or isinstance(vb, Node):
        return nodes_equal(va, vb)
    if isinstance(va, list) and va and isinstance(va[0], Node):
        return len(va) == len(vb) and all(nodes_equal(x, y) for x, y in zip(va, vb))
    if a.kind in ("od_update", "od_remove", "esd_update", "esd_remove"):
        # descriptors (and OD / ES ids) as BT and XMT-A both spell them
        return _canonical_value(va) == _canonical_value(vb) and \
            _canonical_value(a.route_name or "") == _canonical_value(b.route_name or "")
    if a.target is not None and a.field and a.field in a.target.decl.fields:
        fd = a.target.decl.fields[a.field]
        ft = fd.type.sf if a.kind in ("replace_indexed", "insert") else fd.type
        try:
            # Canonical forms first: a reader may keep [0.65] where another has float32 0.65.
            return values_equal(ft, coerce(ft, va), coerce(ft, vb))
        except Exception:
            return False
    return va == vb


bind_commands_equal(commands_equal)
