"""The one exception family for bad input, and how it is worded.

Every problem a user can cause (a malformed arena file, an unknown behaviour name,
an impossible layout, a negative count) is raised as :class:`SwarmConfigError` (a
``ValueError``) with a message that names where the problem is (file, key), the
value found and what is allowed; the CLI prints it alone and exits with status 2.
A file with several mistakes raises them together (:class:`Problems`), one line
each. A subclass per kind (:class:`UnknownNameError`, ...) lets a caller catch one.
"""

from __future__ import annotations

import difflib
import os
import sys
import warnings
from collections.abc import Iterable, Iterator, Sequence
from contextlib import contextmanager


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
        if type(value).__module__ == "numpy" and getattr(value, "ndim", None) == 0:
            value = value.item()  # -30 in the message, not np.int64(-30)
        self.problem = problem
        self.source = source
        self.key = key
        self.value = value
        self.allowed = allowed
        #: every mistake this error stands for, one line each (itself unless raised together)
        self.problems: tuple[SwarmConfigError, ...] = (self,)
        where = ": ".join(p for p in (source, key) if p)
        text = f"{where}: {problem}" if where else problem
        if value is not None:
            text += f" (got {value!r})"
        if allowed:
            text += f"; allowed: {allowed}"
        super().__init__(text)


def together(errors: Sequence[SwarmConfigError]) -> SwarmConfigError:
    """One error to raise for several: the first's kind and fields, every one's line.

    ``str()`` of it is one line per mistake; ``problems`` holds the mistakes.
    """
    problems = tuple(p for e in errors for p in e.problems)
    first = problems[0]
    if len(problems) == 1:
        return first
    out = type(first)(first.problem, source=first.source, key=first.key, value=first.value,
                      allowed=first.allowed)  # fmt: skip
    out.problems = problems
    out.args = ("\n".join(str(p) for p in problems),)
    return out


class Problems:
    """The mistakes found while checking one input, so all are reported at once.

    Each check runs in ``with problems.check():`` (a :class:`SwarmConfigError`
    it raises is kept and the checking goes on) or hands its error to
    :meth:`add`. :meth:`raise_any` then raises them :func:`together`.
    """

    def __init__(self) -> None:
        self.found: list[SwarmConfigError] = []

    def add(self, error: SwarmConfigError) -> None:
        """Keep a mistake found without raising it."""
        self.found.append(error)

    @contextmanager
    def check(self) -> Iterator[None]:
        """Run the block; keep the error it raises instead of stopping."""
        try:
            yield
        except SwarmConfigError as err:
            self.found.append(err)

    def raise_any(self) -> None:
        """Raise every mistake kept, as one error; nothing if there is none."""
        if self.found:
            raise together(self.found)


def did_you_mean(name: object, names: Iterable[str], n: int = 1) -> str:
    """``"; did you mean 'x'?"`` for the ``n`` names closest to ``name``, else ``""``.

    The hint every unknown name and key gets (difflib's close matches), to
    append to the problem of a :class:`SwarmConfigError`.
    """
    close = difflib.get_close_matches(str(name), list(names), n=n)
    return f"; did you mean {' or '.join(repr(c) for c in close)}?" if close else ""


class SwarmWarning(UserWarning):
    """Input that is valid but will not do what one would want (e.g. N > robots)."""


def warn(message: str, category: type[Warning] = SwarmWarning) -> None:
    """Warn at the caller's line: the first frame outside swarm-abm (a script, a notebook cell).

    Python shows a warning with the line of the frame it is attributed to: one inside
    the package would show the package's source line, not the user's.
    """
    ours = [os.path.dirname(os.path.abspath(__file__))]  # and Mesa's, which calls the model
    if (mesa := sys.modules.get("mesa")) is not None and getattr(mesa, "__file__", None):
        ours.append(os.path.dirname(os.path.abspath(mesa.__file__)))
    frame, level = sys._getframe(1), 2  # stacklevel 2: warn's caller
    while frame is not None and os.path.abspath(frame.f_code.co_filename).startswith(tuple(ours)):
        frame, level = frame.f_back, level + 1
    warnings.warn(message, category, stacklevel=level)


class UnknownNameError(SwarmConfigError):
    """A name that is not known: a behaviour, a built-in arena, a state, a scenario."""


class InvalidFileError(SwarmConfigError):
    """A file that cannot be used: unreadable, malformed, or with an invalid value."""


class BehaviourError(SwarmConfigError):
    """A behaviour (a plugin's, a notebook's) returned what the model cannot use."""


class LayoutError(SwarmConfigError):
    """A layout that cannot be drawn: landmarks, boxes or robots do not fit."""


__all__ = [
    "BehaviourError",
    "InvalidFileError",
    "LayoutError",
    "Problems",
    "SwarmConfigError",
    "SwarmWarning",
    "UnknownNameError",
    "did_you_mean",
    "together",
]
