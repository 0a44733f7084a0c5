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
from pyafx.scene import xreplace
from pyafx.scene.node import Node
from pyafx.scene.scene import Command, CommandBlock, Descriptor, Route, Scene
from pyafx.base.recursion import recursion_room
from pyafx.formats.mpeg4_export import DEFAULT_IOD, prepare, restore
from pyafx.formats.vrml_write import assign_names
from pyafx.formats.xml_nodes import NodeReader, NodeWriter, _Scope, attr, extern_urls, format_field_text, parse_field_text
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
#: Object descriptor commands of an XMT body or <par>.
#: BT list keys and the XMT wrapper elements holding them.
_LIST_WRAPPERS = {"esdescr": ("Descr", "esDescr")}
#: ES_Descriptor keys that name another ES (XMT writes its id as ``es5``).
_ES_REFS = {"dependson_es_id": "dependsOn_ES_ID", "ocr_es_id": "OCR_ES_ID"}
#: BIFSConfig keys that live in XMT's <commandStream> / <size>.
_BIFS_STREAM = ("pixelMetric",)
_BIFS_SIZE = ("pixelWidth", "pixelHeight")


# ================================================================== reading
def loads(text: str | bytes, *, format: str | None = None, filename: str | None = None,
          allow_outside: bool = False, strict: bool = False, **_options) -> Scene:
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
    r = _Reader(filename, scene, strict)
    with recursion_room(4000):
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
    scene.protos.extend(r.nodes.extern_texts)
    if r.use_names and scene.iod is not None:
        _set_bifs_key(scene.iod, "useNames", "true")
    return restore(scene)


#: OD commands (GPAC's XMT spellings).
_OD_COMMAND_TAGS = ("ObjectDescriptorUpdate", "ObjectDescriptorRemove", "ES_DescriptorUpdate",
                    "ES_DescriptorRemove")
#: Every command element.
_COMMAND_TAGS = ("Replace", "Insert", "Delete") + _OD_COMMAND_TAGS


