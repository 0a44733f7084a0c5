"""Object descriptors and BIFSConfig on hand-built bytes (ISO/IEC 14496-1 §7.2, 14496-11 §8.5)."""

from __future__ import annotations

import pytest

from pyafx.base.errors import FormatError
from pyafx.formats.bifs.descriptors import (bifs_config, bt_iod, parse_es_descriptor, parse_iod,
                                            parse_od_commands)


def desc(tag: int, body: bytes) -> bytes:
    """tag, then the size in 7-bit groups (high bit = more), as 14496-1 §8.3.3."""
    n = len(body)
    groups = [n & 0x7F]
    while n > 0x7F:
        n >>= 7
        groups.append(0x80 | (n & 0x7F))
    return bytes([tag]) + bytes(reversed(groups)) + body


def test_bifs_config_v1_and_v2():
    # v1: nodeIDbits 5 = 00101, routeIDbits 3 = 00011, command stream, pixelMetric, no size.
    v1 = bifs_config(bytes([0b00101000, 0b11110000]), 1)
    assert (v1.node_id_bits, v1.route_id_bits, v1.is_command_stream, v1.pixel_metric) == (5, 3, True, True)
    assert v1.pixel_width is None and v1.proto_id_bits == 0
    # v2: 3DMC 0, PMF 1, node 4, route 2, proto 6, command stream, no metric, size 640x480.
    bits = "0" "1" "00100" "00010" "00110" "1" "0" "1" + format(640, "016b") + format(480, "016b")
    bits += "0" * (-len(bits) % 8)
    v2 = bifs_config(int(bits, 2).to_bytes(len(bits) // 8, "big"), 2)
    assert (v2.version, v2.use_predictive_mf, v2.use_3d_mesh_coding) == (2, True, False)
    assert (v2.node_id_bits, v2.route_id_bits, v2.proto_id_bits) == (4, 2, 6)
    assert (v2.pixel_metric, v2.pixel_width, v2.pixel_height) == (False, 640, 480)
    with pytest.raises(FormatError, match="object type 4 is not supported"):
        bifs_config(b"\0\0", 4)
    # hasSize set, then only 11 bits where pixelWidth needs 16.
    with pytest.raises(FormatError, match=r"BIFSConfig: bit 13: pixelWidth needs 16 bits, only 11 left"):
        bifs_config(bytes([0b00001000, 0b00111000, 0x10]), 1)


def test_es_descriptor_with_every_optional_part():
    dec = desc(0x04, bytes([2, (3 << 2) | 1]) + (300).to_bytes(3, "big") + (9000).to_bytes(4, "big")
               + (4000).to_bytes(4, "big") + desc(0x05, b"\x08\x28"))
    body = (7).to_bytes(2, "big") + bytes([0x80 | 0x40 | 0x20 | 5]) + (3).to_bytes(2, "big") \
        + bytes([5]) + b"a.mp4" + (9).to_bytes(2, "big") + dec + desc(0x06, b"\x02")
    es = parse_es_descriptor(desc(0x03, body))
    assert (es.es_id, es.depends_on, es.url, es.ocr_es_id) == (7, 3, "a.mp4", 9)
    assert (es.object_type, es.stream_type, es.buffer_size, es.max_bitrate, es.avg_bitrate) == \
        (2, 3, 300, 9000, 4000)
    assert es.decoder_specific == b"\x08\x28"


def test_descriptor_sizes_are_checked():
    with pytest.raises(FormatError, match=r"esds: byte 0: descriptor 0x03 of 100 bytes runs past its parent"):
        parse_es_descriptor(bytes([0x03, 100]) + bytes(10))
    with pytest.raises(FormatError, match=r"size field longer than 4 bytes"):
        parse_es_descriptor(bytes([0x03, 0x80, 0x80, 0x80, 0x80, 0x01]))
    with pytest.raises(FormatError, match=r"ES_Descriptor needs 3 bytes"):
        parse_es_descriptor(desc(0x03, b"\x00"))
    with pytest.raises(FormatError, match="expected an ES_Descriptor"):
        parse_es_descriptor(desc(0x04, bytes(13)))
    # A 128-byte body takes a two-byte size (0x81 0x00).
    big = desc(0x03, bytes(3) + desc(0x06, bytes(123)))
    assert big[1:3] == b"\x81\x00" and parse_es_descriptor(big).es_id == 0


def test_iod_with_profiles_and_track_references():
    head = ((1 << 6) | 0b001111).to_bytes(2, "big")          # OD id 1, no URL, reserved bits
    iod = parse_iod(desc(0x10, head + bytes([0xFF, 0xFE, 0x01, 0x02, 0xFE]) + desc(0x0E, (3).to_bytes(4, "big"))))
    assert iod.od_id == 1 and iod.profiles == {"OD": 0xFF, "scene": 0xFE, "audio": 1, "visual": 2, "graphics": 0xFE}
    assert [s.track_id for s in iod.streams] == [3]
    text = bt_iod(iod, [])
    assert text.get("objectDescriptorID") == "1" and text.get("sceneProfileLevelIndication") == "0xFE"


def test_od_update_with_url_and_remove():
    od = desc(0x01, ((10 << 6) | 0x20 | 0x1F).to_bytes(2, "big") + bytes([7]) + b"tex.png")
    od2 = desc(0x11, ((11 << 6) | 0x1F).to_bytes(2, "big") + desc(0x0F, (1).to_bytes(2, "big")))
    remove = desc(0x02, int("0000001010" "0000001011" "0000", 2).to_bytes(3, "big"))
    cmds = parse_od_commands(desc(0x01, od + od2) + remove)
    assert [c.kind for c in cmds] == ["update", "remove"]
    a, b = cmds[0].descriptors
    assert (a.od_id, a.url) == (10, "tex.png")
    assert (b.od_id, b.url, b.streams[0].ref_index) == (11, None, 1)
    assert cmds[1].ids == [10, 11]
