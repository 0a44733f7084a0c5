"""MPEG-4 object descriptors as a text scene gives them: ``od:N`` URLs → media files.

An MPEG-4 scene names its media indirectly. A url field holds ``"od:10"`` (or, as
GPAC also writes, the bare number ``"10"``, optionally followed by ``#segment``);
the scene's object-descriptor stream says what object descriptor 10 is. In BT
and XMT text that stream is written as ``UPDATE OD [ ObjectDescriptor {...} ]``
commands, and when the media are separate files each ES descriptor names one with
``muxInfo MuxInfo { fileName "logo.jpg" }`` (GPAC's ``MP4Box -mp4`` reads the same
field to import the file). An ObjectDescriptor may also carry a ``URLstring``.

The path is resolved by the caller, like any other URL: relative to the scene's
folder and under the folder rule (:func:`pyafx.media.images.resolve_url`). An
``od:`` URL is no network access.

The pieces, usable on their own (the MP4 reader turns its decoded descriptors into
the same BT :class:`~pyafx.scene.scene.Descriptor` trees with ``bt_od``):

* :func:`od_ref` — the object descriptor id a URL names, if any;
* :func:`od_files` — object descriptor id → the files its descriptors name;
* :func:`od_table` — that table for a scene at a time (its OD commands applied);
* :func:`resolve_od_url` — one URL through a table.

:func:`pyafx.scene.timeline.scene_at` applies it, so every renderer input (textures,
movies, sounds, Inline) sees plain file names while the loaded scene keeps its
``od:`` URLs for writing back.
"""

from __future__ import annotations

import re
from typing import Iterable

from pyafx.scene.scene import Descriptor, Scene

_OD_URL = re.compile(r"^\s*od:(?://)?(\d+)(#.*)?\s*$", re.IGNORECASE)
_BARE = re.compile(r"^\s*(\d+)(#.*)?\s*$")


def od_ref(url: str, *, bare_numbers: bool = True) -> tuple[int, str] | None:
    """``(od id, '#fragment' or '')`` when ``url`` names an object descriptor, else None.

    Examples
    --------
    >>> od_ref("od:10"), od_ref("8#Begin"), od_ref("logo.jpg")
    ((10, ''), (8, '#Begin'), None)
    >>> od_ref("5", bare_numbers=False) is None
    True
    """
    m = _OD_URL.match(url) or (_BARE.match(url) if bare_numbers else None)
    if m is None:
        return None
    return int(m.group(1)), m.group(2) or ""


def _text(v) -> str | None:
    """A descriptor token as text (BT keeps the quotes of a string token)."""
    if v is None or isinstance(v, (list, Descriptor)):
        return None
    s = str(v).strip()
    if len(s) >= 2 and s[0] == s[-1] == '"':
        s = s[1:-1].replace('\\"', '"').replace("\\\\", "\\")
    return s or None


def _int(v) -> int | None:
    s = _text(v)
    try:
        return int(s, 0) if s is not None else None
    except ValueError:
        return None


def _es_files(es_list) -> list[str]:
    files = []
    for es in es_list if isinstance(es_list, list) else [es_list]:
        if not isinstance(es, Descriptor):
            continue
        mux = es.get("muxInfo")
        mux = mux[0] if isinstance(mux, list) and mux else mux
        name = _text(mux.get("fileName")) if isinstance(mux, Descriptor) else None
        if name is None:
            name = _text(es.get("URLstring"))
        if name is not None:
            files.append(name)
    return files


def od_files(descriptors: Iterable[Descriptor]) -> dict[int, list[str]]:
    """Object descriptor id → the files it names: its ``URLstring``, then each ES
    descriptor's ``muxInfo fileName`` in order (empty when the media are in the stream).

    Examples
    --------
    >>> mux = Descriptor("MuxInfo", [("fileName", '"logo.jpg"')])
    >>> es = Descriptor("ES_Descriptor", [("ES_ID", "10"), ("muxInfo", mux)])
    >>> od_files([Descriptor("ObjectDescriptor", [("objectDescriptorID", "5"), ("esDescr", [es])])])
    {5: ['logo.jpg']}
    """
    table: dict[int, list[str]] = {}
    for d in descriptors:
        if not isinstance(d, Descriptor):
            continue
        od_id = _int(d.get("objectDescriptorID", d.get("ODID")))
        if od_id is None:
            continue
        files = [u for u in [_text(d.get("URLstring"))] if u]
        table[od_id] = files + _es_files(d.get("esDescr", []))
    return table


def od_table(scene: Scene, time_s: float | None = None) -> dict[int, list[str]]:
    """The object descriptors of ``scene`` at ``time_s`` (None: every block): its
    ``UPDATE OD`` / ``REMOVE OD`` / ``UPDATE ESD`` / ``REMOVE ESD`` commands in order.

    Examples
    --------
    >>> import pyafx
    >>> s = pyafx.loads('Group {} AT 0 { UPDATE OD [ ObjectDescriptor { objectDescriptorID 3 '
    ...                 'esDescr [ ES_Descriptor { ES_ID 1 muxInfo MuxInfo { fileName "a.png" } } ] } ] }',
    ...                 format="bt")
    >>> od_table(s)
    {3: ['a.png']}
    """
    table: dict[int, list[str]] = {}
    for block in scene.commands:
        if time_s is not None and block.time_ms > 1000.0 * time_s:
            continue
        for c in block.commands:
            if c.kind == "od_update":
                table.update(od_files(c.value))
            elif c.kind == "od_remove":
                for v in c.value if isinstance(c.value, list) else [c.value]:
                    i = _int(v)
                    if i is not None:
                        table.pop(i, None)
            elif c.kind == "esd_update":
                i = _int(c.route_name)
                if i is not None:
                    table[i] = table.get(i, []) + _es_files(c.value)
    return table


def resolve_od_url(url: str, table: dict[int, list[str]]) -> str | None:
    """The file an ``od:`` URL (or bare OD number) stands for: its first named file with
    the URL's ``#fragment``; None when the URL names no OD, or one with no file.

    Examples
    --------
    >>> resolve_od_url("od:5", {5: ["logo.jpg"]}), resolve_od_url("5#x", {5: ["v.mp4"]})
    ('logo.jpg', 'v.mp4#x')
    >>> resolve_od_url("logo.jpg", {5: ["v.mp4"]}) is None
    True
    """
    ref = od_ref(url)
    if ref is None or not table.get(ref[0]):
        return None
    return table[ref[0]][0] + ref[1]
