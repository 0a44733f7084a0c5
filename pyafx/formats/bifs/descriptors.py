"""MPEG-4 Systems object descriptors (ISO/IEC 14496-1 §7.2): the IOD, ES_Descriptor,
DecoderConfigDescriptor, BIFSConfig, ObjectDescriptors and the commands of an
object-descriptor stream (ObjectDescriptorUpdate, ...).

Each descriptor is ``tag (8 bits), size (1–4 bytes of 7 bits, high bit = more)``,
then its body; every size is checked against the enclosing payload.

Examples
--------
>>> cfg = bifs_config(bytes.fromhex("08280c800c80"), 1)
>>> cfg.node_id_bits, cfg.route_id_bits, cfg.is_command_stream, cfg.pixel_width
(1, 0, True, 400)
"""

from __future__ import annotations

from dataclasses import dataclass, field

from pyafx.base.errors import FormatError
from pyafx.scene.scene import Descriptor
from pyafx.formats.bifs.bits import BitReader

# Descriptor tags (14496-1 Table 1).
OD_TAG, IOD_TAG, ES_TAG, DECCONFIG_TAG, DSI_TAG, SLCONFIG_TAG = 0x01, 0x02, 0x03, 0x04, 0x05, 0x06
ES_ID_INC_TAG, ES_ID_REF_TAG, MP4_IOD_TAG, MP4_OD_TAG = 0x0E, 0x0F, 0x10, 0x11
# OD command tags (14496-1 §7.2.5).
OD_UPDATE, OD_REMOVE, ESD_UPDATE, ESD_REMOVE = 0x01, 0x02, 0x03, 0x04


@dataclass
class BifsConfig:
    """The decoder-specific info of a BIFS stream (14496-11 §8.5)."""

    version: int = 1
    node_id_bits: int = 0
    route_id_bits: int = 0
    proto_id_bits: int = 0
    use_3d_mesh_coding: bool = False
    use_predictive_mf: bool = False
    is_command_stream: bool = True
    pixel_metric: bool = False
    pixel_width: int | None = None
    pixel_height: int | None = None


@dataclass
class EsDescriptor:
    """An elementary stream: its id, decoder configuration and (MP4) track reference."""

    es_id: int
    object_type: int = 0
    stream_type: int = 0
    buffer_size: int = 0
    max_bitrate: int = 0
    avg_bitrate: int = 0
    decoder_specific: bytes = b""
    url: str | None = None
    depends_on: int | None = None
    ocr_es_id: int | None = None
    track_id: int | None = None       # ES_ID_Inc (IOD in MP4 files)
    ref_index: int | None = None      # ES_ID_Ref (OD in MP4 files): index into the 'mpod' tref


@dataclass
class ObjectDescriptor:
    """An (initial) object descriptor."""

    od_id: int
    url: str | None = None
    profiles: dict[str, int] = field(default_factory=dict)
    streams: list[EsDescriptor] = field(default_factory=list)


class _Payload:
    def __init__(self, data: bytes, name: str):
        self.data = data
        self.name = name

    def error(self, pos: int, message: str) -> FormatError:
        return FormatError(f"{self.name}: byte {pos}: {message}")

    def header(self, pos: int, end: int) -> tuple[int, int, int]:
        """(tag, body start, body end) of the descriptor at ``pos``."""
        if pos >= end:
            raise self.error(pos, "a descriptor tag is needed")
        tag = self.data[pos]
        size = 0
        p = pos + 1
        for _ in range(4):
            if p >= end:
                raise self.error(p, f"descriptor 0x{tag:02x}: its size runs past the end")
            b = self.data[p]
            p += 1
            size = (size << 7) | (b & 0x7F)
            if not b & 0x80:
                break
        else:
            if self.data[p - 1] & 0x80:
                raise self.error(pos, f"descriptor 0x{tag:02x}: size field longer than 4 bytes")
        if p + size > end:
            raise self.error(pos, f"descriptor 0x{tag:02x} of {size} bytes runs past its parent "
                             f"(ends at byte {end})")
        return tag, p, p + size

    def children(self, pos: int, end: int):
        while pos < end:
            tag, b, e = self.header(pos, end)
            yield tag, b, e
            pos = e

    def need(self, pos: int, n: int, end: int, what: str) -> None:
        if pos + n > end:
            raise self.error(pos, f"{what} needs {n} bytes, the descriptor ends at byte {end}")


