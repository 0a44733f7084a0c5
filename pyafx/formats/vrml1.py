"""VRML 1.0 (``#VRML V1.0 ascii``) read by converting it to VRML97 nodes.

VRML 1.0 is a state machine: property nodes (Material, Coordinate3, Texture2,
Transform ...) change the traversal state, and each shape is drawn with the state
in force where it stands. A ``Separator`` saves the state on entry and restores it
on exit. VRML97 instead gives every Shape its own appearance and geometry, and
nests transforms. The conversion, as Castle Game Engine and x_ite's VRML 1.0 parser
do it, walks the file once with a state stack:

* a transform node (Transform, Translation, Rotation, Scale, MatrixTransform) opens
  a VRML97 ``Transform`` holding the rest of its group's children (so it applies to
  what follows it, and ends with the group);
* a shape becomes a ``Shape`` with an ``Appearance`` built from the current
  Material (first values, or a ``Color`` node for PER_FACE / PER_VERTEX bindings),
  Texture2 and Texture2Transform, and a geometry using the current Coordinate3,
  Normal, TextureCoordinate2 and ShapeHints;
* ``USE`` of a DEF'd node converts it again with the state at the USE (VRML 1.0
  shares the node, not its state);
* cameras become Viewpoints, lights lights, Switch/LOD/WWWAnchor/WWWInline their
  VRML97 namesakes. Unknown nodes are skipped with one warning naming the place.

The result is an ordinary VRML97 :class:`~pyafx.scene.scene.Scene` (format
``'wrl'``), written back as VRML97.

Examples
--------
>>> s = loads("#VRML V1.0 ascii\\nSeparator { Material { diffuseColor 1 0 0 } Cube { } }")
>>> shape = s.roots[0].children[0]
>>> shape.geometry.type_name, shape.geometry.size.tolist(), shape.appearance.material.diffuseColor.tolist()
('Box', [2.0, 2.0, 2.0], [1.0, 0.0, 0.0])
"""

from __future__ import annotations

import bisect
import copy
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pyafx.base.errors import Location, ParseError
from pyafx.scene.node import Node
from pyafx.scene.scene import Scene

HEADER = re.compile(r"#VRML V1\.0")
#: Node nesting deeper than this is refused (as the VRML97 reader does).
MAX_NESTING = 150

_TOKEN = re.compile(r"""
   (?P<punct>[\[\]{}()|])
  |(?P<string>"(?:[^"\\]|\\.)*")
  |(?P<number>[+-]?(?:0[xX][0-9a-fA-F]+|(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)(?![A-Za-z_]))
  |(?P<ident>[^\x00-\x20"\#,\[\]{}()|]+)
""", re.X)
_SKIP = re.compile(r"(?:[ \t\r\n,]+|#[^\n\r]*)*")


# ----------------------------------------------------------------- syntax
@dataclass
class V1Node:
    """A VRML 1.0 node as written: its type, DEF name, raw field tokens and children."""

    type: str
    def_name: str | None
    fields: dict[str, list[tuple[str, str]]]
    children: list["V1Node"]
    location: Location
    use: str | None = None          # a USE reference (type is then "USE")


