"""Gallery panel: a Khronos glTF model made into DIBR (``pyafx.make_dibr``) beside its mesh.

Kept apart from :mod:`pyafx.cli.commands.gallery`, which calls it (both compose their
pictures with :mod:`pyafx.cli.commands.gallery_compose`)::

    from pyafx.cli.commands.gallery_dibr import dibr_made_panel
    label, path = dibr_made_panel(out_dir)      # None when no model file is found

``tools/dibr_gallery.py`` writes ``docs/images/gallery_dibr_made_khronos.png`` with it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

#: MorphPrimitivesTest: textured (a UV test grid), morphed at t = 0.5 s into two bulges,
#: a plate whose 256² DIBR versions look like the mesh (MorphStressTest's bars, which
#: hide each other's sides from the box views, do not: docs/dibr-quality.md).
#: Bundled with the package (CC BY 4.0, examples/khronos/README.md), so an installed
#: pyafx draws the panel too.
MODEL = Path(__file__).resolve().parents[1] / "examples" / "khronos" / "MorphPrimitivesTest" / \
    "MorphPrimitivesTest.gltf"
MODEL_CANDIDATES = (MODEL,)


def find_model() -> Path | None:
    """The first existing :data:`MODEL_CANDIDATES` entry, or None."""
    return next((p for p in MODEL_CANDIDATES if p.is_file()), None)


def dibr_made_panel(out_dir: Path, model: Path | None = None, *, time_s: float = 0.5,
                    size_px: int = 320, resolution: int = 256,
                    name: str = "gallery_dibr_made_khronos.png",
                    work_dir: Path | None = None) -> tuple[str, Path] | None:
    """Render ``model`` at ``time_s`` as a mesh and as its made BoxTexture and point
    DIBR versions (mesh | box | point, default render settings, each captioned), into
    ``out_dir/name``; the made DIBR scenes stay in ``work_dir`` (default
    ``out_dir/dibr_made_khronos/``).

    Returns (label, path), or None when no model file exists.
    """
    import warnings

    import pyafx
    from pyafx.pipeline.authoring import _bounds, _scene_meshes

    from pyafx.cli.commands.gallery_compose import _opaque, captioned, look_at, side_by_side

    model = model or find_model()
    if model is None:
        return None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")       # glTF TANGENT has no VRML field: dropped
        scene = pyafx.load(model)
    out_dir = Path(out_dir)
    work = Path(work_dir) if work_dir is not None else out_dir / "dibr_made_khronos"
    box = pyafx.make_dibr(scene, work / "box", layout="box", resolution=resolution, time_s=time_s)
    pt = pyafx.make_dibr(scene, work / "point", layout="point", resolution=resolution, time_s=time_s)
    lo, hi = _bounds(np.concatenate([m.positions for m in _scene_meshes(scene, time_s)]))
    c = (lo + hi) / 2
    r = float(np.linalg.norm(hi - lo)) / 2
    eye = np.array([0.9, 1.5, 1.7])
    cam = look_at(c + r / np.sin(0.3) * eye / np.linalg.norm(eye), c, 0.6, (size_px, size_px))
    shots = [pyafx.render(scene, camera=cam, time_s=time_s, supersample=2),
             pyafx.render(box, camera=cam), pyafx.render(pt, camera=cam)]
    rows = np.nonzero(np.any([np.asarray(im)[..., 3].max(axis=1) > 0 for im in shots], axis=0))[0]
    top, bottom = (max(rows[0] - 8, 0), min(rows[-1] + 9, size_px)) if len(rows) else (0, size_px)
    captions = ("mesh", f"DIBR box: 6 views {resolution}x{resolution}",
                f"DIBR point: PointTexture {resolution}x{resolution}")
    imgs = [captioned(im[top:bottom], text) for im, text in zip(shots, captions)]
    out_dir.mkdir(parents=True, exist_ok=True)
    from pyafx.pipeline.render_scene import save_png

    path = out_dir / name
    save_png(path, _opaque(side_by_side(imgs)))
    return (f"{model.stem} (Khronos glTF) at t = {time_s:g} s made into DIBR by pyafx.make_dibr: "
            f"mesh | BoxTexture {resolution}x{resolution} | PointTexture {resolution}x{resolution}", path)
