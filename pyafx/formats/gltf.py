"""glTF 2.0 (``.gltf`` / ``.glb``) ↔ scenes with MorphShapes — json + numpy only.

glTF morph targets implement ADM1-1 with deltas: a mesh primitive's attribute
is ``A + Σᵢ wᵢ·Dᵢ`` (SPEC.md §1), so a MorphShape maps onto one mesh primitive
whose targets hold ``Tᵢ − B``.

Import (:func:`load_gltf`)
    glTF node → ``Transform`` (TRS; a matrix is decomposed), primitive →
    ``MorphShape`` (or ``Shape`` without targets) whose targets are absolute
    ``IndexedFaceSet`` / ``IndexedLineSet`` / ``PointSet`` shapes. POSITION →
    Coordinate, NORMAL → Normal, TEXCOORD_0 → TextureCoordinate (v flipped:
    glTF's origin is the image's top left, VRML's its bottom left), COLOR_0 →
    Color (alpha dropped). TANGENT, TEXCOORD_1+, JOINTS/WEIGHTS have no VRML
    field: read, checked and dropped with a warning. Sparse accessors,
    byteStride and normalized integers are supported. ``node.weights``
    overrides ``mesh.weights``. Weight animations: the *first* animation's
    STEP channels become BIFS commands (exact: same step semantics); every
    other weight channel becomes a :class:`~pyafx.scene.timeline.WeightTrack`
    attached to the scene. Nothing is returned unless the whole file is valid.
Export (:func:`dump_gltf`)
    Transform/Group → nodes, Shape → mesh, MorphShape → mesh with targets
    (sparse accessors when fewer than a third of the vertices move), BIFS
    weight commands → a STEP ``weights`` animation, weight tracks →
    animations with their interpolation. Target names (DEF names) go to
    ``mesh.extras.targetNames``; morphID and appearance morphs (Material,
    TextureTransform values of each target) to ``primitive.extras.pyafx``.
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

from ..errors import FormatError, Location, PyafxError
from ..io import atomic_write, read_bytes
from ..scene.node import Node, walk
from ..scene.scene import Command, CommandBlock, Scene
from ..scene.timeline import WeightTrack, tracks

_COMPONENT = {5120: np.dtype("<i1"), 5121: np.dtype("<u1"), 5122: np.dtype("<i2"),
              5123: np.dtype("<u2"), 5125: np.dtype("<u4"), 5126: np.dtype("<f4")}
_NCOMP = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}
_NORM_DIV = {5120: 127.0, 5121: 255.0, 5122: 32767.0, 5123: 65535.0}
_MORPH_ATTRS = ("POSITION", "NORMAL", "TEXCOORD_0", "COLOR_0")
_GLB_MAGIC, _CHUNK_JSON, _CHUNK_BIN = 0x46546C67, 0x4E4F534A, 0x004E4942


# ================================================================== reading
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
    from .images import resolve_url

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
            p = resolve_url(unquote(uri), base_dir, allow_outside=allow_outside)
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
    if not isinstance(doc, dict) or not str(doc.get("asset", {}).get("version", "")).startswith("2"):
        raise FormatError("not a glTF 2.0 file (asset.version must be \"2.0\")", Location(where))
    return doc


class _Names:
    """Unique VRML DEF names from glTF names."""

    def __init__(self):
        self.used: set[str] = set()

    def __call__(self, name: str | None, fallback: str) -> str:
        base = re.sub(r"[^A-Za-z0-9_]", "_", name or "") or fallback
        if base[0].isdigit():
            base = "_" + base
        out, k = base, 1
        while out in self.used:
            k += 1
            out = f"{base}_{k}"
        self.used.add(out)
        return out


def _axis_angle_from_quat(q) -> list[float]:
    x, y, z, w = (float(v) for v in q)
    n = np.sqrt(x * x + y * y + z * z + w * w) or 1.0
    x, y, z, w = x / n, y / n, z / n, w / n
    s = np.sqrt(max(1.0 - w * w, 0.0))
    if s < 1e-12:
        return [0.0, 0.0, 1.0, 0.0]
    return [x / s, y / s, z / s, 2.0 * float(np.arccos(np.clip(w, -1, 1)))]


def _quat_from_axis_angle(r) -> list[float]:
    ax = np.asarray(r[:3], np.float64)
    n = np.linalg.norm(ax)
    if n < 1e-12 or r[3] == 0:
        return [0.0, 0.0, 0.0, 1.0]
    ax = ax / n * np.sin(r[3] / 2)
    return [float(ax[0]), float(ax[1]), float(ax[2]), float(np.cos(r[3] / 2))]


class _Importer:
    def __init__(self, d: _Doc, base_dir: Path):
        self.d, self.base_dir = d, base_dir
        self.names = _Names()
        self.warnings: list[str] = []
        self.appearances: dict[int, Node] = {}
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
        dropped = [a for a in attrs if a not in _MORPH_ATTRS]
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
        appearance = self.appearance(prim.get("material"))
        extras = (prim.get("extras") or {}).get("pyafx") or {}
        app_targets = extras.get("appearanceTargets") or []
        geo_type, index_fields = self.topology(mode, idx, path)
        solid = True
        if prim.get("material") is not None:
            solid = not self.d.item("materials", prim["material"], path + ".material").get("doubleSided", False)
        base_geo = self.geometry(geo_type, index_fields, base, solid)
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
            tgeo = self.geometry(geo_type, index_fields, absolute, solid)
            tname = tnames[ti] if ti < len(tnames) and isinstance(tnames[ti], str) else None
            ts = Node("Shape", def_name=self.names(tname, f"{morph.def_name}_target{ti}") if tname else None,
                      geometry=tgeo)
            at = app_targets[ti] if ti < len(app_targets) else None
            if at:
                ts.set("appearance", self.appearance_from_extras(at))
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

    def geometry(self, geo_type: str, index_fields: dict, attrs: dict, solid: bool) -> Node:
        pick = index_fields.get("_points")
        take = (lambda a: a[pick]) if pick is not None else (lambda a: a)
        g = Node(geo_type)
        if "POSITION" in attrs:
            g.set("coord", Node("Coordinate", point=take(attrs["POSITION"])))
        if "COLOR_0" in attrs:
            g.set("color", Node("Color", color=np.clip(take(attrs["COLOR_0"]), 0, 1)))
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

    def appearance(self, mat_i) -> Node | None:
        if mat_i is None:
            return None
        if mat_i in self.appearances:
            return self.appearances[mat_i]
        m = self.d.item("materials", mat_i, "material")
        px = (m.get("extras") or {}).get("pyafx")
        if px:
            app = self.appearance_from_extras(px)
        else:
            pbr = m.get("pbrMetallicRoughness", {})
            bc = list(pbr.get("baseColorFactor", [1, 1, 1, 1]))
            mat = Node("Material", diffuseColor=np.clip(bc[:3], 0, 1),
                       transparency=float(np.clip(1 - bc[3], 0, 1)) if m.get("alphaMode") == "BLEND" else 0.0,
                       emissiveColor=np.clip(m.get("emissiveFactor", [0, 0, 0]), 0, 1),
                       shininess=float(np.clip(1 - pbr.get("roughnessFactor", 1.0), 0, 1)))
            app = Node("Appearance", material=mat)
            tex = pbr.get("baseColorTexture")
            if tex is not None:
                url = self.texture_url(tex.get("index"))
                if url:
                    app.set("texture", Node("ImageTexture", url=[url]))
        self.appearances[mat_i] = app
        return app

    def texture_url(self, ti) -> str | None:
        t = self.d.item("textures", ti, "baseColorTexture.index")
        src = t.get("source")
        if src is None:
            return None
        img = self.d.item("images", src, f"textures[{ti}].source")
        uri = img.get("uri")
        if not uri or uri.startswith("data:"):
            self.warnings.append(f"{self.d.where}: images[{src}]: embedded images are not imported")
            return None
        return unquote(uri)

    @staticmethod
    def appearance_from_extras(px: dict) -> Node:
        app = Node("Appearance")
        for ntype, field_name in (("Material", "material"), ("TextureTransform", "textureTransform")):
            vals = px.get(ntype)
            if vals:
                app.set(field_name, Node(ntype, **vals))
        return app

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
        for k in ("camera", "skin"):
            if k in n:
                self.warnings.append(f"{self.d.where}: nodes[{ni}].{k} is not imported")
        plain = not any(k in n for k in ("matrix", "translation", "rotation", "scale", "children"))
        if plain and not n.get("name"):
            return kids
        t = Node("Transform", def_name=self.names(n.get("name"), f"node{ni}") if n.get("name") else None)
        if "matrix" in n:
            M = np.asarray(n["matrix"], np.float64).reshape(4, 4).T  # column-major
            s = np.linalg.norm(M[:3, :3], axis=0)
            if np.linalg.det(M[:3, :3]) < 0:
                s[0] = -s[0]
            from ..geometry import rotation_from_matrix

            t.set("translation", M[:3, 3])
            t.set("rotation", rotation_from_matrix(M[:3, :3] / np.where(s == 0, 1, s)))
            t.set("scale", np.where(s == 0, 1e-30, s))
        for k, fname in (("translation", "translation"), ("scale", "scale")):
            if k in n:
                t.set(fname, n[k])
        if "rotation" in n:
            t.set("rotation", _axis_angle_from_quat(n["rotation"]))
        t.set("children", kids)
        return [t]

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


def _binding(m, track, name):
    from ..scene.timeline import TrackBinding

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


def loads_gltf(data: bytes, *, filename: str | None = None, base_dir: Path | str | None = None,
               allow_outside: bool = False) -> Scene:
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
    >>> s = loads_gltf(json.dumps(doc).encode())
    >>> s.find("M").targetShapes[0].geometry.coord.point[:, 2].tolist()
    [1.0, 1.0, 1.0]
    """
    where = filename or "<glTF>"
    doc, bin_chunk = _parse_container(data, where)
    base = Path(base_dir) if base_dir is not None else (Path(filename).parent if filename else Path.cwd())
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


