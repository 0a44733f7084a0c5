"""glTF 2.0 (``.gltf`` / ``.glb``) → a Scene of MorphShapes and Shapes (json + numpy only).

glTF morph targets implement ADM1-1 with deltas: a mesh primitive's attribute
is ``A + Σᵢ wᵢ·Dᵢ`` (docs/standard.md), so one mesh primitive becomes one
``MorphShape`` whose targets hold ``B + Dᵢ``.

glTF node → ``Transform`` (TRS; a matrix is decomposed), primitive →
``MorphShape`` (or ``Shape`` without targets) whose targets are absolute
``IndexedFaceSet`` / ``IndexedLineSet`` / ``PointSet`` shapes. POSITION →
Coordinate, NORMAL → Normal (its target deltas too), TEXCOORD_0 →
TextureCoordinate (v flipped: glTF's origin is the image's top left, VRML's its
bottom left), COLOR_0 → Color (alpha dropped). TANGENT, TEXCOORD_1+,
JOINTS/WEIGHTS have no VRML field: read, checked and dropped with a warning.
Sparse accessors, byteStride and normalized integers are supported.
``node.weights`` overrides ``mesh.weights``.

Materials (glTF 2.0 §3.9): ``baseColorFactor`` → ``Material.diffuseColor``;
a ``baseColorTexture`` is multiplied by it, as glTF says, through a one-stage
``MultiTexture`` in MODULATE mode (a plain ``ImageTexture`` would *replace* the
diffuse colour, VRML97 §4.14); with a white factor a plain ``ImageTexture`` is
enough. A primitive without a material gets glTF's default material (white,
lit), not VRML's unlit default. Sampler wrap modes → ``repeatS``/``repeatT``.

Weight animations: the *first* animation's STEP channels become BIFS commands
(exact: same step semantics); every other weight channel becomes a
:class:`~pyafx.scene.timeline.WeightTrack` attached to the scene. Nothing is
returned unless the whole file is valid.

Node and mesh names become DEF names; only the characters the VRML97/BT
grammar forbids in an identifier are replaced (``ルートパート`` stays as it is).
"""

from __future__ import annotations

import base64
import json
import re
import struct
import warnings
from pathlib import Path
from urllib.parse import unquote

import numpy as np

from pyafx.base.errors import AccessError, FormatError, Location, PyafxError
from pyafx.base.geometry import decompose_matrix, axis_angle_from_quaternion
from pyafx.base.io import read_bytes
from pyafx.scene.node import Node
from pyafx.scene.scene import Command, CommandBlock, Scene
from pyafx.scene.timeline import WeightTrack, tracks

_COMPONENT = {5120: np.dtype("<i1"), 5121: np.dtype("<u1"), 5122: np.dtype("<i2"),
              5123: np.dtype("<u2"), 5125: np.dtype("<u4"), 5126: np.dtype("<f4")}
_NCOMP = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}
_NORM_DIV = {5120: 127.0, 5121: 255.0, 5122: 32767.0, 5123: 65535.0}
_MORPH_ATTRS = ("POSITION", "NORMAL", "TEXCOORD_0", "COLOR_0")
_GLB_MAGIC, _CHUNK_JSON, _CHUNK_BIN = 0x46546C67, 0x4E4F534A, 0x004E4942

class _Doc:
    """A parsed glTF document with bounds-checked accessor reading."""

    def __init__(self, doc: dict, buffers: list[bytes], where: str):
        self.doc, self.buffers, self.where = doc, buffers, where
        self._cache: dict[int, np.ndarray] = {}

    def fail(self, path: str, msg: str):
        raise FormatError(msg, Location(self.where), path)

    def item(self, kind: str, i, path: str) -> dict:
        lst = self.doc.get(kind, [])
        if not isinstance(i, int) or not 0 <= i < len(lst):
            self.fail(path, f"refers to {kind}[{i}], but the file has {len(lst)} {kind}")
        return lst[i]

    def _view(self, i: int, path: str) -> tuple[memoryview, dict]:
        bv = self.item("bufferViews", i, path)
        buf_i = bv.get("buffer")
        self.item("buffers", buf_i, f"bufferViews[{i}].buffer")
        data = self.buffers[buf_i]
        off, length = int(bv.get("byteOffset", 0)), int(bv.get("byteLength", -1))
        if off < 0 or length < 0 or off + length > len(data):
            self.fail(f"bufferViews[{i}]", f"bytes {off}..{off + length} run past the end of "
                                           f"buffers[{buf_i}] ({len(data)} bytes)")
        return memoryview(data)[off:off + length], bv

    def _read(self, view_i: int, byte_offset: int, count: int, dtype: np.dtype, ncomp: int,
              path: str, strided: bool = True) -> np.ndarray:
        view, bv = self._view(view_i, path)
        elem = dtype.itemsize * ncomp
        stride = int(bv.get("byteStride", 0) or elem) if strided else elem
        if stride < elem:
            self.fail(f"bufferViews[{view_i}]", f"byteStride {stride} is smaller than the element "
                                                f"size {elem} of {path}")
        end = byte_offset + stride * (count - 1) + elem if count else byte_offset
        if byte_offset < 0 or end > len(view):
            self.fail(path, f"{count} elements of {elem} bytes (stride {stride}) from byte "
                            f"{byte_offset} run past the end of bufferViews[{view_i}] "
                            f"({len(view)} bytes)")
        if count == 0:
            return np.zeros((0, ncomp), dtype)
        raw = np.frombuffer(view, np.uint8, count=end - byte_offset, offset=byte_offset)
        arr = np.lib.stride_tricks.as_strided(raw, (count, elem), (stride, 1))
        return np.ascontiguousarray(arr).view(dtype).reshape(count, ncomp)

    def accessor(self, i: int, path: str) -> np.ndarray:
        """``(count, ncomp)`` float64 values (normalized integers mapped to [0,1] / [-1,1])."""
        if i in self._cache:
            return self._cache[i]
        acc = self.item("accessors", i, path)
        apath = f"accessors[{i}]"
        ct, typ = acc.get("componentType"), acc.get("type")
        if ct not in _COMPONENT or typ not in _NCOMP:
            self.fail(apath, f"componentType {ct!r} / type {typ!r} is not a glTF accessor type")
        dtype, ncomp, count = _COMPONENT[ct], _NCOMP[typ], int(acc.get("count", -1))
        if count < 0:
            self.fail(apath, "has no count")
        if "bufferView" in acc:
            out = self._read(acc["bufferView"], int(acc.get("byteOffset", 0)), count, dtype, ncomp,
                             apath).astype(np.float64)
        else:
            out = np.zeros((count, ncomp), np.float64)
        sp = acc.get("sparse")
        if sp is not None:
            n = int(sp.get("count", 0))
            ind, val = sp.get("indices", {}), sp.get("values", {})
            ict = ind.get("componentType")
            if ict not in (5121, 5123, 5125):
                self.fail(apath + ".sparse.indices", f"componentType {ict!r} must be an unsigned integer")
            idx = self._read(ind.get("bufferView"), int(ind.get("byteOffset", 0)), n, _COMPONENT[ict], 1,
                             apath + ".sparse.indices", strided=False)[:, 0].astype(np.int64)
            vals = self._read(val.get("bufferView"), int(val.get("byteOffset", 0)), n, dtype, ncomp,
                              apath + ".sparse.values", strided=False).astype(np.float64)
            if n and (idx.max() >= count or np.any(np.diff(idx) <= 0)):
                self.fail(apath + ".sparse.indices", f"indices must increase strictly and stay below "
                                                     f"count {count}")
            out[idx] = vals
        if acc.get("normalized") and ct in _NORM_DIV:
            out = np.maximum(out / _NORM_DIV[ct], -1.0)
        self._cache[i] = out
        return out


