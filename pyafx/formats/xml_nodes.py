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
from pyafx.scene.fields import (ACCESS_ALIASES, ACCESS_X3D, FIELD_TYPES, FieldType, coerce, field_type, format_floats, quote_string,
                            values_equal, zero_value)
from pyafx.scene.fields import RawValue
from pyafx.scene.node import EXTENSIBLE, NODE_TYPES, FieldDecl, Node, NodeDecl, node_data_type_ok
from pyafx.scene.nodes.x3d4 import CONTAINER_FIELD, RENAMED
from pyafx.scene.scene import KeptRoute, Route
from pyafx.formats.vrml import _ANY_NDT, event_field
from pyafx.formats.vrml_unknown import opaque_node_decl, with_unknown_field

ANY_NDT = _ANY_NDT
from pyafx.formats.xml_safe import Element

#: GPAC's XMT field type names (``type="Float"``) → the VRML ones.
_XMT_TYPES = {"Boolean": "SFBool", "Integer": "SFInt32", "Color": "SFColor", "Vector2": "SFVec2f",
              "Image": "SFImage", "Time": "SFTime", "Float": "SFFloat", "Vector3": "SFVec3f",
              "Rotation": "SFRotation", "String": "SFString", "Node": "SFNode", "Booleans": "MFBool",
              "Integers": "MFInt32", "Colors": "MFColor", "Vector2s": "MFVec2f", "Vector2Array": "MFVec2f",
              "Times": "MFTime", "Floats": "MFFloat", "Vector3s": "MFVec3f", "Vector3Array": "MFVec3f",
              "Rotations": "MFRotation", "Strings": "MFString", "Nodes": "MFNode"}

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
    # pixels are unsigned (0xFF0000FF is one RGBA pixel): undo the 32-bit sign of _int
    px = np.where(px < 0, px + 2**32, px)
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
    if ft.kind == "opaque":
        return v.as_syntax("xml")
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
    body: Element | None              #: None: an ExternProtoDeclare
    builtin: str | None = None        #: an EXTERNPROTO naming a built-in node (urn:...)
    unresolved: NodeDecl | None = None
    urls: list = field(default_factory=list)


@dataclass
class _Scope:
    defs: dict[str, Node]
    protos: dict[str, _Proto] = field(default_factory=dict)
    is_env: dict | None = None
    routes: list | None = None        # ROUTE elements seen (resolved later), None = dropped
    is_events: frozenset = frozenset()   # the PROTO's event fields (an IS to one carries no value)