def load_gltf(path: Path | str, *, allow_outside: bool = False, **options) -> Scene:
    """Read a ``.gltf`` or ``.glb`` file into a Scene of MorphShapes and Shapes.

    Examples
    --------
    >>> import pyafx, pyafx.examples, tempfile, os
    >>> out = os.path.join(tempfile.mkdtemp(), "face.glb")
    >>> pyafx.dump(pyafx.load(pyafx.examples.EXAMPLES_DIR / "morph_anim.bt"), out)
    >>> s = load_gltf(out)
    >>> sorted({n.decl.name for n in s.nodes()} & {"MorphShape", "IndexedFaceSet"})
    ['IndexedFaceSet', 'MorphShape']
    """
    path = Path(path)
    data = read_bytes(path)
    return loads_gltf(data, filename=str(path), allow_outside=allow_outside)


# ================================================================== writing
class _Writer:
    def __init__(self):
        self.blob = bytearray()
        self.doc: dict = {"asset": {"version": "2.0", "generator": "pyafx"}, "scenes": [{"nodes": []}],
                          "scene": 0, "nodes": [], "meshes": [], "accessors": [], "bufferViews": [],
                          "buffers": [], "materials": [], "animations": []}
        self.mesh_of: dict[int, int] = {}
        self.gl_nodes_of: dict[int, list[int]] = {}      # id(MorphShape) -> glTF node indices
        self.morph_of: dict[int, Node] = {}
        self.materials: dict[int, int] = {}
        self.warned: set[str] = set()

    def warn(self, msg: str) -> None:
        if msg not in self.warned:
            self.warned.add(msg)
            warnings.warn(msg, stacklevel=4)

    # --------------------------------------------------------- binary data
    def view(self, data: bytes, target: int | None = None) -> int:
        while len(self.blob) % 4:
            self.blob.append(0)
        bv = {"buffer": 0, "byteOffset": len(self.blob), "byteLength": len(data)}
        if target is not None:
            bv["target"] = target
        self.blob.extend(data)
        self.doc["bufferViews"].append(bv)
        return len(self.doc["bufferViews"]) - 1

    def accessor(self, arr: np.ndarray, *, minmax: bool = False, target: int | None = None,
                 sparse_ok: bool = False) -> int:
        a = np.asarray(arr)
        if a.ndim == 1:
            a = a[:, None]
        ncomp = a.shape[1]
        typ = {1: "SCALAR", 2: "VEC2", 3: "VEC3", 4: "VEC4"}[ncomp]
        if a.dtype.kind == "f":
            a, ct = np.ascontiguousarray(a, "<f4"), 5126
        else:
            big = a.size and a.max() >= 65535
            a, ct = np.ascontiguousarray(a, "<u4" if big else "<u2"), 5125 if big else 5123
        acc: dict = {"componentType": ct, "count": int(a.shape[0]), "type": typ}
        moved = np.flatnonzero(np.any(a != 0, axis=1)) if sparse_ok else None
        if sparse_ok and moved.size < a.shape[0] / 3:
            if moved.size:
                big = a.shape[0] > 65535
                idx = moved.astype("<u4" if big else "<u2")
                acc["sparse"] = {"count": int(moved.size),
                                 "indices": {"bufferView": self.view(idx.tobytes()),
                                             "componentType": 5125 if big else 5123},
                                 "values": {"bufferView": self.view(a[moved].tobytes())}}
        else:
            acc["bufferView"] = self.view(a.tobytes(), target)
        if minmax:
            acc["min"] = [float(v) for v in a.min(axis=0)] if a.size else [0.0] * ncomp
            acc["max"] = [float(v) for v in a.max(axis=0)] if a.size else [0.0] * ncomp
            if ct != 5126:
                acc["min"], acc["max"] = [int(v) for v in acc["min"]], [int(v) for v in acc["max"]]
        self.doc["accessors"].append(acc)
        return len(self.doc["accessors"]) - 1

    # -------------------------------------------------------------- nodes
    def node(self, n: Node, parent: list[int]) -> None:
        name = n.decl.name
        if name in ("Transform", "Group", "OrderedGroup"):
            g: dict = {}
            if n.def_name:
                g["name"] = n.def_name
            if name == "Transform":
                if np.any(n.get("center") != 0) or n.get("scaleOrientation")[3] != 0:
                    from ..geometry import transform_matrix

                    M = transform_matrix(n.get("translation"), n.get("rotation"), n.get("scale"),
                                         n.get("scaleOrientation"), n.get("center"))
                    g["matrix"] = [float(v) for v in M.T.reshape(-1)]
                else:
                    if np.any(n.get("translation") != 0):
                        g["translation"] = [float(v) for v in n.get("translation")]
                    if n.get("rotation")[3] != 0:
                        g["rotation"] = _quat_from_axis_angle(n.get("rotation").astype(np.float64))
                    if np.any(n.get("scale") != 1):
                        g["scale"] = [float(v) for v in n.get("scale")]
            idx = self.add_node(g, parent)
            kids: list[int] = []
            for c in n.get("children"):
                self.node(c, kids)
            if kids:
                self.doc["nodes"][idx]["children"] = kids
        elif name in ("Shape", "MorphShape"):
            mi = self.mesh(n)
            if mi is None:
                return
            g = {"mesh": mi}
            if name == "MorphShape" and n.def_name:
                g["name"] = n.def_name
            gi = self.add_node(g, parent)
            if name == "MorphShape":
                self.gl_nodes_of.setdefault(id(n), []).append(gi)
                self.morph_of[id(n)] = n
        else:
            self.warn(f"{n.label()}: {name} nodes have no glTF counterpart; not exported")

    def add_node(self, g: dict, parent: list[int]) -> int:
        self.doc["nodes"].append(g)
        parent.append(len(self.doc["nodes"]) - 1)
        return len(self.doc["nodes"]) - 1

    # -------------------------------------------------------------- meshes
    def mesh(self, n: Node) -> int | None:
        if id(n) in self.mesh_of:
            return self.mesh_of[id(n)]
        from ..morph import compile_morph

        if n.decl.name == "MorphShape":
            model = compile_morph(n)  # validates; resolves nested MorphShapes
            base, targets = model.base_shape, [_resolved(t) for t in n.get("targetShapes")]
            self.check_channels(n, model)
        else:
            base, targets = n, []
        geo = base.get("geometry")
        if geo is None or geo.decl.name not in ("IndexedFaceSet", "IndexedLineSet", "PointSet"):
            self.warn(f"{n.label()}: {geo.decl.name if geo else 'no'} geometry is not exported to glTF "
                      f"(IndexedFaceSet, IndexedLineSet and PointSet are)")
            self.mesh_of[id(n)] = None
            return None
        vm = _vertex_map(geo)
        prim: dict = {"attributes": {}, "mode": vm.mode}
        base_attrs = _attributes(geo, vm, normalize=True)
        for a, arr in base_attrs.items():
            prim["attributes"][a] = self.accessor(arr, minmax=(a == "POSITION"), target=34962)
        if vm.indices is not None:
            prim["indices"] = self.accessor(vm.indices, target=34963)
        mat = self.material(base.get("appearance"), geo)
        if mat is not None:
            prim["material"] = mat
        mesh: dict = {"primitives": [prim]}
        if n.decl.name == "MorphShape":
            mesh["name"] = n.def_name or f"morph{len(self.doc['meshes'])}"
            prim["targets"] = []
            app_targets = []
            for t in targets:
                tgeo = t.get("geometry")
                tattrs = _attributes(tgeo, vm, normalize=True, like=base_attrs) if tgeo is not None else {}
                entry = {}
                for a, arr in base_attrs.items():
                    if a in tattrs:
                        d = tattrs[a].astype(np.float64) - arr.astype(np.float64)
                        entry[a] = self.accessor(d.astype(np.float32), minmax=(a == "POSITION"),
                                                 sparse_ok=True, target=34962)
                if "POSITION" not in entry:
                    entry["POSITION"] = self.accessor(np.zeros((len(base_attrs["POSITION"]), 3), np.float32),
                                                      minmax=True, sparse_ok=True)
                prim["targets"].append(entry)
                app_targets.append(_appearance_extras(base.get("appearance"), t.get("appearance")))
            mesh["weights"] = [float(w) for w in n.get("weights")]
            names = [t.def_name or "" for t in n.get("targetShapes")]
            if any(names):
                mesh["extras"] = {"targetNames": names}
            px: dict = {}
            if n.get("morphID"):
                px["morphID"] = int(n.get("morphID"))
            if any(app_targets):
                px["appearanceTargets"] = app_targets
            if px:
                prim["extras"] = {"pyafx": px}
        self.doc["meshes"].append(mesh)
        self.mesh_of[id(n)] = len(self.doc["meshes"]) - 1
        return self.mesh_of[id(n)]

    def check_channels(self, n: Node, model) -> None:
        ok = {("Coordinate", "point"), ("Normal", "vector"), ("TextureCoordinate", "point"),
              ("Color", "color")} | {("Material", f) for f in _MATERIAL_FIELDS} | \
            {("TextureTransform", f) for f in _TT_FIELDS}
        for ch in model.channels:
            node = model.base_nodes[ch.node_index]
            if (node.decl.name, ch.field) not in ok:
                self.warn(f"{n.label()}: morphs {node.decl.name}.{ch.field}, which glTF cannot carry; "
                          f"its targets' values are not exported")

    def material(self, app: Node | None, geo: Node) -> int | None:
        if app is None:
            return None
        if id(app) in self.materials:
            return self.materials[id(app)]
        m = app.get("material")
        mat: dict = {"pbrMetallicRoughness": {"metallicFactor": 0.0}}
        px = _appearance_values(app)
        if m is not None:
            dc, tr = m.get("diffuseColor"), m.get("transparency")
            mat["pbrMetallicRoughness"]["baseColorFactor"] = [float(v) for v in dc] + [float(1 - tr)]
            mat["pbrMetallicRoughness"]["roughnessFactor"] = float(1 - m.get("shininess"))
            if np.any(m.get("emissiveColor") != 0):
                mat["emissiveFactor"] = [float(v) for v in m.get("emissiveColor")]
            if tr > 0:
                mat["alphaMode"] = "BLEND"
        if "solid" in geo.decl.fields and not geo.get("solid"):
            mat["doubleSided"] = True
        if app.get("texture") is not None:
            self.warn(f"{app.label()}: textures are not exported to glTF")
        if px:
            mat["extras"] = {"pyafx": px}
        self.doc["materials"].append(mat)
        self.materials[id(app)] = len(self.doc["materials"]) - 1
        return self.materials[id(app)]

    # ------------------------------------------------------------ animation
    def animations(self, scene: Scene) -> None:
        # BIFS commands: the weights after each block, as one STEP animation.
        state: dict[int, list[tuple[float, np.ndarray]]] = {}
        for b in scene.commands:
            for c in b.commands:
                if c.kind == "replace_field" and c.field == "weights" and id(c.target) in self.gl_nodes_of:
                    keys = state.setdefault(id(c.target), [(0.0, c.target.get("weights"))])
                    t_s = b.time_ms / 1000.0
                    if keys[-1][0] == t_s:
                        keys[-1] = (t_s, c.value)
                    else:
                        keys.append((t_s, c.value))
                else:
                    self.warn(f"{c.location or 'AT ' + format(b.time_ms, 'g')}: {c.kind} "
                              f"{c.target.label() if c.target else ''}.{c.field or ''} is not exported "
                              f"(glTF animates morph weights only)")
        if state:
            tracks_ = [(self.morph_of[k], WeightTrack([t for t, _ in v], [w for _, w in v], "step"))
                       for k, v in state.items()]
            self.animation("BIFS commands", tracks_)
        by_anim: dict[str, list] = {}
        for bnd in tracks(scene):
            if id(bnd.target) in self.gl_nodes_of:
                by_anim.setdefault(bnd.animation, []).append((bnd.target, bnd.track))
        for name, lst in by_anim.items():
            self.animation(name, lst)

    def animation(self, name: str, lst) -> None:
        anim = {"name": name, "samplers": [], "channels": []}
        for morph, tr in lst:
            inp = self.accessor(tr.times_s.astype(np.float32), minmax=True)
            vals = tr.values.reshape(-1).astype(np.float32)
            out = self.accessor(vals)
            anim["samplers"].append({"input": inp, "output": out, "interpolation": tr.interpolation.upper()})
            si = len(anim["samplers"]) - 1
            for gi in self.gl_nodes_of[id(morph)]:
                anim["channels"].append({"sampler": si, "target": {"node": gi, "path": "weights"}})
        self.doc["animations"].append(anim)

    # -------------------------------------------------------------- output
    def finish(self) -> dict:
        while len(self.blob) % 4:
            self.blob.append(0)
        if self.blob:
            self.doc["buffers"] = [{"byteLength": len(self.blob)}]
        for k in ("meshes", "accessors", "bufferViews", "buffers", "materials", "animations", "nodes"):
            if not self.doc[k]:
                del self.doc[k]
        return self.doc


