"""Reader for the VRML97 family of text encodings: MPEG-4 BT, VRML97 and X3D classic.

One tokenizer (:mod:`.vrml_lexer`) and one grammar serve all three dialects; the few
differences are switches on :class:`Dialect`. PROTOs are expanded at load (each
instance re-parses the PROTO body with the instance's field values bound to
``IS``), so the scene graph only ever holds built-in nodes.
"""

from __future__ import annotations

import dataclasses
import re
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pyafx.base.errors import Location, ParseError, PyafxError
from pyafx.base.gc_pause import collector_paused
from pyafx.base.recursion import recursion_room
from pyafx.scene import nodes as _nodes  # noqa: F401  (registers the node tables)
from pyafx.scene.fields import ACCESS_ALIASES, FIELD_TYPES, FieldType, coerce, field_type, zero_value
from pyafx.scene.nodes.x3d4 import RENAMED
from pyafx.scene.node import (EXTENSIBLE, NODE_TYPES, FieldDecl, Node, NodeDecl, ProtoInstance, ProtoStructure,
                              node_data_type_ok, reader_node, walk)
from pyafx.scene import xreplace
from pyafx.formats import bt_preprocess
from pyafx.scene.scene import Command, CommandBlock, Descriptor, KeptRoute, Route, Scene
from pyafx.formats.mpeg4_export import restore
from pyafx.formats.vrml_lexer import EOF, IDENT, NUMBER, PUNCT, STRING, Lexer
from pyafx.formats.vrml_unknown import UnknownReading, with_unknown_field

#: Node nesting deeper than this is refused (real scenes stay far below it).
MAX_NESTING = 200
#: Largest PixelTexture (SFImage) accepted, in pixels, unless the caller allows more.
DEFAULT_MAX_IMAGE_PIXELS = 64 * 1024 * 1024

_HEADERS = (
    (re.compile(r"#VRML V2\.0 utf8"), "wrl"),
    (re.compile(r"#X3D V(\d+\.\d+) utf8"), "x3dv"),
    (re.compile(r"#VRML V1\.0"), "vrml1"),
)
_ACCESS_WORDS = {"field", "exposedField", "eventIn", "eventOut", *ACCESS_ALIASES}
#: Every node data type: an unresolved EXTERNPROTO's instances may stand anywhere.
_ANY_NDT = frozenset({"SFWorldNode", *(n for d in NODE_TYPES.values() for n in d.ndts),
                      *(f.ndt for d in NODE_TYPES.values() for f in d.fields.values() if f.ndt)})
#: BT command verbs (a top-level one outside AT applies at time 0, as GPAC reads it).
_COMMAND_VERBS = {"REPLACE", "INSERT", "APPEND", "DELETE", "XDELETE", "XREPLACE", "UPDATE", "REMOVE",
                  "GLOBALQP", "INSERTPROTO", "DELETEPROTO", "MULTIPLEREPLACE", "MULTIPLEINDREPLACE"}
_SPACED_DOT = re.compile(r"\s*\.\s*([A-Za-z_][\w-]*)")
#: Proto library files being read for an EXTERNPROTO (one chain at a time per thread of
#: parsing): a file met again is a cycle, refused by name instead of recursing forever.
_RESOLVING: set[str] = set()


@dataclass(frozen=True)
class Dialect:
    """What differs between BT, VRML97 and X3D classic."""

    name: str
    lowercase_bool: bool       # 'true'/'false' accepted
    commands: bool             # AT blocks, InitialObjectDescriptor
    x3d_statements: bool       # PROFILE, COMPONENT, META, UNIT, IMPORT, EXPORT


#: How messages name each dialect.
_DISPLAY = {"bt": "BT", "wrl": "VRML97", "x3dv": "X3D"}

DIALECTS = {
    "bt": Dialect("bt", True, True, False),
    "wrl": Dialect("wrl", False, False, False),
    "x3dv": Dialect("x3dv", False, False, True),
}


@dataclass
class ProtoDecl:
    """A PROTO (or resolved EXTERNPROTO): its interface and where its body is."""

    name: str
    interface: dict[str, FieldDecl]
    lexer: Lexer | None          # the text holding the body
    body_start: int = 0
    body_end: int = 0
    protos: dict[str, "ProtoDecl"] = field(default_factory=dict)   # visible inside the body
    builtin: str | None = None   # EXTERNPROTO aliasing a built-in node (urn:mpeg:...)
    unresolved: NodeDecl | None = None   # an EXTERNPROTO none of whose URLs could be read
    urls: list[str] | None = None        # an EXTERNPROTO's URLs, as declared
    extern_interface: dict[str, FieldDecl] | None = None   # ... and its interface (BIFS codes it)


@dataclass
class _Scope:
    defs: dict[str, Node]
    protos: dict[str, ProtoDecl]
    is_env: dict[str, object] | None = None    # PROTO field values bound to IS
    in_proto_decl: bool = False
    open_defs: set[str] = field(default_factory=set)
    route_sink: list | None = None
    is_map: dict[str, list] | None = None     # PROTO field → body (node, field) bound with IS
    is_fields: dict[str, FieldDecl] | None = None   # the PROTO interface (types of IS values)


def detect_format(text: str, filename: str | None = None) -> str:
    """``'bt'``, ``'wrl'`` (VRML97) or ``'x3dv'`` (X3D classic) from the header line (or the file extension)."""
    head = text.lstrip("\ufeff")[:64]
    for rx, name in _HEADERS:
        if rx.match(head):
            if name == "vrml1":
                raise ParseError("this is a VRML 1.0 file ('#VRML V1.0' header); pyafx reads VRML97 "
                                 "('#VRML V2.0 utf8'), X3D and MPEG-4 BT, not VRML 1.0",
                                 Location(filename, 1, 1))
            return name
    if filename:
        ext = Path(filename).suffix.lower()
        if ext in (".wrl", ".vrml"):
            return "wrl"
        if ext in (".x3dv",):
            return "x3dv"
    return "bt"


