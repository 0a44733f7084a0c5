"""BIFS scenes in MP4 files → :class:`~pyafx.scene.scene.Scene`.

The first access unit's SceneReplace becomes the scene graph and its ROUTEs; every
other command of the stream becomes a timed command block at its access unit's
composition time (``AT <ms> { ... }``), exactly as the BT reader produces them.
URLs that name object descriptors (``od:N``) are resolved through the OD stream
to the URL the descriptor carries.

Examples
--------
>>> from pathlib import Path
>>> import pyafx.formats.bifs as bifs
>>> s = bifs.load(Path(bifs.__file__).parents[2] / "examples" / "morph_anim.mp4")
>>> s.roots[0].type_name, [b.time_ms for b in s.commands]
('Group', [1000.0, 2000.0, 3000.0])
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from pyafx.base.errors import FormatError
from pyafx.base.io import read_bytes
from pyafx.scene.scene import Command, CommandBlock, Scene
from pyafx.formats.mp4 import Movie, Track, loads_movie
from pyafx.formats.bifs.decoder import BifsDecoder
from pyafx.scene.scene import Descriptor
from pyafx.formats.bifs.descriptors import (BifsConfig, EsDescriptor, ObjectDescriptor, bifs_config, bt_dsi, bt_iod, bt_od,
                          parse_es_descriptor, parse_iod, parse_od_commands)
from pyafx.formats.bifs.tables import coding
from pyafx.formats.mpeg4_export import restore    # pyafx's own files: one top node, weight tracks

SCENE_STREAM, OD_STREAM = 3, 1


@dataclass
class StreamInfo:
    """What ``pyafx info`` reports of one track."""

    track_id: int
    handler: str
    stream_type: int
    object_type: int
    au_times_ms: list[float]
    au_bytes: int
    config: BifsConfig | None = None


@dataclass
class Mp4Scene:
    """The decoded file: the scene plus its streams and descriptors."""

    scene: Scene
    streams: list[StreamInfo] = field(default_factory=list)
    iod: ObjectDescriptor | None = None
    object_descriptors: dict[int, ObjectDescriptor] = field(default_factory=dict)


def _es(track: Track, name: str) -> EsDescriptor | None:
    if track.es_descriptor is None:
        return None
    es = parse_es_descriptor(track.es_descriptor, f"{name}: track {track.track_id} esds")
    es.es_id = es.es_id or track.track_id
    return es


#: Sample entries with no esds: their MPEG-4 object type (14496-1 Table 5, as GPAC maps them).
_ENTRY_OTI = {"avc1": (0x21, 4), "avc3": (0x21, 4), "hvc1": (0x23, 4), "hev1": (0x23, 4)}


def text_config(track: Track, with_video: bool) -> bytes:
    """The TextConfig (3GPP timed text in MPEG-4, 14496-17 §5) GPAC derives from a
    ``tx3g`` track: formats 0x10, the timescale, the track's layer and size, its sample
    description as stored, and (in a file with a video track) a zero video frame."""
    flags = 0b0_10_1_0_000 | (0b1000 if with_video else 0)
    out = bytes([0x10, 0x10, 0x10]) + track.timescale.to_bytes(3, "big") + bytes([flags])
    out += (track.layer & 0xFF).to_bytes(1, "big") + track.tk_width.to_bytes(2, "big")
    out += track.tk_height.to_bytes(2, "big") + bytes([1, 0x82]) + track.entry_raw
    if with_video:
        out += bytes(8)
    return out


def track_es(track: Track, name: str, default_ocr: int, movie: Movie | None = None) -> EsDescriptor | None:
    """The elementary stream a track carries: its ``esds`` or, for AVC/HEVC and 3GPP text
    entries, the descriptor GPAC synthesises (from ``avcC``/``hvcC`` and ``btrt``, or the
    ``tx3g`` entry)."""
    es = _es(track, name)
    if es is None and track.entry_type == "tx3g":
        es = EsDescriptor(track.track_id, object_type=0x08, stream_type=13)
        video = movie is not None and any(t.handler == "vide" for t in movie.tracks)
        es.decoder_specific = text_config(track, video)
    if es is None and track.entry_type in _ENTRY_OTI:
        es = EsDescriptor(track.track_id)
        es.object_type, es.stream_type = _ENTRY_OTI[track.entry_type]
        es.decoder_specific = track.codec_config or b""
        if track.bitrate is not None:
            es.buffer_size, es.max_bitrate, es.avg_bitrate = track.bitrate
    if es is None:
        return None
    es.es_id = track.track_id
    if track.tref.get("dpnd"):
        es.depends_on = track.tref["dpnd"][0]
    es.ocr_es_id = track.tref["sync"][0] if track.tref.get("sync") else default_ocr
    es.track_id = track.track_id
    return es


def bt_track_es(es: EsDescriptor, track: Track, filename: str, movie_timescale: int = 1000) -> Descriptor:
    """A track's ES_Descriptor as MP4Box's decode spells it: the SL configuration
    GPAC derives from the track (timescale, sync table) and, for media streams, a
    MuxInfo naming the track (``file.mp4#ID``)."""
    items: list[tuple[str, object]] = [("ES_ID", str(es.es_id))]
    if es.depends_on:
        items.append(("dependsOn_ES_ID", str(es.depends_on)))
    if es.url:
        items.append(("URLstring", '"' + es.url + '"'))
    if es.ocr_es_id:
        items.append(("OCR_ES_ID", str(es.ocr_es_id)))
    dec: list[tuple[str, object]] = [("objectTypeIndication", str(es.object_type)),
                                     ("streamType", str(es.stream_type))]
    for key, v in (("bufferSizeDB", es.buffer_size), ("maxBitrate", es.max_bitrate),
                   ("avgBitrate", es.avg_bitrate)):
        if v:
            dec.append((key, str(v)))
    if es.decoder_specific:
        dec.append(("decSpecificInfo", bt_dsi(es.stream_type, es.object_type, es.decoder_specific)))
    items.append(("decConfigDescr", Descriptor("DecoderConfigDescriptor", dec)))
    sl: list[tuple[str, object]] = [("useAccessUnitStartFlag", "true"), ("useAccessUnitEndFlag", "true")]
    if track.has_sync_table:
        sl.append(("useRandomAccessPointFlag", "true"))
    sl += [("useTimeStampsFlag", "true"), ("timeStampResolution", str(track.timescale)),
           ("timeStampLength", "32")]
    items.append(("slConfigDescr", Descriptor("SLConfigDescriptor", sl)))
    if es.stream_type == 2 and not track.samples:
        # A clock-reference track without samples: GPAC gives its duration instead.
        items.append(("muxInfo", Descriptor("MuxInfo", [
            ("duration", str(round(track.track_duration * 1000 / movie_timescale)))])))
    elif es.stream_type not in (OD_STREAM, SCENE_STREAM):
        items.append(("muxInfo", Descriptor("MuxInfo", [
            ("fileName", f'"{Path(filename).name}#{es.es_id}"'), ("streamFormat", '"MP4"')])))
    return Descriptor("ES_Descriptor", items)


def _ms(track: Track, i: int) -> float:
    return track.samples[i].cts_ticks * 1000 / track.timescale


def decode_movie(movie: Movie, name: str) -> Mp4Scene:
    """Decode the scene (and OD) streams of a parsed movie."""
    iod = parse_iod(movie.iod, f"{name}: iods") if movie.iod else None
    scene_tracks: list[tuple[Track, EsDescriptor]] = []
    od_tracks: list[tuple[Track, EsDescriptor]] = []
    infos: list[StreamInfo] = []
    for t in movie.tracks:
        es = _es(t, name) if t.es_descriptor is not None else track_es(t, name, 0, movie)
        st = es.stream_type if es else 0
        info = StreamInfo(t.track_id, t.handler, st, es.object_type if es else 0,
                          [_ms(t, i) for i in range(len(t.samples))], sum(len(s.data) for s in t.samples))
        infos.append(info)
        if es is None:
            continue
        if st == SCENE_STREAM and es.object_type in (1, 2):
            info.config = bifs_config(es.decoder_specific, es.object_type, f"{name}: track {t.track_id} BIFSConfig")
            scene_tracks.append((t, es))
        elif st == SCENE_STREAM:
            raise FormatError(f"{name}: track {t.track_id}: scene stream of object type "
                              f"0x{es.object_type:02x} (LASeR or BIFS extensions) is not BIFS v1/v2")
        elif st == OD_STREAM:
            od_tracks.append((t, es))
    if not scene_tracks:
        raise FormatError(f"{name}: no BIFS scene stream (no track with an MPEG-4 scene description)")
    if iod is not None:
        wanted = [s.track_id for s in iod.streams if s.track_id is not None]
        scene_tracks.sort(key=lambda te: (te[0].track_id not in wanted, te[0].track_id))
    track, es = scene_tracks[0]
    warnings: list[str] = []
    ods: dict[int, ObjectDescriptor] = {}
    od_blocks: list[CommandBlock] = []
    default_ocr = track.track_id
    for t, _ in od_tracks:
        refs = t.tref.get("mpod", [])

        def resolve(es: EsDescriptor, refs=refs, t=t):
            """ES_ID_Ref → the referenced track's full ES_Descriptor."""
            if es.ref_index is None:
                return None
            if not 1 <= es.ref_index <= len(refs) or movie.track(refs[es.ref_index - 1]) is None:
                warnings.append(f"{name}: track {t.track_id}: ES_ID_Ref {es.ref_index} names no track "
                                f"(its 'mpod' reference lists {refs})")
                return None
            target = movie.track(refs[es.ref_index - 1])
            full = track_es(target, name, default_ocr, movie)
            if full is None:
                return None
            es.es_id, es.track_id = full.es_id, full.track_id
            es.object_type, es.stream_type = full.object_type, full.stream_type
            es.decoder_specific = full.decoder_specific
            return bt_track_es(full, target, name, movie.timescale)

        for i, s in enumerate(t.samples):
            block = CommandBlock(_ms(t, i), [], rap=s.sync)
            for cmd in parse_od_commands(s.data, f"{name}: track {t.track_id} AU {i}"):
                if cmd.kind == "update":
                    for od in cmd.descriptors:
                        ods[od.od_id] = od
                    refs_any = any(es.ref_index is not None for od in cmd.descriptors for es in od.streams)
                    value = [bt_od(od, resolve, not refs_any) for od in cmd.descriptors]
                elif cmd.kind == "remove":
                    value = [str(i) for i in cmd.ids]
                elif cmd.kind == "esd_update":
                    od = cmd.descriptors[0]
                    esds = [resolve(es) or Descriptor("ES_Descriptor", [("ES_ID", str(es.es_id or es.ref_index))])
                            for es in od.streams]
                    block.commands.append(Command("esd_update", field="esDescr", route_name=str(od.od_id),
                                                  value=esds))
                    continue
                elif cmd.kind in ("esd_remove", "esd_remove_ref"):
                    # MP4 files keep the ES ids as indexes into the OD track's 'mpod' references.
                    ids = cmd.ids[1:] if cmd.kind == "esd_remove" else [
                        refs[i - 1] if 1 <= i <= len(refs) else i for i in cmd.ids[1:]]
                    block.commands.append(Command("esd_remove", route_name=str(cmd.ids[0]),
                                                  value=[str(i) for i in ids]))
                    continue
                else:
                    warnings.append(f"{name}: track {t.track_id} AU {i}: OD command {cmd.kind} ignored")
                    continue
                block.commands.append(Command(f"od_{cmd.kind}", value=value))
            if block.commands:
                od_blocks.append(block)

    configs = {i.track_id: i.config for i in infos}
    cfg = configs[track.track_id]
    dec = BifsDecoder(cfg, f"{name}: track {track.track_id}", warnings)
    scene = Scene(format="bt")
    # Every BIFS stream of the file (AnimationStream, sub-scene and command streams too)
    # updates the one scene graph: their access units are decoded in time order, the
    # main stream's first at each instant, each in a block of its own.
    several = len(scene_tracks) > 1
    aus = sorted(((t.samples[i].cts_ticks / t.timescale, k, i, t)
                  for k, (t, _) in enumerate(scene_tracks) for i in range(len(t.samples))),
                 key=lambda a: (a[0], a[1], a[2]))
    if not track.samples:
        raise FormatError(f"{name}: track {track.track_id}: the scene stream has no access unit")
    for _, k, i, t in aus:
        s = t.samples[i]
        dec.cfg = configs[t.track_id]
        dec.name = f"{name}: track {t.track_id}"
        cmds = dec.decode(s.data, s.cts_s, f"{name}: track {t.track_id} AU {i} (at {_ms(t, i):g} ms)")
        if k == 0 and i == 0 and cmds and cmds[0].kind == "replace_scene":
            scene.roots = list(cmds[0].value)
            scene.routes = list(dec.scene_routes)
            scene.proto_structures = [pr.structure for pr in dec.scene_protos]
            cmds = cmds[1:]
        elif k == 0 and i == 0:
            raise FormatError(f"{name}: track {t.track_id} AU 0: the stream does not start with "
                              "a SceneReplace command")
        # One block per access unit, as the file has them (MP4Box's decode keeps them apart);
        # the commands after a SceneReplace in its AU are not the random access point.
        if cmds:
            scene.commands.append(CommandBlock(_ms(t, i), cmds, rap=s.sync and (k > 0 or i > 0),
                                               stream_id=t.track_id if several else None))
    # OD blocks of the same instant come first (a stable sort): the scene may use what
    # they declare.
    scene.commands[:0] = od_blocks
    scene.commands.sort(key=lambda b: b.time_ms)
    scene.warnings.extend(warnings)
    if dec.scripts:
        scene.warnings.append(f"{name}: {dec.scripts} Script node(s): their interface and code are "
                              "kept, but pyafx does not run scripts")
    if dec.saw_od_url:
        _resolve_od_urls(scene, ods)
        _register_media(scene, ods, movie, name)
    if iod is not None:
        scene.iod = bt_iod(iod, [(es, cfg)])
    return Mp4Scene(scene, infos, iod, ods)


def _resolve_od_urls(scene: Scene, ods: dict[int, ObjectDescriptor]) -> None:
    """``od:N`` URLs → the URL object descriptor N carries (its own, or its stream's)."""
    unresolved = set()
    for node in scene.nodes():
        c = coding(node.type_name) if node.type_name in _MPEG4 else None
        if c is None:
            continue
        for f in c.fields:
            if f.type not in ("MFURL", "SFURL") or not node.is_set(f.name):
                continue
            urls = node.get(f.name)
            many = isinstance(urls, list)
            new = []
            for u in (urls if many else [urls]):
                if u.startswith("od:") and u[3:].isdigit():
                    od = ods.get(int(u[3:]))
                    target = od.url if od is not None else None
                    if target is None and od is not None:
                        target = next((s.url for s in od.streams if s.url), None)
                    if target is None:
                        if od is None or not any(e.track_id for e in od.streams):
                            unresolved.add(u)    # (a track of this file is drawn from the file)
                        new.append(u)
                        continue
                    new.append(target)
                else:
                    new.append(u)
            node.set(f.name, new if many else new[0])
    if unresolved:
        scene.warnings.append(f"object descriptors with no URL (media carried inside the file) kept as "
                              f"{', '.join(sorted(unresolved))}")


def _register_media(scene: Scene, ods: dict[int, ObjectDescriptor], movie: Movie, name: str) -> None:
    """Textures whose ``od:N`` names a track of this file: recorded for drawing
    (:mod:`.media`); their URL stays ``od:N``, as the file has it."""
    from pyafx.media.embedded import IMAGE_TYPES, VIDEO_TYPES, EmbeddedStream, register
    for node in scene.nodes():
        if node.type_name not in ("ImageTexture", "MovieTexture", "Background2D", "Background"):
            continue
        for f in ("url",):
            if f not in node.decl.fields or not node.is_set(f):
                continue
            urls = node.get(f)
            for u in (urls if isinstance(urls, list) else [urls]):
                if not (u.startswith("od:") and u[3:].isdigit()):
                    continue
                od = ods.get(int(u[3:]))
                es = next((e for e in (od.streams if od else []) if e.track_id), None)
                t = movie.track(es.track_id) if es is not None else None
                if t is None or es.object_type not in {**IMAGE_TYPES, **VIDEO_TYPES}:
                    continue
                register(node, EmbeddedStream(name, t.track_id, es.object_type,
                                              [(s.cts_s, s.data) for s in t.samples],
                                              es.decoder_specific or t.codec_config or b""))
                break


def _mpeg4_names():
    from pyafx.scene.nodes import mpeg4_generated
    return frozenset(mpeg4_generated.NODES)


_MPEG4 = _mpeg4_names()


def loads_mp4(data: bytes, filename: str | None = None) -> Mp4Scene:
    """Decode an MP4 file held in memory (scene, streams, descriptors)."""
    name = filename or "<bytes>"
    return decode_movie(loads_movie(data, name), name)


def loads(data: bytes, *, format: str | None = None, filename: str | None = None,
          allow_outside: bool = False, **options) -> Scene:
    """The scene of an MP4 file held in memory (``format``/``allow_outside``: the codec
    contract of :mod:`pyafx.formats.registry`; decoding reads no other file)."""
    mp4 = loads_mp4(bytes(data), filename)
    mp4.scene.container = container_summary(mp4)
    return restore(mp4.scene)


def load(path: Path | str, *, format: str | None = None, allow_outside: bool = False, **options) -> Scene:
    """Read the BIFS scene of an MP4 file.

    Raises
    ------
    FormatError
        With the file, box path / bit offset and the rule broken.
    """
    path = Path(path)
    mp4 = loads_mp4(read_bytes(path), str(path))
    scene = mp4.scene
    scene.path = path
    scene.container = container_summary(mp4)
    return restore(scene)


#: Stream types (14496-1 Table 6) and the object types pyafx names.
_STREAM_KINDS = {SCENE_STREAM: "BIFS scene", OD_STREAM: "object descriptors", 2: "clock reference",
                 4: "visual", 5: "audio", 10: "user interaction", 13: "text"}
_OBJECT_KINDS = {0x6C: "JPEG image", 0x6D: "PNG image", 0x20: "MPEG-4 Part 2 video", 0x21: "H.264 video",
                 0x23: "HEVC video", 0x40: "AAC audio", 0x6B: "MPEG-1 audio (MP3)", 0x69: "MPEG-2 audio",
                 0x08: "3GPP timed text"}


def _stream_kind(stream_type: int, object_type: int) -> str:
    kind = _STREAM_KINDS.get(stream_type, f"stream type {stream_type}")
    what = _OBJECT_KINDS.get(object_type) if stream_type not in (SCENE_STREAM, OD_STREAM) else None
    return f"{kind}: {what}" if what else kind


def container_summary(mp4: Mp4Scene) -> dict:
    """What ``pyafx info`` shows of an MP4 file: profiles; per stream its kind,
    access-unit count and times; per object descriptor the tracks it points at."""
    streams = []
    for s in mp4.streams:
        d = {"track": s.track_id, "handler": s.handler,
             "kind": _stream_kind(s.stream_type, s.object_type),
             "object_type": s.object_type, "access_units": len(s.au_times_ms),
             "au_times_ms": s.au_times_ms, "bytes": s.au_bytes}
        if s.config is not None:
            c = s.config
            d["bifs"] = {"version": c.version, "nodeIDbits": c.node_id_bits, "routeIDbits": c.route_id_bits,
                         "protoIDbits": c.proto_id_bits, "isCommandStream": c.is_command_stream,
                         "pixelMetric": c.pixel_metric, "size": [c.pixel_width, c.pixel_height]}
        streams.append(d)
    targets = []
    for oid in sorted(mp4.object_descriptors):
        od = mp4.object_descriptors[oid]
        if od.url is not None:
            targets.append({"od": oid, "url": od.url})
        for es in od.streams:
            targets.append({"od": oid, "es_id": es.es_id or es.ref_index, "track": es.track_id,
                            "kind": _stream_kind(es.stream_type, es.object_type) if es.stream_type else
                            "unresolved", **({"url": es.url} if es.url else {})})
    return {"format": "mp4", "profiles": dict(mp4.iod.profiles) if mp4.iod else {},
            "streams": streams, "object_descriptors": sorted(mp4.object_descriptors),
            "od_targets": targets}



__all__ = ["load", "loads", "loads_mp4", "decode_movie", "container_summary", "Mp4Scene", "StreamInfo"]
