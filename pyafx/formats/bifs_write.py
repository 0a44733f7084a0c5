"""Scenes → MP4 files with a BIFS scene stream (``pyafx convert scene.bt scene.mp4``).

The scene is first put in the form MPEG-4 takes (:func:`~pyafx.formats.mpeg4_export.prepare`:
one top node, X3D-only parts converted), then:

1. **Ids.** Every node that is DEFined, shared, or named by a command or ROUTE gets a
   node id. When every such name is MP4Box's ``N<id>`` (a scene decoded from an MP4
   without names) the ids are those numbers and no names are coded; otherwise ids
   follow the scene order and ``useNames`` codes the names. ROUTE names alike (``R<id>``).
2. **Access units.** The SceneReplace (with the scene's ROUTEs) is the first AU, a
   random access point; each command block (``AT t { ... }``) is an AU at its time,
   a RAP when the block is one (``RAP AT``). OD commands (``UPDATE OD``) go to the
   object-descriptor stream at their block's time.
3. **BIFSConfig** version 1, or 2 when a node needs a version-2+ table (the AFX
   nodes); node/route id bits from the ids; pixel metric and size from the scene's IOD.
4. **Media.** An ES_Descriptor whose ``muxInfo`` names a JPEG/PNG file, or a track of
   an MP4 file (``file.mp4#ID``, as a decoded MP4 names its own media), becomes a
   track of the output, referenced from the OD by ``ES_ID_Ref`` (``mpod``).
5. **The file** (:mod:`pyafx.formats.mp4_write`): IOD, BIFS track, OD track, media tracks.

Examples
--------
>>> import pyafx
>>> s = pyafx.loads("Group { children [ Shape { geometry Box { size 1 2 3 } } ] }")
>>> back = pyafx.formats.bifs.loads(dumps(s))
>>> back == s, back.roots[0].children[0].geometry.size.tolist()
(True, [1.0, 2.0, 3.0])
"""

from __future__ import annotations

import re
from functools import lru_cache
from dataclasses import dataclass, field
from pathlib import Path

from pyafx.base.errors import FormatError
from pyafx.base.io import atomic_write
from pyafx.scene.node import Node
from pyafx.scene.nodes import mpeg4_generated as gen
from pyafx.scene.scene import Command, Descriptor, Route, Scene
from pyafx.formats.bifs.descriptors import MP4_OD_TAG, OD_TAG, BifsConfig, EsDescriptor, ObjectDescriptor
from pyafx.formats.bifs.descriptors_write import (bifs_config_bytes, es_descriptor_bytes, esd_remove_bytes,
                                                  esd_update_bytes, iod_bytes, od_remove_bytes, od_update_bytes)
from pyafx.formats.bifs.encoder import BifsEncoder, EncodeError
from pyafx.formats.bifs.proto_encode import (ProtoEncodeError, ProtoPlan, coded_children, command_target,
                                             instance_values, plan_protos, route_ends)
from pyafx.formats.bifs.tables import bit_size
from pyafx.formats.mp4_write import OutSample, OutTrack, dumps_movie, mp4s_entry, visual_entry

_OD_KINDS = ("od_update", "od_remove", "esd_update", "esd_remove")
_IMAGE_OTI = {".jpg": 0x6C, ".jpeg": 0x6C, ".png": 0x6D}


@dataclass
class _Plan:
    ids: dict[int, int] = field(default_factory=dict)
    names: dict[int, str] = field(default_factory=dict)
    route_ids: dict[str, int] = field(default_factory=dict)
    use_names: bool = False
    node_bits: int = 0
    route_bits: int = 0
    routes: list[Route] = field(default_factory=list)     # the scene's ROUTEs written
    dropped_routes: int = 0
    defs: dict[str, Node] = field(default_factory=dict)   # DEF name → node (SFAttrRef)


def _text(v) -> str:
    s = str(v).strip()
    return s[1:-1] if len(s) >= 2 and s[0] == s[-1] == '"' else s


def _int(v, default: int = 0) -> int:
    try:
        return int(str(v).strip().strip('"'), 0)
    except (TypeError, ValueError):
        return default


def _walk_commands(commands: list[Command], visit_node, visit_route, visible=None) -> None:
    for c in commands:
        target = command_target(c, visible)[0] if visible else c.target
        if target is not None:
            visit_node(target, True)
        for ref in (c.index_from, c.value_from):     # XREPLACE names these by node id too
            if ref is not None:
                visit_node(ref[0], True)
        v = c.value
        if isinstance(v, Node):
            visit_node(v, False)
        elif isinstance(v, Route):
            visit_route(v)
        elif isinstance(v, list):
            for x in v:
                if isinstance(x, Node):
                    visit_node(x, False)


