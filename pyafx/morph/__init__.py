"""MorphShape (AFX Amd 1, 4.3.6): **M = B + Σᵢ (Tᵢ − B) · wᵢ**, evaluated by
:mod:`pyafx.morph.evaluation` (numba kernels; their slow twins are in
:mod:`pyafx.reference.morph`). The package's public names are the evaluation module's:

>>> import pyafx.morph
>>> pyafx.morph.evaluate is pyafx.morph.evaluation.evaluate
True
"""

from pyafx.morph.evaluation import (CACHE_SIZE, SPARSE_FRACTION, Channel, MorphModel, check_weights,
                                    compile_morph, copy_tree, evaluate, evaluate_reference, invalidate,
                                    morph_at, renormalize)

__all__ = ["morph_at", "MorphModel", "Channel", "compile_morph", "evaluate", "evaluate_reference", "invalidate",
           "renormalize", "check_weights", "copy_tree", "SPARSE_FRACTION", "CACHE_SIZE"]
