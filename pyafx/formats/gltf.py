"""glTF 2.0 (``.gltf`` / ``.glb``) codec: :func:`load`/:func:`loads` (read, in
:mod:`pyafx.formats.gltf_read`) and :func:`dump`/:func:`dumps` (write, in
:mod:`pyafx.formats.gltf_write`), on a :class:`~pyafx.scene.scene.Scene`.

The names of earlier releases (``load_gltf``, ``loads_gltf``, ``dump_gltf``,
``dumps_gltf``) still work and warn with a ``DeprecationWarning``.
"""

from __future__ import annotations

from pyafx.deprecation import alias
from pyafx.formats.gltf_read import load, loads
from pyafx.formats.gltf_write import dump, dumps, encode

#: Deprecated names (``dumps_gltf`` returned the main bytes and the ``.bin``: :func:`encode`).
load_gltf = alias(load, "load_gltf")
loads_gltf = alias(loads, "loads_gltf")
dump_gltf = alias(dump, "dump_gltf")
dumps_gltf = alias(encode, "dumps_gltf")

__all__ = ["load", "loads", "dump", "dumps", "encode"]
