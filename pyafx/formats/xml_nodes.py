"""Nodes as XML elements: what X3D XML (ISO/IEC 19776-1) and XMT-A (ISO/IEC 14496-11)
share.

Both write a node as an element named by its type, its non-node fields as
attributes and ``DEF``/``USE`` as attributes. They differ in where a child node
says which field it fills:

- **X3D** (``style='x3d'``): child node elements sit directly inside the parent,
  and the field is the child's ``containerField`` attribute, or by default the one
  its node type implies (``geometry`` for geometry nodes, ``children`` otherwise).
- **XMT-A** (``style='xmt'``): every node-valued field is a wrapper element named
  by the field (``<geometry><Box/></geometry>``).

Attribute values use the classic encoding's spelling without brackets: numbers
separated by spaces, ``true``/``false``, MFString as ``"a" "b"``, SFString raw.
Everything reads the node tables (:mod:`pyafx.scene.nodes`); nothing here is per node.
"""

from __future__ import annotations

import re
import warnings
from dataclasses import dataclass, field
from xml.sax.saxutils import escape

import numpy as np

from pyafx.base.errors import FormatError, ParseError
from pyafx.scene import nodes as _nodes  # noqa: F401  (registers the node tables)
from pyafx.scene.fields import (ACCESS_ALIASES, FieldType, coerce, field_type, format_floats, quote_string,
                            values_equal, zero_value)
from pyafx.scene.node import NODE_TYPES, FieldDecl, Node, node_data_type_ok
from pyafx.scene.scene import Route
from pyafx.formats.vrml import event_field
from pyafx.formats.xml_safe import Element

#: Attributes that are not fields.
_META_ATTRS = {"DEF", "USE", "containerField", "class", "id", "style"}

#: Node data type → the X3D default containerField of nodes of that type.
_CONTAINER_BY_NDT = {
    "SFGeometryNode": "geometry", "SFAppearanceNode": "appearance", "SFMaterialNode": "material",
    "SFTextureNode": "texture", "SFTextureTransformNode": "textureTransform",
    "SFTextureCoordinateNode": "texCoord", "SFCoordinateNode": "coord", "SFColorNode": "color",
    "SFNormalNode": "normal", "SFFontStyleNode": "fontStyle", "SFDepthTextureNode": "diTexture",
}

_STRING_RX = re.compile(r'"((?:[^"\\]|\\.)*)"', re.S)
_UNESCAPE = re.compile(r"\\(.)", re.S)


# ------------------------------------------------------------------ field values
def parse_field_text(ft: FieldType, fd: FieldDecl | None, text: str):
    """An attribute's text → the field's canonical value (``ValueError`` with the reason).

    Examples
    --------
    >>> from pyafx.scene.fields import FIELD_TYPES
    >>> parse_field_text(FIELD_TYPES["MFVec3f"], None, "0 0 0, 1 2 3").tolist()
    [[0.0, 0.0, 0.0], [1.0, 2.0, 3.0]]
    >>> parse_field_text(FIELD_TYPES["MFString"], None, '"a b" "c\\\\"d"')
    ['a b', 'c"d']
    """
    if ft.kind == "node":
        if text.strip() in ("NULL", ""):
            return [] if ft.multi else None
        raise ValueError(f"a {ft.name} field takes node elements, not the text {text[:40]!r}")
    if ft.kind == "string":
        if not ft.multi:
            return text
        s = text.strip()
        if not s:
            return []
        if not s.startswith('"'):
            return [text]  # one unquoted string, as X3D tools write url="a.png"
        items, pos = [], 0
        for m in _STRING_RX.finditer(s):
            if s[pos:m.start()].strip(" \t\r\n,"):
                raise ValueError(f"MFString needs double-quoted strings, found {s[pos:m.start()][:20]!r}")
            items.append(_UNESCAPE.sub(r"\1", m.group(1)))
            pos = m.end()
        if s[pos:].strip(" \t\r\n,"):
            raise ValueError(f"MFString needs double-quoted strings, found {s[pos:][:20]!r}")
        return items
    if ft.kind == "bool":
        words = text.replace(",", " ").split()
        vals = []
        for w in words:
            if w in ("true", "TRUE"):
                vals.append(True)
            elif w in ("false", "FALSE"):
                vals.append(False)
            else:
                raise ValueError(f"expected true or false, found {w!r}")
        if ft.multi:
            return np.array(vals, dtype=bool)
        if len(vals) != 1:
            raise ValueError(f"SFBool needs one value, found {len(vals)}")
        return vals[0]
    if ft.kind == "int" and fd is not None and fd.enum is not None and '"' in text:
        return coerce(ft, [fd.enum.decode(s) for s in parse_field_text(_MFSTRING, None, text)])
    if ft.kind == "int" and ft.multi and _PLAIN_INTS.fullmatch(text) and not re.search(r"(^|[\s,+-])0\d", text):
        arr = _plain_floats(text)   # exact for |v| < 2**53
        if arr is not None and np.all(np.mod(arr, 1) == 0):
            if arr.size and (arr.min() < -2**31 or arr.max() >= 2**31):
                raise ValueError(f"{ft.name} value does not fit in 32 bits")
            return arr.astype(np.int32)
    if ft.kind in ("int", "image"):
        vals = [_int(w) for w in text.replace(",", " ").split()]
        if ft.kind == "image":
            return _image(vals)
        if not ft.multi:
            if len(vals) != 1:
                raise ValueError(f"{ft.name} needs one integer, found {len(vals)}")
            return vals[0]
        return coerce(ft, np.array(vals, dtype=np.int64))
    arr = _plain_floats(text) if ft.multi else None
    words = text.replace(",", " ").split() if arr is None else []
    try:
        if arr is None:
            arr = np.array([float(w) for w in words], dtype=np.float64)
    except ValueError:
        bad = next(w for w in words if not _is_float(w))
        raise ValueError(f"{ft.name} needs numbers, found {bad!r}") from None
    if not ft.multi:
        if arr.size != ft.width:
            raise ValueError(f"{ft.name} needs {ft.width} number{'s' if ft.width > 1 else ''}, "
                             f"found {arr.size}")
        return coerce(ft, arr[0] if ft.width == 1 else arr)
    if arr.size % ft.width:
        raise ValueError(f"{ft.name} needs a multiple of {ft.width} numbers, found {arr.size}")
    return coerce(ft, arr)


