"""Console notices shared by the commands (what a long start is doing)."""

from __future__ import annotations

import sys

#: What a slow start says: the kernels are compiled once after an install.
COMPILING = ("compiling the simulation kernels (once after an install: up to about a minute "
             "on 2 cores; they are cached on disk)")  # fmt: skip
#: What a sweep says when no run has finished after a while.
FIRST_RUNS = ("no run has finished yet: after an install, each worker first spends about a "
              "minute compiling the simulation kernels (cached on disk afterwards)")  # fmt: skip


class NoticeIfSlow:
    """Print ``message`` to stderr if the block is still running after ``after`` seconds.

    The first run after an install compiles the kernels for about a minute
    before the first tick; without a word the command would look hung. Use it
    as a context manager, or :meth:`start` it and :meth:`cancel` it.
    """

    def __init__(self, message: str, after: float = 3.0, quiet: bool = False) -> None:
        import threading

        self._timer = None if quiet else threading.Timer(after, self._say, (message,))
        if self._timer is not None:
            self._timer.daemon = True

    @staticmethod
    def _say(message: str) -> None:
        print(f"swarm-abm: {message}", file=sys.stderr, flush=True)

    def start(self) -> NoticeIfSlow:
        """Start the clock."""
        if self._timer is not None:
            self._timer.start()
        return self

    def cancel(self) -> None:
        """The work is done (or under way): say nothing."""
        if self._timer is not None:
            self._timer.cancel()

    def __enter__(self) -> NoticeIfSlow:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.cancel()
