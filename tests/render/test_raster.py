"""Rasteriser: fill rule, analytic depth/UV, near clipping, twin agreement, lines/points, compositing."""

import numba
import numpy as np
import pytest

from pyafx.drawables import Material, TriangleMesh
from pyafx.draw.camera import Camera
from pyafx.draw.framebuffer import Framebuffer
from pyafx.draw.mesh_draw import draw_lines, draw_mesh, draw_meshes, draw_points, interpolate
from pyafx.draw.raster import (downsample_box, rasterize_lines, rasterize_points,
                                 rasterize_triangles)
from pyafx.reference.raster import rasterize_triangles_ref


def grid_mesh(n, lo, hi, z=0.0, jitter=0.0, seed=0):
    """An n×n quad grid over [lo, hi]² at height z, two CCW triangles per quad."""
    rng = np.random.default_rng(seed)
    g = np.linspace(lo, hi, n + 1)
    X, Y = np.meshgrid(g, g)
    P = np.stack([X, Y, np.full_like(X, z)], -1)
    if jitter:
        P[1:-1, 1:-1, :2] += rng.uniform(-jitter, jitter, (n - 1, n - 1, 2))
    tris = []
    for j in range(n):
        for i in range(n):
            a, b, c, d = P[j, i], P[j, i + 1], P[j + 1, i + 1], P[j + 1, i]
            tris += [a, b, c, a, c, d]
    return np.array(tris, np.float32)


