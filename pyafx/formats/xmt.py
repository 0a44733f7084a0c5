"""XMT-A, the XML encoding of MPEG-4 BIFS (ISO/IEC 14496-11, ``.xmt``): read and write.

Layout (as GPAC's MP4Box reads and writes it)::

    <XMT-A xmlns="urn:mpeg:mpeg4:xmta:schema:2002">
      <Header> <InitialObjectDescriptor ...> </Header>
      <Body>
        <Replace> <Scene> nodes and ROUTEs </Scene> </Replace>
        <par begin="1.5"> <Replace atNode="N" atField="f" value="..."/> ... </par>
      </Body>
    </XMT-A>

Nodes are :mod:`.xml_nodes` elements in XMT style (node fields as wrapper elements).
``<par begin>`` is in seconds; :class:`~pyafx.scene.scene.CommandBlock` times are
milliseconds. Commands: ``Replace`` / ``Insert`` / ``Delete`` with ``atNode``,
``atField``, ``position`` (``BEGIN``, ``END`` or an index), ``value`` or a child
node, ``atRoute`` or a child ``ROUTE``; a ``Replace`` holding a ``Scene`` replaces
the scene. The InitialObjectDescriptor is kept in the BT form of
:class:`~pyafx.scene.scene.Descriptor` so BT and XMT share one model.

Examples
--------
>>> s = loads('<XMT-A><Body><Replace><Scene><Group><children>'
...           '<Shape DEF="S"><geometry><Box size="1 2 3"/></geometry></Shape>'
...           '</children></Group></Scene></Replace>'
...           '<par begin="0.5"><Replace atNode="S" atField="geometry"><Sphere/></Replace></par>'
...           '</Body></XMT-A>')
>>> s.find("S").geometry.size.tolist(), s.commands[0].time_ms, s.commands[0].commands[0].kind
([1.0, 2.0, 3.0], 500.0, 'replace_field')
>>> loads(dumps(s)) == s
True
"""

from __future__ import annotations

import warnings
from decimal import Decimal
from pathlib import Path

from pyafx.base.errors import ParseError
from pyafx.base.io import atomic_write, read_bytes
from pyafx.scene.fields import coerce
from pyafx.scene.node import Node
from pyafx.scene.scene import Command, CommandBlock, Descriptor, Route, Scene
from pyafx.formats.vrml import _recursion_room
from pyafx.formats.mpeg4_export import DEFAULT_IOD, prepare, restore
from pyafx.formats.vrml_write import assign_names
from pyafx.formats.xml_nodes import NodeReader, NodeWriter, _Scope, attr, format_field_text, parse_field_text
from pyafx.formats.xml_safe import Element, parse_xml

XMT_NAMESPACE = "urn:mpeg:mpeg4:xmta:schema:2002"

#: BT descriptor keys written as XMT ``<Profiles>`` attributes.
_PROFILE_KEYS = ("ODProfileLevelIndication", "sceneProfileLevelIndication", "audioProfileLevelIndication",
                 "visualProfileLevelIndication", "graphicsProfileLevelIndication",
                 "includeInlineProfileLevelFlag")
#: (BT key, XMT attribute, XMT id prefix): IDs XMT spells as named ids plus a binaryID.
_ID_KEYS = {"InitialObjectDescriptor": ("objectDescriptorID", "objectDescriptorID", "od"),
            "ObjectDescriptor": ("objectDescriptorID", "objectDescriptorID", "od"),
            "ES_Descriptor": ("es_id", "ES_ID", "es")}
#: BT list keys and the XMT wrapper elements holding them.
_LIST_WRAPPERS = {"esdescr": ("Descr", "esDescr")}
#: BIFSConfig keys that live in XMT's <commandStream> / <size>.
_BIFS_STREAM = ("pixelMetric",)
_BIFS_SIZE = ("pixelWidth", "pixelHeight")


