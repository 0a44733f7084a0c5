"""Layer 7, the scene-level entry points: :mod:`~pyafx.pipeline.prepare` (scene at t →
drawables, bounds, camera; Inline files through :mod:`~pyafx.pipeline.inline`),
:mod:`~pyafx.pipeline.render_scene` (``pyafx.render``), :mod:`~pyafx.pipeline.animation`
(``pyafx.animate``), :mod:`~pyafx.pipeline.authoring` (``pyafx.make_dibr``: meshes →
DIBR, captured with the rasteriser) and :mod:`~pyafx.pipeline.copy_media` (a converted
scene's media files).
"""
