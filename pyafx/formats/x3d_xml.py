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
from pyafx.scene.scene import Scene
from pyafx.formats.vrml import _recursion_room
from pyafx.formats.vrml_write import assign_names
from pyafx.formats.xml_nodes import NodeReader, NodeWriter, _Scope, attr
from pyafx.formats.xml_safe import Element, parse_xml

#: Namespaces an ``<X3D>`` root may declare (X3D 4 defines one; older files have none).
X3D_NAMESPACES = {"http://www.web3d.org/specifications/x3d", "http://www.web3d.org/specifications/x3d-namespace"}


def loads(text: str | bytes, *, format: str | None = None, filename: str | None = None,
          allow_outside: bool = False, **_options) -> Scene:
    """Parse X3D XML text into a :class:`~pyafx.scene.scene.Scene` (``format='x3d'``)."""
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
    reader = NodeReader(filename, "x3d", scene.warnings)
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
    with _recursion_room(4000):
        for el in body.children:
            _scene_child(reader, el, scope, scene)
    scene.routes = reader.resolve_routes(scope)
    return scene


def _head(el: Element, scene: Scene, filename: str | None) -> None:
    for h in el.children:
        if h.tag == "component":
            scene.components.append((h.attrib.get("name", ""), h.attrib.get("level", "1")))
        elif h.tag == "meta":
            scene.metas.append((h.attrib.get("name", ""), h.attrib.get("content", "")))
        elif h.tag == "unit":
            scene.warnings.append("unit statements are ignored")
        else:
            raise ParseError(f"<head> holds component, meta and unit, found <{h.tag}>", h.location(filename))


def _scene_child(reader: NodeReader, el: Element, scope: _Scope, scene: Scene) -> None:
    if el.tag == "ROUTE":
        scope.routes.append((el, scope))
    elif el.tag == "ProtoDeclare":
        reader.proto_declare(el, scope)
    elif el.tag in ("IMPORT", "EXPORT"):
        scene.warnings.append(f"{el.tag} statements are ignored")
    elif el.tag.startswith("Metadata"):
        scene.warnings.append(f"{el.tag} nodes are ignored")
    else:
        node = reader.node(el, scope)
        if node is not None:
            scene.roots.append(node)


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
    if scene.components or scene.metas:
        o.append(" <head>\n")
        for name, level in scene.components:
            o.append(f"  <component name={attr(name)} level={attr(str(level))}/>\n")
        for k, v in scene.metas:
            o.append(f"  <meta name={attr(k)} content={attr(v)}/>\n")
        o.append(" </head>\n")
    o.append(" <Scene>\n")
    w = NodeWriter("x3d", assign_names(scene))
    for root in scene.roots:
        w.node(root, 2)
    for r in scene.routes:
        w.route(r, 2)
    o.extend(w.out)
    o.append(" </Scene>\n</X3D>\n")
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
