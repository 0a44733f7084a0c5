"""Node adapters: Shape and geometry nodes → drawables.

:mod:`~pyafx.shapes.tessellate` turns geometry nodes into
:class:`~pyafx.drawables.TriangleMesh`, :class:`~pyafx.drawables.LineSet` and
:class:`~pyafx.drawables.PointCloud`; :mod:`~pyafx.shapes.appearance` resolves
Appearance / Material / textures (:class:`~pyafx.shapes.appearance.ShapeContext`);
:mod:`~pyafx.shapes.drawables_from_nodes` joins the two for one Shape. Beside
:mod:`pyafx.dibr` (DepthImageV2 → Surfels); the renderer never sees nodes.
"""
