"""DIBR authoring (issue 14): encoding maths, captures, ``pyafx.make_dibr`` and ``dibr make``.

Known answers come from closed forms (the camera arithmetic written out, a sphere's
radius, the generators in mesh_shapes.py), from the decoder (an independent
module that existed before the encoder), and from the slow twin of the capture kernel.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import pyafx
from pyafx.dibr.camera import DepthCamera
from pyafx.dibr.encode import (LIT, UNLIT, box_cameras, lighting_of, point_texture,
                               quantise_depth)
from pyafx.draw.camera import Camera

from . import mesh_shapes as ms


REPO = Path(__file__).resolve().parents[2]


def _cli(*args, cwd):
    # run from a scratch folder, so put this checkout first on the path
    env = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    return subprocess.run([sys.executable, "-m", "pyafx.cli.main", *map(str, args)], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=600)


# ------------------------------------------------------------------ encoding maths

@pytest.mark.parametrize("ortho", [True, False])
def test_quantised_depth_decodes_within_half_a_quantum(ortho):
    rng = np.random.default_rng(1)
    cam = DepthCamera.from_fields(position=(0.3, -1, 4), orientation=(0.2, 1, 0.1, 0.4),
                                  fov=(1.5, 1.1) if ortho else (0.7, 0.5), near=1.0, far=6.0,
                                  orthographic=ortho, width_px=40, height_px=30, d_max=65535)
    i, j = rng.integers(0, 40, 200), rng.integers(0, 30, 200)
    dist = rng.uniform(1.0, 6.0, 200)
    d = quantise_depth(cam, dist)
    # the decoder's arithmetic, written out: dist = near + (1 - (d-1)/(dmax-1))·(far-near)
    back = 1.0 + (1.0 - (d.astype(float) - 1) / 65534) * 5.0
    assert np.abs(back - dist).max() <= 0.5 * cam.quantum() + 1e-12
    # the pixel centre decodes back to its own pixel (the inverse maths of camera.py)
    pts = cam.pixel_to_local(i, j, d)
    ii, jj, dd = cam.local_to_pixel(pts)
    assert np.allclose(ii, i) and np.allclose(jj, j) and np.allclose(dd, d)
    assert quantise_depth(cam, np.array([np.inf, 0.5, 7.0])).tolist() == [0, 0, 0]


def test_box_views_share_one_square_pixel_lattice():
    cams = dict(box_cameras((-1, -0.5, -0.25), (1, 0.5, 0.25), 40))
    h = cams["front"].fov[0] / cams["front"].width_px
    for name, cam in cams.items():
        assert np.isclose(cam.fov[0] / cam.width_px, h) and np.isclose(cam.fov[1] / cam.height_px, h)
        # the box lies between near and far
        corners = np.array([[x, y, z] for x in (-1, 1) for y in (-.5, .5) for z in (-.25, .25)])
        dist = (corners - cam.position) @ cam.view_axis
        assert dist.min() >= cam.near - 1e-9 and dist.max() <= cam.far + 1e-9, name
    # front's pixel centres and right's have the same y values (one lattice)
    yf = cams["front"].pixel_to_local([0] * 5, np.arange(5), [1] * 5)[:, 1]
    yr = cams["right"].pixel_to_local([0] * 5, np.arange(5), [1] * 5)[:, 1]
    assert np.allclose(yf, yr)


def test_point_texture_layout_is_what_the_decoder_reads():
    from pyafx.dibr.point import point_texture_view

    rng = np.random.default_rng(2)
    cam = DepthCamera.from_fields(position=(0, 0, 3), orientation=(0, 0, 1, 0), fov=(2, 2),
                                  near=1.0, far=5.0, orthographic=True, width_px=6, height_px=5,
                                  d_max=(1 << 12) - 1)
    n = 60
    i, j, dist = rng.integers(0, 6, n), rng.integers(0, 5, n), rng.uniform(1, 5, n)
    col = rng.uniform(0, 1, (n, 4)).astype(np.float32)
    node, kept = point_texture(cam, i, j, dist, col)
    tex = node.get("diTexture")
    assert kept == n and tex.get("depthNbBits") == 11
    v = point_texture_view(node, tex, "PT")
    d = quantise_depth(cam, dist)
    want = sorted(zip((j * 6 + i).tolist(), (-d.astype(int)).tolist()))
    got = list(zip(v.pixel.tolist(), (-v.depth[:, 0]).tolist()))
    assert got == want                       # per pixel, nearest first (layer order)
    assert np.all(v.layer[1:][v.pixel[1:] == v.pixel[:-1]] > 0)


# ------------------------------------------------------------------ captures

def test_all_fragment_scan_matches_its_twin():
    from pyafx.draw.capture import ortho_fragments
    from pyafx.reference.capture import ortho_fragments as twin

    rng = np.random.default_rng(3)
    tris = rng.uniform(-1, 1, (40 * 3, 3))
    cam = Camera(position=(0, 0, 5), orthographic=True, ortho_size=2.2, width_px=37, height_px=29)
    fast = ortho_fragments(tris, cam)
    slow = twin(tris, cam)
    key = lambda r: sorted(zip(r[2].tolist(), r[0].tolist()))    # (triangle, pixel)
    kf, ks = set(key(fast)), set(key(slow))
    assert kf <= ks                        # the twin also counts shared-edge ties twice
    assert len(ks - kf) <= 2 and len(kf) > 1000
    zf = dict(zip(zip(fast[2].tolist(), fast[0].tolist()), fast[1]))
    zs = dict(zip(zip(slow[2].tolist(), slow[0].tolist()), slow[1]))
    assert max(abs(zf[k] - zs[k]) for k in kf) < 1e-9


def test_capture_view_is_the_sphere_seen_at_pixel_centres():
    from pyafx.draw.capture import capture_view
    from pyafx.pipeline.authoring import _scene_meshes

    meshes = _scene_meshes(ms.sphere(256, 128), 0.0)
    cam = Camera(position=(0, 0, 3), orthographic=True, ortho_size=2.4, width_px=48, height_px=48)
    cap = capture_view(meshes, cam)
    # every captured point lies on the unit sphere (polygon sag 1 - cos(pi/128) < 3.1e-4)
    r = np.linalg.norm(cap.points, axis=1)
    assert np.abs(r - 1).max() < 4e-4
    # and the set of pixels is the analytic disc (centres inside radius 1, up to the sag)
    x = (cap.pixel % 48 + 0.5) / 48 * 2.4 - 1.2
    y = 1.2 - (cap.pixel // 48 + 0.5) / 48 * 2.4
    assert np.all(x * x + y * y <= 1.0 + 1e-9)
    ys, xs = np.mgrid[0:48, 0:48] + 0.5
    inside = ((xs / 48 * 2.4 - 1.2) ** 2 + (1.2 - ys / 48 * 2.4) ** 2) < 0.995
    assert inside.sum() <= len(cap.pixel) <= (((xs / 48 * 2.4 - 1.2) ** 2 + (1.2 - ys / 48 * 2.4) ** 2) < 1).sum()
    assert np.allclose(cap.dist, 3 - cap.points[:, 2])
    assert np.all(np.einsum("ij,ij->i", cap.normal, cap.points) > 0.99)


# ------------------------------------------------------------------ make

@pytest.fixture(scope="module")
def sphere_made(tmp_path_factory):
    folder = tmp_path_factory.mktemp("sphere")
    src = ms.sphere(192, 96)
    return src, pyafx.make_dibr(src, folder, layout="box", resolution=256)


def test_made_sphere_decodes_onto_the_sphere_with_its_colours(sphere_made):
    src, made = sphere_made
    names = [n.def_name for n in made.roots[1].get("children")]
    assert made.roots[1].def_name == "SPHERE" and names[0] == "SPHERE_front" and len(names) == 6
    assert lighting_of(made.roots) == UNLIT             # no Material: unlit
    s = pyafx.dibr.decode(made)
    r = np.linalg.norm(s.positions.astype(np.float64), axis=1)
    quantum = max((n.get("farPlane") - n.get("nearPlane")) / 65534 for n in made.roots[1].get("children"))
    assert np.abs(r - 1).max() < 6e-4 + quantum        # sag of a 192 x 96 sphere + a quantum
    # colours: the smooth field at the point, within 8-bit rounding + vertex interpolation
    want = ms.smooth_colour(s.positions.astype(np.float64))
    assert np.abs(s.colors[:, :3] - want).max() < 0.02
    assert np.all(np.einsum("ij,ij->i", s.normals, s.positions / r[:, None]) > 0.98)


def test_box_layout_of_a_sphere_meets_the_quality_targets(sphere_made):
    """Small case of docs/dibr-quality.md at 256² (the targets are for 512²): IoU >= 0.99,
    no holes; PSNR >= 28.5 dB — the error is a one-pixel ring at the silhouette, whose
    share halves at 512² (measured there: >= 30 dB)."""
    sys.path.insert(0, str(REPO / "tools"))
    from dibr_quality import compare, novel_cameras

    src, made = sphere_made
    for cam in novel_cameras((-1, -1, -1), (1, 1, 1), 2, 256):
        ref = pyafx.render(src, camera=cam, supersample=4)
        m = compare(ref, pyafx.render(made, camera=cam))
        assert m["iou"] >= 0.99 and m["holes"] == 0 and m["psnr"] >= 28.5, m


def test_point_layout_sees_into_the_cavity_that_the_box_misses(tmp_path):
    sys.path.insert(0, str(REPO / "tools"))
    from dibr_quality import camera_towards, compare

    src = ms.cavity_block(16)
    box = pyafx.make_dibr(src, tmp_path / "b", layout="box", resolution=96)
    pt = pyafx.make_dibr(src, tmp_path / "p", layout="point", resolution=96)
    kinds = [n.get("diTexture").decl.name for n in pt.roots[1].get("children")]
    assert kinds == ["PointTextureV2"] * 3
    # looking down into the well
    cam = camera_towards((0.35, 1.0, 0.5), (-1, -.8, -1), (1, .8, 1), 96)
    ref = pyafx.render(src, camera=cam, supersample=4)
    mb, mp = compare(ref, pyafx.render(box, camera=cam)), compare(ref, pyafx.render(pt, camera=cam))
    assert mb["holes"] > 100                            # the well's walls were never captured
    assert mp["holes"] == 0 and mp["iou"] >= 0.99 and mp["psnr"] >= mb["psnr"] + 3, (mb, mp)


def test_lit_source_is_made_lit_and_renders_like_the_mesh(tmp_path):
    sys.path.insert(0, str(REPO / "tools"))
    from dibr_quality import compare, novel_cameras

    src = ms.textured_box(tmp_path / "src", 32)
    made = pyafx.make_dibr(src, tmp_path / "out", resolution=96)
    assert lighting_of(made.roots) == LIT
    cam = novel_cameras((-1, -.7, -.5), (1, .7, .5), 2, 96)[1]
    ref = pyafx.render(src, camera=cam, supersample=4)
    lit = compare(ref, pyafx.render(made, camera=cam))
    unlit = compare(ref, pyafx.render(made, camera=cam, dibr_lighting=False))
    assert lit["psnr"] >= 26 and lit["psnr"] >= unlit["psnr"] + 6, (lit, unlit)


def test_lit_material_colour_is_the_stored_albedo(tmp_path):
    scene = pyafx.loads('#VRML V2.0 utf8\nDEF B Shape { appearance Appearance { material Material '
                        '{ diffuseColor 0.2 0.6 0.3 } } geometry Box { } }')
    made = pyafx.make_dibr(scene, tmp_path, resolution=32)
    assert lighting_of(made.roots) == LIT
    s = pyafx.dibr.decode(made)
    assert np.abs(s.colors - [0.2, 0.6, 0.3, 1.0]).max() <= 0.5 / 255 + 1e-6


def test_orbit_layout_writes_perspective_views(tmp_path):
    made = pyafx.make_dibr(ms.sphere(64, 32), tmp_path, layout="orbit:3", resolution=32,
                           depth_bits=8, maps=("color", "depth", "splat"))
    views = made.roots[1].get("children")
    assert [v.get("orthographic") for v in views] == [False] * 3
    tex = views[0].get("diTexture")
    assert tex.get("splatU") is not None and tex.get("normal") is None
    s = pyafx.dibr.decode(made)                         # splat maps decode as ellipse axes
    r = np.linalg.norm(s.positions.astype(np.float64), axis=1)
    assert len(s) > 500 and np.abs(r - 1).max() < 0.02         # 8-bit depth over the sphere


# ------------------------------------------------------------------ point clouds

def test_point_cloud_normals_and_3dgs_colours(tmp_path):
    from pyafx.pipeline.authoring import estimate_normals
    from pyafx.drawables import Surfels
    from pyafx.formats import ply

    rng = np.random.default_rng(5)
    p = rng.normal(size=(3000, 3))
    p /= np.linalg.norm(p, axis=1, keepdims=True)
    n = estimate_normals(p)
    assert np.all(np.einsum("ij,ij->i", n, p) > 0.97)      # radial, turned outwards
    col = np.concatenate([rng.uniform(0, 1, (3000, 3)), np.ones((3000, 1))], 1)
    s = Surfels(p, col, np.tile([0.05, 0, 0], (3000, 1)), np.tile([0, 0.05, 0], (3000, 1)), n)
    ply.dump_surfels(s, tmp_path / "g.ply", "3dgs")
    made = pyafx.make_dibr(tmp_path / "g.ply", tmp_path, layout="point:1", depth_bits=20)
    assert lighting_of(made.roots) == UNLIT
    d = pyafx.dibr.decode(made)
    from scipy.spatial import cKDTree

    dist, idx = cKDTree(p).query(d.positions)
    assert len(d) == 3000 and dist.max() < 0.05          # binned onto the median-spacing grid
    # DC colours kept: the same multiset of colours (the points move to pixel centres,
    # so neighbours may swap)
    key = lambda c: c[np.lexsort(np.round(c[:, :3], 5).T)][:, :3]
    assert np.abs(key(d.colors.astype(np.float64)) - key(col)).max() < 1e-5


def test_round_trip_make_points_make_point(tmp_path):
    """make -> dibr points -> make --layout point: positions within one depth quantum, same colours."""
    src = tmp_path / "src.bt"
    pyafx.dump(ms.sphere(96, 48), src)
    assert _cli("dibr", "make", src, "-o", "a.bt", "--resolution", "48", cwd=tmp_path).returncode == 0
    assert _cli("dibr", "points", "a.bt", "-o", "a.ply", cwd=tmp_path).returncode == 0
    r = _cli("dibr", "make", "a.ply", "-o", "b.bt", "--layout", "point", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    a = pyafx.dibr.decode(pyafx.load(tmp_path / "a.bt"))
    b = pyafx.dibr.decode(pyafx.load(tmp_path / "b.bt"))
    from scipy.spatial import cKDTree

    dist, idx = cKDTree(b.positions).query(a.positions)
    views = pyafx.load(tmp_path / "a.bt").roots[1].get("children")
    quantum = min((v.get("farPlane") - v.get("nearPlane")) / 65534 for v in views)
    assert len(a) == len(b) and dist.max() <= quantum
    assert np.array_equal(a.colors, b.colors[idx])


def test_cli_refuses_bad_arguments_in_one_line(tmp_path):
    src = tmp_path / "src.bt"
    pyafx.dump(ms.sphere(16, 8), src)
    for args, msg in [(("--layout", "cube"), "unknown layout"), (("--depth-bits", "12"), "8 or 16"),
                      (("--maps", "color,bump"), "unknown map")]:
        r = _cli("dibr", "make", src, "-o", "x.bt", *args, cwd=tmp_path)
        assert r.returncode != 0 and msg in r.stderr and "Traceback" not in r.stderr, r.stderr
        assert not (tmp_path / "x.bt").exists()
    r = _cli("dibr", "make", src, "-o", "x.wrl", cwd=tmp_path)
    assert r.returncode != 0 and ".bt" in r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["src.bt"]


def test_render_lowpass_option(tmp_path):
    src = tmp_path / "s.bt"
    pyafx.dump(pyafx.make_dibr(ms.sphere(32, 16), tmp_path, resolution=32), src)
    ok = _cli("render", src, "-o", "a.png", "--size", "32x32", "--lowpass", "convolve:1", cwd=tmp_path)
    assert ok.returncode == 0, ok.stderr
    bad = _cli("render", src, "-o", "b.png", "--lowpass", "gauss", cwd=tmp_path)
    assert bad.returncode != 0 and "--lowpass" in bad.stderr and "Traceback" not in bad.stderr


def test_twin_constants_agree_with_the_fast_splatter():
    import pyafx.reference.splat as twin
    import pyafx.draw.splat as fast

    names = ("VIEW_WEIGHT_POWER", "EDGE_SLOPE", "EDGE_SOLID_RHO", "EDGE_SOLID_MAG",
             "DEFAULT_LOWPASS_MODE", "DEFAULT_LOWPASS_VAR_PX2")
    assert [getattr(twin, n) for n in names] == [getattr(fast, n) for n in names]



def test_scattered_point_cloud_renders_closed_like_its_surface():
    """Random points on a torus (no normals, no lattice): the made PointTexture renders
    the torus's silhouette without holes (splat axes from the neighbours' distances,
    normals oriented outwards on the inner ring too) — seen from above, where a
    centroid sign rule would turn the inner ring's samples away."""
    from scipy.ndimage import binary_erosion

    from pyafx.pipeline.authoring import PointSamples, make

    rng = np.random.default_rng(3)
    R, r, n = 0.8, 0.35, 30_000
    u, v = rng.uniform(0, 2 * np.pi, (2, 3 * n))
    keep = rng.uniform(0, 1, 3 * n) < (R + r * np.cos(v)) / (R + r)   # area-uniform
    u, v = u[keep][:n], v[keep][:n]
    p = np.stack([(R + r * np.cos(v)) * np.cos(u), r * np.sin(v), (R + r * np.cos(v)) * np.sin(u)], 1)
    made = make(PointSamples(p, np.full((len(p), 3), 0.5, np.float32), None))   # default layout: point
    assert {n.get("diTexture").decl.name for n in made.nodes() if n.decl.name == "DepthImageV2"} \
        == {"PointTextureV2"}
    cam = "0 1.9 1.6 | 1 0 0 -0.85 | 0.9"
    dibr = np.asarray(pyafx.render(made, size=(128, 128), camera=cam, background="transparent"))
    mesh = np.asarray(pyafx.render(ms.torus(180, 90, R=R, r=r), size=(128, 128), camera=cam,
                                   background="transparent"))
    inside = binary_erosion(mesh[..., 3] > 0.5, iterations=2)
    holes = inside & (dibr[..., 3] < 0.5)
    iou = ((mesh[..., 3] > 0.5) & (dibr[..., 3] > 0.5)).sum() / ((mesh[..., 3] > 0.5) | (dibr[..., 3] > 0.5)).sum()
    assert holes.sum() <= 0.002 * inside.sum() and iou > 0.97, (int(holes.sum()), float(iou))


def test_make_keeps_the_sources_lights_and_viewpoints_and_names_what_it_leaves_out(tmp_path):
    import warnings

    from pyafx.pipeline.authoring import make

    src = pyafx.load(Path(pyafx.__file__).parent / "examples" / "mixed_mesh_dibr.bt")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        made = make(src, tmp_path, resolution=32)
    assert any("1 DepthImageV2 node(s) are left out" in str(w.message) for w in caught)
    kinds = [n.decl.name for n in made.nodes()]
    for t in ("DirectionalLight", "Viewpoint", "Background"):
        assert kinds.count(t) == [n.decl.name for n in src.nodes()].count(t), t
    a = next(n for n in src.nodes() if n.decl.name == "Viewpoint")
    b = next(n for n in made.nodes() if n.decl.name == "Viewpoint")
    assert np.allclose(a.get("position"), b.get("position"))
    pyafx.dump(made, made.path)                     # and it is a valid BT that reads back
    assert pyafx.load(made.path) == made
