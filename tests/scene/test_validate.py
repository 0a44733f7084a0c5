"""Every "must" of docs/standard.md that validation checks, each with its place and rule."""

import numpy as np
import pytest

import pyafx
from pyafx.scene.validate import check


def errors(text, fmt="bt", **kw):
    return [str(e) for e in check(pyafx.loads(text, fmt, filename="t.bt"), **kw).errors]


QUAD = "coord Coordinate { point [0 0 0, 1 0 0, 1 1 0, 0 1 0] } coordIndex [0 1 2 3 -1]"


def morph(base=QUAD, target=QUAD, weights="[0.5]", extra=""):
    return (f"Group {{ children [ DEF FACE MorphShape {{ {extra} baseShape Shape {{ geometry IndexedFaceSet {{ {base} }} }}\n"
            f"targetShapes [ Shape {{ geometry IndexedFaceSet {{ {target} }} }} ] weights {weights} }} ] }}")


def test_a_valid_morph_has_no_errors():
    assert errors(morph()) == []


def test_weights_count():
    (e,) = errors(morph(weights="[0.5 0.5]"))
    assert e.startswith("t.bt:2:") and "MorphShape 'FACE'.weights" in e and "2 weight(s) for 1 target" in e


def test_nan_weight():
    (e,) = errors(morph(weights="[nan]").replace("nan", "0 0".split()[0]).replace("[0]", "[1e999]"))
    assert "MorphShape 'FACE'.weights" in e and "NaN or infinity" in e


def test_morph_id_range():
    (e,) = errors(morph(extra="morphID 5000"))
    assert "morphID" in e and "outside the range [0, 1023]" in e


def test_target_with_other_geometry_type():
    text = morph().replace("targetShapes [ Shape { geometry IndexedFaceSet", "targetShapes [ Shape { geometry PointSet")
    text = text.replace("coordIndex [0 1 2 3 -1] } } ]", "} } ]")
    (e,) = errors(text)
    assert "MorphShape 'FACE'" in e and "is a PointSet but the base there is a IndexedFaceSet" in e


def test_target_with_different_coord_index():
    (e,) = errors(morph(target=QUAD.replace("[0 1 2 3 -1]", "[3 2 1 0 -1]")))
    assert "targetShapes[0]" in e and "coordIndex differs from the base" in e


def test_target_with_mismatched_array_length():
    (e,) = errors(morph(target=QUAD.replace("0 1 0]", "0 1 0, 5 5 5]")))
    assert "point has 5 values, the base has 4" in e


def test_target_may_leave_a_component_out():
    assert errors(morph(target="coordIndex [0 1 2 3 -1]")) == []


def test_depth_image_planes_and_fov():
    e = errors("DepthImageV2 { nearPlane 50 farPlane 10 orthographic FALSE fieldOfView 3.5 1 }")
    assert any("nearPlane (50) must be less than farPlane (10)" in x for x in e)
    assert any("perspective view angles must be below pi" in x for x in e)
    e = errors("DepthImageV2 { nearPlane 0 }")
    assert any("nearPlane" in x and "outside the range (0, +inf)" in x for x in e)


def test_point_texture_rules():
    e = errors("DepthImageV2 { diTexture PointTextureV2 { width 2 height 1 depthNbBits 40 } }")
    assert any("depthNbBits" in x and "[0, 31]" in x for x in e)
    e = errors("DepthImageV2 { diTexture PointTextureV2 { width 2 height 1 depthNbBits 2 "
               "depth [1 9 1 3] color [1 0 0] } }")
    assert any("depth value 9 (pixel (0, 0), layer 0) exceeds d_max = 2^(depthNbBits+1) - 1 = 7" in x
               for x in e)
    assert any(".color: has 1 values for 2 depth values" in x for x in e)
    e = errors("DepthImageV2 { diTexture PointTextureV2 { width 2 height 1 depth [1 3 1 -2] } }")
    assert any("depth value -2 (pixel (1, 0), layer 0) is negative" in x for x in e)
    e = errors("DepthImageV2 { diTexture PointTextureV2 { width 2 height 1 depth [1 3 1 3 5] } }")
    assert any("1 value(s) left over" in x for x in e)


def test_point_texture_size_claim_is_checked_before_allocating():
    import tracemalloc

    tracemalloc.start()
    e = errors("DepthImageV2 { diTexture PointTextureV2 { width 100000 height 100000 depth [0] } }")
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert any("10000000000 pixels exceeds the limit" in x for x in e)
    assert peak < 20e6


def test_simple_texture_rules(tmp_path):
    e = errors("DepthImageV2 { diTexture SimpleTextureV2 { splatV ImageTexture {} } }")
    assert any("depth is undefined" in x for x in e) and any("splatV is given without splatU" in x for x in e)
    from PIL import Image
    Image.new("RGB", (4, 4)).save(tmp_path / "a.png")
    Image.new("L", (4, 5)).save(tmp_path / "b.png")
    (tmp_path / "s.bt").write_text('DepthImageV2 { diTexture SimpleTextureV2 { texture ImageTexture '
                                   '{ url "a.png" } depth ImageTexture { url "b.png" } } }')
    rep = check(pyafx.load(tmp_path / "s.bt"))
    assert any("same size: texture 4x4, depth 4x5" in str(x) for x in rep.errors)


def test_multitexture_rules():
    e = errors("Shape { appearance Appearance { texture MultiTexture { mode [0 99 -1] source [7] "
               "function [0 0 0 0] texture [ ImageTexture {} ] } } }")
    assert any("mode: has 3 entries for 1 texture" in x for x in e)
    assert any("mode code 99 is not a MultiTexture mode" in x for x in e)
    assert any("mode code -1" in x for x in e)
    assert any("source code 7 is outside 0..3" in x for x in e)
    assert any("function: has 4 entries" in x for x in e)


def test_index_out_of_range():
    (e,) = errors("Shape { geometry DEF F IndexedFaceSet { coord Coordinate { point [0 0 0, 1 0 0, 0 1 0] } "
                  "coordIndex [0 1 7 -1] } }")
    assert "IndexedFaceSet 'F'.coordIndex" in e and "coordIndex[2] = 7 is out of range: there are 3" in e


def test_timed_weights_replacement_is_checked():
    e = errors(morph() + "\nAT 100 { REPLACE FACE.weights BY [1 2 3] }")
    assert any("AT 100/REPLACE MorphShape 'FACE'.weights" in x and "3 value(s)" in x for x in e)


def test_validate_raises_all_together():
    with pytest.raises(pyafx.ValidationErrors) as ei:
        pyafx.validate(pyafx.loads("DepthImageV2 { nearPlane 50 farPlane 10 splatMinMax 2 1 }", "bt"))
    assert len(ei.value.errors) == 2