class _Reader:
    def __init__(self, filename: str | None, scene: Scene, strict: bool = False):
        self.filename = filename
        self.scene = scene
        self.nodes = NodeReader(filename, "xmt", scene.warnings, strict=strict)
        self.nodes.command_reader = self.commands      # Conditional / InputSensor buffers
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
            elif el.tag in _COMMAND_TAGS:
                self._block(0.0, el).commands.extend(self.command(el))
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
        es = el.attrib.get("atES_ID")
        if es is not None:     # BT's AT t IN id: the stream (ES id, XMT names it es5) carrying it
            try:
                block.stream_id = int(_id_number(es))
            except ValueError:
                raise self.error(el, f"<par atES_ID={es!r}>: expected an ES id such as es5") from None
        block.rap = el.attrib.get("isRAP", "").lower() in ("yes", "true")
        block.commands.extend(self.commands(el))
        self.scene.commands.append(block)

    def commands(self, el: Element) -> list[Command]:
        """The commands inside ``el`` (a ``<par>`` or a Conditional's ``<buffer>``)."""
        out = []
        for c in el.children:
            if c.tag not in _COMMAND_TAGS:
                raise self.error(c, f"unknown command <{c.tag}> ({', '.join(_COMMAND_TAGS)})")
            out.extend(self.command(c))
        return out

    def scene_body(self, el: Element) -> tuple[list[Node], list[Route]]:
        roots = []
        scope = _Scope(self.scope.defs, self.scope.protos, routes=[])
        for c in el.children:
            if c.tag == "ROUTE":
                scope.routes.append((c, scope))
            elif c.tag in ("ExternProtoDeclare", "ProtoDeclare") and "locations" in c.attrib or \
                    c.tag == "ExternProtoDeclare":
                self.nodes.extern_proto_declare(c, scope)
            else:
                roots.append(self.nodes.node(c, scope))
        self.nodes.read_buffers()
        return roots, self.nodes.resolve_routes(scope, self.scene.kept_routes)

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

    def _xreplace(self, el: Element, loc) -> Command:
        """GPAC's extended replace (BT ``XREPLACE``): ``<Replace atNode atField`` with
        ``atIndexNode``/``atIndexField`` (a run-time index) or ``position``, ``atChildField``
        (a field of the MFNode child there), ``fromNode``/``fromField`` (a run-time value)."""
        node, fd = self._target(el)
        if fd is None:
            raise self.error(el, "<Replace atIndexNode / atChildField / fromNode> needs atField")
        c = Command("xreplace", node, fd.name, location=loc)
        if "atIndexNode" in el.attrib or "position" in el.attrib:
            if not fd.type.multi:
                raise self.error(el, f"{node.label()}.{fd.name} is an {fd.type.name}: it has no index")
            if "atIndexNode" in el.attrib:
                c.index_from = self._node_field(el, "atIndexNode", "atIndexField")
            else:
                c.index = self._position(el, None)
        if "atChildField" in el.attrib:
            kid = xreplace.child(c) if fd.type.name == "MFNode" else None
            g = el.attrib["atChildField"]
            if kid is None:
                raise self.error(el, f"atChildField: {node.label()}.{fd.name} has no child at the index")
            if g not in kid.decl.fields:
                raise self.error(el, f"atChildField: {kid.label()} has no field {g!r}")
            c.child_field = g
        ft = xreplace.value_type(c)
        if "fromNode" in el.attrib:
            c.value_from = self._node_field(el, "fromNode", "fromField")
            src = c.value_from[0].decl.fields[c.value_from[1]].type
            if src.name != ft.name:
                raise self.error(el, f"fromField is an {src.name}, the field replaced an {ft.name}")
            return c
        vfd = xreplace.child(c).decl.fields[c.child_field] if c.child_field else fd
        if ft.kind == "node":
            nodes = self._nodes(el)
            c.value = nodes if ft.multi else (nodes[0] if nodes else None)
        else:
            c.value = self._value(el, ft, vfd)
        return c

    def _node_field(self, el: Element, node_key: str, field_key: str) -> tuple[Node, str]:
        name, fname = el.attrib[node_key], el.attrib.get(field_key)
        node = self.scope.defs.get(name)
        if node is None:
            raise self.error(el, f"{node_key}: {name!r} is no DEF name")
        if fname not in node.decl.fields:
            raise self.error(el, f"{field_key}: {node.label()} has no field {fname!r}")
        return node, fname

    def _ids(self, el: Element, key: str) -> list[str]:
        return [_id_number(v) for v in el.attrib.get(key, "").split()]

    def _od_command(self, el: Element, loc) -> list[Command]:
        """ObjectDescriptorUpdate / Remove and ES_DescriptorUpdate / Remove, as BT keeps them."""
        if el.tag == "ObjectDescriptorUpdate":
            descs = [self.descriptor(d) for od in el.children for d in od.children]
            return [Command("od_update", value=descs, location=loc)]
        if el.tag == "ObjectDescriptorRemove":
            return [Command("od_remove", value=self._ids(el, "objectDescriptorId"), location=loc)]
        od = (self._ids(el, "objectDescriptorId") or [""])[0]
        if el.tag == "ES_DescriptorUpdate":
            key = el.children[0].tag if el.children else "esDescr"
            descs = [self.descriptor(d) for w in el.children for d in w.children]
            return [Command("esd_update", field=key, route_name=od, value=descs, location=loc)]
        return [Command("esd_remove", route_name=od, value=self._ids(el, "ES_ID"), location=loc)]

    def command(self, el: Element) -> list[Command]:
        loc = el.location(self.filename)
        kids = el.children
        if el.tag in _OD_COMMAND_TAGS:
            return self._od_command(el, loc)
        ext = el.attrib.get("extended")
        if ext == "globalQuant":
            nodes = self._nodes(el)
            return [Command("global_qp", value=nodes[0] if nodes else None, location=loc)]
        if ext == "deleteOrder":
            node, _ = self._target(el)
            return [Command("delete_ex", target=node, location=loc)]
        if ext == "allProtos":
            return [Command("delete_proto", value=["ALL"], location=loc)]
        if ext is not None:
            raise self.error(el, f"<{el.tag} extended={ext!r}> is not read (globalQuant, deleteOrder, allProtos)")
        if el.tag == "Replace" and any(k in el.attrib for k in ("atIndexNode", "atChildField", "fromNode")):
            return [self._xreplace(el, loc)]
        if el.tag == "Replace" and "atNode" in el.attrib and "atField" not in el.attrib and \
                not kids and el.text.strip() == "NULL":
            node, _ = self._target(el)
            return [Command("replace_node", target=node, value=None, location=loc)]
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
                if fd.type.kind == "node":
                    new = self._nodes(el)
                    if len(new) > 1 or (not new and el.text.strip() != "NULL"):
                        raise self.error(el, f"<Replace position> of {fd.name} holds one node or NULL")
                    value = new[0] if new else None
                else:
                    value = self._value(el, fd.type.sf, fd)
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
            elif k.lower() in _ES_REFS:
                d.items.append((k, _id_number(v)))
            else:
                d.items.append((k, v))
        for c in el.children:
            if c.tag == "Profiles":
                d.items.extend(c.attrib.items())
            elif c.tag == "Descr":
                for w in c.children:
                    key = next((bk for bk, (_, xw) in _LIST_WRAPPERS.items() if xw == w.tag), w.tag)
                    d.items.append((key, [self.descriptor(x) for x in w.children]))
            elif c.tag == "StreamSource":
                # XMT names a separate media file here; BT in muxInfo's fileName
                url = c.attrib.get("url", "").replace("\\", "\\\\").replace('"', '\\"')
                d.items.append(("muxInfo", Descriptor("MuxInfo", [("fileName", f'"{url}"')])))
            elif el.tag == "SLConfigDescriptor" and c.tag == "custom":
                d.items.extend(c.attrib.items())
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
    dropped: list[str] = []

    def keep(commands):
        kept, left_out = _xmt_commands(commands)
        dropped.extend(left_out)
        return kept

    w.command_writer = lambda c, level: _write_command(w, c, level)
    w.command_filter = keep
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
    lost = w.routes(scene.routes, 4)
    o.extend(w.extern_declarations(extern_urls(scene.protos), 4))   # before their instances
    o.extend(w.out)
    w.out = []
    o.append("   </Scene>\n  </Replace>\n")
    for block in scene.commands:
        extra = (f" atES_ID={attr('es' + _id_number(block.stream_id))}" if block.stream_id is not None else "") \
            + (' isRAP="yes"' if block.rap else "")
        o.append(f"  <par begin={attr(_seconds(block.time_ms))}{extra}>\n")
        for c in keep(block.commands):
            _write_command(w, c, 3)
        o.extend(w.out)
        w.out = []
        o.append("  </par>\n")
    o.append(" </Body>\n</XMT-A>\n")
    if lost:
        warnings.warn(f"{len(lost)} ROUTE(s) into PROTO bodies not written ({'; '.join(lost[:2])}): "
                      f"XMT-A is written with PROTO instances expanded, so the body node they reach has no "
                      f"DEF here; .wrl / .x3dv / BT keep them", stacklevel=2)
    if dropped:
        warnings.warn(f"{len(dropped)} PROTO command(s) ({', '.join(sorted(set(dropped)))}) not written: "
                      f"XMT-A is written with PROTO instances expanded, so there is no PROTO for them to "
                      f"insert or delete; BT keeps them", stacklevel=2)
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
        if fd.type.kind == "node" and c.value is None and c.kind == "replace_indexed":
            o.append(f"{pad}<{tag} {head}>NULL</{tag}>\n")      # REPLACE N.children[i] BY NULL
        elif fd.type.kind == "node":
            nodes = c.value if isinstance(c.value, list) else ([c.value] if c.value is not None else [])
            with_nodes(head, nodes, tag)
        else:
            ft = fd.type if c.kind == "replace_field" else fd.type.sf
            o.append(f"{pad}<{tag} {head} value={attr(format_field_text(ft, fd, c.value))}/>\n")
    elif c.kind == "xreplace":
        # (an XREPLACE with a fixed index and a value has no XMT-A spelling of its own: it is
        # written as the Replace it acts as)
        head = f"{tgt} atField={attr(c.field)}"
        if c.index_from is not None:
            head += f" atIndexNode={attr(w.name(c.index_from[0]))} atIndexField={attr(c.index_from[1])}"
        elif c.index is not None:
            head += f" position={attr(pos(c.index))}"
        if c.child_field is not None:
            head += f" atChildField={attr(c.child_field)}"
        if c.value_from is not None:
            o.append(f"{pad}<Replace {head} fromNode={attr(w.name(c.value_from[0]))} "
                     f"fromField={attr(c.value_from[1])}/>\n")
            return
        ft = xreplace.value_type(c)
        fd = xreplace.child(c).decl.fields[c.child_field] if c.child_field else c.target.decl.fields[c.field]
        if ft.kind == "node":
            nodes = c.value if isinstance(c.value, list) else ([c.value] if c.value is not None else [])
            if nodes:
                with_nodes(head, nodes, "Replace")
            else:
                o.append(f"{pad}<Replace {head}>NULL</Replace>\n")
        else:
            o.append(f"{pad}<Replace {head} value={attr(format_field_text(ft, fd, c.value))}/>\n")
    elif c.kind == "replace_node" and c.value is None:
        o.append(f"{pad}<Replace {tgt}>NULL</Replace>\n")     # GPAC's spelling of BY NULL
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
    elif c.kind == "delete_ex":
        o.append(f"{pad}<Delete extended=\"deleteOrder\" {tgt}/>\n")
    elif c.kind == "global_qp":
        o.append(f"{pad}<Replace extended=\"globalQuant\">\n")
        if c.value is not None:
            w.node(c.value, level + 1)
        o.append(f"{pad}</Replace>\n")
    elif c.kind == "od_update":
        o.append(f"{pad}<ObjectDescriptorUpdate>\n{pad} <OD>\n")
        for d in c.value:
            _write_descriptor(d, len(pad) + 2, o)
        o.append(f"{pad} </OD>\n{pad}</ObjectDescriptorUpdate>\n")
    elif c.kind == "od_remove":
        ids = " ".join(f"od{_id_number(v)}" for v in c.value)
        o.append(f"{pad}<ObjectDescriptorRemove objectDescriptorId={attr(ids)}/>\n")
    elif c.kind == "esd_update":
        o.append(f"{pad}<ES_DescriptorUpdate objectDescriptorId={attr('od' + _id_number(c.route_name))}>\n"
                 f"{pad} <{c.field or 'esDescr'}>\n")
        for d in c.value:
            _write_descriptor(d, len(pad) + 2, o)
        o.append(f"{pad} </{c.field or 'esDescr'}>\n{pad}</ES_DescriptorUpdate>\n")
    elif c.kind == "esd_remove":
        ids = " ".join(f"es{_id_number(v)}" for v in c.value)
        o.append(f"{pad}<ES_DescriptorRemove objectDescriptorId={attr('od' + _id_number(c.route_name))} "
                 f"ES_ID={attr(ids)}/>\n")
    elif c.kind == "delete_proto" and c.value == ["ALL"]:
        o.append(f"{pad}<Delete extended=\"allProtos\"/>\n")
    else:  # pragma: no cover - dumps() filters the kinds XMT-A is not written with
        raise ValueError(f"unknown command kind {c.kind!r}")