class Parser(UnknownReading):
    """Recursive-descent parser producing a :class:`~pyafx.scene.scene.Scene`.

    Parameters
    ----------
    text : str
    filename : str, optional
    format : str, optional
        ``'bt' 'wrl' 'x3dv'``; detected from the header when omitted.
    base_dir : Path, optional
        Where EXTERNPROTO URLs are resolved.
    allow_outside : bool
        Let EXTERNPROTO read files outside ``base_dir``'s tree.
    max_image_pixels : int
        Limit for PixelTexture images.
    strict : bool
        Refuse unknown node types, unknown fields, ROUTEs naming unknown events and
        EXTERNPROTOs that cannot be loaded (default: keep them with a warning each,
        :mod:`.vrml_unknown`).
    """

    def __init__(self, text: str, filename: str | None = None, format: str | None = None,
                 base_dir: Path | None = None, allow_outside: bool = False,
                 max_image_pixels: int = DEFAULT_MAX_IMAGE_PIXELS, strict: bool = False):
        self.strict = strict
        self.text = text.lstrip("\ufeff")
        self.filename = filename
        if _HEADERS[2][0].match(self.text[:64]):   # whatever the extension or format asked for
            detect_format(self.text, filename)
        self.format = format or detect_format(self.text, filename)
        if self.format not in DIALECTS:
            raise ValueError(f"unknown text format {self.format!r} (bt, wrl, x3dv)")
        self.dialect = DIALECTS[self.format]
        if self.format == "bt":     # GPAC's #define / #if lines (a text without them is kept as is)
            self.text = bt_preprocess.preprocess(self.text)
        self.lex = Lexer(self.text, filename, gpac_strings=self.format == "bt")
        self.base_dir = base_dir
        self.allow_outside = allow_outside
        self.max_image_pixels = max_image_pixels
        self.scene = Scene(format=self.format, path=Path(filename) if filename else None)
        self._warned: set[str] = set()
        self._deferred: list = []   # command buffers to read at the end (forward DEF names)
        self._defer_scope = None    # the scope those buffers are read in
        self._loose: CommandBlock | None = None   # top-level commands outside AT blocks
        self._script_field = False   # reading a Script's own field value
        self._open_nodes: dict[str, Node] = {}   # DEF name → node whose body is being read
        self._forward: dict[str, Node] = {}      # USEd before their DEF (BT): filled in there
        self._filled: set[int] = set()           # ids of such nodes, once their DEF is read
        self._target_alias: tuple | None = None  # a command's PROTO-instance target, as written
        self.depth_offset = 0   # nesting depth of the PROTO instance being expanded
        self._last_declared = ""    # the name of the last PROTO / EXTERNPROTO read

    # ================================================================ entry
    def parse(self) -> Scene:
        self._header()
        scope = _Scope(defs={}, protos={}, route_sink=self.scene.routes)
        self._defer_scope = scope
        # (a scene of many small nodes: the collector's passes over them were a third of the time)
        with recursion_room(MAX_NESTING * 8 + 2000), collector_paused():
            try:
                while True:
                    kind, tok, start = self.lex.peek()
                    if kind == EOF:
                        break
                    self._statement(scope, self.scene.roots, top=True)
                self._deferred_buffers(scope)
            except RecursionError:
                # (PROTOs declared inside PROTO bodies, instanced level in level, reach it
                # long before MAX_NESTING counts a node level)
                raise ParseError("the scene nests PROTO instances too deeply for pyafx's reader "
                                 "(Python's recursion limit)", self.lex.location(self.lex.pos)) from None
        for name, node in self._forward.items():
            raise ParseError(f"USE of {name!r}, which no DEF defines (a later 'DEF {name}' was not "
                             f"a node of this scene)", node.location or Location(self.filename, 1, 1))
        self._global_defs = scope.defs
        return self.scene

    def _header(self) -> None:
        first = self.text.split("\n", 1)[0]
        if self.format == "x3dv":
            m = re.match(r"#X3D V(\d+\.\d+)", first)
            if m:
                self.scene.x3d_version = m.group(1)

    # =========================================================== statements
    def _statement(self, scope: _Scope, out: list, top: bool = False) -> None:
        lex = self.lex
        kind, tok, start = lex.peek()
        if kind != IDENT:
            raise lex.error(f"expected a node or statement, found {self._describe(kind, tok)}", start)
        if tok == "PROTO":
            self._proto(scope)
        elif tok == "EXTERNPROTO":
            self._externproto(scope)
        elif tok == "ROUTE":
            self._route(scope)
        elif top and self.dialect.commands and tok == "PROFILE":
            lex.next()
            self.scene.profile = lex.next()[1]   # GPAC's BT accepts an X3D-style PROFILE line
        elif (top and tok in ("PROFILE", "COMPONENT", "META", "UNIT")) or tok in ("IMPORT", "EXPORT"):
            # X3D header statements; VRML97 files from X3D tools (Titania) write them too
            self._x3d_statement(tok, top)
        elif top and self.dialect.commands and tok in ("AT", "RT", "RAP"):
            self._command_block(scope)
            self._loose = None
        elif top and self.dialect.commands and tok in _COMMAND_VERBS:
            # GPAC: commands after the scene without AT apply with it, at time 0
            if self._loose is None:
                self._loose = CommandBlock(0.0, [], lex.location(start))
                self.scene.commands.append(self._loose)
            self._loose.commands.extend(self._commands(scope))
        elif top and self.dialect.commands and tok in ("InitialObjectDescriptor", "ObjectDescriptor",
                                                        "ObjectDescriptorUpdate"):
            lex.next()
            d = self._descriptor_body(tok)
            if tok != "ObjectDescriptorUpdate":   # GPAC also accepts a plain OD as the header
                self.scene.iod = d
        else:
            node = self._node_statement(scope, depth=0)
            if node is not None:
                out.append(node)

    def _x3d_statement(self, tok: str, top: bool = True) -> None:
        lex = self.lex
        lex.next()
        if tok == "PROFILE":
            kind, name, s = lex.next()
            if kind != IDENT:
                raise lex.error("PROFILE needs a profile name", s)
            self.scene.profile = name
        elif tok == "COMPONENT":
            kind, name, s = lex.next()
            if kind != IDENT or ":" not in name:
                # COMPONENT Name : level   (spaces around ':')
                if kind == IDENT and lex.at(":"):
                    lex.next()
                    _, level, _ = lex.next()
                    self.scene.components.append((name, level))
                    return
                raise lex.error("COMPONENT needs 'Name:level'", s)
            cname, level = name.split(":", 1)
            if not level:
                _, level, _ = lex.next()
            self.scene.components.append((cname, level))
        elif tok == "META":
            k1, a, s1 = lex.next()
            k2, b, s2 = lex.next()
            if k1 != STRING or k2 != STRING:
                raise lex.error("META needs two strings", s1)
            self.scene.metas.append((self.lex.unquote(a), self.lex.unquote(b)))
        elif tok == "UNIT":
            (k1, cat, s1), (k2, name, _), (k3, factor, _) = lex.next(), lex.next(), lex.next()
            if k1 != IDENT or k2 != IDENT or k3 != NUMBER:
                raise lex.error("UNIT needs a category, a name and a conversion factor", s1)
            self.scene.units.append((cat, name, factor))
            self._warn("UNIT", "UNIT statements are kept and written back; pyafx does not scale by them")
        else:  # IMPORT / EXPORT: 'I.A AS B' or 'A AS B' (AS optional)
            k1, what, s1 = lex.next()
            if k1 != IDENT:
                raise lex.error(f"{tok} needs a node name", s1)
            text = f"{tok} {what}"
            if lex.at("AS"):
                lex.next()
                text += f" AS {lex.next()[1]}"
            if top:
                self.scene.import_export.append(text)
            self._warn(tok, f"{tok} statements are kept and written back; pyafx does not resolve them")

    # ----------------------------------------------------------- BT headers
    def _descriptor_body(self, type_name: str) -> Descriptor:
        """``{ key value ... }`` of an object descriptor, kept as raw tokens."""
        lex = self.lex
        lex.expect("{", f"after {type_name}")
        d = Descriptor(type_name)
        while True:
            kind, tok, start = lex.next()
            if tok == "}" and kind == PUNCT:
                return d
            if kind != IDENT:
                raise lex.error(f"expected a descriptor field name, found {self._describe(kind, tok)}", start)
            d.items.append((tok, self._descriptor_value()))

    def _descriptor_value(self):
        lex = self.lex
        kind, tok, start = lex.peek()
        if kind == PUNCT and tok == "[":
            lex.next()
            items = []
            while not lex.at("]"):
                if lex.peek()[0] == EOF:
                    raise lex.error("unterminated '[' in descriptor", start)
                items.append(self._descriptor_value())
            lex.next()
            return items
        if kind == IDENT:
            lex.next()
            if lex.at("{"):
                return self._descriptor_body(tok)
            return tok
        if kind in (NUMBER, STRING):
            lex.next()
            return tok
        raise lex.error(f"unexpected {self._describe(kind, tok)} in descriptor", start)

    # ------------------------------------------------------------ commands
    def _command_block(self, scope: _Scope) -> None:
        lex = self.lex
        kind, tok, start = lex.next()
        rap = tok == "RAP"
        if rap:
            kind, tok, _ = lex.next()
            if tok not in ("AT", "RT"):
                raise lex.error(f"expected AT or RT after RAP, found {self._describe(kind, tok)}", start)
        relative = tok == "RT"
        k, t, s = lex.next()
        if k == IDENT and re.fullmatch(r"D\d+(?:\.\d*)?", t):     # GPAC: AT D200 = 200 ms after the last
            k, t, relative = NUMBER, t[1:], True
        if k != NUMBER:
            raise lex.error(f"{tok} needs a time in milliseconds, found {self._describe(k, t)}", s)
        time_ms = float(t)
        if relative and self.scene.commands:
            time_ms += self.scene.commands[-1].time_ms
        block = CommandBlock(time_ms, [], lex.location(start), rap=rap)
        if lex.at("IN"):   # AT 0 IN 5: the stream (ES id) that carries the block
            lex.next()
            k, sid, ss = lex.next()
            block.stream_id = self._int(k, sid, ss)
        lex.expect("{", f"after {tok} {t}")
        while not lex.at("}"):
            if lex.peek()[0] == EOF:
                raise lex.error(f"unterminated command block opened", start)
            block.commands.extend(self._commands(scope))
        lex.next()
        self.scene.commands.append(block)

    def _target(self, scope: _Scope, text: str, pos: int, index_ok: bool = True):
        """``N``, ``N.field`` or ``N.field[i]`` → (node, field, index)."""
        m = re.fullmatch(r"([^.\[\]]+)(?:\.([A-Za-z_][\w]*))?", text)
        if not m:
            raise self.lex.error(f"bad command target {text!r}", pos)
        name, fname = m.group(1), m.group(2)
        node = scope.defs.get(name)
        if node is None:
            raise self.lex.error(f"command names {name!r}, which no DEF defines", pos)
        index = None
        if fname is not None:
            fd = node.decl.fields.get(fname)
            if fd is None and node.proto is not None and node.proto.is_map.get(fname):
                # a PROTO instance's own field: the command acts on the body field IS'd to it
                self._target_alias = (node, fname)
                node, fname = self._through_proto(node, fname, out=False)
                fd = node.decl.fields.get(fname)
            if fd is None:
                raise self.lex.error(f"{node.label()} has no field {fname!r}", pos)
            if index_ok and self.lex.at("["):
                self.lex.next()
                k, t, s = self.lex.next()
                if k == IDENT and t == "END":
                    index = -1
                elif k == NUMBER:
                    index = int(t, 0)
                else:
                    raise self.lex.error(f"expected an index, found {self._describe(k, t)}", s)
                self.lex.expect("]")
        return node, fname, index

    def _commands(self, scope: _Scope) -> list[Command]:
        """One command statement; MULTIPLEREPLACE / MULTIPLEINDREPLACE give one command per value."""
        lex = self.lex
        kind, verb, start = lex.peek()
        if verb not in ("MULTIPLEREPLACE", "MULTIPLEINDREPLACE"):
            self._target_alias = None
            cmd = self._command(scope)
            cmd.target_alias, self._target_alias = self._target_alias, None
            return [cmd]
        lex.next()
        loc = lex.location(start)
        k, t, s = lex.next()
        node, fname, _ = self._target(scope, t, s, index_ok=False)
        out = []
        if verb == "MULTIPLEREPLACE":
            if fname is not None:
                raise lex.error("MULTIPLEREPLACE names a node, not a field", s)
            lex.expect("{", "after MULTIPLEREPLACE N")
            while not lex.at("}"):
                k, f, fs = lex.next()
                fd = node.decl.fields.get(f)
                if fd is None:
                    raise lex.error(f"{node.label()} has no field {f!r}", fs)
                self._check_settable(node, fd, fs)
                out.append(Command("replace_field", node, f, None,
                                   self._command_value(fd.type, fd, scope, fs), loc))
            lex.next()
            return out
        if fname is None:
            raise lex.error("MULTIPLEINDREPLACE needs N.field", s)
        fd = node.decl.fields[fname]
        self._check_settable(node, fd, s)
        lex.expect("[", "after MULTIPLEINDREPLACE N.field")
        while not lex.at("]"):
            k, i, is_ = lex.next()
            index = self._int(k, i, is_)
            lex.expect("BY")
            out.append(Command("replace_indexed", node, fname, index,
                               self._command_value(fd.type.sf, fd, scope, is_), loc))
        lex.next()
        return out

    def _command(self, scope: _Scope) -> Command:
        lex = self.lex
        kind, verb, start = lex.next()
        loc = lex.location(start)
        if verb == "REPLACE":
            k, t, s = lex.next()
            if t == "SCENE":
                lex.expect("BY")
                body: list[Node] = []
                while lex.peek()[1] in ("PROTO", "EXTERNPROTO"):    # GPAC: the new scene's PROTOs first
                    self._statement(scope, body)
                self._statement(scope, body)
                self._scene_routes(scope)
                return Command("replace_scene", value=body, location=loc)
            if t == "ROUTE":
                k2, name, s2 = lex.next()
                lex.expect("BY")
                route = self._command_route(scope, s2)
                return Command("replace_route", value=route, route_name=name, location=loc)
            node, fname, index = self._target(scope, t, s)
            lex.expect("BY")
            if fname is None:
                new = self._node_statement(scope, 0)
                return Command("replace_node", target=node, value=new, location=loc)
            fd = node.decl.fields[fname]
            self._check_settable(node, fd, s)
            if index is not None:
                value = self._command_value(fd.type.sf, fd, scope, s)
                return Command("replace_indexed", node, fname, index, value, loc)
            value = self._command_value(fd.type, fd, scope, s)
            return Command("replace_field", node, fname, None, value, loc)
        if verb in ("INSERT", "APPEND"):
            k, t, s = lex.next()
            if verb == "INSERT" and t == "ROUTE":
                name = None
                if lex.at("DEF"):   # INSERT ROUTE DEF R1 A.f TO B.g
                    lex.next()
                    _, name, _ = lex.next()
                k2, t2, s2 = lex.peek()
                route = self._command_route(scope, s2)
                route.name = name
                return Command("insert_route", value=route, route_name=name, location=loc)
            if t not in ("AT", "TO"):
                raise lex.error(f"expected AT or TO after {verb}, found {t!r}", s)
            k, t, s = lex.next()
            node, fname, index = self._target(scope, t, s)
            if fname is None:
                raise lex.error(f"{verb} needs a field (N.children)", s)
            fd = node.decl.fields[fname]
            self._check_settable(node, fd, s)
            if verb == "APPEND" or index is None:
                index = -1
            if fd.type.kind == "node":
                value = self._node_statement(scope, 0)
            else:
                value = self._value(fd.type.sf, fd, scope, 0, s)
            return Command("insert", node, fname, index, value, loc)
        if verb == "XREPLACE":
            return self._xreplace(scope, loc)
        if verb == "XDELETE":   # GPAC's extended delete: the node and every use of it
            k, t, s = lex.next()
            node, fname, index = self._target(scope, t, s, index_ok=False)
            return Command("delete_ex", target=node, location=loc)
        if verb == "DELETE":
            k, t, s = lex.next()
            if t == "ROUTE":
                k2, name, _ = lex.next()
                return Command("delete_route", route_name=name, location=loc)
            node, fname, index = self._target(scope, t, s)
            if fname is None:
                return Command("delete", target=node, location=loc)
            fd = node.decl.fields[fname]
            self._check_settable(node, fd, s)
            if index is None and fd.type.name == "SFNode":
                # DELETE N.sfnode: MP4Box codes it as a replacement by NULL (bifs-all)
                return Command("replace_field", node, fname, None, None, loc)
            return Command("delete_indexed", node, fname, -1 if index is None else index, None, loc)
        if verb in ("UPDATE", "REMOVE"):
            return self._od_command(verb, loc, start)
        if verb == "GLOBALQP":
            return Command("global_qp", value=self._node_statement(scope, 0), location=loc)
        if verb == "INSERTPROTO":
            lex.expect("[", "after INSERTPROTO")
            begin = lex.peek()[2]
            while not lex.at("]"):
                if lex.peek()[0] == EOF:
                    raise lex.error("unterminated INSERTPROTO", start)
                self._statement(scope, [])
            text = lex.text[begin:lex.peek()[2]].strip()
            lex.next()
            return Command("insert_proto", value=text, location=loc)
        if verb == "DELETEPROTO":
            if lex.at("ALL"):
                lex.next()
                return Command("delete_proto", value=["ALL"], location=loc)
            return Command("delete_proto", value=self._descriptor_value(), location=loc)
        raise lex.error(f"unknown command {verb!r} (REPLACE, INSERT, APPEND, DELETE, XDELETE, XREPLACE, UPDATE, REMOVE, "
                        f"MULTIPLEREPLACE, MULTIPLEINDREPLACE, GLOBALQP, INSERTPROTO, DELETEPROTO)", start)

    def _scene_routes(self, scope: _Scope) -> None:
        """GPAC's ``REPLACE SCENE BY node ROUTE ... DEF R ROUTE ...``: the ROUTEs after the new
        scene's node belong to that scene; they join the file's ROUTEs."""
        lex = self.lex
        while True:
            k, t, s = lex.peek()
            if t == "ROUTE":
                self._statement(scope, [])
                continue
            if t != "DEF" or not re.match(r"DEF\s+\S+\s+ROUTE\b", lex.text[s:s + 300]):
                return
            lex.next()
            _, name, _ = lex.next()
            _, _, rs = lex.next()
            route = self._route_body(scope, rs)
            route.name = name
            self._sink_route(scope, route)

    def _xreplace(self, scope: _Scope, loc) -> Command:
        """GPAC's ``XREPLACE N.f[i].g BY value`` (see :mod:`pyafx.scene.xreplace`): the
        index is a number, ``first``, ``LAST`` or ``M.g``; ``.g`` names a field of the MFNode
        child at the index; the value is a field value or ``M.g``. As GPAC's loader, the
        child is the one at the index when the file is read."""
        lex = self.lex
        k, t, s = lex.next()
        node, fname, _ = self._target(scope, t, s, index_ok=False)
        if fname is None:
            raise lex.error("XREPLACE needs N.field", s)
        fd = node.decl.fields[fname]
        cmd = Command("xreplace", node, fname, location=loc)
        if lex.at("["):
            if not fd.type.multi:
                raise lex.error(f"{node.label()}.{fname} is an {fd.type.name}: it has no index", s)
            lex.next()
            k, t, ts = lex.next()
            if k == NUMBER:
                cmd.index = self._int(k, t, ts)
            elif t in ("first", "LAST"):    # GPAC's spellings (lower-case first, upper-case LAST)
                cmd.index = 0 if t == "first" else -1
            elif k == IDENT:
                cmd.index_from = self._node_field(scope, t, ts, "XREPLACE index")
            else:
                raise lex.error(f"expected an index, found {self._describe(k, t)}", ts)
            lex.expect("]")
            if lex.text.startswith(".", lex.pos):   # N.children[i].g: a field of that child
                lex.pos += 1
                k, g, gs = lex.next()
                if fd.type.name != "MFNode":
                    raise lex.error(f"{node.label()}.{fname} is an {fd.type.name}: only an MFNode "
                                    f"child has fields", gs)
                kid = xreplace.child(cmd)
                if kid is None:
                    raise lex.error(f"{node.label()}.{fname} has no child at index "
                                    f"{xreplace.position(cmd)}", gs)
                if g not in kid.decl.fields:
                    raise lex.error(f"{kid.label()} (child of {node.label()}.{fname}) has no field {g!r}", gs)
                cmd.child_field = g
                self._check_settable(kid, kid.decl.fields[g], gs)
        if cmd.child_field is None:
            self._check_settable(node, fd, s)
        lex.expect("BY")
        ft = xreplace.value_type(cmd)
        vk, vt, vs = lex.peek()
        if vk == IDENT and vt.split(".")[0] in scope.defs:      # BY M.g: GPAC tries a DEF name first
            lex.next()
            cmd.value_from = self._node_field(scope, vt, vs, "XREPLACE value")
            src = cmd.value_from[0].decl.fields[cmd.value_from[1]].type
            if src.name != ft.name:
                raise lex.error(f"XREPLACE value {vt} is an {src.name}, the field replaced an {ft.name}", vs)
            return cmd
        vfd = cmd.target.decl.fields[fname] if cmd.child_field is None else \
            xreplace.child(cmd).decl.fields[cmd.child_field]
        cmd.value = self._command_value(ft, vfd, scope, vs)
        return cmd

    def _node_field(self, scope: _Scope, text: str, pos: int, what: str) -> tuple[Node, str]:
        """``M.g`` naming a DEF'd node's field → ``(node, field)``."""
        name, _, fname = text.partition(".")
        node = scope.defs.get(name)
        if node is None:
            raise self.lex.error(f"{what}: {name!r} is no DEF name", pos)
        if not fname or fname not in node.decl.fields:
            raise self.lex.error(f"{what}: {node.label()} has no field {fname!r}", pos)
        return node, fname

    def _command_value(self, ft: FieldType, fd: FieldDecl, scope: _Scope, pos: int):
        """A command's field value, in the canonical form a node would hold it in."""
        value = self._value(ft, fd, scope, 0, pos)
        if ft.kind in ("node", "commands"):
            return value
        try:
            return coerce(ft, value)
        except (TypeError, ValueError) as e:
            raise self.lex.error(f"{fd.name}: {e}", pos) from None

    def _od_command(self, verb: str, loc, start: int) -> Command:
        """Object descriptor commands, kept as descriptor trees (see :class:`Descriptor`)."""
        lex = self.lex
        k, what, s = lex.next()
        if (verb, what) == ("UPDATE", "OD"):
            return Command("od_update", value=self._descriptor_list(), location=loc)
        if (verb, what) == ("REMOVE", "OD"):
            return Command("od_remove", value=self._descriptor_list(), location=loc)
        if (verb, what) == ("UPDATE", "ESD"):
            lex.expect("IN", "in UPDATE ESD IN <od id>")
            _, od_id, _ = lex.next()
            k2, key, s2 = lex.next()     # esDescr
            return Command("esd_update", field=key, route_name=od_id, value=self._descriptor_list(),
                           location=loc)
        if (verb, what) == ("REMOVE", "ESD"):
            lex.expect("FROM", "in REMOVE ESD FROM <od id>")
            _, od_id, _ = lex.next()
            return Command("esd_remove", route_name=od_id, value=self._descriptor_list(), location=loc)
        raise lex.error(f"unknown command {verb} {what!r} (UPDATE OD, REMOVE OD, UPDATE ESD, REMOVE ESD)", s)

    def _descriptor_list(self) -> list:
        v = self._descriptor_value()
        return v if isinstance(v, list) else [v]

    def _check_settable(self, node: Node, fd: FieldDecl, pos: int) -> None:
        if not fd.settable:
            raise self.lex.error(
                f"{node.label()}.{fd.name} is a '{fd.access}' (set once at creation); "
                f"commands may only change exposedFields", pos)

    # ---------------------------------------------------------------- ROUTE
    def _route(self, scope: _Scope) -> None:
        lex = self.lex
        _, _, start = lex.next()
        route = self._route_body(scope, start)
        self._sink_route(scope, route)

    def _sink_route(self, scope: _Scope, route) -> None:
        if isinstance(route, KeptRoute):   # read liberally: kept at the file's top level only
            if scope.route_sink is self.scene.routes:
                self.scene.kept_routes.append(route)
        elif scope.route_sink is not None:
            scope.route_sink.append(route)

    def _route_end(self) -> tuple[str, int]:
        """``Node.field`` of a ROUTE; the grammar lets blanks stand around the dot
        (``ROUTE Timer .time TO ...``, as Titania's files have it)."""
        lex = self.lex
        k, tok, s = lex.next()
        if k == IDENT and tok.endswith(".") and lex.peek()[0] == IDENT:   # 'Node. field'
            tok += lex.next()[1]
        elif k == IDENT and "." not in tok:
            m = _SPACED_DOT.match(lex.text, lex.pos)
            if m:
                lex.pos, lex._peeked = m.end(), None
                tok = f"{tok}.{m.group(1)}"
        return tok, s

    def _route_body(self, scope: _Scope, start: int) -> "Route | KeptRoute":
        lex = self.lex
        a, s1 = self._route_end()
        lex.expect("TO", "in ROUTE")
        b, s2 = self._route_end()
        ends = []
        aliases: list = []
        written_ends = []
        kept = None
        inert = False       # an end on a PROTO field its body binds to nothing: valid, not run
        for tok, pos, out in ((a, s1, True), (b, s2, False)):
            if "." not in tok:
                raise lex.error(f"ROUTE end {tok!r} must be NodeName.fieldName", pos)
            name, fname = tok.split(".", 1)
            node = scope.defs.get(name)
            written_ends.append((node if node is not None else name, fname))
            if kept is not None:
                continue
            if node is None:
                kept = (f"ROUTE names {name!r}, which no DEF defines", pos)
                continue
            written = (node, fname)
            node, fname = self._through_proto(node, fname, out)
            unbound = _unbound_interface_field(node, fname)
            if unbound is not None:
                kept, inert = (unbound, pos), True
                continue
            try:
                fname = event_field(node, fname, out)
            except ValueError as e:
                kept = (str(e), pos)
                continue
            ends.append((node, fname))
            aliases.append(written if node is not written[0] else None)
        if kept is not None:
            if inert:
                self._warn(f"route {a} {b}", f"{self._where(kept[1])}: ROUTE {a} TO {b}: {kept[0]}: pyafx "
                           "runs events through a PROTO only where its body binds them; the ROUTE is kept as written")
            else:
                self._unknown_route(f"ROUTE {a} TO {b}", kept[0], kept[1])
            (n1, f1), (n2, f2) = written_ends
            return KeptRoute(n1, f1, n2, f2, lex.location(start), reason=kept[0], inert=inert)
        (n1, f1), (n2, f2) = ends
        t1, t2 = n1.decl.fields[f1].type, n2.decl.fields[f2].type
        if t1 is not t2 and not (t1.kind == "opaque" or t2.kind == "opaque"):
            reason = f"types differ ({t1.name} vs {t2.name})"
            self._unknown_route(f"ROUTE {a} TO {b}", reason, s1)
            (w1, x1), (w2, x2) = written_ends
            return KeptRoute(w1, x1, w2, x2, lex.location(start), reason=reason)
        if t1.kind == "opaque" or t2.kind == "opaque" or n1.decl.unknown or n2.decl.unknown:
            # an end on a kept-unknown field or node: nothing can run it
            (w1, x1), (w2, x2) = written_ends
            return KeptRoute(w1, x1, w2, x2, lex.location(start), reason="an end is an unknown field")
        return Route(n1, f1, n2, f2, lex.location(start), from_alias=aliases[0], to_alias=aliases[1])

    @staticmethod
    def _through_proto(node: Node, fname: str, out: bool) -> tuple[Node, str]:
        """A ROUTE end on a PROTO instance's own field → the body field it is IS'd to.

        The instance's root node is a body node too: a field IS'd to the root's own field
        of the same name (``fraction_changed IS fraction_changed``) ends there. Each step
        is taken once, so no chain of instances can loop.
        """
        seen: set[tuple[int, str]] = set()
        while node.proto is not None and (id(node), fname) not in seen:
            seen.add((id(node), fname))
            m = node.proto.is_map
            for cand in (fname, fname[4:] if fname.startswith("set_") else None,
                         fname[:-8] if fname.endswith("_changed") else None):
                if cand and m.get(cand):
                    node, fname = m[cand][0]
                    break
            else:
                break
        return node, fname

    def _command_route(self, scope: _Scope, pos: int) -> Route:
        """A command's ROUTE: it is run, so it must name known events."""
        route = self._route_body(scope, pos)
        if isinstance(route, KeptRoute):
            raise self.lex.error(route.reason, pos)
        return route

    def _event_field(self, node: Node, fname: str, out: bool, pos: int) -> str:
        try:
            return event_field(node, fname, out)
        except ValueError as e:
            raise self.lex.error(str(e), pos) from None

    # ---------------------------------------------------------------- PROTO
    def _interface(self, external: bool) -> dict[str, FieldDecl]:
        lex = self.lex
        lex.expect("[", "to open the PROTO interface")
        out: dict[str, FieldDecl] = {}
        while not lex.at("]"):
            k, acc, s = lex.next()
            if acc not in _ACCESS_WORDS:
                raise lex.error(f"expected an interface declaration (field, exposedField, ...), "
                                f"found {self._describe(k, acc)}", s)
            access = ACCESS_ALIASES.get(acc, acc)
            ft, ndt, fname, s = self._typed_name()
            default = None
            if external and access in ("field", "exposedField") and not (
                    lex.at("]") or lex.peek()[1] in _ACCESS_WORDS):
                # GPAC's BT gives EXTERNPROTO fields defaults, as a PROTO does
                fd0 = FieldDecl(access, ft, fname, None, ndt)
                default = self._value(ft, fd0, _Scope({}, {}, in_proto_decl=True), 0, s)
            if not external and access in ("field", "exposedField"):
                fd0 = FieldDecl(access, ft, fname, None, ndt)
                default = self._value(ft, fd0, _Scope({}, {}, in_proto_decl=True), 0, s)
            if default is not None and ft.kind not in ("node", "commands"):
                try:    # the canonical form a node holds (float32 colours ...), as values compare
                    default = coerce(ft, default)
                except (TypeError, ValueError) as e:
                    raise lex.error(f"{fname}: {e}", s) from None
            out[fname] = FieldDecl(access, ft, fname, default, ndt)
        lex.next()
        return out

    def _proto(self, scope: _Scope) -> None:
        lex = self.lex
        _, _, start = lex.next()
        k, name, s = lex.next()
        if k != IDENT:
            raise lex.error("PROTO needs a name", s)
        interface = self._interface(external=False)
        body_open = lex.expect("{", f"to open the body of PROTO {name}")
        decl = ProtoDecl(name, interface, lex, lex.pos, 0, dict(scope.protos))
        # Parse the body once now, with defaults, to report errors at declaration and
        # to find where it ends.
        inner = _Scope({}, decl.protos, is_env=None, in_proto_decl=True, route_sink=[])
        body: list[Node] = []
        outer = self._deferred, self._defer_scope
        self._deferred, self._defer_scope = [], inner   # buffers naming later DEFs of the body
        try:
            while not lex.at("}"):
                if lex.peek()[0] == EOF:
                    raise lex.error(f"unterminated body of PROTO {name}", body_open)
                self._statement(inner, body)
            end = lex.pos, lex._peeked
            self._deferred_buffers(inner)
            lex.pos, lex._peeked = end
        finally:
            self._deferred, self._defer_scope = outer
        decl.body_end = lex.peek()[2]
        lex.next()
        if not body:
            raise lex.error(f"PROTO {name} has an empty body", body_open)
        scope.protos[name] = decl
        self._last_declared = name
        if scope.route_sink is self.scene.routes:   # the file's top level
            self.scene.protos.append(lex.text[start:lex.pos])

    def _externproto(self, scope: _Scope) -> None:
        lex = self.lex
        _, _, start = lex.next()
        k, name, s = lex.next()
        interface = self._interface(external=True)
        k, tok, s2 = lex.peek()
        urls = self._value(FIELD_TYPES["MFString"], None, scope, 0, s2)
        k3, t3, s3 = lex.peek()
        if k3 == IDENT and s3 == lex.pos and urls == [""]:
            # GPAC's test files write ""od:20"": one URL between doubled quotes
            lex.next()
            if lex.peek()[0] == STRING and lex.peek()[2] == lex.pos:
                lex.next()
            urls = [t3]
        decl = self._resolve_externproto(name, interface, urls, start)
        # instances are named for this declaration (a library's PROTO may be declared twice)
        scope.protos[name] = dataclasses.replace(decl, name=name, urls=list(urls), extern_interface=interface)
        self._last_declared = name
        if scope.route_sink is self.scene.routes:
            self.scene.protos.append(lex.text[start:lex.pos])

    def _resolve_externproto(self, name: str, interface, urls: list[str], pos: int) -> ProtoDecl:
        from pyafx.media.images import resolve_url  # the security rules live with URL resolution

        tried = []
        for url in urls:
            if not url or url.startswith("od:"):
                tried.append(url or "an empty URL")
                continue
            if url.startswith("urn:"):
                # urn:web3d:vrml97:node:Transform, urn:mpeg:... : the built-in node of that name
                alias = url.rsplit(":", 1)[-1]
                for cand in (alias, name):
                    if cand in NODE_TYPES:
                        return ProtoDecl(name, interface, None, builtin=cand)
                tried.append(url)
                continue
            path_part, _, frag = url.partition("#")
            try:
                path = resolve_url(path_part, self.base_dir or Path.cwd(), allow_outside=self.allow_outside)
            except PyafxError as e:
                tried.append(f"{url} ({e.message})")
                continue
            if not path.is_file():
                tried.append(f"{url} (no such file)")
                continue
            key = str(path.resolve())
            if key in _RESOLVING:
                # a proto library whose EXTERNPROTOs lead back to itself
                tried.append(f"{url} (its EXTERNPROTOs lead back to this file)")
                continue
            from pyafx.formats.scene_text import decode_scene_bytes   # (proto libraries may be gzipped too)

            text = decode_scene_bytes(path.read_bytes(), str(path))
            sub = Parser(text, str(path), base_dir=path.parent, allow_outside=self.allow_outside)
            sub._header()
            subscope = _Scope({}, {}, route_sink=[])
            _RESOLVING.add(key)
            try:
                with recursion_room(MAX_NESTING * 8 + 2000):
                    while sub.lex.peek()[0] != EOF:
                        sub._statement(subscope, [], top=True)
            finally:
                _RESOLVING.discard(key)
            if frag and frag in subscope.protos:
                return subscope.protos[frag]
            if not frag and subscope.protos:
                return subscope.protos.get(name) or next(iter(subscope.protos.values()))
            tried.append(f"{url} (no PROTO {frag or name} in it)")
        files = [u for u in urls if u and not re.match(r"(urn|od):", u)]
        if files and not self.dialect.commands and self.strict:
            # a proto library file that is missing or refused: the file is broken
            raise self.lex.error(f"EXTERNPROTO {name}: cannot load it from any URL: "
                                 + ("; ".join(tried) or "no URL given"), pos)
        # GPAC's BT points EXTERNPROTOs at object descriptors (od:20) and proto libraries
        # that need not be there: keep the instances as nodes of the declared interface.
        self._warn(f"EXTERNPROTO {name}", f"EXTERNPROTO {name}: cannot load it from any URL ("
                   + ("; ".join(tried) or "no URL given") + f"); its instances are kept as {name} "
                   "nodes with the declared interface, and are not drawn")
        decl = NodeDecl(name, _ANY_NDT, dict(interface), family="externproto")
        return ProtoDecl(name, interface, None, builtin=None, unresolved=decl)

    def _structures(self, scope: _Scope, end: int) -> list[ProtoStructure]:
        """The PROTO / EXTERNPROTO statements up to ``end`` as structures (other statements
        are parsed as usual: a PROTO body's nodes and ROUTEs)."""
        lex = self.lex
        out: list[ProtoStructure] = []
        while lex.peek()[0] != EOF and lex.peek()[2] < end:
            tok = lex.peek()[1]
            if tok not in ("PROTO", "EXTERNPROTO"):
                raise lex.error(f"expected PROTO or EXTERNPROTO, found {tok!r}", lex.peek()[2])
            self._statement(scope, [])
            out.append(self._structure(scope.protos[self._last_declared]))
        return out

    def _structure(self, decl: ProtoDecl) -> ProtoStructure:
        """A declaration's structure: an EXTERNPROTO's URLs, or the body parsed with the
        interface defaults, recording its IS bindings."""
        if decl.urls is not None:
            return ProtoStructure(decl.name, decl.extern_interface or decl.interface, list(decl.urls))
        env = {k: fd.default for k, fd in decl.interface.items()}
        sub = Parser.__new__(Parser)
        sub.__dict__.update(self.__dict__)
        sub.lex = Lexer(decl.lexer.text, decl.lexer.filename, decl.lexer.gpac_strings)
        sub.lex.pos = decl.body_start
        inner = _Scope({}, dict(decl.protos), is_env=env, route_sink=[], is_map={}, is_fields=decl.interface)
        sub._deferred, sub._defer_scope = [], inner     # buffers naming later DEFs of the body
        st = ProtoStructure(decl.name, decl.interface, None)
        while sub.lex.pos < decl.body_end and sub.lex.peek()[2] < decl.body_end:
            tok = sub.lex.peek()[1]
            if tok in ("PROTO", "EXTERNPROTO"):
                sub._statement(inner, [])
                st.protos.append(sub._structure(inner.protos[sub._last_declared]))
            else:
                sub._statement(inner, st.body)
        sub._deferred_buffers(inner)
        st.routes, st.is_map = inner.route_sink, inner.is_map
        return st

    def _instantiate(self, proto: ProtoDecl, scope: _Scope, def_name: str | None,
                     depth: int, start: int) -> Node:
        """Parse a PROTO instance's fields, then re-parse the body with them bound to IS."""
        lex = self.lex
        values: dict[str, object] = {}
        extra: dict[str, tuple] = {}   # fields the declaration lacks (an unloaded EXTERNPROTO's)
        bound_events: list[tuple[str, str]] = []    # (outer PROTO field, this instance's field)
        lex.expect("{", f"after {proto.name}")
        while True:
            k, tok, s = lex.next()
            if tok == "}" and k == PUNCT:
                break
            if k != IDENT:
                raise lex.error(f"expected a field of {proto.name}, found {self._describe(k, tok)}", s)
            fd = proto.interface.get(tok)
            if fd is None and proto.extern_interface:
                # an EXTERNPROTO's field that the library's PROTO lacks: kept on the instance
                # (the BIFS writer codes the declared interface), not bound in the body
                fd = proto.extern_interface.get(tok)
            if fd is None and not self.strict:
                # read liberally: an unloaded EXTERNPROTO's node keeps it as an unknown field;
                # an expanded instance skips it (its body cannot use it)
                ft_, v_ = self._skip_value(scope, depth, s)
                if proto.unresolved is not None and ft_ is not None:
                    extra[tok] = (ft_, v_)
                self._warn(f"unknown field {proto.name}.{tok}",
                           f"{self._where(s)}: PROTO {proto.name} has no field {tok!r}: its value "
                           f"is {'kept as written' if proto.unresolved is not None else 'skipped'}")
                continue
            if fd is None:
                raise lex.error(f"PROTO {proto.name} has no field {tok!r} "
                                f"(fields: {', '.join(proto.interface) or 'none'})", s)
            if fd.is_event:
                if lex.at("IS"):    # a nested instance's event bound to the outer PROTO's
                    lex.next()
                    k3, outer, s3 = lex.next()
                    if scope.is_env is not None and outer not in scope.is_env:
                        raise lex.error(f"IS {outer}: the PROTO has no field {outer!r}", s3)
                    bound_events.append((outer, tok))
                    continue
                raise lex.error(f"{proto.name}.{tok} is an {fd.access}; it cannot be given a value", s)
            if lex.at("IS") and scope.is_env is not None:
                k2, _, _ = lex.next()
                k3, outer, s3 = lex.next()
                if outer not in scope.is_env:
                    raise lex.error(f"IS {outer}: the PROTO has no field {outer!r}", s3)
                if scope.is_env[outer] is not None:
                    values[tok] = scope.is_env[outer]
                bound_events.append((outer, tok))     # (the BIFS writer codes the IS)
                continue
            values[tok] = self._field_value(fd, scope, depth, s)
        if proto.unresolved is not None:
            node = Node(proto.unresolved, def_name)
            node.location = lex.location(start)
            for k_, v in values.items():
                node.set(k_, v)
            for k_, (ft_, v) in extra.items():
                with_unknown_field(node, k_, ft_)
                node.values[k_] = v
            return self._bound(scope, node, bound_events)
        if proto.builtin is not None:
            node = Node(proto.builtin, def_name)
            node.proto_name = proto.name      # an EXTERNPROTO's instance (the BIFS writer codes it so)
            node.location = lex.location(start)
            for k_, v in values.items():
                if k_ in node.decl.fields:
                    node.set(k_, v)
            return self._bound(scope, node, bound_events)
        env = {k_: (values[k_] if k_ in values else fd.default) for k_, fd in proto.interface.items()}
        sub = Parser.__new__(Parser)
        sub.__dict__.update(self.__dict__)
        sub.lex = Lexer(proto.lexer.text, proto.lexer.filename, proto.lexer.gpac_strings)
        # one line index per text, not one per instance (a file with thousands of instances)
        proto.lexer.location(0)
        sub.lex._newlines = proto.lexer._newlines
        sub.lex.pos = proto.body_start
        sub.depth_offset = self.depth_offset + depth + 1
        sub._deferred = []      # buffers naming later DEFs of this body: read at its end, in its scope
        inner = _Scope({}, proto.protos, is_env=env, in_proto_decl=scope.in_proto_decl,
                       route_sink=[], is_map={}, is_fields=proto.interface)
        sub._defer_scope = inner
        body: list[Node] = []
        try:
            while sub.lex.pos < proto.body_end and sub.lex.peek()[2] < proto.body_end:
                sub._statement(inner, body, top=False)
            sub._deferred_buffers(inner)
        except ParseError as e:
            raise ParseError(f"in instance of PROTO {proto.name} at {lex.location(start)}: {e.message}",
                             e.location) from None
        node = body[0]
        node.proto_name = proto.name
        node.proto = ProtoInstance(proto.name, proto.interface, values, inner.is_map)
        self._bound(scope, node, bound_events)
        node.location = lex.location(start)
        if def_name:
            node.def_name = def_name
        return node

    @staticmethod
    def _bound(scope: _Scope, node: Node, bound: list[tuple[str, str]]) -> Node:
        """Record a nested instance's fields IS bound to the enclosing PROTO's."""
        if scope.is_map is not None:
            for outer, name in bound:
                scope.is_map.setdefault(outer, []).append((node, name))
        return node

    # ----------------------------------------------------------------- nodes
    def _node_statement(self, scope: _Scope, depth: int) -> Node | None:
        lex = self.lex
        kind, tok, start = lex.next()
        if kind != IDENT:
            raise lex.error(f"expected a node, found {self._describe(kind, tok)}", start)
        if tok == "NULL":
            return None
        if tok == "USE":
            k, name, s = lex.next()
            if k != IDENT:
                raise lex.error("USE needs a name", s)
            if name in scope.open_defs:
                if self._script_field and name in self._open_nodes:
                    return self._open_nodes[name]
                raise lex.error(f"USE {name} inside the definition of {name} (a node cannot contain itself)", s)
            node = scope.defs.get(name)
            if node is None and self.dialect.commands and scope.is_env is None and not self.depth_offset:
                node = self._forward_use(scope, name, s)
            if node is None:
                raise lex.error(f"USE of {name!r}, which no DEF before it defines", s)
            return node
        def_name = None
        if tok == "DEF":
            k, def_name, s = lex.next()
            if k != IDENT:
                raise lex.error("DEF needs a name", s)
            kind, tok, start = lex.next()
            if kind != IDENT:
                raise lex.error(f"expected a node type after DEF {def_name}, found {self._describe(kind, tok)}", start)
            if tok == "ROUTE":   # BT: a named route, DEF R1 ROUTE A.f TO B.g
                route = self._route_body(scope, start)
                route.name = def_name
                self._sink_route(scope, route)
                return None
        if depth + self.depth_offset >= MAX_NESTING:
            raise lex.error(f"nodes nested deeper than {MAX_NESTING} levels", start)
        if def_name:
            scope.open_defs.add(def_name)
        try:
            proto = scope.protos.get(tok)
            if proto is not None:
                node = self._instantiate(proto, scope, def_name, depth, start)
            else:
                node = self._node_body(tok, def_name, scope, depth, start)
                if def_name and node.def_name == def_name and self._was_forward(node):
                    self._refuse_cycle(node, start)
        finally:
            if def_name:
                scope.open_defs.discard(def_name)
        if def_name:
            scope.defs[def_name] = node
        return node

    def _node_body(self, type_name: str, def_name: str | None, scope: _Scope, depth: int,
                   start: int) -> Node:
        lex = self.lex
        decl = NODE_TYPES.get(type_name)
        if decl is None:
            hint = ""
            if type_name in ("Script", "Inline", "Anchor", "Billboard", "LOD", "Switch", "Collision"):
                hint = " (not supported by pyafx)"
            decl = self._unknown_type(type_name, start, _ANY_NDT, hint)
        if decl.ignored:
            self._warn(type_name, f"{type_name} nodes are accepted and ignored")
        node = self._forward.pop(def_name, None) if def_name else None
        if node is not None:
            self._filled.add(id(node))
        if node is not None and node.decl is not decl:
            raise lex.error(f"DEF {def_name} {type_name}: an earlier USE {def_name} took it for a "
                            f"{node.type_name}", start)
        if node is None:
            node = reader_node(decl, def_name, lex.location(start))
        else:
            node.location = lex.location(start)
        if def_name:
            self._open_nodes[def_name] = node   # a Script inside may hold it in a field
        if not self.strict and self.dialect.name == "bt" and not lex.at("{"):
            # GPAC's BT loader takes a node type with no braces for an empty node
            # (bifs-3D-positioning-gravity: 'USE B Shape ]')
            kind, tok, s = lex.peek()
            if kind == PUNCT or kind == EOF:
                self._warn(f"no braces {type_name}", f"{self._where(s)}: {type_name} has no '{{ }}': read "
                           f"as an empty {type_name}, as GPAC reads it")
                return node
        lex.expect("{", f"after {type_name}")
        while True:
            kind, tok, s = lex.next()
            if kind == PUNCT and tok == "}":
                return node
            if kind != IDENT:
                if kind == EOF:
                    raise lex.error(f"file ends inside {type_name} (missing '}}')", start)
                raise lex.error(f"expected a field name of {type_name}, found {self._describe(kind, tok)}", s)
            if tok in ("ROUTE", "PROTO", "EXTERNPROTO"):
                lex._peeked = None
                lex.pos = s
                self._statement(scope, [])
                continue
            if tok in _ACCESS_WORDS and (type_name in EXTENSIBLE or decl.unknown):
                # a Script's interface; an unknown node with one (ComposedShader's uniforms)
                decl = self._declared_field(node, decl, tok, scope, depth, s)
                continue
            fd = decl.fields.get(tok)
            if fd is None and (type_name, tok) in RENAMED:   # X3D 4.0's name (Switch.children)
                tok = RENAMED[type_name, tok]
                fd = decl.fields.get(tok)
            if fd is None and lex.at("IS"):
                # implicit event names of an exposedField: set_x / x_changed IS ...
                base = tok[4:] if tok.startswith("set_") else tok[:-8] if tok.endswith("_changed") else ""
                if base in decl.fields and decl.fields[base].access == "exposedField":
                    self._skip_is(scope, node, base)
                    continue
            if fd is None:
                self._unknown_field(node, tok, scope, depth, s)
                decl = node.decl
                continue
            if fd.is_event:
                if lex.at("IS"):
                    self._skip_is(scope, node, tok)
                    continue
                raise lex.error(f"{type_name}.{tok} is an {fd.access}; it cannot be given a value", s)
            value_at = lex.pos
            try:
                value = self._field_value(fd, scope, depth, s, node)
                if value is _NO_VALUE:
                    continue
                # (node.set's checks, done above: fd is node.decl's own, not an event)
                node.values[tok] = _canonical(fd.type, value)
                node.field_locations[tok] = lex.location(s)
            except (TypeError, ValueError, ParseError) as e:
                # (X3D files only: where MPEG-4's table and X3D's disagree on a field; BT and
                # VRML97 values are read by their own tables, strictly)
                if self.strict or self.format != "x3dv" or fd.type.kind in ("node", "commands"):
                    if isinstance(e, ParseError):
                        raise
                    raise lex.error(f"{type_name}.{tok}: {e}", s) from None
                # a value of another shape than pyafx's table has (MPEG-4 and X3D declare
                # Layout.size, NurbsCurve2D.controlPoint differently): skipped, the field
                # keeps its default (every reader of the field can rely on its type)
                lex.pos, lex._peeked = value_at, None
                self._skip_value(scope, depth, s)
                node.values.pop(tok, None)
                why = e.message if isinstance(e, ParseError) else str(e)
                self._warn(f"value {type_name}.{tok}", f"{self._where(s)}: {type_name}.{tok}: {why}; the value "
                           f"is not read and the field keeps its default")

    def _typed_name(self):
        """``SFFloat name`` of an interface row → (field type, its NDT, the name, the name's offset)."""
        lex = self.lex
        k, tname, ts = lex.next()
        try:
            ft, ndt = field_type(tname)
        except KeyError:
            raise lex.error(f"unknown field type {tname!r}", ts) from None
        k, fname, fs = lex.next()
        if k != IDENT:
            raise lex.error(f"expected a field name, found {self._describe(k, fname)}", fs)
        return ft, ndt, fname, fs

    def _declared_field(self, node: Node, decl, acc: str, scope: _Scope, depth: int, s: int):
        """A Script's own interface row, ``eventIn SFBool set_x`` or ``field SFFloat f 0``."""
        lex = self.lex
        ft, ndt, fname, fs = self._typed_name()
        base = decl.base.fields if decl.base is not None else decl.fields if not decl.dynamic else {}
        if fname in decl.fields and fname not in base:
            raise lex.error(f"{decl.name} already has a field {fname!r}", fs)
        # (a file may declare a field its table also has: X3D 4.0 gave Script 'description'
        # and 'metadata', which X3D 3 scripts declare themselves; the file's declaration wins)
        if not decl.dynamic:
            decl = NodeDecl(decl.name, decl.ndts, dict(decl.fields), family=decl.family, base=decl)
            object.__setattr__(node, "decl", decl)
        access = ACCESS_ALIASES.get(acc, acc)
        fd = FieldDecl(access, ft, fname, None if access in ("eventIn", "eventOut") else
                       zero_value(ft), ndt)
        decl.fields.pop(fname, None)   # the file's order, also for a table name redeclared
        decl.fields[fname] = fd
        if fd.is_event:
            if lex.at("IS"):
                lex.next()
                lex.next()
        else:
            # a Script may hold its own ancestors in its fields (it is not their child)
            self._script_field = True
            try:
                value = self._field_value(fd, scope, depth, fs, node)
            finally:
                self._script_field = False
            node.set(fname, value, lex.location(fs))
        return decl

    def _skip_is(self, scope: _Scope, node: Node, fname: str) -> None:
        """``event IS name``: nothing to set; remember the binding (ROUTEs to the instance use it)."""
        lex = self.lex
        lex.expect("IS")
        k, name, s = lex.next()
        if scope.is_env is not None and name not in scope.is_env:
            raise lex.error(f"IS {name}: the PROTO has no field {name!r}", s)
        if scope.is_map is not None:
            scope.is_map.setdefault(name, []).append((node, fname))

    def _field_value(self, fd: FieldDecl, scope: _Scope, depth: int, pos: int, node: Node | None = None):
        lex = self.lex
        ft = fd.type
        if ft.kind == "float" and not ft.multi and ft.width > 1:
            vals = lex.numbers(ft.width)    # numbers: no IS (what _single reads, without the peek)
            if vals is not None:
                return vals
        if lex.at("IS"):
            lex.next()
            k, name, s = lex.next()
            if scope.is_env is None:
                if scope.in_proto_decl:
                    # Declaration-time check parse: the value comes at instantiation.
                    return fd.default if fd.default is not None else zero_value(fd.type)
                raise lex.error("IS outside a PROTO body", s)
            if name not in scope.is_env:
                raise lex.error(f"IS {name}: the PROTO has no field {name!r}", s)
            if scope.is_map is not None and node is not None:
                scope.is_map.setdefault(name, []).append((node, fd.name))
            value = scope.is_env[name]
            if value is None and fd.type.kind != "node":
                return _NO_VALUE    # bound to an interface event: the field keeps its default
            try:
                return coerce(fd.type, value)
            except (TypeError, ValueError) as e:
                raise lex.error(f"IS {name}: {e}", s) from None
        return self._value(fd.type, fd, scope, depth, pos)

    # ---------------------------------------------------------------- values
    def _value(self, ft: FieldType, fd: FieldDecl | None, scope: _Scope, depth: int, pos: int):
        lex = self.lex
        if ft.kind == "node":
            return self._node_value(ft, fd, scope, depth, pos)
        if ft.kind == "commands":
            return self._command_buffer(scope)
        if ft.multi:
            kind, tok, start = lex.peek()
            if kind == PUNCT and tok == "[":
                lex.next()
                if ft.numeric and not (fd is not None and fd.enum is not None and lex.peek()[0] == STRING):
                    arr = lex.bulk_numbers(ft.dtype)
                    if arr is not None:
                        return self._finish_numbers(ft, arr, start)
                items = []
                while True:
                    kind, tok, s = lex.peek()
                    if kind == PUNCT and tok == "]":
                        lex.next()
                        break
                    if kind == EOF:
                        raise lex.error(f"unterminated '[' of a {ft.name} value", start)
                    items.append(self._single(ft.sf, fd, s))
                return self._assemble(ft, items, start)
            return self._assemble(ft, [self._single(ft.sf, fd, start)], start)
        return self._single(ft, fd, pos)

    def _command_buffer(self, scope: _Scope) -> list:
        """``{ REPLACE ... }``: the commands a Conditional runs when activated.

        A buffer may name nodes DEFined after it (GPAC's "non-linear" files): then
        it is skipped and read again once the whole file is (:meth:`_deferred_buffers`).
        """
        lex = self.lex
        start = lex.expect("{", "to open a command buffer")
        begin = lex.pos
        out = []
        try:
            while not lex.at("}"):
                if lex.peek()[0] == EOF:
                    raise lex.error("unterminated command buffer", start)
                out.extend(self._commands(scope))
        except ParseError as e:
            if "which no DEF" not in e.message or scope is not self._defer_scope:
                raise       # (only the scope whose buffers are read at its end can wait)
            lex._peeked = None
            lex.pos = begin
            self._skip_block(start)
            out = _DeferredBuffer()
            self._deferred.append((out, begin, start))
            return out
        lex.next()
        return out

    def _forward_use(self, scope: _Scope, name: str, pos: int) -> Node | None:
        """GPAC's BT lets USE come before its DEF ("non-linear" files): the node is made
        now, of the type the later ``DEF name Type`` gives, and filled in when that is read."""
        m = re.compile(rf"\bDEF\s+{re.escape(name)}\s+([A-Za-z_]\w*)").search(self.lex.text, pos)
        if m is None or m.group(1) not in NODE_TYPES or m.group(1) in scope.protos:
            return None
        node = Node(m.group(1), name)
        node.location = self.lex.location(pos)
        self._forward[name] = node
        scope.defs[name] = node
        return node

    def _was_forward(self, node: Node) -> bool:
        return id(node) in self._filled

    def _refuse_cycle(self, node: Node, pos: int) -> None:
        """A node USEd before its DEF must not end up inside itself."""
        if any(n is node for n in walk([c for _, _, c in node.children_nodes()])):
            raise self.lex.error(f"DEF {node.def_name}: with the USE {node.def_name} before it, this node "
                                 f"would contain itself", pos)

    def _skip_block(self, start: int) -> None:
        """Move past the ``}`` that closes the block opened at ``start``."""
        lex = self.lex
        level = 1
        while level:
            kind, tok, _ = lex.next()
            if kind == EOF:
                raise lex.error("unterminated command buffer", start)
            if kind == PUNCT and tok in "{}":
                level += 1 if tok == "{" else -1

    def _deferred_buffers(self, scope: _Scope) -> None:
        """Read the buffers that named nodes DEFined later, now that all DEFs are known."""
        for out, begin, start in self._deferred:
            self.lex._peeked = None
            self.lex.pos = begin
            while not self.lex.at("}"):
                out.extend(self._commands(scope))
        self._deferred.clear()

    def _finish_numbers(self, ft: FieldType, arr: np.ndarray, start: int):
        if ft.kind == "int":
            if arr.size and (arr.min() < -2**31 or arr.max() >= 2**31):
                raise lex_error(self.lex, f"{ft.name} value does not fit in 32 bits", start)
            return arr.astype(np.int32)
        if ft.kind == "bool":
            raise lex_error(self.lex, f"{ft.name} needs TRUE/FALSE, found numbers", start)
        if ft.width > 1:
            if arr.size % ft.width:
                raise lex_error(self.lex, f"{ft.name} needs a multiple of {ft.width} numbers, "
                                          f"found {arr.size}", start)
            arr = arr.reshape(-1, ft.width)
        return arr.astype(ft.dtype)

    def _assemble(self, ft: FieldType, items: list, start: int):
        if ft.kind in ("string",):
            return items
        if not items:
            return coerce(ft, [])
        if ft.width == 1:
            return np.array(items, dtype=ft.dtype)
        return np.array(items, dtype=ft.dtype).reshape(-1, ft.width)

    def _single(self, ft: FieldType, fd: FieldDecl | None, pos: int):
        """One SF value, token by token."""
        lex = self.lex
        if ft.kind == "string":
            kind, tok, s = lex.next()
            if ft.name == "SFAttrRef" or (fd is not None and fd.type.name == "MFAttrRef"):
                if kind != IDENT or "." not in tok:
                    raise lex.error(f"expected a NODE.field reference, found {self._describe(kind, tok)}", s)
                return tok
            if kind != STRING and fd is not None and fd.url and self.dialect.commands:
                # GPAC's BT: an object descriptor id as od:10 or a bare 10
                m = re.fullmatch(r"(?:od:)?(\d+)", tok) if kind in (IDENT, NUMBER) else None
                if m:
                    return f"od:{m.group(1)}"
            if kind != STRING:
                raise lex.error(f"expected a string (in double quotes) for {ft.name}, "
                                f"found {self._describe(kind, tok)}", s)
            return self.lex.unquote(tok)
        if ft.kind == "bool":
            kind, tok, s = lex.next()
            if tok in ("TRUE", "FALSE"):
                return tok == "TRUE"
            if kind == NUMBER and tok in ("0", "1") and self.dialect.commands:
                return tok == "1"    # GPAC's BT also writes booleans as 0 / 1
            if tok in ("true", "false"):
                if self.dialect.lowercase_bool:
                    return tok == "true"
                if self.format == "x3dv":
                    # X3D's XML encoding writes true/false; classic files copied from it often do
                    self._warn("lowercase-bool", f"X3D classic spells booleans TRUE/FALSE; read "
                                                 f"{tok!r} at {lex.location(s)} (and any others) as {tok.upper()}")
                    return tok == "true"
                raise lex.error(f"{_DISPLAY[self.format]} spells booleans TRUE/FALSE, found {tok!r}", s)
            raise lex.error(f"expected TRUE or FALSE, found {self._describe(kind, tok)}", s)
        if ft.kind == "image":
            return self._image(pos)
        if ft.kind == "int":
            kind, tok, s = lex.next()
            if kind == STRING and fd is not None and fd.enum is not None:
                try:
                    return fd.enum.decode(self.lex.unquote(tok))
                except ValueError as e:
                    raise lex.error(str(e), s) from None
            return self._int(kind, tok, s)
        # float vectors
        if ft.width > 1:
            vals = lex.numbers(ft.width)     # (the common case: plain numbers, one regex match)
            if vals is not None:
                return vals
        if ft.name in ("SFColor", "SFColorRGBA") and self.dialect.commands and lex.peek()[1].startswith("$"):
            kind, tok, s = lex.next()     # GPAC's BT colour notation: $RRGGBB (or $RRGGBBAA)
            digits = 2 * ft.width
            if ft.width == 3 and re.fullmatch(r"\$[0-9A-Fa-f]{8}", tok):
                tok = "$" + tok[3:]     # GPAC reads $RRGGBBAA into an SFColor as its low 24 bits
            if not re.fullmatch(rf"\$[0-9A-Fa-f]{{{digits}}}", tok):
                raise lex.error(f"{ft.name} in $ notation needs {digits} hex digits, found {tok!r}", s)
            return [int(tok[1 + 2 * i:3 + 2 * i], 16) / 255.0 for i in range(ft.width)]
        vals = []
        for _ in range(ft.width):
            kind, tok, s = lex.next()
            if kind != NUMBER:
                what = f"{ft.name} needs {ft.width} number{'s' if ft.width > 1 else ''}"
                raise lex.error(f"{what}, found {self._describe(kind, tok)}", s)
            vals.append(float(int(tok, 16)) if "x" in tok or "X" in tok else float(tok))
        if ft.width == 1 and not ft.multi:
            return vals[0]
        return vals if ft.width > 1 else vals[0]

    def _int(self, kind: str, tok: str, s: int) -> int:
        if kind != NUMBER:
            raise self.lex.error(f"expected an integer, found {self._describe(kind, tok)}", s)
        try:
            v = int(tok, 0) if not re.match(r"[+-]?0\d", tok) else int(tok, 10)
        except ValueError:
            raise self.lex.error(f"expected an integer, found {tok!r}", s) from None
        if not -2**31 <= v < 2**32:
            raise self.lex.error(f"integer {tok} does not fit in 32 bits", s)
        if v >= 2**31:  # hex literals such as 0xFFFFFFFF are unsigned bit patterns
            v -= 2**32
        return v

    def _image(self, pos: int) -> np.ndarray:
        lex = self.lex
        dims = []
        for what in ("width", "height", "components"):
            kind, tok, s = lex.next()
            dims.append(self._int(kind, tok, s))
        w, h, c = dims
        if w < 0 or h < 0 or not 0 <= c <= 4:
            raise lex.error(f"SFImage {w} {h} {c}: width/height must be ≥ 0 and components 0..4", pos)
        if w * h > self.max_image_pixels:
            raise lex.error(f"SFImage claims {w}x{h} = {w * h} pixels, over the limit of "
                            f"{self.max_image_pixels}", pos)
        n = w * h
        if n == 0 or c == 0:
            return np.zeros((h, w, max(c, 1)), np.uint8)
        # Pixel values: integers (usually hex); read them with one regex scan.
        rx = re.compile(r"(?:[ \t\r\n,]+|#[^\n\r]*)*([+-]?(?:0[xX][0-9a-fA-F]+|\d+))")
        vals = np.empty(n, np.int64)
        p = lex.pos
        lex._peeked = None
        text = lex.text
        for i in range(n):
            m = rx.match(text, p)
            if m is None:
                raise lex.error(f"SFImage {w}x{h} needs {n} pixel values, found {i}", p)
            vals[i] = int(m.group(1), 0)
            p = m.end()
        lex.pos = p
        if vals.min() < 0 or vals.max() >= 1 << (8 * c):
            raise lex.error(f"SFImage pixel value out of range for {c} component(s)", pos)
        shifts = np.arange(c - 1, -1, -1) * 8
        px = ((vals[:, None] >> shifts) & 0xFF).astype(np.uint8)
        return px.reshape(h, w, c)

    def _node_value(self, ft: FieldType, fd: FieldDecl | None, scope: _Scope, depth: int, pos: int):
        lex = self.lex
        if ft.multi:
            kind, tok, start = lex.peek()
            if kind == PUNCT and tok == "[":
                lex.next()
                out = []
                while True:
                    kind, tok, s = lex.peek()
                    if kind == PUNCT and tok == "]":
                        lex.next()
                        return out
                    if kind == EOF:
                        raise lex.error("unterminated '[' of a node list", start)
                    if kind == IDENT and tok in ("ROUTE", "PROTO", "EXTERNPROTO"):
                        self._statement(scope, [])
                        continue
                    child = self._node_statement(scope, depth + 1)
                    if child is not None:
                        if fd is not None and not node_data_type_ok(fd, child):   # (the common case inline)
                            self._check_ndt(fd, child, s)
                        out.append(child)
            kind, tok, s = lex.peek()
            child = self._node_statement(scope, depth + 1)
            if child is None:
                return []
            self._check_ndt(fd, child, s)
            return [child]
        kind, tok, s = lex.peek()
        child = self._node_statement(scope, depth + 1)
        if child is not None:
            self._check_ndt(fd, child, s)
        return child

    def _check_ndt(self, fd: FieldDecl | None, child: Node, pos: int) -> None:
        if fd is None or node_data_type_ok(fd, child):
            return
        if not self.strict:
            # read liberally: kept where the file put it (validate reports it; drawing skips it)
            self._warn(f"ndt {fd.name} {child.decl.name}",
                       f"{self._where(pos)}: a {child.decl.name} node cannot be the value of {fd.name} "
                       f"(needs a {fd.ndt[2:-4] if fd.ndt else ''} node): kept, and not used")
            return
        raise self.lex.error(f"a {child.decl.name} node cannot be the value of "
                             f"{fd.name} (needs a {fd.ndt[2:-4] if fd.ndt else ''} node)", pos)

    # --------------------------------------------------------------- helpers
    def _warn(self, key: str, message: str) -> None:
        if key not in self._warned:
            self._warned.add(key)
            self.scene.warnings.append(message)

    @staticmethod
    def _describe(kind: str, tok: str) -> str:
        return "end of file" if kind == EOF else repr(tok)


