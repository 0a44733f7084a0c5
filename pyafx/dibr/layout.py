"""Historical home of the PointTextureV2 layout rules, now in
:mod:`pyafx.scene.dibr_rules` (the validator shares them, so they sit in the scene layer)."""

from pyafx.scene.dibr_rules import (DEFAULT_MAX_PIXELS, LayoutError, _scan, _split,  # noqa: F401
                                check_layout, split_layout)

__all__ = ["DEFAULT_MAX_PIXELS", "LayoutError", "check_layout", "split_layout"]
