"""Scene → glTF 2.0 (``.gltf`` + ``.bin``, or ``.glb``): what pyafx draws, at t = 0.

- Grouping nodes → nodes (Transform as TRS or a matrix; Switch, LOD, Billboard,
  Inline as :mod:`pyafx.scene.traverse` walks them); every Shape → a mesh of the
  triangles, lines or points the renderer tessellates (:func:`shape_mesh`, through
  :mod:`pyafx.shapes.tessellate`), indexed.
- MorphShape → mesh with targets (deltas ``Tᵢ − B``; sparse accessors when fewer than
  a third of the vertices move); BIFS weight commands → a STEP ``weights`` animation,
  weight tracks → animations with their interpolation. Target names (DEF names) go to
  ``mesh.extras.targetNames``; morphID and appearance morphs to ``primitive.extras.pyafx``.
- Appearance → material, texture, image, sampler (:mod:`.gltf_write_look`); lights,
  Viewpoints, Background / Fog / NavigationInfo (:mod:`.gltf_write_scene`).
- DIBR objects (DepthImageV2) are decoded and written as a ``POINTS`` primitive with
  colours and normals.

The exact VRML values glTF has no slot for ride in ``extras.pyafx``, which
:mod:`pyafx.formats.gltf_read` prefers (docs/decisions.md, "glTF export keeps what
pyafx draws").
"""

from __future__ import annotations

import base64
import json
import struct
import warnings
from pathlib import Path

import numpy as np

from pyafx.base.geometry import quaternion_from_axis_angle, transform_matrix
from pyafx.drawables import LineSet, PointCloud, TriangleMesh
from pyafx.base.errors import FormatError
from pyafx.base.io import atomic_write
from pyafx.scene.node import Node, any_out_of_place
from pyafx.scene.scene import Scene
from pyafx.scene.timeline import WeightTrack, tracks
from pyafx.scene.traverse import GROUPING_NODES, children_of, transform_of
from pyafx.formats.gltf_read import _CHUNK_BIN, _CHUNK_JSON, _GLB_MAGIC
from pyafx.formats.gltf_write_look import _MATERIAL_FIELDS, _TT_FIELDS, LookWriter, appearance_values
from pyafx.formats.gltf_write_scene import _ENVIRONMENT, _LIGHTS, camera_node, environment_values, light_node


