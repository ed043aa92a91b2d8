"""Many runs on all cores: paired seeds, a process pool, a progress bar.

Seeds come from one root through :class:`numpy.random.SeedSequence`: grid cell
``c`` and replicate ``r`` get ``SeedSequence(root).spawn(cells)[c].spawn(reps)[r]``,
so every variant compared in a cell (e.g. every walk) runs on the same seeds,
hence the same arenas, boxes and start poses, and adding a cell or a
replicate never changes the seeds of the others.

If a run fails or the user interrupts, the runs already finished are
returned (with ``complete=False``) so that nothing computed is lost.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import signal
import sys
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from swarm_abm.errors import SwarmConfigError
from swarm_abm.runner import RunConfig, RunRecord, run_one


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
    """What a sweep produced; ``complete`` is False when it stopped early."""

    records: list[tuple[Job, RunRecord]]
    complete: bool
    error: str | None = None


def _ignore_interrupts() -> None:
    """Worker initialiser: Ctrl-C is the parent's to handle (it keeps the finished runs)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _run(item: tuple[int, Job]) -> tuple[int, RunRecord]:
    position, job = item
    record, _ = run_one(job.config, job.seed)
    return position, record


def run_jobs(
    jobs: Sequence[Job], processes: int | None = None, progress: bool = True
) -> SweepResult:
    """Run every job, in parallel on ``processes`` cores (default: all).

    The result lists records in the order of ``jobs`` whatever order they
    finished in. Bad input inside a run (SwarmConfigError) stops the sweep and
    is reported in ``error``; KeyboardInterrupt stops it too. Either way the
    finished runs are kept.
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
    error = None
    items = list(enumerate(jobs))
    try:
        if processes == 1 or len(jobs) == 1:
            results = map(_run, items)
            for position, record in results:
                done[position] = record
                if bar is not None:
                    bar.update(1)
        else:
            ctx = mp.get_context("spawn")
            with ctx.Pool(min(processes, len(jobs)), initializer=_ignore_interrupts) as pool:
                for position, record in pool.imap_unordered(_run, items):
                    done[position] = record
                    if bar is not None:
                        bar.update(1)
    except SwarmConfigError as err:
        error = str(err)
    except KeyboardInterrupt:
        error = "interrupted"
    finally:
        if bar is not None:
            bar.close()
    records = [(jobs[i], done[i]) for i in sorted(done)]
    return SweepResult(records, len(records) == len(jobs), error)