def _linking_fields(decl, rows: dict[int, dict]) -> dict[str, str]:
    """``name → "sf" | "mf" | "commands"`` of ``decl``'s node-valued and command-buffer
    fields: what a walk of the graph follows (``rows``: the walk's cache, id(declaration)
    → its fields; the declarations outlive the walk)."""
    got = rows.get(id(decl))
    if got is None:
        got = rows[id(decl)] = {
            name: ("mf" if fd.type.multi else "sf") if fd.type.kind == "node" else "commands"
            for name, fd in decl.fields.items() if fd.type.kind in ("node", "commands")}
    return got


def plan_ids(scene: Scene, use_names: bool | None = None, routes: list[Route] | None = None,
             protos: ProtoPlan | None = None) -> _Plan:
    """Node and route ids (and whether names are coded) for the scene's stream
    (``routes``: the scene's ROUTEs to write, default all; ``protos``: the scene's PROTOs,
    whose instances are coded by their field values, not their expansion)."""
    visible = protos.names if protos is not None else {}
    seen: dict[int, Node] = {}
    order: list[Node] = []
    need: set[int] = set()
    decl_rows: dict[int, dict] = {}
    routes = list(scene.routes if routes is None else routes)
    route_names: list[str] = []

    def visit(node: Node, named: bool) -> None:
        stack = [node]
        if named:
            need.add(id(node))
        while stack:
            n = stack.pop()
            key = id(n)
            if key in seen:
                need.add(key)
                continue
            seen[key] = n
            order.append(n)
            if n.def_name:
                need.add(key)
            kids = []
            if visible and instance_values(n, visible) is not None:
                stack.extend(reversed(coded_children(n, visible)))
                continue
            links = decl_rows.get(id(n.decl))
            if links is None:
                links = _linking_fields(n.decl, decl_rows)
            for fname, v in (n.values.items() if links else ()):   # (in the order they were set)
                kind = links.get(fname)
                if kind is None:
                    continue
                if kind == "mf":
                    kids.extend(v)
                elif kind == "sf":
                    if v is not None:
                        kids.append(v)
                elif isinstance(v, list):
                    _walk_commands([c for c in v if isinstance(c, Command)], visit, visit_route, visible)
            stack.extend(reversed(kids))

    command_routes: list[Route] = []    # (ROUTEs that commands insert or replace: ids, not scene ROUTEs)

    def visit_route(r: Route) -> None:
        command_routes.append(r)

    for root in scene.roots:
        visit(root, False)
    if visible:     # ROUTEs on an instance's own field are coded on the instance
        routes = [Route(*(route_ends(r, visible)[0] + route_ends(r, visible)[1]), name=r.name)
                  for r in routes]
    graph = set(seen)
    kept = [r for r in routes if id(r.from_node) in graph and id(r.to_node) in graph]
    dropped = len(routes) - len(kept)
    routes = list(kept)
    # (the loop over routes below runs after the commands' walk: its ROUTEs are in command_routes)
    for b in scene.commands:
        _walk_commands(b.commands, visit, visit_route, visible)
        for c in b.commands:
            if c.route_name and c.kind in ("delete_route", "replace_route"):
                route_names.append(c.route_name)
    for r in routes + command_routes:
        for end in (r.from_node, r.to_node):
            if isinstance(end, Node):
                need.add(id(end))
                if id(end) not in seen:
                    visit(end, True)
        if r.name:
            route_names.append(r.name)
    plan = _Plan(routes=kept, dropped_routes=dropped)
    plan.defs = {n.def_name: n for n in order if n.def_name}
    needed = [n for n in order if id(n) in need]
    nums = [re.fullmatch(r"N(\d+)", n.def_name or "") for n in needed]
    numbered = all(m is not None for m in nums) and len({int(m.group(1)) for m in nums}) == len(needed)
    rnames = list(dict.fromkeys(route_names))
    rnums = [re.fullmatch(r"R(\d+)", n) for n in rnames]
    rnumbered = all(rnums) and len({int(m.group(1)) for m in rnums}) == len(rnames)
    plan.use_names = (not (numbered and rnumbered)) if use_names is None else bool(use_names)
    if numbered:
        plan.ids = {id(n): int(m.group(1)) for n, m in zip(needed, nums)}
    else:
        plan.ids = {id(n): i for i, n in enumerate(needed)}
    plan.names = {id(n): n.def_name for n in needed if n.def_name}
    plan.route_ids = ({n: int(m.group(1)) for n, m in zip(rnames, rnums)} if rnumbered
                      else {n: i for i, n in enumerate(rnames)})
    top = max(plan.ids.values(), default=-1)
    plan.node_bits = bit_size(top + 1) if plan.ids else 0
    if plan.node_bits > 31:
        raise EncodeError(f"DEF id space overflow: node id {top} needs {plan.node_bits} bits, "
                          "BIFSConfig's nodeIDbits holds at most 31")
    rtop = max(plan.route_ids.values(), default=0)
    plan.route_bits = bit_size(rtop)
    if plan.route_bits > 31:
        raise EncodeError(f"ROUTE id space overflow: route id {rtop} needs more than 31 bits")
    return plan