_MATERIAL_FIELDS = ("ambientIntensity", "diffuseColor", "emissiveColor", "shininess", "specularColor",
                    "transparency")
_TT_FIELDS = ("center", "rotation", "scale", "translation")


def _resolved(t: Node) -> Node:
    from ..morph import evaluate

    return evaluate(t) if t.decl.name == "MorphShape" else t


def _appearance_values(app: Node | None) -> dict:
    """Every morphable appearance value, exactly, for ``extras`` (JSON lists of floats)."""
    out: dict = {}
    if app is None:
        return out
    for ntype, fname, fields in (("Material", "material", _MATERIAL_FIELDS),
                                 ("TextureTransform", "textureTransform", _TT_FIELDS)):
        node = app.get(fname)
        if node is not None:
            out[ntype] = {f: (np.asarray(node.get(f)).tolist()) for f in fields}
    return out


def _appearance_extras(base_app: Node | None, t_app: Node | None) -> dict | None:
    """A target's appearance values where they differ from the base's (None: no appearance morph)."""
    tv = _appearance_values(t_app)
    if not tv:
        return None
    return tv if tv != _appearance_values(base_app) else None


class _VertexMap:
    """How VRML indexed geometry becomes glTF vertices.

    ``sources[name]`` maps each glTF vertex to a row of the VRML array
    (``None`` → the array is used as is); ``indices`` is the glTF index list."""

    def __init__(self, mode: int, n_vertices: int, sources: dict, indices: np.ndarray | None):
        self.mode, self.n_vertices, self.sources, self.indices = mode, n_vertices, sources, indices


