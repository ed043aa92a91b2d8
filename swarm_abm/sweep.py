"""Many runs on all cores: paired seeds, a process pool, a progress bar.

Seeds come from one root through :class:`numpy.random.SeedSequence`: grid cell
``c`` and replicate ``r`` get ``SeedSequence(root).spawn(cells)[c].spawn(reps)[r]``,
so every variant compared in a cell (e.g. every walk) runs on the same seeds,
hence the same arenas, boxes and start poses, and adding a cell or a
replicate never changes the seeds of the others.

A run that raises is recorded with its error (``SweepResult.failures``) and the sweep
goes on; Ctrl-C returns the runs already finished (``interrupted=True``), so nothing
computed is lost either way. :class:`Workers` runs jobs in this process, on local worker
processes or on a Dask cluster, the same function on each job, so a run's result does
not depend on where it ran; :func:`run_jobs` runs a list of jobs there; :func:`run_sweep`
writes each outcome to a :class:`~swarm_abm.store.ResultsStore` as it arrives and skips
the runs finished there already; :func:`sweep_store` picks the store of an experiment's
grid (and refuses one that holds another grid).
"""

from __future__ import annotations

import ast
import math
import multiprocessing as mp
import os
import signal
import sys
import threading
import uuid
import warnings
from collections import Counter
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import pandas as pd

from swarm_abm import __version__, registry
from swarm_abm.console import FIRST_RUNS, Progress
from swarm_abm.errors import SwarmConfigError, SwarmWarning
from swarm_abm.model import InterruptsHeld
from swarm_abm.parameters import resolve
from swarm_abm.runner import RunConfig, RunRecord, run_one
from swarm_abm.store import ResultsStore, grid_difference, grid_hash, run_key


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


def make_jobs(cells: Sequence[Mapping[str, RunConfig]], replicates: int | Sequence[int],
              root: int) -> list[Job]:  # fmt: skip
    """Every run of a grid, each configuration resolved (:func:`~swarm_abm.parameters.resolve`).

    ``cells[c]`` maps each variant of cell ``c`` (e.g. a walk) to its configuration;
    replicate ``r`` of every variant of cell ``c`` runs on ``paired_seeds(root, ...)[c, r]``,
    so the variants of a cell are paired. ``replicates``: runs per cell (or one count
    per cell).
    """
    counts = [replicates] * len(cells) if isinstance(replicates, int) else list(replicates)
    seeds = paired_seeds(root, len(cells), max(counts, default=0))
    jobs = []
    for c, (variants, count) in enumerate(zip(cells, counts, strict=True)):
        configs = {variant: resolve(config) for variant, config in variants.items()}
        for r in range(count):
            jobs.extend(Job(cfg, int(seeds[c, r]), c, r, v) for v, cfg in configs.items())
    return jobs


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
        """What failed first, then what finished: :meth:`SweepOutcome.summary`'s words."""
        runs_by = Counter(job.variant for job, _ in [*self.records, *self.failures])
        outcome = SweepOutcome(total, 0, len(self.records), interrupted=self.interrupted,
                               runs_by=dict(runs_by), resumable=False)  # fmt: skip
        for job, error in self.failures:
            outcome.count_failure(job, error)
        return outcome.summary()


#: Runs after the first wave, at the fewest (and one per worker), that a time estimate
#: is measured on: fewer are one or two runs' luck.
ESTIMATE_AFTER = 3

#: The error that receiving the calling process's behaviour registrations raised in
#: this worker (each job of this worker then fails with it).
_worker_setup_error: str | None = None


def _start_worker(shipment: bytes, started) -> None:
    """Worker initialiser: ignore Ctrl-C, register the calling process's behaviours.

    Ctrl-C is the parent's to handle (it keeps the finished runs). It must not raise:
    a pool whose initialiser fails runs nothing and the error would not reach the
    user, so a failure is kept and each job reports it. ``started`` counts the workers
    that got this far (past importing the main script), so that a pool that breaks
    can say whether its workers died starting or running.
    """
    global _worker_setup_error
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # what a configuration warns of, run_jobs's check_layouts said once in the calling process
    warnings.simplefilter("ignore", SwarmWarning)
    with started.get_lock():
        started.value += 1
    try:
        registry.REGISTRY.receive(shipment)
    except Exception as err:  # noqa: BLE001 - reported by every job of this worker
        _worker_setup_error = ("could not register the calling process's behaviours in a "
                               f"worker process: {type(err).__name__}: {err}")  # fmt: skip