def _iod_config(scene: Scene) -> tuple[dict[str, int], Descriptor | None, int, int, bool]:
    """Profiles, the BIFSConfig descriptor, the BIFS / OD ES ids of the scene's IOD and
    whether it lists the OD stream."""
    profiles = {"OD": 0xFE, "scene": 0xFE, "audio": 0xFF, "visual": 0xFF, "graphics": 0xFE}
    keys = {"odprofilelevelindication": "OD", "sceneprofilelevelindication": "scene",
            "audioprofilelevelindication": "audio", "visualprofilelevelindication": "visual",
            "graphicsprofilelevelindication": "graphics"}
    cfg, bifs_id, od_id, od_listed = None, 1, 2, False
    iod = scene.iod
    if iod is None:
        return profiles, cfg, bifs_id, od_id, od_listed
    for k, v in iod.items:
        if k.lower() in keys:
            profiles[keys[k.lower()]] = _int(v, 0xFE) & 0xFF
    esds = iod.get("esDescr") or []
    for es in esds if isinstance(esds, list) else [esds]:
        if not isinstance(es, Descriptor):
            continue
        dec = es.get("decConfigDescr")
        st = _int(dec.get("streamType")) if isinstance(dec, Descriptor) else 0
        esid = _int(es.get("ES_ID"), 0)
        if st == 3:
            bifs_id = esid or bifs_id
            dsi = dec.get("decSpecificInfo")
            if isinstance(dsi, Descriptor):
                cfg = dsi
        elif st == 1:
            od_id = esid or od_id
            od_listed = True
    if od_id == bifs_id:
        od_id = bifs_id + 1
    return profiles, cfg, bifs_id, od_id, od_listed


def _timescale(times_ms: list[float]) -> int:
    return 1000 if all(float(t).is_integer() for t in times_ms) else 1_000_000


