"""Background colours for renders: the scene's Background, a colour name, or transparent.

Every output file (``pyafx render``, ``pyafx animate``, :func:`pyafx.pipeline.animation.animate`)
shows the scene's ``Background`` (its first sky colour); a scene without one gets
VRML's default, **opaque black** — what any VRML/MPEG-4 browser shows. That is the
value ``"scene"``. A caller may ask for another colour by name (CSS colour names and
``#RRGGBB[AA]``, via Pillow's colour table), as ``"r g b [a]"`` in 0..1, as a tuple,
or for ``"transparent"`` (alpha 0, for compositing). The array API
(:func:`pyafx.render` with ``background=None``) keeps the scene's Background where
there is one and is transparent elsewhere, so its alpha channel is the coverage.

Examples
--------
>>> parse_color("white"), parse_color("transparent")
((1.0, 1.0, 1.0, 1.0), (0.0, 0.0, 0.0, 0.0))
>>> parse_color("#ff000080")[3], parse_color("0 0.5 1")
(0.5019607843137255, (0.0, 0.5, 1.0, 1.0))
"""

from __future__ import annotations

from typing import Sequence

from pyafx.base.errors import RenderError

__all__ = ["DEFAULT_BACKGROUND", "parse_color", "resolve_background"]

#: VRML97's Background default (skyColor 0 0 0), opaque.
DEFAULT_BACKGROUND = (0.0, 0.0, 0.0, 1.0)


def parse_color(value: str | Sequence[float]) -> tuple[float, float, float, float]:
    """RGBA in 0..1 from a name (``"grey"``, ``"transparent"``), ``"#RRGGBB[AA]"``,
    ``"r g b [a]"`` (0..1) or a 3/4-tuple; a :class:`~pyafx.base.errors.RenderError` otherwise."""
    if not isinstance(value, str):
        vals = [float(v) for v in value]
    else:
        t = value.strip()
        if t.lower() == "transparent":
            return (0.0, 0.0, 0.0, 0.0)
        try:
            vals = [float(v) for v in t.replace(",", " ").split()]
        except ValueError:
            from PIL import ImageColor

            try:
                rgba = ImageColor.getrgb(t)
            except ValueError:
                raise RenderError(f"unknown colour {value!r}: use a CSS colour name (white, grey, ...), "
                                  f"'#RRGGBB[AA]', 'r g b [a]' in 0..1, or 'transparent'") from None
            vals = [c / 255 for c in rgba]
    if len(vals) == 3:
        vals.append(1.0)
    if len(vals) != 4 or not all(0.0 <= v <= 1.0 for v in vals):
        raise RenderError(f"a colour needs 3 or 4 components in 0..1, got {value!r}")
    return tuple(float(v) for v in vals)  # type: ignore[return-value]


def resolve_background(requested, scene_background) -> tuple[float, float, float, float]:
    """What a render shows behind everything.

    ``"scene"``: the scene's Background colour, else :data:`DEFAULT_BACKGROUND`;
    None: the scene's Background, else transparent; anything else: :func:`parse_color`.

    Examples
    --------
    >>> resolve_background("scene", None), resolve_background(None, None)
    ((0.0, 0.0, 0.0, 1.0), (0.0, 0.0, 0.0, 0.0))
    >>> resolve_background("scene", (0.2, 0.4, 0.6, 1.0))
    (0.2, 0.4, 0.6, 1.0)
    """
    if requested is not None and not (isinstance(requested, str) and requested.strip().lower() == "scene"):
        return parse_color(requested)
    if scene_background is not None:
        return tuple(float(v) for v in scene_background)  # type: ignore[return-value]
    return DEFAULT_BACKGROUND if requested is not None else (0.0, 0.0, 0.0, 0.0)