class NodeReader:
    """Builds nodes from elements of one file.

    Parameters
    ----------
    filename : str or None
    style : {'x3d', 'xmt'}
    warnings : list of str
        Where "accepted and ignored" notes go (the scene's ``warnings``).
    """

    def __init__(self, filename: str | None, style: str, warnings: list[str], strict: bool = False):
        self.filename = filename
        self.style = style
        self.warnings = warnings
        self.strict = strict   # refuse unknown node types, fields and ROUTE events (else keep them)
        self._warned: set[str] = set()
        self._open: set[int] = set()           # nodes whose element is being read
        self._in_script_field = False
        #: XMT-A: reads the commands of a Conditional / InputSensor buffer element (set by the
        #: XMT reader).
        self.command_reader = None
        #: EXTERNPROTO declarations of the file's top level, as VRML text (``Scene.protos``).
        self.extern_texts: list[str] = []
        #: ``(node, field, element)`` of the buffers still to read (see :meth:`read_buffers`).
        self.pending_buffers: list = []

    def read_buffers(self) -> None:
        """Read the command buffers met so far (XMT-A), now that every DEF before is known."""
        while self.pending_buffers:
            node, fname, el = self.pending_buffers.pop(0)
            node.set(fname, self.command_reader(el))

    def _where(self, el: Element) -> str:
        return str(el.location(self.filename))

    def error(self, el: Element, message: str) -> ParseError:
        return ParseError(message, el.location(self.filename))

    def _warn(self, key: str, message: str) -> None:
        if key not in self._warned:
            self._warned.add(key)
            self.warnings.append(message)

    # ---------------------------------------------------------------- nodes
    def node(self, el: Element, scope: _Scope) -> Node | None:
        """One node element (a ``USE`` returns the shared node)."""
        if el.tag == "ProtoInstance":
            return self._instance(el, scope)
        if "USE" in el.attrib:
            name = el.attrib["USE"]
            node = scope.defs.get(name)
            if node is None:
                raise self.error(el, f"USE of {name!r}, which no DEF before it defines")
            if node.decl.name != el.tag and node.proto_name != el.tag and not self._liberal_use(node, el):
                raise self.error(el, f"<{el.tag} USE={name!r}> names a {node.decl.name} node")
            if id(node) in self._open and not self._in_script_field:
                raise self.error(el, f"USE {name} inside the node {name} itself (a cycle); only a "
                                     f"Script's field may hold its ancestors")
            extra = [k for k in el.attrib if k not in _META_ATTRS]
            if extra or el.children:
                raise self.error(el, f"<{el.tag} USE={name!r}> cannot also set fields ({', '.join(extra) or 'children'})")
            return node
        decl = NODE_TYPES.get(el.tag)
        if decl is None:
            if self.strict:
                raise self.error(el, f"unknown node type <{el.tag}>")
            self._warn(f"unknown node {el.tag}", f"{self._where(el)}: unknown node type <{el.tag}>: kept "
                       f"as written, with its fields and children, and not drawn")
            decl = opaque_node_decl(el.tag, _ANY_NDT)
        if decl.ignored:
            self._warn(el.tag, f"{el.tag} nodes are accepted and ignored")
        node = Node(decl, el.attrib.get("DEF") or None)
        node.location = el.location(self.filename)
        for key, text in el.attrib.items():
            if (key in _META_ATTRS and key not in node.decl.fields) or key.startswith("xmlns") or ":" in key:
                continue      # (FontStyle.style is a field, not the HTML attribute)
            fd = node.decl.fields.get(key)
            if fd is None and (decl.name, key) in RENAMED:   # X3D 4.0's name (Switch.children)
                key = RENAMED[decl.name, key]
                fd = node.decl.fields.get(key)
            if fd is None and not self.strict:
                self._unknown_field(node, key, el)
                with_unknown_field(node, key, FIELD_TYPES["Opaque"])
                node.values[key] = RawValue(text, "xml")
                node.field_locations[key] = el.location(self.filename)
                continue
            if fd is None:
                raise self.error(el, f"{decl.name} has no field {key!r}")
            if fd.is_event:
                raise self.error(el, f"{decl.name}.{key} is an {fd.access}; it cannot be given a value")
            try:
                node.set(key, parse_field_text(fd.type, fd, text), el.location(self.filename))
            except (TypeError, ValueError) as e:
                if self.strict:
                    raise self.error(el, f"{decl.name}.{key}: {e}") from None
                # a value of another shape than pyafx's table has (MPEG-4 and X3D declare
                # Layout.size, NurbsCurve2D.controlPoint differently): the field keeps its
                # default (every reader of the field can rely on its type), the file loads
                self._warn(f"value {decl.name}.{key}", f"{self._where(el)}: {decl.name}.{key}: {e}; the value "
                           f"is not read and the field keeps its default")
        kids: dict[str, list[Node]] = {}
        if node.def_name:
            # known from its start tag on: a Script's field may hold the node's ancestors
            scope.defs[node.def_name] = node
        self._open.add(id(node))
        try:
            for child in el.children:
                if child.tag == "field" and decl.name in EXTENSIBLE:
                    self._script_field(node, child, scope)
                    continue
                self._child(node, child, scope, kids)
        finally:
            self._open.discard(id(node))
        decl = node.decl      # (with the Script's own fields)
        for fname, items in kids.items():
            fd = decl.fields[fname]
            # an SF node field's wrapper with no node in it (<geometry></geometry>) holds NULL
            node.set(fname, items if fd.type.multi or fd.type.kind == "commands" else (items[-1] if items else None))
        return node

    def _child(self, node: Node, el: Element, scope: _Scope, kids: dict) -> None:
        decl = node.decl
        if el.tag == "ROUTE":
            if scope.routes is not None:
                scope.routes.append((el, scope))
            return
        if self.style == "xmt":
            fd = decl.fields.get(el.tag)
            if fd is not None and fd.type.kind == "commands" and self.command_reader is not None:
                # read once the whole scene is: a buffer may name nodes DEF'd after it
                kids[fd.name] = []
                self.pending_buffers.append((node, fd.name, el))
                return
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
        if el.tag == "ExternProtoDeclare":
            self.extern_proto_declare(el, scope)
            return
        if el.tag.startswith("Metadata") and (el.tag not in NODE_TYPES or "metadata" not in decl.fields):
            # (the X3D Metadata* nodes are read where the parent has a metadata field)
            self._warn(el.tag, f"{el.tag} nodes are ignored")
            self.skipped(el, scope)
            return
        child = self.node(el, scope)
        fname = el.attrib.get("containerField") or infer_container(decl, child)
        fname = RENAMED.get((decl.name, fname), fname)   # X3D 4.0's name (Switch.children)
        fd = decl.fields.get(fname) if fname else None
        if fd is None and fname and not self.strict:
            # a node field no table declares: kept, holding its nodes
            self._unknown_field(node, fname, el)
            fd = with_unknown_field(node, fname, FIELD_TYPES["MFNode"])
        if fd is None or fd.type.kind != "node" or fd.is_event:
            raise self.error(el, f"{decl.name} has no node field {fname!r} for a {child.decl.name} "
                                 f"(set containerField)")
        if not fd.unknown:
            self._check_ndt(node, fd, child, el)
        kids.setdefault(fd.name, []).append(child)

    def _unknown_field(self, node: Node, key: str, el: Element) -> None:
        if not node.decl.unknown:
            self._warn(f"unknown field {node.decl.name}.{key}",
                       f"{self._where(el)}: {node.decl.name} has no field {key!r}: its value is kept as "
                       f"written and not used")

    def _liberal_use(self, node: Node, el: Element) -> bool:
        """A USE whose element names another type: refused when strict, else a warning (the
        browsers take the DEF's node)."""
        if self.strict:
            return False
        self._warn(f"use {el.tag}", f"{self._where(el)}: <{el.tag} USE={el.attrib['USE']!r}> names a "
                   f"{node.decl.name} node: the {node.decl.name} is used")
        return True
    def _script_field(self, node: Node, f: Element, scope: _Scope) -> None:
        """A Script's ``<field>``: a new row of its interface, with its value or nodes."""
        fd0 = self._field_decl(f, ("accessType", "vrml97Hint"))
        decl = node.decl
        # a file may declare a name its table also has (X3D 3 scripts declare 'metadata';
        # an interface field may be called 'field'): only its own second row is refused
        table = decl.base.fields if decl.base is not None else decl.fields
        if fd0.name in decl.fields and decl.fields[fd0.name] is not table.get(fd0.name):
            raise self.error(f, f"{decl.name} already has a field {fd0.name!r}")
        if decl.base is None:
            decl = NodeDecl(decl.name, decl.ndts, dict(decl.fields), family=decl.family, base=decl)
            object.__setattr__(node, "decl", decl)
        decl.fields.pop(fd0.name, None)   # the file's order, also for a table name redeclared
        if fd0.is_event:
            decl.fields[fd0.name] = fd0
            return
        fd = FieldDecl(fd0.access, fd0.type, fd0.name, zero_value(fd0.type), fd0.ndt)
        decl.fields[fd.name] = fd
        self._in_script_field = True
        try:
            value = self._given_value(fd, f, scope)
        finally:
            self._in_script_field = False
        node.set(fd.name, value, f.location(self.filename))

    def _field_decl(self, f: Element, access_keys=("accessType",)) -> FieldDecl:
        """The name, type and access of a ``<field>`` element (no default yet)."""
        raw = next((f.attrib[k] for k in access_keys if k in f.attrib), "")
        access = ACCESS_ALIASES.get(raw, raw)
        try:
            ft, ndt = field_type(_XMT_TYPES.get(f.attrib.get("type", ""), f.attrib.get("type", "")))
        except KeyError:
            raise self.error(f, f"unknown field type {f.attrib.get('type')!r}") from None
        if access not in ("field", "exposedField", "eventIn", "eventOut"):
            raise self.error(f, f"unknown accessType {raw!r}")
        fname = f.attrib.get("name")
        if not fname:
            raise self.error(f, "a <field> needs a name")
        return FieldDecl(access, ft, fname, None, ndt)

    def _check_ndt(self, node: Node, fd: FieldDecl, child: Node, el: Element) -> None:
        if not node_data_type_ok(fd, child) and not self.strict:
            # read liberally: kept where the file put it (validate reports it; drawing skips it)
            self._warn(f"ndt {fd.name} {child.decl.name}",
                       f"{self._where(el)}: a {child.decl.name} node cannot be the value of "
                       f"{node.decl.name}.{fd.name}: kept, and not used")
            return
        if not node_data_type_ok(fd, child):
            raise self.error(el, f"a {child.decl.name} node cannot be the value of {node.decl.name}."
                                 f"{fd.name} (needs a {fd.ndt[2:-4] if fd.ndt else ''} node)")

    # ---------------------------------------------------------------- ROUTEs
    def route(self, el: Element, scope: _Scope) -> "Route | KeptRoute":
        ends = []
        keys = (("fromNode", "fromField", True), ("toNode", "toField", False))
        for nk, fk, _ in keys:
            if nk not in el.attrib or fk not in el.attrib:
                raise self.error(el, f"ROUTE needs {nk} and {fk}")
        # both ends as written first: a ROUTE kept liberally gives back both, whichever failed
        written = [(scope.defs.get(el.attrib[nk], el.attrib[nk]), el.attrib[fk]) for nk, fk, _ in keys]
        for nk, fk, out in keys:
            node = scope.defs.get(el.attrib[nk])
            try:
                if node is None:
                    raise ValueError(f"ROUTE names {el.attrib[nk]!r}, which no DEF defines")
                ends.append((node, event_field(node, el.attrib[fk], out)))
            except ValueError as e:
                if self.strict:
                    raise self.error(el, str(e)) from None
                self._warn(f"route {el.attrib}", f"{self._where(el)}: {e}; the ROUTE is kept as written "
                           f"and not run")
                ends = None
                break
        if ends is None:
            return KeptRoute(*written[0], *written[1], el.location(self.filename))
        (n1, f1), (n2, f2) = ends
        t1, t2 = n1.decl.fields[f1].type, n2.decl.fields[f2].type
        if "opaque" in (t1.kind, t2.kind) or n1.decl.unknown or n2.decl.unknown:
            return KeptRoute(written[0][0], written[0][1], written[1][0], written[1][1],
                             el.location(self.filename))
        if t1 is not t2 and not self.strict:
            self._warn(f"route {el.attrib}", f"{self._where(el)}: ROUTE {n1.label()}.{f1} TO {n2.label()}.{f2}: "
                       f"types differ ({t1.name} vs {t2.name}); the ROUTE is kept as written and not run")
            return KeptRoute(n1, f1, n2, f2, el.location(self.filename),
                             reason=f"types differ ({t1.name} vs {t2.name})")
        if t1 is not t2:
            raise self.error(el, f"ROUTE {n1.label()}.{f1} TO {n2.label()}.{f2}: types differ "
                                 f"({t1.name} vs {t2.name})")
        return Route(n1, f1, n2, f2, el.location(self.filename))

    def resolve_routes(self, scope: _Scope, kept: list | None = None) -> list[Route]:
        """The ROUTEs met in ``scope``; those kept liberally (:class:`KeptRoute`) go to ``kept``."""
        out = []
        for el, sc in (scope.routes or []):
            r = self.route(el, sc)
            if isinstance(r, KeptRoute):
                if kept is not None:
                    kept.append(r)
            else:
                out.append(r)
        return out

    # ---------------------------------------------------------------- PROTOs (X3D)
    def proto_declare(self, el: Element, scope: _Scope) -> None:
        if "locations" in el.attrib:      # GPAC's XMT-A spelling of an EXTERNPROTO
            self.extern_proto_declare(el, scope)
            return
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
        if body is None:
            raise self.error(el, f"ProtoDeclare {name} has no ProtoBody")
        # (a body without nodes is an error only where the PROTO is instanced)
        scope.protos[name] = _Proto(name, interface, body)

    def skipped(self, el: Element, scope: _Scope) -> None:
        """An element left out of the scene (metadata): its DEFs still name nodes a later
        USE may take (Titania keeps its editor's Viewpoints in MetadataSets)."""
        try:
            self.node(el, scope)
        except ParseError:
            pass      # content of an unknown kind: nothing it DEFs can be USE'd

    def extern_proto_declare(self, el: Element, scope: _Scope) -> None:
        """``<ExternProtoDeclare name url>`` with ``<field>`` rows. A ``urn:`` URL naming a
        built-in node makes instances of that node; anything else keeps the instances as
        nodes of the declared interface (not drawn), with a warning, as the BT/VRML reader
        does for an EXTERNPROTO it cannot load."""
        name = el.attrib.get("name")
        if not name:
            raise self.error(el, "ExternProtoDeclare needs a name")
        interface = {}
        for f in el.children:
            if f.tag != "field":
                raise self.error(f, f"ExternProtoDeclare holds <field> elements, found <{f.tag}>")
            fd = self._field_decl(f, ("accessType", "vrml97Hint"))
            if not fd.is_event:   # (GPAC's XMT gives them defaults)
                fd = FieldDecl(fd.access, fd.type, fd.name, self._given_value(fd, f, scope), fd.ndt)
            interface[fd.name] = fd
        try:
            urls = parse_field_text(FIELD_TYPES["MFString"], None,
                                    el.attrib.get("url", el.attrib.get("locations", "")))
        except (TypeError, ValueError) as e:
            raise self.error(el, f"ExternProtoDeclare {name}.url: {e}") from None
        if scope.routes is not None and scope.is_env is None:
            # the file's own declaration, kept in VRML form as the VRML reader keeps it, so
            # the .wrl / .x3dv / BT writers declare what they write instances of
            rows = " ".join(f"{fd.access} {fd.type.name} {fd.name}" for fd in interface.values())
            self.extern_texts.append(f"EXTERNPROTO {name} [ {rows} ] "
                                     f"[ {' '.join(quote_string(u) for u in urls)} ]")
        for url in urls:
            alias = url.rsplit(":", 1)[-1] if url.startswith("urn:") else None
            if alias in NODE_TYPES:
                scope.protos[name] = _Proto(name, interface, None, builtin=alias, urls=urls)
                return
        self._warn(f"EXTERNPROTO {name}", f"EXTERNPROTO {name}: not loaded from its URL(s) "
                   f"({', '.join(urls) or 'none'}); its instances are kept as {name} nodes with the "
                   f"declared interface, and are not drawn")
        decl = NodeDecl(name, ANY_NDT, dict(interface), family="externproto")
        scope.protos[name] = _Proto(name, interface, None, unresolved=decl, urls=urls)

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
            elements = [w for c in el.children for w in (c.children if c.tag in ("node", "nodes") else [c])]
            items = [self.node(c, scope) for c in elements]
            return items if ft.multi else (items[0] if items else None)
        try:
            key = "value" if "value" in el.attrib else next(
                (k for k in el.attrib if k.endswith("Value")), None)     # GPAC's XMT: floatValue=...
            if key is not None:
                return parse_field_text(ft, fd, el.attrib[key])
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
            if self.strict:
                raise self.error(el, f"ProtoInstance of {name!r}, which no ProtoDeclare before it declares")
            return self._opaque_instance(el, name or "ProtoInstance", scope)
        if proto.body is None:      # an ExternProtoDeclare
            node = Node(proto.unresolved or proto.builtin, el.attrib.get("DEF") or None)
            node.location = el.location(self.filename)
            if node.def_name:
                scope.defs[node.def_name] = node
            for fv in el.children:
                fd = node.decl.fields.get(fv.attrib.get("name", ""))
                if fv.tag != "fieldValue" or fd is None or fd.is_event:
                    raise self.error(fv, f"EXTERNPROTO {name} has no field {fv.attrib.get('name')!r} "
                                         f"to give a value")
                node.set(fd.name, self._given_value(fd, fv, scope))
            return node
        env = {k: fd.default for k, fd in proto.interface.items() if not fd.is_event}
        env = {k: fd.default for k, fd in proto.interface.items() if not fd.is_event}
        for fv in el.children:
            if fv.tag == "IS" and scope.is_env is not None:
                # a nested instance's fields bound to the enclosing PROTO's
                for c in fv.children:
                    nf, pf = c.attrib.get("nodeField", ""), c.attrib.get("protoField", "")
                    fd = proto.interface.get(nf)
                    if c.tag != "connect" or fd is None:
                        raise self.error(c, f"PROTO {name} has no field {nf!r} to connect")
                    if not fd.is_event and pf in scope.is_env:
                        env[nf] = scope.is_env[pf]
                continue
            if fv.tag != "fieldValue":
                raise self.error(fv, f"ProtoInstance holds <fieldValue> elements, found <{fv.tag}>")
            fd = proto.interface.get(fv.attrib.get("name", ""))
            if fd is None:
                raise self.error(fv, f"PROTO {name} has no field {fv.attrib.get('name')!r} "
                                     f"(fields: {', '.join(proto.interface) or 'none'})")
            if fd.is_event:
                raise self.error(fv, f"{name}.{fd.name} is an {fd.access}; it cannot be given a value")
            env[fd.name] = self._given_value(fd, fv, scope)
        inner = _Scope({}, dict(scope.protos), is_env=env, routes=None,
                       is_events=frozenset(k for k, fd in proto.interface.items() if fd.is_event))
        nodes = []
        for b in proto.body.children:
            if b.tag == "ProtoDeclare":
                self.proto_declare(b, inner)
            elif b.tag != "ROUTE":
                nodes.append(self.node(b, inner))
        if not nodes:
            # (Titania writes such PROTOs as field holders): an instance of the interface alone
            self._warn(f"empty PROTO {name}", f"PROTO {name} has no body node: its instances are "
                       f"kept as {name} nodes with the declared interface, and are not drawn")
            node = Node(NodeDecl(name, ANY_NDT, dict(proto.interface), family="externproto"),
                        el.attrib.get("DEF") or None)
            for k, v in env.items():
                node.set(k, v)
            if node.def_name:
                scope.defs[node.def_name] = node
            return node
        node = nodes[0]
        node.proto_name = name
        node.location = el.location(self.filename)
        if el.attrib.get("DEF"):
            node.def_name = el.attrib["DEF"]
            scope.defs[node.def_name] = node
        return node

    def _opaque_instance(self, el: Element, name: str, scope: _Scope) -> Node:
        """Read liberally: a ProtoInstance of a PROTO no ProtoDeclare gives (an
        ExternProtoDeclare's, which pyafx does not load) → an opaque node of that name,
        its fieldValues kept as its fields."""
        self._warn(f"instance {name}", f"{self._where(el)}: ProtoInstance of {name!r}, which no "
                   f"ProtoDeclare before it declares: kept as a {name} node, and not drawn")
        node = Node(opaque_node_decl(name, _ANY_NDT), el.attrib.get("DEF") or None)
        node.location = el.location(self.filename)
        for fv in el.children:
            fname = fv.attrib.get("name")
            if fv.tag != "fieldValue" or not fname or fname in node.decl.fields:
                continue
            if fv.children:
                with_unknown_field(node, fname, FIELD_TYPES["MFNode"])
                node.values[fname] = [self.node(c, scope) for c in fv.children]
            else:
                with_unknown_field(node, fname, FIELD_TYPES["Opaque"])
                node.values[fname] = RawValue(fv.attrib.get("value", ""), "xml")
        if node.def_name:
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
            if fd.is_event or (pf not in scope.is_env and pf in scope.is_events):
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
    if child.decl.unknown:   # an unknown type has no known default: X3D's most common one
        return default
    for ndt in sorted(child.decl.ndts):
        if ndt in _CONTAINER_BY_NDT:
            default = _CONTAINER_BY_NDT[ndt]
            break
    else:   # X3D 4.0's own default for the type (Web3D's tables), e.g. Metadata* → metadata
        default = CONTAINER_FIELD.get(child.decl.name, default)
    fd = parent_decl.fields.get(default)
    if fd is not None and fd.type.kind == "node" and not fd.is_event:
        return default
    fits = [f.name for f in parent_decl.data_fields() if f.type.kind == "node" and node_data_type_ok(f, child)]
    return fits[0] if len(fits) == 1 else default