class _Media:
    """The media tracks the OD stream's ES descriptors import (muxInfo)."""

    def __init__(self, scene: Scene, taken: set[int], warnings: list[str], allow_outside: bool,
                 bifs_id: int = 1):
        self.scene = scene
        self.bifs_id = bifs_id
        self.taken = taken
        self.tracks: list[OutTrack] = []
        self.by_es: dict[int, int] = {}        # ES_ID → mpod index (1-based)
        self.warnings = warnings
        self.allow_outside = allow_outside
        self._movies: dict[Path, object] = {}

    def add_stream(self, es_id: int, track: OutTrack) -> None:
        """A stream pyafx writes itself (a second scene stream): ODs naming ``es_id`` reference it."""
        self.tracks.append(track)
        self.by_es[es_id] = len(self.tracks)

    def _resolve(self, name: str) -> Path | None:
        """The media file ``name`` names, inside the scene's folder unless ``allow_outside``."""
        from pyafx.base.errors import AccessError
        from pyafx.media.images import resolve_url
        try:
            p = resolve_url(name, self.scene.base_dir, allow_outside=self.allow_outside)
        except AccessError as e:
            self.warnings.append(f"muxInfo: {e}; its stream is not imported")
            return None
        return p if p.is_file() else None

    def track_for(self, es: Descriptor) -> int | None:
        """The mpod index of the track ``es`` imports (None: nothing to import)."""
        esid = _int(es.get("ES_ID"), 0)
        if esid in self.by_es:
            return self.by_es[esid]
        mux = es.get("muxInfo")
        if not isinstance(mux, Descriptor) or not mux.get("fileName"):
            return None
        fname = _text(mux.get("fileName"))
        base, _, num = fname.partition("#")
        path = self._resolve(base)
        if path is None:
            if not any(fname in w or base in w for w in self.warnings):
                self.warnings.append(f"muxInfo {fname!r}: no such file beside the scene; its stream is not imported")
            return None
        dec = es.get("decConfigDescr")
        dec = dec if isinstance(dec, Descriptor) else Descriptor("DecoderConfigDescriptor")
        if esid == 0 or esid in self.taken:
            esid = max(self.taken) + 1
        suffix = path.suffix.lower()
        if suffix in _IMAGE_OTI:
            track = self._from_image(path, esid, dec)
        elif suffix in (".mp4", ".m4a", ".m4v", ".3gp"):
            track = self._from_movie(self._movie(path), num, esid, f"{path.name}#{num}")
        else:
            from pyafx.base.errors import ResourceError
            from pyafx.formats.mp4 import loads_movie
            from pyafx.media.remux import remux_to_mp4
            try:
                movie = loads_movie(remux_to_mp4(path), f"{path.name} (remuxed)")
            except (ResourceError, FormatError) as e:
                self.warnings.append(f"muxInfo {fname!r}: {e}; its stream is not imported")
                return None
            track = self._from_movie(movie, "", esid, path.name)
        if track is None:
            return None
        limit_ms = _int(mux.get("duration"), 0)
        if limit_ms > 0 and len(track.samples) > 1 and suffix not in _IMAGE_OTI:
            track.samples = _first_ms(track.samples, limit_ms * track.timescale / 1000)
        ocr = _int(es.get("OCR_ES_ID"), 0)
        if ocr and ocr != self.bifs_id:
            # a clock other than the scene's (often the stream's own): the track's 'sync' reference
            track.tref["sync"] = [esid if ocr == _int(es.get("ES_ID"), 0) else ocr]
        self.taken.add(esid)
        self.tracks.append(track)
        self.by_es[_int(es.get("ES_ID"), esid)] = len(self.tracks)
        return len(self.tracks)

    def _es(self, esid: int, dec: Descriptor, oti: int, st: int, sizes: list[int], dur_s: float,
            dsi: bytes = b"") -> bytes:
        info = dec.get("decSpecificInfo")
        if isinstance(info, Descriptor) and info.get("info"):
            dsi = bytes(int(h, 16) for h in _text(info.get("info")).split("%") if h)
        total = sum(sizes)
        rate = int(total * 8 / dur_s) if dur_s > 0 else total * 8
        es = EsDescriptor(0, object_type=_int(dec.get("objectTypeIndication"), oti) or oti,
                          stream_type=_int(dec.get("streamType"), st) or st,
                          buffer_size=_int(dec.get("bufferSizeDB"), max(sizes, default=0)),
                          max_bitrate=_int(dec.get("maxBitrate"), rate),
                          avg_bitrate=_int(dec.get("avgBitrate"), rate), decoder_specific=dsi)
        return es_descriptor_bytes(es)

    def _from_image(self, path: Path, esid: int, dec: Descriptor) -> OutTrack | None:
        oti = _IMAGE_OTI.get(path.suffix.lower())
        if oti is None:
            self.warnings.append(f"{path.name}: only JPEG and PNG files are imported as tracks")
            return None
        data = path.read_bytes()
        width = height = 0
        try:
            from PIL import Image
            with Image.open(path) as im:
                width, height = im.size
        except Exception:   # the size is informative only
            pass
        es = self._es(esid, dec, oti, 4, [len(data)], 1.0)
        return OutTrack(esid, "vide", 1000, visual_entry(es, width, height), [OutSample(data, 0)],
                        media="vmhd", name=f"*{path.name}", width=width, height=height)

    def _movie(self, path: Path):
        from pyafx.formats.mp4 import load_movie
        if path not in self._movies:
            self._movies[path] = load_movie(path)
        return self._movies[path]

    def _from_movie(self, movie, num: str, esid: int, label: str) -> OutTrack | None:
        """Track ``num`` of a parsed movie (its first media track when ``num`` is empty),
        copied: the sample entry as stored, the samples with their times and sync flags."""
        if num.isdigit():
            t = movie.track(int(num))
        else:
            t = next((x for x in movie.tracks if x.handler in ("vide", "soun", "text", "sbtl")), None)
        if t is None or not t.entry_raw:
            self.warnings.append(f"{label}: no such media track; not imported")
            return None
        kind = {"vide": "vmhd", "soun": "smhd"}.get(t.handler, "nmhd")
        samples = [OutSample(s.data, round(s.dts_s * t.timescale), s.sync) for s in t.samples]
        return OutTrack(esid, t.handler, t.timescale, t.entry_raw, samples, media=kind, name=f"*{label}",
                        width=t.tk_width or t.width, height=t.tk_height or t.height)


def _first_ms(samples: list[OutSample], limit_ticks: float) -> list[OutSample]:
    """MuxInfo ``duration``: the samples that end by ``limit_ticks`` (as MP4Box imports
    them; a sample ends where the next one starts, the last one a step after it).

    >>> [s.dts for s in _first_ms([OutSample(b"", 40 * i) for i in range(10)], 130)]
    [0, 40, 80]
    """
    ends = [b.dts for b in samples[1:]] + [2 * samples[-1].dts - samples[-2].dts]
    return [x for x, e in zip(samples, ends) if e <= limit_ticks] or samples[:1]


def _es_list(esds, media: "_Media") -> list[EsDescriptor]:
    """ES_Descriptors as BT has them → ES_ID_Refs to imported tracks, else full descriptors."""
    out = []
    for es in esds if isinstance(esds, list) else [esds]:
        if not isinstance(es, Descriptor):
            continue
        ref = media.track_for(es)
        if ref is not None:
            out.append(EsDescriptor(0, ref_index=ref))
            continue
        dec = es.get("decConfigDescr")
        dec = dec if isinstance(dec, Descriptor) else Descriptor("DecoderConfigDescriptor")
        e = EsDescriptor(_int(es.get("ES_ID"), 0), object_type=_int(dec.get("objectTypeIndication")),
                         stream_type=_int(dec.get("streamType")),
                         buffer_size=_int(dec.get("bufferSizeDB")), max_bitrate=_int(dec.get("maxBitrate")),
                         avg_bitrate=_int(dec.get("avgBitrate")))
        url = es.get("URLstring") or es.get("URL")
        if url is not None:
            e.url = _text(url)
        out.append(e)
    return out