def _faces(ci: np.ndarray):
    """Corner positions of ``coordIndex`` (raw positions), their face number, and face starts."""
    ci = np.asarray(ci, np.int64)
    sep = ci < 0
    face = np.cumsum(sep) - sep
    pos = np.flatnonzero(~sep)
    return pos, face[pos]


def _vertex_map(geo: Node) -> _VertexMap:
    name = geo.decl.name
    n_pts = len(geo.get("coord").get("point")) if geo.get("coord") is not None else 0
    if name == "PointSet":
        return _VertexMap(0, n_pts, {}, None)
    ci = np.asarray(geo.get("coordIndex"), np.int64)
    pos, face = _faces(ci)
    corner_point = ci[pos]
    per_corner = {"POSITION": corner_point}
    props = [("COLOR_0", "color", "color", "colorIndex", "colorPerVertex")]
    if name == "IndexedFaceSet":
        props += [("NORMAL", "normal", "vector", "normalIndex", "normalPerVertex"),
                  ("TEXCOORD_0", "texCoord", "point", "texCoordIndex", None)]
    for attr, pf, af, idxf, pervf in props:
        pn = geo.get(pf)
        if pn is None or not len(pn.get(af)):
            continue
        idx = np.asarray(geo.get(idxf), np.int64)
        per_vertex = True if pervf is None else geo.get(pervf)
        if per_vertex:
            per_corner[attr] = idx[pos] if idx.size else corner_point
        else:
            per_corner[attr] = idx[face] if idx.size else face
    lengths = {"POSITION": n_pts}
    for attr, pf, af, *_ in props:
        if attr in per_corner:
            lengths[attr] = len(geo.get(pf).get(af))
    direct = all(np.array_equal(v, corner_point) and lengths[a] == n_pts for a, v in per_corner.items())
    if direct:
        sources = {a: None for a in per_corner}
        vert_of_corner = corner_point
        nv = n_pts
    else:
        keys = np.column_stack(list(per_corner.values()))
        uniq, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
        order = np.argsort(first)               # keep first-use order of the vertices
        rank = np.empty_like(order)
        rank[order] = np.arange(order.size)
        vert_of_corner = rank[inverse.reshape(-1)]
        uniq = uniq[order]
        sources = {a: uniq[:, k] for k, a in enumerate(per_corner)}
        nv = len(uniq)
    if name == "IndexedLineSet":
        # consecutive corners of one polyline form a segment
        same = face[1:] == face[:-1]
        seg = np.column_stack([vert_of_corner[:-1][same], vert_of_corner[1:][same]])
        return _VertexMap(1, nv, sources, seg.reshape(-1))
    # fan triangulation of each (convex) polygon
    starts = np.flatnonzero(np.r_[True, face[1:] != face[:-1]])
    counts = np.diff(np.r_[starts, face.size])
    first_of = np.repeat(starts, counts)
    k = np.arange(face.size) - first_of
    last = np.repeat(starts + counts - 1, counts)
    mid = (k >= 1) & (np.arange(face.size) < last)
    j = np.flatnonzero(mid)
    tri = np.column_stack([vert_of_corner[first_of[j]], vert_of_corner[j], vert_of_corner[j + 1]])
    if not geo.get("ccw"):
        tri = tri[:, [0, 2, 1]]
    return _VertexMap(4, nv, sources, tri.reshape(-1))


