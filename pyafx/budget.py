"""Memory budgets: what a piece of work will need, estimated from sizes before it starts.

A scene can ask for far more memory than the machine has (a 12000² SimpleTextureV2
is 144 M samples, about 11 GB of surfels) while every size in it is legal. pyafx
therefore estimates each large allocation — a DIBR decode, a render's framebuffer and
splatting buffers, an animation — from the sizes it knows *before* the work begins,
and refuses work over the budget with one line that names what needs how much and
the option that raises the budget.

The budget defaults to :data:`DEFAULT_FRACTION` of the memory available to this
process: the smallest of the system's available memory, the cgroup's remaining
limit and the address space left under ``RLIMIT_AS``. Set it with ``max_memory=``
(API), ``--max-memory`` (CLI) or the environment variable ``PYAFX_MAX_MEMORY``;
values are bytes or sizes such as ``"512M"``, ``"4G"``, ``"1.5GB"``.

The estimates are upper bounds calibrated by measurement (peak resident memory of
the real code, see ``tests/test_budget.py``), not exact figures.

Examples
--------
>>> b = Budget.of("1G")
>>> b.limit_bytes
1073741824
>>> b.require("decoding 'DI'", 3 * 2**30, hint="or use smaller images")
Traceback (most recent call last):
...
pyafx.base.errors.BudgetError: decoding 'DI' needs about 3.0 GiB of memory, over the budget of 1.0 GiB (max_memory='1G'); raise it with max_memory=, or use smaller images
"""

from __future__ import annotations

import os
import re
import resource
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass
from pathlib import Path

from pyafx.base.errors import BudgetError

__all__ = ["Budget", "DEFAULT_FRACTION", "available_bytes", "parse_bytes", "format_bytes",
           "simple_texture_bytes", "samples_bytes", "render_bytes", "splat_bytes",
           "fragment_bytes", "DEFAULT_MAX_FRAMES"]

#: Share of the available memory one command may plan to use by default.
DEFAULT_FRACTION = 0.5
#: Frames ``animate`` renders at most unless told otherwise (``--max-frames``).
DEFAULT_MAX_FRAMES = 10_000

# ---- calibration (bytes), measured on the real code: tests/test_budget.py checks
# that each estimate stays above the measured peak and within 2x of it
#: per pixel of a SimpleTextureV2 view: the index of non-empty pixels (int64)
_INDEX_PER_PX = 8
#: per pixel and image: the decoded file (up to 4 channels x 16 bits) plus its
#: 16-bit widened copy (channel count is not in every header, so assume 4)
_IMAGE_PER_PX = 16
#: per sample of the decoded Surfels: positions, colours, two axes, normals, source
SAMPLE_BYTES = 4 * (3 + 4 + 3 + 3 + 3) + 4 * 3
#: per framebuffer pixel: colour + depth, the splatter's two depth copies and its
#: accumulator (up to 10 float32), the rasteriser's per-pixel work arrays
_FRAME_PER_PX = 4 * 5 + 4 * 2 + 4 * 10 + 32
#: per surfel handed to the splatter: kernel coefficients (19 float32), bounding box,
#: status, tile lists (a few entries each)
_SPLAT_PER_SURFEL = 4 * 19 + 16 + 1 + 4 * 4
#: per cached fragment of the EWA pass: pixel index, r² and depth
_FRAGMENT_BYTES = 4 + 8 + 8

_UNITS = {"": 1, "B": 1, "K": 2**10, "KB": 2**10, "KIB": 2**10, "M": 2**20, "MB": 2**20, "MIB": 2**20,
          "G": 2**30, "GB": 2**30, "GIB": 2**30, "T": 2**40, "TB": 2**40, "TIB": 2**40}


def parse_bytes(value) -> int:
    """Bytes from an int or a size string (``"512M"``, ``"4G"``, ``"1.5GB"``; powers of 1024).

    Examples
    --------
    >>> parse_bytes("512M"), parse_bytes("1.5g"), parse_bytes(1000)
    (536870912, 1610612736, 1000)
    """
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        n = int(value)
    else:
        m = re.fullmatch(r"\s*([0-9]*\.?[0-9]+)\s*([A-Za-z]*)\s*", str(value))
        unit = m.group(2).upper() if m else None
        if not m or unit not in _UNITS:
            raise ValueError(f"expected a memory size such as 512M or 4G, got {value!r}")
        n = int(float(m.group(1)) * _UNITS[unit])
    if n <= 0:
        raise ValueError(f"a memory size must be positive, got {value!r}")
    return n


def format_bytes(n: float) -> str:
    """``n`` bytes for people: ``"3.0 GiB"``, ``"512.0 MiB"``.

    Examples
    --------
    >>> format_bytes(3 * 2**30), format_bytes(1536)
    ('3.0 GiB', '1.5 KiB')
    """
    for unit, size in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if n >= size:
            return f"{n / size:.1f} {unit}"
    return f"{int(n)} B"


def _meminfo_available() -> int | None:
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def _cgroup_available() -> int | None:
    try:
        limit = Path("/sys/fs/cgroup/memory.max").read_text().strip()
        if limit == "max":
            return None
        used = int(Path("/sys/fs/cgroup/memory.current").read_text())
        return max(int(limit) - used, 0)
    except (OSError, ValueError):
        return None


