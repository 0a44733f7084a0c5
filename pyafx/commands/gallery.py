"""The rendered gallery of ``pyafx demo``: every node of the amendment on screen.

* DIBR objects (BoxTexture torus, PointTexture sphere): EWA and basic side by side,
  plus a close-up;
* MorphShape: a smooth glTF mesh morphing through a weight track, as a GIF;
* MultiTexture: a grid of modes;
* meshes and DIBR in one depth buffer;
* a Khronos glTF model made into DIBR (:mod:`pyafx.commands.gallery_dibr`) beside its mesh.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import load
from ..examples import EXAMPLES_DIR
from ..render_scene import render, save_png

EXAMPLES = EXAMPLES_DIR


def side_by_side(images: list[np.ndarray], gap_px: int = 4) -> np.ndarray:
    """Concatenate equally tall RGBA images left to right with a transparent gap."""
    h = max(i.shape[0] for i in images)
    parts = []
    for k, im in enumerate(images):
        pad = np.zeros((h, im.shape[1], 4), np.float32)
        pad[:im.shape[0]] = im
        parts.append(pad)
        if k < len(images) - 1:
            parts.append(np.zeros((h, gap_px, 4), np.float32))
    return np.concatenate(parts, axis=1)


def captioned(img: np.ndarray, text: str, height_px: int = 22) -> np.ndarray:
    """``img`` (H, W, 4) with ``text`` written in black on an opaque white strip below it."""
    from PIL import Image, ImageDraw, ImageFont

    w = img.shape[1]
    strip = Image.new("L", (w, height_px), 255)
    font = ImageFont.load_default(size=max(height_px - 8, 8))
    draw = ImageDraw.Draw(strip)
    tw = draw.textlength(text, font=font)
    draw.text((max((w - tw) / 2, 2), 3), text, font=font, fill=0)
    grey = np.asarray(strip, np.float32)[:, :, None] / 255.0
    band = np.concatenate([np.repeat(grey, 3, 2), np.ones_like(grey)], 2)
    return np.concatenate([_opaque(img), band], 0)


def look_at(eye, target=(0.0, 0.0, 0.0), fov_rad: float = 0.6, size=(256, 256)):
    """A camera at ``eye`` looking at ``target`` with +Y up."""
    from ..geometry import rotation_from_matrix
    from ..render.camera import Camera

    eye = np.asarray(eye, float)
    f = np.asarray(target, float) - eye
    f /= np.linalg.norm(f)
    x = np.cross(f, [0.0, 1.0, 0.0])
    x /= np.linalg.norm(x)
    R = np.stack([x, np.cross(x, f), -f], 1)
    return Camera(position=tuple(eye), orientation=tuple(rotation_from_matrix(R)), fov_rad=fov_rad,
                  width_px=size[0], height_px=size[1])


def _opaque(img: np.ndarray, bg=(1.0, 1.0, 1.0)) -> np.ndarray:
    """Composite over a plain background (GIF frames and README images)."""
    a = img[..., 3:4]
    out = img.copy()
    out[..., :3] = img[..., :3] * a + np.asarray(bg, np.float32) * (1 - a)
    out[..., 3] = 1
    return out


#: The morph demo: sphere → flower → rounded box → sphere in 3 s (morph_blob.glb's track).
MORPH_FPS, MORPH_SIZE = 12, (240, 240)


def morph_gif(path: Path, size=MORPH_SIZE, fps: int = MORPH_FPS, supersample: int = 2) -> int:
    """Render ``morph_blob.glb`` through its weight track into a GIF; returns the frame count.

    Frames stream into the writer one by one; each gets its own dithered palette
    (:mod:`pyafx.formats.gif`), so the smooth shading shows no bands.
    """
    from ..formats.gif import write_gif
    from ..io import atomic_write
    from ..animation import animation_length_s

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
    from ..animation import animate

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

    from .gallery_dibr import dibr_made_panel

    made = dibr_made_panel(out_dir)
    if made is not None:
        written.append(made)

    gif = out_dir / "gallery_morph.gif"
    n = morph_gif(gif)
    written.append((f"MorphShape: a glTF mesh morphing through a LINEAR weight track ({n} frames)", gif))
    return written