# ================================================================== reading
def loads(text: str | bytes, *, format: str | None = None, filename: str | None = None,
          allow_outside: bool = False, **_options) -> Scene:
    """Parse XMT-A text into a :class:`~pyafx.scene.scene.Scene` (``format='xmt'``; the
    same MPEG-4 scene model BT has, so ``dumps(scene, 'bt')`` writes it as BT)."""
    root = parse_xml(text, filename)
    if root.tag != "XMT-A":
        raise ParseError(f"not an XMT-A document: the root element is <{root.tag}>, not <XMT-A>",
                         root.location(filename))
    ns = root.attrib.get("xmlns")
    if ns is not None and ns != XMT_NAMESPACE:
        raise ParseError(f"<XMT-A> in namespace {ns!r}, not {XMT_NAMESPACE!r}", root.location(filename))
    scene = Scene(format="xmt", path=Path(filename) if filename else None)
    r = _Reader(filename, scene)
    with _recursion_room(4000):
        for part in root.children:
            if part.tag == "Header":
                for h in part.children:
                    if h.tag == "InitialObjectDescriptor":
                        scene.iod = r.descriptor(h)
            elif part.tag == "Body":
                r.body(part)
            else:
                raise ParseError(f"<XMT-A> holds <Header> and <Body>, found <{part.tag}>",
                                 part.location(filename))
    if r.use_names and scene.iod is not None:
        _set_bifs_key(scene.iod, "useNames", "true")
    return restore(scene)