class _Reader:
    """Tokens → :class:`V1Node` trees (VRML 1.0 needs no field table to parse)."""

    def __init__(self, text: str, filename: str | None):
        self.text, self.filename = text, filename
        self.toks: list[tuple[str, str, int]] = []
        self._nl = [m.start() for m in re.finditer("\n", text)]   # before the first error's loc()
        pos = 0
        n = len(text)
        while True:
            pos = _SKIP.match(text, pos).end()
            if pos >= n:
                break
            m = _TOKEN.match(text, pos)
            if m is None:
                raise ParseError(f"unexpected character {text[pos]!r}", self.loc(pos))
            self.toks.append((m.lastgroup, m.group(), pos))
            pos = m.end()
        self.i = 0

    def loc(self, pos: int) -> Location:
        line = bisect.bisect_left(self._nl, pos)
        start = self._nl[line - 1] + 1 if line > 0 else 0
        return Location(self.filename, line + 1, pos - start + 1)

    def peek(self, k: int = 0):
        j = self.i + k
        return self.toks[j] if j < len(self.toks) else ("eof", "", len(self.text))

    def next(self):
        t = self.peek()
        self.i += 1
        return t

    def error(self, msg: str, pos: int | None = None) -> ParseError:
        return ParseError(msg, self.loc(self.peek()[2] if pos is None else pos))

    def nodes(self) -> list[V1Node]:
        out = []
        while self.peek()[0] != "eof":
            out.append(self.node(0))
        return out

    def node(self, depth: int) -> V1Node:
        if depth > MAX_NESTING:
            raise self.error(f"nodes nested deeper than {MAX_NESTING}")
        kind, tok, pos = self.next()
        def_name = None
        if kind == "ident" and tok == "USE":
            k2, name, p2 = self.next()
            if k2 != "ident":
                raise self.error("USE needs a DEF name", p2)
            return V1Node("USE", None, {}, [], self.loc(pos), use=name)
        if kind == "ident" and tok == "DEF":
            k2, def_name, p2 = self.next()
            if k2 != "ident":
                raise self.error("DEF needs a name", p2)
            kind, tok, pos = self.next()
        if kind != "ident":
            raise self.error(f"expected a node type, found {tok!r}", pos)
        if self.peek()[1] != "{":
            raise self.error(f"expected '{{' after {tok}", self.peek()[2])
        self.next()
        node = V1Node(tok, def_name, {}, [], self.loc(pos))
        while True:
            k, t, p = self.peek()
            if k == "eof":
                raise ParseError(f"{tok} is not closed with '}}' (the file ends first)", node.location)
            if t == "}":
                self.next()
                return node
            if k != "ident":
                raise self.error(f"{tok}: expected a field name or a node, found {t!r}", p)
            if t in ("DEF", "USE") or self.peek(1)[1] == "{":
                node.children.append(self.node(depth + 1))
            else:
                self.next()
                node.fields[t] = self.value(t)

    def value(self, fname: str) -> list[tuple[str, str]]:
        """The tokens of one field value: a [list], a (bit | mask), a string or word, or a run of numbers."""
        k, t, p = self.peek()
        if t in ("[", "("):
            close = "]" if t == "[" else ")"
            self.next()
            out = []
            while True:
                k, t, p2 = self.next()
                if k == "eof":
                    raise self.error(f"{fname}: '{close}' missing", p)
                if t == close:
                    return out
                if t != "|":
                    out.append((k, t))
        if k in ("string", "ident"):
            self.next()
            return [(k, t)]
        out = []
        while self.peek()[0] == "number":
            out.append(("number", self.next()[1]))
        if not out:
            raise self.error(f"{fname}: expected a value, found {t!r}", p)
        return out


# ----------------------------------------------------------------- values
def _floats(toks, n: int | None = None, default=None) -> np.ndarray | None:
    if toks is None:
        return None if default is None else np.array(default, np.float64)
    try:
        a = np.array([float(int(t, 16)) if t.lower().startswith(("0x", "-0x")) else float(t)
                      for _, t in toks], np.float64)
    except ValueError:
        raise ValueError(f"expected numbers, found {' '.join(t for _, t in toks)!r}") from None
    if n is not None:
        if a.size % n:
            raise ValueError(f"expected a multiple of {n} numbers, found {a.size}")
        a = a.reshape(-1, n)
    return a


def _words(toks, default=()) -> list[str]:
    if toks is None:
        return list(default)
    return [t[1:-1] if k == "string" else t for k, t in toks]


def _ints(toks) -> np.ndarray:
    return np.array([int(t, 0) if k == "number" else 0 for k, t in (toks or [])], np.int64)


def _bool(toks, default: bool) -> bool:
    w = _words(toks)
    return default if not w else w[0].upper() in ("TRUE", "ON", "1")


