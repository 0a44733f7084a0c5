"""Issue 14 item 3: the colour-and-light rule of a made object is written into its BT
file, read back from it, and followed by the default render."""

from __future__ import annotations

import numpy as np
import pytest

import pyafx
from pyafx.dibr.encode import LIGHTING_TAG, LIT, UNLIT, lighting_of

from . import mesh_shapes as ms
from .test_make import _cli

LIT_SPHERE = ('#VRML V2.0 utf8\nDEF BALL Shape { appearance Appearance { material Material '
              '{ diffuseColor 0.9 0.5 0.2 } } geometry Sphere { } }')


@pytest.mark.parametrize("lit", [True, False])
def test_the_written_file_carries_the_rule_and_render_follows_it(tmp_path, lit):
    src = tmp_path / "src.wrl"
    if lit:
        src.write_text(LIT_SPHERE)
    else:
        pyafx.dump(ms.sphere(48, 24), src, "wrl")       # vertex colours, no Material
    r = _cli("dibr", "make", src, "-o", "made.bt", "--resolution", "32", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    text = (tmp_path / "made.bt").read_text()
    rule = LIT if lit else UNLIT
    assert f'"{LIGHTING_TAG}{rule}"' in text                  # a reader of the file sees it
    made = pyafx.load(tmp_path / "made.bt")
    assert lighting_of(made.roots) == rule                   # and pyafx reads it back
    default = np.asarray(pyafx.render(made, size=(40, 40), background="transparent"))
    follows = np.asarray(pyafx.render(made, size=(40, 40), dibr_lighting=lit, background="transparent"))
    other = np.asarray(pyafx.render(made, size=(40, 40), dibr_lighting=not lit, background="transparent"))
    assert np.array_equal(default, follows)
    assert np.abs(default - other)[..., :3].max() > 0.1      # the choice matters to the image
    if lit:
        # lit at render time like the mesh: the same light falls on both
        mesh = np.asarray(pyafx.render(pyafx.load(src), size=(40, 40), supersample=4, background="transparent"))
        inside = (mesh[..., 3] > 0.99) & (default[..., 3] > 0.99)
        assert inside.sum() > 250           # (the default three-quarter view: 300 of 1600)
        assert np.abs(mesh[inside, :3] - default[inside, :3]).mean() < 0.03
