"""Images at full bit depth, VRML row order, and the scene-tree security rule."""

import os
import struct
import zlib

import numpy as np
import pytest
from PIL import Image

from pyafx.base.errors import AccessError, FormatError, ResourceError
from pyafx.media.images import first_existing, load_image, resolve_url, save_image


def _png_raw(img16: np.ndarray) -> bytes:
    """An independent minimal 16-bit PNG encoder (filter 0 on every row)."""
    h, w, c = img16.shape
    ctype = {1: 0, 2: 4, 3: 2, 4: 6}[c]
    rows = b"".join(b"\x00" + img16[y].astype(">u2").tobytes() for y in range(h))

    def chunk(t, d):
        return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xFFFFFFFF)

    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 16, ctype, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b""))


@pytest.mark.parametrize("channels", [1, 2, 3, 4])
def test_16_bit_png_keeps_every_bit(tmp_path, channels):
    rng = np.random.default_rng(channels)
    img = rng.integers(0, 65536, (5, 7, channels)).astype(np.uint16)
    p = tmp_path / "a.png"
    p.write_bytes(_png_raw(img))
    got = load_image(p)
    assert got.dtype == np.uint16 and got.shape == img.shape
    assert np.array_equal(got, img[::-1])          # VRML order: row 0 = bottom of the picture


def test_16_bit_grey_with_pillow_filters(tmp_path):
    # Pillow chooses PNG filters itself; our decoding must agree with Pillow's on grey.
    ramp = (np.add.outer(np.arange(40) * 1500, np.arange(30) * 7) % 65536).astype(np.uint16)
    Image.fromarray(ramp).save(tmp_path / "g.png")
    got = load_image(tmp_path / "g.png")
    assert got.dtype == np.uint16 and np.array_equal(got[::-1, :, 0], ramp)


def test_16_bit_rgb_filters_decode_like_an_independent_decoder(tmp_path):
    img = (np.random.default_rng(3).integers(0, 65536, (9, 11, 3))).astype(np.uint16)
    save_image(tmp_path / "c.png", img, vrml_order=False)
    assert np.array_equal(load_image(tmp_path / "c.png")[::-1], img)


@pytest.mark.parametrize("mode, channels", [("L", 1), ("LA", 2), ("RGB", 3), ("RGBA", 4)])
def test_8_bit_modes(tmp_path, mode, channels):
    arr = np.random.default_rng(0).integers(0, 256, (4, 6, channels)).astype(np.uint8)
    Image.fromarray(arr[:, :, 0] if channels == 1 else arr, mode).save(tmp_path / "x.png")
    got = load_image(tmp_path / "x.png")
    assert got.dtype == np.uint8 and np.array_equal(got, arr[::-1])


def test_jpeg(tmp_path):
    Image.new("RGB", (8, 4), (200, 100, 50)).save(tmp_path / "x.jpg", quality=95)
    got = load_image(tmp_path / "x.jpg")
    assert got.shape == (4, 8, 3) and abs(int(got[0, 0, 0]) - 200) <= 3


def test_size_claim_checked_before_decoding(tmp_path):
    Image.new("L", (300, 300)).save(tmp_path / "big.png")
    with pytest.raises(ResourceError, match="300x300"):
        load_image(tmp_path / "big.png", max_pixels=1000)


def test_not_an_image(tmp_path):
    (tmp_path / "x.png").write_text("hello")
    with pytest.raises(FormatError, match="not a readable image"):
        load_image(tmp_path / "x.png")


def test_security_rules(tmp_path):
    scene_dir = tmp_path / "scene"
    (scene_dir / "tex").mkdir(parents=True)
    (scene_dir / "tex" / "a.png").write_bytes(b"")
    (tmp_path / "secret.png").write_bytes(b"")
    assert resolve_url("tex/a.png", scene_dir) == (scene_dir / "tex" / "a.png").resolve()
    assert resolve_url("tex/../tex/a.png", scene_dir).name == "a.png"
    for bad, why in [("../secret.png", "outside"), (str(tmp_path / "secret.png"), "absolute path"),
                     ("http://example.com/a.png", "network"), ("ftp://x/a.png", "network")]:
        with pytest.raises(AccessError, match=why):
            resolve_url(bad, scene_dir)
    os.symlink(tmp_path / "secret.png", scene_dir / "link.png")
    with pytest.raises(AccessError, match="outside"):
        resolve_url("link.png", scene_dir)
    assert resolve_url("../secret.png", scene_dir, allow_outside=True).name == "secret.png"
    with pytest.raises(AccessError, match="network"):
        resolve_url("https://example.com/a.png", scene_dir, allow_outside=True)
    # file://HOST/... names a file on another machine (a network share), not a local one:
    # refused even with allow_outside; file:///p and file://localhost/p are local
    with pytest.raises(AccessError, match="network"):
        resolve_url(f"file://fileserver.example{tmp_path}/secret.png", scene_dir, allow_outside=True)
    assert resolve_url(f"file://localhost{tmp_path}/secret.png", scene_dir,
                       allow_outside=True).name == "secret.png"


def test_first_existing_tries_urls_in_order(tmp_path):
    (tmp_path / "b.png").write_bytes(b"")
    assert first_existing(["a.png", "b.png"], tmp_path).name == "b.png"
    with pytest.raises(FormatError, match="'a.png': no such file"):
        first_existing(["a.png"], tmp_path)


def _png_claiming(path, width, height):
    Image.fromarray(np.zeros((4, 4), np.uint8)).save(path)
    b = bytearray(path.read_bytes())
    b[16:24] = struct.pack(">II", width, height)           # IHDR width, height
    b[29:33] = struct.pack(">I", zlib.crc32(bytes(b[12:29])) & 0xFFFFFFFF)
    path.write_bytes(bytes(b))


@pytest.mark.parametrize("side", [13_000, 60_000])     # over Pillow's warning / error limits
def test_huge_claimed_image_is_pyafx_s_own_error_without_pillow_warnings(tmp_path, side):
    import warnings

    from PIL import Image as PILImage

    f = tmp_path / "huge.png"
    _png_claiming(f, side, side)
    limit = PILImage.MAX_IMAGE_PIXELS
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ResourceError, match=f"claims {side}x{side} = {side * side} pixels"):
            load_image(f, max_pixels=10**6)
    assert PILImage.MAX_IMAGE_PIXELS == limit          # Pillow's own setting is left as it was