# ----------------------------------------------------------------- state
@dataclass
class _State:
    """The VRML 1.0 traversal state a Separator saves and restores."""

    material: dict = field(default_factory=dict)
    material_binding: str = "DEFAULT"
    normal_binding: str = "DEFAULT"
    hints: dict = field(default_factory=lambda: {"vertexOrdering": "UNKNOWN_ORDERING",
                                                 "shapeType": "UNKNOWN_SHAPE_TYPE",
                                                 "faceType": "CONVEX", "creaseAngle": 0.5})
    texture: Node | None = None
    texture_transform: Node | None = None
    coords: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    normals: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    texcoords: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    font: dict = field(default_factory=lambda: {"size": 10.0, "family": "SERIF", "style": []})

    def copy(self) -> "_State":
        return copy.copy(self)     # every field is replaced, never mutated in place


_MATERIAL_DEFAULTS = {"ambientColor": [0.2, 0.2, 0.2], "diffuseColor": [0.8, 0.8, 0.8],
                      "specularColor": [0, 0, 0], "emissiveColor": [0, 0, 0],
                      "shininess": [0.2], "transparency": [0]}
_FAMILY = {"SERIF": "SERIF", "SANS": "SANS", "TYPEWRITER": "TYPEWRITER"}
_JUSTIFY = {"LEFT": "BEGIN", "CENTER": "MIDDLE", "RIGHT": "END"}


def _rotation_from_matrix(r: np.ndarray) -> list[float]:
    """Axis-angle of a proper rotation matrix (row-vector convention, as VRML 1.0 writes)."""
    m = r.T                                     # column-vector form
    angle = math.acos(max(-1.0, min(1.0, (np.trace(m) - 1) / 2)))
    if angle < 1e-9:
        return [0, 0, 1, 0]
    axis = np.array([m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1]])
    if np.linalg.norm(axis) < 1e-9:             # 180 degrees: the axis from the diagonal
        axis = np.sqrt(np.maximum((np.diag(m) + 1) / 2, 0))
    axis = axis / np.linalg.norm(axis)
    return [*axis.tolist(), angle]