def _attributes(geo: Node, vm: _VertexMap, *, normalize: bool, like: dict | None = None) -> dict:
    """glTF vertex attributes (float32) of a VRML geometry under a vertex map."""
    out = {}
    for attr, pf, af in (("POSITION", "coord", "point"), ("NORMAL", "normal", "vector"),
                         ("TEXCOORD_0", "texCoord", "point"), ("COLOR_0", "color", "color")):
        if pf not in geo.decl.fields:
            continue
        pn = geo.get(pf)
        if pn is None or af not in pn.decl.fields or not len(pn.get(af)):
            continue
        if like is not None and attr not in like:
            continue  # a target morphs only what the base has
        if vm.mode != 0 and attr not in vm.sources:
            continue
        a = np.asarray(pn.get(af), np.float64)
        if vm.sources.get(attr) is not None:
            a = a[vm.sources[attr]]
        if len(a) != vm.n_vertices:
            continue
        if attr == "NORMAL" and normalize:
            nrm = np.linalg.norm(a, axis=1, keepdims=True)
            a = np.where(nrm > 0, a / np.where(nrm > 0, nrm, 1), [0.0, 0.0, 1.0])
        if attr == "TEXCOORD_0":
            a = np.column_stack([a[:, 0], 1.0 - a[:, 1]])
        out[attr] = a.astype(np.float32)
    return out