def _od(d: Descriptor, media: _Media) -> ObjectDescriptor:
    od = ObjectDescriptor(_int(d.get("objectDescriptorID"), 0),
                          tag=MP4_OD_TAG if d.type_name == "MP4ObjectDescriptor" else OD_TAG)
    url = d.get("URLstring")
    if url is not None:
        od.url = _text(url)
        return od
    streams = _es_list(d.get("esDescr") or [], media)
    # MP4 ODs hold ES_ID_Refs only (GPAC refuses an ES_Descriptor in them): a stream that is
    # not a track of the file is left out (warned), the OD stays.
    od.streams = [e for e in streams if e.ref_index is not None]
    if len(od.streams) < len(streams):
        media.warnings.append(f"OD {od.od_id}: {len(streams) - len(od.streams)} stream(s) not imported as "
                              "tracks are left out of it (an MP4 file's OD names its streams by track)")
    od.tag = MP4_OD_TAG
    return od


#: Nodes whose plain file URL ``embed_media`` turns into a track of the file.
EMBED_NODES = ("ImageTexture", "MovieTexture")


def embed_files(scene: Scene, allow_outside: bool = False) -> int:
    """``--embed-media``: each ImageTexture / MovieTexture URL naming a local file becomes an
    object descriptor (``od:N``) whose stream imports the file as a track, through an
    ``UPDATE OD`` at 0 ms (in place, on the writer's copy). Returns how many were embedded.

    >>> import pyafx, tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp()); (d / "t.png").write_bytes(b"png")
    3
    >>> s = pyafx.loads('Shape { appearance Appearance { texture ImageTexture { url "t.png" } } }')
    >>> s.path = d / "s.bt"
    >>> embed_files(s), s.roots[0].appearance.texture.url, s.commands[0].commands[0].kind
    (1, ['od:1'], 'od_update')
    """
    from pyafx.base.errors import AccessError
    from pyafx.media.images import resolve_url
    from pyafx.scene.od import od_ref
    from pyafx.scene.scene import CommandBlock
    used = {_int(d.get("objectDescriptorID"), 0) for b in scene.commands for c in b.commands
            if c.kind == "od_update" for d in (c.value or []) if isinstance(d, Descriptor)}
    nodes = [n for n in _all_nodes(scene) if n.type_name in EMBED_NODES and n.is_set("url")]
    for n in nodes:
        for u in n.get("url"):
            ref = od_ref(u)
            if ref:
                used.add(ref[0])
    ods: list[Descriptor] = []
    by_file: dict[Path, int] = {}
    next_id = max(used, default=0) + 1
    for n in nodes:
        urls = list(n.get("url"))
        for i, u in enumerate(urls):
            if od_ref(u) or "://" in u or u.startswith(("urn:", "data:")):
                continue
            try:
                p = resolve_url(u, scene.base_dir, allow_outside=allow_outside)
            except AccessError:
                continue        # (the writer's media import says so for muxInfo files; a plain URL stays)
            if not p.is_file():
                continue
            key = p.resolve()
            if key not in by_file:
                by_file[key] = next_id
                ods.append(Descriptor("ObjectDescriptor", [
                    ("objectDescriptorID", str(next_id)),
                    ("esDescr", [Descriptor("ES_Descriptor", [
                        ("muxInfo", Descriptor("MuxInfo", [("fileName", '"' + str(p) + '"')]))])])]))
                next_id += 1
            urls[i] = f"od:{by_file[key]}"
            n.set("url", urls)
            break
    if ods:
        scene.commands.insert(0, CommandBlock(0.0, [Command("od_update", value=ods)], rap=True))
    return len(ods)


#: The largest script file :func:`inline_script_files` reads into a Script.
MAX_SCRIPT_FILE_BYTES = 4 * 1024 * 1024


def _inline_code(url: str) -> bool:
    from pyafx.formats.bifs.script_codes import SCRIPT_PREFIXES
    return url.lstrip()[:12].lower().startswith(SCRIPT_PREFIXES)


def scripts_by_url(scene: Scene) -> list[Node]:
    """The Scripts whose ``url`` holds a value that is not inline code (``"move.js"``)."""
    return [n for n in _all_nodes(scene) if n.type_name == "Script"
            and any(not _inline_code(u) for u in n.get("url"))]


