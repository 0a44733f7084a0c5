"""The rendered gallery of ``pyafx demo``: every node of the amendment on screen.

* DIBR objects (BoxTexture torus, PointTexture sphere): EWA and basic side by side,
  plus a close-up;
* MorphShape: a smooth glTF mesh morphing through a weight track, as a GIF;
* MultiTexture: a grid of modes;
* meshes and DIBR in one depth buffer;
* a Khronos glTF model made into DIBR (:mod:`pyafx.cli.commands.gallery_dibr`) beside its mesh.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pyafx import load
from pyafx.examples import EXAMPLES_DIR
from pyafx.pipeline.render_scene import render, save_png
from pyafx.cli.commands.gallery_compose import _opaque, captioned, look_at, side_by_side  # noqa: F401 (re-exported)

EXAMPLES = EXAMPLES_DIR


#: The morph demo: sphere → flower → rounded box → sphere in 3 s (morph_blob.glb's track).
MORPH_FPS, MORPH_SIZE = 12, (240, 240)


def morph_gif(path: Path, size=MORPH_SIZE, fps: int = MORPH_FPS, supersample: int = 2) -> int:
    """Render ``morph_blob.glb`` through its weight track into a GIF; returns the frame count.

    Frames stream into the writer one by one; each gets its own dithered palette
    (:mod:`pyafx.media.gif`), so the smooth shading shows no bands.
    """
    from pyafx.media.gif import write_gif
    from pyafx.base.io import atomic_write
    from pyafx.pipeline.animation import animation_length_s

    blob = load(EXAMPLES / "morph_blob.glb")
    cam = look_at((0.0, 1.4, 4.2), (0.0, 0.0, 0.0), 0.75, tuple(size))
    n = int(round(animation_length_s(blob) * fps))
    cache: dict = {}

    def frames():
        for i in range(n):
            img = render(blob, camera=cam, time_s=i / fps, background=(1, 1, 1, 1), supersample=supersample,
                         texture_cache=cache)
            yield (np.clip(np.asarray(img), 0, 1) * 255 + 0.5).astype(np.uint8)

    with atomic_write(path, "wb") as fh:
        write_gif(fh, frames(), fps)
    return n


def run_gallery(out_dir: Path, console=None) -> list[tuple[str, Path]]:
    """Render the gallery into ``out_dir``; returns (label, file) pairs."""
    from pyafx.pipeline.animation import animate

    out_dir.mkdir(parents=True, exist_ok=True)
    written: list[tuple[str, Path]] = []

    def save(label: str, name: str, img: np.ndarray) -> None:
        p = out_dir / name
        save_png(p, _opaque(img))
        written.append((label, p))

    torus = load(EXAMPLES / "dibr_boxtexture_torus.bt")
    ewa = render(torus, size=(320, 320))
    basic = render(torus, size=(320, 320), quality="basic")
    close = look_at((0.9, -1.0, 1.7), (0.5, -0.35, 0.5), 0.55, (320, 320))
    ewa_c = render(torus, size=(320, 320), camera=close)
    basic_c = render(torus, size=(320, 320), camera=close, quality="basic")
    save("BoxTexture torus: EWA | basic | EWA close-up | basic close-up", "gallery_boxtexture_ewa_vs_basic.png",
         side_by_side([ewa, basic, ewa_c, basic_c]))

    sphere = load(EXAMPLES / "dibr_point_sphere.bt")
    cam = look_at((1.3, 1.0, 5.6), (0.0, 0.0, 0.0), 0.42, (256, 256))     # centred, from above right
    save("PointTexture sphere (two layers, shaded checker colours): EWA | basic",
         "gallery_pointtexture_ewa_vs_basic.png",
         side_by_side([render(sphere, camera=cam), render(sphere, camera=cam, quality="basic")]))

    mt = load(EXAMPLES / "multitexture_modes.bt")
    save("MultiTexture modes, top: MODULATE ADD SUBTRACT; bottom: ADDSIGNED BLENDFACTORALPHA DOTPRODUCT3",
         "gallery_multitexture_modes.png", render(mt, size=(400, 400), supersample=2))

    mixed = load(EXAMPLES / "mixed_mesh_dibr.bt")
    save("Meshes and DIBR in one depth buffer (DIBR lit)", "gallery_mixed.png",
         render(mixed, size=(480, 320), supersample=2, dibr_lighting=True))

    from pyafx.cli.commands.gallery_dibr import dibr_made_panel

    made = dibr_made_panel(out_dir)
    if made is not None:
        written.append(made)

    gif = out_dir / "gallery_morph.gif"
    n = morph_gif(gif)
    written.append((f"MorphShape: a glTF mesh morphing through a LINEAR weight track ({n} frames)", gif))
    return written
