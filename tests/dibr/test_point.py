"""PointTextureV2 decoding: a layered sphere encoded by tests/dibr/analytic.py, and bad input."""

from __future__ import annotations

import numpy as np
import pytest

import pyafx
import pyafx.dibr
from pyafx.base.errors import ValidationError

from .analytic import Cam, hit_sphere

N = pyafx.Node


def layered_sphere(cam: Cam, bits: int):
    """Front and back of a unit sphere per pixel: (depth array, colours, normals, truth)."""
    d_max = (1 << (bits + 1)) - 1
    o, d = cam.rays()
    t0, n0 = hit_sphere(o, d, (0, 0, 0), 1.0)
    t1, n1 = hit_sphere(o, d, (0, 0, 0), 1.0, far=True)
    depth, colors, normals = [], [], []
    for k in range(cam.W * cam.H):
        j, i = divmod(k, cam.W)            # row j from the bottom, column i
        vals = []
        for t, n, c in ((t0, n0, (1, 0, 0)), (t1, n1, (0, 0, 1))):
            if np.isfinite(t[j, i]):
                vals.append(round(1 + (1 - (t[j, i] - cam.near) / (cam.far - cam.near)) * (d_max - 1)))
                colors.append(c)
                normals.append(n[j, i])
        depth += [len(vals)] + vals
    return np.array(depth), np.array(colors, float), np.array(normals), d_max


@pytest.mark.parametrize("ortho", [True, False], ids=["orthographic", "perspective"])
def test_layered_sphere_within_one_quantum(ortho):
    cam = (Cam((0.2, 0.1, 4.0), (0, 1, 0), 0.2, (2.6, 2.4), 1.5, 6.5, True, 24, 20) if ortho else
           Cam((0.2, 0.1, 4.0), (1, 0, 0), -0.1, (0.9, 0.8), 1.5, 6.5, False, 24, 20))
    depth, colors, normals, d_max = layered_sphere(cam, bits=11)
    pt = N("PointTextureV2", width=cam.W, height=cam.H, depthNbBits=11, depth=depth, color=colors,
           normal=N("Normal", vector=normals))
    s = pyafx.dibr.decode(N("DepthImageV2", diTexture=pt, **cam.fields()))
    assert len(s) == len(colors) and len(s) > 100
    err = np.abs(np.linalg.norm(s.positions, axis=1) - 1.0)
    assert err.max() <= cam.quantum(d_max) + 1e-5
    np.testing.assert_allclose(s.colors[:, :3], colors, atol=1e-6)
    np.testing.assert_allclose(s.normals, normals, atol=1e-5)
    # two layers: the front (red, layer 0) faces the camera, the back (blue, layer 1) not
    assert set(s.source[:, 2]) == {0, 1}
    assert np.all(s.colors[s.source[:, 2] == 0, 0] == 1)
    # footprint splats in the normal's plane
    assert np.abs((s.axis_u * s.normals).sum(1)).max() < 1e-4


