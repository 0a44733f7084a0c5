"""Write docs/images/gallery_dibr_made_khronos.png: a Khronos glTF model made into DIBR.

Run from the repository root: ``python tools/dibr_gallery.py``. The panel itself is
:func:`pyafx.cli.commands.gallery_dibr.dibr_made_panel`, which the demo gallery can call.
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from pyafx.cli.commands.gallery_dibr import dibr_made_panel  # noqa: E402

if __name__ == "__main__":
    import tempfile

    with tempfile.TemporaryDirectory() as work:        # the made BT + PNGs: not for docs/
        got = dibr_made_panel(ROOT / "docs" / "images", work_dir=Path(work))
    if got is None:
        raise SystemExit("no MorphPrimitivesTest.gltf found (tests/data or ../shared/testdata)")
    print(f"{got[0]}: {got[1]}")