class _Writer:
    def __init__(self, base_dir=".", allow_outside: bool = False, x3d: bool = False, inline=None,
                 viewer=None):
        self.look = LookWriter(self, base_dir, allow_outside, x3d)
        self.inline, self.viewer = inline, viewer
        self.static_weights: dict[str, np.ndarray] = {}     # DEF name → the source's own weights
        self.environment: dict[str, dict] = {}
        self.extensions: list[str] = []
        self.znear = 0.1
        self.blob = bytearray()
        self.doc: dict = {"asset": {"version": "2.0", "generator": "pyafx"}, "scenes": [{"nodes": []}],
                          "scene": 0, "nodes": [], "meshes": [], "accessors": [], "bufferViews": [],
                          "buffers": [], "materials": [], "animations": []}
        self.mesh_of: dict[int, int] = {}
        self.gl_nodes_of: dict[int, list[int]] = {}      # id(MorphShape) -> glTF node indices
        self.morph_of: dict[int, Node] = {}
        self.materials: dict[int, int] = {}
        self.warned: set[str] = set()
        self.has_dibr = False

    def uses(self, extension: str) -> None:
        if extension not in self.extensions:
            self.extensions.append(extension)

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
    def node(self, n: Node, parent: list[int], m: np.ndarray) -> None:
        """One scene node under the glTF node list ``parent``; ``m`` is its parent frame
        (object → world), which LOD and Billboard read as the renderer does at no viewer."""
        name = n.decl.name
        if name in GROUPING_NODES:
            g: dict = {}
            if n.def_name:
                g["name"] = n.def_name
            if name == "Transform":
                if np.any(n.get("center") != 0) or n.get("scaleOrientation")[3] != 0:
                    M = transform_matrix(n.get("translation"), n.get("rotation"), n.get("scale"),
                                         n.get("scaleOrientation"), n.get("center"))
                    g["matrix"] = [float(v) for v in M.T.reshape(-1)]
                else:
                    if np.any(n.get("translation") != 0):
                        g["translation"] = [float(v) for v in n.get("translation")]
                    if n.get("rotation")[3] != 0:
                        g["rotation"] = quaternion_from_axis_angle(n.get("rotation")).tolist()
                    if np.any(n.get("scale") != 1):
                        g["scale"] = [float(v) for v in n.get("scale")]
                local = transform_of(n, m)
            else:
                local = transform_of(n, m, self.viewer)    # Billboard: turned to the viewer, if any
                if not np.allclose(local, np.eye(4)):
                    g["matrix"] = [float(v) for v in local.T.reshape(-1)]
            if name == "Inline" and self.inline is None:
                self.warn(f"{n.label()}: Inline scenes are not exported to glTF (convert the inlined file)")
            idx = self.add_node(g, parent)
            if name == "Transform" and _shears(n):
                idx = self.sheared_transform(n, g)
            kids: list[int] = []
            for c in children_of(n, m, self.viewer, self.inline):   # LOD: level 0 without a viewer
                if c is not None:
                    self.node(c, kids, m @ local)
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
        elif name == "WorldInfo":
            info = {k: v for k, v in (("title", n.get("title")), ("info", list(n.get("info")))) if v}
            if info:
                self.doc["asset"].setdefault("extras", {}).update(info)
        elif name == "DepthImageV2":
            self.has_dibr = True        # decoded once for the whole scene: see points()
        elif name in _LIGHTS:
            if n.get("on"):
                self.add_node(light_node(self, n), parent)
        elif name == "Viewpoint":
            self.add_node(camera_node(self, n), parent)
        elif name in _ENVIRONMENT:
            if name not in self.environment:          # the first one is bound (VRML97 §4.6.10)
                self.environment[name] = environment_values(self, n)
        else:
            self.warn(f"{name} nodes have no glTF counterpart; not exported")

    def sheared_transform(self, n: Node, g: dict) -> int:
        """A Transform whose scale runs along turned axes (``scaleOrientation``) shears,
        which one glTF node (T·R·S) cannot hold: ``T·C·R·SR`` · ``S`` · ``SR⁻¹·C⁻¹`` as
        three nested nodes, the children under the last. Returns its index."""
        from pyafx.base.geometry import affine, rotation_matrix, translation

        SR = affine(rotation_matrix(n.get("scaleOrientation")))
        outer = translation(n.get("translation")) @ translation(n.get("center")) @ \
            affine(rotation_matrix(n.get("rotation"))) @ SR
        inner = SR.T @ translation(-np.asarray(n.get("center"), np.float64))
        g.clear()
        if n.def_name:
            g["name"] = n.def_name
        g["matrix"] = [float(v) for v in outer.T.reshape(-1)]
        mid = self.add_node({"scale": [float(v) for v in n.get("scale")]}, g.setdefault("children", []))
        return self.add_node({"matrix": [float(v) for v in inner.T.reshape(-1)]},
                             self.doc["nodes"][mid].setdefault("children", []))

    def alias_morphs(self, scene: Scene) -> None:
        """Let the source's MorphShapes (which commands and tracks name) find the glTF
        nodes of their t = 0 copies, by DEF name."""
        by_def = {m.def_name: k for k, m in self.morph_of.items() if m.def_name}
        for n in scene.nodes():
            if n.decl.name == "MorphShape" and n.def_name in by_def and id(n) not in self.gl_nodes_of:
                k = by_def[n.def_name]
                self.gl_nodes_of[id(n)] = self.gl_nodes_of[k]
                self.morph_of[id(n)] = self.morph_of[k]

    def add_node(self, g: dict, parent: list[int]) -> int:
        self.doc["nodes"].append(g)
        parent.append(len(self.doc["nodes"]) - 1)
        return len(self.doc["nodes"]) - 1

    # -------------------------------------------------------------- meshes
    def mesh(self, n: Node) -> int | None:
        if id(n) in self.mesh_of:
            return self.mesh_of[id(n)]
        from pyafx.morph import compile_morph

        if n.decl.name != "MorphShape":
            self.mesh_of[id(n)] = shape_mesh(self, n)
            return self.mesh_of[id(n)]
        model = compile_morph(n)  # validates; resolves nested MorphShapes
        base, targets = model.base_shape, [_resolved(t) for t in n.get("targetShapes")]
        self.check_channels(n, model)
        geo = base.get("geometry")
        if geo is None or geo.decl.name not in ("IndexedFaceSet", "IndexedLineSet", "PointSet"):
            self.warn(f"{n.label()}: {geo.decl.name if geo else 'no'} geometry is not exported to glTF "
                      f"(IndexedFaceSet, IndexedLineSet and PointSet are)")
            self.mesh_of[id(n)] = None
            return None
        vm = _vertex_map(geo)
        prim: dict = {"attributes": {}, "mode": vm.mode}
        base_attrs = _attributes(geo, vm, normalize=True)
        if "COLOR_0" in base_attrs:
            base_attrs["COLOR_0"] = self.unit_colours(base_attrs["COLOR_0"], f"{n.label()} baseShape")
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
                if "COLOR_0" in tattrs:
                    tattrs["COLOR_0"] = self.unit_colours(tattrs["COLOR_0"], f"{n.label()} target {t.label()}")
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
            # the file's own weights: its animations (commands, tracks) carry the t = 0 values
            mesh["weights"] = [float(w) for w in self.static_weights.get(n.def_name, n.get("weights"))]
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

    def unit_colours(self, c: np.ndarray, where: str) -> np.ndarray:
        """Colours clamped to glTF's [0, 1], with a warning naming the node and the largest clamp."""
        u = np.clip(c, 0.0, 1.0)
        if np.any(u != c):
            self.warn(f"{where}: colours outside [0, 1] (by up to {float(np.max(np.abs(u - c))):.3g}) "
                      f"are clamped for glTF")
        return u.astype(np.float32)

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
        solid = bool(geo.get("solid")) if "solid" in geo.decl.fields else True
        return self.look.material(app, solid=solid, lines=geo.decl.name in ("IndexedLineSet", "PointSet"))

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

    # ---------------------------------------------------------------- DIBR
    def points(self, scene: Scene, allow_outside: bool) -> None:
        """The scene's DIBR samples at t = 0, in world space, as one POINTS primitive
        with COLOR_0 (RGBA) and, where the views give them, NORMAL (glTF 2.0 §3.7.2.1)."""
        from pyafx.dibr import decode

        surfels = decode(scene, 0.0, base_dir=scene.base_dir, allow_outside=allow_outside)
        if not len(surfels):
            return
        attrs = {"POSITION": self.accessor(surfels.positions, minmax=True, target=34962),
                 "COLOR_0": self.accessor(np.clip(surfels.colors, 0, 1), target=34962)}
        if surfels.normals is not None:
            nrm = surfels.normals.astype(np.float64)
            length = np.linalg.norm(nrm, axis=1, keepdims=True)
            nrm = np.where(length > 0, nrm / np.where(length > 0, length, 1), [0.0, 0.0, 1.0])
            attrs["NORMAL"] = self.accessor(nrm.astype(np.float32), target=34962)
        self.doc["meshes"].append({"name": "DIBR samples", "primitives": [{"attributes": attrs, "mode": 0}]})
        self.add_node({"name": "DIBR_samples", "mesh": len(self.doc["meshes"]) - 1},
                      self.doc["scenes"][0]["nodes"])

    # -------------------------------------------------------------- output
    def finish(self) -> dict:
        while len(self.blob) % 4:
            self.blob.append(0)
        if self.blob:
            self.doc["buffers"] = [{"byteLength": len(self.blob)}]
        if self.extensions:
            self.doc["extensionsUsed"] = list(self.extensions)
        if self.environment:
            self.doc["scenes"][0]["extras"] = {"pyafx": dict(self.environment)}
        for k in ("meshes", "accessors", "bufferViews", "buffers", "materials", "animations", "nodes"):
            if not self.doc[k]:
                del self.doc[k]
        return self.doc


