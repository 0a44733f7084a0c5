"""One exception family for everything pyafx refuses.

Every error carries a *place* (``file:line:col`` for text, a node path such as
``Group.children[2]/MorphShape 'FACE'.weights`` for scene content) and the rule
that was broken, so the CLI can print one clear line.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Location:
    """A place in a source file (1-based line and column)."""

    file: str | None = None
    line: int | None = None
    col: int | None = None

    def __str__(self) -> str:
        parts = [self.file or "<string>"]
        if self.line is not None:
            parts.append(str(self.line))
            if self.col is not None:
                parts.append(str(self.col))
        return ":".join(parts)


def text_location(file: str | None, line: int, col: int, _new=object.__new__) -> Location:
    """``Location(file, line, col)`` at a third of the cost: a text reader makes one per
    node and per field, and a frozen dataclass's ``__init__`` routes each of its three
    assignments through ``object.__setattr__``. The same object, equal and hashing alike.

    Examples
    --------
    >>> text_location("a.bt", 3, 4) == Location("a.bt", 3, 4), str(text_location(None, 1, 2))
    (True, '<string>:1:2')
    """
    loc = _new(Location)
    d = loc.__dict__
    d["file"], d["line"], d["col"] = file, line, col
    return loc


class PyafxError(Exception):
    """Base class of every error pyafx raises on purpose.

    Parameters
    ----------
    message : str
        The rule that was broken, in words.
    location : Location, optional
        Where in a file the problem is.
    path : str, optional
        The node path (with DEF names) and field.
    """

    def __init__(self, message: str, location: Location | None = None, path: str | None = None):
        self.message = message
        self.location = location
        self.path = path
        super().__init__(self.__str__())

    def __str__(self) -> str:
        head = []
        if self.location is not None:
            head.append(str(self.location))
        if self.path:
            head.append(self.path)
        return (": ".join(head) + ": " if head else "") + self.message


class ParseError(PyafxError):
    """The text is not valid in its format (syntax, unknown node or field, types)."""


class ValidationError(PyafxError):
    """The scene parses but breaks a rule of the standard (docs/standard.md)."""


class ValidationErrors(PyafxError):
    """Several validation problems at once; ``.errors`` lists them."""

    def __init__(self, errors: list[ValidationError]):
        self.errors = list(errors)
        first = str(self.errors[0]) if self.errors else "no errors"
        more = f" (and {len(self.errors) - 1} more)" if len(self.errors) > 1 else ""
        super().__init__(first + more)

    def __str__(self) -> str:  # pragma: no cover - trivial
        return self.message


class ResourceError(PyafxError):
    """A file claims more memory or pixels than the configured limit allows."""


class AccessError(PyafxError):
    """A scene tried to read a file outside its directory tree, or the network."""


class FormatError(PyafxError):
    """A binary or foreign file (image, glTF, PLY, video) is malformed."""


class OutputError(PyafxError):
    """A result cannot be written: its folder cannot be made, a file is in the way, no permission."""


class RenderError(PyafxError):
    """A render request cannot be honoured (size limit, bad camera, ...)."""


class BudgetError(ResourceError):
    """Work would need more memory than the budget allows (:mod:`pyafx.base.budget`); raised
    before anything is allocated, never turned into a warning."""
