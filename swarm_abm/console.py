"""Console notices shared by the commands (what a long start is doing)."""

from __future__ import annotations

import sys
import time

#: What a slow start says: the kernels are compiled once after an install.
COMPILING = ("compiling the simulation kernels (once after an install: about half a minute "
             "on 2 cores; they are cached on disk)")  # fmt: skip
#: What a sweep says when no run has finished after a while.
FIRST_RUNS = ("no run has finished yet: after an install, the workers first compile the "
              "simulation kernels (about half a minute on two cores; cached on disk "
              "afterwards)")  # fmt: skip


class NoticeIfSlow:
    """Print ``message`` to stderr if the block is still running after ``after`` seconds.

    The first run after an install compiles the kernels for about half a minute
    before the first tick; without a word the command would look hung. Use it
    as a context manager, or :meth:`start` it and :meth:`cancel` it.
    """

    def __init__(self, message: str, after: float = 3.0, quiet: bool = False) -> None:
        import threading

        self.quiet = quiet
        self._timer = threading.Timer(after, self._say, (message,))
        self._timer.daemon = True

    @staticmethod
    def _say(message: str) -> None:
        print(f"swarm-abm: {message}", file=sys.stderr, flush=True)

    def start(self) -> NoticeIfSlow:
        """Start the clock."""
        if not self.quiet:
            self._timer.start()
        return self

    def cancel(self) -> None:
        """The work is done (or under way): say nothing."""
        self._timer.cancel()

    def __enter__(self) -> NoticeIfSlow:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.cancel()


#: Seconds between progress lines when stderr is not a terminal (a log file, CI).
PROGRESS_EVERY = 5.0


class Progress:
    """The one progress display: a tqdm bar on a terminal; elsewhere a line every few seconds.

    The time left is shown only once it can be trusted: it is the rate of the units
    (ticks, runs) done after the first ``warm`` (for runs, the first wave, one per
    worker, which includes each worker's start and, after an install, its kernel
    compilation), measured on at least ``measured`` of them. ``notice``: said if
    nothing is done after 10 s. ``initial``: units done before (a resumed job), left
    out of the rate. Off when not ``enabled``.
    """

    def __init__(self, total: int, unit: str = "run", desc: str = "simulating",
                 enabled: bool = True, warm: int = 0, measured: int = 1,
                 notice: str | None = None, initial: int = 0) -> None:  # fmt: skip
        self.total, self.unit, self.measured = total, unit, measured
        self.warm = warm + initial
        self.done, self.failed = initial, 0
        self.warm_at = time.monotonic() if warm == 0 else None
        self.note = ""
        self.notice = NoticeIfSlow(notice or "", after=10.0, quiet=not (enabled and notice)).start()
        self.bar = None
        if enabled:
            from tqdm import tqdm

            # tqdm's own estimate would count the first wave's compilation: ours replaces it
            kind = tqdm if sys.stderr.isatty() else _lines()
            self.bar = kind(total=total, initial=initial, unit=unit, desc=desc, file=sys.stderr,
                            leave=False,
                            mininterval=0.1 if kind is tqdm else PROGRESS_EVERY,
                            bar_format="{l_bar}{bar}| {n_fmt}/{total_fmt} "
                                       "[{elapsed}{postfix}]")  # fmt: skip

    def left(self, now: float) -> float | None:
        """Seconds left, once the units after the first ``warm`` give a rate; else None."""
        if self.warm_at is None or self.done - self.warm < self.measured:
            return None
        rate = (self.done - self.warm) / max(now - self.warm_at, 1e-9)
        return (self.total - self.done) / rate

    def update(self, ok: bool = True, units: int = 1, note: str | None = None) -> None:
        """``units`` more done (``ok``: not failed); ``note``: what to show with the count."""
        self.notice.cancel()
        before, self.done = self.done, self.done + units
        self.failed += 0 if ok else units
        self.note = self.note if note is None else note
        now = time.monotonic()
        if before < self.warm <= self.done:
            # the rate starts here: units that came with the one that ended the warm-up
            # (a round of runs at once) took no time of their own after it
            self.warm_at, self.warm = now, self.done
        if self.bar is None:
            return
        left = self.left(now)
        words = [self.note] if self.note else []
        words += [f"{self.failed} failed"] if self.failed else []
        words += [f"about {duration(left)} left"] if left is not None else []
        self.bar.set_postfix_str(", ".join(words), refresh=False)
        self.bar.update(units)

    def close(self) -> None:
        """The work is over (or stopped)."""
        self.notice.cancel()
        if self.bar is not None:
            self.bar.close()


def _lines():
    from tqdm import tqdm

    class Lines(tqdm):
        """tqdm's bar as a line now and then (``mininterval``), for a log rather than a terminal."""

        def display(self, msg=None, pos=None) -> bool:
            if msg is None and 0 < self.n < self.total:  # not the first, last or closing one
                post = f", {self.postfix}" if self.postfix else ""
                print(f"swarm-abm: {self.unit} {self.n} of {self.total} "
                      f"({100 * self.n / self.total:.0f} %){post}", file=sys.stderr,
                      flush=True)  # fmt: skip
            return True

    return Lines


def duration(seconds: float) -> str:
    """``"42 s"``, ``"3 min 5 s"``, ``"2 h 10 min"``."""
    seconds = int(round(seconds))
    if seconds < 60:
        return f"{seconds} s"
    if seconds < 3600:
        return f"{seconds // 60} min {seconds % 60} s"
    return f"{seconds // 3600} h {seconds % 3600 // 60} min"