def _canonical(ft: FieldType, value):
    """``coerce(ft, value)`` for a value as the parser reads it: an SF float vector comes
    as a list of Python floats, made the field's array in one call (the same numbers:
    ``coerce`` goes through float64, which holds them exactly); anything else by ``coerce``.

    >>> _canonical(FIELD_TYPES["SFVec3f"], [0.1, 2.0, 3.0])
    array([0.1, 2. , 3. ], dtype=float32)
    """
    if type(value) is list and ft.kind == "float" and not ft.multi and 1 < ft.width == len(value):
        return np.array(value, ft.dtype)
    return coerce(ft, value)


def _unbound_interface_field(node: Node, fname: str) -> str | None:
    """Why a ROUTE end on this PROTO instance's field reaches no node (its body binds the
    field to nothing, and the root has no field of that name), or None."""
    p = node.proto
    if p is None:
        return None
    for cand in (fname, fname[4:] if fname.startswith("set_") else None,
                 fname[:-8] if fname.endswith("_changed") else None):
        if cand and cand in p.interface and not p.is_map.get(cand) and cand not in node.decl.fields:
            return f"{p.name}.{cand} is bound to nothing in the PROTO's body"
    return None


def event_field(node: Node, fname: str, out: bool) -> str:
    """The field a ROUTE end names, resolving ``set_x`` / ``x_changed`` aliases of
    exposedFields; ``ValueError`` (the rule broken, in words) when it cannot be one."""
    fields = node.decl.fields
    cands = [fname]
    if out and fname.endswith("_changed"):
        cands.append(fname[:-8])
    if not out and fname.startswith("set_"):
        cands.append(fname[4:])
    for c in cands:
        fd = fields.get(c)
        if fd is None:
            continue
        if fd.access == "exposedField" or fd.access == ("eventOut" if out else "eventIn"):
            return c
        raise ValueError(f"{node.label()}.{c} is a '{fd.access}', it cannot be a ROUTE "
                         f"{'source' if out else 'destination'}")
    raise ValueError(f"{node.label()} has no field or event {fname!r}")


