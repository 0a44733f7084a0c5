"""MPEG-4 Systems descriptors written (ISO/IEC 14496-1 §7.2), the inverse of
:mod:`.descriptors`: BIFSConfig, ES_Descriptor (with its DecoderConfig and the MP4
files' predefined SLConfig), the MP4 InitialObjectDescriptor, MP4 ObjectDescriptors and
the OD commands of an object-descriptor stream.

Examples
--------
>>> from pyafx.formats.bifs.descriptors import bifs_config
>>> cfg = BifsConfig(node_id_bits=3, route_id_bits=1, pixel_metric=True, pixel_width=400, pixel_height=400)
>>> bifs_config(bifs_config_bytes(cfg), 1) == cfg
True
>>> descriptor(0x05, b"ab").hex()
'05026162'
"""

from __future__ import annotations

from pyafx.formats.bifs.bitwriter import BitWriter
from pyafx.formats.bifs.descriptors import (DECCONFIG_TAG, DSI_TAG, ES_ID_INC_TAG, ES_ID_REF_TAG, ES_TAG,
                                            ESD_REMOVE, ESD_REMOVE_REF, ESD_UPDATE, MP4_IOD_TAG, MP4_OD_TAG, OD_REMOVE, OD_UPDATE, SLCONFIG_TAG,
                                            BifsConfig, EsDescriptor, ObjectDescriptor)


def descriptor(tag: int, body: bytes) -> bytes:
    """``tag``, the size in as few 7-bit bytes as it needs, then ``body``."""
    n = len(body)
    if n >= 1 << 28:
        raise ValueError(f"descriptor 0x{tag:02x} of {n} bytes exceeds the 28-bit size")
    sizes = [n & 0x7F]
    n >>= 7
    while n:
        sizes.append(0x80 | (n & 0x7F))
        n >>= 7
    return bytes([tag]) + bytes(reversed(sizes)) + body


def bifs_config_bytes(cfg: BifsConfig) -> bytes:
    """The BIFSConfig (v1) or BIFSv2Config (14496-11 §8.5) of ``cfg``."""
    w = BitWriter()
    if cfg.version == 2:
        w.bit(cfg.use_3d_mesh_coding)
        w.bit(cfg.use_predictive_mf)
    w.write(cfg.node_id_bits, 5)
    w.write(cfg.route_id_bits, 5)
    if cfg.version == 2:
        w.write(cfg.proto_id_bits, 5)
    w.bit(cfg.is_command_stream)
    if cfg.is_command_stream:
        w.bit(cfg.pixel_metric)
        has_size = cfg.pixel_width is not None and cfg.pixel_height is not None
        w.bit(has_size)
        if has_size:
            w.write(cfg.pixel_width, 16)
            w.write(cfg.pixel_height, 16)
    return w.getvalue()


def es_descriptor_bytes(es: EsDescriptor) -> bytes:
    """An ES_Descriptor with its DecoderConfigDescriptor and the SLConfig MP4 files use
    (predefined 2: the timing comes from the track)."""
    flags = (0x80 if es.depends_on else 0) | (0x40 if es.url else 0) | (0x20 if es.ocr_es_id else 0)
    body = es.es_id.to_bytes(2, "big") + bytes([flags])
    if es.depends_on:
        body += es.depends_on.to_bytes(2, "big")
    if es.url:
        u = es.url.encode("utf-8")
        body += bytes([len(u)]) + u
    if es.ocr_es_id:
        body += es.ocr_es_id.to_bytes(2, "big")
    dec = bytes([es.object_type, (es.stream_type << 2) | 0x01])
    dec += es.buffer_size.to_bytes(3, "big") + es.max_bitrate.to_bytes(4, "big") + es.avg_bitrate.to_bytes(4, "big")
    if es.decoder_specific:
        dec += descriptor(DSI_TAG, es.decoder_specific)
    body += descriptor(DECCONFIG_TAG, dec) + descriptor(SLCONFIG_TAG, bytes([2]))
    return descriptor(ES_TAG, body)


_PROFILES = ("OD", "scene", "audio", "visual", "graphics")


def iod_bytes(od_id: int, profiles: dict[str, int], track_ids: list[int]) -> bytes:
    """The MP4 InitialObjectDescriptor (``iods``): profiles and an ES_ID_Inc per track."""
    head = ((od_id & 0x3FF) << 6) | 0x0F     # URL_Flag 0, includeInlineProfileLevelFlag 0, reserved 1111
    body = head.to_bytes(2, "big") + bytes(profiles.get(k, 0xFF) & 0xFF for k in _PROFILES)
    for t in track_ids:
        body += descriptor(ES_ID_INC_TAG, t.to_bytes(4, "big"))
    return descriptor(MP4_IOD_TAG, body)


def od_bytes(od: ObjectDescriptor) -> bytes:
    """An MP4 ObjectDescriptor: its URL, or its streams (ES_ID_Ref by ``ref_index``, else
    the full ES_Descriptor)."""
    url = od.url.encode("utf-8") if od.url is not None else None
    head = ((od.od_id & 0x3FF) << 6) | (0x20 if url is not None else 0) | 0x1F
    body = head.to_bytes(2, "big")
    if url is not None:
        body += bytes([len(url)]) + url
    else:
        for es in od.streams:
            if es.ref_index is not None:
                body += descriptor(ES_ID_REF_TAG, es.ref_index.to_bytes(2, "big"))
            else:
                body += es_descriptor_bytes(es)
    return descriptor(MP4_OD_TAG, body)


def od_update_bytes(ods: list[ObjectDescriptor]) -> bytes:
    """An ObjectDescriptorUpdate command."""
    return descriptor(OD_UPDATE, b"".join(od_bytes(od) for od in ods))


def esd_update_bytes(od_id: int, streams: list[EsDescriptor]) -> bytes:
    """An ES_DescriptorUpdate: the OD id in 10 bits, then the ES descriptors (ES_ID_Ref by
    ``ref_index``, else full) from bit 10 on, not byte-aligned (as GPAC writes and reads it)."""
    w = BitWriter()
    w.write(od_id, 10)
    for es in streams:
        if es.ref_index is not None:
            w.raw_bytes(descriptor(ES_ID_REF_TAG, es.ref_index.to_bytes(2, "big")))
        else:
            w.raw_bytes(es_descriptor_bytes(es))
    return descriptor(ESD_UPDATE, w.getvalue())


def esd_remove_bytes(od_id: int, ids: list[int], refs: bool) -> bytes:
    """An ES_DescriptorRemove: the OD id (10 bits, 6 reserved), then 16-bit ES ids, or in
    MP4 files (``refs``) indexes into the OD track's ``mpod`` references (tag 0x07)."""
    body = ((od_id & 0x3FF) << 6).to_bytes(2, "big") + b"".join(i.to_bytes(2, "big") for i in ids)
    return descriptor(ESD_REMOVE_REF if refs else ESD_REMOVE, body)


def od_remove_bytes(ids: list[int]) -> bytes:
    """An ObjectDescriptorRemove command (10-bit ids, zero-padded to a byte)."""
    w = BitWriter()
    for i in ids:
        w.write(i, 10)
    return descriptor(OD_REMOVE, w.getvalue())


__all__ = ["descriptor", "bifs_config_bytes", "es_descriptor_bytes", "iod_bytes", "od_bytes",
           "od_update_bytes", "od_remove_bytes", "esd_update_bytes", "esd_remove_bytes"]
