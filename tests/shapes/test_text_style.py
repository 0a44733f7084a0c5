"""Text as the file asks (FontStyle style, justify, spacing) and MPEG-4 gradients."""

from __future__ import annotations

import numpy as np
import pytest

import pyafx
from pyafx.scene.node import Node
from pyafx.shapes.gradients import gradient_fraction, gradient_pixels
from pyafx.shapes.text import STRIKEOUT_EM, UNDERLINE_EM, TextStyle, text_mesh
from tests.conftest import require_corpus


def _rects(mesh) -> np.ndarray:
    """The axis-aligned rectangles ``x0 y0 x1 y1`` the text mesh is made of (6 corners each)."""
    q = mesh.positions.reshape(-1, 6, 3)
    return np.stack([q[..., 0].min(1), q[..., 1].min(1), q[..., 0].max(1), q[..., 1].max(1)], axis=1)


def _area(r, y_lo=-np.inf, y_hi=np.inf) -> float:
    h = np.clip(np.minimum(r[:, 3], y_hi) - np.maximum(r[:, 1], y_lo), 0, None)
    return float(((r[:, 2] - r[:, 0]) * h).sum())


def _text(string, **fs):
    return text_mesh(Node("Text", string=string, fontStyle=Node("FontStyle", **fs)))


@pytest.mark.parametrize("word", ["Hill", "Mean"])
def test_bold_covers_more_than_plain_and_italic_leans(word):
    plain, bold = _rects(_text([word], style="PLAIN")), _rects(_text([word], style="BOLD"))
    assert _area(bold) > 1.2 * _area(plain)
    # ink lean: the centre of the ink above mid-height against the ink below it
    def lean(r):
        mid = (r[:, 1] + r[:, 3]) / 2
        cx = (r[:, 0] + r[:, 2]) / 2
        w = r[:, 2] - r[:, 0]
        top, low = mid > 0.4, (mid > 0) & (mid < 0.3)
        return np.average(cx[top], weights=w[top]) - np.average(cx[low], weights=w[low])
    italic = _rects(_text([word], style="ITALIC"))
    assert lean(italic) - lean(plain) > 0.05
    assert lean(_rects(_text([word], style="BOLDITALIC"))) - lean(bold) > 0.05
    assert _area(_rects(_text([word], style="BOLDITALIC"))) > 1.2 * _area(italic)


def test_underline_and_strikeout_bars():
    size = 2.0
    plain = _rects(_text(["Hi"], size=size))
    top, thick = UNDERLINE_EM
    band = (top - thick) * size, top * size
    assert _area(plain, *band) == 0                     # no descender in "Hi"
    under = _rects(_text(["Hi"], size=size, style="UNDERLINED"))
    width = plain[:, 2].max() - plain[:, 0].min()
    # one bar as long as the line's advance: at least the ink's width, at most a little more
    assert width * thick * size * 0.95 <= _area(under, *band) <= (width + 0.3 * size) * thick * size
    top, thick = STRIKEOUT_EM
    band = (top - thick) * size, top * size
    strike = _rects(_text(["Hi"], size=size, style="STRIKEOUT"))
    extra = _area(strike, *band) - _area(plain, *band)
    assert extra > 0.5 * width * thick * size           # the bar, less the stems it crosses
    both = TextStyle.parse("ITALIC UNDERLINED")
    assert both.italic and both.underline and not both.bold


def test_justify_and_spacing():
    def xs(**fs):
        r = _rects(_text(["Wide line"], size=1.0, **fs))
        return r[:, 0].min(), r[:, 2].max()
    b0, b1 = xs(justify=["BEGIN"])
    m0, m1 = xs(justify=["MIDDLE"])
    e0, e1 = xs(justify=["END"])
    assert b0 == pytest.approx(0, abs=0.1)
    assert (m0 + m1) / 2 == pytest.approx(0, abs=0.1)
    assert e1 == pytest.approx(0, abs=0.1)
    for spacing in (1.0, 2.5):
        r = _rects(_text(["H", "H"], size=1.0, spacing=spacing))
        # the first H stands on y = 0, the second on the next baseline, spacing x size lower
        first = r[r[:, 1] > -0.25]         # line 2 ends at its cap height, below -0.25
        assert first[:, 1].min() == pytest.approx(0, abs=0.03)
        assert r[:, 1].min() == pytest.approx(-spacing, abs=0.03)


