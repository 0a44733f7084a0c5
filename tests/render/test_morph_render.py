"""MorphShape on screen at the frame's time, against an independent evaluation.

morph_anim.bt: timed commands ``AT 1000/2000/3000 REPLACE FACE.weights``;
AnimatedMorphCube.gltf: a LINEAR weights track. The test evaluates
M = B + Σ(Tᵢ − B)wᵢ itself from the raw node arrays (or the glTF accessors read by
a tiny reader), at the weights the timeline prescribes, projects the vertices with
``Camera.project`` and compares the rendered silhouette (bounding box, area) and
colour.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from click.testing import CliRunner
from PIL import Image

import pyafx
from pyafx.cli.main import main
from pyafx.draw.camera import Camera

from ..conftest import TESTDATA
from .independent import TinyGltf, drawn_box, morph, polygon_area, quaternion_matrix

MORPH_ANIM = TESTDATA / "gpac-bt" / "morph_anim.bt"
CUBE = TESTDATA / "gltf-morph" / "AnimatedMorphCube" / "glTF" / "AnimatedMorphCube.gltf"
#: morph_anim.bt's commands: weights from each time on (seconds).
SCHEDULE = [(0.0, (0.0, 0.0)), (1.0, (1.0, 0.0)), (2.0, (0.5, 0.5)), (3.0, (0.0, 1.0))]


def prescribed(t: float):
    return [w for t0, w in SCHEDULE if t0 <= t][-1]


def raw(shape, node: str, field: str) -> np.ndarray:
    g = shape.get("geometry")
    return np.asarray((g if node == "geometry" else g.get(node)).get(field), np.float64)


def _turn(o, a, b) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def _hull_area(xy: np.ndarray) -> float:
    """Area of the convex hull (monotone chain), the silhouette of a convex solid."""
    pts = sorted(map(tuple, xy))

    def half(seq):
        out = []
        for p in seq:
            while len(out) >= 2 and _turn(out[-2], out[-1], p) <= 0:
                out.pop()
            out.append(p)
        return out[:-1]
    return polygon_area(np.array(half(pts) + half(pts[::-1])))


def check_silhouette(img, cam, world_pts, area_px):
    drawn = img[..., 3] > 0
    x0, y0, x1, y1 = drawn_box(drawn)
    xy = cam.project(world_pts)[:, :2]
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    assert abs(x0 - lo[0]) <= 1 and abs(x1 - hi[0]) <= 1 and abs(y0 - lo[1]) <= 1 and abs(y1 - hi[1]) <= 1
    assert abs(drawn.sum() - area_px) <= 0.05 * area_px + 2


@pytest.fixture(scope="module")
def anim():
    scene = pyafx.load(MORPH_ANIM)
    face = next(n for n in scene.nodes() if n.def_name == "FACE")
    base, targets = face.get("baseShape"), list(face.get("targetShapes"))
    return scene, base, targets


@pytest.mark.parametrize("t", [0.5, 1.5, 2.5, 3.5])
def test_morph_anim_silhouette_and_vertex_colours(anim, t):
    scene, base, targets = anim
    w = prescribed(t)
    M = morph(raw(base, "coord", "point"), [raw(s, "coord", "point") for s in targets], w)
    col = morph(raw(base, "color", "color"), [raw(s, "color", "color") for s in targets], w)
    cam = Camera(position=(1.0, 1.0, 8.0), fov_rad=0.6, width_px=96, height_px=96)
    img = np.asarray(pyafx.render(scene, camera=cam, time_s=t))
    check_silhouette(img, cam, M, polygon_area(cam.project(M)[:, :2]))
    if np.allclose(col, col[0]):
        # one colour everywhere, lit head-on by the headlight (N·L = 1, no ambient light)
        c = cam.project(M.mean(axis=0)[None])[0]
        np.testing.assert_allclose(img[int(c[1]), int(c[0]), :3], col[0], atol=2e-3)


def test_morph_anim_material_diffuse_colour():
    """Without Color nodes the morphed Material.diffuseColor shows."""
    scene = pyafx.load(MORPH_ANIM)     # its own copy: the Color nodes are removed
    face = next(n for n in scene.nodes() if n.def_name == "FACE")
    base, targets = face.get("baseShape"), list(face.get("targetShapes"))
    for s in [base] + targets:
        s.get("geometry").set("color", None)
    diffuse = lambda s: np.asarray(s.get("appearance").get("material").get("diffuseColor"), float)  # noqa: E731
    cam = Camera(position=(1.0, 1.0, 8.0), fov_rad=0.6, width_px=64, height_px=64)
    for t in (0.5, 1.5, 2.5, 3.5):
        w = prescribed(t)
        want = morph(diffuse(base)[None], [diffuse(s)[None] for s in targets], w)[0]
        M = morph(raw(base, "coord", "point"), [raw(s, "coord", "point") for s in targets], w)
        c = cam.project(M.mean(axis=0)[None])[0]
        img = np.asarray(pyafx.render(scene, camera=cam, time_s=t))
        np.testing.assert_allclose(img[int(c[1]), int(c[0]), :3], want, atol=2e-3)


@pytest.mark.parametrize("t", [0.0, 1.0, 2.1, 3.3])
def test_gltf_weight_track_silhouette(t):
    g = TinyGltf(CUBE)
    prim = g.doc["meshes"][0]["primitives"][0]
    base = g.accessor(prim["attributes"]["POSITION"]).astype(np.float64)
    deltas = [g.accessor(tg["POSITION"]).astype(np.float64) for tg in prim["targets"]]
    w = g.linear_weights(0, t)
    M = morph(base, [base + d for d in deltas], w)          # glTF stores Tᵢ − B
    node = g.doc["nodes"][0]
    world = (M * node["scale"]) @ quaternion_matrix(node["rotation"]).T
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")     # TANGENT dropped
        scene = pyafx.load(CUBE)
    cam = Camera(position=(0.5, 0.8, 7.0), fov_rad=0.6, width_px=96, height_px=96)
    img = np.asarray(pyafx.render(scene, camera=cam, time_s=t))
    check_silhouette(img, cam, world, _hull_area(cam.project(world)[:, :2]))


def test_gltf_weights_change_between_the_test_times():
    g = TinyGltf(CUBE)
    ws = np.array([g.linear_weights(0, t) for t in (0.0, 1.0, 2.1, 3.3)])
    assert np.abs(np.diff(ws, axis=0)).max(axis=1).min() > 0.1      # each time is a different shape


def _gif_frames(path):
    im = Image.open(path)
    frames, durations = [], []
    for i in range(im.n_frames):
        im.seek(i)
        frames.append(np.asarray(im.convert("RGB")))
        durations.append(im.info["duration"])
    return frames, durations


def test_animate_morph_anim_gif_changes_at_the_command_times(tmp_path):
    out = tmp_path / "m.gif"
    r = CliRunner().invoke(main, ["animate", str(MORPH_ANIM), "-o", str(out), "--fps", "4", "--size", "48x48"])
    assert r.exit_code == 0, r.output
    frames, durations = _gif_frames(out)
    # last command at 3 s + 1 s, at 4 frames/s; the message counts what the GIF holds
    assert f"({len(frames)} distinct frames; 16 rendered" in r.output
    # GIF merges identical consecutive frames: one frame per weight vector, each
    # lasting until the next command (1 s)
    assert len(frames) == len(SCHEDULE) and durations == [1000] * 4
    assert all(np.abs(a.astype(int) - b).max() > 20 for a, b in zip(frames, frames[1:]))


def test_animate_gltf_gif(tmp_path):
    out = tmp_path / "c.gif"
    r = CliRunner().invoke(main, ["animate", str(CUBE), "-o", str(out), "--fps", "2", "--size", "48x48"])
    assert r.exit_code == 0, r.output
    g = TinyGltf(CUBE)
    end = float(g.accessor(g.doc["animations"][0]["samplers"][0]["input"]).max())
    n = int(round(end * 2))
    frames, durations = _gif_frames(out)
    # the message counts the frames the GIF holds (identical neighbours are stored once)
    assert f"({n} frames)" in r.output if len(frames) == n else \
        f"({len(frames)} distinct frames; {n} rendered" in r.output
    assert sum(durations) == n * 500
    assert len(frames) > 2 and np.abs(frames[0].astype(int) - frames[len(frames) // 2]).max() > 20
