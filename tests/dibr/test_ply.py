"""PLY export of decoded surfels: our reader, trimesh, the 3DGS layout, the CLI."""

from __future__ import annotations

import numpy as np
import pytest
from click.testing import CliRunner

import pyafx
import pyafx.dibr
from pyafx.drawables import Surfels
from pyafx.formats import ply
from pyafx.media.images import save_image

from .analytic import Cam, encode_depth, encode_normals, hit_sphere


def sphere_scene(tmp_path):
    cam = Cam((0, 0, 5), (0, 1, 0), 0.2, (2.4, 2.4), 2.0, 8.0, True, 32, 32)
    o, d = cam.rays()
    t, n = hit_sphere(o, d, (0, 0, 0), 1.0)
    save_image(tmp_path / "d.png", encode_depth(t, cam, 65535, np.uint16)[..., None])
    save_image(tmp_path / "n.png", encode_normals(n))
    rng = np.random.default_rng(0)
    save_image(tmp_path / "t.png", rng.integers(0, 256, (32, 32, 4), dtype=np.uint8))
    di = (f"DEF DI DepthImageV2 {{ position 0 0 5 orientation 0 1 0 0.2 fieldOfView 2.4 2.4 "
          f"nearPlane 2 farPlane 8 orthographic TRUE diTexture SimpleTextureV2 {{ "
          f"texture ImageTexture {{ url \"t.png\" }} depth ImageTexture {{ url \"d.png\" }} "
          f"normal ImageTexture {{ url \"n.png\" }} }} }}")
    path = tmp_path / "sphere.wrl"
    path.write_text(f"#VRML V2.0 utf8\nTransform {{ translation 1 0 0 children [ {di} ] }}\n")
    return path


def test_plain_round_trip_exact(tmp_path):
    s = pyafx.dibr.decode(pyafx.load(sphere_scene(tmp_path)))
    ply.dump_surfels(s, tmp_path / "s.ply")
    back = ply.load_surfels(tmp_path / "s.ply")
    for f in ("positions", "axis_u", "axis_v", "normals"):
        np.testing.assert_array_equal(getattr(back, f), getattr(s, f))
    np.testing.assert_array_equal(back.colors, np.rint(s.colors * 255) / np.float32(255))
    v = ply.load_vertices(tmp_path / "s.ply")
    # radius = major semi-axis of the cutoff ellipse: at least each axis's length
    assert np.all(v["radius"] >= np.linalg.norm(s.axis_u, axis=1) * (1 - 1e-6))


def test_plain_ply_loads_in_trimesh(tmp_path):
    trimesh = pytest.importorskip("trimesh", reason="trimesh not installed (pip install trimesh)")
    s = pyafx.dibr.decode(pyafx.load(sphere_scene(tmp_path)))
    ply.dump_surfels(s, tmp_path / "s.ply")
    pc = trimesh.load(tmp_path / "s.ply")
    np.testing.assert_array_equal(np.asarray(pc.vertices, np.float32), s.positions)
    np.testing.assert_array_equal(np.asarray(pc.colors), np.rint(s.colors * 255).astype(np.uint8))
    raw = pc.metadata["_ply_raw"]["vertex"]["data"]
    np.testing.assert_array_equal(raw["ux"], s.axis_u[:, 0])
    np.testing.assert_array_equal(raw["nz"], s.normals[:, 2])


