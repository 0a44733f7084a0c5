"""The compiled kernels of ``pyafx dibr make`` against their plain-numpy twins
(``pyafx/reference/capture.py``, ``pyafx/reference/normals.py``)."""

from __future__ import annotations

import numpy as np
import pytest

from pyafx.draw.camera import Camera


@pytest.mark.parametrize("ortho", [True, False])
@pytest.mark.parametrize("with_normals", [True, False])
def test_surface_samples_match_their_twin(ortho, with_normals):
    from pyafx.draw.capture import surface_samples
    from pyafx.reference.capture import surface_samples as twin

    rng = np.random.default_rng(5)
    pos = rng.uniform(-1, 1, (50 * 3, 3)).astype(np.float32)
    nrm = rng.normal(size=pos.shape).astype(np.float32) if with_normals else None
    tri = rng.integers(0, 50, 400)
    b = rng.uniform(0, 0.5, (400, 2)).astype(np.float32)
    cam = Camera(position=(0.3, -0.2, 5), orientation=(0, 1, 0, 0.2), orthographic=ortho,
                 ortho_size=2.0, width_px=16, height_px=16)
    got, want = surface_samples(pos, nrm, tri, b, cam, True), twin(pos, nrm, tri, b, cam, True)
    np.testing.assert_allclose(got[0], want[0], atol=1e-12)
    np.testing.assert_allclose(got[1], want[1], atol=1e-6)
    np.testing.assert_allclose(got[2], want[2], atol=1e-12)
    # every normal faces the camera: against the view axis (ortho) or the ray (perspective)
    fwd = cam.rotation @ [0, 0, -1]
    ray = fwd if ortho else got[0] - cam.position
    assert np.all(np.sum(got[1] * ray, axis=-1) <= 0)
    # without turning, the normals are the interpolated ones as given
    raw = surface_samples(pos, nrm, tri, b, cam, False)[1]
    assert np.any(np.sum(raw * ray, axis=-1) > 0)
    np.testing.assert_allclose(raw, twin(pos, nrm, tri, b, cam, False)[1], atol=1e-6)


def test_pca_normals_match_their_eigh_twin():
    """Closed-form smallest axes against ``np.linalg.eigh`` on anisotropic neighbourhoods
    (random orientation and axis lengths, including near-planar and near-linear ones)."""
    from pyafx.dibr.normals import pca_normals
    from pyafx.reference.normals import pca_normals as twin

    rng = np.random.default_rng(7)
    n_hoods, k = 3000, 12
    axes = rng.uniform(0.01, 1.0, (n_hoods, 3))
    axes[:500, 0] = 1e-4                                      # almost planar
    axes[500:800, :2] = [1e-3, 1.5e-3]                        # almost linear (ill-posed)
    rot = np.linalg.qr(rng.normal(size=(n_hoods, 3, 3)))[0]
    local = rng.normal(size=(n_hoods, k, 3)) * axes[:, None, :]
    pts = (np.einsum("nij,nkj->nki", rot, local) + rng.uniform(-5, 5, (n_hoods, 1, 3))).reshape(-1, 3)
    nb = np.arange(n_hoods * k).reshape(n_hoods, k).repeat(k, axis=0)   # each point: its hood
    fast, slow = pca_normals(pts, nb), twin(pts, nb)
    np.testing.assert_allclose(np.linalg.norm(fast, axis=1), 1.0, atol=1e-6)
    # the smallest axis is only defined where it is separated from the next one
    cov = np.einsum("nki,nkj->nij", *(2 * [pts[nb] - pts[nb].mean(axis=1, keepdims=True)]))
    ev = np.linalg.eigvalsh(cov)
    good = ev[:, 1] > 1.5 * ev[:, 0]
    assert good.mean() > 0.85
    np.testing.assert_allclose(fast[good], slow[good], atol=2e-4)     # sign rule included
    # elsewhere still an axis of (nearly) least spread
    spread = np.einsum("ni,nij,nj->n", fast, cov, fast)
    assert np.all(spread <= ev[:, 1] * (1 + 1e-6) + 1e-12)


def test_knn_normals_are_the_twin_on_a_cloud():
    """The tree-order query gives each point its own neighbours: same normals as the
    twin fed by a plain cKDTree query, on a noisy torus."""
    from scipy.spatial import cKDTree

    from pyafx.pipeline.authoring import estimate_normals
    from pyafx.reference.normals import pca_normals as twin

    rng = np.random.default_rng(2)
    u, v = rng.uniform(0, 2 * np.pi, (2, 20000))
    p = np.stack([(1 + 0.4 * np.cos(v)) * np.cos(u), (1 + 0.4 * np.cos(v)) * np.sin(u),
                  0.4 * np.sin(v)], axis=1) + rng.normal(scale=1e-3, size=(20000, 3))
    _, idx = cKDTree(p).query(p, k=10)
    fast, slow = estimate_normals(p), twin(p, idx)
    dots = np.sum(fast * slow, axis=1)
    assert np.all(np.abs(dots) > 0.99)          # the same axes (the signs: below)
    # and the normals are the torus's outward ones, inner ring included (the twin's
    # centroid rule turns the inner ring's inwards; the propagation must not)
    c = np.stack([np.cos(u), np.sin(u), np.zeros_like(u)], axis=1)
    true = (p - c) / np.linalg.norm(p - c, axis=1, keepdims=True)
    agree = np.sum(fast * true, axis=1)
    inner = np.cos(v) < -0.5
    assert np.mean(agree > 0.99) > 0.99 and np.mean(agree[inner] > 0.99) > 0.99
    assert np.mean(np.sum(slow * true, axis=1)[inner] < 0) > 0.9     # what the sign rule alone gives


@pytest.mark.parametrize("d_max, n_pix", [(255, 40), (65535, 250_000), (2**32 - 1, 1 << 20)])
def test_packed_layer_order_is_the_two_key_sort(d_max, n_pix):
    """The PointTexture's per-pixel layer order (one packed argsort) is exactly
    ``lexsort((-d, pix))``, ties in input order included; keys that do not fit in 63
    bits (32-bit depth on a 2^20-pixel image with many samples) take the lexsort."""
    from pyafx.dibr.encode import _pixel_depth_order

    rng = np.random.default_rng(4)
    n = 200_000 if n_pix > 1000 else 3000
    pix = rng.integers(0, n_pix, n)
    d = rng.integers(1, min(d_max, 30) + 1, n)                # few depth values: many ties
    np.testing.assert_array_equal(_pixel_depth_order(pix, d, d_max), np.lexsort((-d, pix)))


def test_sign_propagation_is_the_twin():
    from scipy.sparse import random as sparse_random
    from scipy.sparse.csgraph import breadth_first_order

    from pyafx.dibr.normals import _propagate_signs
    from pyafx.reference.normals import propagate_signs

    rng = np.random.default_rng(5)
    g = sparse_random(300, 300, density=0.03, random_state=6, format="csr")
    order, pred = breadth_first_order(g, 0, directed=False, return_predecessors=True)
    n = rng.normal(size=(300, 3))
    fast = np.ones(300)
    _propagate_signs(order.astype(np.int64), pred.astype(np.int64), n, fast)
    assert np.array_equal(fast, propagate_signs(order, pred, n, np.ones(300)))
    assert (fast < 0).any() and (fast > 0).any()