class _Reader:
    def __init__(self, filename: str | None, scene: Scene):
        self.filename = filename
        self.scene = scene
        self.nodes = NodeReader(filename, "xmt", scene.warnings)
        self.scope = _Scope({}, routes=[])
        self.have_scene = False
        self.use_names = False

    def error(self, el: Element, message: str) -> ParseError:
        return ParseError(message, el.location(self.filename))

    # ------------------------------------------------------------ body
    def body(self, body: Element) -> None:
        for el in body.children:
            if el.tag == "par":
                self.par(el)
            elif el.tag == "Replace" and not self.have_scene and any(c.tag == "Scene" for c in el.children):
                scene_el = next(c for c in el.children if c.tag == "Scene")
                self.use_names = scene_el.attrib.get("USENAMES", "").lower() == "true"
                self.scene.roots, self.scene.routes = self.scene_body(scene_el)
                self.have_scene = True
            elif el.tag in ("Replace", "Insert", "Delete"):
                self._block(0.0, el).commands.extend(self.command(el))
            elif el.tag in ("ObjectDescriptorUpdate", "ObjectDescriptorRemove", "ES_DescriptorUpdate",
                            "ES_DescriptorRemove"):
                self.scene.warnings.append(f"{el.tag} commands are ignored")
            else:
                raise self.error(el, f"unknown element <{el.tag}> in <Body> (par, Replace, Insert, Delete)")

    def _block(self, time_ms: float, el: Element) -> CommandBlock:
        if self.scene.commands and self.scene.commands[-1].time_ms == time_ms:
            return self.scene.commands[-1]
        block = CommandBlock(time_ms, [], el.location(self.filename))
        self.scene.commands.append(block)
        return block

    def par(self, el: Element) -> None:
        begin = el.attrib.get("begin", "0")
        try:
            time_ms = float(Decimal(begin.strip()) * 1000)
        except Exception:
            raise self.error(el, f"<par begin={begin!r}>: begin must be a number of seconds") from None
        block = CommandBlock(time_ms, [], el.location(self.filename))
        for c in el.children:
            if c.tag not in ("Replace", "Insert", "Delete"):
                raise self.error(c, f"unknown command <{c.tag}> (Replace, Insert, Delete)")
            block.commands.extend(self.command(c))
        self.scene.commands.append(block)

    def scene_body(self, el: Element) -> tuple[list[Node], list[Route]]:
        roots = []
        scope = _Scope(self.scope.defs, routes=[])
        for c in el.children:
            if c.tag == "ROUTE":
                scope.routes.append((c, scope))
            else:
                roots.append(self.nodes.node(c, scope))
        return roots, self.nodes.resolve_routes(scope)

    # ------------------------------------------------------------ commands
    def _target(self, el: Element):
        name = el.attrib["atNode"]
        node = self.scope.defs.get(name)
        if node is None:
            raise self.error(el, f"command names {name!r}, which no DEF defines")
        fname = el.attrib.get("atField")
        fd = None
        if fname is not None:
            fd = node.decl.fields.get(fname)
            if fd is None:
                raise self.error(el, f"{node.label()} has no field {fname!r}")
            if not fd.settable:
                raise self.error(el, f"{node.label()}.{fname} is a '{fd.access}' (set once at creation); "
                                     f"commands may only change exposedFields")
        return node, fd

    def _position(self, el: Element, default: int | None) -> int | None:
        pos = el.attrib.get("position")
        if pos is None:
            return default
        if pos == "BEGIN":
            return 0
        if pos == "END":
            return -1
        try:
            return int(pos)
        except ValueError:
            raise self.error(el, f"position must be BEGIN, END or an index, found {pos!r}") from None

    def _nodes(self, el: Element) -> list[Node]:
        return [self.nodes.node(c, self.scope) for c in el.children if c.tag != "ROUTE"]

    def _value(self, el: Element, ft, fd):
        if "value" not in el.attrib:
            raise self.error(el, f"<{el.tag}> of {fd.name} needs a value attribute")
        try:
            return parse_field_text(ft, fd, el.attrib["value"])
        except (TypeError, ValueError) as e:
            raise self.error(el, f"{fd.name}: {e}") from None

    def command(self, el: Element) -> list[Command]:
        loc = el.location(self.filename)
        kids = el.children
        if el.tag == "Replace":
            if any(c.tag == "Scene" for c in kids):
                roots, routes = self.scene_body(next(c for c in kids if c.tag == "Scene"))
                return [Command("replace_scene", value=roots, location=loc)]
            if "atRoute" in el.attrib:
                routes = [c for c in kids if c.tag == "ROUTE"]
                if len(routes) != 1:
                    raise self.error(el, "<Replace atRoute> holds one <ROUTE>")
                return [Command("replace_route", value=self.nodes.route(routes[0], self.scope),
                                route_name=el.attrib["atRoute"], location=loc)]
            if "atNode" not in el.attrib:
                raise self.error(el, "<Replace> needs atNode, atRoute or a <Scene>")
            node, fd = self._target(el)
            if fd is None:
                new = self._nodes(el)
                if len(new) != 1:
                    raise self.error(el, "<Replace atNode> without atField holds one node")
                return [Command("replace_node", target=node, value=new[0], location=loc)]
            index = self._position(el, None)
            if index is not None:
                value = self._nodes(el)[0] if fd.type.kind == "node" else self._value(el, fd.type.sf, fd)
                return [Command("replace_indexed", node, fd.name, index, value, loc)]
            if fd.type.kind == "node":
                new = self._nodes(el)
                value = new if fd.type.multi else (new[0] if new else None)
            else:
                value = self._value(el, fd.type, fd)
            return [Command("replace_field", node, fd.name, None, value, loc)]
        if el.tag == "Insert":
            if "atNode" not in el.attrib:
                routes = [c for c in kids if c.tag == "ROUTE"]
                if not routes:
                    raise self.error(el, "<Insert> needs atNode or a <ROUTE>")
                return [Command("insert_route", value=self.nodes.route(r, self.scope),
                                route_name=r.attrib.get("DEF"), location=loc) for r in routes]
            node, fd = self._target(el)
            if fd is None:
                fd = node.decl.fields.get("children")
                if fd is None:
                    raise self.error(el, f"<Insert> into {node.label()} needs atField")
            index = self._position(el, -1)
            if fd.type.kind == "node":
                return [Command("insert", node, fd.name, index, n, loc) for n in self._nodes(el)]
            return [Command("insert", node, fd.name, index, self._value(el, fd.type.sf, fd), loc)]
        # Delete
        if "atRoute" in el.attrib:
            return [Command("delete_route", route_name=el.attrib["atRoute"], location=loc)]
        if "atNode" not in el.attrib:
            raise self.error(el, "<Delete> needs atNode or atRoute")
        node, fd = self._target(el)
        if fd is None:
            return [Command("delete", target=node, location=loc)]
        return [Command("delete_indexed", node, fd.name, self._position(el, -1), None, loc)]

    # ------------------------------------------------------------ descriptors
    def descriptor(self, el: Element) -> Descriptor:
        """An XMT descriptor element → the BT-form :class:`Descriptor`."""
        d = Descriptor(el.tag)
        ids = _ID_KEYS.get(el.tag)
        for k, v in el.attrib.items():
            if ids and k == ids[1]:
                num = el.attrib.get("binaryID") or v.lstrip(ids[2])
                d.items.append((ids[0], num))
            elif k == "binaryID" and ids:
                continue
            else:
                d.items.append((k, v))
        for c in el.children:
            if c.tag == "Profiles":
                d.items.extend(c.attrib.items())
            elif c.tag == "Descr":
                for w in c.children:
                    key = next((bk for bk, (_, xw) in _LIST_WRAPPERS.items() if xw == w.tag), w.tag)
                    d.items.append((key, [self.descriptor(x) for x in w.children]))
            elif el.tag == "BIFSConfig" and c.tag == "commandStream":
                d.items.append(("isCommandStream", "true"))
                d.items.extend(c.attrib.items())
                for s in c.children:
                    if s.tag == "size":
                        d.items.extend(s.attrib.items())
            elif c.children and c.tag[:1].islower():
                # A wrapper named by the BT key (<decConfigDescr>, <slConfigDescr>, ...).
                inner = [self.descriptor(x) for x in c.children]
                d.items.append((c.tag, inner[0] if len(inner) == 1 else inner))
            else:
                d.items.append((c.tag, self.descriptor(c)))
        return d