class _Converter:
    def __init__(self, filename: str | None, warnings: list[str]):
        self.filename = filename
        self.warnings = warnings
        self.defs: dict[str, V1Node] = {}
        self.used_defs: set[str] = set()
        self.unknown: set[str] = set()

    def warn(self, v: V1Node, msg: str) -> None:
        self.warnings.append(f"{v.location}: {msg}")

    # -------------------------------------------------------- groups
    def children(self, kids: list[V1Node], state: _State, out: list[Node]) -> None:
        """Convert ``kids`` in order into ``out``; a transform node opens a Transform that
        holds the rest of them."""
        for v in kids:
            if v.def_name:
                self.defs[v.def_name] = v
            if v.type == "USE":
                target = self.defs.get(v.use)
                if target is None:
                    raise ParseError(f"USE {v.use!r}: no node with that DEF name before it", v.location)
                v = target
            t = self.transform(v)
            if t is not None:
                self.name(t, v)
                out.append(t)
                out = t.values.setdefault("children", [])
                continue
            if self.property(v, state):
                continue
            node = self.convert(v, state)
            if node is not None:
                out.append(node)

    def group(self, v: V1Node, state: _State, type_name: str = "Group", **fields) -> Node:
        g = Node(type_name, **fields)
        kids: list[Node] = []
        self.children(v.children, state, kids)
        g.set("children", kids)
        return self.name(g, v)

    def name(self, node: Node, v: V1Node) -> Node:
        """The VRML97 node takes the DEF name the first time its VRML 1.0 node is converted."""
        if v.def_name and v.def_name not in self.used_defs:
            node.def_name = v.def_name
            self.used_defs.add(v.def_name)
        node.location = v.location
        return node

    # -------------------------------------------------------- dispatch
    def convert(self, v: V1Node, state: _State) -> Node | None:
        try:
            return self._convert(v, state)
        except ValueError as e:
            raise ParseError(f"{v.type}: {e}", v.location) from None

    def _convert(self, v: V1Node, state: _State) -> Node | None:
        f = v.fields
        if v.type == "Separator":
            return self.group(v, state.copy())
        if v.type == "WWWAnchor":                # a Separator that links
            a = Node("Anchor", url=_words(f.get("name"), [""])[:1],
                     description=(_words(f.get("description")) or [""])[0])
            return self._anchor(a, v, state)
        if v.type == "TransformSeparator":
            return self.group(v, state)         # the transform ends with it, the rest goes on
        if v.type == "Group":
            return self.group(v, state)
        if v.type == "Switch":
            which = int(_floats(f.get("whichChild"), default=[-1])[0])
            if which == -3:                     # SO_SWITCH_ALL: every child, one after another
                return self.group(v, state)
            choice = []
            for i, kid in enumerate(v.children):
                s = state if i == which else state.copy()
                kids: list[Node] = []
                self.children([kid], s, kids)
                choice.append(kids[0] if len(kids) == 1 else Node("Group", children=kids))
            return self.name(Node("Switch", choice=choice, whichChoice=which if which < len(choice) else -1), v)
        if v.type == "LOD":
            levels = []
            for kid in v.children:
                kids: list[Node] = []
                self.children([kid], state.copy(), kids)
                levels.append(kids[0] if len(kids) == 1 else Node("Group", children=kids))
            lod = Node("LOD", level=levels, range=_floats(f.get("range"), default=[]),
                       center=_floats(f.get("center"), default=[0, 0, 0]))
            return self.name(lod, v)
        if v.type == "WWWInline":
            node = Node("Inline", url=_words(f.get("name"), [""])[:1])
            if "bboxSize" in f:
                node.set("bboxSize", _floats(f["bboxSize"]))
            if "bboxCenter" in f:
                node.set("bboxCenter", _floats(f["bboxCenter"]))
            return self.name(node, v)
        if v.type in ("PerspectiveCamera", "OrthographicCamera"):
            return self.camera(v)
        if v.type in ("DirectionalLight", "PointLight", "SpotLight"):
            return self.light(v)
        if v.type == "Info":
            return self.name(Node("WorldInfo", info=_words(f.get("string"), [""])), v)
        geometry = self.geometry(v, state)
        if geometry is not None:
            return self.name(Node("Shape", appearance=self.appearance(v, state), geometry=geometry), v)
        if v.type not in self.unknown:
            self.unknown.add(v.type)
            self.warn(v, f"VRML 1.0 node {v.type} is not converted to VRML97; skipped (with what it holds)")
        return None

    def _anchor(self, a: Node, v: V1Node, state: _State) -> Node:
        kids: list[Node] = []
        self.children(v.children, state.copy(), kids)   # WWWAnchor is a Separator
        a.set("children", kids)
        return self.name(a, v)

    # -------------------------------------------------------- transforms
    def transform(self, v: V1Node) -> Node | None:
        f = v.fields
        try:
            if v.type == "Transform":
                t = Node("Transform")
                for src, dst in (("translation", "translation"), ("rotation", "rotation"),
                                 ("scaleFactor", "scale"), ("scaleOrientation", "scaleOrientation"),
                                 ("center", "center")):
                    if src in f:
                        t.set(dst, _floats(f[src]))
                return t
            if v.type == "Translation":
                return Node("Transform", translation=_floats(f.get("translation"), default=[0, 0, 0]))
            if v.type == "Rotation":
                return Node("Transform", rotation=_floats(f.get("rotation"), default=[0, 0, 1, 0]))
            if v.type == "Scale":
                return Node("Transform", scale=_floats(f.get("scaleFactor"), default=[1, 1, 1]))
            if v.type == "MatrixTransform":
                m = _floats(f.get("matrix"), 4, default=np.eye(4).ravel().tolist()).reshape(4, 4)
                r = m[:3, :3]
                scale = np.linalg.norm(r, axis=1)
                if np.any(scale < 1e-12):
                    raise ValueError("the matrix is singular")
                rot = r / scale[:, None]
                if np.linalg.det(rot) < 0:      # a mirror: carried by a negative scale
                    scale[0], rot[0] = -scale[0], -rot[0]
                if not np.allclose(rot @ rot.T, np.eye(3), atol=1e-4):
                    self.warn(v, "MatrixTransform has shear, which VRML97's Transform cannot hold; "
                                 "converted without it")
                return Node("Transform", translation=m[3, :3], scale=scale,
                            rotation=_rotation_from_matrix(rot))
        except ValueError as e:
            raise ParseError(f"{v.type}: {e}", v.location) from None
        return None

    # -------------------------------------------------------- properties
    def property(self, v: V1Node, state: _State) -> bool:
        """Apply a property node to ``state`` (True), or say it is none (False)."""
        f = v.fields
        try:
            if v.type == "Material":
                state.material = {k: (_floats(f[k], len(d)) if k in f else np.array([d], np.float64))
                                  for k, d in _MATERIAL_DEFAULTS.items()}
            elif v.type == "MaterialBinding":
                state.material_binding = _words(f.get("value"), ["DEFAULT"])[0]
            elif v.type == "NormalBinding":
                state.normal_binding = _words(f.get("value"), ["DEFAULT"])[0]
            elif v.type == "ShapeHints":
                h = dict(state.hints)
                for k in ("vertexOrdering", "shapeType", "faceType"):
                    if k in f:
                        h[k] = _words(f[k])[0]
                if "creaseAngle" in f:
                    h["creaseAngle"] = float(_floats(f["creaseAngle"])[0])
                state.hints = h
            elif v.type == "Coordinate3":
                state.coords = _floats(f.get("point"), 3, default=[0, 0, 0]).reshape(-1, 3)
            elif v.type == "Normal":
                state.normals = _floats(f.get("vector"), 3, default=[]).reshape(-1, 3)
            elif v.type == "TextureCoordinate2":
                state.texcoords = _floats(f.get("point"), 2, default=[0, 0]).reshape(-1, 2)
            elif v.type == "Texture2":
                state.texture = self.texture(v)
            elif v.type == "Texture2Transform":
                t = Node("TextureTransform")
                for src, dst in (("translation", "translation"), ("rotation", "rotation"),
                                 ("scaleFactor", "scale"), ("center", "center")):
                    if src in f:
                        a = _floats(f[src])
                        t.set(dst, float(a[0]) if dst == "rotation" else a)
                state.texture_transform = t
            elif v.type == "FontStyle":
                state.font = {"size": float(_floats(f.get("size"), default=[10])[0]),
                              "family": _words(f.get("family"), ["SERIF"])[0],
                              "style": [w for w in _words(f.get("style")) if w != "NONE"]}
            else:
                return False
        except ValueError as e:
            raise ParseError(f"{v.type}: {e}", v.location) from None
        return True

    def texture(self, v: V1Node) -> Node | None:
        f = v.fields
        rep = {d: _words(f.get(s), ["REPEAT"])[0] != "CLAMP" for s, d in (("wrapS", "repeatS"), ("wrapT", "repeatT"))}
        name = _words(f.get("filename"), [""])[0]
        if name:
            return Node("ImageTexture", url=[name], **rep)
        img = f.get("image")
        if img:
            nums = _ints(img)
            if nums.size < 3:
                raise ValueError("Texture2.image needs width, height and components")
            w, h, c = (int(x) for x in nums[:3])
            if w * h == 0:
                return None
            if not 1 <= c <= 4 or nums.size != 3 + w * h:
                raise ValueError(f"Texture2.image {w}x{h}x{c} needs {w * h} pixels, found {nums.size - 3}")
            px = nums[3:]
            shifts = np.arange(c - 1, -1, -1) * 8
            arr = ((px[:, None] >> shifts[None, :]) & 0xFF).astype(np.uint8).reshape(h, w, c)
            return Node("PixelTexture", image=arr, **rep)
        return None

    def appearance(self, v: V1Node, state: _State) -> Node:
        m = state.material or {k: np.array([d], np.float64) for k, d in _MATERIAL_DEFAULTS.items()}
        first = {k: a[0] for k, a in m.items() if len(a)}
        mat = Node("Material",
                   diffuseColor=first.get("diffuseColor", [0.8] * 3),
                   specularColor=first.get("specularColor", [0] * 3),
                   emissiveColor=first.get("emissiveColor", [0] * 3),
                   shininess=float(first.get("shininess", [0.2])[0]),
                   transparency=float(first.get("transparency", [0])[0]),
                   ambientIntensity=float(np.clip(np.mean(first.get("ambientColor", [0.2] * 3))
                                                  / max(np.max(first.get("diffuseColor", [0.8] * 3)), 1e-6), 0, 1)))
        if v.type in ("IndexedLineSet", "PointSet"):
            # VRML97 draws lines and points unlit, in the emissive colour
            mat.set("emissiveColor", np.clip(np.asarray(mat.get("emissiveColor")) + mat.get("diffuseColor"), 0, 1))
        app = Node("Appearance", material=mat)
        if state.texture is not None:
            app.set("texture", state.texture)
        if state.texture_transform is not None:
            app.set("textureTransform", state.texture_transform)
        return app

    # -------------------------------------------------------- geometry
    def geometry(self, v: V1Node, state: _State) -> Node | None:
        f = v.fields
        t = v.type
        if t == "Cube":
            size = [float(_floats(f.get(k), default=[2])[0]) for k in ("width", "height", "depth")]
            if self._per_part(state) and len(state.material.get("diffuseColor", [])) > 1:
                return self._cube_faces(size, state)
            return Node("Box", size=size)
        if t == "Sphere":
            return Node("Sphere", radius=float(_floats(f.get("radius"), default=[1])[0]))
        if t == "Cone":
            parts = set(_words(f.get("parts"), ["ALL"]))
            return Node("Cone", bottomRadius=float(_floats(f.get("bottomRadius"), default=[1])[0]),
                        height=float(_floats(f.get("height"), default=[2])[0]),
                        side=bool(parts & {"SIDES", "ALL"}), bottom=bool(parts & {"BOTTOM", "ALL"}))
        if t == "Cylinder":
            parts = set(_words(f.get("parts"), ["ALL"]))
            return Node("Cylinder", radius=float(_floats(f.get("radius"), default=[1])[0]),
                        height=float(_floats(f.get("height"), default=[2])[0]),
                        side=bool(parts & {"SIDES", "ALL"}), top=bool(parts & {"TOP", "ALL"}),
                        bottom=bool(parts & {"BOTTOM", "ALL"}))
        if t == "IndexedFaceSet":
            return self._indexed(v, state, "IndexedFaceSet")
        if t == "IndexedLineSet":
            return self._indexed(v, state, "IndexedLineSet")
        if t == "PointSet":
            start = int(_floats(f.get("startIndex"), default=[0])[0])
            num = int(_floats(f.get("numPoints"), default=[-1])[0])
            pts = state.coords[start:] if num < 0 else state.coords[start:start + num]
            node = Node("PointSet", coord=Node("Coordinate", point=pts))
            colors = state.material.get("diffuseColor") if state.material else None
            if state.material_binding.startswith("PER_VERTEX") and colors is not None and len(colors) >= len(pts):
                node.set("color", Node("Color", color=colors[start:start + len(pts)] if
                                       state.material_binding == "PER_VERTEX" else colors[:len(pts)]))
            return node
        if t == "AsciiText":
            font = state.font
            style = set(font["style"])
            fs = Node("FontStyle", size=font["size"], family=[_FAMILY.get(font["family"], "SERIF")],
                      style="BOLDITALIC" if style >= {"BOLD", "ITALIC"} else
                      ("BOLD" if "BOLD" in style else "ITALIC" if "ITALIC" in style else "PLAIN"),
                      justify=[_JUSTIFY.get(_words(f.get("justification"), ["LEFT"])[0], "BEGIN")],
                      spacing=float(_floats(f.get("spacing"), default=[1])[0]))
            text = Node("Text", string=_words(f.get("string"), [""]), fontStyle=fs)
            width = _floats(f.get("width"), default=[0])
            if np.any(width > 0):
                text.set("length", width)
            return text
        return None

    def _per_part(self, state: _State) -> bool:
        return state.material_binding in ("PER_PART", "PER_PART_INDEXED", "PER_FACE", "PER_FACE_INDEXED")

    def _cube_faces(self, size, state: _State) -> Node:
        """A Cube with one material per face (VRML 1.0 order: front, back, left, right,
        top, bottom) as an IndexedFaceSet with per-face colours."""
        x, y, z = (s / 2 for s in size)
        pts = np.array([[-x, -y, z], [x, -y, z], [x, y, z], [-x, y, z],
                        [-x, -y, -z], [x, -y, -z], [x, y, -z], [-x, y, -z]])
        faces = [[0, 1, 2, 3], [5, 4, 7, 6], [4, 0, 3, 7], [1, 5, 6, 2], [3, 2, 6, 7], [4, 5, 1, 0]]
        colors = state.material["diffuseColor"]
        idx = [i % len(colors) for i in range(6)]
        return Node("IndexedFaceSet", coord=Node("Coordinate", point=pts),
                    coordIndex=[i for face in faces for i in (*face, -1)],
                    color=Node("Color", color=colors), colorPerVertex=False, colorIndex=idx,
                    texCoord=Node("TextureCoordinate", point=[[0, 0], [1, 0], [1, 1], [0, 1]]),
                    texCoordIndex=[0, 1, 2, 3, -1] * 6, solid=True)

    def _indexed(self, v: V1Node, state: _State, type_name: str) -> Node:
        f = v.fields
        ci = _ints(f.get("coordIndex"))
        node = Node(type_name, coord=Node("Coordinate", point=state.coords), coordIndex=ci)
        n_faces = int((ci == -1).sum() + (1 if ci.size and ci[-1] != -1 else 0))
        n_corners = int((ci != -1).sum())
        # colours from the material: PER_FACE / PER_PART in face order, PER_VERTEX in
        # corner order, the *_INDEXED forms through materialIndex
        colors = state.material.get("diffuseColor") if state.material else None
        b = state.material_binding
        mi = _ints(f.get("materialIndex"))
        if colors is not None and len(colors) > 1 and b not in ("DEFAULT", "OVERALL"):
            node.set("color", Node("Color", color=colors))
            per_face = b.startswith(("PER_FACE", "PER_PART"))
            if type_name == "IndexedLineSet" and b.startswith("PER_PART"):
                per_face = True       # a line set's parts are its segments; pyafx colours polylines
            node.set("colorPerVertex", not per_face)
            if b.endswith("_INDEXED") and mi.size and not (mi.size == 1 and mi[0] == -1):
                node.set("colorIndex", mi)
            elif per_face:
                node.set("colorIndex", np.arange(n_faces) % len(colors))
            else:
                k = np.cumsum(ci != -1) - 1
                node.set("colorIndex", np.where(ci == -1, -1, k % len(colors)))
            if n_corners == 0:
                node.set("colorIndex", [])
        # normals: given ones by normalIndex (or in coordinate order), else generated
        ni = _ints(f.get("normalIndex"))
        if len(state.normals) and type_name == "IndexedFaceSet":
            nb = state.normal_binding
            node.set("normal", Node("Normal", vector=state.normals))
            if nb.startswith(("PER_FACE", "PER_PART")):
                node.set("normalPerVertex", False)
                if nb.endswith("_INDEXED") and ni.size and ni[0] != -1:
                    node.set("normalIndex", ni)
                else:
                    node.set("normalIndex", np.arange(n_faces) % len(state.normals))
            elif ni.size and ni[0] != -1:
                node.set("normalIndex", ni)
            elif nb == "PER_VERTEX":
                k = np.cumsum(ci != -1) - 1
                node.set("normalIndex", np.where(ci == -1, -1, k % len(state.normals)))
        ti = _ints(f.get("textureCoordIndex"))
        if len(state.texcoords) and ti.size and ti[0] != -1 and type_name == "IndexedFaceSet":
            node.set("texCoord", Node("TextureCoordinate", point=state.texcoords))
            node.set("texCoordIndex", ti)
        if type_name == "IndexedFaceSet":
            h = state.hints
            node.set("ccw", h["vertexOrdering"] != "CLOCKWISE")
            node.set("solid", h["shapeType"] == "SOLID" and h["vertexOrdering"] != "UNKNOWN_ORDERING")
            node.set("convex", h["faceType"] == "CONVEX")
            node.set("creaseAngle", float(h["creaseAngle"]))
        return node

    # -------------------------------------------------------- cameras, lights
    def camera(self, v: V1Node) -> Node:
        f = v.fields
        vp = Node("Viewpoint", position=_floats(f.get("position"), default=[0, 0, 1]),
                  orientation=_floats(f.get("orientation"), default=[0, 0, 1, 0]),
                  description=v.def_name or "")
        if v.type == "PerspectiveCamera":
            vp.set("fieldOfView", float(_floats(f.get("heightAngle"), default=[0.785398])[0]))
        else:
            # VRML97 has no orthographic view: the perspective one that shows the
            # camera's height at its focal distance
            height = float(_floats(f.get("height"), default=[2])[0])
            focal = float(_floats(f.get("focalDistance"), default=[5])[0])
            vp.set("fieldOfView", float(2 * math.atan(height / 2 / max(focal, 1e-6))))
        return self.name(vp, v)

    def light(self, v: V1Node) -> Node:
        f = v.fields
        node = Node(v.type, on=_bool(f.get("on"), True),
                    intensity=float(np.clip(_floats(f.get("intensity"), default=[1])[0], 0, 1)),
                    color=_floats(f.get("color"), default=[1, 1, 1]))
        if v.type in ("DirectionalLight", "SpotLight"):
            node.set("direction", _floats(f.get("direction"), default=[0, 0, -1]))
        if v.type in ("PointLight", "SpotLight"):
            node.set("location", _floats(f.get("location"), default=[0, 0, 1]))
            node.set("radius", 1e6)             # VRML 1.0 lights reach everything
        if v.type == "SpotLight":
            node.set("cutOffAngle", float(_floats(f.get("cutOffAngle"), default=[0.785398])[0]))
        return self.name(node, v)