#: Command kinds pyafx keeps in BT form only: PROTO declarations are kept as VRML text and
#: XMT-A is written with PROTO instances expanded, so these have nothing to act on there.
_PROTO_COMMANDS = ("insert_proto", "delete_proto")


def _id_number(v) -> str:
    """``'10'``, ``'od10'`` or 10 → ``'10'`` (XMT names ids ``od10`` / ``es5``)."""
    text = str(v).strip()
    return text.lstrip("odesODES") or text


def _xmt_commands(commands: list[Command]) -> tuple[list[Command], list[str]]:
    """The commands XMT-A is written with, and one note per PROTO command left out."""
    kept, dropped = [], []
    for c in commands:
        if c.kind in _PROTO_COMMANDS and not (c.kind == "delete_proto" and c.value == ["ALL"]):
            dropped.append(c.kind.upper().replace("_", ""))
        else:
            kept.append(c)
    return kept, dropped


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
        elif ids and k.lower() == ids[0].lower():    # BT spells it es_id or ES_ID
            attrs.append(f"{ids[1]}={attr(ids[2] + str(v))} binaryID={attr(str(v))}")
        elif k.lower() in _ES_REFS:       # references to an ES by its XMT name (es5)
            attrs.append(f"{_ES_REFS[k.lower()]}={attr('es' + _id_number(v))}")
        elif k in _PROFILE_KEYS:
            text = str(v).strip()
            try:
                text = str(int(text, 0))     # XMT spells profile levels in decimal
            except ValueError:
                text = text.lower()          # a flag (includeInlineProfileLevelFlag true)
            profiles.append(f"{k}={attr(text)}")
        elif d.type_name == "BIFSConfig" and k in _BIFS_SIZE:
            size.append(f"{k}={attr(str(v))}")
        elif d.type_name == "BIFSConfig" and k in _BIFS_STREAM:
            stream.append(f"{k}={attr(str(v))}")
        elif d.type_name == "BIFSConfig" and k == "isCommandStream":
            continue  # <commandStream>
        else:
            attrs.append(f"{k}={attr(str(v))}")
    # a key given twice (GPAC's files have such BIFSConfigs) is one attribute: the last value
    attrs = list({a.split("=", 1)[0]: a for a in attrs}.values())
    size = list({a.split("=", 1)[0]: a for a in size}.values())
    custom = []
    if d.type_name == "SLConfigDescriptor":     # XMT holds its fields in <custom> (as GPAC writes it)
        custom = [a for a in attrs if not a.startswith("predefined=")]
        attrs = [a for a in attrs if a.startswith("predefined=")]
    o.append(f"{pad}<{d.type_name}" + "".join(" " + a for a in attrs) + ">\n")
    if custom:
        o.append(f"{pad} <custom " + " ".join(custom) + "/>\n")
    if profiles:
        o.append(f"{pad} <Profiles " + " ".join(profiles) + "/>\n")
    if d.type_name == "BIFSConfig":
        o.append(f"{pad} <commandStream" + "".join(" " + a for a in stream) + ">\n")
        if size:
            o.append(f"{pad}  <size " + " ".join(size) + "/>\n")
        o.append(f"{pad} </commandStream>\n")
    for k, v in inner:
        if k.lower() in _LIST_WRAPPERS:
            outer, wrap = _LIST_WRAPPERS[k.lower()]
            o.append(f"{pad} <{outer}>\n{pad}  <{wrap}>\n")
            for x in (v if isinstance(v, list) else [v]):     # BT allows one descriptor without [ ]
                if isinstance(x, Descriptor):    # a bare token in a descriptor list has no XMT form
                    _write_descriptor(x, level + 3, o)
            o.append(f"{pad}  </{wrap}>\n{pad} </{outer}>\n")
        elif k.lower() == "muxinfo" and isinstance(v, Descriptor) and v.get("fileName") is not None:
            o.append(f"{pad} <StreamSource url={attr(_unquote(v.get('fileName')))}/>\n")
        else:
            o.append(f"{pad} <{k}>\n")
            for x in (v if isinstance(v, list) else [v]):
                if isinstance(x, Descriptor):
                    _write_descriptor(x, level + 2, o)
            o.append(f"{pad} </{k}>\n")
    o.append(f"{pad}</{d.type_name}>\n")


def _unquote(token) -> str:
    """A BT string token's text (BT descriptors keep the quotes)."""
    t = str(token).strip()
    if len(t) >= 2 and t[0] == t[-1] == '"':
        t = t[1:-1].replace('\\"', '"').replace("\\\\", "\\")
    return t


def dump(scene: Scene, path: Path | str, *, format: str | None = None, allow_outside: bool = False,
         lossy: bool = False) -> None:
    """Write an ``.xmt`` file atomically."""
    text = dumps(scene, lossy=lossy)
    with atomic_write(Path(path)) as f:
        f.write(text)



__all__ = ["load", "loads", "dump", "dumps", "XMT_NAMESPACE"]