_PLAIN = re.compile(r"[0-9eE.+\-\s,]*")
_PLAIN_INTS = re.compile(r"[0-9+\-\s,]*")


def _plain_floats(text: str) -> np.ndarray | None:
    """Plain decimal numbers in one numpy call (big DIBR / mesh arrays), else None."""
    if _PLAIN.fullmatch(text) is None:
        return None
    chunk = text.replace(",", " ")
    if not chunk.strip():
        return np.zeros(0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            return np.fromstring(chunk, dtype=np.float64, sep=" ")
        except (DeprecationWarning, ValueError):
            return None


def _is_float(w: str) -> bool:
    try:
        float(w)
        return True
    except ValueError:
        return False


def _int(w: str) -> int:
    try:
        v = int(w, 0) if not re.match(r"[+-]?0\d", w) else int(w, 10)
    except ValueError:
        raise ValueError(f"expected an integer, found {w!r}") from None
    if not -2**31 <= v < 2**32:
        raise ValueError(f"integer {w} does not fit in 32 bits")
    return v - 2**32 if v >= 2**31 else v  # hex literals are unsigned bit patterns


def _image(vals: list[int]) -> np.ndarray:
    if len(vals) < 3:
        raise ValueError("SFImage needs width, height and components")
    w, h, c = vals[:3]
    if w < 0 or h < 0 or not 0 <= c <= 4:
        raise ValueError(f"SFImage {w} {h} {c}: width/height must be ≥ 0 and components 0..4")
    px = np.array(vals[3:], dtype=np.int64)
    if px.size != w * h:
        raise ValueError(f"SFImage {w}x{h} needs {w * h} pixel values, found {px.size}")
    if w * h == 0 or c == 0:
        return np.zeros((h, w, max(c, 1)), np.uint8)
    if px.min() < 0 or px.max() >= 1 << (8 * c):
        raise ValueError(f"SFImage pixel value out of range for {c} component(s)")
    shifts = np.arange(c - 1, -1, -1) * 8
    return ((px[:, None] >> shifts) & 0xFF).astype(np.uint8).reshape(h, w, c)


def format_field_text(ft: FieldType, fd: FieldDecl | None, v, *, enum_names: bool = False) -> str:
    """A field value as attribute text (not yet XML-escaped); exact for floats.

    Examples
    --------
    >>> from pyafx.scene.fields import FIELD_TYPES
    >>> format_field_text(FIELD_TYPES["MFVec2f"], None, [[0.1, 2], [3, 4]])
    '0.1 2 3 4'
    """
    if ft.kind == "string":
        return " ".join(quote_string(s) for s in v) if ft.multi else v
    if ft.kind == "bool":
        return " ".join("true" if b else "false" for b in (v if ft.multi else [v]))
    if ft.kind == "image":
        h, w, c = v.shape
        if v.size == 0:
            return f"{w} {h} 0"
        shifts = np.arange(c - 1, -1, -1) * 8
        vals = (v.reshape(-1, c).astype(np.int64) << shifts).sum(axis=1)
        return f"{w} {h} {c} " + " ".join(f"0x{x:0{2 * c}X}" for x in vals.tolist())
    if ft.kind == "int":
        vals = [int(x) for x in (v if ft.multi else [v])]
        if enum_names and fd is not None and fd.enum is not None:
            try:
                return " ".join(quote_string(fd.enum.encode(x)) for x in vals)
            except ValueError:
                pass  # out-of-range codes stay numeric (validation reports them)
        return " ".join(str(x) for x in vals)
    arr = np.asarray(v, dtype=ft.dtype)
    return " ".join(format_floats(np.atleast_1d(arr)))


_MFSTRING = field_type("MFString")[0]


# ---------------------------------------------------------------------- reading
@dataclass
class _Proto:
    name: str
    interface: dict[str, FieldDecl]
    body: Element


@dataclass
class _Scope:
    defs: dict[str, Node]
    protos: dict[str, _Proto] = field(default_factory=dict)
    is_env: dict | None = None
    routes: list | None = None        # ROUTE elements seen (resolved later), None = dropped


class NodeReader:
    """Builds nodes from elements of one file.

    Parameters
    ----------
    filename : str or None
    style : {'x3d', 'xmt'}
    warnings : list of str
        Where "accepted and ignored" notes go (the scene's ``warnings``).
    """

    def __init__(self, filename: str | None, style: str, warnings: list[str]):
        self.filename = filename
        self.style = style
        self.warnings = warnings
        self._warned: set[str] = set()

    def error(self, el: Element, message: str) -> ParseError:
        return ParseError(message, el.location(self.filename))

    def _warn(self, key: str, message: str) -> None:
        if key not in self._warned:
            self._warned.add(key)
            self.warnings.append(message)

    # ---------------------------------------------------------------- nodes
    def node(self, el: Element, scope: _Scope) -> Node | None:
        """One node element (a ``USE`` returns the shared node)."""
        if self.style == "x3d" and el.tag == "ProtoInstance":
            return self._instance(el, scope)
        if "USE" in el.attrib:
            name = el.attrib["USE"]
            node = scope.defs.get(name)
            if node is None:
                raise self.error(el, f"USE of {name!r}, which no DEF before it defines")
            if node.decl.name != el.tag and node.proto_name != el.tag:
                raise self.error(el, f"<{el.tag} USE={name!r}> names a {node.decl.name} node")
            extra = [k for k in el.attrib if k not in _META_ATTRS]
            if extra or el.children:
                raise self.error(el, f"<{el.tag} USE={name!r}> cannot also set fields ({', '.join(extra) or 'children'})")
            return node
        decl = NODE_TYPES.get(el.tag)
        if decl is None:
            raise self.error(el, f"unknown node type <{el.tag}>")
        if decl.ignored:
            self._warn(el.tag, f"{el.tag} nodes are accepted and ignored")
        node = Node(el.tag, el.attrib.get("DEF") or None)
        node.location = el.location(self.filename)
        for key, text in el.attrib.items():
            if key in _META_ATTRS or key.startswith("xmlns") or ":" in key:
                continue
            fd = decl.fields.get(key)
            if fd is None:
                raise self.error(el, f"{decl.name} has no field {key!r}")
            if fd.is_event:
                raise self.error(el, f"{decl.name}.{key} is an {fd.access}; it cannot be given a value")
            try:
                node.set(key, parse_field_text(fd.type, fd, text), el.location(self.filename))
            except (TypeError, ValueError) as e:
                raise self.error(el, f"{decl.name}.{key}: {e}") from None
        kids: dict[str, list[Node]] = {}
        for child in el.children:
            self._child(node, child, scope, kids)
        for fname, items in kids.items():
            fd = decl.fields[fname]
            node.set(fname, items if fd.type.multi else items[-1])
        if node.def_name:
            scope.defs[node.def_name] = node
        return node

    def _child(self, node: Node, el: Element, scope: _Scope, kids: dict) -> None:
        decl = node.decl
        if el.tag == "ROUTE":
            if scope.routes is not None:
                scope.routes.append((el, scope))
            return
        if self.style == "xmt":
            fd = decl.fields.get(el.tag)
            if fd is None or fd.type.kind != "node":
                raise self.error(el, f"{decl.name} has no node field <{el.tag}> (XMT-A puts child "
                                     f"nodes inside an element named by their field)")
            if fd.is_event:
                raise self.error(el, f"{decl.name}.{el.tag} is an {fd.access}; it cannot hold nodes")
            items = kids.setdefault(fd.name, [])
            for sub in el.children:
                if sub.tag == "ROUTE":
                    self._child(node, sub, scope, kids)
                    continue
                child = self.node(sub, scope)
                self._check_ndt(node, fd, child, sub)
                items.append(child)
                if not fd.type.multi and len(items) > 1:
                    raise self.error(sub, f"{decl.name}.{fd.name} holds one node, found several")
            return
        if el.tag == "IS":
            self._connect(node, el, scope)
            return
        if el.tag == "ProtoDeclare":
            self.proto_declare(el, scope)
            return
        if el.tag in ("ExternProtoDeclare",):
            raise self.error(el, "ExternProtoDeclare is not supported in X3D XML (use ProtoDeclare)")
        if el.tag.startswith("Metadata") and (el.tag not in NODE_TYPES or "metadata" not in decl.fields):
            # (the X3D Metadata* nodes are read where the parent has a metadata field)
            self._warn(el.tag, f"{el.tag} nodes are ignored")
            return
        child = self.node(el, scope)
        fname = el.attrib.get("containerField") or infer_container(decl, child)
        fd = decl.fields.get(fname) if fname else None
        if fd is None or fd.type.kind != "node" or fd.is_event:
            raise self.error(el, f"{decl.name} has no node field {fname!r} for a {child.decl.name} "
                                 f"(set containerField)")
        self._check_ndt(node, fd, child, el)
        kids.setdefault(fd.name, []).append(child)

    def _check_ndt(self, node: Node, fd: FieldDecl, child: Node, el: Element) -> None:
        if not node_data_type_ok(fd, child):
            raise self.error(el, f"a {child.decl.name} node cannot be the value of {node.decl.name}."
                                 f"{fd.name} (needs a {fd.ndt[2:-4] if fd.ndt else ''} node)")

    # ---------------------------------------------------------------- ROUTEs
    def route(self, el: Element, scope: _Scope) -> Route:
        ends = []
        for nk, fk, out in (("fromNode", "fromField", True), ("toNode", "toField", False)):
            if nk not in el.attrib or fk not in el.attrib:
                raise self.error(el, f"ROUTE needs {nk} and {fk}")
            node = scope.defs.get(el.attrib[nk])
            if node is None:
                raise self.error(el, f"ROUTE names {el.attrib[nk]!r}, which no DEF defines")
            try:
                ends.append((node, event_field(node, el.attrib[fk], out)))
            except ValueError as e:
                raise self.error(el, str(e)) from None
        (n1, f1), (n2, f2) = ends
        t1, t2 = n1.decl.fields[f1].type, n2.decl.fields[f2].type
        if t1 is not t2:
            raise self.error(el, f"ROUTE {n1.label()}.{f1} TO {n2.label()}.{f2}: types differ "
                                 f"({t1.name} vs {t2.name})")
        return Route(n1, f1, n2, f2, el.location(self.filename))

    def resolve_routes(self, scope: _Scope) -> list[Route]:
        return [self.route(el, sc) for el, sc in (scope.routes or [])]

    # ---------------------------------------------------------------- PROTOs (X3D)
    def proto_declare(self, el: Element, scope: _Scope) -> None:
        name = el.attrib.get("name")
        if not name:
            raise self.error(el, "ProtoDeclare needs a name")
        interface: dict[str, FieldDecl] = {}
        body = None
        for part in el.children:
            if part.tag == "ProtoInterface":
                for f in part.children:
                    fd = self._interface_field(f, scope)
                    interface[fd.name] = fd
            elif part.tag == "ProtoBody":
                body = part
        if body is None or not body.children:
            raise self.error(el, f"ProtoDeclare {name} has no ProtoBody nodes")
        scope.protos[name] = _Proto(name, interface, body)

    def _interface_field(self, f: Element, scope: _Scope) -> FieldDecl:
        if f.tag != "field":
            raise self.error(f, f"ProtoInterface holds <field> elements, found <{f.tag}>")
        try:
            access = ACCESS_ALIASES.get(f.attrib.get("accessType", ""), f.attrib.get("accessType", ""))
            ft, ndt = field_type(f.attrib.get("type", ""))
        except KeyError:
            raise self.error(f, f"unknown field type {f.attrib.get('type')!r}") from None
        if access not in ("field", "exposedField", "eventIn", "eventOut"):
            raise self.error(f, f"unknown accessType {f.attrib.get('accessType')!r}")
        fname = f.attrib.get("name")
        if not fname:
            raise self.error(f, "a ProtoInterface field needs a name")
        fd0 = FieldDecl(access, ft, fname, None, ndt)
        default = None
        if not fd0.is_event:
            default = self._given_value(fd0, f, scope)
        return FieldDecl(access, ft, fname, default, ndt)

    def _given_value(self, fd: FieldDecl, el: Element, scope: _Scope):
        """The value of a <field>/<fieldValue>: its ``value`` attribute or its node children."""
        ft = fd.type
        if ft.kind == "node":
            items = [self.node(c, scope) for c in el.children]
            return items if ft.multi else (items[0] if items else None)
        try:
            if "value" in el.attrib:
                return parse_field_text(ft, fd, el.attrib["value"])
            return zero_value(ft)
        except (TypeError, ValueError) as e:
            raise self.error(el, f"{fd.name}: {e}") from None

    def _instance(self, el: Element, scope: _Scope) -> Node:
        if "USE" in el.attrib:
            node = scope.defs.get(el.attrib["USE"])
            if node is None:
                raise self.error(el, f"USE of {el.attrib['USE']!r}, which no DEF before it defines")
            return node
        name = el.attrib.get("name")
        proto = scope.protos.get(name or "")
        if proto is None:
            if name in NODE_TYPES:  # a ProtoInstance of a built-in node
                node = Node(name, el.attrib.get("DEF") or None)
                for fv in el.children:
                    fd = node.decl.fields.get(fv.attrib.get("name", ""))
                    if fv.tag == "fieldValue" and fd is not None and not fd.is_event:
                        node.set(fd.name, self._given_value(fd, fv, scope))
                return node
            raise self.error(el, f"ProtoInstance of {name!r}, which no ProtoDeclare before it declares")
        env = {k: fd.default for k, fd in proto.interface.items() if not fd.is_event}
        for fv in el.children:
            if fv.tag != "fieldValue":
                raise self.error(fv, f"ProtoInstance holds <fieldValue> elements, found <{fv.tag}>")
            fd = proto.interface.get(fv.attrib.get("name", ""))
            if fd is None:
                raise self.error(fv, f"PROTO {name} has no field {fv.attrib.get('name')!r} "
                                     f"(fields: {', '.join(proto.interface) or 'none'})")
            if fd.is_event:
                raise self.error(fv, f"{name}.{fd.name} is an {fd.access}; it cannot be given a value")
            env[fd.name] = self._given_value(fd, fv, scope)
        inner = _Scope({}, dict(scope.protos), is_env=env, routes=None)
        nodes = []
        for b in proto.body.children:
            if b.tag == "ProtoDeclare":
                self.proto_declare(b, inner)
            elif b.tag != "ROUTE":
                nodes.append(self.node(b, inner))
        if not nodes:
            raise self.error(el, f"PROTO {name} has no body node")
        node = nodes[0]
        node.proto_name = name
        node.location = el.location(self.filename)
        if el.attrib.get("DEF"):
            node.def_name = el.attrib["DEF"]
            scope.defs[node.def_name] = node
        return node

    def _connect(self, node: Node, el: Element, scope: _Scope) -> None:
        if scope.is_env is None:
            raise self.error(el, "<IS> outside a ProtoBody")
        for c in el.children:
            if c.tag != "connect":
                raise self.error(c, f"<IS> holds <connect> elements, found <{c.tag}>")
            nf, pf = c.attrib.get("nodeField", ""), c.attrib.get("protoField", "")
            fd = node.decl.fields.get(nf)
            if fd is None:
                raise self.error(c, f"{node.decl.name} has no field {nf!r}")
            if fd.is_event:
                continue  # event connections carry no value
            if pf not in scope.is_env:
                raise self.error(c, f"IS {pf}: the PROTO has no field {pf!r}")
            try:
                node.set(nf, coerce(fd.type, scope.is_env[pf]))
            except (TypeError, ValueError) as e:
                raise self.error(c, f"IS {pf}: {e}") from None


def infer_container(parent_decl, child: Node) -> str | None:
    """The field an X3D child element fills when it has no ``containerField``.

    The X3D default for the child's type when the parent has that field; else the
    parent's only node field that accepts the child.
    """
    default = "children"
    for ndt in sorted(child.decl.ndts):
        if ndt in _CONTAINER_BY_NDT:
            default = _CONTAINER_BY_NDT[ndt]
            break
    fd = parent_decl.fields.get(default)
    if fd is not None and fd.type.kind == "node" and not fd.is_event:
        return default
    fits = [f.name for f in parent_decl.data_fields() if f.type.kind == "node" and node_data_type_ok(f, child)]
    return fits[0] if len(fits) == 1 else default


# ---------------------------------------------------------------------- writing
_NOT_XML = re.compile("[^\t\n\r\x20-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]")


def attr(text: str) -> str:
    """XML attribute value text, double-quoted (newlines and tabs kept as character refs).

    ``ValueError`` for characters XML 1.0 cannot hold at all (controls, U+FFFE ...).
    """
    bad = _NOT_XML.search(text)
    if bad:
        raise ValueError(f"character U+{ord(bad.group()):04X} cannot be written in XML")
    return '"' + escape(text, {'"': "&quot;", "\n": "&#10;", "\r": "&#13;", "\t": "&#9;"}) + '"'


class NodeWriter:
    """Writes nodes as elements.

    Parameters
    ----------
    style : {'x3d', 'xmt'}
    names : dict of int to str
        DEF names by node id (:func:`pyafx.formats.vrml_write.assign_names`).
    """

    def __init__(self, style: str, names: dict[int, str], indent: str = " "):
        self.style = style
        self.names = names
        self.indent = indent
        self.written: set[int] = set()
        self.out: list[str] = []
        #: MF fields written empty while their default is not (GPAC's XMT reader skips them).
        self.empty_fields: list[str] = []

    def node(self, node: Node, level: int, container: str | None = None) -> None:
        """Append ``node`` at indentation ``level``; ``container`` is the X3D
        containerField to state (None: the default applies)."""
        o = self.out
        pad = self.indent * level
        name = self.names.get(id(node))
        cf = f" containerField={attr(container)}" if container else ""
        if id(node) in self.written and name:
            o.append(f"{pad}<{node.decl.name} USE={attr(name)}{cf}/>\n")
            return
        self.written.add(id(node))
        head = f"{pad}<{node.decl.name}" + (f" DEF={attr(name)}" if name else "") + cf
        attrs, kids = [], []
        for fd in node.decl.data_fields():
            if not should_write(node, fd):
                continue
            v = node.get(fd.name)
            if fd.type.kind == "node":
                if v:
                    kids.append((fd, v if fd.type.multi else [v]))
                continue
            text = format_field_text(fd.type, fd, v, enum_names=self.style == "x3d")
            if not text and fd.type.multi:
                self.empty_fields.append(f"{node.label()}.{fd.name}")
            try:
                attrs.append(f" {fd.name}={attr(text)}")
            except ValueError as e:
                raise FormatError(f"{e} (use .bt, .wrl or .x3dv)", path=f"{node.label()}.{fd.name}") from None
        if not kids:
            o.append(head + "".join(attrs) + "/>\n")
            return
        o.append(head + "".join(attrs) + ">\n")
        for fd, items in kids:
            if self.style == "xmt":
                o.append(f"{pad}{self.indent}<{fd.name}>\n")
                for c in items:
                    self.node(c, level + 2)
                o.append(f"{pad}{self.indent}</{fd.name}>\n")
            else:
                for c in items:
                    self.node(c, level + 1, None if infer_container(node.decl, c) == fd.name else fd.name)
        o.append(f"{pad}</{node.decl.name}>\n")

    def route(self, r: Route, level: int) -> None:
        self.out.append(f"{self.indent * level}<ROUTE fromNode={attr(self.name(r.from_node))} "
                        f"fromField={attr(r.from_field)} toNode={attr(self.name(r.to_node))} "
                        f"toField={attr(r.to_field)}/>\n")

    def name(self, node: Node) -> str:
        return self.names.get(id(node)) or node.def_name or "UNNAMED"


def should_write(node: Node, fd: FieldDecl) -> bool:
    """Is the field written (set and not equal to its default, or always written)?"""
    if fd.always_write:
        return True
    if fd.name not in node.values:
        return False
    return not values_equal(fd.type, node.values[fd.name], fd.default)


__all__ = ["parse_field_text", "format_field_text", "NodeReader", "NodeWriter", "infer_container",
           "attr", "should_write"]