def test_linear_gradient_end_colours_and_spread():
    g = Node("LinearGradient", key=[0, 1], keyValue=[[1, 0, 0], [0, 0, 1]])
    px = gradient_pixels(g, 64)
    assert px[32, 0, :3].tolist() == pytest.approx([255, 0, 0], abs=6)
    assert px[32, -1, :3].tolist() == pytest.approx([0, 0, 255], abs=6)
    assert px[32, 32, :3].tolist() == pytest.approx([127, 0, 128], abs=6)
    # endPoint 0.5: PAD holds blue on the right half, REFLECT comes back to red, REPEAT starts again
    for method, want in ((0, [0, 0, 255]), (1, [255, 0, 0]), (2, [0, 0, 255])):
        g = Node("LinearGradient", key=[0, 1], keyValue=[[1, 0, 0], [0, 0, 1]],
                 endPoint=[0.5, 0], spreadMethod=method)
        at = gradient_pixels(g, 64)[10, 63 if method != 2 else 31, :3]
        assert at.tolist() == pytest.approx(want, abs=12), method
    # per-key opacity
    g = Node("LinearGradient", key=[0, 1], keyValue=[[1, 1, 1], [1, 1, 1]], opacity=[1, 0])
    a = gradient_pixels(g, 64)[5, :, 3]
    assert a[0] > 250 and a[-1] < 5


def test_radial_gradient_centre_edge_and_focus():
    g = Node("RadialGradient", key=[0, 1], keyValue=[[1, 1, 0], [0, 1, 0]], focalPoint=[0.5, 0.5])
    px = gradient_pixels(g, 64)
    assert px[32, 32, :3].tolist() == pytest.approx([255, 255, 0], abs=12)
    assert px[0, 0, :3].tolist() == pytest.approx([0, 255, 0], abs=2)      # beyond the circle: PAD
    # a focal point off centre: fraction 0 there, 1 on the circle on both sides
    r = Node("RadialGradient", center=[0.5, 0.5], focalPoint=[0.3, 0.5], radius=0.5)
    f = gradient_fraction(r, np.array([[0.3, 0.5], [1.0, 0.5], [0.0, 0.5], [0.65, 0.5]]))
    assert f.tolist() == pytest.approx([0.0, 1.0, 1.0, 0.5], abs=1e-6)


def test_gradient_textures_a_2d_rectangle():
    scene = pyafx.loads("""
OrderedGroup { children [
  Shape {
    appearance Appearance { texture LinearGradient { key [0 1] keyValue [1 0 0 0 0 1] } }
    geometry Rectangle { size 100 50 }
  }
] }
""", "bt")
    scene.roots[0]  # a 2D scene
    img = np.asarray(pyafx.render(scene, size=(120, 60)))
    row = img[30, :, :3]
    ink = np.nonzero(row.sum(axis=1) > 0.1)[0]
    left, right = row[ink[0] + 1], row[ink[-1] - 1]
    assert left[0] > 0.9 and left[2] < 0.1, left
    assert right[2] > 0.9 and right[0] < 0.1, right


def test_gpac_text_style_lines_differ():
    corpus = require_corpus()
    path = corpus / "bifs" / "bifs-text-style.bt"
    if not path.is_file():
        pytest.skip(f"{path} not in this corpus")
    scene = pyafx.load(path)
    texts = [n for n in scene.nodes() if n.type_name == "Text"]
    assert len(texts) == 9
    for t in texts:
        style = TextStyle.parse(t.fontStyle.style)
        plain = Node("Text", string=list(t.string), fontStyle=Node("FontStyle", size=t.fontStyle.size))
        a, b = _rects(text_mesh(t)), _rects(text_mesh(plain))
        if style.bold:
            assert _area(a) > 1.15 * _area(b), t.string
        if style.italic or style.underline or style.strikeout:
            assert not np.array_equal(a, b), t.string
