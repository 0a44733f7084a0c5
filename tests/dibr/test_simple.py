"""SimpleTextureV2 decoding against analytic surfaces encoded by tests/dibr/analytic.py."""

from __future__ import annotations

import numpy as np
import pytest

import pyafx
import pyafx.dibr
from pyafx.base.errors import PyafxError, ValidationError

from .analytic import Cam, encode_depth, encode_normals, hit_box, hit_plane, hit_sphere, rot

N = pyafx.Node


def px(img):
    return N("PixelTexture", image=img)


def angle_deg(a, b):
    a = a / np.linalg.norm(a, axis=1, keepdims=True)
    b = b / np.linalg.norm(b, axis=1, keepdims=True)
    return np.degrees(np.arccos(np.clip((a * b).sum(1), -1, 1)))


def sphere_views(cam: Cam, bits: int, centre=(0.0, 0.0, 0.0), radius=1.0):
    o, d = cam.rays()
    t, n = hit_sphere(o, d, centre, radius)
    dtype = np.uint8 if bits == 8 else np.uint16
    depth = encode_depth(t, cam, (1 << bits) - 1, dtype)[..., None]
    return t, n, depth


PERSP = Cam((0.3, -0.2, 4.5), (0.2, 1, 0), 0.1, (0.7, 0.55), 2.5, 7.0, False, 64, 48)
ORTHO = Cam((0.1, 0.2, 5.0), (1, 0, 0.3), -0.2, (2.6, 2.2), 2.0, 8.0, True, 60, 50)


@pytest.mark.parametrize("cam", [PERSP, ORTHO], ids=["perspective", "orthographic"])
@pytest.mark.parametrize("bits", [8, 16])
def test_sphere_points_within_one_quantum(cam, bits, tmp_path):
    t, n, depth = sphere_views(cam, bits)
    from pyafx.media.images import save_image

    save_image(tmp_path / "depth.png", depth)               # 8- or 16-bit grey PNG
    save_image(tmp_path / "normal.png", encode_normals(n, np.uint16))
    st = N("SimpleTextureV2", depth=N("ImageTexture", url=["depth.png"]),
           normal=N("ImageTexture", url=["normal.png"]))
    scene = pyafx.Scene(roots=[N("DepthImageV2", diTexture=st, **cam.fields())],
                        path=tmp_path / "s.bt")
    s = pyafx.dibr.decode(scene)
    covered = int((depth[..., 0] > 0).sum())
    assert covered > 0.3 * cam.W * cam.H
    assert len(s) == covered
    q = cam.quantum((1 << bits) - 1)
    err = np.abs(np.linalg.norm(s.positions.astype(np.float64), axis=1) - 1.0)
    assert err.max() <= q + 1e-5
    # normals: from the normal map, unit, within 2° of the analytic sphere normal
    assert angle_deg(s.normals, s.positions.astype(np.float64)).max() < 2.0
    # every sample sits in the pixel it came from: same normal as the analytic one
    rows = s.source[:, 1]
    n_true = n.reshape(-1, 3)[rows]
    assert angle_deg(s.normals, n_true).max() < 2.0