def is_vrml1(text: str) -> bool:
    """Does ``text`` start with the VRML 1.0 header?

    >>> is_vrml1("#VRML V1.0 ascii\\n"), is_vrml1("#VRML V2.0 utf8\\n")
    (True, False)
    """
    return bool(HEADER.match(text.lstrip("\ufeff")[:32]))


def loads(text: str, *, format: str | None = None, filename: str | None = None,
          allow_outside: bool = False, **options) -> Scene:
    """A VRML 1.0 file's text → a VRML97 :class:`~pyafx.scene.scene.Scene`.

    Parameters
    ----------
    text : str
        The file, starting with ``#VRML V1.0 ascii``.
    filename : str, optional
        For error locations and relative URLs.

    Examples
    --------
    >>> s = loads('#VRML V1.0 ascii\\nSeparator { Translation { translation 1 0 0 } Sphere { } }')
    >>> t = s.roots[0].children[0]
    >>> t.type_name, t.translation.tolist(), t.children[0].geometry.type_name
    ('Transform', [1.0, 0.0, 0.0], 'Sphere')
    """
    if not is_vrml1(text):
        raise ParseError("not a VRML 1.0 file (no '#VRML V1.0' header)", Location(filename, 1, 1))
    import pyafx.scene.nodes  # noqa: F401  (registers the node tables)

    text = text.lstrip("\ufeff")
    head = len(text.split("\n", 1)[0])
    reader = _Reader(" " * head + text[head:], filename)   # the header is no token; places stay
    scene = Scene(roots=[], format="wrl")
    conv = _Converter(filename, scene.warnings)
    roots: list[Node] = []
    # about five Python frames per nesting level: MAX_NESTING stays within the default limit
    conv.children(reader.nodes(), _State(), roots)
    scene.roots = roots
    return scene


def load(path, *, format: str | None = None, allow_outside: bool = False, **options) -> Scene:
    """Read a VRML 1.0 file (gzip-compressed or not) into a VRML97 Scene."""
    from pyafx.base.io import read_bytes
    from pyafx.formats.scene_text import decode_scene_bytes

    path = Path(path)
    scene = loads(decode_scene_bytes(read_bytes(path), str(path)), filename=str(path),
                  allow_outside=allow_outside, **options)
    scene.path = path
    return scene