def bifs_config(dsi: bytes, object_type: int, name: str = "BIFSConfig") -> BifsConfig:
    """Parse a BIFSConfig (object type 1 = version 1, 2 = version 2)."""
    if object_type not in (1, 2):
        raise FormatError(f"{name}: BIFS object type {object_type} is not supported (1 or 2)")
    cfg = BifsConfig(version=object_type)
    if not dsi:     # some encoders omit it: the standard's defaults
        cfg.pixel_metric = True
        return cfg
    r = BitReader(dsi, name)
    if object_type == 2:
        cfg.use_3d_mesh_coding = r.bit()
        cfg.use_predictive_mf = r.bit()
    cfg.node_id_bits = r.read(5, "nodeIDbits")
    cfg.route_id_bits = r.read(5, "routeIDbits")
    if object_type == 2:
        cfg.proto_id_bits = r.read(5, "PROTOIDbits")
    cfg.is_command_stream = r.bit("isCommandStream")
    if cfg.is_command_stream:
        cfg.pixel_metric = r.bit("pixelMetric")
        if r.bit("hasSize"):
            cfg.pixel_width = r.read(16, "pixelWidth")
            cfg.pixel_height = r.read(16, "pixelHeight")
    return cfg


def _es_descriptor(p: _Payload, b: int, e: int) -> EsDescriptor:
    d = p.data
    p.need(b, 3, e, "ES_Descriptor")
    es = EsDescriptor(int.from_bytes(d[b:b + 2], "big"))
    flags = d[b + 2]
    q = b + 3
    if flags & 0x80:
        p.need(q, 2, e, "dependsOn_ES_ID")
        es.depends_on = int.from_bytes(d[q:q + 2], "big")
        q += 2
    if flags & 0x40:
        p.need(q, 1, e, "URLlength")
        n = d[q]
        p.need(q + 1, n, e, "URLstring")
        es.url = d[q + 1:q + 1 + n].decode("utf-8", "replace")
        q += 1 + n
    if flags & 0x20:
        p.need(q, 2, e, "OCR_ES_Id")
        es.ocr_es_id = int.from_bytes(d[q:q + 2], "big")
        q += 2
    for tag, cb, ce in p.children(q, e):
        if tag == DECCONFIG_TAG:
            p.need(cb, 13, ce, "DecoderConfigDescriptor")
            es.object_type = d[cb]
            es.stream_type = d[cb + 1] >> 2
            es.buffer_size = int.from_bytes(d[cb + 2:cb + 5], "big")
            es.max_bitrate = int.from_bytes(d[cb + 5:cb + 9], "big")
            es.avg_bitrate = int.from_bytes(d[cb + 9:cb + 13], "big")
            for t2, sb, se in p.children(cb + 13, ce):
                if t2 == DSI_TAG:
                    es.decoder_specific = d[sb:se]
    return es


def _object_descriptor(p: _Payload, tag: int, b: int, e: int) -> ObjectDescriptor:
    d = p.data
    p.need(b, 2, e, "ObjectDescriptor")
    head = int.from_bytes(d[b:b + 2], "big")
    od = ObjectDescriptor(head >> 6)
    q = b + 2
    if head & 0x20:     # URL_Flag
        p.need(q, 1, e, "URLlength")
        n = d[q]
        p.need(q + 1, n, e, "URLstring")
        od.url = d[q + 1:q + 1 + n].decode("utf-8", "replace")
        q += 1 + n
    elif tag in (IOD_TAG, MP4_IOD_TAG):
        p.need(q, 5, e, "profile indications")
        od.profiles = dict(zip(("OD", "scene", "audio", "visual", "graphics"), d[q:q + 5]))
        q += 5
    for t, cb, ce in p.children(q, e):
        if t == ES_TAG:
            od.streams.append(_es_descriptor(p, cb, ce))
        elif t == ES_ID_INC_TAG:
            p.need(cb, 4, ce, "ES_ID_Inc")
            od.streams.append(EsDescriptor(0, track_id=int.from_bytes(d[cb:cb + 4], "big")))
        elif t == ES_ID_REF_TAG:
            p.need(cb, 2, ce, "ES_ID_Ref")
            od.streams.append(EsDescriptor(0, ref_index=int.from_bytes(d[cb:cb + 2], "big")))
    return od


def parse_es_descriptor(data: bytes, name: str = "esds") -> EsDescriptor:
    """The ES_Descriptor of an ``esds`` box body (after version/flags)."""
    p = _Payload(data, name)
    tag, b, e = p.header(0, len(data))
    if tag != ES_TAG:
        raise p.error(0, f"expected an ES_Descriptor (tag 0x03), found tag 0x{tag:02x}")
    return _es_descriptor(p, b, e)


