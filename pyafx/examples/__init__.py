"""The bundled example scenes (and their images), shipped as package data.

Examples
--------
>>> (EXAMPLES_DIR / "ifs.bt").is_file()
True
"""

from pathlib import Path

#: Where the bundled examples live.
EXAMPLES_DIR = Path(__file__).resolve().parent