def inline_script_files(scene: Scene, warnings: list[str], allow_outside: bool = False) -> None:
    """SFScript carries script code, not a script URL: a Script whose ``url`` names a local
    file (inside the scene's folder unless ``allow_outside``) is written with that file's
    code (``javascript:`` + its text), in place on the writer's copy, with a warning. A
    Script that also has inline code keeps only its code values. A URL naming no readable
    file is left, and the encoder refuses it by node path.

    >>> import pyafx, tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp()); (d / "m.js").write_text("function f() { }")
    16
    >>> s = pyafx.loads('DEF S Script { url "m.js" }'); s.path = d / "s.bt"
    >>> notes = []; inline_script_files(s, notes); s.roots[0].url, len(notes)
    (['javascript:function f() { }'], 1)
    """
    from pyafx.base.errors import AccessError
    from pyafx.media.images import resolve_url
    for n in scripts_by_url(scene):
        urls = list(n.get("url"))
        code = [u for u in urls if _inline_code(u)]
        if code:
            n.set("url", code)
            warnings.append(f"{n.label()}: url {[u for u in urls if not _inline_code(u)]!r} dropped: "
                            "SFScript holds script code, and the Script has its code inline")
            continue
        for u in urls:
            if "://" in u or u.startswith(("urn:", "data:")):
                continue
            try:
                p = resolve_url(u, scene.base_dir, allow_outside=allow_outside)
            except AccessError:
                continue
            if not p.is_file() or p.stat().st_size > MAX_SCRIPT_FILE_BYTES:
                continue
            try:
                text = p.read_text(encoding="utf-8")
            except (OSError, UnicodeDecodeError):
                continue
            n.set("url", ["javascript:" + text])
            warnings.append(f"{n.label()}: script file {u!r} written as its code "
                            "(SFScript holds script code, not a URL)")
            break


def _all_nodes(scene: Scene) -> list[Node]:
    from pyafx.scene.node import walk
    extra = [c.value for b in scene.commands for c in b.commands if isinstance(c.value, Node)]
    return list(walk(list(scene.roots) + extra))


def _od_au(commands: list[Command], media: _Media, where: str) -> bytes:
    out = b""
    for c in commands:
        if c.kind == "od_update":
            out += od_update_bytes([_od(d, media) for d in c.value if isinstance(d, Descriptor)])
        elif c.kind == "od_remove":
            out += od_remove_bytes([_int(v) for v in c.value])
        elif c.kind == "esd_update":
            out += esd_update_bytes(_int(c.route_name), _es_list(c.value or [], media))
        elif c.kind == "esd_remove":
            ids = [_int(v) for v in c.value]
            if ids and all(i in media.by_es for i in ids):
                out += esd_remove_bytes(_int(c.route_name), [media.by_es[i] for i in ids], True)
            else:
                out += esd_remove_bytes(_int(c.route_name), ids, False)
        else:
            raise EncodeError(f"{where}: OD command {c.kind} cannot be written by pyafx yet")
    return out


def dumps(scene: Scene, format: str | None = None, *, allow_outside: bool = False, lossy: bool = False,
          use_names: bool | None = None, quantize: str = "none", max_error: float | None = None,
          report: list | None = None, embed_media: bool = False) -> bytes:
    """The MP4 file of ``scene`` as bytes (see the module docs).

    Parameters
    ----------
    use_names : bool or None
        Code DEF / ROUTE names; None: when the scene's names are not MP4Box's ``N<id>``.
    quantize : {'none', 'auto'}
        ``'auto'``: add QuantizationParameter nodes so that every decoded value is within
        ``max_error`` (relative, default 1e-4; :mod:`pyafx.formats.bifs.quantize`), checked
        by decoding the file; ``'none'`` keeps the scene's own.
    report : list, optional
        Receives the :class:`~pyafx.formats.bifs.quantize.QuantPlan` of ``'auto'`` (bits, errors).
    embed_media : bool
        Plain-URL ImageTexture / MovieTexture files become tracks of the file (:func:`embed_files`).
    """
    embed = embed_media
    from pyafx.formats.mpeg4_export import prepare

    source = scene
    if quantize == "none" and not embed and not scripts_by_url(scene) and mpeg4_ready(scene):
        warnings: list[str] = []        # already in MPEG-4 form: no copy (a copy of 25k nodes costs seconds)
    else:
        scene, warnings = prepare(scene, lossy=lossy, fmt="BIFS")
    if embed:
        embed_files(scene, allow_outside)
    inline_script_files(scene, warnings, allow_outside)
    if quantize == "none":
        data = _encode(scene, warnings, use_names, allow_outside)
    elif quantize == "auto":
        data = _encode_quantised(scene, warnings, use_names, allow_outside,
                                 1e-4 if max_error is None else float(max_error), report)
    else:
        raise FormatError(f"quantize must be 'none' or 'auto', not {quantize!r}")
    source.warnings.extend(w for w in warnings if w not in source.warnings)
    return data


@lru_cache(maxsize=None)
def _template_fields(type_name: str) -> frozenset[str]:
    t = gen.NODES.get(type_name)
    return frozenset(f.name for f in t.fields) if t is not None else frozenset()


