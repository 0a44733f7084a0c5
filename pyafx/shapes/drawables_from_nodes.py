"""One Shape (or evaluated MorphShape) → drawables: the function the scene traversal calls.

:func:`shape_drawables` joins :mod:`.tessellate` (geometry → arrays in world space)
and :mod:`.appearance` (Appearance → material and texture stages). Line and point
sets get their colour from the Material's emissiveColor when they have no Color
node (VRML97 §6.24 / §6.36), so the drawing code never needs the appearance.
"""

from __future__ import annotations

import re
from dataclasses import replace

import numpy as np

from pyafx.drawables import LineSet, PointCloud, TriangleMesh
from pyafx.base.errors import ValidationError
from pyafx.shapes.appearance import ShapeContext, resolve_appearance
from pyafx.shapes.tessellate import tessellate

__all__ = ["ShapeContext", "shape_drawables"]


def shape_drawables(shape, world_matrix: np.ndarray | None, ctx: ShapeContext) -> list:
    """Drawables of a Shape node in world space.

    Parameters
    ----------
    shape : Node
        A Shape (``appearance``, ``geometry``).
    world_matrix : (4, 4) float or None
        The Shape's object → world matrix.
    ctx : ShapeContext
        Base directory, scene time, caches; warnings are appended to ``ctx.warnings``.

    Returns
    -------
    list of TriangleMesh / LineSet / PointCloud
        Empty for a Shape without (drawable) geometry.

    Examples
    --------
    >>> import numpy as np
    >>> from pyafx.scene.node import Node
    >>> s = Node("Shape", geometry=Node("Sphere"), appearance=Node("Appearance", material=Node("Material")))
    >>> [type(d).__name__ for d in shape_drawables(s, np.eye(4), ShapeContext())]
    ['TriangleMesh']
    """
    geom = shape.get("geometry")
    if geom is None:
        return []
    try:
        item = tessellate(geom, world_matrix, levels=ctx.levels, view_matrix=ctx.view_matrix)
    except ValidationError as e:
        if e.path is not None:
            raise
        # Decision (docs/decisions/rendering-nodes.md): an invalid index stops the
        # render; name the node and where it is in the file, as pyafx.check does.
        field_name = re.split(r"[\[: ]", e.message, maxsplit=1)[0].split(".")[-1]
        loc = e.location or geom.field_locations.get(field_name) or geom.location
        raise ValidationError(e.message, loc, f"{shape.label()}.geometry/{geom.label()}") from None
    if item is None:
        if not geom.decl.ignored:
            ctx.warn(f"{geom.type_name} geometry is not drawn")
        return []
    look = resolve_appearance(shape.get("appearance"), ctx)
    if isinstance(item, TriangleMesh):
        if item.n_triangles == 0:
            return []
        return [replace(item, material=look.material, textures=look.textures, alpha_mode=look.alpha_mode,
                        alpha_cutoff=look.alpha_cutoff)]
    if len(item.positions) == 0:
        return []
    if item.colors is None:   # one colour for all: spelled per vertex so any drawer honours it
        item = replace(item, colors=np.tile(np.asarray(look.line_rgba, np.float32),
                                            (len(item.positions), 1)))
    return [replace(item, color=look.line_rgba)]
