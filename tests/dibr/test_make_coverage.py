"""dibr make measures the mesh area its views miss; ``auto`` picks box or point by it (issue 27)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import pyafx
from pyafx.dibr.coverage import unseen_area_fraction
from pyafx.dibr.encode import box_cameras
from pyafx.drawables import TriangleMesh

from . import mesh_shapes as ms


def _quad(z: float) -> np.ndarray:
    """A unit square at height z facing +Z (two counter-clockwise triangles)."""
    a, b, c, d = [(-0.5, -0.5, z), (0.5, -0.5, z), (0.5, 0.5, z), (-0.5, 0.5, z)]
    return np.array([a, b, c, a, c, d], np.float32)


def _sandwich_scene():
    """Two equal squares facing +Z, one above the other: every box view sees the top one
    or sees them edge-on or from behind (culled), so the lower one, half the area, is
    unseen."""
    text = ("#VRML V2.0 utf8\nShape { geometry IndexedFaceSet { coord Coordinate { point [ "
            "-0.5 -0.5 0, 0.5 -0.5 0, 0.5 0.5 0, -0.5 0.5 0, -0.5 -0.5 0.5, 0.5 -0.5 0.5, 0.5 0.5 0.5, "
            "-0.5 0.5 0.5 ] } coordIndex [ 0 1 2 3 -1 4 5 6 7 -1 ] } }")
    return pyafx.loads(text)


def test_the_unseen_share_of_two_stacked_squares_is_the_hidden_half():
    from pyafx.pipeline.authoring import capture_views

    meshes = [TriangleMesh(np.concatenate([_quad(0.0), _quad(0.5)]))]
    cams = box_cameras(np.array([-0.5, -0.5, 0]), np.array([0.5, 0.5, 0.5]), 64, 16)
    dist, _, _ = capture_views(meshes, cams)
    assert unseen_area_fraction(meshes, cams, dist) == pytest.approx(0.5, abs=0.01)
    # the top square alone is all seen
    top = [TriangleMesh(_quad(0.5))]
    dist, _, _ = capture_views(top, cams)
    assert unseen_area_fraction(top, cams, dist) < 0.002


def test_auto_takes_the_point_layout_when_the_box_misses_surface_and_box_warns(tmp_path):
    scene = _sandwich_scene()
    with warnings.catch_warnings():
        warnings.simplefilter("error")                     # auto does not warn: it chooses
        auto = pyafx.make_dibr(scene, tmp_path / "a", resolution=32)
    marks = auto.roots[0].get("info")
    assert "pyafx:dibr-layout=point" in marks
    unseen = float(next(m for m in marks if m.startswith("pyafx:dibr-unseen-area=")).split("=")[1])
    assert unseen == pytest.approx(0.5, abs=0.02)
    assert {n.get("diTexture").decl.name for n in auto.nodes() if n.decl.name == "DepthImageV2"} == {"PointTextureV2"}
    with pytest.warns(UserWarning, match=r"leave 5\d\.\d% of the mesh's area unseen.*--layout point"):
        box = pyafx.make_dibr(scene, tmp_path / "b", layout="box", resolution=32)
    assert "pyafx:dibr-layout=box" in box.roots[0].get("info")


def test_auto_keeps_the_box_layout_when_it_sees_everything(tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        made = pyafx.make_dibr(ms.sphere(48, 24), tmp_path, resolution=48)
    marks = made.roots[0].get("info")
    assert "pyafx:dibr-layout=box" in marks and "pyafx:dibr-unseen-area=0.0000" in marks
    assert sum(1 for n in made.nodes() if n.decl.name == "DepthImageV2") == 6


def test_the_cli_reports_the_choice(tmp_path):
    from click.testing import CliRunner

    from pyafx.cli.main import main

    src = tmp_path / "s.wrl"
    pyafx.dump(_sandwich_scene(), src)
    r = CliRunner().invoke(main, ["dibr", "make", str(src), "-o", str(tmp_path / "o.bt"), "--resolution", "32"])
    assert r.exit_code == 0, r.output
    assert "(point; auto chose point: the box views leave 5" in r.stdout
