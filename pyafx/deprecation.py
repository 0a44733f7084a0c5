"""Old names that keep working for one release, each with a ``DeprecationWarning``.

One helper per kind of rename, so every deprecation reads the same: a function
alias (:func:`alias`) and a keyword rename (:func:`renamed_keyword`).
"""

from __future__ import annotations

import functools
import warnings
from typing import Any, Callable

__all__ = ["alias", "renamed_keyword", "warn"]


def warn(message: str, stacklevel: int = 3) -> None:
    """Emit a ``DeprecationWarning`` pointing at the caller's caller."""
    warnings.warn(message, DeprecationWarning, stacklevel=stacklevel)


def alias(func: Callable, old_name: str) -> Callable:
    """``func`` under its old name ``old_name``, warning on each call.

    Examples
    --------
    >>> import warnings
    >>> def new(x): return x + 1
    >>> old = alias(new, "old")
    >>> with warnings.catch_warnings(record=True) as w:
    ...     warnings.simplefilter("always"); r = old(1)
    >>> r, w[0].category.__name__, str(w[0].message)
    (2, 'DeprecationWarning', 'old is deprecated; use new')
    """
    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        warn(f"{old_name} is deprecated; use {func.__name__}")
        return func(*args, **kwargs)

    wrapper.__name__ = old_name
    wrapper.__doc__ = f"Deprecated alias of :func:`{func.__module__}.{func.__name__}`."
    return wrapper


def renamed_keyword(kwargs: dict, old: str, new: str, value: Any, default: Any = None,
                    where: str = "") -> Any:
    """The value of keyword ``new``, taking a deprecated ``old`` spelling out of ``kwargs``.

    ``value`` is what the caller got for ``new`` and ``default`` that parameter's
    default. Passing both spellings is an error, and so is any other key left in
    ``kwargs`` (the ``**deprecated`` catch-all must not swallow typos).

    Examples
    --------
    >>> import warnings
    >>> kw = {"time": 2.0}
    >>> with warnings.catch_warnings(record=True) as w:
    ...     warnings.simplefilter("always"); t = renamed_keyword(kw, "time", "time_s", 0.0, 0.0, "f")
    >>> t, kw, str(w[0].message)
    (2.0, {}, 'f(time=...) is deprecated; use time_s=')
    """
    extra = sorted(k for k in kwargs if k != old)
    if extra:
        raise TypeError(f"{where or 'call'}() got an unexpected keyword argument {extra[0]!r}")
    if old not in kwargs:
        return value
    old_value = kwargs.pop(old)
    if value is not default and value != default:
        raise TypeError(f"{where or 'call'}: give {new}= or the deprecated {old}=, not both")
    warn(f"{where}({old}=...) is deprecated; use {new}=", stacklevel=4)
    return old_value
