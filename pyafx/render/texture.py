"""Historical home of :mod:`pyafx.drawables.texture` (textures are drawables' data, one layer
down, so the node adapters can build them without importing the renderer)."""

from pyafx.drawables.texture import *  # noqa: F401,F403
from pyafx.drawables.texture import (_area_resize_axis, _bilinear, _sample_kernel, _to_float_image,  # noqa: F401
                       _wrap, Texture, apply_texture_transform, build_mip_pyramid,
                       texture_transform_matrix, transform_derivatives)