def test_alpha_channel_depth_and_colours():
    cam = PERSP
    t, n, depth = sphere_views(cam, 8)
    rgba = np.zeros((cam.H, cam.W, 4), np.uint8)
    rgba[..., 0] = 200
    rgba[..., 1] = np.arange(cam.W)[None, :]          # green = column
    rgba[..., 2] = np.arange(cam.H)[:, None]          # blue = row from the bottom
    rgba[..., 3] = depth[..., 0]
    st = N("SimpleTextureV2", texture=px(rgba))
    s = pyafx.dibr.decode(N("DepthImageV2", diTexture=st, **cam.fields()))
    assert len(s) == int((depth > 0).sum())
    err = np.abs(np.linalg.norm(s.positions, axis=1) - 1.0)
    assert err.max() <= cam.quantum(255) + 1e-5
    assert s.normals is None
    p = s.source[:, 1]
    np.testing.assert_allclose(s.colors[:, 1] * 255, p % cam.W, atol=1e-3)
    np.testing.assert_allclose(s.colors[:, 2] * 255, p // cam.W, atol=1e-3)
    np.testing.assert_allclose(s.colors[:, 3], 1.0)    # the alpha was depth: opaque


def test_grey_texture_and_16bit_colour():
    cam = ORTHO
    _, _, depth = sphere_views(cam, 16)
    grey = np.full((cam.H, cam.W, 1), 51, np.uint8)
    s = pyafx.dibr.decode(N("DepthImageV2", **cam.fields(), diTexture=N(
        "SimpleTextureV2", texture=px(grey), depth=px((depth >> 8).astype(np.uint8)))))
    np.testing.assert_allclose(s.colors, [[0.2, 0.2, 0.2, 1.0]] * len(s), atol=1e-6)


# --------------------------------------------------------------- BoxTexture
#: the six faces of a BoxTexture: (viewing direction, axis, angle) — one table
FACES = [((0, 0, -1), (0, 1, 0), 0.0), ((0, 0, 1), (0, 1, 0), np.pi),
         ((-1, 0, 0), (0, 1, 0), np.pi / 2), ((1, 0, 0), (0, 1, 0), -np.pi / 2),
         ((0, -1, 0), (1, 0, 0), -np.pi / 2), ((0, 1, 0), (1, 0, 0), np.pi / 2)]


def box_texture(shape: str, size_px=40):
    views, truth = [], []
    for view_dir, axis, angle in FACES:
        assert np.allclose(rot(axis, angle) @ [0, 0, -1] if angle else [0, 0, -1], view_dir)
        cam = Cam(tuple(-2.0 * np.asarray(view_dir, float)), axis, angle, (2.4, 2.4), 0.5, 3.5,
                  True, size_px, size_px)
        o, d = cam.rays()
        if shape == "sphere":
            t, n = hit_sphere(o, d, (0, 0, 0), 1.0)
        else:
            t, n = hit_box(o, d, (-0.9, -0.6, -0.8), (0.9, 0.6, 0.8))
        depth = encode_depth(t, cam, 65535, np.uint16)[..., None]
        nm = encode_normals(n)
        # PixelTexture holds 8 bits: carry 16-bit depth through an in-memory ImageTexture
        views.append((cam, depth, nm))
        truth.append((t, n))
    return views, truth


@pytest.mark.parametrize("shape", ["sphere", "box"])
def test_box_texture_six_orientations(shape, tmp_path):
    from pyafx.media.images import save_image

    views, truth = box_texture(shape)
    children = []
    for k, (cam, depth, nm) in enumerate(views):
        save_image(tmp_path / f"d{k}.png", depth)
        save_image(tmp_path / f"n{k}.png", nm)
        st = N("SimpleTextureV2", depth=N("ImageTexture", url=[f"d{k}.png"]),
               normal=N("ImageTexture", url=[f"n{k}.png"]))
        children.append(N("DepthImageV2", diTexture=st, **cam.fields()))
    scene = pyafx.Scene(roots=[N("Transform", def_name="BOX", children=children)],
                        path=tmp_path / "box.bt")
    objects = pyafx.dibr.decode_objects(scene)
    assert [g for g, _ in objects] == ["Transform 'BOX'"]
    s = objects[0][1]
    counts = np.bincount(s.source[:, 0], minlength=6)
    assert counts.tolist() == [int((d > 0).sum()) for _, d, _ in views]
    q = views[0][0].quantum(65535)
    p = s.positions.astype(np.float64)
    if shape == "sphere":
        dist = np.abs(np.linalg.norm(p, axis=1) - 1.0)
    else:
        half = np.array([0.9, 0.6, 0.8])
        dist = np.abs(np.max(np.abs(p) / half * half - half, axis=1))  # distance to nearest face
    assert dist.max() <= q + 1e-5
    # each view sees only surface facing it (no mirrored or upside-down face)
    for k, (view_dir, _, _) in enumerate(FACES):
        nk = s.normals[s.source[:, 0] == k]
        assert (nk @ np.asarray(view_dir, float)).max() < 0.05
        # and samples lie on the camera's side of the object
        pk = p[s.source[:, 0] == k]
        assert (pk @ np.asarray(view_dir, float)).mean() < 0


# ------------------------------------------------------------ splat axes
def plane_view(theta: float, splat: dict | None = None, with_normal=True, bits=16):
    """A plane tilted by theta about the camera's y axis, seen head-on by an ortho camera."""
    cam = Cam((0, 0, 5), (0, 1, 0), 0.0, (2.0, 2.0), 1.0, 9.0, True, 32, 32)
    nrm = np.array([np.sin(theta), 0, np.cos(theta)])
    o, d = cam.rays()
    t, n = hit_plane(o, d, nrm, 0.0)
    depth = encode_depth(t, cam, 65535, np.uint16)[..., None]
    imgs = {"depth": depth}
    if with_normal:
        imgs["normal"] = encode_normals(n, np.uint16)
    imgs.update(splat or {})
    return cam, nrm, imgs, t


def decode_arrays(cam: Cam, imgs: dict, splat_min_max=(0.1115, 0.9875)):
    """Decode in-memory images (any bit depth) handed to the TextureLoader."""
    loader = pyafx.dibr.TextureLoader(".")
    st = N("SimpleTextureV2")
    for f, img in imgs.items():
        node = N("ImageTexture", url=["never-read.png"])
        loader.provide(node, img)
        st.set(f, node)
    di = N("DepthImageV2", diTexture=st, splatMinMax=splat_min_max, **cam.fields())
    return pyafx.dibr.decode(di, loader=loader)


@pytest.mark.parametrize("theta_deg", [0.0, 30.0, 60.0, 80.0])
def test_footprint_follows_tilt_and_caps(theta_deg):
    theta = np.radians(theta_deg)
    cam, nrm, imgs, _ = plane_view(theta)
    s = decode_arrays(cam, imgs)
    h = cam.fov[0] / cam.W
    # axes in the tangent plane
    assert np.abs(s.axis_u @ nrm).max() < 1e-4 and np.abs(s.axis_v @ nrm).max() < 1e-4
    # across the tilt (camera x): h / cos θ capped at 4h; along it (camera y): h
    np.testing.assert_allclose(np.linalg.norm(s.axis_u, axis=1),
                               h / max(np.cos(theta), 0.25), rtol=1e-3)
    np.testing.assert_allclose(np.linalg.norm(s.axis_v, axis=1), h, rtol=1e-3)
    # and the projection is along the viewing ray: same x extent as the pixel
    # (the cap shortens the stretch, so the x extent shrinks below h beyond 75.5°)
    np.testing.assert_allclose(np.abs(s.axis_u[:, 0]), h * min(1.0, np.cos(theta) / 0.25),
                               rtol=1e-3)


def test_footprint_without_normal_faces_camera_perspective():
    cam = Cam((0, 0, 5), (0, 1, 0), 0.3, (0.8, 0.6), 1.0, 9.0, False, 20, 16)
    o, d = cam.rays()
    t, _ = hit_sphere(o, d, (0, 0, 0), 1.2)
    depth = encode_depth(t, cam, 255, np.uint8)[..., None]
    s = pyafx.dibr.decode(N("DepthImageV2", diTexture=N("SimpleTextureV2", depth=px(depth)),
                            **cam.fields()))
    R = rot(cam.axis, cam.angle)
    dist = (np.asarray(cam.position) - s.positions) @ R[:, 2]       # distance along −z
    np.testing.assert_allclose(s.axis_u, (2 * dist * np.tan(0.4) / 20)[:, None] * R[:, 0], atol=1e-5)
    np.testing.assert_allclose(s.axis_v, (2 * dist * np.tan(0.3) / 16)[:, None] * R[:, 1], atol=1e-5)


def test_colour_splat_vectors_scaled_by_splat_min_max():
    cam, nrm, imgs, _ = plane_view(0.0, with_normal=False)
    rng = np.random.default_rng(3)
    su = rng.integers(0, 256, (32, 32, 3), dtype=np.uint8)
    sv = rng.integers(0, 256, (32, 32, 3), dtype=np.uint8)
    imgs.update(splatU=su, splatV=sv)
    s = decode_arrays(cam, imgs, splat_min_max=(-0.5, 1.5))
    p = s.source[:, 1]
    np.testing.assert_allclose(s.axis_u, -0.5 + su.reshape(-1, 3)[p] / 255 * 2.0, atol=1e-5)
    np.testing.assert_allclose(s.axis_v, -0.5 + sv.reshape(-1, 3)[p] / 255 * 2.0, atol=1e-5)
    # normal = splatU × splatV, turned towards the camera (+z here)
    c = np.cross(s.axis_u, s.axis_v)
    c /= np.linalg.norm(c, axis=1, keepdims=True)
    c *= np.sign(c[:, 2:3])
    np.testing.assert_allclose(s.normals, c, atol=1e-4)


def test_grey_splat_radius_is_a_circle_in_the_normal_plane():
    theta = np.radians(40)
    cam, nrm, imgs, _ = plane_view(theta)
    imgs["splatU"] = np.full((32, 32, 1), 65535 // 2, np.uint16)
    s = decode_arrays(cam, imgs, splat_min_max=(0.0, 0.2))
    r = 0.2 * (65535 // 2) / 65535
    for a in (s.axis_u, s.axis_v):
        np.testing.assert_allclose(np.linalg.norm(a, axis=1), r, rtol=1e-5)
        assert np.abs(a @ nrm).max() < 1e-5
    assert np.abs((s.axis_u * s.axis_v).sum(1)).max() < 1e-6


def test_parent_transforms_apply():
    cam = ORTHO
    _, _, depth = sphere_views(cam, 8)
    di = N("DepthImageV2", diTexture=N("SimpleTextureV2", depth=px(depth)), **cam.fields())
    local = pyafx.dibr.decode(di)
    inner = N("Transform", rotation=(0, 0, 1, 0.7), scale=(2, 2, 2), children=[di])
    outer = N("Transform", translation=(1, -2, 3), children=[inner])
    world = pyafx.dibr.decode(pyafx.Scene(roots=[outer]))
    R = rot((0, 0, 1), 0.7)
    np.testing.assert_allclose(world.positions, 2 * local.positions @ R.T + [1, -2, 3], atol=1e-5)
    np.testing.assert_allclose(world.axis_u, 2 * local.axis_u @ R.T, atol=1e-6)


def test_kernel_matches_numpy_camera_twin():
    from pyafx.dibr.camera import DepthCamera

    for cam in (PERSP, ORTHO):
        _, _, depth = sphere_views(cam, 16)
        s = decode_arrays(cam, {"depth": depth})
        dc = DepthCamera.from_fields(position=cam.position, orientation=(*cam.axis, cam.angle),
                                     fov=cam.fov, near=cam.near, far=cam.far,
                                     orthographic=cam.ortho, width_px=cam.W, height_px=cam.H,
                                     d_max=65535)
        p = s.source[:, 1]
        ref = dc.pixel_to_local(p % cam.W, p // cam.W, depth.reshape(-1)[p])
        np.testing.assert_allclose(s.positions, ref, atol=2e-5)
        i, j, d = dc.local_to_pixel(ref)
        np.testing.assert_allclose(i, p % cam.W, atol=1e-6)
        np.testing.assert_allclose(j, p // cam.W, atol=1e-6)
        hs = dc.pixel_spacing(dc.dist(depth.reshape(-1)[p]))
        np.testing.assert_allclose(np.linalg.norm(s.axis_u, axis=1), hs[:, 0], rtol=1e-5)


def test_objects_per_group_and_source_numbering():
    cam = ORTHO
    _, _, depth = sphere_views(cam, 8)

    def di():
        return N("DepthImageV2", diTexture=N("SimpleTextureV2", depth=px(depth)), **cam.fields())

    g1 = N("Group", def_name="A", children=[di(), di()])
    g2 = N("Transform", def_name="B", translation=(5, 0, 0), children=[di()])
    objs = pyafx.dibr.decode_objects(pyafx.Scene(roots=[g1, g2]))
    assert [g for g, _ in objs] == ["[0]/Group 'A'", "[1]/Transform 'B'"]
    assert sorted(set(objs[0][1].source[:, 0])) == [0, 1] and set(objs[1][1].source[:, 0]) == {2}
    everything = pyafx.dibr.decode(pyafx.Scene(roots=[g1, g2]))
    assert len(everything) == sum(len(s) for _, s in objs)


# ------------------------------------------------------------------ errors
def base(**maps):
    return N("DepthImageV2", def_name="DI", diTexture=N("SimpleTextureV2", **maps))


GOOD = np.full((4, 4, 1), 9, np.uint8)


@pytest.mark.parametrize("maps, field, words", [
    (dict(depth=px(GOOD), texture=px(np.zeros((4, 5, 3), np.uint8))), None, "same size"),
    (dict(depth=px(GOOD), normal=px(GOOD)), "normal", "grey"),
    (dict(depth=px(GOOD), splatV=px(np.zeros((4, 4, 3), np.uint8))), "splatV", "without splatU"),
    (dict(), "depth", "undefined"),
    (dict(depth=px(np.zeros((4, 4, 3), np.uint8))), "depth", "must be grey"),
    (dict(texture=px(np.zeros((4, 4, 3), np.uint8))), "texture", "no alpha"),
    (dict(depth=px(GOOD), splatU=px(GOOD), splatV=px(np.zeros((4, 4, 3), np.uint8))), "splatV",
     "grey"),
    (dict(depth=px(GOOD), splatU=px(np.zeros((4, 4, 3), np.uint8))), "splatU", "splatV is missing"),
    (dict(depth=px(np.zeros((0, 0, 1), np.uint8))), "depth", "empty"),
])
def test_bad_simple_texture(maps, field, words):
    with pytest.raises(PyafxError) as e:
        pyafx.dibr.decode(pyafx.Scene(roots=[N("Group", children=[base(**maps)])]))
    where = "Group.children[0]/DepthImageV2 'DI'.diTexture/SimpleTextureV2"
    assert e.value.path == (where if field is None else f"{where}.{field}")
    assert words in e.value.message


def test_bad_camera_fields():
    di = base(depth=px(GOOD))
    di.set("nearPlane", 150.0)
    with pytest.raises(ValidationError, match="nearPlane") as e:
        pyafx.dibr.decode(di)
    assert e.value.path == "DepthImageV2 'DI'.farPlane"
    di.set("nearPlane", 1.0)
    di.set("orthographic", False)
    di.set("fieldOfView", (3.2, 1.0))
    with pytest.raises(ValidationError, match="fieldOfView"):
        pyafx.dibr.decode(di)


def test_missing_and_outside_files(tmp_path):
    di = base(depth=N("ImageTexture", url=["nope.png"]))
    with pytest.raises(PyafxError, match="nope.png") as e:
        pyafx.dibr.decode(pyafx.Scene(roots=[di], path=tmp_path / "s.bt"))
    assert e.value.path.endswith("SimpleTextureV2.depth")
    di = base(depth=N("ImageTexture", url=["../secret.png"]))
    with pytest.raises(PyafxError, match="outside"):
        pyafx.dibr.decode(pyafx.Scene(roots=[di], path=tmp_path / "s.bt"))


def test_image_over_the_pixel_limit(tmp_path):
    from pyafx.media.images import save_image

    save_image(tmp_path / "d.png", np.ones((64, 64, 1), np.uint8))
    di = base(depth=N("ImageTexture", url=["d.png"]))
    with pytest.raises(PyafxError, match="limit"):
        pyafx.dibr.decode(pyafx.Scene(roots=[di], path=tmp_path / "s.bt"), max_pixels=1000)


def test_zero_length_normal_texel_is_missing():
    cam, nrm, imgs, _ = plane_view(0.5)
    imgs["normal"][5, 7] = 32768          # mid grey: (2c/cmax − 1) ≈ 0, no normal at that pixel
    imgs["normal"][5, 8] = 0              # black: no normal either
    s = decode_arrays(cam, imgs)
    h = 2.0 / 32
    for col in (7, 8):
        k = np.flatnonzero(s.source[:, 1] == 5 * 32 + col)[0]
        np.testing.assert_allclose(s.normals[k], [0, 0, 1], atol=1e-6)    # towards the camera
        np.testing.assert_allclose(s.axis_u[k], [h, 0, 0], atol=1e-6)     # facing the camera
    k = np.flatnonzero(s.source[:, 1] == 5 * 32 + 9)[0]
    assert abs(s.normals[k] @ [np.sin(0.5), 0, np.cos(0.5)] - 1) < 1e-4