def _read_buffers(doc: dict, bin_chunk: bytes | None, base_dir: Path, where: str,
                  allow_outside: bool) -> list[bytes]:
    from pyafx.media.images import resolve_url

    out = []
    for i, b in enumerate(doc.get("buffers", [])):
        uri = b.get("uri")
        if uri is None:
            if i != 0 or bin_chunk is None:
                raise FormatError("has no uri and is not a GLB's binary chunk", Location(where), f"buffers[{i}]")
            data = bin_chunk
        elif uri.startswith("data:"):
            m = re.match(r"data:[^,]*?(;base64)?,(.*)$", uri, re.S)
            if not m or not m.group(1):
                raise FormatError("data: URIs must be base64-encoded", Location(where), f"buffers[{i}].uri")
            try:
                data = base64.b64decode(m.group(2), validate=False)
            except ValueError as e:
                raise FormatError(f"bad base64 data ({e})", Location(where), f"buffers[{i}].uri") from None
        else:
            try:
                p = resolve_url(unquote(uri), base_dir, allow_outside=allow_outside)
            except AccessError as e:
                raise AccessError(e.message, Location(where), f"buffers[{i}].uri") from None
            try:
                data = p.read_bytes()
            except OSError as e:
                raise FormatError(f"cannot read {uri!r} ({e.strerror})", Location(where),
                                  f"buffers[{i}].uri") from None
        n = int(b.get("byteLength", -1))
        if n < 0 or len(data) < n:
            raise FormatError(f"declares {n} bytes but holds {len(data)}", Location(where), f"buffers[{i}]")
        out.append(bytes(data[:n]))
    return out


def _parse_container(data: bytes, where: str) -> tuple[dict, bytes | None]:
    if len(data) >= 12 and struct.unpack_from("<I", data)[0] == _GLB_MAGIC:
        magic, version, length = struct.unpack_from("<III", data)
        if version != 2:
            raise FormatError(f"GLB version {version} is not 2", Location(where))
        if length > len(data):
            raise FormatError(f"GLB header says {length} bytes, the file has {len(data)}", Location(where))
        pos, doc, bin_chunk = 12, None, None
        while pos + 8 <= length:
            clen, ctype = struct.unpack_from("<II", data, pos)
            chunk = data[pos + 8:pos + 8 + clen]
            if len(chunk) != clen:
                raise FormatError("a GLB chunk runs past the end of the file", Location(where))
            if ctype == _CHUNK_JSON and doc is None:
                doc = _json(chunk, where)
            elif ctype == _CHUNK_BIN and bin_chunk is None:
                bin_chunk = chunk
            pos += 8 + clen
        if doc is None:
            raise FormatError("GLB file has no JSON chunk", Location(where))
        return doc, bin_chunk
    return _json(data, where), None