def dumps_gltf(scene: Scene, *, binary: bool = False, bin_name: str | None = None) -> tuple[bytes, bytes]:
    """Scene → (glTF JSON or GLB bytes, external .bin bytes or b'').

    Examples
    --------
    >>> import pyafx
    >>> s = pyafx.loads('''DEF M MorphShape {
    ...   baseShape Shape { geometry IndexedFaceSet {
    ...     coord Coordinate { point [0 0 0, 1 0 0, 0 1 0] } coordIndex [0 1 2 -1] } }
    ...   targetShapes [ DEF UP Shape { geometry IndexedFaceSet {
    ...     coord Coordinate { point [0 0 1, 1 0 1, 0 1 1] } coordIndex [0 1 2 -1] } } ]
    ...   weights [0.5] }''')
    >>> doc = json.loads(dumps_gltf(s, bin_name="m.bin")[0])
    >>> doc["meshes"][0]["weights"], doc["meshes"][0]["extras"]["targetNames"]
    ([0.5], ['UP'])
    """
    w = _Writer()
    for r in scene.roots:
        w.node(r, w.doc["scenes"][0]["nodes"])
    w.animations(scene)
    doc = w.finish()
    blob = bytes(w.blob)
    if binary:
        js = json.dumps(doc, separators=(",", ":")).encode()
        js += b" " * (-len(js) % 4)
        chunks = struct.pack("<II", len(js), _CHUNK_JSON) + js
        if blob:
            chunks += struct.pack("<II", len(blob), _CHUNK_BIN) + blob
        return struct.pack("<III", _GLB_MAGIC, 2, 12 + len(chunks)) + chunks, b""
    if blob:
        if bin_name:
            doc["buffers"][0]["uri"] = bin_name
        else:
            doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(blob).decode()
            blob = b""
    return json.dumps(doc, indent=1).encode(), blob