def unguarded_main_call() -> str | None:
    """``"FILE, line L"`` when the main script calls this outside ``if __name__ == "__main__":``.

    Worker processes are started by ``spawn`` (every platform has it, and it is safe
    in processes with threads, as notebooks are), which imports the main script
    again in each worker: a call at the script's top level would then start workers
    of its own, without end. None for notebooks, ``python -c`` and the REPL (no
    script to import again), and for guarded calls.
    """
    main = sys.modules.get("__main__")
    path = getattr(main, "__file__", None)
    if main is None or not path or not os.path.isfile(path):
        return None
    frame = sys._getframe(1)
    while frame is not None and not (frame.f_code.co_name == "<module>"
                                     and frame.f_globals is vars(main)):  # fmt: skip
        frame = frame.f_back
    if frame is None:  # called from a function after the script's top level ran
        return None
    line = frame.f_lineno
    try:
        with open(path, encoding="utf-8") as f:
            tree = ast.parse(f.read(), path)
    except (OSError, SyntaxError, ValueError):
        return None
    guards = ("__name__ == '__main__'", "'__main__' == __name__")  # either way round
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and ast.unparse(node.test) in guards:
            if node.body[0].lineno <= line <= (node.body[-1].end_lineno or line):
                return None
    return f"{path}, line {line}"


def check_can_start_workers() -> None:
    """Refuse, with what to do, where starting worker processes could never work.

    Raises:
        SwarmConfigError: the main script calls a sweep at its top level (see
            :func:`unguarded_main_call`), or this is a worker still importing it.

    """
    starting = getattr(mp.current_process(), "_inheriting", False)  # a spawned worker
    where = "the main script" if starting else unguarded_main_call()
    if where is not None:
        raise SwarmConfigError(
            f"{where} starts worker processes at the script's top level; each worker imports "
            "the script again and would start workers of its own", key="main guard",
            allowed='put the call under  if __name__ == "__main__":  or run in one process '
            "(jobs=1, --jobs 1)",
        )  # fmt: skip


@contextmanager
def _spawning():
    """While worker processes may start: SIGINT ignored, and a main script that is no file hidden.

    SIGINT goes to the whole process group: a worker still importing would die with a
    traceback. A signal ignored at spawn stays ignored in the child from its first
    instruction, so this process ignores it while the workers start, then takes it back
    (in the main thread; elsewhere signals are not ours). A script read from standard
    input (``python - < script.py``) has the ``__file__`` ``<stdin>``, which spawn would
    run again in each worker and not find: its behaviours reach the workers by value
    (:func:`_start_worker`), so they start without it, as for ``python -c``.
    """
    main = sys.modules.get("__main__")
    path = getattr(main, "__file__", None)
    hidden = path is not None and not os.path.isfile(path)
    if hidden:
        del main.__file__
    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        if previous is not None:
            signal.signal(signal.SIGINT, previous)
        if hidden:
            main.__file__ = path


def _stop(executor) -> None:
    """Stop at once: cancel what has not started and end the workers (Ctrl-C, a dead worker)."""
    for process in list(getattr(executor, "_processes", {}).values()):
        process.terminate()
    executor.shutdown(wait=False, cancel_futures=True)


def _run(item: tuple[int, Job]) -> tuple[int, RunRecord | None, str | None]:
    """One job: its record, or the error it raised as text (a worker must not die)."""
    position, job = item
    if _worker_setup_error is not None:
        return position, None, _worker_setup_error
    try:
        record, _ = run_one(job.config, job.seed)
    except Exception as err:  # noqa: BLE001 - any failure is recorded, the sweep goes on
        return position, None, f"{type(err).__name__}: {err}".splitlines()[0]
    return position, record, None


def run_progress(total: int, enabled: bool, workers: int = 1) -> Progress:
    """The progress display of ``total`` runs on ``workers``: no time left before it is trusted.

    The first wave (one run per worker: each worker's start and, after an install, its
    kernel compilation) is left out of the rate, and the rate is measured on at least
    :data:`ESTIMATE_AFTER` runs and one per worker.
    """
    return Progress(total, "run", enabled=enabled, warm=max(1, workers),
                    measured=max(ESTIMATE_AFTER, workers), notice=FIRST_RUNS)  # fmt: skip


