"""Conformance against Castle Game Engine's MultiTexture screenshots.

For every scene ``*.x3dv`` in ``tests/data/x3d-multitexture`` with a
``*_screen.png`` rendered by Castle, render the scene with pyafx at the
screenshot's size from the scene's Viewpoint (Castle's default camera where there
is none), and compare, for every textured shape, the mean colour inside its
projected footprint (eroded by :data:`ERODE_PX` pixels) with the screenshot's.

Footprints come from projecting the geometry with the camera: an IndexedFaceSet /
IndexedQuadSet face or a Box's front (+Z) face is a quad; a Sphere, Cone or
Cylinder uses the convex hull of its projected vertices.

Run ``python tools/castle_table.py`` to rewrite the table in
``docs/castle-conformance.md``; ``tests/render/test_castle_conformance.py`` imports
this module.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import pyafx
from pyafx.drawables import TriangleMesh
from pyafx.draw import shading
from pyafx.draw.camera import Camera
from pyafx.shapes.drawables_from_nodes import ShapeContext, shape_drawables
from pyafx.draw.framebuffer import Framebuffer
from pyafx.draw.mesh_draw import draw_meshes
from pyafx.pipeline.prepare import collect, viewpoint_camera
from pyafx.scene.nodes.texture import (FUNCTION_NAMES, MODE_NAMES, SOURCE_NAMES, encode_mode,
                                       split_mode)

ROOT = Path(__file__).resolve().parents[1]
#: Castle's scenes as bundled with the tests (tests/conftest.py's TESTDATA).
DATA = ROOT / "tests" / "data" / "x3d-multitexture"
#: Castle's default background (the screenshots' 25/255 grey).
CASTLE_BACKGROUND = (0.1, 0.1, 0.1, 1.0)
#: Pixels removed from each footprint's border before averaging.
ERODE_PX = 4
#: Agreement threshold (per channel, 0..255 units).
TOLERANCE = 6.0

#: (scene, quad number) whose reference disagrees with the scene's own comments
#: (or that cannot be compared), with the explanation. See docs/castle-conformance.md.
KNOWN_DISAGREEMENTS: dict[tuple[str, int], str] = {
    ("dot_product", 1): "DOTPRODUCT3 on alpha: docs/standard.md §3 (and D3D) replicate the dot product to "
                        "alpha; Castle keeps alpha 1",
    ("dot_product", 3): "as quad 1, with the FACTOR source",
    ("material_color_mixed_with_texture_color", 2): "its url ../textures/test_texture_grayscale.png is "
                        "not in the test data (and outside the scene tree): drawn untextured",
    ("modes_and_sources", 4): "SUBTRACT alpha = 1 − 1 = 0: Castle hides the fragment (it alpha-tests "
                        "under alphaMode AUTO; our alphaMode MASK reproduces it); the shape is not "
                        "transparent (AUTO, MPEG-4 transparent FALSE) so docs/standard.md §3 uses the material "
                        "alpha and we draw it opaque",
    ("modes_and_sources", 15): "as quad 4",
    ("modes_and_sources", 26): "as quad 4",
    ("modes_blend", 1): "testdata README: Castle's BLENDDIFFUSEALPHA quad disagrees with its caption "
                        "(0.5 squirrel + 0.5 pattern), which we follow; the mean colours are close "
                        "only by coincidence",
}


def castle_extra_ambient(shape) -> np.ndarray:
    """Castle adds ``0.2 × ambientIntensity × diffuseColor`` (OpenGL's default global
    ambient) *after* texturing on lit two-sided (``solid FALSE``) IndexedFaceSets /
    IndexedQuadSets with a MultiTexture or a texture on a Color node — a term that
    VRML97 / X3D lighting does not have. RGB in 0..255; zeros where it does not apply."""
    g, app = shape.get("geometry"), shape.get("appearance")
    mat = None if app is None else app.get("material")
    if (mat is None or g.type_name not in ("IndexedFaceSet", "IndexedQuadSet") or g.get("solid")):
        return np.zeros(3)
    tex = app.get("texture")
    if tex is None or (tex.type_name != "MultiTexture" and g.get("color") is None):
        return np.zeros(3)
    return 255.0 * 0.2 * float(mat.get("ambientIntensity")) * np.asarray(mat.get("diffuseColor"), float)


@dataclass
class QuadResult:
    scene: str
    quad: int
    label: str          # where in the scene (translation)
    mode: str           # MultiTexture modes / texture kind
    ours: np.ndarray    # (3,) mean RGB 0..255
    theirs: np.ndarray  # (3,) mean RGB 0..255
    n_px: int
    castle_ambient: np.ndarray  # (3,) Castle's extra term (castle_extra_ambient), 0..255
    last_stage_signed: bool     # the last stage's RGB mode can produce negative values

    @property
    def difference(self) -> float:
        """Largest per-channel difference of the raw means (0..255)."""
        return float(np.abs(self.ours - self.theirs).max())

    @property
    def difference_with_castle_ambient(self) -> float:
        """The same after adding Castle's extra ambient term to ours (clipped to 255).

        Castle adds it before the last stage clamps, so where the last stage can go
        negative (SUBTRACT, ADDSIGNED…) a channel that we clamped to 0 (mean < 1)
        stays 0."""
        add = self.castle_ambient
        if self.last_stage_signed:
            add = np.where(self.ours >= 1.0, add, 0.0)
        return float(np.abs(np.minimum(self.ours + add, 255.0) - self.theirs).max())

    @property
    def verdict(self) -> str:
        if self.difference <= TOLERANCE:
            return "agree"
        if (self.scene, self.quad) in KNOWN_DISAGREEMENTS:
            return "known"
        if self.castle_ambient.any() and self.difference_with_castle_ambient <= TOLERANCE:
            return "agree + Castle ambient"
        return "DISAGREE"


def castle_default_camera(meshes: list[TriangleMesh], width_px: int, height_px: int) -> Camera:
    """Castle's camera for a scene without a Viewpoint (CameraViewpointForWholeScene):
    looking down −Z with +Y up from the bounding box centre, moved back to
    ``box.max.z + 2 × average box size``; fieldOfView π/4 (on the shorter side)."""
    p = np.concatenate([m.positions for m in meshes]).astype(np.float64)
    lo, hi = p.min(axis=0), p.max(axis=0)
    pos = (lo + hi) / 2
    pos[2] = hi[2] + 2.0 * float(np.mean(hi - lo))
    return Camera(position=tuple(pos), width_px=width_px, height_px=height_px, near=0.05, far=1000.0)


def _modes_label(shape) -> str:
    app = shape.get("appearance")
    tex = None if app is None else app.get("texture")
    if tex is None:
        return "untextured"
    if tex.type_name != "MultiTexture":
        return tex.type_name
    parts = [encode_mode(int(m)) for m in tex.get("mode")] or ["MODULATE"]
    src = [s for s in tex.get("source")]
    fn = [f for f in tex.get("function")]
    text = ", ".join(parts)
    if any(src):
        text += " · source " + ", ".join(
            "/".join(SOURCE_NAMES[c] or '""' for c in dict.fromkeys(split_mode(s))) for s in src)
    if any(fn):
        text += " · function " + ", ".join(FUNCTION_NAMES[split_mode(f)[0]] or '""' for f in fn)
    return text


def _last_stage_signed(shape) -> bool:
    tex = shape.get("appearance").get("texture")
    if tex.type_name != "MultiTexture" or not len(tex.get("texture")):
        return False
    modes = list(tex.get("mode"))
    k = len(tex.get("texture")) - 1
    rgb = split_mode(int(modes[k]))[0] if k < len(modes) else 0
    return MODE_NAMES[rgb] in ("SUBTRACT", "ADDSIGNED", "ADDSIGNED2X", "DOTPRODUCT3")


def _footprints(shape, world: np.ndarray) -> list[np.ndarray]:
    """Object-space corner loops of the regions to compare, each (K, 3)."""
    g = shape.get("geometry")
    t = g.type_name
    if t == "Box":
        hx, hy, hz = 0.5 * np.asarray(g.get("size"), np.float64)
        return [np.array([[-hx, -hy, hz], [hx, -hy, hz], [hx, hy, hz], [-hx, hy, hz]])]
    if t in ("IndexedFaceSet", "IndexedQuadSet"):
        pts = np.asarray(g.get("coord").get("point"), np.float64)
        if t == "IndexedQuadSet":
            return [pts[q] for q in np.asarray(g.get("index")).reshape(-1, 4)]
        ci = np.asarray(g.get("coordIndex"))
        faces = np.split(ci, np.flatnonzero(ci < 0))
        return [pts[f[f >= 0]] for f in faces if (f >= 0).sum() >= 3]
    if t in ("Sphere", "Cone", "Cylinder"):
        return [None]                      # hull of the tessellated shape
    return []


def _cross2(a: np.ndarray, b: np.ndarray) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def _hull_2d(p: np.ndarray) -> np.ndarray:
    """Convex hull (counter-clockwise in y-down pixels' mirrored sense) — monotone chain."""
    p = np.unique(p, axis=0)
    if len(p) < 3:
        return p
    p = p[np.lexsort((p[:, 1], p[:, 0]))]

    def half(points):
        out = []
        for q in points:
            while len(out) >= 2 and _cross2(out[-1] - out[-2], q - out[-2]) <= 0:
                out.pop()
            out.append(q)
        return out
    lower, upper = half(p), half(p[::-1])
    return np.array(lower[:-1] + upper[:-1])


def polygon_mask(xy: np.ndarray, width_px: int, height_px: int, erode_px: float) -> np.ndarray:
    """Pixels whose centre lies inside the convex polygon ``xy`` (K, 2) by at least ``erode_px``."""
    hull = _hull_2d(np.asarray(xy, np.float64))
    ys, xs = np.mgrid[0:height_px, 0:width_px] + 0.5
    inside = np.ones((height_px, width_px), bool)
    # orientation: the hull is counter-clockwise in (x, y); inward normal of edge (a→b) is (-dy, dx)
    for a, b in zip(hull, np.roll(hull, -1, axis=0)):
        d = b - a
        n = np.array([-d[1], d[0]]) / max(np.hypot(*d), 1e-12)
        inside &= (xs - a[0]) * n[0] + (ys - a[1]) * n[1] >= erode_px
    return inside


def render_castle_scene(path: Path, size: tuple[int, int], alpha_mode: str | None = None):
    """Render one Castle scene as Castle would frame and light it.

    ``alpha_mode`` (e.g. ``"MASK"``) overrides every Appearance's ``alphaMode``:
    the experiment that shows how Castle treats ``AUTO`` (docs/castle-conformance.md).

    Returns (image (H, W, 4) float32, camera, [(shape, world matrix)], ctx).
    """
    scene = pyafx.load(path)
    if alpha_mode is not None:
        for node in scene.nodes():
            if node.type_name == "Appearance":
                node.set("alphaMode", alpha_mode)
    found = collect(scene)
    ctx = ShapeContext(base_dir=scene.base_dir, x3d=True)
    meshes = []
    for shape, m in found.shapes:
        meshes += [d for d in shape_drawables(shape, m, ctx) if isinstance(d, TriangleMesh)]
    W, H = size
    if found.viewpoints:
        vp, m = found.viewpoints[0]
        cam = viewpoint_camera(vp, m, W, H, 0.05, 1000.0)
    else:
        cam = castle_default_camera(meshes, W, H)
    lights = list(found.lights)
    if found.headlight:          # Castle: NavigationInfo.headlight defaults TRUE
        lights.append(shading.headlight(cam))
    fb = Framebuffer.create(W, H, background=CASTLE_BACKGROUND)
    draw_meshes(meshes, cam, fb, lights)
    return fb.color, cam, found.shapes, ctx


def compare_scene(name: str, alpha_mode: str | None = None) -> tuple[list[QuadResult], np.ndarray, np.ndarray]:
    """Per-quad mean colours of ours and Castle's; also both images (H, W, 3) uint8.

    ``alpha_mode``: as :func:`render_castle_scene`."""
    from PIL import Image

    ref = np.asarray(Image.open(DATA / f"{name}_screen.png").convert("RGB"))
    H, W = ref.shape[:2]
    img, cam, shapes, ctx = render_castle_scene(DATA / f"{name}.x3dv", (W, H), alpha_mode)
    ours = np.round(np.clip(img[..., :3], 0, 1) * 255).astype(np.uint8)
    results = []
    for shape, m in shapes:
        g = shape.get("geometry")
        app = shape.get("appearance")
        if g is None or app is None or app.get("texture") is None:
            continue
        loops = _footprints(shape, m)
        for loop in loops:
            if loop is None:
                mesh = shape_drawables(shape, m, ShapeContext(base_dir=ctx.base_dir, x3d=True))[0]
                xy = cam.project(mesh.positions)[:, :2]
            else:
                xy = cam.project(loop @ m[:3, :3].T + m[:3, 3])[:, :2]
            mask = polygon_mask(xy, W, H, ERODE_PX)
            if mask.sum() < 20:
                continue
            t = m[:3, 3]
            results.append(QuadResult(
                name, len(results) + 1, f"{g.type_name} at ({t[0]:g}, {t[1]:g}, {t[2]:g})",
                _modes_label(shape), ours[mask].mean(axis=0).astype(np.float64),
                ref[mask].mean(axis=0).astype(np.float64), int(mask.sum()),
                castle_extra_ambient(shape), _last_stage_signed(shape)))
    return results, ours, ref


def scene_names() -> list[str]:
    return sorted(p.name[: -len("_screen.png")] for p in DATA.glob("*_screen.png")
                  if (DATA / (p.name[: -len("_screen.png")] + ".x3dv")).is_file())


def _fmt(c: np.ndarray) -> str:
    return " ".join(f"{v:5.1f}" for v in c)


def table_markdown(results: list[QuadResult]) -> str:
    rows = ["| scene | quad | shape | mode | ours (RGB) | Castle (RGB) | difference | "
            "diff. with Castle ambient | verdict |",
            "|---|---:|---|---|---|---|---:|---:|---|"]
    for r in results:
        amb = f"{r.difference_with_castle_ambient:.1f}" if r.castle_ambient.any() else ""
        verdict = r.verdict if r.verdict != "known" else (
            "known: " + KNOWN_DISAGREEMENTS[(r.scene, r.quad)])
        rows.append(f"| {r.scene} | {r.quad} | {r.label} | {r.mode} | {_fmt(r.ours)} | "
                    f"{_fmt(r.theirs)} | {r.difference:.1f} | {amb} | {verdict} |")
    return "\n".join(rows)


def main(argv: list[str]) -> int:
    from PIL import Image

    out_dir = Path(argv[1]) if len(argv) > 1 else None
    allr = []
    for name in scene_names():
        res, ours, ref = compare_scene(name)
        allr += res
        if out_dir is not None:
            out_dir.mkdir(parents=True, exist_ok=True)
            Image.fromarray(np.concatenate([ours, ref], axis=1)).save(out_dir / f"{name}_ours_castle.png")
        print(f"{name}: " + ", ".join(f"{v} {sum(r.verdict == v for r in res)}" for v in
                                      ("agree", "agree + Castle ambient", "known", "DISAGREE")),
              file=sys.stderr)
    doc = ROOT / "docs" / "castle-conformance.md"
    text = doc.read_text() if doc.exists() else "<!-- table -->\n<!-- /table -->\n"
    a, b = text.index("<!-- table -->"), text.index("<!-- /table -->")
    agree = sum(r.verdict == "agree" for r in allr)
    amb = sum(r.verdict == "agree + Castle ambient" for r in allr)
    known = sum(r.verdict == "known" for r in allr)
    bad = sum(r.verdict == "DISAGREE" for r in allr)
    table = (f"<!-- table -->\n{len(allr)} regions: {agree} agree within {TOLERANCE:g}/255 as "
             f"rendered, {amb} more once Castle's extra ambient term is added, {known} known "
             f"disagreements, {bad} unexplained (mean colour per channel, footprints eroded "
             f"by {ERODE_PX} px).\n\n"
             + table_markdown(allr) + "\n")
    doc.write_text(text[:a] + table + text[b:])
    print(f"{agree} + {amb} agree, {known} known, {bad} unexplained; table in {doc}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