def dump_gltf(scene: Scene, path: Path | str, *, allow_outside: bool = False) -> None:
    """Write ``scene`` as ``.glb`` (one file) or ``.gltf`` (+ ``<stem>.bin`` beside it).

    ``allow_outside`` is accepted for the codec registry's uniform signature; writing
    glTF reads no files (texture URLs are written as they are).

    Both files are written atomically (temporary file, then rename), the
    ``.bin`` first so the ``.gltf`` never names a missing buffer.
    """
    path = Path(path)
    binary = path.suffix.lower() == ".glb"
    bin_name = None if binary else path.with_suffix(".bin").name
    main, blob = dumps_gltf(scene, binary=binary, bin_name=bin_name)
    if blob:
        with atomic_write(path.with_suffix(".bin"), "wb") as f:
            f.write(blob)
    with atomic_write(path, "wb") as f:
        f.write(main)


# The codec contract (formats/registry.py): thin names over the functions above.
def load(path: Path | str, *, format: str | None = None, allow_outside: bool = False, **options) -> Scene:
    """:func:`load_gltf` under the codec contract's name (``format``: 'gltf' or 'glb', unused)."""
    return load_gltf(path, allow_outside=allow_outside, **options)


def loads(data: bytes, *, format: str | None = None, filename: str | None = None,
          allow_outside: bool = False, **options) -> Scene:
    """:func:`loads_gltf` under the codec contract's name."""
    return loads_gltf(data, filename=filename, allow_outside=allow_outside, **options)


def dump(scene: Scene, path: Path | str, *, format: str | None = None, allow_outside: bool = False) -> None:
    """:func:`dump_gltf` under the codec contract's name (the extension picks .gltf / .glb)."""
    dump_gltf(scene, path, allow_outside=allow_outside)


def dumps(scene: Scene, *, format: str | None = None) -> bytes:
    """One self-contained file's bytes: GLB for ``format='glb'``, else glTF JSON with
    the buffer embedded as a data URI."""
    return dumps_gltf(scene, binary=format == "glb")[0]


__all__ = ["load_gltf", "loads_gltf", "dump_gltf", "dumps_gltf", "load", "loads", "dump", "dumps"]
