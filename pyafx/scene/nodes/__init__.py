"""The node interface tables, one module per family. Importing this registers them all."""

from pyafx.scene.nodes import core, geometry, texture, morph, dibr, x3d  # noqa: F401  (registration)
from pyafx.scene.nodes import mpeg4  # noqa: F401  (after the hand tables: fills in every other MPEG-4 node)
from pyafx.scene.nodes import x3d_components  # noqa: F401  (X3D nodes MPEG-4 lacks; X3D fields of shared nodes)
from pyafx.scene.node import NODE_TYPES

#: The five nodes of AFX Amendment 1.
AFX_NODES = ("MorphShape", "DepthImageV2", "SimpleTextureV2", "PointTextureV2", "MultiTexture")

__all__ = ["NODE_TYPES", "AFX_NODES"]
