"""X3D XML encoding (ISO/IEC 19776-1, ``.x3d``): read and write.

The same scene model as X3D classic (``.x3dv``): ``<X3D profile version>``, a
``<head>`` with ``component`` and ``meta``, and a ``<Scene>`` holding nodes
(:mod:`.xml_nodes`: fields as attributes, child nodes placed by
``containerField``), ``ROUTE`` elements and ``ProtoDeclare``/``ProtoInstance``
(expanded at load, as the classic reader does). Parsing goes through
:mod:`.xml_safe` (no entities, no DTD fetch, depth limit).

Examples
--------
>>> s = loads('<X3D profile="Interchange" version="3.0"><Scene>'
...           '<Shape><Box size="1 2 3"/></Shape></Scene></X3D>')
>>> s.roots[0].geometry.size.tolist()
[1.0, 2.0, 3.0]
>>> loads(dumps(s)) == s
True
"""

from __future__ import annotations

import warnings
from pathlib import Path

from pyafx.base.errors import ParseError
from pyafx.base.io import atomic_write, read_bytes
from pyafx.scene.node import NODE_TYPES
from pyafx.scene.scene import Scene
from pyafx.base.recursion import recursion_room
from pyafx.formats.vrml_write import assign_names
from pyafx.formats.scene_text import gunzip
from pyafx.formats.xml_nodes import NodeReader, NodeWriter, _Scope, attr, extern_urls
from pyafx.formats.xml_safe import Element, parse_xml

#: Namespaces an ``<X3D>`` root may declare (X3D 4 defines one; older files have none).
X3D_NAMESPACES = {"http://www.web3d.org/specifications/x3d", "http://www.web3d.org/specifications/x3d-namespace"}


def loads(text: str | bytes, *, format: str | None = None, filename: str | None = None,
          allow_outside: bool = False, strict: bool = False, **_options) -> Scene:
    """Parse X3D XML text into a :class:`~pyafx.scene.scene.Scene` (``format='x3d'``).

    ``strict`` refuses unknown node types, fields and ROUTE events; by default they are
    kept with a warning each (:mod:`.vrml_unknown`)."""
    if isinstance(text, bytes) and text[:2] == b"\x1f\x8b":     # a gzip-compressed .x3d
        text = gunzip(text, filename or "<string>")
    root = parse_xml(text, filename)
    if root.tag != "X3D":
        raise ParseError(f"not an X3D document: the root element is <{root.tag}>, not <X3D>",
                         root.location(filename))
    ns = root.attrib.get("xmlns")
    if ns is not None and ns.rstrip("/") not in X3D_NAMESPACES:
        raise ParseError(f"<X3D> in namespace {ns!r}: X3D elements have no namespace or "
                         f"{sorted(X3D_NAMESPACES)[0]!r}", root.location(filename))
    scene = Scene(format="x3d", path=Path(filename) if filename else None)
    scene.x3d_version = root.attrib.get("version", "3.0")
    scene.profile = root.attrib.get("profile")
    reader = NodeReader(filename, "x3d", scene.warnings, strict=strict)
    scope = _Scope({}, routes=[])
    body = None
    for part in root.children:
        if part.tag == "head":
            _head(part, scene, filename)
        elif part.tag == "Scene":
            body = part
        else:
            raise ParseError(f"<X3D> holds <head> and <Scene>, found <{part.tag}>", part.location(filename))
    if body is None:
        raise ParseError("<X3D> has no <Scene>", root.location(filename))
    with recursion_room(4000):
        for el in body.children:
            _scene_child(reader, el, scope, scene)
    scene.routes = reader.resolve_routes(scope, scene.kept_routes)
    scene.protos.extend(reader.extern_texts)
    return scene


def _head(el: Element, scene: Scene, filename: str | None) -> None:
    for h in el.children:
        if h.tag == "component":
            scene.components.append((h.attrib.get("name", ""), h.attrib.get("level", "1")))
        elif h.tag == "meta":
            scene.metas.append((h.attrib.get("name", ""), h.attrib.get("content", "")))
        elif h.tag == "unit":
            scene.units.append((h.attrib.get("category", ""), h.attrib.get("name", ""),
                                h.attrib.get("conversionFactor", "1")))
        else:
            raise ParseError(f"<head> holds component, meta and unit, found <{h.tag}>", h.location(filename))


