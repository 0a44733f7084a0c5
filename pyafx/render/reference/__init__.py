"""Deprecated: the slow twins moved to :mod:`pyafx.reference` (one home for all of them)."""
