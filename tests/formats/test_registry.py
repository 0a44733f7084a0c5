"""Format names: codec names and extensions both name a codec."""

import pytest

import pyafx
from pyafx.base.errors import FormatError

SCENE = "#VRML V2.0 utf8\nDEF B Shape { geometry Box { size 1 2 3 } }"


@pytest.mark.parametrize("name, header", [("x3dv", "#X3D V3.0 utf8"), ("x3d", "#X3D V3.0 utf8"),
                                          ("wrl", "#VRML V2.0 utf8"), ("vrml", "#VRML V2.0 utf8"),
                                          ("x3d-xml", "<?xml"), (".x3dv", "#X3D V3.0 utf8")])
def test_extension_names_work_as_format_names(name, header):
    s = pyafx.loads(SCENE)
    text = pyafx.dumps(s, format=name)
    assert text.lstrip().startswith(header)
    assert pyafx.loads(text, format=name) == s


def test_unknown_format_lists_names_and_extensions():
    with pytest.raises(FormatError, match=r"unknown format 'obj' \(known: bt, .*extension: .*x3dv"):
        pyafx.dumps(pyafx.loads(SCENE), format="obj")