def _scene_child(reader: NodeReader, el: Element, scope: _Scope, scene: Scene) -> None:
    if el.tag == "ROUTE":
        scope.routes.append((el, scope))
    elif el.tag == "ProtoDeclare":
        reader.proto_declare(el, scope)
    elif el.tag == "ExternProtoDeclare":
        reader.extern_proto_declare(el, scope)
    elif el.tag in ("IMPORT", "EXPORT"):
        a = el.attrib
        what = (f"{a.get('inlineDEF', '')}.{a.get('importedDEF', '')}" if el.tag == "IMPORT"
                else a.get("localDEF", ""))
        scene.import_export.append(f"{el.tag} {what}" + (f" AS {a['AS']}" if a.get("AS") else ""))
    elif el.tag.startswith("Metadata") and el.tag not in NODE_TYPES:
        scene.warnings.append(f"{el.tag} nodes are ignored")
        reader.skipped(el, scope)
    else:
        node = reader.node(el, scope)
        if node is not None:
            scene.roots.append(node)


def _import_export_element(text: str) -> str:
    """``IMPORT I.A AS B`` / ``EXPORT A AS B`` (as the scene keeps them) → the XML element."""
    words = text.split()
    kind, what = words[0], words[1]
    as_ = f" AS={attr(words[3])}" if len(words) > 3 else ""
    if kind == "IMPORT":
        inline, _, imported = what.partition(".")
        return f"<IMPORT inlineDEF={attr(inline)} importedDEF={attr(imported)}{as_}/>"
    return f"<EXPORT localDEF={attr(what)}{as_}/>"


def load(path: Path | str, *, format: str | None = None, allow_outside: bool = False,
         **options) -> Scene:
    """Read an ``.x3d`` file."""
    path = Path(path)
    scene = loads(read_bytes(path), filename=str(path), allow_outside=allow_outside, **options)
    scene.path = path
    return scene


def dumps(scene: Scene, *, format: str | None = None) -> str:
    """The scene as X3D XML. Timed BIFS commands and weight tracks cannot be expressed
    in X3D; they are dropped with a warning (as for ``.x3dv``)."""
    version = scene.x3d_version or "3.0"
    o = ['<?xml version="1.0" encoding="UTF-8"?>\n',
         f'<!DOCTYPE X3D PUBLIC "ISO//Web3D//DTD X3D {version}//EN" '
         f'"https://www.web3d.org/specifications/x3d-{version}.dtd">\n',
         f'<X3D profile={attr(scene.profile or "Interchange")} version={attr(version)} '
         f'xmlns:xsd="http://www.w3.org/2001/XMLSchema-instance" '
         f'xsd:noNamespaceSchemaLocation="https://www.web3d.org/specifications/x3d-{version}.xsd">\n']
    if scene.components or scene.metas or scene.units:
        o.append(" <head>\n")
        for name, level in scene.components:
            o.append(f"  <component name={attr(name)} level={attr(str(level))}/>\n")
        for cat, name, factor in scene.units:
            o.append(f"  <unit category={attr(cat)} name={attr(name)} conversionFactor={attr(factor)}/>\n")
        for k, v in scene.metas:
            o.append(f"  <meta name={attr(k)} content={attr(v)}/>\n")
        o.append(" </head>\n")
    o.append(" <Scene>\n")
    w = NodeWriter("x3d", assign_names(scene))
    for root in scene.roots:
        w.node(root, 2)
    for text in scene.import_export:
        o_ = _import_export_element(text)
        w.out.append(f"  {o_}\n")
    lost = w.routes(scene.routes, 2)
    for r in scene.kept_routes:
        w.route(r, 2)
    o.extend(w.extern_declarations(extern_urls(scene.protos), 2))   # before their instances
    o.extend(w.out)
    o.append(" </Scene>\n</X3D>\n")
    if lost:
        warnings.warn(f"{len(lost)} ROUTE(s) into PROTO bodies not written ({'; '.join(lost[:2])}): "
                      f"X3D XML is written with PROTO instances expanded, so the body node they reach has no "
                      f"DEF here; .wrl / .x3dv / BT keep them", stacklevel=2)
    if w.dropped_buffers:
        warnings.warn(f"{len(w.dropped_buffers)} BIFS command buffer(s) ({', '.join(w.dropped_buffers[:3])}) "
                      f"cannot be expressed in X3D and were not written", stacklevel=2)
    if scene.weight_tracks:
        warnings.warn(f"{len(scene.weight_tracks)} weight track(s) (keyframed, e.g. from glTF) cannot "
                      f"be expressed in X3D and were not written; glTF keeps them", stacklevel=2)
    if scene.commands:
        n = sum(len(b.commands) for b in scene.commands)
        warnings.warn(f"{n} timed BIFS command(s) cannot be expressed in X3D and were not written",
                      stacklevel=2)
    return "".join(o)


def dump(scene: Scene, path: Path | str, *, format: str | None = None,
         allow_outside: bool = False) -> None:
    """Write an ``.x3d`` file atomically."""
    text = dumps(scene)
    with atomic_write(Path(path)) as f:
        f.write(text)



__all__ = ["load", "loads", "dump", "dumps"]
