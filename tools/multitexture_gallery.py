"""README gallery: MultiTexture modes rendered by pyafx, and one Castle scene next to
Castle Game Engine's screenshot.

Run ``python tools/multitexture_gallery.py`` (writes ``docs/images/``):

* ``multitexture_modes_example.png`` — ``pyafx/examples/multitexture_modes.bt``;
* ``multitexture_castle_modes_and_sources.png`` — ``modes_and_sources.x3dv``
  rendered at its screenshot's size the way ``tools/castle_table.py`` renders it
  (pyafx left, Castle right), both halved.

Each PNG stays under 200 KB (a palette PNG when RGB would be larger).
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import numpy as np
from PIL import Image

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))

import castle_table  # noqa: E402

import pyafx  # noqa: E402

OUT = ROOT / "docs" / "images"


#: Largest PNG we put in the README (bytes).
MAX_BYTES = 200 * 1024


def _save_small(img: Image.Image, path: Path) -> int:
    """Save as RGB PNG, or as a 256-colour palette PNG when that would exceed
    :data:`MAX_BYTES` (palettes posterise smooth textures); returns the size in bytes."""
    img.convert("RGB").save(path, optimize=True)
    if path.stat().st_size > MAX_BYTES:
        img.convert("RGB").quantize(256, method=Image.Quantize.FASTOCTREE).save(path, optimize=True)
    return path.stat().st_size


def main() -> int:
    OUT.mkdir(parents=True, exist_ok=True)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        scene = pyafx.load(ROOT / "pyafx" / "examples" / "multitexture_modes.bt")
        img = np.asarray(pyafx.render(scene, size=(720, 160), supersample=2, background=(0.1, 0.1, 0.1, 1)))
        _, ours, ref = castle_table.compare_scene("modes_and_sources")
    ex = Image.fromarray((np.clip(img[..., :3], 0, 1) * 255 + 0.5).astype(np.uint8))
    n1 = _save_small(ex, OUT / "multitexture_modes_example.png")
    pair = np.concatenate([ours, np.full((ours.shape[0], 8, 3), 255, np.uint8), ref], axis=1)
    im = Image.fromarray(pair)
    im = im.resize((im.width // 2, im.height // 2), Image.Resampling.BOX)
    n2 = _save_small(im, OUT / "multitexture_castle_modes_and_sources.png")
    print(f"multitexture_modes_example.png {n1 // 1024} KB, "
          f"multitexture_castle_modes_and_sources.png {n2 // 1024} KB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
