"""What moves in a scene, for ``pyafx info``: time sensors, the ROUTE chains they drive,
and keyframed weight tracks, each with its duration.

A BT or VRML file that pyafx wrote from glTF stores a weight track as a TimeSensor →
CoordinateInterpolator → Valuator chain; reading turns the chain back into a track
(:func:`pyafx.formats.mpeg4_export.restore`), so the nodes and routes no longer sit in
the scene graph. :func:`file_contents` counts them back in, so that ``info`` says what
is in the file.
"""

from __future__ import annotations

from collections import Counter

from pyafx.scene.node import Node
from pyafx.scene.scene import Scene
from pyafx.scene.timeline import tracks

__all__ = ["file_contents", "animations"]


def _name(n: Node) -> str:
    return n.def_name or n.decl.name


def file_contents(scene: Scene) -> tuple[Counter, int]:
    """Node counts by type and the number of ROUTEs that the file holds.

    Examples
    --------
    >>> import pyafx
    >>> s = pyafx.loads('#VRML V2.0 utf8\\nDEF T TimeSensor {}\\nDEF P PositionInterpolator {}\\n'
    ...                 'ROUTE T.fraction_changed TO P.set_fraction')
    >>> counts, routes = file_contents(s)
    >>> dict(counts), routes
    ({'TimeSensor': 1, 'PositionInterpolator': 1}, 1)
    """
    counts = Counter(n.decl.name for n in scene.nodes())
    routes = len(scene.routes)
    for b in tracks(scene):
        nodes, rts = b.stored_as
        counts.update(n.decl.name for n in nodes)
        routes += len(rts)
    return counts, routes


def _chains(scene: Scene, start: Node, limit: int = 8) -> list[str]:
    """``A.f → B.g → …`` for every ROUTE path leaving ``start`` (cycles cut, ``limit`` hops)."""
    out_routes: dict[int, list] = {}
    for r in scene.routes:
        out_routes.setdefault(id(r.from_node), []).append(r)
    paths: list[str] = []

    def walk(node: Node, text: str, seen: set, depth: int) -> None:
        nxt = [r for r in out_routes.get(id(node), []) if id(r.to_node) not in seen]
        if not nxt or depth >= limit:
            if text:
                paths.append(text)
            return
        for r in nxt:
            hop = f"{_name(r.from_node)}.{r.from_field} → {_name(r.to_node)}.{r.to_field}"
            walk(r.to_node, hop if not text else f"{text} → {_name(r.to_node)}.{r.to_field}",
                 seen | {id(r.to_node)}, depth + 1)

    walk(start, "", {id(start)}, 0)
    return paths


def animations(scene: Scene) -> list[dict]:
    """Time sensors (with the chains they drive) and weight tracks, with durations.

    Returns
    -------
    list of dict
        ``{"kind": "TimeSensor", "def", "cycle_s", "loop", "chains"}`` and
        ``{"kind": "weight track", "target", "animation", "duration_s", "keys",
        "interpolation", "stored_as", "cycle_s"}`` (``stored_as``: the file's nodes as
        ``"Type DEF"``, and ``cycle_s`` its TimeSensor's cycle, or None).

    Examples
    --------
    >>> import pyafx
    >>> s = pyafx.loads('#VRML V2.0 utf8\\nDEF T TimeSensor { cycleInterval 2 loop TRUE }\\n'
    ...                 'DEF P PositionInterpolator { key [0 1] keyValue [0 0 0, 1 0 0] }\\n'
    ...                 'DEF X Transform {}\\nROUTE T.fraction_changed TO P.set_fraction\\n'
    ...                 'ROUTE P.value_changed TO X.set_translation')
    >>> a = animations(s)[0]
    >>> a["def"], a["cycle_s"], a["loop"], a["chains"]
    ('T', 2.0, True, ['T.fraction_changed → P.set_fraction → X.translation'])
    """
    out: list[dict] = []
    for n in scene.nodes():
        if n.decl.name == "TimeSensor":
            out.append({"kind": "TimeSensor", "def": n.def_name, "cycle_s": float(n.get("cycleInterval")),
                        "loop": bool(n.get("loop")), "chains": _chains(scene, n)})
    for b in tracks(scene):
        t = b.track.times_s
        nodes, _ = b.stored_as
        out.append({"kind": "weight track", "target": _name(b.target), "animation": b.animation,
                    "duration_s": float(t[-1]) if len(t) else 0.0, "keys": int(len(t)),
                    "interpolation": b.track.interpolation,
                    "stored_as": [f"{n.decl.name} {_name(n)}" for n in nodes] or None,
                    "cycle_s": next((float(n.get("cycleInterval")) for n in nodes
                                     if n.decl.name == "TimeSensor"), None)})
    return out