# ---------------------------------------------------------------------- writing
_NOT_XML = re.compile("[^\t\n\r\x20-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]")


def attr(text: str) -> str:
    """XML attribute value text, double-quoted (newlines and tabs kept as character refs).

    A :class:`~pyafx.base.errors.FormatError` for characters XML 1.0 cannot hold at all
    (controls, U+FFFE ...): a writer refuses the scene, naming the format that can.

    Examples
    --------
    >>> attr('a "b"')
    '"a &quot;b&quot;"'
    >>> attr("a\\x00b")
    Traceback (most recent call last):
    ...
    pyafx.base.errors.FormatError: character U+0000 cannot be written in XML (use .bt, .wrl or .x3dv)
    """
    bad = _NOT_XML.search(text)
    if bad:
        raise FormatError(f"character U+{ord(bad.group()):04X} cannot be written in XML (use .bt, .wrl or .x3dv)")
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
        #: XMT-A: writes one command of a Conditional / InputSensor buffer (set by the XMT
        #: writer); None in X3D, which has no commands: the buffers are left out, listed in
        #: :attr:`dropped_buffers`.
        self.command_writer = None
        self.command_filter = None
        #: EXTERNPROTOs whose instances were written (their declarations go before them).
        self.extern_protos: dict[str, NodeDecl] = {}
        self.dropped_buffers: list[str] = []

    def node(self, node: Node, level: int, container: str | None = None) -> None:
        """Append ``node`` at indentation ``level``; ``container`` is the X3D
        containerField to state (None: the default applies)."""
        o = self.out
        pad = self.indent * level
        name = self.names.get(id(node))
        cf = f" containerField={attr(container)}" if container else ""
        if id(node) in self.written and name:
            tag = "ProtoInstance" if node.decl.family == "externproto" else node.decl.name
            o.append(f"{pad}<{tag} USE={attr(name)}{cf}/>\n")
            return
        self.written.add(id(node))
        if node.decl.family == "externproto":
            self._extern_instance(node, level, name, cf)
            return
        head = f"{pad}<{node.decl.name}" + (f" DEF={attr(name)}" if name else "") + cf
        attrs, kids = [], []
        own = {f.name for f in node.decl.declared_fields()} if node.decl.base is not None \
            and node.decl.base.name in EXTENSIBLE else set()
        if own:
            kids.append((None, [f for f in node.decl.fields.values() if f.name in own]))
        for fd in node.decl.data_fields():
            if fd.name in own or not should_write(node, fd):
                continue
            v = node.get(fd.name)
            if fd.type.kind == "node":
                if v:
                    kids.append((fd, v if fd.type.multi else [v]))
                elif fd.unknown:   # an unknown field holding NULL or []: nothing XML can say
                    pass
                continue
            if fd.type.kind == "commands":
                if v and self.command_writer is not None:
                    kids.append((fd, v))
                elif v:
                    self.dropped_buffers.append(f"{node.label()}.{fd.name}")
                continue
            text = format_field_text(fd.type, fd, v, enum_names=self.style == "x3d")
            if not text and fd.type.multi:
                self.empty_fields.append(f"{node.label()}.{fd.name}")
            try:
                attrs.append(f" {fd.name}={attr(text)}")
            except FormatError as e:
                raise FormatError(e.message, path=f"{node.label()}.{fd.name}") from None
        if not kids:
            o.append(head + "".join(attrs) + "/>\n")
            return
        o.append(head + "".join(attrs) + ">\n")
        for fd, items in kids:
            if fd is None:
                for f in items:
                    self._declared_field(node, f, level + 1)
            elif fd.type.kind == "commands":
                o.append(f"{pad}{self.indent}<{fd.name}>\n")
                for c in (self.command_filter(items) if self.command_filter else items):
                    self.command_writer(c, level + 2)
                o.append(f"{pad}{self.indent}</{fd.name}>\n")
            elif self.style == "xmt":
                o.append(f"{pad}{self.indent}<{fd.name}>\n")
                for c in items:
                    self.node(c, level + 2)
                o.append(f"{pad}{self.indent}</{fd.name}>\n")
            else:
                # a field kept liberally (or of a kept node) states its name: a reader
                # cannot infer it without the node's table
                liberal = fd.unknown or node.decl.unknown
                for c in items:
                    same = not liberal and infer_container(node.decl, c) == fd.name
                    self.node(c, level + 1, None if same else fd.name)
        o.append(f"{pad}</{node.decl.name}>\n")

    def _extern_instance(self, node: Node, level: int, name: str | None, cf: str) -> None:
        """An instance of an EXTERNPROTO that was not loaded: ``<ProtoInstance>`` with its values."""
        o = self.out
        pad = self.indent * level
        self.extern_protos.setdefault(node.decl.name, node.decl)
        o.append(f"{pad}<ProtoInstance name={attr(node.decl.name)}" + (f" DEF={attr(name)}" if name else "")
                 + cf + ">\n")
        for fd in node.decl.data_fields():
            # every value, default or not: an ExternProtoDeclare states no defaults
            v = node.get(fd.name)
            if v is None and fd.type.kind != "node":
                continue          # a field the instance never gave (an interface without defaults)
            if fd.type.kind != "node":
                o.append(f"{pad}{self.indent}<fieldValue name={attr(fd.name)} "
                         f"value={attr(format_field_text(fd.type, fd, v))}/>\n")
                continue
            items = [x for x in (v if fd.type.multi else [v]) if x is not None]
            if not items:
                continue
            wrap = ("nodes" if fd.type.multi else "node") if self.style == "xmt" else None
            o.append(f"{pad}{self.indent}<fieldValue name={attr(fd.name)}>\n" + (f"<{wrap}>\n" if wrap else ""))
            for c in items:
                self.node(c, level + 2)
            o.append((f"</{wrap}>\n" if wrap else "") + f"{pad}{self.indent}</fieldValue>\n")
        o.append(f"{pad}</ProtoInstance>\n")

    def extern_declarations(self, urls: dict[str, list[str]], level: int) -> list[str]:
        """``<ExternProtoDeclare>`` of every EXTERNPROTO whose instances were written."""
        out = []
        pad = self.indent * level
        for pname, decl in self.extern_protos.items():
            url = attr(format_field_text(FIELD_TYPES['MFString'], None, urls.get(pname, [])))
            if self.style == "x3d":
                out.append(f"{pad}<ExternProtoDeclare name={attr(pname)} url={url}>\n")
            else:     # GPAC's XMT-A: a ProtoDeclare with locations and no body, fields with defaults
                out.append(f"{pad}<ProtoDeclare name={attr(pname)} locations={url}>\n")
            for fd in decl.fields.values():
                access = ACCESS_X3D[fd.access] if self.style == "x3d" else fd.access
                row = (f"{pad}{self.indent}<field name={attr(fd.name)} type={attr(fd.type.name)} "
                       f"{'accessType' if self.style == 'x3d' else 'vrml97Hint'}={attr(access)}")
                if self.style == "xmt" and not fd.is_event and fd.type.kind not in ("node", "commands") \
                        and fd.default is not None:
                    row += f" value={attr(format_field_text(fd.type, fd, fd.default))}"
                if self.style == "xmt" and not fd.is_event and fd.type.kind == "node":
                    # MP4Box needs the empty value stated
                    row += "><nodes></nodes></field>\n" if fd.type.multi else "><node>NULL</node></field>\n"
                else:
                    row += "/>\n"
                out.append(row)
            out.append(f"{pad}</{'ExternProtoDeclare' if self.style == 'x3d' else 'ProtoDeclare'}>\n")
        return out

    def _declared_field(self, node: Node, fd: FieldDecl, level: int) -> None:
        """A Script's own interface row as a ``<field>`` (with its value or nodes)."""
        o = self.out
        pad = self.indent * level
        access = ACCESS_X3D[fd.access] if self.style == "x3d" else fd.access
        key = "accessType" if self.style == "x3d" else "vrml97Hint"
        head = f"{pad}<field name={attr(fd.name)} type={attr(fd.type.name)} {key}={attr(access)}"
        v = None if fd.is_event else node.get(fd.name)
        if fd.is_event or (fd.type.kind != "node" and v is None):
            o.append(head + "/>\n")
            return
        if fd.type.kind != "node":
            o.append(head + f" value={attr(format_field_text(fd.type, fd, v, enum_names=False))}/>\n")
            return
        items = [x for x in (v if fd.type.multi else [v]) if x is not None]
        if not items:
            o.append(head + "/>\n")
            return
        o.append(head + ">\n")
        wrap = ("nodes" if fd.type.multi else "node") if self.style == "xmt" else None
        if wrap:     # GPAC's XMT wraps a node-valued field's nodes
            o.append(f"{pad}{self.indent}<{wrap}>\n")
        for c in items:
            self.node(c, level + (2 if wrap else 1))
        if wrap:
            o.append(f"{pad}{self.indent}</{wrap}>\n")
        o.append(f"{pad}</field>\n")

    def routes(self, routes: list[Route], level: int) -> list[str]:
        """Write the ROUTEs whose ends were written; the others are returned, in words.

        PROTO instances are written expanded (their first body node stands for them), so a
        ROUTE to another node of a PROTO body, reached through the instance's interface,
        has no node to name here."""
        lost = []
        for r in routes:
            if id(r.from_node) in self.written and id(r.to_node) in self.written:
                self.route(r, level)
            else:
                lost.append(f"ROUTE {r.from_node.label()}.{r.from_field} TO {r.to_node.label()}.{r.to_field}")
        return lost

    def route(self, r: "Route | KeptRoute", level: int) -> None:
        self.out.append(f"{self.indent * level}<ROUTE fromNode={attr(self.name(r.from_node))} "
                        f"fromField={attr(r.from_field)} toNode={attr(self.name(r.to_node))} "
                        f"toField={attr(r.to_field)}/>\n")

    def name(self, node: "Node | str") -> str:
        if isinstance(node, str):   # a kept ROUTE's end no DEF defined
            return node
        return self.names.get(id(node)) or node.def_name or "UNNAMED"