def _json(data: bytes, where: str) -> dict:
    try:
        doc = json.loads(data.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as e:
        raise FormatError(f"not glTF JSON ({e})", Location(where)) from None
    except RecursionError:
        raise FormatError("not glTF JSON (nested deeper than Python's JSON reader goes)", Location(where)) from None
    asset = doc.get("asset") if isinstance(doc, dict) else None
    if not isinstance(asset, dict) or not str(asset.get("version", "")).startswith("2"):
        raise FormatError("not a glTF 2.0 file (asset.version must be \"2.0\")", Location(where))
    return doc


# Characters VRML97 (and BT, X3D classic) forbid in an identifier (VRML97 Annex A.1:
# IdFirstChar / IdRestChars): controls and space, " # ' , . [ \ ] { } DEL, and at
# the start also digits, + and -. Everything else — any non-ASCII letter — is allowed.
_ID_FORBIDDEN = re.compile(r"[\x00-\x20\x22\x23\x27\x2c\x2e\x5b\x5c\x5d\x7b\x7d\x7f]")
_ID_FIRST_FORBIDDEN = re.compile(r"[0-9+\-]")
#: Words the parsers read as keywords, never as a DEF name.
_RESERVED = frozenset("""DEF USE ROUTE TO IS PROTO EXTERNPROTO TRUE FALSE NULL eventIn eventOut
    field exposedField inputOnly outputOnly inputOutput initializeOnly AT RT REPLACE INSERT DELETE
    APPEND BY IMPORT EXPORT AS""".split())


def def_name_from(name: str) -> str:
    """A VRML/BT identifier from free text: forbidden characters become ``_``.

    Examples
    --------
    >>> def_name_from("ルートパート"), def_name_from("2 arms.L"), def_name_from("TRUE")
    ('ルートパート', '_2_arms_L', '_TRUE')
    """
    out = _ID_FORBIDDEN.sub("_", name)
    if not out or _ID_FIRST_FORBIDDEN.match(out) or out in _RESERVED:
        out = "_" + out
    return out


class _Names:
    """Unique VRML DEF names from glTF names."""

    def __init__(self):
        self.used: set[str] = set()

    def __call__(self, name: str | None, fallback: str) -> str:
        base = def_name_from(name) if name else fallback
        out, k = base, 1
        while out in self.used:
            k += 1
            out = f"{base}_{k}"
        self.used.add(out)
        return out


class _Importer:
    def __init__(self, d: _Doc, base_dir: Path):
        self.d, self.base_dir = d, base_dir
        self.names = _Names()
        self.warnings: list[str] = []
        self.appearances: dict[tuple, Node | None] = {}
        self.mesh_shapes: dict[tuple, list[Node]] = {}
        self.node_morphs: dict[int, list[Node]] = {}   # glTF node -> its MorphShapes

    # ------------------------------------------------------------ meshes
    def n_targets(self, mi: int) -> int:
        mesh = self.d.item("meshes", mi, "nodes[].mesh")
        counts = {len(p.get("targets", [])) for p in mesh.get("primitives", [])}
        if len(counts) > 1:
            self.d.fail(f"meshes[{mi}].primitives", f"primitives have different numbers of morph targets "
                                                    f"({', '.join(map(str, sorted(counts)))}); glTF requires "
                                                    f"the same count in every primitive")
        return counts.pop() if counts else 0

    def shapes(self, mi: int, weights) -> list[Node]:
        key = (mi, None if weights is None else tuple(weights))
        if key in self.mesh_shapes:
            return self.mesh_shapes[key]
        mesh = self.d.item("meshes", mi, "nodes[].mesh")
        n = self.n_targets(mi)
        w = mesh.get("weights") if weights is None else weights
        wpath = f"meshes[{mi}].weights" if weights is None else "nodes[].weights"
        if w is None:
            w = [0.0] * n
        if len(w) != n:
            self.d.fail(wpath, f"has {len(w)} weight(s) but the mesh has {n} morph target(s)")
        extras = mesh.get("extras") or {}
        tnames = extras.get("targetNames") or []
        prims = mesh.get("primitives", [])
        out = []
        for pi, prim in enumerate(prims):
            out.append(self.primitive(mi, pi, prim, list(map(float, w)), mesh.get("name"),
                                      len(prims), tnames))
        self.mesh_shapes[key] = out
        return out

    def primitive(self, mi, pi, prim, weights, mesh_name, n_prims, tnames) -> Node:
        path = f"meshes[{mi}].primitives[{pi}]"
        attrs = prim.get("attributes", {})
        if "POSITION" not in attrs:
            self.d.fail(path + ".attributes", "has no POSITION")
        pos = self.d.accessor(attrs["POSITION"], path + ".attributes.POSITION")
        nv = len(pos)
        base = {a: self.attribute(a, attrs[a], nv, path + f".attributes.{a}") for a in _MORPH_ATTRS
                if a in attrs}
        more_uv = []                 # TEXCOORD_1, _2 ...: MultiTexture stages (MultiTextureCoordinate)
        k = 1
        while f"TEXCOORD_{k}" in attrs and not prim.get("targets"):
            uv = self.attribute("TEXCOORD_0", attrs[f"TEXCOORD_{k}"], nv, path + f".attributes.TEXCOORD_{k}")
            more_uv.append(uv)
            k += 1
        dropped = [a for a in attrs if a not in _MORPH_ATTRS and a not in {f"TEXCOORD_{j}" for j in range(1, k)}]
        for a in dropped:
            self.d.accessor(attrs[a], path + f".attributes.{a}")  # still checked
        mode = int(prim.get("mode", 4))
        if "indices" in prim:
            idx = self.d.accessor(prim["indices"], path + ".indices")[:, 0].astype(np.int64)
            if idx.size and (idx.min() < 0 or idx.max() >= nv):
                self.d.fail(path + ".indices", f"an index is outside 0..{nv - 1}")
        else:
            idx = np.arange(nv, dtype=np.int64)
        targets = []
        for ti, tgt in enumerate(prim.get("targets", [])):
            deltas = {}
            for a, ai in tgt.items():
                if a in _MORPH_ATTRS and a in base:
                    deltas[a] = self.attribute(a, ai, nv, f"{path}.targets[{ti}].{a}", delta=True)
                elif a in _MORPH_ATTRS:
                    self.d.fail(f"{path}.targets[{ti}].{a}", f"morphs {a}, which the primitive lacks")
                else:
                    self.d.accessor(ai, f"{path}.targets[{ti}].{a}")
                    if a not in dropped:
                        dropped.append(a)
            targets.append(deltas)
        if dropped:
            self.warnings.append(f"{self.d.where}: {path}: {', '.join(sorted(set(dropped)))} "
                                 f"ha{'s' if len(dropped) == 1 else 've'} no MPEG-4/VRML field; dropped")
        appearance = self.appearance(prim.get("material"), mode)
        extras = (prim.get("extras") or {}).get("pyafx") or {}
        app_targets = extras.get("appearanceTargets") or []
        geo_type, index_fields = self.topology(mode, idx, path)
        solid = True
        if prim.get("material") is not None:
            solid = not self.d.item("materials", prim["material"], path + ".material").get("doubleSided", False)
        base_geo = self.geometry(geo_type, index_fields, base, solid, f"{path}.attributes.COLOR_0")
        if more_uv and base_geo.get("texCoord") is not None:
            base_geo.set("texCoord", Node("MultiTextureCoordinate", texCoord=[base_geo.get("texCoord")] + [
                Node("TextureCoordinate", point=uv) for uv in more_uv]))
        base_shape = Node("Shape", appearance=appearance, geometry=base_geo)
        if not targets:
            return base_shape
        name = mesh_name if n_prims == 1 else f"{mesh_name or 'mesh'}_{pi}"
        morph = Node("MorphShape", def_name=self.names(name, f"mesh{mi}" + (f"_{pi}" if n_prims > 1 else "")),
                     morphID=int(extras.get("morphID", 0)), weights=weights)
        tshapes = []
        for ti, deltas in enumerate(targets):
            absolute = {a: base[a] + deltas[a] for a in deltas}
            if "TEXCOORD_0" in absolute:  # v' = 1 - v is affine: the flipped delta is (du, -dv)
                absolute["TEXCOORD_0"] = base["TEXCOORD_0"] + deltas["TEXCOORD_0"] * [1.0, -1.0]
            tname = tnames[ti] if ti < len(tnames) and isinstance(tnames[ti], str) else None
            tgeo = self.geometry(geo_type, index_fields, absolute, solid,
                                 f"{path}.targets[{ti}].COLOR_0 (MorphShape {morph.def_name!r} target "
                                 f"{tname or ti}: base + delta)")
            ts = Node("Shape", def_name=self.names(tname, f"{morph.def_name}_target{ti}") if tname else None,
                      geometry=tgeo)
            at = app_targets[ti] if ti < len(app_targets) else None
            if at:
                ts.set("appearance", self.appearance_from_extras(at, f"{path}.extras.pyafx.appearanceTargets[{ti}]"))
            tshapes.append(ts)
        morph.set("baseShape", base_shape)
        morph.set("targetShapes", tshapes)
        return morph

    def attribute(self, name: str, ai, nv: int, path: str, delta: bool = False) -> np.ndarray:
        a = self.d.accessor(ai, path)
        if len(a) != nv:
            self.d.fail(path, f"has {len(a)} elements, POSITION has {nv}")
        want = {"POSITION": 3, "NORMAL": 3, "TEXCOORD_0": 2}.get(name)
        if name == "COLOR_0":
            if a.shape[1] not in (3, 4):
                self.d.fail(path, "COLOR_0 must be VEC3 or VEC4")
            if a.shape[1] == 4:
                if not delta and np.any(a[:, 3] != 1):
                    self.warnings.append(f"{self.d.where}: {path}: COLOR_0 alpha dropped (VRML Color is RGB)")
                a = a[:, :3]
        elif a.shape[1] != want:
            self.d.fail(path, f"{name} must have {want} components, not {a.shape[1]}")
        if name == "TEXCOORD_0" and not delta:
            a = np.column_stack([a[:, 0], 1.0 - a[:, 1]])
        return a

    def topology(self, mode: int, idx: np.ndarray, path: str):
        n = idx.size
        if mode == 4:
            tri = idx[: n - n % 3].reshape(-1, 3)
        elif mode == 5:
            k = np.arange(max(n - 2, 0))
            tri = np.column_stack([idx[k], idx[k + 1], idx[k + 2]])
            odd = (k % 2) == 1
            tri[odd] = tri[odd][:, [1, 0, 2]]
        elif mode == 6:
            k = np.arange(1, max(n - 1, 1))
            tri = np.column_stack([np.full(k.size, idx[0] if n else 0), idx[k], idx[k + 1]]) if n >= 3 \
                else np.zeros((0, 3), np.int64)
        elif mode in (1, 2, 3):
            if mode == 1:
                seg = idx[: n - n % 2].reshape(-1, 2)
                ci = np.column_stack([seg, -np.ones(len(seg), np.int64)]).ravel()
            else:
                line = np.append(idx, idx[0]) if mode == 3 and n else idx
                ci = np.append(line, -1)
            return "IndexedLineSet", {"coordIndex": ci}
        elif mode == 0:
            return "PointSet", {"_points": idx}
        else:
            self.d.fail(path + ".mode", f"mode {mode} is not a glTF primitive mode (0..6)")
        ci = np.column_stack([tri, -np.ones(len(tri), np.int64)]).ravel()
        return "IndexedFaceSet", {"coordIndex": ci}

    def geometry(self, geo_type: str, index_fields: dict, attrs: dict, solid: bool,
                 where: str = "") -> Node:
        """One primitive's geometry node (``where``: the primitive or morph target, for warnings)."""
        pick = index_fields.get("_points")
        take = (lambda a: a[pick]) if pick is not None else (lambda a: a)
        g = Node(geo_type)
        if "POSITION" in attrs:
            g.set("coord", Node("Coordinate", point=take(attrs["POSITION"])))
        if "COLOR_0" in attrs:
            colors = take(attrs["COLOR_0"])
            # VRML / X3D / BT colours hold 0..1: a morph target's base + delta may leave that
            clipped = np.clip(colors, 0, 1)
            excess = float(np.max(np.abs(colors - clipped))) if colors.size else 0.0
            if excess > 0:
                self.warnings.append(f"{self.d.where}: {where or 'COLOR_0'}: colours leave [0, 1] "
                                     f"(VRML Color holds 0..1) and are clamped, by up to {excess:.6g}")
            g.set("color", Node("Color", color=clipped))
        if geo_type == "IndexedFaceSet":
            if "NORMAL" in attrs:
                g.set("normal", Node("Normal", vector=attrs["NORMAL"]))
            if "TEXCOORD_0" in attrs:
                g.set("texCoord", Node("TextureCoordinate", point=attrs["TEXCOORD_0"]))
            if not solid:
                g.set("solid", False)
        for k, v in index_fields.items():
            if not k.startswith("_"):
                g.values[k] = _shared_int32(v)
        return g

    def appearance(self, mat_i, mode: int = 4) -> Node | None:
        """The Appearance of a primitive's material (glTF 2.0 §3.9).

        Triangles without a material get glTF's default material (white, lit,
        §3.9.6), which VRML spells ``Material { diffuseColor 1 1 1 }``: VRML's
        default for a Shape with no appearance is *unlit*. Points and lines are
        unlit in both (VRML97 §6.24, §6.36), drawn in ``emissiveColor``, so the
        base colour goes there.
        """
        lines_or_points = mode in (0, 1, 2, 3)
        key = (mat_i, lines_or_points)
        if key in self.appearances:
            return self.appearances[key]
        if mat_i is None:
            app = None if lines_or_points else \
                Node("Appearance", material=Node("Material", diffuseColor=[1.0, 1.0, 1.0], shininess=0.0))
            self.appearances[key] = app
            return app
        m = self.d.item("materials", mat_i, "material")
        px = (m.get("extras") or {}).get("pyafx")
        if px:
            # written by pyafx: the exact VRML values (gltf_write_look.py)
            app = self.appearance_from_extras(px, f"materials[{mat_i}].extras.pyafx")
            if px.get("alphaMode") in ("OPAQUE", "MASK", "BLEND"):
                app.set("alphaMode", px["alphaMode"])
                if "alphaCutoff" in px:
                    app.set("alphaCutoff", float(px["alphaCutoff"]))
            tex = m.get("pbrMetallicRoughness", {}).get("baseColorTexture")
            texture = self.texture(tex.get("index")) if tex is not None else None
            look = px.get("texture") or {}
            if look.get("mode") == "multi" and isinstance(look.get("multi"), dict):
                app.set("texture", self.multi_texture(look["multi"], app, f"materials[{mat_i}].extras.pyafx"))
                texture = None
            if texture is not None:
                if look.get("mode") == "modulate" and app.get("material") is not None:
                    # the source multiplied (X3D): MultiTexture MODULATE does in VRML
                    texture = Node("MultiTexture", texture=[texture], mode=[0],
                                   transparent=_has_alpha(texture))
                app.set("texture", texture)
        else:
            pbr = m.get("pbrMetallicRoughness", {})
            bc = np.clip(np.asarray(pbr.get("baseColorFactor", [1, 1, 1, 1]), np.float64), 0, 1)
            alpha_mode = m.get("alphaMode", "OPAQUE")
            mat = Node("Material", diffuseColor=bc[:3],
                       transparency=float(1 - bc[3]) if alpha_mode == "BLEND" else 0.0,
                       emissiveColor=np.clip(m.get("emissiveFactor", [0, 0, 0]), 0, 1),
                       shininess=float(np.clip(1 - pbr.get("roughnessFactor", 1.0), 0, 1)))
            if lines_or_points:
                mat.set("emissiveColor", np.clip(mat.get("emissiveColor") + bc[:3], 0, 1))
            app = Node("Appearance", material=mat)
            if alpha_mode == "MASK":
                app.set("alphaMode", "MASK")
                app.set("alphaCutoff", float(np.clip(m.get("alphaCutoff", 0.5), 0, 1)))
            tex = pbr.get("baseColorTexture")
            texture = self.texture(tex.get("index")) if tex is not None else None
            if texture is not None:
                if tex.get("texCoord", 0) != 0:
                    self.warnings.append(f"{self.d.where}: materials[{mat_i}]: baseColorTexture uses "
                                         f"TEXCOORD_{tex.get('texCoord')}, which is not imported; "
                                         f"TEXCOORD_0 is used")
                if np.any(bc[:3] != 1):
                    # glTF: base colour = factor × texture. A single VRML texture replaces
                    # the diffuse colour; MultiTexture's MODULATE multiplies the lit
                    # material colour by it (X3D 19.4.3), which is the product.
                    texture = Node("MultiTexture", texture=[texture], mode=[0])
                app.set("texture", texture)
                if (tex.get("extensions") or {}).get("KHR_texture_transform") is not None:
                    self.warnings.append(f"{self.d.where}: materials[{mat_i}]: KHR_texture_transform is "
                                         f"not imported (the texture is drawn untransformed)")
            if "KHR_materials_unlit" in (m.get("extensions") or {}) and not lines_or_points:
                # unlit: the base colour as is, which VRML draws as a black, emissive material
                # (or, white and textured, as no material at all)
                if texture is not None and np.all(bc[:3] == 1):
                    app.set("material", None)
                    app.set("texture", texture.get("texture")[0] if texture.type_name == "MultiTexture"
                            else texture)
                else:
                    mat.set("diffuseColor", [0.0, 0.0, 0.0])
                    mat.set("ambientIntensity", 0.0)
                    mat.set("shininess", 0.0)
                    mat.set("emissiveColor", bc[:3])
        self.appearances[key] = app
        return app

    def texture(self, ti) -> Node | None:
        """An ImageTexture for ``textures[ti]`` (its sampler's wrap modes as repeatS/T)."""
        t = self.d.item("textures", ti, "baseColorTexture.index")
        src = t.get("source")
        if src is None:
            return None
        img = self.d.item("images", src, f"textures[{ti}].source")
        uri = img.get("uri")
        if uri and not uri.startswith("data:"):
            node = Node("ImageTexture", url=[unquote(uri)])
        else:
            node = Node("PixelTexture", image=self.embedded_image(img, f"images[{src}]"))
        if t.get("sampler") is not None:
            smp = self.d.item("samplers", t["sampler"], f"textures[{ti}].sampler")
            # 33071 CLAMP_TO_EDGE; REPEAT (the default) and MIRRORED_REPEAT both repeat
            node.set("repeatS", smp.get("wrapS", 10497) != 33071)
            node.set("repeatT", smp.get("wrapT", 10497) != 33071)
        return node

    def multi_texture(self, multi: dict, app: Node, path: str) -> Node:
        """The MultiTexture a pyafx-written material keeps in its extras (every stage)."""
        # a stage the source could not read stays an (empty) stage: it still counts in the modes
        stages = [(self.texture(ti) if isinstance(ti, int) else None) or Node("ImageTexture")
                  for ti in multi.get("textures", [])]
        mt = Node("MultiTexture", texture=stages, transparent=bool(multi.get("transparent", False)))
        keys = ("mode", "source", "function", "color", "alpha", "cameraVector")
        self.set_extras(mt, {k: multi[k] for k in keys if k in multi}, path + ".multi")
        per = multi.get("transforms") or []
        if isinstance(per, list) and per:
            app.set("textureTransform", Node("MultiTextureTransform", textureTransform=[
                self.set_extras(Node("TextureTransform"), t or {}, f"{path}.multi.transforms[{i}]")
                for i, t in enumerate(per)]))
        return mt

    def embedded_image(self, img: dict, path: str) -> np.ndarray:
        """The pixels (VRML order) of an image held in a buffer view or a ``data:`` URI."""
        from pyafx.media.images import DEFAULT_MAX_PIXELS, decode_image_bytes

        if img.get("bufferView") is not None:
            view, _ = self.d._view(img["bufferView"], path + ".bufferView")
            data = bytes(view)
        else:
            m = re.match(r"data:[^,]*?(;base64)?,(.*)$", img.get("uri") or "", re.S)
            if not m or not m.group(1):
                self.d.fail(path + ".uri", "data: URIs must be base64-encoded")
            try:
                data = base64.b64decode(m.group(2), validate=False)
            except ValueError as e:
                self.d.fail(path + ".uri", f"bad base64 data ({e})")
        try:
            return decode_image_bytes(data, max_pixels=DEFAULT_MAX_PIXELS)
        except PyafxError as e:
            self.d.fail(path, e.message)

    def appearance_from_extras(self, px, path: str) -> Node:
        app = Node("Appearance")
        if not isinstance(px, dict):
            self.warnings.append(f"{self.d.where}: {path}: not an object; ignored")
            return app
        for ntype, field_name in (("Material", "material"), ("Material2D", "material"),
                                  ("TextureTransform", "textureTransform")):
            vals = px.get(ntype)
            if vals:
                app.set(field_name, self.set_extras(Node(ntype), vals, f"{path}.{ntype}"))
        return app

    def set_extras(self, node: Node, vals, path: str, skip: tuple[str, ...] = ()) -> Node:
        """Set the fields a pyafx-written file keeps in ``extras.pyafx`` (the exact VRML
        values). A name the node has not, or a value its field cannot hold, keeps the
        field's default with a warning: extras may come from anywhere."""
        if not isinstance(vals, dict):
            self.warnings.append(f"{self.d.where}: {path}: not an object; ignored")
            return node
        for k, v in vals.items():
            if k in skip:
                continue
            if k not in node.decl.fields:
                self.warnings.append(f"{self.d.where}: {path}: {node.decl.name} has no field {k!r}; ignored")
                continue
            try:
                node.set(k, v)
            except (ValueError, TypeError, OverflowError, PyafxError) as e:
                self.warnings.append(f"{self.d.where}: {path}.{k}: {node.decl.name}.{k} cannot hold {v!r} "
                                     f"({e}); default kept")
        return node

    # ------------------------------------------------------------- nodes
    def node(self, ni: int, stack: tuple) -> list[Node]:
        if ni in stack:
            self.d.fail(f"nodes[{ni}]", "is its own ancestor (node hierarchies must be trees)")
        n = self.d.item("nodes", ni, "children")
        kids: list[Node] = []
        for ci in n.get("children", []):
            kids.extend(self.node(ci, stack + (ni,)))
        if "mesh" in n:
            w = n.get("weights")
            if w is not None and len(w) != self.n_targets(n["mesh"]):
                self.d.fail(f"nodes[{ni}].weights", f"has {len(w)} weight(s) but meshes[{n['mesh']}] has "
                                                    f"{self.n_targets(n['mesh'])} morph target(s)")
            shapes = self.shapes(n["mesh"], w)
            self.node_morphs[ni] = [s for s in shapes if s.decl.name == "MorphShape"]
            kids = shapes + kids
        if "camera" in n:
            vp = self.viewpoint(n["camera"], f"nodes[{ni}].camera")
            if vp is not None:
                kids = [vp] + kids
        light = ((n.get("extensions") or {}).get("KHR_lights_punctual") or {}).get("light")
        hoisted = []
        if light is not None:
            # placed by the node's own TRS and put beside it: a VRML DirectionalLight
            # lights only its parent group (VRML97 §6.15), a glTF light the whole scene
            hoisted = [self.light(light, f"nodes[{ni}].extensions.KHR_lights_punctual.light", _local_matrix(n))]
        if "skin" in n:
            self.warnings.append(f"{self.d.where}: nodes[{ni}].skin is not imported")
        plain = not any(k in n for k in ("matrix", "translation", "rotation", "scale", "children"))
        if (plain and not n.get("name")) or (hoisted and not kids):
            return hoisted + kids
        t = Node("Transform", def_name=self.names(n.get("name"), f"node{ni}") if n.get("name") else None)
        if "matrix" in n:
            # column-major, and a T·R·S product by the spec (glTF 2.0 §3.5.3)
            trs = decompose_matrix(np.asarray(n["matrix"], np.float64).reshape(4, 4).T)
            for fname, v in zip(("translation", "rotation", "scale"), trs):
                t.set(fname, v)
        for k, fname in (("translation", "translation"), ("scale", "scale")):
            if k in n:
                t.set(fname, n[k])
        if "rotation" in n:
            t.set("rotation", axis_angle_from_quaternion(n["rotation"]))
        t.set("children", kids)
        return hoisted + [t]

    def viewpoint(self, ci, path: str) -> Node | None:
        """A perspective camera → a Viewpoint at the node's origin looking down −Z."""
        cam = self.d.item("cameras", ci, path)
        if cam.get("type") != "perspective":
            self.warnings.append(f"{self.d.where}: cameras[{ci}]: {cam.get('type')} cameras are not imported")
            return None
        px = (cam.get("extras") or {}).get("pyafx") or {}
        vp = Node("Viewpoint", position=[0.0, 0.0, 0.0], fieldOfView=float((cam.get("perspective") or {}).get("yfov", 0.785398)))
        if cam.get("name"):
            vp.set("description", str(cam["name"]))
        self.set_extras(vp, {k: v for k, v in px.items() if k in vp.decl.fields} if isinstance(px, dict) else px,
                        f"cameras[{ci}].extras.pyafx")
        return vp

    def light(self, li, path: str, m: np.ndarray) -> Node:
        """A ``KHR_lights_punctual`` light → a VRML light at the node's origin, aimed down its −Z
        (``m``: the node's local matrix)."""
        lights = ((self.d.doc.get("extensions") or {}).get("KHR_lights_punctual") or {}).get("lights", [])
        if not isinstance(li, int) or not 0 <= li < len(lights):
            self.d.fail(path, f"refers to light {li}, but the file has {len(lights)}")
        lt = lights[li]
        kind = {"directional": "DirectionalLight", "point": "PointLight", "spot": "SpotLight"}.get(lt.get("type"))
        if kind is None:
            self.d.fail(f"extensions.KHR_lights_punctual.lights[{li}].type", f"{lt.get('type')!r} is not "
                        f"directional, point or spot")
        node = Node(kind, def_name=self.names(lt["name"], f"light{li}") if lt.get("name") else None,
                    color=np.clip(lt.get("color", [1, 1, 1]), 0, 1),
                    intensity=float(np.clip(lt.get("intensity", 1.0), 0, 1)))
        if kind != "PointLight":
            d = m[:3, :3] @ [0.0, 0.0, -1.0]
            node.set("direction", d / max(float(np.linalg.norm(d)), 1e-30))
        if kind != "DirectionalLight":
            node.set("location", m[:3, 3])
            if "range" in lt:
                node.set("radius", float(lt["range"]))
        if kind == "SpotLight":
            spot = lt.get("spot") or {}
            node.set("cutOffAngle", float(spot.get("outerConeAngle", np.pi / 4)))
            node.set("beamWidth", float(spot.get("innerConeAngle", 0.0)))
        px = (lt.get("extras") or {}).get("pyafx") or {}
        self.set_extras(node, {k: v for k, v in px.items() if k in node.decl.fields} if isinstance(px, dict) else px,
                        f"{path}.extras.pyafx", skip=("location", "direction"))
        return node

    def environment(self, px: dict) -> list[Node]:
        """The Background, Fog and NavigationInfo a pyafx-written scene keeps in its extras."""
        out = []
        for kind in ("NavigationInfo", "Background", "Fog"):
            vals = px.get(kind)
            if isinstance(vals, dict):
                node = Node(kind)
                self.set_extras(node, {k: v for k, v in vals.items() if k in node.decl.fields},
                                f"scenes.extras.pyafx.{kind}")
                out.append(node)
        return out

    def animations(self, scene: Scene) -> None:
        blocks: dict[float, list[Command]] = {}
        for ai, anim in enumerate(self.d.doc.get("animations", [])):
            aname = anim.get("name") or f"animation{ai}"
            samplers = anim.get("samplers", [])
            for ci, ch in enumerate(anim.get("channels", [])):
                path = f"animations[{ai}].channels[{ci}]"
                tgt = ch.get("target", {})
                if tgt.get("path") != "weights":
                    self.warnings.append(f"{self.d.where}: {path}: {tgt.get('path')} animation is not "
                                         f"imported (only weights)")
                    continue
                ni = tgt.get("node")
                self.d.item("nodes", ni, path + ".target.node")
                morphs = self.node_morphs.get(ni)
                node = self.d.doc["nodes"][ni]
                if "mesh" not in node or not self.n_targets(node["mesh"]):
                    self.d.fail(path, f"animates the weights of nodes[{ni}], which has no morph targets")
                if morphs is None:
                    continue  # node not in the displayed scene
                s = samplers[ch.get("sampler")] if isinstance(ch.get("sampler"), int) and \
                    0 <= ch["sampler"] < len(samplers) else self.d.fail(path + ".sampler", "no such sampler")
                times = self.d.accessor(s.get("input"), path + ".sampler.input")[:, 0]
                vals = self.d.accessor(s.get("output"), path + ".sampler.output")[:, 0]
                interp = s.get("interpolation", "LINEAR").lower()
                n = self.n_targets(node["mesh"])
                per = 3 if interp == "cubicspline" else 1
                if vals.size != times.size * n * per:
                    self.d.fail(path + ".sampler.output", f"has {vals.size} values; {times.size} keys × {n} "
                                                          f"weights{' × 3' if per == 3 else ''} = "
                                                          f"{times.size * n * per} expected")
                try:
                    track = WeightTrack(times, vals.reshape(times.size * per, n), interp)
                except PyafxError as e:
                    self.d.fail(path + ".sampler", e.message)
                for m in morphs:
                    if ai == 0 and interp == "step":
                        prev = m.get("weights").astype(np.float64)
                        for k, (t_s, v) in enumerate(zip(track.times_s, track.values)):
                            # glTF holds the first key's value before it: that is AT 0.
                            t_ms = 0.0 if k == 0 else round(max(float(t_s), 0.0) * 1000.0, 3)
                            if not np.array_equal(v.astype(np.float32), prev.astype(np.float32)):
                                blocks.setdefault(t_ms, []).append(
                                    Command("replace_field", m, "weights", None, v.astype(np.float32)))
                            prev = v
                    else:
                        tracks(scene).append(_binding(m, track, aname))
        scene.commands = [CommandBlock(t, cmds) for t, cmds in sorted(blocks.items())]


def _local_matrix(n: dict) -> np.ndarray:
    """A glTF node's local matrix (``matrix`` or T·R·S, glTF 2.0 §3.5.3)."""
    from pyafx.base.geometry import transform_matrix

    if "matrix" in n:
        return np.asarray(n["matrix"], np.float64).reshape(4, 4).T
    return transform_matrix(n.get("translation", (0, 0, 0)),
                            axis_angle_from_quaternion(n.get("rotation", (0, 0, 0, 1))), n.get("scale", (1, 1, 1)))


def _has_alpha(texture: Node) -> bool:
    img = texture.get("image") if texture.type_name == "PixelTexture" else None
    return bool(img is not None and img.ndim == 3 and img.shape[2] in (2, 4) and img[..., -1].min() < 255)


def _binding(m, track, name):
    from pyafx.scene.timeline import TrackBinding

    return TrackBinding(m, track, name)


_INT32_CACHE: dict = {}


def _shared_int32(v: np.ndarray) -> np.ndarray:
    """One int32 array object per index list content, so targets share the base's coordIndex."""
    a = np.ascontiguousarray(v, np.int32)
    key = (a.size, hash(a.tobytes()))
    hit = _INT32_CACHE.get(key)
    if hit is not None and np.array_equal(hit, a):
        return hit
    _INT32_CACHE.clear() if len(_INT32_CACHE) > 64 else None
    _INT32_CACHE[key] = a
    return a


def loads(data: bytes, *, format: str | None = None, filename: str | None = None,
          base_dir: Path | str | None = None, allow_outside: bool = False, **options) -> Scene:
    """Parse glTF / GLB bytes into a Scene (see the module notes for the mapping).

    Examples
    --------
    >>> import json, base64, struct
    >>> pts = struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0) + struct.pack("<9f", 0, 0, 1, 0, 0, 1, 0, 0, 1)
    >>> doc = {"asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
    ...   "meshes": [{"name": "M", "weights": [0.5], "primitives": [{"attributes": {"POSITION": 0},
    ...                                                "targets": [{"POSITION": 1}]}]}],
    ...   "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
    ...                  "min": [0, 0, 0], "max": [1, 1, 0]},
    ...                 {"bufferView": 0, "byteOffset": 36, "componentType": 5126, "count": 3,
    ...                  "type": "VEC3", "min": [0, 0, 1], "max": [0, 0, 1]}],
    ...   "bufferViews": [{"buffer": 0, "byteLength": 72}],
    ...   "buffers": [{"byteLength": 72, "uri": "data:application/octet-stream;base64,"
    ...                + base64.b64encode(pts).decode()}]}
    >>> s = loads(json.dumps(doc).encode())
    >>> s.find("M").targetShapes[0].geometry.coord.point[:, 2].tolist()
    [1.0, 1.0, 1.0]
    """
    where = filename or "<glTF>"
    doc, bin_chunk = _parse_container(data, where)
    base = Path(base_dir) if base_dir is not None else (Path(filename).parent if filename else Path.cwd())
    try:
        return _import(doc, bin_chunk, where, base, filename, allow_outside)
    except (TypeError, AttributeError, KeyError, IndexError, ValueError) as e:
        # the importer reads the document as the glTF schema types it; a property of another
        # JSON type (a string where an object belongs) ends here, named by file and cause
        raise FormatError(f"malformed glTF: a property holds a value of a JSON type the glTF 2.0 "
                          f"schema does not allow ({type(e).__name__}: {e})", Location(where)) from None


def _import(doc: dict, bin_chunk, where: str, base: Path, filename, allow_outside: bool) -> Scene:
    for ext in doc.get("extensionsRequired", []):
        raise FormatError(f"requires the extension {ext}, which pyafx does not support", Location(where),
                          "extensionsRequired")
    buffers = _read_buffers(doc, bin_chunk, base, where, allow_outside)
    imp = _Importer(_Doc(doc, buffers, where), base)
    scenes = doc.get("scenes")
    if scenes:
        si = doc.get("scene", 0)
        root_ids = imp.d.item("scenes", si, "scene").get("nodes", [])
    else:
        kids = {c for n in doc.get("nodes", []) for c in n.get("children", [])}
        root_ids = [i for i in range(len(doc.get("nodes", []))) if i not in kids]
    roots: list[Node] = []
    if scenes:
        roots.extend(imp.environment(((scenes[si].get("extras") or {}).get("pyafx")) or {}))
    for ni in root_ids:
        roots.extend(imp.node(ni, ()))
    for mi in range(len(doc.get("meshes", []))):
        imp.n_targets(mi)  # every mesh checked, even unused ones
    scene = Scene(roots=roots, format="gltf", path=Path(filename) if filename else None)
    scene.weight_tracks = []
    imp.animations(scene)
    scene.warnings.extend(imp.warnings)
    for w in imp.warnings:
        warnings.warn(w, stacklevel=3)
    return scene


def load(path: Path | str, *, format: str | None = None, allow_outside: bool = False, **options) -> Scene:
    """Read a ``.gltf`` or ``.glb`` file into a Scene of MorphShapes and Shapes.

    Examples
    --------
    >>> import pyafx, pyafx.examples, tempfile, os
    >>> out = os.path.join(tempfile.mkdtemp(), "face.glb")
    >>> pyafx.dump(pyafx.load(pyafx.examples.EXAMPLES_DIR / "morph_anim.bt"), out)
    >>> s = load(out)
    >>> sorted({n.decl.name for n in s.nodes()} & {"MorphShape", "IndexedFaceSet"})
    ['IndexedFaceSet', 'MorphShape']
    """
    path = Path(path)
    data = read_bytes(path)
    return loads(data, filename=str(path), allow_outside=allow_outside)


__all__ = ["load", "loads", "def_name_from"]