#: Called with each job's outcome as it arrives: the job, its record or None, the error.
OnResult = Callable[[Job, "RunRecord | None", "str | None"], None]

#: Tries of a Dask task whose worker died (the runs of a batch that raise are not retried:
#: they are recorded).
DASK_RETRIES = 3


class Workers:
    """Where runs execute: this process, spawned local worker processes, or a Dask cluster.

    One object serves any number of rounds (``swarm-abm tune`` runs hundreds on one
    pool); the pool starts at the first round, and every round runs there (a round of
    one run too: this process never compiles the kernels beside its workers). Each
    round's outcomes ``(position, record or None, error)`` come as they finish. A local
    worker that dies (killed, out of memory) fails the runs of the round not yet done,
    with its exit code and whether the workers died starting (importing the main script)
    or running, and the next round gets a new pool; a Dask task whose worker dies is
    retried (:data:`DASK_RETRIES`), then its runs fail.

    Args:
        processes: local worker processes (default: all cores).
        scheduler: a Dask scheduler address or ``distributed.Client``: run there instead.
        batch: runs per Dask task (default: about four tasks per worker thread, at
            most 16 runs).

    Raises:
        SwarmConfigError: ``processes`` < 1; the scheduler cannot be reached; several
            processes asked for by a script's top level (see :func:`check_can_start_workers`,
            at the first round).

    """

    def __init__(self, processes: int | None = None, scheduler=None,
                 batch: int | None = None) -> None:  # fmt: skip
        self.client, self.own_client, self.batch = None, False, batch
        self.executor = self.started = None
        self.futures: list = []
        if scheduler is not None:
            self.client, self.own_client = _dask_client(scheduler)
            self.count = max(1, sum(self.client.nthreads().values()))
            return
        self.count = processes or os.cpu_count() or 1  # None or 0: all cores, as before
        if isinstance(self.count, bool) or not isinstance(self.count, int) or self.count < 1:
            raise SwarmConfigError("need at least one process", key="--jobs", value=processes,
                                   allowed="a whole number >= 1")  # fmt: skip

    def outcomes(self, items: Sequence[tuple[int, Job]]):
        """Run the ``(position, job)`` items; yield each outcome as it finishes."""
        if self.client is not None:
            yield from self._on_dask(items)
        elif self.count == 1:
            yield from map(_run, items)
        else:
            yield from self._on_pool(items)

    def _on_pool(self, items):
        if self.executor is None:  # spawned workers, given this process's behaviours
            check_can_start_workers()
            context = mp.get_context("spawn")
            self.started = context.Value("i", 0)
            self.executor = ProcessPoolExecutor(self.count, mp_context=context,
                                                initializer=_start_worker,
                                                initargs=(registry.REGISTRY.shipment(),
                                                          self.started))  # fmt: skip
        with _spawning():  # workers start at a submit
            futures = {self.executor.submit(_run, item): item[0] for item in items}
        left = set(futures.values())
        try:
            for future in as_completed(futures):
                outcome = future.result()
                left.discard(outcome[0])
                yield outcome
        except BrokenProcessPool:
            why = self._died()
            yield from ((position, None, why) for position in sorted(left))

    def _died(self) -> str:
        """Why the pool broke (a worker process ended abruptly); the next round gets a new one.

        A worker that died before its initialiser ran died importing the main script
        again (spawn does that); one that died later died in a run.
        """
        # The pool's own thread ends the other workers and reaps them all. Waiting on the
        # processes here too would race it for each exit status (the loser reads none).
        manager = getattr(self.executor, "_executor_manager_thread", None)
        if manager is not None:
            manager.join(timeout=10.0)
        processes = list((getattr(self.executor, "_processes", None) or {}).values())
        codes = sorted({p.exitcode for p in processes
                        if p.exitcode not in (None, 0, -signal.SIGTERM)})  # fmt: skip
        code = f" (exit code {', '.join(map(str, codes))})" if codes else ""
        started = self.started.value
        _stop(self.executor)
        self.executor = None
        main = getattr(sys.modules.get("__main__"), "__file__", None)
        if not started:
            return (f"the worker processes stopped while starting{code}: each imports the "
                    f"main script {main or ''} again, so its top level must not fail or "
                    'start runs; put that code under  if __name__ == "__main__":  or run '
                    "with jobs=1")  # fmt: skip
        return (f"a worker process ended abruptly{code} (killed, or out of memory?); the "
                "runs not finished are recorded as failed, and a sweep into a store reruns "
                "them")  # fmt: skip

    def _on_dask(self, items):
        from distributed import as_completed

        shipment, self.futures = registry.REGISTRY.shipment(), []
        size = self.batch or max(1, min(16, math.ceil(len(items) / (4 * self.count))))
        chunks, token = {}, uuid.uuid4().hex[:8]
        for start in range(0, len(items), size):
            chunk = items[start : start + size]
            future = self.client.submit(_run_batch, chunk, shipment, pure=False,
                                        retries=DASK_RETRIES,
                                        key=f"swarm-abm-{token}-{start}")  # fmt: skip
            chunks[future.key] = chunk
            self.futures.append(future)
        for future in as_completed(self.futures):
            try:
                outcomes = future.result()
            except Exception as err:  # noqa: BLE001 - a lost batch is recorded, the rest go on
                text = f"task failed on the cluster: {type(err).__name__}: {err}"
                outcomes = [(i, None, text.splitlines()[0]) for i, _ in chunks[future.key]]
            yield from outcomes
        self.futures = []

    def close(self, abort: bool = False) -> None:
        """End the pool (at once on ``abort``: what has not started is cancelled)."""
        if self.executor is not None:
            if abort:
                _stop(self.executor)
            else:
                self.executor.shutdown(wait=True)
            self.executor = None
        if self.client is not None:
            if abort and self.futures:
                self.client.cancel(self.futures)
            if self.own_client:
                self.client.close()
            self.client = None