def test_3dgs_layout_reconstructs_the_kernel():
    rng = np.random.default_rng(1)
    n = 200
    U = rng.normal(size=(n, 3)) * 0.1
    V = rng.normal(size=(n, 3)) * 0.05
    nrm = np.cross(U, V)
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    nrm[::2] *= -1
    col = rng.uniform(0.01, 0.99, (n, 4))
    s = Surfels(rng.normal(size=(n, 3)), col, U, V, nrm)
    v = ply.loads_vertices(ply.dumps_surfels(s, "3dgs"))
    assert list(v)[:10] == ["x", "y", "z", "nx", "ny", "nz", "f_dc_0", "f_dc_1", "f_dc_2", "opacity"]
    np.testing.assert_allclose(v["f_dc_1"] * ply.SH_C0 + 0.5, col[:, 1], atol=1e-6)
    np.testing.assert_allclose(1 / (1 + np.exp(-v["opacity"])), col[:, 3], atol=1e-6)
    q = np.stack([v[f"rot_{k}"] for k in range(4)], 1).astype(np.float64)
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1, atol=1e-6)
    w, x, y, z = q.T
    R = np.stack([np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
                  np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
                  np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)], 1)
    sig = np.exp(np.stack([v[f"scale_{k}"] for k in range(3)], 1).astype(np.float64))
    cov = np.einsum("nij,nj,nkj->nik", R, sig ** 2, R)
    # the surfel's Gaussian: σ = ½ of the cutoff axes -> covariance (U Uᵀ + V Vᵀ)/4
    want = (np.einsum("ni,nj->nij", U, U) + np.einsum("ni,nj->nij", V, V)) / 4
    thin = np.einsum("ni,nj->nij", nrm, nrm) * (sig[:, 2] ** 2)[:, None, None]
    np.testing.assert_allclose(cov, want + thin, atol=1e-6)
    # the thin axis is the normal, pointing the same way
    np.testing.assert_allclose(R[:, :, 2], nrm, atol=1e-5)


def test_ply_reader_errors():
    from pyafx.base.errors import FormatError

    with pytest.raises(FormatError, match="magic"):
        ply.loads_vertices(b"nope")
    head = b"ply\nformat binary_little_endian 1.0\nelement vertex 1000000\nproperty float x\nend_header\n"
    with pytest.raises(FormatError, match="ends early"):
        ply.loads_vertices(head + b"\0" * 8)


def test_cli_points_plain_and_3dgs(tmp_path):
    from pyafx.cli.main import main

    scene = sphere_scene(tmp_path)
    want = pyafx.dibr.decode(pyafx.load(scene))
    r = CliRunner().invoke(main, ["dibr", "points", str(scene), "-o", str(tmp_path / "o.ply")])
    assert r.exit_code == 0, r.output
    assert f"{len(want)} surfels" in r.output
    got = ply.load_surfels(tmp_path / "o.ply")
    np.testing.assert_array_equal(got.positions, want.positions)
    local = pyafx.dibr.decode(pyafx.load(scene).find("DI"), base_dir=tmp_path)
    np.testing.assert_allclose(got.positions, local.positions + [1, 0, 0], atol=1e-6)  # Transform
    r = CliRunner().invoke(main, ["dibr", "points", str(scene), "-o", str(tmp_path / "g.ply"),
                                  "--format", "3dgs", "--time", "2.5"])
    assert r.exit_code == 0, r.output
    assert len(ply.load_vertices(tmp_path / "g.ply")["rot_0"]) == len(want)


def test_cli_error_is_one_line_and_writes_nothing(tmp_path):
    from pyafx.cli.main import main

    scene = sphere_scene(tmp_path)
    (tmp_path / "n.png").unlink()
    r = CliRunner().invoke(main, ["dibr", "points", str(scene), "-o", str(tmp_path / "o.ply")])
    assert r.exit_code == 1
    assert "SimpleTextureV2.normal" in r.output and "n.png" in r.output
    assert not (tmp_path / "o.ply").exists()


def test_info_reports_depth_images(tmp_path):
    from pyafx.cli.main import main

    r = CliRunner().invoke(main, ["info", "--json", str(sphere_scene(tmp_path))])
    assert r.exit_code == 0, r.output
    import json

    di = [a for a in json.loads(r.output)["afx"] if a["type"] == "DepthImageV2"][0]
    assert di["resolution"] == "32x32" and di["depth_bits"] == 16
    assert di["maps"] == ["texture", "depth", "normal"] and di["valid_samples"] > 300
