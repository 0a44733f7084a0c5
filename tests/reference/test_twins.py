"""Each compiled kernel against its slow twin in pyafx/reference/ (small inputs).

The raster, splat and morph pairs are compared in tests/render/test_raster.py,
tests/render/test_splat.py and tests/test_morph.py; the pairs below are the rest.
"""

from __future__ import annotations

import numpy as np
import pytest

from pyafx.reference.dibr_layout import scan_reference, split_reference
from pyafx.reference.mesh_draw import interpolate_derivatives_reference, interpolate_reference
from pyafx.reference.png import unfilter_reference
from pyafx.reference.texture import sample_reference


@pytest.mark.parametrize("repeat", [(True, True), (False, True), (False, False)])
def test_texture_sample_kernel_matches_its_twin(repeat):
    from pyafx.drawables.texture import Texture

    rng = np.random.default_rng(3)
    tex = Texture.from_array(rng.integers(0, 256, (7, 12, 4), dtype=np.uint8), *repeat)
    uv = rng.uniform(-1.5, 2.5, (300, 2)).astype(np.float32)
    uv[5] = [np.nan, 0.5]
    # footprints from sub-texel (level 0) to far beyond the smallest level
    duv = (rng.normal(size=(300, 4)) * np.exp(rng.uniform(-6, 1, (300, 1)))).astype(np.float32)
    for kw in (dict(), dict(duv=duv), dict(duv=duv, lod_bias=-0.7)):
        fast = tex.sample(uv, kw.get("duv"), lod_bias=kw.get("lod_bias", 0.0))
        slow = sample_reference(tex.levels, uv, kw.get("duv"), repeat_s=repeat[0], repeat_t=repeat[1],
                                lod_bias=kw.get("lod_bias", 0.0))
        np.testing.assert_allclose(fast, slow, atol=2e-5)
    assert np.all(tex.sample(uv[5:6]) == 0)


def test_mesh_interp_kernels_match_their_twins():
    from pyafx.draw.mesh_draw import _interp_deriv_kernel, _interp_kernel

    rng = np.random.default_rng(4)
    attr = rng.normal(size=(3 * 9, 5)).astype(np.float32)
    tri = rng.integers(0, 9, 200).astype(np.int32)
    bary = rng.uniform(0, 0.5, (200, 2)).astype(np.float32)
    dbary = rng.normal(size=(200, 4)).astype(np.float32)
    out = np.empty((200, 5), np.float32)
    _interp_kernel(attr, tri, bary, out)
    np.testing.assert_allclose(out, interpolate_reference(attr, tri, bary), atol=1e-5)
    dout = np.empty((200, 10), np.float32)
    _interp_deriv_kernel(attr, tri, dbary, dout)
    np.testing.assert_allclose(dout, interpolate_derivatives_reference(attr, tri, dbary), atol=1e-4)


def _random_layout(rng, n_pixels: int) -> list[int]:
    out = []
    for _ in range(n_pixels):
        n = int(rng.integers(0, 4))
        out += [n] + rng.integers(0, 1000, n).tolist()
    return out


def test_point_texture_layout_kernels_match_their_twins():
    from pyafx.scene.dibr_rules import _scan, _split

    rng = np.random.default_rng(5)
    for trial in range(60):
        n_pixels = int(rng.integers(1, 12))
        depth = _random_layout(rng, n_pixels)
        kind = trial % 4          # 0 valid, 1 a negative count, 2 cut short, 3 values left over
        if kind == 1:
            depth[0] = -int(rng.integers(1, 5))
        elif kind == 2 and len(depth) > 1:
            depth = depth[: int(rng.integers(0, len(depth)))]
        elif kind == 3:
            depth = depth + rng.integers(0, 9, int(rng.integers(1, 4))).tolist()
        arr = np.array(depth, np.int64)
        status = tuple(int(v) for v in _scan(arr, n_pixels))
        assert status == scan_reference(depth, n_pixels), (depth, n_pixels)
        if status[0] == 0:
            fast = _split(arr, n_pixels, status[1])
            for f, s in zip(fast, split_reference(depth, n_pixels)):
                np.testing.assert_array_equal(f, s)
    assert scan_reference([1, 7, 2], 2) == (2, 1, 2)     # pixel 1's count says 2, one value left


@pytest.mark.parametrize("bpp", [1, 3, 8])
def test_png_unfilter_kernel_matches_its_twin(bpp):
    from pyafx.media.png import _unfilter

    rng = np.random.default_rng(6 + bpp)
    height, stride = 9, 4 * bpp
    rows = [bytes([y % 5]) + rng.integers(0, 256, stride, dtype=np.uint8).tobytes() for y in range(height)]
    data = b"".join(rows)
    fast = _unfilter(np.frombuffer(data, np.uint8), height, stride, bpp)
    np.testing.assert_array_equal(fast, unfilter_reference(data, height, stride, bpp))


def test_png_twin_inverts_the_filters_as_written():
    # independent check of the twin itself: filter a known image with each type by hand
    img = np.array([[10, 200, 30, 40], [50, 60, 250, 80]], np.uint8)
    up = (img[1].astype(int) - img[0]) % 256
    sub1 = [img[1, 0], *((img[1, 1:].astype(int) - img[1, :-1]) % 256)]
    for row1 in ([2, *up], [1, *sub1]):
        data = bytes([0, *img[0]]) + bytes(int(v) for v in row1)
        np.testing.assert_array_equal(unfilter_reference(data, 2, 4, 1), img)


def test_splat_twin_uses_the_kernels_sigma():
    from pyafx.reference import splat as twin
    from pyafx.draw import splat

    assert twin.KERNEL_SIGMA_REL == splat.KERNEL_SIGMA_REL
