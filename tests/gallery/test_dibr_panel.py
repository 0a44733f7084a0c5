"""The demo gallery's "Khronos model made into DIBR" panel: mesh | DIBR box | DIBR point."""

from __future__ import annotations

import numpy as np
from PIL import Image

from pyafx.cli.commands.gallery_dibr import MODEL_CANDIDATES, dibr_made_panel, find_model


def test_panel_shows_the_textured_model_and_dibr_versions_that_look_like_it(tmp_path):
    assert find_model() == MODEL_CANDIDATES[0]            # the copy bundled in pyafx/examples/khronos
    size = 160
    label, path = dibr_made_panel(tmp_path, size_px=size, resolution=128)
    assert path.is_file() and "MorphPrimitivesTest" in label
    img = np.asarray(Image.open(path).convert("RGB"), np.float64) / 255
    assert img.shape[1] == 3 * size + 2 * 4                # three panels, 4 px gaps
    caption = 22
    panels = [img[:-caption, k * (size + 4):k * (size + 4) + size] for k in range(3)]
    strips = [img[-caption:, k * (size + 4):k * (size + 4) + size] for k in range(3)]
    for s in strips:                                       # each one is labelled (dark text)
        assert (s.min(axis=2) < 0.3).sum() > 20
    mesh = panels[0]
    drawn = mesh.min(axis=2) < 0.9                         # not the white background
    assert drawn.mean() > 0.3
    # textured: the UV grid's dark and light squares
    assert np.percentile(mesh[drawn].max(axis=1), 90) - np.percentile(mesh[drawn].max(axis=1), 10) > 0.2
    for dibr in panels[1:]:
        both = drawn & (dibr.min(axis=2) < 0.9)
        iou = both.sum() / (drawn | (dibr.min(axis=2) < 0.9)).sum()
        assert iou > 0.93
        assert np.abs(dibr[both] - mesh[both]).mean() < 0.05   # (the mesh upside down: 0.13)
    assert (tmp_path / "dibr_made_khronos" / "box").is_dir()