def coverage_count(pos, cam, **kw):
    """How many triangles cover each pixel, each triangle drawn alone."""
    cnt = np.zeros((cam.height_px, cam.width_px), int)
    for t in range(len(pos) // 3):
        cnt += rasterize_triangles(pos[3 * t:3 * t + 3], cam, **kw).mask
    return cnt


@pytest.mark.parametrize("ortho", [True, False])
def test_shared_edges_cover_each_pixel_exactly_once(ortho):
    # Ortho with 1 px per unit and vertices on half-integers puts grid vertices
    # and edges exactly on pixel centres: the top-left rule decides every tie.
    if ortho:
        cam = Camera(position=(0, 0, 10), width_px=24, height_px=24, orthographic=True, ortho_size=24)
        pos = grid_mesh(6, -12.5, 12.5)  # vertices at pixel centres, beyond the image
    else:
        cam = Camera(position=(0.1, 0.05, 6), width_px=32, height_px=32)
        pos = grid_mesh(7, -4, 4, jitter=0.3)
    cnt = coverage_count(pos, cam)
    assert cnt.min() == 1 and cnt.max() == 1


def test_fan_around_a_pixel_centre():
    # 8 triangles meeting at one pixel centre, with spokes along rows/columns/diagonals.
    cam = Camera(position=(0, 0, 10), width_px=16, height_px=16, orthographic=True, ortho_size=16)
    c = np.array([0.5, 0.5, 0.0])  # pixel (8, 7) centre: x = 8.5 → X = 0.5; y = 7.5 → Y = 0.5
    ang = np.arange(9) * np.pi / 4
    ring = c + 6 * np.stack([np.cos(ang), np.sin(ang), 0 * ang], 1)
    pos = np.array([p for k in range(8) for p in (c, ring[k], ring[k + 1])], np.float32)
    cnt = coverage_count(pos, cam)
    assert cnt.max() == 1
    assert cnt[7, 8] == 1
    # every pixel centre strictly inside the octagon's inscribed circle is covered once
    ys, xs = np.mgrid[0:16, 0:16] + 0.5
    r = np.hypot(xs - 8.5, ys - 7.5)
    assert np.all(cnt[r < 5.5] == 1)


def test_back_face_culling_ccw_front():
    cam = Camera(position=(0, 0, 5), width_px=16, height_px=16)
    ccw = np.array([[-1, -1, 0], [1, -1, 0], [0, 1, 0]], np.float32)
    cw = ccw[[0, 2, 1]]
    assert rasterize_triangles(ccw, cam, cull_back=True).mask.sum() > 0
    assert rasterize_triangles(cw, cam, cull_back=True).mask.sum() == 0
    assert rasterize_triangles(cw, cam).mask.sum() == rasterize_triangles(ccw, cam).mask.sum()


def _ray_plane(cam, p0, n):
    """World hit points of every pixel ray with the plane (p0, n) and their depth."""
    d = cam.ray_directions().reshape(-1, 3)
    eye = np.asarray(cam.position, float)
    t = ((p0 - eye) @ n) / (d @ n)
    hit = eye + t[:, None] * d
    fwd = cam.rotation @ np.array([0, 0, -1.0])
    depth = (hit - eye) @ fwd
    return hit.reshape(cam.height_px, cam.width_px, 3), depth.reshape(cam.height_px, cam.width_px)


def test_quad_depth_and_perspective_correct_uv():
    # A tilted quad seen at an angle; uv is the affine parameterisation (s, t).
    cam = Camera(position=(0.3, 1.5, 4), orientation=(1, 0, 0, -0.35), width_px=48, height_px=40)
    o = np.array([-1.5, -1.0, -1.0]); eu = np.array([3.0, 0.0, 0.5]); ev = np.array([0.0, 2.0, -2.0])
    corners = [o, o + eu, o + eu + ev, o + ev]
    uvs = [(0, 0), (1, 0), (1, 1), (0, 1)]
    pos = np.array([corners[i] for i in (0, 1, 2, 0, 2, 3)], np.float32)
    uv = np.array([uvs[i] for i in (0, 1, 2, 0, 2, 3)], np.float32)
    g = rasterize_triangles(pos, cam)
    ys, xs = np.nonzero(g.mask)
    assert len(ys) > 300
    n = np.cross(eu, ev); n /= np.linalg.norm(n)
    hit, depth = _ray_plane(cam, o, n)
    # analytic (s, t): solve o + s eu + t ev = hit (least squares on 3 equations)
    A = np.stack([eu, ev], 1)
    st = np.linalg.lstsq(A, (hit[ys, xs] - o).T, rcond=None)[0].T
    got = interpolate(uv, g.prim[ys, xs], g.bary[ys, xs])
    # Vertices snap to 1/256 px, i.e. move by up to 1/512 px: with uv changing by
    # ~1/30 per pixel that is ~7e-5 in uv and ~3e-5 relative in depth.
    np.testing.assert_allclose(got, st, atol=2e-4)
    np.testing.assert_allclose(g.depth[ys, xs], depth[ys, xs], rtol=1e-4)
    assert np.all((st > -2e-4) & (st < 1 + 2e-4))


def test_barycentric_derivatives_match_finite_differences():
    cam = Camera(position=(0, 0.5, 3), orientation=(1, 0, 0, -0.3), width_px=40, height_px=40)
    pos = np.array([[-2, -1, -1], [2, -1, 0], [0, 2, -2]], np.float32)
    g = rasterize_triangles(pos, cam, derivatives=True)
    m = g.mask
    both = m[:, 1:-1] & m[:, 2:] & m[:, :-2]
    ys, xs = np.nonzero(both)
    xs = xs + 1
    fd = 0.5 * (g.bary[ys, xs + 1] - g.bary[ys, xs - 1])
    np.testing.assert_allclose(g.dbary[ys, xs, 0:2], fd, atol=2e-5)
    bothy = m[1:-1] & m[2:] & m[:-2]
    ys, xs = np.nonzero(bothy)
    ys = ys + 1
    fd = 0.5 * (g.bary[ys + 1, xs] - g.bary[ys - 1, xs])
    np.testing.assert_allclose(g.dbary[ys, xs, 2:4], fd, atol=2e-5)


def test_near_plane_clipping_keeps_the_visible_part():
    # A floor triangle passing under and behind the camera: two corners behind the eye.
    cam = Camera(position=(0, 1, 0), width_px=40, height_px=40, near=0.5)
    pos = np.array([[-30, 0, 20], [30, 0, 20], [0, 0, -30]], np.float32)
    pos = pos[[0, 2, 1]] if np.cross(pos[1] - pos[0], pos[2] - pos[0])[1] < 0 else pos
    g = rasterize_triangles(pos, cam)
    hit, depth = _ray_plane(cam, np.zeros(3), np.array([0.0, 1.0, 0.0]))
    # inside-triangle test in the xz plane for each hit point (barycentric signs)
    a, b, c = pos[:, [0, 2]].astype(float)
    def edge(p, q, r):
        return (q[0] - p[0]) * (r[..., 1] - p[1]) - (q[1] - p[1]) * (r[..., 0] - p[0])
    h = hit[..., [0, 2]]
    e = np.stack([edge(a, b, h), edge(b, c, h), edge(c, a, h)])
    inside = (np.all(e > 1e-6, 0) | np.all(e < -1e-6, 0)) & (depth >= cam.near) & np.isfinite(depth)
    assert inside.sum() > 500  # the lower half of the image sees the floor
    assert np.array_equal(g.mask, inside)
    np.testing.assert_allclose(g.depth[inside], depth[inside], rtol=1e-4)  # 1/512 px snapping


def test_near_plane_cuts_at_near_distance():
    # A wall triangle spanning depths 0.1 … 10 viewed edge-on-ish: nothing nearer than near.
    cam = Camera(position=(0, 0, 0), width_px=32, height_px=32, near=1.0)
    pos = np.array([[-1, -0.5, 1.0], [1, -0.5, 1.0], [0, -0.5, -10]], np.float32)
    g = rasterize_triangles(pos, cam)
    assert g.mask.any()
    assert g.depth[g.mask].min() >= 1.0 - 1e-5


def random_triangles(n, seed):
    rng = np.random.default_rng(seed)
    c = rng.uniform(-2, 2, (n, 1, 3))
    pos = c + rng.normal(0, 0.8, (n, 3, 3))
    pos[::7] *= 4.0  # some large triangles, many crossing the near plane
    pos[5] = pos[5, [0, 0, 1]]  # degenerate
    pos[6, 1, 0] = np.nan  # NaN corner
    return pos.reshape(-1, 3).astype(np.float32)


@pytest.mark.parametrize("ortho,cull", [(False, False), (False, True), (True, False)])
def test_fast_matches_slow_twin(ortho, cull):
    cam = Camera(position=(0.2, -0.1, 3.0), orientation=(0.3, 1, 0, 0.4), width_px=48, height_px=40,
                 near=0.3, orthographic=ortho, ortho_size=6.0)
    pos = random_triangles(60, seed=3 + ortho + 2 * cull)
    g = rasterize_triangles(pos, cam, cull_back=cull)
    prim, bary, depth = rasterize_triangles_ref(pos, cam, cull_back=cull)
    assert g.mask.sum() > 200
    assert np.array_equal(g.prim, prim)
    m = prim >= 0
    np.testing.assert_allclose(g.bary[m], bary[m], atol=1e-5)
    np.testing.assert_array_equal(g.depth, depth)


def test_deterministic_across_thread_counts():
    cam = Camera(position=(0, 0, 4), width_px=64, height_px=64)
    pos = random_triangles(300, seed=9)
    nt = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        a = rasterize_triangles(pos, cam, derivatives=True)
    finally:
        numba.set_num_threads(nt)
    b = rasterize_triangles(pos, cam, derivatives=True)
    assert np.array_equal(a.prim, b.prim) and np.array_equal(a.bary, b.bary)
    assert np.array_equal(a.dbary, b.dbary) and np.array_equal(a.depth, b.depth)


def test_depth_test_against_existing_buffer_and_ties():
    cam = Camera(position=(0, 0, 5), width_px=16, height_px=16)
    tri = np.array([[-2, -2, 0], [2, -2, 0], [0, 2, 0]], np.float32)
    wall = np.full((16, 16), 4.0, np.float32)  # something at depth 4 in front (tri is at 5)
    assert rasterize_triangles(tri, cam, wall).mask.sum() == 0
    g = rasterize_triangles(np.concatenate([tri, tri]), cam)  # coincident: first wins
    assert set(np.unique(g.prim)) == {-1, 0}
    far = Camera(position=(0, 0, 5), width_px=16, height_px=16, far=4.0)
    assert rasterize_triangles(tri, far).mask.sum() == 0


def test_lines_and_points():
    cam = Camera(position=(0, 0, 10), width_px=20, height_px=20, orthographic=True, ortho_size=20)
    seg = np.array([[-5, 0.25, 0], [5, 0.25, 0]], np.float32)  # row y = 10 - 0.25 = 9.75 → 9
    g = rasterize_lines(seg, cam)
    assert np.array_equal(np.nonzero(g.mask)[0], np.full(g.mask.sum(), 9))
    cols = np.nonzero(g.mask[9])[0]
    assert cols.min() == 5 and cols.max() == 14
    t = g.bary[9, cols, 0]
    np.testing.assert_allclose(t, (cols + 0.5 - 5) / 10, atol=0.06)
    wall = np.full((20, 20), np.inf, np.float32); wall[:, :10] = 1.0  # occluder on the left
    assert rasterize_lines(seg, cam, wall).mask[:, :10].sum() == 0
    p = rasterize_points([[0.2, 0.2, 0], [100, 0, 0], [np.nan, 0, 0]], cam)
    assert np.argwhere(p.mask).tolist() == [[9, 10]]
    fb = Framebuffer.create(20, 20)
    assert draw_lines(seg, cam, fb, colors=[[1, 0, 0, 1], [0, 0, 1, 1]]) == 10
    assert fb.color[9, 5, 0] > 0.9 and fb.color[9, 14, 2] > 0.9
    assert draw_points([[0.2, 0.2, 0]], cam, fb, color=(0, 1, 0, 1)) == 0  # same depth as the line: strict test
    assert draw_points([[0.2, 0.2, 1]], cam, fb, color=(0, 1, 0, 1)) == 1
    assert fb.color[9, 10].tolist() == [0, 1, 0, 1]


def test_downsample_box():
    img = np.zeros((4, 6, 3), np.float32); img[:2, :2] = 1
    out = downsample_box(img, 2)
    assert out.shape == (2, 3, 3) and out[0, 0, 0] == 1 and out[1, 1, 0] == 0


def test_transparency_blending_order():
    cam = Camera(position=(0, 0, 5), width_px=16, height_px=16)
    tri = lambda z: np.array([[-3, -3, z], [3, -3, z], [0, 3, z]], np.float32)
    mat = lambda rgb, tr: Material(diffuse=(0, 0, 0), emissive=rgb, transparency=tr)
    red = TriangleMesh(tri(1.0), material=mat((1, 0, 0), 0.5))
    green = TriangleMesh(tri(0.5), material=mat((0, 1, 0), 0.5))
    blue = TriangleMesh(tri(0.0), material=mat((0, 0, 1), 0.0))
    fb = Framebuffer.create(16, 16, background=(0, 0, 0, 1))
    # given front-to-back, draw_meshes must still blend blue ← green ← red
    draw_meshes([red, green, blue], cam, fb)
    expect = np.array([0, 0, 1.0])
    expect = 0.5 * np.array([0, 1.0, 0]) + 0.5 * expect
    expect = 0.5 * np.array([1.0, 0, 0]) + 0.5 * expect
    np.testing.assert_allclose(fb.color[9, 8, :3], expect, atol=1e-6)
    assert fb.depth[9, 8] == pytest.approx(5.0)  # only the opaque blue wrote depth


def test_draw_mesh_skips_nan_and_degenerate():
    cam = Camera(position=(0, 0, 5), width_px=16, height_px=16)
    pos = np.array([[-1, -1, 0], [1, -1, 0], [0, 1, 0],
                    [0, 0, 0], [0, 0, 0], [1, 1, 0],
                    [np.nan, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32)
    fb = Framebuffer.create(16, 16)
    assert draw_mesh(TriangleMesh(pos), cam, fb) == 32


def test_guard_band_clipping_of_huge_triangles():
    # Corners ~1e7 px off-screen (beyond the 2**20 px guard band) but in front.
    cam = Camera(position=(0, 0, 1), width_px=40, height_px=32, near=0.01)
    pos = np.array([[-1e5, -1e5, 0], [1e5, -1e5, 0], [0, 1e5, 0],
                    [-1e5, 0.2, 0.5], [1e5, 0.2, 0.5], [0, 0.3, 0.5]], np.float32)
    g = rasterize_triangles(pos, cam)
    prim, bary, depth = rasterize_triangles_ref(pos, cam)
    assert g.mask.all()  # the first triangle covers everything
    assert (g.prim == 1).any()  # the thin sliver in front shows through
    assert np.array_equal(g.prim, prim)
    np.testing.assert_allclose(g.bary, bary, atol=1e-5)
    hit, d = _ray_plane(cam, np.zeros(3), np.array([0, 0, 1.0]))
    np.testing.assert_allclose(g.depth[g.prim == 0], d[g.prim == 0], rtol=1e-5)


def test_time_dependent_texture_frame():
    from pyafx.draw.multitexture import MultiTextureSpec
    from pyafx.drawables.texture import Texture

    class Movie:  # MovieTexture-like: a frame per time
        def frame(self, time):
            return Texture.from_array(np.full((2, 2, 3), 1.0 if time >= 1 else 0.0, np.float32))

    cam = Camera(position=(0, 0, 5), width_px=16, height_px=16)
    tri = np.array([[-2, -2, 0], [2, -2, 0], [0, 2, 0]], np.float32)
    mesh = TriangleMesh(tri, texcoords=[np.zeros((3, 2), np.float32)],
                        textures=[MultiTextureSpec.single(Movie())])
    for t, v in ((0.0, 0.0), (2.0, 1.0)):
        fb = Framebuffer.create(16, 16)
        draw_mesh(mesh, cam, fb, time_s=t)
        assert fb.color[9, 8, 0] == v


def test_setup_keeps_input_order_with_clipped_triangles():
    # Triangles crossing the near plane or the guard band are set up by their own kernel
    # (_clip_triangles) and merged back by triangle id: the slots must stay in input
    # order (the strict z-test makes the first drawn win), a fan's triangles together.
    from pyafx.draw import raster

    cam = Camera(position=(0.2, -0.1, 3.0), orientation=(0.3, 1, 0, 0.4), width_px=48, height_px=40,
                 near=0.3)
    pos = random_triangles(200, seed=4)
    view, params = raster.camera_params(cam)
    tid, fx, fy, z, bbox, cidx, B = raster._setup_all(pos, view, params, False, 48, 40)
    clipped = cidx >= 0
    assert clipped.any() and (~clipped).any()
    assert np.all(np.diff(tid) >= 0)
    assert np.array_equal(cidx[clipped], np.arange(len(B)))
    # a clipped triangle's fan corners are convex combinations of its three corners
    np.testing.assert_allclose(B.sum(axis=2), 1.0, atol=1e-12)
    assert (B >= -1e-12).all()