_EXTERN_RX = re.compile(r"\s*EXTERNPROTO\s+([^\s\[]+)")


def extern_urls(protos: list[str]) -> dict[str, list[str]]:
    """EXTERNPROTO name → its URLs, from the declarations a VRML/BT file kept as text.

    Examples
    --------
    >>> extern_urls(['EXTERNPROTO G [ exposedField SFNode obj ] ["a.wrl#G" "urn:x:G"]'])
    {'G': ['a.wrl#G', 'urn:x:G']}
    """
    out = {}
    for text in protos:
        m = _EXTERN_RX.match(text)
        if not m:
            continue
        tail = text[text.rfind("]") + 1:]
        if not tail.strip():      # the URLs were a [list]
            tail = text[text.rfind("[") + 1:text.rfind("]")]
        # (tokens, not strings: GPAC's files write one URL as ""od:20"")
        out[m.group(1)] = re.findall(r'[^"\s\[\]]+', tail)
    return out


def should_write(node: Node, fd: FieldDecl) -> bool:
    """Is the field written (set and not equal to its default, or always written)?"""
    if fd.unknown:   # kept as read: written back whatever it holds
        return fd.name in node.values
    if fd.always_write:
        return True
    if fd.name not in node.values:
        return False
    return not values_equal(fd.type, node.values[fd.name], fd.default)


__all__ = ["extern_urls", "parse_field_text", "format_field_text", "NodeReader", "NodeWriter", "infer_container",
           "attr", "should_write"]