def run_jobs(
    jobs: Sequence[Job],
    processes: int | None = None,
    progress: bool = True,
    on_result: OnResult | None = None,
    *,
    scheduler=None,
    batch: int | None = None,
) -> SweepResult:
    """Run every job, in parallel on ``processes`` cores (default: all) or a Dask cluster.

    The result lists records in the order of ``jobs`` whatever order they finished in.
    A run that raises anything is recorded in ``failures`` and the others go on, and so
    are the runs a dead worker process leaves (see :class:`Workers`). Ctrl-C stops the
    runs and raises :class:`SweepInterrupted`, whose ``partial`` has the finished runs.

    Args:
        jobs: the runs.
        processes: local worker processes (default: all cores, at most one per job).
        progress: show progress.
        on_result: sees each outcome as soon as it arrives (a store writes it).
        scheduler: a Dask scheduler address (``tcp://host:8786``) or a
            ``distributed.Client``: run there instead.
        batch: runs per Dask task (default: about four tasks per worker thread, at
            most 16 runs).

    Raises:
        SwarmConfigError: a configuration cannot be built (:func:`check_layouts`), before
            anything runs; see also :class:`Workers`.
        SweepInterrupted: Ctrl-C.

    """
    check_layouts(jobs)  # here, warnings on a configuration too: the workers do not repeat them
    workers = Workers(processes, scheduler, batch)
    if scheduler is None:
        workers.count = max(1, min(workers.count, len(jobs)))
    done: dict[int, RunRecord] = {}
    failed: dict[int, str] = {}
    bar = run_progress(len(jobs), progress, workers.count)
    interrupted = False
    try:
        for position, record, error in workers.outcomes(list(enumerate(jobs))):
            if position in done or position in failed:
                continue  # a batch that ran twice (a worker lost after it finished): once is enough
            if record is None:
                failed[position] = error or "failed"
            else:
                done[position] = record
            if on_result is not None:
                on_result(jobs[position], record, failed.get(position))
            bar.update(record is not None)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        workers.close(abort=interrupted)
        bar.close()
    records = [(jobs[i], done[i]) for i in sorted(done)]
    result = SweepResult(records, [(jobs[i], failed[i]) for i in sorted(failed)], interrupted)
    if interrupted:
        raise SweepInterrupted(result, result.summary(len(jobs)))
    return result


#: The shipments this process has registered already (a Dask worker runs many batches).
_received: set[int] = set()


