"""Resource budgets: work that would not fit is refused before it allocates, with one
line naming what needs how much and the option that raises the budget.

Every case that could allocate gigabytes runs in a subprocess under a lowered
``RLIMIT_AS`` (so a missing check fails the test with a MemoryError or a kill, never
by taking the machine's memory), and under a low ``--max-memory``/``max_memory=``.
"""

from __future__ import annotations

import struct
import subprocess
import sys
import textwrap
import zlib
from pathlib import Path

import numpy as np
import pytest

from pyafx.base import budget
from pyafx.base.budget import Budget, format_bytes, parse_bytes
from pyafx.base.errors import ResourceError

REPO = Path(__file__).resolve().parents[1]
#: Address-space limit for the subprocesses: numba and its LLVM need ~1.5 GB of
#: address space; 12000² surfels need ~11 GB.
RLIMIT_AS_BYTES = 6 * 2**30


def _png_chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)


def write_flat_grey_png(path: Path, width: int, height: int, value: int) -> None:
    """A valid 8-bit grey PNG with every pixel ``value``, written row by row (a 12000²
    image without ever holding it in memory)."""
    z = zlib.compressobj(1)
    row = b"\x00" + bytes([value]) * width
    parts = [z.compress(row) for _ in range(height)] + [z.flush()]
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n")
        f.write(_png_chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)))
        f.write(_png_chunk(b"IDAT", b"".join(parts)))
        f.write(_png_chunk(b"IEND", b""))


@pytest.fixture(scope="module")
def huge_dibr(tmp_path_factory) -> Path:
    """A 12000² SimpleTextureV2 whose every pixel is a sample (144 M samples)."""
    d = tmp_path_factory.mktemp("huge")
    write_flat_grey_png(d / "depth.png", 12000, 12000, 200)
    scene = d / "huge.bt"
    scene.write_text('Transform { children [ DepthImageV2 { nearPlane 1 farPlane 3 fieldOfView 2 2\n'
                     '  diTexture SimpleTextureV2 { depth ImageTexture { url "depth.png" } } } ] }\n')
    return scene


def run_limited(code: str, *args: str, limit: int = RLIMIT_AS_BYTES, timeout: float = 120):
    """Run python ``code`` (or ``-m pyafx.cli.main`` when ``code`` is "cli") under RLIMIT_AS."""
    pre = f"import resource; resource.setrlimit(resource.RLIMIT_AS, ({limit}, {limit}))\n"
    if code == "cli":
        code = "import sys; from pyafx.cli.main import main; sys.argv[0] = 'pyafx'; main()"
    r = subprocess.run([sys.executable, "-c", pre + textwrap.dedent(code), *args], cwd=REPO,
                       capture_output=True, text=True, timeout=timeout)
    return r.returncode, r.stdout, r.stderr


def one_error_line(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.startswith("pyafx: error:")]
    assert len(lines) == 1 and "Traceback" not in err and "MemoryError" not in err, err
    return lines[0]


# ------------------------------------------------------------------ units
def test_sizes_parse_and_print():
    assert parse_bytes("512M") == 512 * 2**20
    assert parse_bytes("4G") == parse_bytes("4GiB") == parse_bytes("4 gb") == 4 * 2**30
    assert parse_bytes(12345) == 12345
    for bad in ("", "12Q", "-1G", "0"):
        with pytest.raises(ValueError):
            parse_bytes(bad)
    assert format_bytes(11.5 * 2**30) == "11.5 GiB"


def test_default_budget_follows_the_address_space_limit():
    code, out, err = run_limited("""
        from pyafx.base.budget import Budget
        print(Budget.default().limit_bytes)""", limit=3 * 2**30)
    assert code == 0, err
    assert 0 < int(out) <= 3 * 2**30 * budget.DEFAULT_FRACTION