def _address_space_available() -> int | None:
    soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    if soft == resource.RLIM_INFINITY:
        return None
    try:
        pages = int(Path("/proc/self/statm").read_text().split()[0])
        used = pages * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        used = 0
    return max(soft - used, 0)


def available_bytes() -> int:
    """Memory this process can still get: the least of the system's available memory,
    the cgroup's remaining limit and the address space left under ``RLIMIT_AS``.

    Examples
    --------
    >>> available_bytes() > 0
    True
    """
    known = [v for v in (_meminfo_available(), _cgroup_available(), _address_space_available())
             if v is not None]
    return max(min(known), 1) if known else 2**34


@dataclass(frozen=True)
class Budget:
    """How much memory one piece of work may plan for.

    Attributes
    ----------
    limit_bytes : int
    origin : str
        Where the limit came from, for messages (``"max_memory='1G'"``, ``"half of
        the 11.8 GiB available"``).
    option : str
        How the user raises it, named in messages: ``"max_memory="`` in Python,
        ``"--max-memory"`` on the command line.
    """

    limit_bytes: int
    origin: str
    option: str = "max_memory="

    @classmethod
    def of(cls, max_memory=None, *, option: str = "max_memory=") -> "Budget":
        """The budget for a ``max_memory`` argument: a Budget (kept), bytes, a size
        string, or None (the budget of the enclosing :func:`using` block — a command's
        ``--max-memory`` —, else ``PYAFX_MAX_MEMORY``, else the default share of what
        is available)."""
        if isinstance(max_memory, Budget):
            return max_memory
        if max_memory is None and _CURRENT.get() is not None:
            return _CURRENT.get()
        if max_memory is None:
            env = os.environ.get("PYAFX_MAX_MEMORY")
            if env:
                return cls(parse_bytes(env), f"PYAFX_MAX_MEMORY={env}", option)
            return cls.default(option=option)
        name = option if option.endswith("=") else option + " "
        return cls(parse_bytes(max_memory), f"{name}{max_memory!r}" if name.endswith("=")
                   else f"{name}{max_memory}", option)

    @classmethod
    def default(cls, *, option: str = "max_memory=") -> "Budget":
        avail = available_bytes()
        return cls(int(avail * DEFAULT_FRACTION),
                   f"{DEFAULT_FRACTION:.0%} of the {format_bytes(avail)} available", option)

    @property
    def cli(self) -> bool:
        """Whether messages should name command-line options (``--size``) rather than
        keywords (``size=``)."""
        return self.option.startswith("--")

    def name(self, cli_option: str, keyword: str) -> str:
        """``cli_option`` or ``keyword``, whichever the user of this budget types."""
        return cli_option if self.cli else keyword

    def fits(self, nbytes: float) -> bool:
        return nbytes <= self.limit_bytes

    def require(self, what: str, nbytes: float, *, hint: str | None = None) -> None:
        """Raise :class:`~pyafx.base.errors.BudgetError` (one line) when ``what`` would
        need more than the budget: it names the need, the budget and how to raise it."""
        if self.fits(nbytes):
            return
        more = f", {hint}" if hint else ""
        raise BudgetError(f"{what} needs about {format_bytes(nbytes)} of memory, over the budget of "
                            f"{format_bytes(self.limit_bytes)} ({self.origin}); raise it with "
                            f"{self.option}{more}")


#: The budget work without its own ``max_memory`` gets (see :func:`using`).
_CURRENT: ContextVar[Budget | None] = ContextVar("pyafx_budget", default=None)


@contextmanager
def using(budget: Budget):
    """Make ``budget`` the default of every ``max_memory=None`` inside the block (how a
    command's ``--max-memory`` reaches code that it does not call directly, such as a
    format writer that decodes DIBR samples)."""
    token = _CURRENT.set(budget)
    try:
        yield budget
    finally:
        _CURRENT.reset(token)


# --------------------------------------------------------------- estimates
def simple_texture_bytes(width: int, height: int, n_images: int) -> int:
    """Peak memory of decoding one SimpleTextureV2 view of ``width × height`` pixels
    with ``n_images`` images, every pixel taken as a sample (the upper bound known from
    the headers, before any pixel is read).

    Examples
    --------
    >>> simple_texture_bytes(12000, 12000, 2) > 10 * 2**30
    True
    """
    px = int(width) * int(height)
    return px * (_INDEX_PER_PX + _IMAGE_PER_PX * int(n_images) + SAMPLE_BYTES)


def samples_bytes(n_samples: int) -> int:
    """Memory of ``n_samples`` decoded surfels (one copy)."""
    return int(n_samples) * SAMPLE_BYTES


def render_bytes(width_px: int, height_px: int, supersample: int = 1) -> int:
    """Framebuffer and per-pixel work memory of a render at ``width × height`` with
    ``supersample``× supersampling (the image is drawn ss² times larger)."""
    ss = int(supersample)
    return int(width_px) * int(height_px) * ss * ss * _FRAME_PER_PX


def splat_bytes(n_surfels: int) -> int:
    """Per-surfel memory of the EWA splatter's setup and tile lists."""
    return int(n_surfels) * _SPLAT_PER_SURFEL


def fragment_bytes(n_fragments: int) -> int:
    """Memory of ``n_fragments`` cached EWA fragments."""
    return int(n_fragments) * _FRAGMENT_BYTES
