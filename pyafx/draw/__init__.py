"""Layer 6, drawing only: drawables in, pixels out (:func:`pyafx.draw.frame.draw_frame`).
Cameras, the framebuffer, the triangle rasteriser, EWA splatting, shading, MultiTexture
stages, Background and Fog. Nothing here reads a node (a layer test checks).
"""