def test_require_names_the_need_the_budget_and_the_option():
    b = Budget.of("1G", option="--max-memory")
    b.require("small", 2**29)
    with pytest.raises(ResourceError) as e:
        b.require("decoding X", 3 * 2**30, hint="or use smaller images")
    msg = str(e.value)
    assert "decoding X needs about 3.0 GiB" in msg and "budget of 1.0 GiB" in msg
    assert "--max-memory" in msg and "\n" not in msg


# --------------------------------------------------- the estimates are honest
def test_decode_estimate_bounds_the_measured_peak(tmp_path):
    """The SimpleTextureV2 estimate is at least the real peak (resident memory of a
    1024² decode with all five images, from Linux's high-water mark reset just before
    the decode) and at most 2.5× it."""
    from PIL import Image

    n = 1024
    for size, folder in ((8, tmp_path / "small"), (n, tmp_path / "big")):
        folder.mkdir()
        Image.fromarray(np.full((size, size), 200, np.uint8)).save(folder / "d.png")
        for name in ("c", "nm", "u", "v"):
            Image.fromarray(np.full((size, size, 3), (200, 128, 90), np.uint8)).save(folder / f"{name}.png")
        (folder / "s.bt").write_text(
            'DepthImageV2 { diTexture SimpleTextureV2 { depth ImageTexture { url "d.png" } '
            'texture ImageTexture { url "c.png" } normal ImageTexture { url "nm.png" } '
            'splatU ImageTexture { url "u.png" } splatV ImageTexture { url "v.png" } } }')
    code, out, err = run_limited(f"""
        import resource, pyafx, pyafx.dibr
        # the same kinds of images at 8²: numba compiles (or loads) the kernels now, so
        # the peak measured below is the decode's, not the compiler's
        pyafx.dibr.decode(pyafx.load({str(tmp_path / 'small' / 's.bt')!r}))
        s = pyafx.load({str(tmp_path / 'big' / 's.bt')!r})
        # reset the resident high-water mark (the compiler's peak would count otherwise)
        with open('/proc/self/clear_refs', 'w') as f:
            f.write('5')
        rss0 = int(open('/proc/self/statm').read().split()[1]) * 4096
        surf = pyafx.dibr.decode(s)
        hwm = [ln for ln in open('/proc/self/status') if ln.startswith('VmHWM:')][0]
        print(len(surf), int(hwm.split()[1]) * 1024 - rss0)""")
    assert code == 0, err
    n_samples, measured = (int(v) for v in out.split())
    assert n_samples == n * n
    estimate = budget.simple_texture_bytes(n, n, 5)
    assert measured <= estimate <= 2.5 * measured, (measured, estimate)


# ------------------------------------------------------- a 12000² DIBR scene
def test_render_of_a_huge_simple_texture_is_refused_by_the_default_budget(huge_dibr, tmp_path):
    out = tmp_path / "x.png"
    code, _, err = run_limited("cli", "render", str(huge_dibr), "-o", str(out), "--size", "256x256")
    line = one_error_line(err)
    assert code == 1 and not out.exists()
    assert "12000x12000" in line and "needs about" in line and "--max-memory" in line


def test_render_with_a_low_max_memory(huge_dibr, tmp_path):
    code, _, err = run_limited("cli", "render", str(huge_dibr), "-o", str(tmp_path / "x.png"),
                               "--size", "64x64", "--max-memory", "1G")
    line = one_error_line(err)
    assert code == 1 and "budget of 1.0 GiB" in line and "--max-memory" in line


def test_api_names_max_memory(huge_dibr):
    code, out, err = run_limited(f"""
        import pyafx
        from pyafx.base.errors import ResourceError
        try:
            pyafx.render(pyafx.load({str(huge_dibr)!r}), size=(32, 32), max_memory="512M")
        except ResourceError as e:
            print(e)""")
    assert code == 0, err
    assert "needs about" in out and "max_memory=" in out and "512.0 MiB" in out


