"""Many runs on all cores: paired seeds, a process pool, a progress bar.

Seeds come from one root through :class:`numpy.random.SeedSequence`: grid cell
``c`` and replicate ``r`` get ``SeedSequence(root).spawn(cells)[c].spawn(reps)[r]``,
so every variant compared in a cell (e.g. every walk) runs on the same seeds,
hence the same arenas, boxes and start poses, and adding a cell or a
replicate never changes the seeds of the others.

A run that raises is recorded with its error (``SweepResult.failures``) and
the sweep goes on; if the user interrupts, the runs already finished are
returned (with ``interrupted=True``), so nothing computed is lost either way.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import signal
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from swarm_abm.errors import SwarmConfigError
from swarm_abm.runner import RunConfig, RunRecord, run_one

#: Seconds between progress lines when stderr is not a terminal.
PROGRESS_EVERY = 5.0


def paired_seeds(root: int, cells: int, replicates: int) -> np.ndarray:
    """``(cells, replicates)`` model seeds derived from ``root``."""
    out = np.empty((cells, replicates), dtype=np.int64)
    for c, cell in enumerate(np.random.SeedSequence(root).spawn(cells)):
        for r, child in enumerate(cell.spawn(replicates)):
            out[c, r] = int(child.generate_state(1, dtype=np.uint32)[0])
    return out


@dataclass(frozen=True)
class Job:
    """One run of a sweep: which configuration, which seed, and its labels."""

    config: RunConfig
    seed: int
    cell: int
    replicate: int
    variant: str


@dataclass
class SweepResult:
    """What a sweep produced.

    Attributes:
        records: the finished runs, in the order of the jobs.
        failures: the runs that raised, with the error as one line of text.
        interrupted: the user stopped the sweep (Ctrl-C) before every run was done.

    """

    records: list[tuple[Job, RunRecord]]
    failures: list[tuple[Job, str]]
    interrupted: bool = False

    @property
    def complete(self) -> bool:
        """Every job ran to the end without an error."""
        return not self.failures and not self.interrupted

    def summary(self, total: int) -> str:
        """``"N of M runs finished, K failed (first error: ...)"``."""
        text = f"{len(self.records)} of {total} runs finished"
        if self.failures:
            job, error = self.failures[0]
            text += (f", {len(self.failures)} failed (first: seed {job.seed}, "
                     f"{job.variant}: {error})")  # fmt: skip
        if self.interrupted:
            text += ", interrupted"
        return text


def _ignore_interrupts() -> None:
    """Worker initialiser: Ctrl-C is the parent's to handle (it keeps the finished runs)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _run(item: tuple[int, Job]) -> tuple[int, RunRecord | None, str | None]:
    """One job: its record, or the error it raised as text (a worker must not die)."""
    position, job = item
    try:
        record, _ = run_one(job.config, job.seed)
    except Exception as err:  # noqa: BLE001 - any failure is recorded, the sweep goes on
        return position, None, f"{type(err).__name__}: {err}".splitlines()[0]
    return position, record, None


def run_jobs(
    jobs: Sequence[Job], processes: int | None = None, progress: bool = True
) -> SweepResult:
    """Run every job, in parallel on ``processes`` cores (default: all).

    The result lists records in the order of ``jobs`` whatever order they
    finished in. A run that raises anything is recorded in ``failures`` and the
    others go on; KeyboardInterrupt stops the sweep and keeps the finished runs.
    """
    processes = processes or os.cpu_count() or 1
    if processes < 1:
        raise SwarmConfigError("need at least one process", key="--jobs", value=processes,
                               allowed="a whole number >= 1")  # fmt: skip
    bar = None
    if progress and sys.stderr.isatty():
        from tqdm import tqdm

        bar = tqdm(total=len(jobs), unit="run", desc="simulating", file=sys.stderr)
    done: dict[int, RunRecord] = {}
    failed: dict[int, str] = {}
    interrupted = False
    items = list(enumerate(jobs))

    def keep(position: int, record: RunRecord | None, error: str | None) -> None:
        if record is None:
            failed[position] = error or "failed"
        else:
            done[position] = record
        if bar is not None:
            bar.update(1)
        elif progress and time.monotonic() - last[0] >= PROGRESS_EVERY:
            last[0] = time.monotonic()
            finished = len(done) + len(failed)
            print(f"swarm-abm: {finished} of {len(jobs)} runs done", file=sys.stderr, flush=True)

    last = [time.monotonic()]
    try:
        if processes == 1 or len(jobs) == 1:
            for outcome in map(_run, items):
                keep(*outcome)
        else:
            ctx = mp.get_context("spawn")
            with ctx.Pool(min(processes, len(jobs)), initializer=_ignore_interrupts) as pool:
                for outcome in pool.imap_unordered(_run, items):
                    keep(*outcome)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        if bar is not None:
            bar.close()
    records = [(jobs[i], done[i]) for i in sorted(done)]
    failures = [(jobs[i], failed[i]) for i in sorted(failed)]
    return SweepResult(records, failures, interrupted)