def _bifs_config(iod: Descriptor) -> Descriptor | None:
    stack = [iod]
    while stack:
        d = stack.pop()
        if d.type_name == "BIFSConfig":
            return d
        for _, v in d.items:
            if isinstance(v, Descriptor):
                stack.append(v)
            elif isinstance(v, list):
                stack.extend(x for x in v if isinstance(x, Descriptor))
    return None


def _set_bifs_key(iod: Descriptor, key: str, value: str) -> None:
    cfg = _bifs_config(iod)
    if cfg is None:
        return
    cfg.items = [(k, v) for k, v in cfg.items if k.lower() != key.lower()] + [(key, value)]


def load(path: Path | str, *, format: str | None = None, allow_outside: bool = False,
         **options) -> Scene:
    """Read an ``.xmt`` file."""
    path = Path(path)
    scene = loads(read_bytes(path), filename=str(path), allow_outside=allow_outside, **options)
    scene.path = path
    return scene


# ================================================================== writing
def dumps(scene: Scene, *, format: str | None = None, lossy: bool = False) -> str:
    """The scene as XMT-A, in the MPEG-4 form of :func:`pyafx.formats.mpeg4_export.prepare`
    (``lossy``: drop what has no MPEG-4 form, with warnings, instead of refusing)."""
    scene, notes = prepare(scene, lossy=lossy, fmt="XMT-A")
    for note in notes:
        warnings.warn(note, stacklevel=2)
    names = assign_names(scene)
    w = NodeWriter("xmt", names)
    iod = scene.iod or DEFAULT_IOD
    cfg = _bifs_config(iod)
    use_names = cfg is not None and str(cfg.get("useNames", "false")).lower() == "true"
    o = ['<?xml version="1.0" encoding="UTF-8"?>\n',
         f'<XMT-A xmlns="{XMT_NAMESPACE}">\n', " <Header>\n"]
    _write_descriptor(iod, 2, o)
    o.append(" </Header>\n <Body>\n  <Replace>\n")
    o.append('   <Scene USENAMES="true">\n' if use_names else "   <Scene>\n")
    for root in scene.roots:
        w.node(root, 4)
    for r in scene.routes:
        w.route(r, 4)
    o.extend(w.out)
    w.out = []
    o.append("   </Scene>\n  </Replace>\n")
    for block in scene.commands:
        o.append(f"  <par begin={attr(_seconds(block.time_ms))}>\n")
        for c in block.commands:
            _write_command(w, c, 3)
        o.extend(w.out)
        w.out = []
        o.append("  </par>\n")
    o.append(" </Body>\n</XMT-A>\n")
    if w.empty_fields:
        warnings.warn(f"{len(w.empty_fields)} empty list field(s) written whose default is not empty "
                      f"({', '.join(w.empty_fields[:3])}): GPAC's XMT reader ignores an empty attribute, "
                      f"so MP4Box reads the default there; BT keeps them", stacklevel=2)
    return "".join(o)


def _seconds(ms: float) -> str:
    s = Decimal(repr(float(ms))) / 1000
    return format(s.normalize(), "f") if s else "0"