def test_dibr_points_is_refused_too(huge_dibr, tmp_path):
    code, _, err = run_limited("cli", "dibr", "points", str(huge_dibr), "-o", str(tmp_path / "p.ply"))
    assert code == 1 and "--max-memory" in one_error_line(err)


def test_validate_warns_when_the_default_budget_cannot_decode_it(huge_dibr):
    code, out, err = run_limited("cli", "validate", str(huge_dibr))
    assert code == 0 and out.strip() == "ok", (out, err)
    warn = [ln for ln in err.splitlines() if ln.startswith("warning:")]
    assert any("cannot be decoded within the memory budget" in w and "--max-memory" in w for w in warn), err


# ------------------------------------------------------- framebuffers
def test_supersampled_framebuffer_over_budget(tmp_path):
    scene = tmp_path / "box.wrl"
    scene.write_text("#VRML V2.0 utf8\nShape { geometry Box {} }\n")
    code, _, err = run_limited("cli", "render", str(scene), "-o", str(tmp_path / "b.png"),
                               "--size", "2000x2000", "--supersample", "4", "--max-memory", "256M")
    line = one_error_line(err)
    assert code == 1 and "2000x2000" in line and "--max-memory" in line and "--supersample" in line


def test_max_pixels_message_names_an_option_of_the_command(tmp_path):
    scene = tmp_path / "box.wrl"
    scene.write_text("#VRML V2.0 utf8\nShape { geometry Box {} }\n")
    code, _, err = run_limited("cli", "render", str(scene), "-o", str(tmp_path / "b.png"),
                               "--size", "9000x9000")
    line = one_error_line(err)
    assert code == 1 and "--max-pixels" in line
    from pyafx.cli.main import main
    assert any(p.name == "max_pixels" for p in main.commands["render"].params)
    assert any(p.name == "max_pixels" for p in main.commands["animate"].params)


# ------------------------------------------------------- animations
def test_animate_refuses_more_frames_than_the_limit(tmp_path):
    scene = tmp_path / "box.wrl"
    scene.write_text("#VRML V2.0 utf8\nShape { geometry Box {} }\n")
    out = tmp_path / "a.gif"
    code, _, err = run_limited("cli", "animate", str(scene), "-o", str(out), "--duration", "100000",
                               "--fps", "120", "--size", "16x16", timeout=60)
    line = one_error_line(err)
    assert code == 1 and not out.exists()
    assert "12000000 frames" in line and "10000" in line and "--max-frames" in line


def test_animation_memory_does_not_grow_with_frame_count(tmp_path):
    """Peak traced memory of a 96-frame animation is that of a 12-frame one (frames are
    written as they are rendered, not kept)."""
    code, out, err = run_limited(f"""
        import tracemalloc, pyafx
        from pyafx.pipeline.animation import animate
        s = pyafx.loads('#VRML V2.0 utf8\\nShape {{ geometry Box {{ }} }}')
        animate(s, {str(tmp_path / 'w.gif')!r}, duration_s=0.1, fps=10, size=(96, 96))   # warm up
        for n in (12, 96):
            tracemalloc.start()
            animate(s, {str(tmp_path / 'a.gif')!r}, duration_s=n / 12, fps=12, size=(96, 96))
            print(tracemalloc.get_traced_memory()[1])
            tracemalloc.stop()""", timeout=120)
    assert code == 0, err
    few, many = (int(v) for v in out.split())
    # kept frames would add 84 × 96 × 96 × 4 bytes ≈ 3 MB to the 96-frame run
    assert many < few + 96 * 96 * 4 * 10, (few, many)


def test_convert_to_points_names_its_own_option(huge_dibr, tmp_path):
    """convert decodes DIBR samples for .ply deep in a format writer: the command's
    --max-memory reaches it and the message names that option."""
    out = tmp_path / "p.ply"
    code, _, err = run_limited("cli", "convert", "--max-memory", "1G", str(huge_dibr), str(out))
    line = one_error_line(err)
    assert code == 1 and not out.exists() and "budget of 1.0 GiB (--max-memory 1G)" in line