def _run_batch(items: list[tuple[int, Job]], shipment: bytes = b"") -> list[tuple]:
    """Several jobs in one task (a Dask task costs far more than a run of the same size).

    ``shipment``: the calling process's behaviour registrations, received once per worker.
    """
    if shipment and hash(shipment) not in _received:
        registry.REGISTRY.receive(shipment)
        _received.add(hash(shipment))
    return [_run(item) for item in items]


def _dask_client(scheduler):
    try:
        from distributed import Client
    except ImportError:
        raise SwarmConfigError(
            "running on a Dask cluster needs dask.distributed, not installed here",
            key="--scheduler", value=str(scheduler),
            allowed='install it with: pip install "swarm-abm[dask]"',
        ) from None  # fmt: skip
    if isinstance(scheduler, Client):
        return scheduler, False
    try:
        return Client(scheduler, timeout="20s"), True
    except (OSError, TimeoutError, ValueError) as err:
        raise SwarmConfigError(f"cannot reach the Dask scheduler ({err})".splitlines()[0],
                               key="--scheduler", value=str(scheduler),
                               allowed="the address a scheduler prints, e.g. "
                                       "tcp://10.0.0.5:8786") from None  # fmt: skip


# ---------------------------------------------------------------- sweeps into a store


@dataclass
class SweepOutcome:
    """What a sweep into a results store did.

    Attributes:
        total: runs of the sweep.
        skipped: runs already finished in the store (not run again).
        succeeded: runs that finished now.
        failed: runs that raised now (recorded in the store with their error).
        interrupted: the user stopped the sweep; the finished runs are in the store.
        first_error: the first failure, as ``"seed S, VARIANT: error"``.
        runs_by: runs started now, per variant (e.g. per walk).
        failed_by: runs that failed now, per variant.
        resumable: the runs are in a store, so the same command resumes.

    """

    total: int
    skipped: int
    succeeded: int = 0
    failed: int = 0
    interrupted: bool = False
    first_error: str | None = None
    runs_by: dict[str, int] = field(default_factory=dict)
    failed_by: dict[str, int] = field(default_factory=dict)
    resumable: bool = True

    def count_failure(self, job: Job, error: str) -> None:
        """Count one run of ``job`` that raised ``error``."""
        self.failed += 1
        self.failed_by[job.variant] = self.failed_by.get(job.variant, 0) + 1
        self.first_error = self.first_error or f"seed {job.seed}, {job.variant}: {error}"

    def summary(self) -> str:
        """What failed first, with which variants' runs; then what succeeded and was there."""
        parts = []
        if self.failed:
            which = ", ".join(f"{variant}: {n} of {self.runs_by.get(variant, n)}"
                              for variant, n in self.failed_by.items())  # fmt: skip
            runs = "run" if self.failed == 1 else "runs"
            parts.append(f"{self.failed} {runs} FAILED ({which}); first failure: "
                         f"{self.first_error}")  # fmt: skip
        text = f"{self.succeeded} succeeded, {self.failed} failed"
        if self.skipped:
            text += f" ({self.skipped} of {self.total} runs were already in the store)"
        parts.append(text)
        if self.interrupted:
            left = self.total - self.skipped - self.succeeded - self.failed
            again = ": the same command resumes" if self.resumable else ""
            parts.append(f"interrupted with {left} runs left{again}")
        return "; ".join(parts)

    def __str__(self) -> str:
        return self.summary()