def _write_command(w: NodeWriter, c: Command, level: int) -> None:
    o = w.out
    pad = w.indent * level
    tgt = f"atNode={attr(w.name(c.target))}" if c.target is not None else ""

    def pos(i):
        return "END" if i is None or i < 0 else ("BEGIN" if i == 0 else str(i))

    def with_nodes(head: str, nodes: list[Node], tag: str) -> None:
        o.append(f"{pad}<{tag} {head}>\n")
        for n in nodes:
            w.node(n, level + 1)
        o.append(f"{pad}</{tag}>\n")

    if c.kind in ("replace_field", "replace_indexed", "insert"):
        fd = c.target.decl.fields[c.field]
        tag = "Insert" if c.kind == "insert" else "Replace"
        head = f"{tgt} atField={attr(c.field)}"
        if c.kind != "replace_field":
            head += f" position={attr(pos(c.index))}"
        if fd.type.kind == "node":
            nodes = c.value if isinstance(c.value, list) else ([c.value] if c.value is not None else [])
            with_nodes(head, nodes, tag)
        else:
            ft = fd.type if c.kind == "replace_field" else fd.type.sf
            o.append(f"{pad}<{tag} {head} value={attr(format_field_text(ft, fd, c.value))}/>\n")
    elif c.kind == "replace_node":
        with_nodes(tgt, [c.value], "Replace")
    elif c.kind == "replace_scene":
        o.append(f"{pad}<Replace>\n{pad} <Scene>\n")
        for n in c.value:
            w.node(n, level + 2)
        o.append(f"{pad} </Scene>\n{pad}</Replace>\n")
    elif c.kind == "delete":
        o.append(f"{pad}<Delete {tgt}/>\n")
    elif c.kind == "delete_indexed":
        o.append(f"{pad}<Delete {tgt} atField={attr(c.field)} position={attr(pos(c.index))}/>\n")
    elif c.kind in ("insert_route", "replace_route"):
        head = "<Insert>" if c.kind == "insert_route" else f"<Replace atRoute={attr(c.route_name)}>"
        o.append(f"{pad}{head}\n")
        w.route(c.value, level + 1)
        o.append(f"{pad}</{'Insert' if c.kind == 'insert_route' else 'Replace'}>\n")
    elif c.kind == "delete_route":
        o.append(f"{pad}<Delete atRoute={attr(c.route_name)}/>\n")
    else:  # pragma: no cover - every kind is listed above
        raise ValueError(f"unknown command kind {c.kind!r}")


def _write_descriptor(d: Descriptor, level: int, o: list[str]) -> None:
    """A BT-form descriptor as XMT (the inverse of :meth:`_Reader.descriptor`)."""
    pad = " " * level
    attrs, inner = [], []
    ids = _ID_KEYS.get(d.type_name)
    profiles = []
    stream, size = [], []
    for k, v in d.items:
        if isinstance(v, (Descriptor, list)):
            inner.append((k, v))
        elif ids and k == ids[0]:
            attrs.append(f"{ids[1]}={attr(ids[2] + str(v))} binaryID={attr(str(v))}")
        elif k in _PROFILE_KEYS:
            profiles.append(f"{k}={attr(str(int(str(v), 0)))}")
        elif d.type_name == "BIFSConfig" and k in _BIFS_SIZE:
            size.append(f"{k}={attr(str(v))}")
        elif d.type_name == "BIFSConfig" and k in _BIFS_STREAM:
            stream.append(f"{k}={attr(str(v))}")
        elif d.type_name == "BIFSConfig" and k == "isCommandStream":
            continue  # <commandStream>
        else:
            attrs.append(f"{k}={attr(str(v))}")
    o.append(f"{pad}<{d.type_name}" + "".join(" " + a for a in attrs) + ">\n")
    if profiles:
        o.append(f"{pad} <Profiles " + " ".join(profiles) + "/>\n")
    if d.type_name == "BIFSConfig":
        o.append(f"{pad} <commandStream" + "".join(" " + a for a in stream) + ">\n")
        if size:
            o.append(f"{pad}  <size " + " ".join(size) + "/>\n")
        o.append(f"{pad} </commandStream>\n")
    for k, v in inner:
        if k in _LIST_WRAPPERS:
            outer, wrap = _LIST_WRAPPERS[k]
            o.append(f"{pad} <{outer}>\n{pad}  <{wrap}>\n")
            for x in v:
                _write_descriptor(x, level + 3, o)
            o.append(f"{pad}  </{wrap}>\n{pad} </{outer}>\n")
        else:
            o.append(f"{pad} <{k}>\n")
            for x in (v if isinstance(v, list) else [v]):
                if isinstance(x, Descriptor):
                    _write_descriptor(x, level + 2, o)
            o.append(f"{pad} </{k}>\n")
    o.append(f"{pad}</{d.type_name}>\n")


def dump(scene: Scene, path: Path | str, *, format: str | None = None, allow_outside: bool = False,
         lossy: bool = False) -> None:
    """Write an ``.xmt`` file atomically."""
    text = dumps(scene, lossy=lossy)
    with atomic_write(Path(path)) as f:
        f.write(text)



__all__ = ["load", "loads", "dump", "dumps", "XMT_NAMESPACE"]
