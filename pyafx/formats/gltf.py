"""glTF 2.0 (``.gltf`` / ``.glb``) codec: :func:`load`/:func:`loads` (read, in
:mod:`pyafx.formats.gltf_read`) and :func:`dump`/:func:`dumps` (write, in
:mod:`pyafx.formats.gltf_write`), on a :class:`~pyafx.scene.scene.Scene`.

The names of earlier releases (``load_gltf``, ``loads_gltf``, ``dump_gltf``,
``dumps_gltf``) still work and warn with a ``DeprecationWarning``.
"""

from __future__ import annotations

import warnings

from .gltf_read import load, loads
from .gltf_write import dump, dumps, encode

# old name -> (new function, how to call it now)
_DEPRECATED = {
    "load_gltf": (load, "pyafx.formats.gltf.load"),
    "loads_gltf": (loads, "pyafx.formats.gltf.loads"),
    "dump_gltf": (dump, "pyafx.formats.gltf.dump"),
    # dumps_gltf returned (main bytes, .bin bytes); encode() still does
    "dumps_gltf": (encode, "pyafx.formats.gltf.dumps (one document) or .encode (with a .bin)"),
}


def __getattr__(name: str):
    if name in _DEPRECATED:
        fn, new = _DEPRECATED[name]
        warnings.warn(f"pyafx.formats.gltf.{name} is deprecated; use {new}", DeprecationWarning,
                      stacklevel=2)
        return fn
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _register() -> None:
    from .registry import register

    register(".gltf", "gltf", load, dump)
    register(".glb", "glb", load, dump)


_register()

__all__ = ["load", "loads", "dump", "dumps", "encode"]
