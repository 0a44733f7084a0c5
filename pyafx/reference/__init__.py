"""Slow, obviously-correct twins of the numba kernels (imports no fast module)."""