def _resolved(t: Node) -> Node:
    from pyafx.morph import evaluate

    return evaluate(t) if t.decl.name == "MorphShape" else t


def _appearance_extras(base_app: Node | None, t_app: Node | None) -> dict | None:
    """A target's appearance values where they differ from the base's (None: no appearance morph)."""
    tv = appearance_values(t_app)
    if not tv:
        return None
    return tv if tv != appearance_values(base_app) else None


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


def _shears(t: Node) -> bool:
    """Does a Transform scale non-uniformly along turned axes (no T·R·S form)?"""
    sc = np.asarray(t.get("scale"), np.float64)
    return bool(t.get("scaleOrientation")[3] != 0 and not np.allclose(sc, sc[0]))


def _indexed(columns: list[np.ndarray]) -> tuple[list[np.ndarray], np.ndarray]:
    """Per-corner attribute rows → unique vertices and an index list (same draw order)."""
    keys = np.column_stack([c.astype(np.float32) for c in columns])
    uniq, inverse = np.unique(keys, axis=0, return_inverse=True)
    out, k = [], 0
    for c in columns:
        out.append(np.ascontiguousarray(uniq[:, k:k + c.shape[1]]))
        k += c.shape[1]
    return out, inverse.reshape(-1)


def shape_mesh(w: "_Writer", shape: Node) -> int | None:
    """A Shape → one glTF mesh of the triangles, lines or points pyafx draws for it.

    The geometry goes through :func:`pyafx.shapes.tessellate.tessellate`, the
    renderer's own tessellation (Box … Text, the X3D triangle and quad sets,
    creaseAngle normals, default texture coordinates), in the Shape's own frame.
    """
    from pyafx.shapes.tessellate import tessellate

    geo = shape.get("geometry")
    if geo is None:
        return None
    item = tessellate(geo, None)
    if item is None:
        w.warn(f"{geo.type_name} geometry is not drawn by pyafx, so not exported to glTF")
        return None
    if len(item.positions) == 0:
        return None
    app = shape.get("appearance")
    prim: dict = {"attributes": {}}
    names, cols = ["POSITION"], [item.positions]
    if isinstance(item, TriangleMesh):
        prim["mode"] = 4
        names.append("NORMAL")
        cols.append(_unit(item.normals) if item.normals is not None else _flat_normals(item.positions))
        tex = app is not None and app.get("texture") is not None
        # one set per MultiTexture stage (MultiTextureCoordinate) as TEXCOORD_0, _1 ...
        for k, t in enumerate(item.texcoords if tex else []):
            t = t.astype(np.float64)
            names.append(f"TEXCOORD_{k}")
            cols.append(np.column_stack([t[:, 0], 1.0 - t[:, 1]]).astype(np.float32))
        solid, lines = bool(item.solid), False
    else:
        prim["mode"] = 1 if isinstance(item, LineSet) else 0
        solid, lines = True, True
    if item.colors is not None:
        c = w.unit_colours(item.colors, shape.label())
        names.append("COLOR_0")
        cols.append(c if np.any(c[:, 3] != 1) else c[:, :3])
    verts, idx = _indexed(cols)
    for a, arr in zip(names, verts):
        prim["attributes"][a] = w.accessor(arr, minmax=(a == "POSITION"), target=34962)
    prim["indices"] = w.accessor(idx.astype(np.uint32), target=34963)
    mat = w.look.material(app, solid=solid, lines=lines)
    if mat is not None:
        prim["material"] = mat
    mesh: dict = {"primitives": [prim]}
    if shape.def_name:
        mesh["name"] = shape.def_name
    w.doc["meshes"].append(mesh)
    return len(w.doc["meshes"]) - 1


