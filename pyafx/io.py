"""Safe output: every file pyafx writes goes to a temporary file first and is renamed
into place only when complete, so a failure never leaves half a file."""

from __future__ import annotations

import os
import tempfile
from contextlib import contextmanager
from pathlib import Path


def read_bytes(path: Path | str) -> bytes:
    """A file's bytes; a missing or unreadable file is a :class:`~pyafx.base.errors.FormatError`
    naming it (not a bare OSError)."""
    from pyafx.base.errors import FormatError

    try:
        return Path(path).read_bytes()
    except FileNotFoundError:
        raise FormatError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise FormatError(f"{path}: is a folder, not a file") from None
    except OSError as e:
        raise FormatError(f"{path}: cannot read ({e.strerror})") from None


@contextmanager
def atomic_write(path: Path | str, mode: str = "w", encoding: str | None = "utf-8"):
    """Open a temporary file beside ``path``; rename it over ``path`` on success.

    Examples
    --------
    >>> import tempfile, os
    >>> p = os.path.join(tempfile.mkdtemp(), "out.txt")
    >>> with atomic_write(p) as f:
    ...     _ = f.write("hello")
    >>> open(p).read()
    'hello'
    """
    from pyafx.base.errors import OutputError

    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
    except OSError as e:
        # FileExistsError / NotADirectoryError: a file stands where a folder must be
        why = ("a file is in the way of its folder" if isinstance(e, (FileExistsError, NotADirectoryError))
               else e.strerror or str(e))
        raise OutputError(f"cannot write {path}: {why}") from None
    try:
        kwargs = {} if "b" in mode else {"encoding": encoding, "newline": "\n"}
        with os.fdopen(fd, mode, **kwargs) as f:
            yield f
        # mkstemp makes 0600 files; give the result the permissions a plain open() would.
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        try:
            os.replace(tmp, path)
        except OSError as e:    # e.g. path is a folder
            raise OutputError(f"cannot write {path}: {e.strerror or e}") from None
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
