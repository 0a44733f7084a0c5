"""Layer 0, the base: the error family with places (:mod:`~pyafx.base.errors`), atomic
writes and bounded reads (:mod:`~pyafx.base.io`), rotation and matrix maths
(:mod:`~pyafx.base.geometry`), memory budgets (:mod:`~pyafx.base.budget`) and where numba
keeps its kernels (:mod:`~pyafx.base.numba_cache`). Nothing here imports another layer.
"""