def proto_structures(chunks: list[str], filename: str | None = None, base_dir=None,
                     allow_outside: bool = False) -> list[list[ProtoStructure]]:
    """The PROTO / EXTERNPROTO declarations of BT texts as :class:`ProtoStructure` (for the
    BIFS writer), one list per text; later texts see the earlier ones' PROTOs (a scene's
    declarations, then its ``INSERTPROTO`` commands in order).

    Examples
    --------
    >>> s = proto_structures(["PROTO P [ exposedField SFFloat r 1 ] { Sphere { radius IS r } }"])[0][0]
    >>> s.name, list(s.interface), s.body[0].type_name, [(n.type_name, f) for n, f in s.is_map["r"]]
    ('P', ['r'], 'Sphere', [('Sphere', 'radius')])
    """
    if base_dir is None and filename:
        base_dir = Path(filename).parent
    scope = _Scope(defs={}, protos={}, route_sink=[])
    out: list[list[ProtoStructure]] = []
    with recursion_room(MAX_NESTING * 8 + 2000):
        for text in chunks:
            p = Parser(text, filename, "bt", base_dir=base_dir, allow_outside=allow_outside)
            out.append(p._structures(scope, len(text)))
    return out


_NO_VALUE = object()   # an IS binding to an interface event: the field is not set


