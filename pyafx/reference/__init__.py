"""The slow, obvious twin of every compiled (numba) kernel, in one place.

Each twin is short plain numpy or Python that says what its kernel computes, with
none of the kernel's tiling, binning or parallel tricks; a test compares each pair
on small inputs. Twins import no fast module (a layer test checks). The pairs:

==========================================  ==========================================
kernel                                      twin
==========================================  ==========================================
``render.raster`` (triangle setup, bins,    :func:`pyafx.reference.raster.rasterize_triangles_ref`
top-left rule, lines, points)
``render.splat`` (setup, bins, EWA, basic,  :func:`pyafx.reference.splat.splat_reference`
resolve)
``texture._sample_kernel`` (+              :func:`pyafx.reference.texture.sample_reference`
``_sample_one``, ``_wrap_pair``,
``_bilinear``)
``render.mesh_draw._interp_kernel``,        :func:`pyafx.reference.mesh_draw.interpolate_reference`,
``_interp_deriv_kernel``                    :func:`~pyafx.reference.mesh_draw.interpolate_derivatives_reference`
``scene.dibr_rules._scan``, ``_split``      :func:`pyafx.reference.dibr_layout.scan_reference`,
                                            :func:`~pyafx.reference.dibr_layout.split_reference`
``formats._png._unfilter``                  :func:`pyafx.reference.png.unfilter_reference`
``formats.bifs.bits`` (fixed-width runs)    :mod:`pyafx.reference.bits`
``render.capture`` (views, layered depth)   :mod:`pyafx.reference.capture`
``morph._dense_kernel``, ``_sparse_kernel`` :func:`pyafx.reference.morph.dense_reference`,
                                            :func:`~pyafx.reference.morph.sparse_reference`
``dibr.samples._build`` (+ ``_cross``)      :class:`pyafx.dibr.camera.DepthCamera` (the readable
                                            per-pixel camera maths the kernel inlines)
==========================================  ==========================================

The list is kept in ``docs/architecture.md`` too. One twin lives outside this package:
the fused fragment shader's (``draw.fragment_shader._shade_kernel``) is
:func:`pyafx.draw.mesh_draw.shade_fragments_staged`, the staged passes that stay the
production path for MultiTexture and unlit meshes (tests/render/test_fragment_shader.py).
"""
