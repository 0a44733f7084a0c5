"""Every "must" of docs/standard.md that can be checked without rendering.

:func:`check` returns all problems; :func:`validate` raises them together as
:class:`~pyafx.base.errors.ValidationErrors`. Each problem names the file:line:col
(when parsed from text), the node path with DEF names
(``Group.children[0]/MorphShape 'FACE'.weights``) and the rule broken.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pyafx.base.errors import PyafxError, ValidationError, ValidationErrors
from pyafx.scene.fields import values_equal
from pyafx.scene.node import Node, field_location, node_data_type_ok, out_of_place
from pyafx.scene.nodes.texture import MODE_NAMES, split_mode
from pyafx.scene.od import od_table, resolve_od_url
from pyafx.scene.scene import Scene


@dataclass
class Report:
    """The result of :func:`check`: errors (rules broken) and warnings (things not checkable)."""

    errors: list[ValidationError] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.errors


class _Checker:
    def __init__(self, scene: Scene, check_files: bool, max_pixels: int, allow_outside: bool = False):
        self.scene = scene
        self.report = Report(warnings=list(scene.warnings))
        self.check_files = check_files
        self.allow_outside = allow_outside
        self.max_pixels = max_pixels
        self.seen: set[int] = set()
        self.in_target = 0   # > 0 inside MorphShape.targetShapes (indices come from the base)
        self.decode_bytes: list[tuple[str, int]] = []   # (DIBR view, estimated decode memory)
        self.texture_problems: dict[str, list[int]] = {}  # problem → [its warning's index, more uses]
        self.od_files = od_table(scene)   # od:N URLs name these files (every OD command counted)

    def with_od_urls(self, tex: Node) -> Node:
        """``tex`` with its ``od:N`` URLs replaced by the files the OD commands name (a copy),
        so the file checks see what the renderer reads (:mod:`pyafx.scene.od`)."""
        if not self.od_files or "url" not in tex.decl.fields:
            return tex
        urls = list(tex.get("url"))
        new = [resolve_od_url(u, self.od_files) or u for u in urls]
        if new == urls:
            return tex
        copy = Node(tex.decl, tex.def_name)
        copy.values.update(tex.values)
        copy.values["url"] = new
        copy.location, copy.field_locations = tex.location, tex.field_locations
        return copy

    # ------------------------------------------------------------- helpers
    def error(self, node: Node, path: str, fname: str | None, rule: str) -> None:
        loc = field_location(node, fname)
        where = f"{path}.{fname}" if fname else path
        self.report.errors.append(ValidationError(rule, loc, where))

    # ---------------------------------------------------------------- walk
    def run(self) -> Report:
        for i, root in enumerate(self.scene.roots):
            self.visit(root, root.label() if len(self.scene.roots) == 1 else f"[{i}]/{root.label()}")
        for b in self.scene.commands:
            for c in b.commands:
                self.command(b, c)
        for r in self.scene.kept_routes:   # read liberally: the file names events no table has
            ends = [n if isinstance(n, str) else n.label() for n in (r.from_node, r.to_node)]
            problem = ValidationError(
                f"{r.reason or 'an end is an unknown node or field'}; the ROUTE is not run", r.location,
                f"ROUTE {ends[0]}.{r.from_field} TO {ends[1]}.{r.to_field}")
            if getattr(r, "inert", False):
                self.report.warnings.append(str(problem))
            else:
                self.report.errors.append(problem)
        for i, more in self.texture_problems.values():
            if more:
                self.report.warnings[i] += f" (and {more} more use(s) of it)"
        return self.report

    def check_budget(self, budget) -> None:
        """Warn when the scene's DIBR views, decoded together as a render does, would not
        fit ``budget`` (estimated from the image headers and PointTexture sizes)."""
        from pyafx.base.budget import format_bytes

        total = sum(n for _, n in self.decode_bytes)
        if self.decode_bytes and not budget.fits(total):
            where, biggest = max(self.decode_bytes, key=lambda t: t[1])
            more = f" (the largest view, {where}, needs {format_bytes(biggest)})" if len(self.decode_bytes) > 1 else ""
            self.report.warnings.append(
                f"{where if len(self.decode_bytes) == 1 else 'the DIBR views'}: cannot be decoded within "
                f"the memory budget: needs about {format_bytes(total)}{more}, the budget is "
                f"{format_bytes(budget.limit_bytes)} ({budget.origin}); raise it with {budget.option}")

    def visit(self, node: Node, path: str) -> None:
        if id(node) in self.seen:
            return
        self.seen.add(id(node))
        if node.decl.unknown:
            self.error(node, path, None, f"unknown node type {node.decl.name!r} (kept as written, not drawn)")
        for fd in node.decl.unknown_fields():
            if not node.decl.unknown and fd.name in node.values:
                self.error(node, path, fd.name, f"{node.decl.name} has no field {fd.name!r} "
                                                f"(kept as written, not used)")
        self.generic(node, path)
        rule = _RULES.get(node.decl.name)
        if rule is not None:
            rule(self, _without_unknown(node), path)
        for fname, idx, child in node.children_nodes():
            fd = node.decl.fields[fname]
            cpath = f"{path}.{fname}{'' if idx is None else f'[{idx}]'}/{child.label()}"
            if not node_data_type_ok(fd, child) and not child.decl.unknown:
                self.error(node, path, fname, f"a {child.decl.name} node cannot be a value of "
                                              f"{fname} (needs {fd.ndt})")
            inside = node.decl.name == "MorphShape" and fname == "targetShapes"
            self.in_target += inside
            self.visit(child, cpath)
            self.in_target -= inside

    def generic(self, node: Node, path: str) -> None:
        """Table-driven rules: ranges and finiteness of every numeric field."""
        for fname, v in node.values.items():
            fd = node.decl.fields.get(fname)
            if fd is None:            # a value whose declaration a copy of the node lost
                self.error(node, path, fname, f"{node.decl.name} has no field {fname!r}")
                continue
            ft = fd.type
            if ft.kind == "float":
                a = np.asarray(v, dtype=np.float64)
                if a.size and not np.all(np.isfinite(a)):
                    self.error(node, path, fname, "contains NaN or infinity")
                    continue
            if fd.range is not None and ft.numeric and ft.kind != "bool":
                a = np.asarray(v, dtype=np.float64).reshape(-1)
                if fd.enum is not None:
                    continue  # code ranges are checked by the node's own rule
                ok = fd.range.contains(a)
                if not np.all(ok):
                    bad = a[~ok][0]
                    self.error(node, path, fname, f"value {bad:g} is outside the range {fd.range}")

    # ------------------------------------------------------------ commands
    def command(self, block, c) -> None:
        if c.kind == "replace_field" and c.target is not None and c.target.decl.name == "MorphShape" \
                and c.field == "weights":
            n = len(c.target.get("targetShapes"))
            w = np.asarray(c.value)
            path = f"AT {block.time_ms:g}/REPLACE {c.target.label()}"
            if len(w) != n:
                self.report.errors.append(ValidationError(
                    f"replaces weights with {len(w)} value(s) but the MorphShape has {n} target(s)",
                    c.location, path + ".weights"))
            elif not np.all(np.isfinite(w)):
                self.report.errors.append(ValidationError("weights contain NaN or infinity",
                                                          c.location, path + ".weights"))


# ====================================================================== rules
def _morph(ck: _Checker, node: Node, path: str) -> None:
    targets = node.get("targetShapes")
    weights = node.get("weights")
    if len(weights) != len(targets):
        ck.error(node, path, "weights", f"has {len(weights)} weight(s) for {len(targets)} target "
                                        f"shape(s); there must be one weight per target")
    base = node.get("baseShape")
    if base is None:
        if targets:
            ck.error(node, path, "baseShape", "is NULL but targetShapes are given")
        return
    for i, t in enumerate(targets):
        _same_tools(ck, node, f"{path}.targetShapes[{i}]", base, t, f"targetShapes[{i}]")


def _same_tools(ck: _Checker, morph: Node, tpath: str, b: Node, t: Node, label: str) -> None:
    """A target must be built with the same node types as the base (docs/standard.md §1), with
    equal-length morphed arrays and equal non-morphable fields.

    A nested MorphShape stands for the Shape it evaluates to, so on either side it is
    compared through its baseShape (morph.py evaluates it first)."""
    if b.decl is not t.decl and "MorphShape" in (b.decl.name, t.decl.name):
        b = b.get("baseShape") if b.decl.name == "MorphShape" else b
        t = t.get("baseShape") if t.decl.name == "MorphShape" else t
        if b is None or t is None:
            return
    if b.decl is not t.decl:
        ck.error(morph, tpath.rsplit(".", 1)[0], label.split("/")[0],
                 f"{label} is a {t.decl.name} but the base there is a {b.decl.name}; targets must "
                 f"use the same node types as the base")
        return
    for fname, fd in t.decl.fields.items():
        if fd.is_event or fname not in t.values:
            continue
        tv, bv = t.values[fname], b.get(fname)
        ft = fd.type
        if ft.kind == "node":
            if ft.multi:
                if len(tv) != len(bv):
                    ck.error(morph, tpath, None, f"{label}.{fname} has {len(tv)} node(s), the base "
                                                 f"has {len(bv)}")
                    continue
                pairs = list(zip(bv, tv))
                for k, (bn, tn) in enumerate(pairs):
                    _same_tools(ck, morph, tpath, bn, tn, f"{label}.{fname}[{k}]")
            elif tv is not None:
                if bv is None:
                    ck.error(morph, tpath, None, f"{label}.{fname} is a {tv.decl.name} but the base "
                                                 f"has none there")
                else:
                    _same_tools(ck, morph, tpath, bv, tv, f"{label}.{fname}")
        elif ft.kind == "float":
            if ft.multi and len(tv) and len(tv) != len(bv):
                ck.error(morph, tpath, None, f"{label}.{fname} has {len(tv)} values, the base has "
                                             f"{len(bv)}; morphed arrays must have equal length")
        elif not values_equal(ft, tv, bv):
            ck.error(morph, tpath, None, f"{label}.{fname} differs from the base; {ft.name} fields are "
                                         f"not morphed and must be equal in every target (or absent)")


def _depth_image(ck: _Checker, node: Node, path: str) -> None:
    near, far = node.get("nearPlane"), node.get("farPlane")
    if not near < far:
        ck.error(node, path, "farPlane", f"nearPlane ({near:g}) must be less than farPlane ({far:g})")
    fov = node.get("fieldOfView")
    if not node.get("orthographic") and np.any(fov >= np.pi):
        ck.error(node, path, "fieldOfView", f"perspective view angles must be below pi, got "
                                           f"{fov[0]:g} {fov[1]:g}")
    smm = node.get("splatMinMax")
    if smm[0] > smm[1]:
        ck.error(node, path, "splatMinMax", f"min {smm[0]:g} is greater than max {smm[1]:g}")


def _simple_texture(ck: _Checker, node: Node, path: str) -> None:
    if node.get("depth") is None and node.get("texture") is None:
        ck.error(node, path, "depth", "depth is undefined: neither a depth image nor a texture "
                                      "(whose alpha would carry depth) is given")
    if node.get("splatV") is not None and node.get("splatU") is None:
        ck.error(node, path, "splatV", "splatV is given without splatU")
    if ck.check_files:
        _simple_texture_sizes(ck, node, path)


def _simple_texture_sizes(ck: _Checker, node: Node, path: str) -> None:
    from pyafx.media.images import first_existing, read_image_size

    sizes = {}
    for fname in ("texture", "depth", "normal", "splatU", "splatV"):
        tex = node.get(fname)
        if tex is None:
            continue
        if tex.decl.name == "PixelTexture":
            img = tex.get("image")
            sizes[fname] = (img.shape[1], img.shape[0])
        elif tex.decl.name == "ImageTexture":
            try:
                p = first_existing(ck.with_od_urls(tex).get("url"), ck.scene.base_dir,
                                   allow_outside=ck.allow_outside)
            except PyafxError as e:
                ck.report.warnings.append(str(ValidationError(
                    f"image not checked: {e.message}", tex.field_locations.get("url") or tex.location
                    or field_location(node, fname), f"{path}.{fname}")))
                continue
            try:
                sizes[fname] = read_image_size(p)
            except PyafxError as e:
                ck.error(node, path, fname, e.message)
    if len(set(sizes.values())) > 1:
        desc = ", ".join(f"{k} {w}x{h}" for k, (w, h) in sizes.items())
        ck.error(node, path, None, f"images must all have the same size: {desc}")
    elif sizes:
        from pyafx.base.budget import simple_texture_bytes

        w, h = next(iter(sizes.values()))
        ck.decode_bytes.append((path, simple_texture_bytes(w, h, len(sizes))))


def _point_texture(ck: _Checker, node: Node, path: str) -> None:
    from pyafx.scene.dibr_rules import LayoutError, check_layout

    w, h, bits = node.get("width"), node.get("height"), node.get("depthNbBits")
    if not 0 <= bits <= 31 or w < 1 or h < 1:
        return  # range rules already reported
    depth = node.get("depth")
    try:
        total = check_layout(depth, w, h, ck.max_pixels)
    except LayoutError as e:
        ck.error(node, path, "depth", str(e))
        return
    from pyafx.scene.dibr_rules import depth_max, depth_value_problem, split_layout

    from pyafx.base.budget import samples_bytes

    ck.decode_bytes.append((path, samples_bytes(total) + 24 * total))
    problem = depth_value_problem(*split_layout(depth, w, h, ck.max_pixels), w, depth_max(bits + 1))
    if problem:
        ck.error(node, path, "depth", problem)
    for fname, arr in (("color", node.get("color")), ("splatU", node.get("splatU")),
                       ("splatV", node.get("splatV"))):
        if len(arr) and len(arr) != total:
            ck.error(node, path, fname, f"has {len(arr)} values for {total} depth values; there must "
                                        f"be one per depth value")
    nrm = node.get("normal")
    if nrm is not None and len(nrm.get("vector")) != total:
        ck.error(node, path, "normal", f"Normal has {len(nrm.get('vector'))} vectors for {total} "
                                       f"depth values; there must be one per depth value")
    if len(node.get("splatV")) and not len(node.get("splatU")):
        ck.error(node, path, "splatV", "splatV is given without splatU")


def _appearance(ck: _Checker, node: Node, path: str) -> None:
    """Textures the renderer could not read (outside the folder tree, missing, not an
    image): the renderer's own check (formats.textures.texture_problem), as warnings —
    the shape is still drawn, without that texture."""
    if not ck.check_files:
        return
    from pyafx.media.textures import texture_problem

    tex = node.get("texture")
    stages = list(tex.get("texture")) if tex is not None and tex.decl.name == "MultiTexture" else [tex]
    for k, t in enumerate(stages):
        if t is None:
            continue
        problem = texture_problem(ck.with_od_urls(t), ck.scene.base_dir, allow_outside=ck.allow_outside,
                                  max_pixels=ck.max_pixels)
        if problem:
            if problem in ck.texture_problems:      # the same file again: counted, listed once
                ck.texture_problems[problem][1] += 1
                continue
            tpath = f"{path}.texture/{tex.label()}" + (f".texture[{k}]/{t.label()}" if t is not tex else "")
            loc = t.field_locations.get("url") or t.location or node.location
            ck.texture_problems[problem] = [len(ck.report.warnings), 0]
            ck.report.warnings.append(str(ValidationError(f"{problem}; the shape is drawn without this "
                                                          f"texture", loc, tpath)))


def _multitexture(ck: _Checker, node: Node, path: str) -> None:
    n_tex = len(node.get("texture"))
    for fname in ("mode", "source", "function", "cameraVector"):
        if len(node.get(fname)) > n_tex:
            ck.error(node, path, fname, f"has {len(node.get(fname))} entries for {n_tex} texture(s); "
                                        f"there may be at most one per texture")
    for code in node.get("mode").tolist():
        rgb, alpha = split_mode(code)
        if not (0 <= rgb < len(MODE_NAMES) and 0 <= alpha < len(MODE_NAMES)):
            ck.error(node, path, "mode", f"mode code {code} is not a MultiTexture mode (0..19, or "
                                         f"rgb + 256*(alpha+1) for separate alpha)")
    for fname, hi in (("source", 3), ("function", 2)):
        for code in node.get(fname).tolist():
            if not all(0 <= c <= hi for c in split_mode(code)):
                ck.error(node, path, fname, f"{fname} code {code} is outside 0..{hi} (or "
                                            f"rgb + 256*(alpha+1) for separate alpha)")


def _without_unknown(node: Node, depth: int = 2) -> Node:
    """``node`` as the rules read it: node fields holding nodes of a type read liberally
    or of a type the field does not allow (:func:`~pyafx.scene.node.out_of_place`) read as empty, ``depth`` levels
    down. The node itself when it holds none (the usual case: no copy)."""
    changed = {}
    for fname, v in node.values.items():
        fd = node.decl.fields.get(fname)
        if fd is None or fd.type.kind != "node":
            continue
        if isinstance(v, Node):
            new = None if out_of_place(fd, v) else (_without_unknown(v, depth - 1) if depth > 1 else v)
            if new is not v:
                changed[fname] = new
        elif isinstance(v, (list, tuple)):
            new = [_without_unknown(c, depth - 1) if depth > 1 else c
                   for c in v if not (isinstance(c, Node) and out_of_place(fd, c))]
            if len(new) != len(v) or any(a is not b for a, b in zip(new, v)):
                changed[fname] = new
    if not changed:
        return node
    copy = Node(node.decl, node.def_name)
    copy.values = {**node.values, **changed}
    copy.field_locations = node.field_locations
    copy.location = node.location
    return copy


def _known(node: Node | None) -> Node | None:
    """``node`` unless it is of a type read liberally (its fields are kept as text)."""
    return node if node is not None and not node.decl.unknown else None


def _indexed(ck: _Checker, node: Node, path: str) -> None:
    """Index fields must point inside their arrays (a morph target's come from its base)."""
    if ck.in_target:
        return
    coord = _known(node.get("coord"))
    n_pts = len(coord.get("point")) if coord is not None else 0
    pairs = [("coordIndex", n_pts, True)]
    for prop, arr_field, idx_field in (("color", "color", "colorIndex"), ("normal", "vector", "normalIndex"),
                                       ("texCoord", "point", "texCoordIndex")):
        if prop not in node.decl.fields or idx_field not in node.decl.fields:
            continue
        pn = _known(node.get(prop))
        if pn is None or arr_field not in pn.decl.fields:
            continue
        pairs.append((idx_field, len(pn.get(arr_field)), False))
    for fname, n, required in pairs:
        idx = node.get(fname)
        if not len(idx):
            continue
        vals = idx[idx >= 0]
        if vals.size and vals.max() >= n:
            k = int(np.argmax(idx >= n))
            ck.error(node, path, fname, f"{fname}[{k}] = {int(idx[k])} is out of range: there are {n} "
                                        f"values to index")


def _faces_and_last_vertex(ci: np.ndarray) -> tuple[int, int]:
    """Number of faces (polylines) of a coordIndex and the position of its last vertex + 1."""
    if not len(ci):
        return 0, 0
    ends = np.flatnonzero(ci < 0)
    n = len(ends) + (1 if ci[-1] >= 0 else 0)
    last = int(np.flatnonzero(ci >= 0)[-1]) + 1 if np.any(ci >= 0) else 0
    return n, last


def _attribute_counts(ck: _Checker, node: Node, path: str) -> None:
    """Colours, normals and texture coordinates must cover what the indices ask of them
    (VRML97 §6.23/§6.24/§6.36, the four per-vertex / per-face cases): what render needs."""
    if ck.in_target:
        return
    coord = node.get("coord")
    n_pts = len(coord.get("point")) if coord is not None and "point" in coord.decl.fields else 0
    if node.type_name == "PointSet":
        col = node.get("color")
        if col is not None and "color" in col.decl.fields and 0 < len(col.get("color")) < n_pts:
            ck.error(node, path, "color", f"has {len(col.get('color'))} colours for {n_pts} points; "
                                          f"a PointSet needs one colour per point")
        return
    ci = np.asarray(node.get("coordIndex"), np.int64)
    n_faces, last = _faces_and_last_vertex(ci)
    line = node.type_name == "IndexedLineSet"
    props = [("color", "color", "colorIndex", "colorPerVertex")]
    if not line:
        props += [("normal", "vector", "normalIndex", "normalPerVertex"),
                  ("texCoord", "point", "texCoordIndex", None)]
    for prop, arr_field, idx_field, per_field in props:
        pn = node.get(prop)
        if pn is None or arr_field not in pn.decl.fields or prop not in node.decl.fields:
            continue
        n_vals = len(pn.get(arr_field))
        if n_vals == 0 and prop != "texCoord":
            continue
        idx = np.asarray(node.get(idx_field), np.int64)
        per_vertex = True if per_field is None else bool(node.get(per_field))
        unit = "polyline" if line else "face"
        if per_vertex and len(idx) and len(idx) < last:
            ck.error(node, path, idx_field, f"has {len(idx)} entries but coordIndex has {last}; "
                                            f"per-vertex {idx_field} must be as long as coordIndex")
        elif per_vertex and not len(idx) and len(ci) and ci.max(initial=-1) >= n_vals:
            ck.error(node, path, prop, f"{prop} has {n_vals} values but coordIndex uses index "
                                       f"{int(ci.max())} and no {idx_field} is given")
        elif not per_vertex and len(idx) and len(idx) < n_faces:
            ck.error(node, path, idx_field, f"has {len(idx)} entries for {n_faces} {unit}s; "
                                            f"per-{unit} {idx_field} needs one per {unit}")
        elif not per_vertex and not len(idx) and n_vals < n_faces:
            ck.error(node, path, prop, f"has {n_vals} values for {n_faces} {unit}s; per-{unit} "
                                       f"{prop} without {idx_field} needs one per {unit}")


def _mesh(ck: _Checker, node: Node, path: str) -> None:
    _indexed(ck, node, path)
    _attribute_counts(ck, node, path)


_RULES = {
    "Appearance": _appearance,
    "MorphShape": _morph,
    "DepthImageV2": _depth_image,
    "SimpleTextureV2": _simple_texture,
    "PointTextureV2": _point_texture,
    "MultiTexture": _multitexture,
    "IndexedFaceSet": _mesh,
    "IndexedLineSet": _mesh,
    "PointSet": _attribute_counts,
}


def check(scene: Scene, *, check_files: bool = True, max_pixels: int | None = None,
          allow_outside: bool = False, max_memory=None) -> Report:
    """All rule violations of ``scene`` (does not raise).

    Parameters
    ----------
    check_files : bool
        Read image headers to compare SimpleTextureV2 image sizes.
    max_pixels : int, optional
        PointTextureV2 width·height limit.
    allow_outside : bool or Path
        Let ``check_files`` read images outside the scene's folder tree (a folder:
        inside that tree).
    max_memory : int, str or Budget, optional
        The memory budget a decode would get (default: a share of the available
        memory, :mod:`pyafx.base.budget`); a scene whose DIBR views would not fit it gets
        a warning.

    Examples
    --------
    >>> import pyafx
    >>> s = pyafx.loads('Group { children [ MorphShape { weights [1] } ] }', "bt")
    >>> for e in check(s).errors:
    ...     print(e)
    <string>:1:33: Group.children[0]/MorphShape.weights: has 1 weight(s) for 0 target shape(s); there must be one weight per target
    """
    from pyafx.scene.dibr_rules import DEFAULT_MAX_PIXELS

    from pyafx.base.budget import Budget

    ck = _Checker(scene, check_files, max_pixels or DEFAULT_MAX_PIXELS, allow_outside)
    report = ck.run()
    ck.check_budget(Budget.of(max_memory))
    return report


def validate(scene: Scene, **options) -> Report:
    """Raise :class:`~pyafx.base.errors.ValidationErrors` listing every problem; return the report if none."""
    rep = check(scene, **options)
    if rep.errors:
        raise ValidationErrors(rep.errors)
    return rep