def parse_iod(data: bytes, name: str = "iods") -> ObjectDescriptor:
    """The initial object descriptor of an ``iods`` box."""
    p = _Payload(data, name)
    tag, b, e = p.header(0, len(data))
    if tag not in (IOD_TAG, MP4_IOD_TAG):
        raise p.error(0, f"expected an InitialObjectDescriptor (tag 0x02/0x10), found 0x{tag:02x}")
    return _object_descriptor(p, tag, b, e)


@dataclass
class OdCommand:
    """One command of an object-descriptor stream."""

    kind: str                               # 'update', 'remove', 'esd_update', 'esd_remove'
    descriptors: list[ObjectDescriptor] = field(default_factory=list)
    ids: list[int] = field(default_factory=list)


def parse_od_commands(data: bytes, name: str = "OD access unit") -> list[OdCommand]:
    """The commands of one access unit of an OD stream."""
    p = _Payload(data, name)
    out = []
    for tag, b, e in p.children(0, len(data)):
        if tag == OD_UPDATE:
            ods = [_object_descriptor(p, t, cb, ce) for t, cb, ce in p.children(b, e)
                   if t in (OD_TAG, MP4_OD_TAG)]
            out.append(OdCommand("update", ods))
        elif tag == OD_REMOVE:
            r = BitReader(data[b:e], f"{name}: ObjectDescriptorRemove")
            ids = [r.read(10) for _ in range((e - b) * 8 // 10)]
            out.append(OdCommand("remove", ids=ids))
        else:
            out.append(OdCommand({ESD_UPDATE: "esd_update", ESD_REMOVE: "esd_remove"}.get(tag, f"0x{tag:02x}")))
    return out


def bt_od(od: ObjectDescriptor) -> Descriptor:
    """An ObjectDescriptor as BT spells it in ``UPDATE OD [...]``.

    >>> bt_od(ObjectDescriptor(10, url="tex.png")).items
    [('objectDescriptorID', '10'), ('URLstring', '"tex.png"')]
    """
    items: list[tuple[str, object]] = [("objectDescriptorID", str(od.od_id))]
    if od.url is not None:
        items.append(("URLstring", '"' + od.url.replace('"', '\\"') + '"'))
    esds = []
    for es in od.streams:
        e: list[tuple[str, object]] = [("ES_ID", str(es.es_id or es.ref_index or 0))]
        if es.url:
            e.append(("URL", '"' + es.url + '"'))
        esds.append(Descriptor("ES_Descriptor", e))
    if esds:
        items.append(("esDescr", esds))
    return Descriptor("ObjectDescriptor", items)


def bt_iod(iod: ObjectDescriptor, streams: list[tuple[EsDescriptor, BifsConfig | None]]) -> Descriptor:
    """The IOD as the BT text spells it (for writing the decoded scene back as BT)."""
    items: list[tuple[str, object]] = [("objectDescriptorID", str(iod.od_id))]
    names = {"OD": "ODProfileLevelIndication", "scene": "sceneProfileLevelIndication",
             "audio": "audioProfileLevelIndication", "visual": "visualProfileLevelIndication",
             "graphics": "graphicsProfileLevelIndication"}
    for k, v in iod.profiles.items():
        items.append((names[k], f"0x{v:02X}"))
    esds = []
    for es, cfg in streams:
        dec: list[tuple[str, object]] = [("objectTypeIndication", str(es.object_type)),
                                         ("streamType", str(es.stream_type))]
        if cfg is not None:
            c: list[tuple[str, object]] = []
            if cfg.node_id_bits:
                c.append(("nodeIDbits", str(cfg.node_id_bits)))
            if cfg.route_id_bits:
                c.append(("routeIDbits", str(cfg.route_id_bits)))
            if cfg.proto_id_bits:
                c.append(("protoIDbits", str(cfg.proto_id_bits)))
            c.append(("isCommandStream", "true" if cfg.is_command_stream else "false"))
            c.append(("pixelMetric", "true" if cfg.pixel_metric else "false"))
            if cfg.pixel_width is not None:
                c += [("pixelWidth", str(cfg.pixel_width)), ("pixelHeight", str(cfg.pixel_height))]
            dec.append(("decSpecificInfo", Descriptor("BIFSConfig", c)))
        esds.append(Descriptor("ES_Descriptor", [("es_id", str(es.es_id)),
                                                 ("decConfigDescr", Descriptor("DecoderConfigDescriptor", dec))]))
    if esds:
        items.append(("esdescr", esds))
    return Descriptor("InitialObjectDescriptor", items)