def _unit(v: np.ndarray) -> np.ndarray:
    v = np.asarray(v, np.float64)
    n = np.linalg.norm(v, axis=1, keepdims=True)
    return np.where(n > 0, v / np.where(n > 0, n, 1), [0.0, 0.0, 1.0]).astype(np.float32)


def _flat_normals(p: np.ndarray) -> np.ndarray:
    t = np.asarray(p, np.float64).reshape(-1, 3, 3)
    return _unit(np.repeat(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), 3, axis=0))



def encode(scene: Scene, *, binary: bool = False, bin_name: str | None = None,
           allow_outside: bool = False, inline=None, viewer=None) -> tuple[bytes, bytes]:
    """Scene → (glTF JSON or GLB bytes, external ``.bin`` bytes or ``b''``).

    ``bin_name`` names the external buffer of a ``.gltf``; without it the buffer
    is embedded as a base64 ``data:`` URI and the second item is empty. A scene
    with nothing glTF can hold is a :class:`~pyafx.base.errors.FormatError` (no empty file).
    """
    from pyafx.scene.timeline import scene_at

    w = _Writer(scene.base_dir, allow_outside, scene.is_x3d, inline, viewer)
    # the still scene is what pyafx draws at t = 0: commands AT 0, interpolators fed by
    # TimeSensors, weight tracks (changed nodes are new objects: see _alias_morphs)
    # (and without out-of-place nodes -- unknown types, wrong node types -- which scene_at leaves out)
    liberal = any_out_of_place(scene.roots)
    state = scene_at(scene, 0.0) if (scene.commands or scene.routes or tracks(scene) or liberal) else scene
    if state is not scene:
        w.static_weights = {n.def_name: n.get("weights") for n in scene.nodes()
                            if n.decl.name == "MorphShape" and n.def_name}
    for r in state.roots:
        if r is not None:
            w.node(r, w.doc["scenes"][0]["nodes"], np.eye(4))
    if state is not scene:
        w.alias_morphs(scene)
    if w.has_dibr:
        w.points(scene, allow_outside)
    if not w.doc["meshes"]:
        where = scene.path or "the scene"
        raise FormatError(f"{where}: nothing to write to glTF (no geometry pyafx draws in 3D, "
                          f"MorphShape or DIBR samples)")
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