def test_splat_vectors_as_given_and_circles():
    cam = Cam((0, 0, 5), (0, 1, 0), 0.0, (2, 2), 1, 9, True, 2, 2)
    depth = np.array([1, 100, 0, 2, 50, 60, 0])
    u = np.array([[0.1, 0, 0], [0, 0.2, 0], [0.3, 0.4, 0]])
    v = np.array([[0, 0.05, 0], [0, 0, 0.1], [0, 0, 0.5]])
    nrm = np.array([[0, 0, 1], [1, 0, 0], [0, 0, 2.0]])
    pt = N("PointTextureV2", width=2, height=2, depthNbBits=7, depth=depth, splatU=u, splatV=v)
    s = pyafx.dibr.decode(N("DepthImageV2", diTexture=pt, **cam.fields()))
    np.testing.assert_allclose(s.axis_u, u, atol=1e-7)
    np.testing.assert_allclose(s.axis_v, v, atol=1e-7)
    c = np.cross(u, v)
    c /= np.linalg.norm(c, axis=1, keepdims=True) * np.sign(c[:, 2:3] + (c[:, 2:3] == 0))
    np.testing.assert_allclose(s.normals[[0, 2]], c[[0, 2]], atol=1e-6)
    # splatU only + normals: circles of radius |splatU| in the normal's plane
    pt2 = N("PointTextureV2", width=2, height=2, depthNbBits=7, depth=depth, splatU=u,
            normal=N("Normal", vector=nrm))
    s2 = pyafx.dibr.decode(N("DepthImageV2", diTexture=pt2, **cam.fields()))
    r = np.linalg.norm(u, axis=1)
    n_unit = nrm / np.linalg.norm(nrm, axis=1, keepdims=True)
    for a in (s2.axis_u, s2.axis_v):
        np.testing.assert_allclose(np.linalg.norm(a, axis=1), r, rtol=1e-6)
        assert np.abs((a * n_unit).sum(1)).max() < 1e-6
    np.testing.assert_allclose(s2.normals, n_unit, atol=1e-6)


def test_depth_nb_bits_zero_puts_d1_on_the_far_plane():
    pt = N("PointTextureV2", width=1, height=1, depthNbBits=0, depth=[1, 1])
    s = pyafx.dibr.decode(N("DepthImageV2", diTexture=pt, position=(0, 0, 0), nearPlane=1,
                            farPlane=4))
    np.testing.assert_allclose(s.positions, [[0, 0, -4]])


def pt_node(**kw):
    base = dict(width=2, height=2, depthNbBits=5, depth=[1, 7, 0, 2, 9, 10, 0])
    base.update(kw)
    return N("DepthImageV2", def_name="D", diTexture=N("PointTextureV2", def_name="P", **base))


WHERE = "DepthImageV2 'D'.diTexture/PointTextureV2 'P'"


@pytest.mark.parametrize("kw, field, words", [
    (dict(depth=[1, 7, 0, 5, 9]), "depth", "ends early"),
    (dict(depth=[1, 7, 0, 0, 0, 4]), "depth", "left over"),
    (dict(depth=[1, 7, 0, -1, 0, 0]), "depth", "negative"),
    (dict(depth=[1, 64, 0, 0, 0]), "depth", "exceeds d_max = 2^(depthNbBits+1) - 1 = 63"),
    # a depth value (not a count) below 0: no bits hold it
    (dict(depth=[1, 7, 0, 0, 1, -3]), "depth", "depth value -3 (pixel (1, 1), layer 0) is negative"),
    (dict(color=[[1, 0, 0]] * 2), "color", "2 values for 3 depth values"),
    (dict(splatU=[[1, 0, 0]] * 4), "splatU", "4 values for 3"),
    (dict(splatU=[[1, 0, 0]] * 3, splatV=[[0, 1, 0]]), "splatV", "1 values for 3"),
    (dict(splatV=[[0, 1, 0]] * 3), "splatV", "without splatU"),
    (dict(normal=N("Normal", vector=[[0, 0, 1]])), "normal", "1 vectors for 3"),
])
def test_bad_point_texture(kw, field, words):
    with pytest.raises(ValidationError) as e:
        pyafx.dibr.decode(pt_node(**kw))
    assert e.value.path == f"{WHERE}.{field}"
    assert words in e.value.message


def test_pixel_limit_refused_before_allocating():
    # 2^40 pixels claimed by a 3-value array: refused by the limit, not by a MemoryError
    node = pt_node(width=1 << 20, height=1 << 20, depth=[0, 0, 0])
    with pytest.raises(ValidationError, match="exceeds the limit"):
        pyafx.dibr.decode(node)
    with pytest.raises(ValidationError, match="exceeds the limit of 3"):
        pyafx.dibr.decode(pt_node(), max_pixels=3)
