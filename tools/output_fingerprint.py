"""Optional check for speed work on the readers and the BIFS writer: fingerprints of what
they make, to compare before and after a change that must not change any result.

For every scene of ``tests/formats/test_bifs_write.SOURCES`` (the bundled examples and
tests/data), every BT / VRML / X3D classic scene of GPAC's testsuite (read in place:
``PYAFX_CORPUS``, else the shared folder beside the checkout) and
bench_bifs's node-heavy scene, it records the SHA-1 of the BT text pyafx writes of the
scene it reads (or the reader's error message), and of the MP4 bytes
:func:`pyafx.formats.bifs_write.dump` writes (or the encoder's error message). With
``--options`` the examples and tests/data/bifs are also written with ``--quantize auto``
(1e-3) and with names on and off.

Usage::

    python tools/output_fingerprint.py before.json --options     # on the old commit
    python tools/output_fingerprint.py after.json --options --compare before.json
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import tempfile
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))   # this checkout's pyafx


def _sha(data: bytes) -> str:
    return hashlib.sha1(data).hexdigest()


#: Paths that differ between two checkouts, as error messages name them.
_PLACES: dict[str, str] = {}


def _error(e: Exception) -> str:
    msg = str(e)
    for path, name in _PLACES.items():
        msg = msg.replace(path, name)
    return f"error {type(e).__name__}: {msg[:300]}"


def _attempt(fn) -> str:
    try:
        return _sha(fn())
    except Exception as e:     # the message is part of the result
        return _error(e)


def fingerprints(options: bool) -> dict[str, str]:
    import pyafx
    from benchmarks.bench_bifs import node_heavy_bt
    from pyafx.examples import EXAMPLES_DIR
    from pyafx.formats import bifs_write
    from tests.formats.test_bifs_write import BIFS_DATA, SOURCES, _id

    from tests.conftest import CORPUS as suite       # (PYAFX_CORPUS, else the shared folder)
    extra = sorted(p for p in suite.rglob("*") if p.suffix in (".bt", ".wrl", ".x3dv") and p.is_file())
    out: dict[str, str] = {}
    with tempfile.TemporaryDirectory() as d:
        _PLACES.update({str(suite.resolve()): "<corpus>", str(suite): "<corpus>", str(ROOT): "<checkout>", d: "<tmp>"})
        nodes = Path(d) / "nodes.bt"
        node_heavy_bt(nodes)
        for src in list(SOURCES) + extra + [nodes]:
            key = str(src.relative_to(suite)) if src.is_relative_to(suite) else _id(src)
            try:
                scene = pyafx.load(src)
            except Exception as e:
                out[key] = "load " + _error(e)
                continue
            out[key + " bt"] = _attempt(lambda: pyafx.dumps(scene, "bt").encode())
            mp4 = Path(d) / (src.name.split(".")[0] + ".mp4")   # (decoded media's muxInfo names it)

            def write(**opt):
                bifs_write.dump(scene, mp4, lossy=True, **opt)
                return mp4.read_bytes()
            out[key + " mp4"] = _attempt(write)
            if options and (src.is_relative_to(BIFS_DATA) or src.parent == EXAMPLES_DIR):
                for opt in ({"quantize": "auto", "max_error": 1e-3}, {"use_names": True}, {"use_names": False}):
                    out[f"{key} mp4 {opt}"] = _attempt(lambda: write(**opt))
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out", type=Path)
    ap.add_argument("--compare", type=Path, help="an earlier run's file: print what differs")
    ap.add_argument("--options", action="store_true", help="also auto quantisation and names on/off")
    args = ap.parse_args()
    warnings.filterwarnings("ignore")
    got = fingerprints(args.options)
    args.out.write_text(json.dumps(got, indent=1, sort_keys=True))
    print(f"{len(got)} fingerprints → {args.out}")
    if args.compare:
        old = json.loads(args.compare.read_text())
        diff = sorted(k for k in set(old) | set(got) if old.get(k) != got.get(k))
        for k in diff:
            print(f"differs: {k}: {old.get(k)} → {got.get(k)}")
        print(f"{len(diff)} of {len(got)} differ")
        return 1 if diff else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