def mpeg4_ready(scene: Scene) -> bool:
    """Is ``scene`` already what :func:`~pyafx.formats.mpeg4_export.prepare` would make of it
    (one top node, MPEG-4 nodes and fields only, no weight tracks)? Then it is encoded as it is.

    >>> import pyafx
    >>> mpeg4_ready(pyafx.loads("Group { children [ Shape {} ] }")), mpeg4_ready(pyafx.loads("Shape {}"))
    (True, False)
    """
    from pyafx.formats.mpeg4_export import TOP_NODES

    if len(scene.roots) != 1 or scene.roots[0].type_name not in TOP_NODES or scene.weight_tracks:
        return False
    stack = [c.value for b in scene.commands for c in b.commands if isinstance(c.value, Node)]
    stack += [x for b in scene.commands for c in b.commands if isinstance(c.value, list)
              for x in c.value if isinstance(x, Node)]
    stack += scene.roots
    seen: set[int] = set()
    decl_rows: dict[int, dict] = {}
    checks: dict[int, tuple] = {}    # id(declaration) → (its template's field names, its links)
    while stack:
        n = stack.pop()
        key = id(n)
        if key in seen:
            continue
        seen.add(key)
        check = checks.get(id(n.decl))
        if check is None:
            check = checks[id(n.decl)] = (_template_fields(n.type_name), _linking_fields(n.decl, decl_rows))
        names, links = check
        if not names or not names.issuperset(n.values):
            return False
        for k, v in (n.values.items() if links else ()):
            kind = links.get(k)
            if kind == "mf":
                stack.extend(v)
            elif kind == "sf" and v is not None:
                stack.append(v)
    return True


#: Tries of --quantize auto (each adds a bit to the categories over their bound).
QUANT_TRIES = 8


def _encode_quantised(scene: Scene, warnings: list[str], use_names, allow_outside: bool, max_error: float,
                      report: list | None) -> bytes:
    """Encode with the QuantizationParameters of a :class:`~.bifs.quantize.QuantPlan`, decode the
    file and check every value against ``max_error``; add bits and encode again until it holds."""
    from pyafx.formats.bifs import loads_mp4
    from pyafx.formats.bifs.quantize import QuantPlan

    plan = QuantPlan(scene, max_error)

    def exact(why: str) -> bytes:
        """The file with exact floats (they hold any bound), ``why`` warned."""
        plan.remove()
        plan.chosen = False
        warnings.append(f"--quantize auto: not quantised{why}")
        if report is not None:
            report.append(plan)
        return _encode(scene, warnings, use_names, allow_outside)

    for _ in range(QUANT_TRIES):
        plan.apply()
        try:
            data = _encode(scene, warnings, use_names, allow_outside)
        except EncodeError as e:
            # e.g. a value outside its field's range under a QP the scene's commands bring
            return exact(f" ({e})")
        try:
            over = plan.check(loads_mp4(data).scene)
        except ValueError as e:
            # the file decodes to another graph than the source's: instances of EXTERNPROTOs
            # whose library the text reader loaded (the MP4 reader keeps them as declared)
            return exact(f", the error could not be checked ({e})")
        if not over:
            warnings.extend(plan.warnings)
            if report is not None:
                report.append(plan)
            plan.remove()
            plain = _encode(scene, warnings, use_names, allow_outside)
            if len(plain) <= len(data):
                # A QuantizationParameter costs more than it saves (few values): exact floats
                # hold any bound.
                plan.chosen = False
                return plain
            plan.apply()
            return data
        plan.bump(over)
    raise EncodeError(f"--quantize auto: the error bound {max_error:g} still fails after {QUANT_TRIES} tries "
                      f"({plan.summary()})")


