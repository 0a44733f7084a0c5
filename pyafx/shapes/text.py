"""Text (VRML97 §6.47, FontStyle §6.20) as flat triangles in the z = 0 plane.

Each line is drawn with the font Pillow bundles (a FreeType font, so the same
shapes on every machine), rasterised at :data:`PX_PER_EM` pixels per em and turned
into one rectangle per horizontal run of covered pixels. The result is real
geometry: it is lit by the Shape's Material and textured like any mesh, and its
edges are exact to 1/PX_PER_EM of the font size.

Decision (docs/decisions.md): every ``family`` uses the bundled font, Aileron
(Pillow's default is its regular face; bold, italic and bold italic are bundled in
``fonts/``). ``style`` is a list of words (MPEG-4 adds UNDERLINED and STRIKEOUT to
VRML's PLAIN, BOLD, ITALIC, BOLDITALIC): the face follows BOLD / ITALIC, and an
underline or a strike-through bar is drawn as one more rectangle per line. Vertical
text (``horizontal FALSE``) is laid out top to bottom, one column per string.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from pyafx.drawables import TriangleMesh
from pyafx.scene.node import Node

#: Raster resolution of a glyph: pixels per ``FontStyle.size``.
PX_PER_EM = 64


#: The bundled faces by (bold, italic); (False, False) is Pillow's own Aileron Regular.
_FACES = {(True, False): "Aileron-Bold.woff", (False, True): "Aileron-Italic.woff",
          (True, True): "Aileron-BoldItalic.woff"}
#: Characters the bundled faces hold (Fontsource's Latin subset); a line with others
#: is drawn with the regular face, which has more.
_SUBSET = re.compile("^[\u0000-\u00ff\u0131\u0152\u0153\u02bb\u02bc\u02c6\u02da\u02dc"
                     "\u0304\u0308\u0329\u2000-\u206f\u20ac\u2122\u2191\u2193\u2212\u2215"
                     "\ufeff\ufffd]*$")
#: Underline and strike-through bars: top edge below / above the baseline, and
#: thickness, in em (the usual proportions of sans-serif fonts' post tables).
UNDERLINE_EM = (-0.10, 0.06)
STRIKEOUT_EM = (0.30, 0.06)


@dataclass(frozen=True)
class TextStyle:
    """What a FontStyle ``style`` string asks for.

    Examples
    --------
    >>> TextStyle.parse("BOLDITALIC UNDERLINED")
    TextStyle(bold=True, italic=True, underline=True, strikeout=False)
    >>> TextStyle.parse("PLAIN") == TextStyle()
    True
    """

    bold: bool = False
    italic: bool = False
    underline: bool = False
    strikeout: bool = False

    @classmethod
    def parse(cls, text: str) -> "TextStyle":
        words = set(str(text).upper().replace(",", " ").split())
        return cls(bold=bool(words & {"BOLD", "BOLDITALIC"}), italic=bool(words & {"ITALIC", "BOLDITALIC"}),
                   underline="UNDERLINED" in words or "UNDERLINE" in words, strikeout="STRIKEOUT" in words)


@lru_cache(maxsize=8)
def _font(px: int, bold: bool = False, italic: bool = False):
    from PIL import ImageFont

    name = _FACES.get((bold, italic))
    if name is None:
        return ImageFont.load_default(size=px)
    return ImageFont.truetype(str(Path(__file__).parent / "fonts" / name), px)


def _line_mask(text: str, style: TextStyle = TextStyle()) -> tuple[np.ndarray, float, float]:
    """Coverage mask ``(h, w) bool`` of one line, its baseline row and advance (pixels)."""
    from PIL import Image, ImageDraw

    bold, italic = (style.bold, style.italic) if _SUBSET.match(text) else (False, False)
    font = _font(PX_PER_EM, bold, italic)
    ascent, descent = font.getmetrics()
    advance = float(font.getlength(text))
    w = max(int(np.ceil(advance)) + PX_PER_EM // 4, 1)
    img = Image.new("L", (w, ascent + descent))
    ImageDraw.Draw(img).text((0, 0), text, font=font, fill=255)
    return np.asarray(img) >= 128, float(ascent), advance


def _bars(style: TextStyle, advance: float) -> np.ndarray:
    """Underline / strike-through rectangles ``x0 y0 x1 y1`` of one line, in pixels
    with y up from the baseline."""
    bars = [em for on, em in ((style.underline, UNDERLINE_EM), (style.strikeout, STRIKEOUT_EM)) if on]
    scale = PX_PER_EM * (1.5 if style.bold else 1.0)
    return np.array([[0.0, top * PX_PER_EM - thick * scale, advance, top * PX_PER_EM]
                     for top, thick in bars]).reshape(-1, 4)


def _runs(mask: np.ndarray) -> np.ndarray:
    """Horizontal runs of True as ``(row, x_start, x_end)`` rows (end exclusive)."""
    padded = np.zeros((mask.shape[0], mask.shape[1] + 2), np.int8)
    padded[:, 1:-1] = mask
    d = np.diff(padded, axis=1)
    r0, x0 = np.nonzero(d == 1)
    r1, x1 = np.nonzero(d == -1)
    return np.stack([r0, x0, x1], axis=1) if len(r0) else np.zeros((0, 3), np.int64)


def _quads(rects: np.ndarray) -> np.ndarray:
    """``(N, 4)`` rectangles ``x0 y0 x1 y1`` → counter-clockwise triangle corners ``(6N, 3)``."""
    x0, y0, x1, y1 = rects.T
    z = np.zeros_like(x0)
    corners = [(x0, y0), (x1, y0), (x1, y1), (x0, y0), (x1, y1), (x0, y1)]
    return np.stack([np.stack([x, y, z], axis=1) for x, y in corners], axis=1).reshape(-1, 3)


def text_mesh(node: Node) -> TriangleMesh:
    """The triangles of a Text node (object space, facing +Z).

    The first line's baseline is y = 0 for ``justify`` minor ``FIRST`` (the default);
    lines are ``spacing × size`` apart; major ``BEGIN``/``MIDDLE``/``END`` puts the
    line's start, centre or end at x = 0; ``length`` and ``maxExtent`` scale lines in x.

    Examples
    --------
    >>> t = Node("Text", string=["Hi"], fontStyle=Node("FontStyle", size=2.0))
    >>> m = text_mesh(t)
    >>> lo, hi = m.positions.min(axis=0), m.positions.max(axis=0)
    >>> bool(0 <= lo[0] < 0.5 and 0 < hi[1] <= 2.0 and lo[2] == hi[2] == 0)
    True
    """
    style = node.get("fontStyle")
    # (a ScreenFontStyle, or an unknown style node, lacks some fields: their defaults then)
    get = (lambda f, d: style.get(f) if f in style.decl.fields else d) if style is not None else (lambda f, d: d)
    size = float(get("size", 1.0))
    spacing = float(get("spacing", 1.0))
    look = TextStyle.parse(get("style", "PLAIN"))
    justify = [str(j).upper() for j in get("justify", ["BEGIN"])] or ["BEGIN"]
    major = justify[0]
    minor = justify[1] if len(justify) > 1 else "FIRST"
    ltr, ttb = bool(get("leftToRight", True)), bool(get("topToBottom", True))
    lengths = np.asarray(node.get("length"), np.float64)
    max_extent = float(node.get("maxExtent"))
    unit = size / PX_PER_EM
    lines = [str(s) for s in node.get("string")]
    per_line = []
    for k, text in enumerate(lines):
        if not text:
            per_line.append(np.zeros((0, 4)))
            continue
        mask, baseline, advance = _line_mask(text, look)
        runs = _runs(mask)
        # pixel rows run down from the top; y up from the baseline, in scene units
        rects = np.concatenate([
            np.stack([runs[:, 1], baseline - runs[:, 0] - 1, runs[:, 2], baseline - runs[:, 0]],
                     axis=1).astype(np.float64),
            _bars(look, advance)]) * unit
        width = advance * unit
        sx = 1.0
        if k < len(lengths) and lengths[k] > 0 and width > 0:
            sx = lengths[k] / width
        rects[:, [0, 2]] *= sx
        width *= sx
        if not ltr:
            rects[:, [0, 2]] = width - rects[:, [2, 0]]
        shift = {"BEGIN": 0.0, "FIRST": 0.0, "MIDDLE": -width / 2, "END": -width}.get(major, 0.0)
        rects[:, [0, 2]] += shift
        per_line.append((rects, width))
    widths = [pl[1] for pl in per_line if isinstance(pl, tuple)]
    squeeze = 1.0
    if max_extent > 0 and widths and max(widths) > max_extent:
        squeeze = max_extent / max(widths)
    n_lines = len(lines)
    step = spacing * size * (-1 if ttb else 1)
    first_offset = {"FIRST": 0.0, "BEGIN": -0.8 * size, "MIDDLE": -0.5 * step * (n_lines - 1) - 0.4 * size,
                    "END": -step * (n_lines - 1)}.get(minor, 0.0)
    if not ttb and minor == "BEGIN":
        first_offset = 0.0
    allr = []
    for k, pl in enumerate(per_line):
        if not isinstance(pl, tuple) or not len(pl[0]):
            continue
        r = pl[0].copy()
        r[:, [0, 2]] *= squeeze
        r[:, [1, 3]] += k * step + first_offset
        allr.append(r)
    if not allr:
        return TriangleMesh(np.zeros((0, 3), np.float32), solid=bool(node.get("solid")))
    pos = _quads(np.concatenate(allr))
    normals = np.tile(np.array([[0.0, 0.0, 1.0]], np.float32), (len(pos), 1))
    lo, hi = pos.min(axis=0), pos.max(axis=0)
    ext = np.maximum(hi - lo, 1e-30)
    tc = (pos[:, :2] - lo[:2]) / ext[:2]
    return TriangleMesh(pos, normals=normals, texcoords=[tc], solid=bool(node.get("solid")))
