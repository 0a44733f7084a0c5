"""XML safety: hostile or malformed XML scenes are refused with file:line:col."""

import pytest

import pyafx
from pyafx.base.errors import ParseError
from pyafx.formats import x3d_xml, xmt
from pyafx.formats.xml_safe import parse_xml

X3D_HEAD = '<?xml version="1.0"?>\n'

CASES = {
    "billion_laughs": (X3D_HEAD + '<!DOCTYPE X3D [\n <!ENTITY a "aaaaaaaaaa">\n'
                       ' <!ENTITY b "&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;">\n <!ENTITY c "&b;&b;&b;&b;&b;&b;&b;&b;">\n]>\n'
                       '<X3D><Scene><WorldInfo title="&c;"/></Scene></X3D>', 3, "entity declarations are refused"),
    "external_entity": (X3D_HEAD + '<!DOCTYPE X3D [\n<!ENTITY x SYSTEM "file:///etc/passwd">\n]>\n'
                        '<X3D><Scene><WorldInfo title="&x;"/></Scene></X3D>', 3, "refused"),
    "external_parameter_entity": (X3D_HEAD + '<!DOCTYPE X3D [\n<!ENTITY % p SYSTEM "http://127.0.0.1:9/x.dtd">\n%p;\n]>\n'
                                  '<X3D/>', 3, "refused"),
    "truncated": (X3D_HEAD + '<X3D>\n<Scene>\n<Shape>\n', 5, "malformed XML"),
    "mismatched_tag": (X3D_HEAD + '<X3D>\n<Scene>\n</X3D>\n', 4, "malformed XML"),
    "too_deep": (X3D_HEAD + "<X3D><Scene>\n" + "<Group>" * 500 + "</Group>" * 500 + "</Scene></X3D>", 3,
                 "nested deeper"),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_hostile_or_malformed_x3d_is_refused_with_its_line(name, tmp_path):
    text, line, words = CASES[name]
    path = tmp_path / f"{name}.x3d"
    path.write_text(text)
    with pytest.raises(ParseError) as e:
        pyafx.load(path)
    assert e.value.location.file == str(path) and e.value.location.line == line, str(e.value)
    assert words in str(e.value) and str(e.value).startswith(f"{path}:{line}:")


def test_a_dtd_named_by_the_file_is_never_read(tmp_path):
    # The DTD would define &e; — if it were read, the title would expand.
    (tmp_path / "evil.dtd").write_text('<!ENTITY e "EXPANDED">')
    path = tmp_path / "a.x3d"
    path.write_text(X3D_HEAD + f'<!DOCTYPE X3D SYSTEM "{(tmp_path / "evil.dtd").as_uri()}">\n'
                    '<X3D><Scene>\n<WorldInfo title="&e;"/></Scene></X3D>')
    assert x3d_xml.load(path).roots[0].title == ""   # expat drops it from an attribute
    with pytest.raises(ParseError, match=r"b\.xml:2:\d+: XML entity reference &e; refused"):
        parse_xml(f'<!DOCTYPE a SYSTEM "{(tmp_path / "evil.dtd").as_uri()}">\n<a>&e;</a>', "b.xml")
    # the usual public DOCTYPE of X3D files is fine (and not fetched: no network here)
    ok = parse_xml(X3D_HEAD + '<!DOCTYPE X3D PUBLIC "ISO//Web3D//DTD X3D 3.0//EN" '
                   '"https://www.web3d.org/specifications/x3d-3.0.dtd">\n<X3D/>')
    assert ok.tag == "X3D"


def test_wrong_namespace_or_root_is_refused():
    with pytest.raises(ParseError, match=r"x\.xmt:2:1: <XMT-A> in namespace 'urn:wrong'"):
        xmt.loads('<?xml version="1.0"?>\n<XMT-A xmlns="urn:wrong"><Body/></XMT-A>', filename="x.xmt")
    with pytest.raises(ParseError, match=r"x\.x3d:1:1: <X3D> in namespace"):
        x3d_xml.loads('<X3D xmlns="http://www.w3.org/1999/xhtml"><Scene/></X3D>', filename="x.x3d")
    with pytest.raises(ParseError, match=r"x\.xmt:1:1: not an XMT-A document: the root element is <X3D>"):
        xmt.loads("<X3D/>", filename="x.xmt")


def test_cli_prints_one_line_for_a_hostile_file(tmp_path):
    import subprocess
    import sys

    path = tmp_path / "bomb.xmt"
    path.write_text('<?xml version="1.0"?>\n<!DOCTYPE XMT-A [<!ENTITY a "x">]>\n<XMT-A/>')
    r = subprocess.run([sys.executable, "-m", "pyafx.cli.main", "validate", str(path)], capture_output=True, text=True)
    assert r.returncode == 1 and "Traceback" not in r.stderr
    assert f"{path}:2:" in r.stderr and "entity" in r.stderr
