"""Writers on content found in Titania's corpus after the issue-20/21 merges: an
instance of an EXTERNPROTO that was not loaded, whose interface gives a field no value,
and Text with an X3D ScreenFontStyle (no ``size`` field)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import pyafx

EXTERN = ('#X3D V3.3 utf8\nPROFILE Full\n'
          'EXTERNPROTO Handle [ inputOutput SFInt32 mode inputOutput SFString label ] "missing.x3dv#Handle"\n'
          'DEF H Handle { }\n')


@pytest.mark.parametrize("fmt", ["x3d", "xmt"])
def test_unloaded_externproto_instance_without_values_is_written(fmt):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        s = pyafx.loads(EXTERN, "x3dv")
        try:
            text = pyafx.dumps(s, fmt)
        except pyafx.PyafxError as e:       # a named loss is a fine answer; a crash is not
            assert "XMT-A form" in str(e) and fmt == "xmt"
            return
        back = pyafx.loads(text, fmt)
    assert [r.decl.name for r in back.roots] == ["Handle"]


def test_text_with_a_screen_font_style_draws_and_exports():
    s = pyafx.loads('#X3D V3.3 utf8\nPROFILE Full\n'
                    'Shape { geometry Text { string "Hi" fontStyle ScreenFontStyle { pointSize 12 } } }\n', "x3dv")
    from pyafx.shapes.text import text_mesh

    m = text_mesh(s.roots[0].geometry)
    assert len(m.positions) and np.ptp(m.positions[:, 1]) <= 1.5     # the default size, 1
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert pyafx.dumps(s, "glb")[:4] == b"glTF"