class RunsFailedError(RuntimeError):
    """Runs of a sweep raised: the message names the variants and the first error.

    Attributes:
        outcome: the :class:`SweepOutcome`.
        partial: what the runs that finished give (e.g. a
            :class:`~swarm_abm.comparison.Comparison` of them), or None.

    """

    def __init__(self, outcome: SweepOutcome, partial=None, where: str = "") -> None:
        self.outcome = outcome
        self.partial = partial
        super().__init__(outcome.summary() + where)


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C stopped runs; raised once the finished ones are kept, so a script's loop stops too.

    :func:`run_jobs`, :func:`run_sweep`, :func:`~swarm_abm.comparison.compare`,
    :func:`~swarm_abm.validation.validate` and :func:`~swarm_abm.tune.tune` raise it
    (a KeyboardInterrupt: code that catches that still does). The runs they wrote to a
    store are there, and the same call resumes.

    Attributes:
        partial: what the call would have returned for the runs that finished (its
            ``interrupted`` is set).

    """

    def __init__(self, partial, message: str) -> None:
        self.partial = partial
        super().__init__(message)


def stored_row(job: Job, record: RunRecord | None, error: str | None,
               root_seed: int | None = None) -> dict:  # fmt: skip
    """The store's row of one run, with the sweep's labels and the run key.

    A run that failed has its configuration, seed, version and error, no metrics.
    """
    if record is not None:
        row = record.row()
    else:
        row = dict(job.config.row(), seed=job.seed, version=__version__)
    row.update(variant=job.variant, cell=job.cell, replicate=job.replicate,
               root_seed=root_seed, run_key=run_key(job.config, job.seed),
               error=error)  # fmt: skip
    return row


def pending_jobs(jobs: Sequence[Job], store, force: bool = False) -> list[Job]:
    """The jobs whose run is not finished in ``store`` (all with ``force``), each run once."""
    finished = set() if force else store.finished()
    first: dict[str, Job] = {}  # run key -> the first job of that run
    for job in jobs:
        first.setdefault(run_key(job.config, job.seed), job)
    return [job for key, job in first.items() if key not in finished]


def _opened(path) -> ResultsStore | None:
    """The store at ``path`` as it is (None: no folder yet); raises if ``path`` is a file."""
    return ResultsStore(path, clean=False) if Path(path).exists() else None


def _foreign(store: ResultsStore) -> bool:
    """A folder of other files and no part file (hidden names and _quarantine/ are nobody's)."""
    return not store.parts() and any(not p.name.startswith((".", "_"))
                                     for p in store.path.iterdir())  # fmt: skip


def check_compare_store(path) -> None:
    """Refuse a ``--store`` for a comparison that is a sweep's store or a folder of other files.

    A sweep's store keeps its grid's runs (its manifest): a comparison's would join its
    tables (``swarm-abm report``) unseen.

    Raises:
        SwarmConfigError: naming the folder and what it holds.

    """
    store = _opened(path)
    if store is None:
        return
    held = ("the store of a sweep (its manifest names the grid whose runs it keeps)"
            if store.manifest() is not None else "other files, no results store"
            if _foreign(store) else None)  # fmt: skip
    if held is not None:
        raise SwarmConfigError(f"the folder holds {held}", key="--store", value=str(path),
                               allowed="a new folder, or a comparison's store (by default "
                               "OUT_DIR/runs)")  # fmt: skip


def _holds(path, experiment) -> tuple[str, str | None]:
    """What the folder at ``path`` holds for a sweep of ``experiment``, and how it differs.

    ``"new"`` (nothing yet), ``"same"`` (this grid's manifest), ``"legacy"`` (no manifest,
    and every run in it is one of this grid's), or ``"other"`` with the difference.
    """
    store = _opened(path)
    if store is None:
        return "new", None
    manifest = store.manifest()
    if manifest is not None:
        difference = grid_difference(manifest, experiment.manifest())
        return ("same", None) if difference is None else ("other", difference)
    if _foreign(store):
        return "other", "other files, no results store"
    if not store.parts():
        return "new", None
    with warnings.catch_warnings(action="ignore", category=SwarmWarning):  # the sweep's warns
        stored = store.read(["replicate"])
    if stored.empty:
        return "legacy", None
    replicates = stored["replicate"].max() if "replicate" in stored.columns else None
    seeds = max(experiment.seeds, int(replicates) + 1 if pd.notna(replicates) else 0)
    keys = {run_key(j.config, j.seed) for j in replace(experiment, seeds=seeds).jobs()}
    if set(stored["run_key"]) <= keys:
        return "legacy", None
    return "other", "runs of another grid, stored before stores recorded their grid"


def sweep_store(experiment, store=None, *, adhoc: bool = False, root="results"):
    """The results store a sweep of ``experiment`` writes to, and one line saying which and why.

    Args:
        experiment: the :class:`~swarm_abm.experiment.Experiment` to run.
        store: the folder the user asked for (``--store``), or None to choose one.
        adhoc: the grid is not its experiment file's (flags changed it).
        root: where chosen stores go.

    A store remembers the grid that wrote it (its manifest, :data:`swarm_abm.store.MANIFEST`).
    A folder asked for must be new, hold this grid (more seeds extend it), or be a store
    without a manifest whose runs are all this grid's (adopted). Chosen: ``root/NAME``
    for the experiment's own grid, ``root/NAME-HASH`` for another (``HASH`` names the
    grid), so a sweep of another grid never piles into a store. The manifest is written
    (seeds: the most asked for) before any run.

    Raises:
        SwarmConfigError: if ``store`` holds another grid's runs or other files.

    """
    wanted = experiment.manifest()
    hashed = Path(root) / f"{experiment.name}-{grid_hash(wanted)}"
    why = {"new": "a new store", "same": "resuming the store of this grid",
           "legacy": "adopting a store written before stores recorded their grid (every run "
                     "in it is this grid's)"}  # fmt: skip
    own = Path(root) / experiment.name
    path = Path(store) if store is not None else hashed if adhoc else own
    state, difference = _holds(path, experiment)
    note = ""
    if store is None and adhoc:
        note = f" (the flags change {experiment.name}'s grid, so not {own})"
    elif store is None and state == "other":  # the study's own store holds another grid
        note = f" ({own} holds {difference})"
        path = hashed
        state, difference = _holds(path, experiment)
    if state == "other":
        allowed = ("give a --store folder for this sweep" if store is None else
                   f"a store of this sweep's grid (more --seeds extend it), a new folder, or "
                   f"no --store (this grid's store is then {hashed})")  # fmt: skip
        raise SwarmConfigError(f"the folder holds {difference}", key="--store", value=str(path),
                               allowed=allowed)  # fmt: skip
    opened = ResultsStore(path)
    old = opened.manifest()
    seeds = max(experiment.seeds, old.get("seeds", 0) if old else 0)
    opened.write_manifest({**wanted, "seeds": seeds})
    return opened, f"store {path}: {why[state]}{note}"


def check_layouts(jobs: Sequence[Job]) -> None:
    """Refuse, before any run, a grid with a configuration that cannot be built or placed.

    One job of each variant of each cell is built (seed 0): a validation's seeds of a
    cell differ only in where ARGoS's placement put the bodies.

    Raises:
        SwarmConfigError: the first configuration that does not build (e.g. more robots
            than its arena's layout places), naming it.

    """
    for job in {(job.cell, job.variant): job for job in jobs}.values():
        job.config.build(0)


def run_sweep(
    jobs: Sequence[Job],
    store,
    *,
    root_seed: int | None = None,
    force: bool = False,
    processes: int | None = None,
    scheduler=None,
    batch: int | None = None,
    progress: bool = True,
) -> SweepOutcome:
    """Run the jobs not yet finished in ``store``, writing each run as it finishes.

    Args:
        jobs: the runs of the sweep.
        store: a :class:`swarm_abm.store.ResultsStore` (or a folder path).
        root_seed: recorded with every row.
        force: run every job again, finished or not (the new rows supersede the old).
        processes: local worker processes (default: all cores).
        scheduler: a Dask scheduler address or ``distributed.Client``: run there instead.
        batch: runs per Dask task.
        progress: show progress.

    A run that raises is stored with its error and the sweep goes on (a later sweep
    retries it). The store is compacted at the end.

    Raises:
        SwarmConfigError: a configuration cannot be built (:func:`check_layouts`), before
            anything runs.
        SweepInterrupted: Ctrl-C, once every finished run is in the store; its
            ``partial`` is the outcome.

    """
    if not isinstance(store, ResultsStore):
        store = ResultsStore(store)
    unique = {(j.config, j.seed) for j in jobs}
    todo = pending_jobs(jobs, store, force)
    runs_by = dict(Counter(job.variant for job in todo))
    outcome = SweepOutcome(total=len(unique), skipped=len(unique) - len(todo), runs_by=runs_by)

    def write(job: Job, record: RunRecord | None, error: str | None) -> None:
        with InterruptsHeld() as held:  # stored and counted, or neither
            store.append(stored_row(job, record, error, root_seed))
            if record is None:
                outcome.count_failure(job, error)
            else:
                outcome.succeeded += 1
        if held.caught:
            raise KeyboardInterrupt

    try:
        if not todo:
            return outcome
        run_jobs(todo, processes, progress, write, scheduler=scheduler, batch=batch)
    except KeyboardInterrupt:  # SweepInterrupted, or Ctrl-C before the runs started
        outcome.interrupted = True
    finally:
        store.flush()
        store.compact()
    if outcome.interrupted:
        raise SweepInterrupted(outcome, outcome.summary())
    return outcome
