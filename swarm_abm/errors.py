"""The one exception family for bad input, and how it is worded.

Every problem a user can cause (a malformed arena file, an unknown behaviour name,
an impossible layout, a negative count) is raised as :class:`SwarmConfigError`
with a message that names where the problem is (file, key), the value found and
what is allowed. The CLI prints the message alone and exits with status 2.
Subclasses let a caller catch one kind: :class:`UnknownNameError`,
:class:`InvalidFileError`, :class:`LayoutError`. ``SwarmConfigError`` is a
``ValueError``, so code that catches ``ValueError`` catches it too.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable


class SwarmConfigError(ValueError):
    """Bad user input: the message says where, what was found and what is allowed."""

    def __init__(
        self,
        problem: str,
        *,
        source: str | None = None,
        key: str | None = None,
        value: object = None,
        allowed: str | None = None,
    ) -> None:
        self.problem = problem
        self.source = source
        self.key = key
        self.value = value
        self.allowed = allowed
        super().__init__(self._format())

    def _format(self) -> str:
        where = ": ".join(p for p in (self.source, self.key) if p)
        text = f"{where}: {self.problem}" if where else self.problem
        if self.value is not None:
            text += f" (got {self.value!r})"
        if self.allowed:
            text += f"; allowed: {self.allowed}"
        return text


def did_you_mean(name: object, names: Iterable[str], n: int = 1) -> str:
    """``"; did you mean 'x'?"`` for the ``n`` names closest to ``name``, else ``""``.

    The hint every unknown name and key gets (difflib's close matches), to
    append to the problem of a :class:`SwarmConfigError`.
    """
    close = difflib.get_close_matches(str(name), list(names), n=n)
    return f"; did you mean {' or '.join(repr(c) for c in close)}?" if close else ""


class SwarmWarning(UserWarning):
    """Input that is valid but will not do what one would want (e.g. N > robots)."""


class UnknownNameError(SwarmConfigError):
    """A name that is not known: a behaviour, a built-in arena, a state, a scenario."""


class InvalidFileError(SwarmConfigError):
    """A file that cannot be used: unreadable, malformed, or with an invalid value."""


class LayoutError(SwarmConfigError):
    """A layout that cannot be drawn: landmarks, boxes or robots do not fit."""


__all__ = [
    "InvalidFileError",
    "LayoutError",
    "SwarmConfigError",
    "SwarmWarning",
    "UnknownNameError",
    "did_you_mean",
]
