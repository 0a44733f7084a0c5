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
from pyafx.formats.bifs.descriptors import (BifsConfig, EsDescriptor, ObjectDescriptor, bifs_config, bt_iod, bt_od,
                          parse_es_descriptor, parse_iod, parse_od_commands)
from pyafx.formats.bifs.tables import coding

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


def _ms(track: Track, i: int) -> float:
    return track.samples[i].cts_ticks * 1000 / track.timescale


def decode_movie(movie: Movie, name: str) -> Mp4Scene:
    """Decode the scene (and OD) streams of a parsed movie."""
    iod = parse_iod(movie.iod, f"{name}: iods") if movie.iod else None
    scene_tracks: list[tuple[Track, EsDescriptor]] = []
    od_tracks: list[tuple[Track, EsDescriptor]] = []
    infos: list[StreamInfo] = []
    for t in movie.tracks:
        es = _es(t, name)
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
    if len(scene_tracks) > 1:
        warnings.append(f"{name}: {len(scene_tracks) - 1} more BIFS streams ignored (only track "
                        f"{track.track_id} is decoded)")

    ods: dict[int, ObjectDescriptor] = {}
    od_blocks: dict[float, list[Command]] = {}
    for t, _ in od_tracks:
        for i, s in enumerate(t.samples):
            for cmd in parse_od_commands(s.data, f"{name}: track {t.track_id} AU {i}"):
                if cmd.kind == "update":
                    for od in cmd.descriptors:
                        ods[od.od_id] = od
                    value = [bt_od(od) for od in cmd.descriptors]
                elif cmd.kind == "remove":
                    value = [str(i) for i in cmd.ids]
                else:
                    warnings.append(f"{name}: track {t.track_id} AU {i}: OD command {cmd.kind} ignored")
                    continue
                od_blocks.setdefault(_ms(t, i), []).append(Command(f"od_{cmd.kind}", value=value))

    cfg = [i for i in infos if i.track_id == track.track_id][0].config
    dec = BifsDecoder(cfg, f"{name}: track {track.track_id}", warnings)
    scene = Scene(format="bt")
    for i, s in enumerate(track.samples):
        cmds = dec.decode(s.data, s.cts_s, f"{name}: track {track.track_id} AU {i} (at {_ms(track, i):g} ms)")
        if i == 0 and cmds and cmds[0].kind == "replace_scene":
            scene.roots = list(cmds[0].value)
            scene.routes = list(dec.scene_routes)
            cmds = cmds[1:]
        elif i == 0:
            raise FormatError(f"{name}: track {track.track_id} AU 0: the stream does not start with "
                              "a SceneReplace command")
        # OD commands of the same instant come first: the scene may use what they declare.
        cmds = od_blocks.pop(_ms(track, i), []) + cmds
        if cmds:
            scene.commands.append(CommandBlock(_ms(track, i), cmds))
    for t_ms, cmds in od_blocks.items():
        scene.commands.append(CommandBlock(t_ms, cmds))
    scene.commands.sort(key=lambda b: b.time_ms)
    scene.warnings.extend(warnings)
    if dec.saw_od_url:
        _resolve_od_urls(scene, ods)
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
                        unresolved.add(u)
                        new.append(u)
                        continue
                    new.append(target)
                else:
                    new.append(u)
            node.set(f.name, new if many else new[0])
    if unresolved:
        scene.warnings.append(f"object descriptors with no URL (media carried inside the file) kept as "
                              f"{', '.join(sorted(unresolved))}")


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
    return mp4.scene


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
    return scene


def container_summary(mp4: Mp4Scene) -> dict:
    """What ``pyafx info`` shows of an MP4 file: profiles and, per stream, its kind,
    access-unit count and times."""
    kinds = {SCENE_STREAM: "BIFS scene", OD_STREAM: "object descriptors"}
    streams = []
    for s in mp4.streams:
        d = {"track": s.track_id, "handler": s.handler,
             "kind": kinds.get(s.stream_type, f"stream type {s.stream_type}"),
             "object_type": s.object_type, "access_units": len(s.au_times_ms),
             "au_times_ms": s.au_times_ms, "bytes": s.au_bytes}
        if s.config is not None:
            c = s.config
            d["bifs"] = {"version": c.version, "nodeIDbits": c.node_id_bits, "routeIDbits": c.route_id_bits,
                         "protoIDbits": c.proto_id_bits, "isCommandStream": c.is_command_stream,
                         "pixelMetric": c.pixel_metric, "size": [c.pixel_width, c.pixel_height]}
        streams.append(d)
    return {"format": "mp4", "profiles": dict(mp4.iod.profiles) if mp4.iod else {},
            "streams": streams, "object_descriptors": sorted(mp4.object_descriptors)}



__all__ = ["load", "loads", "loads_mp4", "decode_movie", "container_summary", "Mp4Scene", "StreamInfo"]