class _DeferredBuffer(list):
    """A command buffer read after the rest of the file (it names later DEFs)."""


def lex_error(lex: Lexer, message: str, pos: int) -> ParseError:
    return lex.error(message, pos)


def loads(text: str, *, format: str | None = None, filename: str | None = None,
          allow_outside: bool = False, base_dir=None, **options) -> Scene:
    """Parse BT / VRML97 / X3D classic text into a Scene (see :class:`Parser` for options).

    ``format`` is detected from the header when None; relative URLs resolve against
    ``base_dir`` (default: the folder of ``filename``).

    Examples
    --------
    >>> loads("#VRML V2.0 utf8\\nDEF B Box { }").roots[0].def_name
    'B'
    """
    from pyafx.formats.vrml1 import is_vrml1
    if is_vrml1(text):           # VRML 1.0: converted to VRML97 nodes by its own reader
        from pyafx.formats.vrml1 import loads as loads_vrml1
        return loads_vrml1(text, filename=filename, allow_outside=allow_outside)
    if base_dir is None and filename:
        base_dir = Path(filename).parent
    p = Parser(text, filename, format, base_dir=base_dir, allow_outside=allow_outside, **options)
    scene = p.parse()
    if scene.format == "bt" and not (scene.roots or scene.commands or scene.iod or scene.protos
                                     or scene.routes or scene.kept_routes):
        # VRML and X3D have a header line that makes an empty scene a scene; BT has none
        raise ParseError(f"the BT file holds no scene: no node, command, PROTO, "
                         f"ROUTE or object descriptor (an empty or truncated BT file?)",
                         Location(filename, 1, 1))
    if scene.format == "bt":
        restore(scene)  # one top node and weight-track nodes back to what was written
    return scene


def load(path, *, format: str | None = None, allow_outside: bool = False, **options) -> Scene:
    """Read a ``.bt`` / ``.wrl`` / ``.x3dv`` file into a Scene: gzip-compressed or not, with
    a UTF-8/UTF-16 byte order mark or none (then UTF-8, else Latin-1); see :mod:`.scene_text`."""
    from pyafx.base.io import read_bytes
    from pyafx.formats.scene_text import decode_scene_bytes

    path = Path(path)
    text = decode_scene_bytes(read_bytes(path), str(path))
    scene = loads(text, format=format, filename=str(path), allow_outside=allow_outside, **options)
    scene.path = path
    return scene