def dumps(scene: Scene, *, format: str | None = None, allow_outside: bool = False, inline=None,
          viewer=None) -> bytes:
    """Scene → one self-contained document: GLB bytes for ``format='glb'``, else glTF
    JSON with its buffer embedded as a ``data:`` URI.

    Examples
    --------
    >>> import json, pyafx
    >>> s = pyafx.loads('''DEF M MorphShape {
    ...   baseShape Shape { geometry IndexedFaceSet {
    ...     coord Coordinate { point [0 0 0, 1 0 0, 0 1 0] } coordIndex [0 1 2 -1] } }
    ...   targetShapes [ DEF UP Shape { geometry IndexedFaceSet {
    ...     coord Coordinate { point [0 0 1, 1 0 1, 0 1 1] } coordIndex [0 1 2 -1] } } ]
    ...   weights [0.5] }''')
    >>> doc = json.loads(dumps(s))
    >>> doc["meshes"][0]["weights"], doc["meshes"][0]["extras"]["targetNames"]
    ([0.5], ['UP'])
    >>> dumps(s, format="glb")[:4]
    b'glTF'
    """
    return encode(scene, binary=format == "glb", allow_outside=allow_outside, inline=inline, viewer=viewer)[0]


def dump(scene: Scene, path: Path | str, *, format: str | None = None, allow_outside: bool = False,
         inline=None, viewer=None) -> None:
    """Write ``scene`` as ``.glb`` (one file) or ``.gltf`` (+ ``<stem>.bin`` beside it).

    ``allow_outside`` lets DIBR objects read their images outside the scene's
    folder tree (they are decoded to a POINTS primitive). ``inline``
    (``Inline node -> root nodes``, e.g. :class:`pyafx.pipeline.inline.InlineResolver`)
    writes inlined scenes in place; ``viewer``
    (:class:`~pyafx.scene.traverse.Viewer`) picks LOD levels and turns Billboards as
    seen from there (without one: LOD level 0, Billboards unturned).

    Both files are written atomically (temporary file, then rename), the
    ``.bin`` first so the ``.gltf`` never names a missing buffer.
    """
    path = Path(path)
    binary = format == "glb" if format else path.suffix.lower() == ".glb"
    bin_name = None if binary else path.with_suffix(".bin").name
    main, blob = encode(scene, binary=binary, bin_name=bin_name, allow_outside=allow_outside, inline=inline,
                        viewer=viewer)
    if blob:
        with atomic_write(path.with_suffix(".bin"), "wb") as f:
            f.write(blob)
    with atomic_write(path, "wb") as f:
        f.write(main)


__all__ = ["dump", "dumps", "encode"]