def _encode(scene: Scene, warnings: list[str], use_names, allow_outside: bool) -> bytes:
    """The MP4 file of a scene already in MPEG-4 form."""
    try:
        protos = plan_protos(scene)
    except ProtoEncodeError as e:
        raise EncodeError(e.message) from None
    plan = plan_ids(scene, use_names, protos=protos)
    routes = plan.routes
    if plan.dropped_routes:
        # (the BT reader keeps the ROUTEs of PROTO bodies whose other body nodes the graph lacks)
        warnings.append(f"{plan.dropped_routes} ROUTE(s) to nodes outside the scene graph "
                        "(inside PROTO bodies) not written")
    profiles, cfg_desc, bifs_id, od_id, od_listed = _iod_config(scene)
    cfg = BifsConfig(version=1, node_id_bits=max(plan.node_bits, protos.node_bits if protos else 0),
                     route_id_bits=max(plan.route_bits, protos.route_bits if protos else 0), is_command_stream=True,
                     proto_id_bits=protos.id_bits if protos else 0)
    if cfg_desc is not None:
        cfg.pixel_metric = _text(cfg_desc.get("pixelMetric", "false")).lower() == "true"
        if cfg_desc.get("pixelWidth") is not None and cfg_desc.get("pixelHeight") is not None:
            cfg.pixel_width = _int(cfg_desc.get("pixelWidth"))
            cfg.pixel_height = _int(cfg_desc.get("pixelHeight"))
    name = str(scene.path.name) if scene.path is not None else "scene"
    enc = BifsEncoder(cfg, plan.ids, plan.names, plan.route_ids, plan.use_names, name, protos)
    enc.defs = plan.defs

    blocks = sorted(scene.commands, key=lambda b: b.time_ms)
    # Scene streams: the main one, and one per other ES id the blocks name (``AT t IN 5``:
    # AnimationStreams, command streams), each a track of its own.
    streams: dict[int, list[tuple[float, list[Command], bool]]] = {
        bifs_id: [(0.0, [Command("replace_scene", value=list(scene.roots))], True)]}
    od_blocks: list[tuple[float, list[Command], bool]] = []
    for b in blocks:
        sid = bifs_id if b.stream_id is None else b.stream_id
        if sid == od_id:
            raise EncodeError(f"{name}: AT {b.time_ms:g} IN {sid}: ES id {sid} is the OD stream's")
        for kind_blocks, cmds in ((streams.setdefault(sid, []), [c for c in b.commands if c.kind not in _OD_KINDS]),
                                  (od_blocks, [c for c in b.commands if c.kind in _OD_KINDS])):
            if not cmds:
                continue
            if kind_blocks and kind_blocks[-1][0] == b.time_ms:
                # Two access units of one track cannot share a decoding time (GPAC refuses the
                # file): blocks of one instant become one access unit.
                t, prev, rap = kind_blocks[-1]
                kind_blocks[-1] = (t, prev + cmds, rap or b.rap)
            else:
                kind_blocks.append((b.time_ms, cmds, b.rap))
    streams = {k: v for k, v in streams.items() if v}
    order = [bifs_id] + sorted(k for k in streams if k != bifs_id)
    # One encoder for every stream, in the decoder's order (time, then the main stream first):
    # node ids and DEFs are shared by the streams of one scene.
    encoded: dict[int, list[tuple[float, bytes, bool]]] = {k: [] for k in order}
    for t, k, i in sorted((blk[0], order.index(sid), i) for sid in order for i, blk in enumerate(streams[sid])):
        sid = order[k]
        _, cmds, rap = streams[sid][i]
        au_name = f"{name}: track {sid} AU {i} (at {t:g} ms)"
        encoded[sid].append((t, enc.encode(cmds, routes if (k, i) == (0, 0) else [], au_name), rap))
    cfg.version = 2 if enc.max_version > 1 or protos is not None else 1
    media = _Media(scene, {bifs_id, od_id, *order}, warnings, allow_outside, bifs_id)
    dur = max(max(aus[-1][0] for aus in encoded.values()) / 1000, 1.0)
    tracks = []
    for sid in order:
        aus = encoded[sid]
        ts = _timescale([t for t, _, _ in aus])
        sizes = [len(a) for _, a, _ in aus]
        es = EsDescriptor(0, object_type=cfg.version, stream_type=3, buffer_size=max(sizes),
                          max_bitrate=int(sum(sizes) * 8 / dur), avg_bitrate=int(sum(sizes) * 8 / dur),
                          decoder_specific=bifs_config_bytes(cfg))
        track = OutTrack(sid, "sdsm", ts, mp4s_entry(es_descriptor_bytes(es)),
                         [OutSample(a, round(t * ts / 1000), s) for t, a, s in aus],
                         name="pyafx MPEG-4 Scene Description")
        if sid != bifs_id:
            track.tref["dpnd"] = [bifs_id]
            media.add_stream(sid, track)     # its OD names it by ES_ID_Ref, as a media track
        else:
            tracks.append(track)
    od_aus = [(t, _od_au(cmds, media, f"{name}: OD AU at {t:g} ms"), rap) for t, cmds, rap in od_blocks]
    if od_aus:
        ots = _timescale([t for t, _, _ in od_aus])
        osz = [len(a) for _, a, _ in od_aus]
        od_es = EsDescriptor(0, object_type=1, stream_type=1, buffer_size=max(osz),
                             max_bitrate=int(sum(osz) * 8 / dur), avg_bitrate=int(sum(osz) * 8 / dur))
        tref = {"mpod": [t.track_id for t in media.tracks]} if media.tracks else {}
        tracks.append(OutTrack(od_id, "odsm", ots, mp4s_entry(es_descriptor_bytes(od_es)),
                               [OutSample(a, round(t * ots / 1000), s or i == 0) for i, (t, a, s) in
                                enumerate(od_aus)], tref=tref, name="pyafx MPEG-4 OD Stream"))
    tracks += media.tracks
    # the scene stream, and the OD stream where the scene's IOD lists it (as MP4Box does)
    iod = iod_bytes(1, profiles, [bifs_id] + ([od_id] if od_listed and od_aus else []))
    return dumps_movie(tracks, iod)


def dump(scene: Scene, path: Path | str, format: str | None = None, *, allow_outside: bool = False,
         lossy: bool = False, **options) -> None:
    """``pyafx convert scene.bt scene.mp4``: write the MP4 file atomically (see :func:`dumps`)."""
    data = dumps(scene, format, allow_outside=allow_outside, lossy=lossy, **options)
    with atomic_write(path, "wb", encoding=None) as f:
        f.write(data)


__all__ = ["dump", "dumps", "plan_ids", "embed_files", "mpeg4_ready"]
