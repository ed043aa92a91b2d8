"""A durable results store: a folder of Parquet part files, one row per run.

Layout of a store folder::

    results/
        part-01760000000000000000-4242-0001.parquet   a batch of finished runs
        part-01760000000123456789-4242-0002.parquet
        .part-...-4242-0003.parquet.tmp                a batch being written (ignored)

Every row is one run: every field of :class:`~swarm_abm.runner.RunConfig`,
the seed, the package version, the exploration times ``t1..tM`` (per landmark,
in the arena's order; T = never explored), goodness, coverage, the share of
robot-time per state (``share_<state>``), transition counts (``n_<a>_to_<b>``),
the wall time, the sweep's labels (``variant``, ``cell``, ``replicate``,
``root_seed``), ``run_key`` and ``error`` (null for a run that finished, the
error as one line of text for a run that raised; its metrics are then null).

Each batch is written to a hidden temporary file, flushed to disk and renamed
into place with :func:`os.replace`, which is atomic: killing the writer at any
moment (SIGKILL included) loses at most the batch it was writing and never
leaves a half-written part. Readers ignore the hidden ``.tmp`` files (Arrow
skips names that start with ``.`` or ``_``) and :class:`ResultsStore` removes
those a dead writer left behind.

``run_key`` is a hash of the configuration and the seed: a run whose key is
already in the store with no error is finished, and a sweep skips it. A run
written again (``--force``, or a failed run retried) supersedes the earlier
row; :meth:`ResultsStore.compact` merges the parts into one, newest row per
key, which every sweep does when it ends.

Reading a store::

    import pandas as pd
    frame = pd.read_parquet("results")       # every row; one per run after a sweep ends
    from swarm_abm.store import read_results
    frame = read_results("results")          # the same, also right in the middle of a
                                             # sweep or after a crash (newest row per key)
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import re
import time
from collections.abc import Iterable, Mapping
from pathlib import Path

import pandas as pd
import pyarrow.parquet as pq

from swarm_abm.errors import SwarmConfigError
from swarm_abm.runner import RunConfig

#: Columns with a declared type (the others are typed from their name, see ``_dtype``).
_TEXT = ("arena", "join", "walk", "controller", "version", "error", "run_key", "variant")
_WHOLE = (
    "argos_seed",
    "robots",
    "cluster_size",
    "boxes",
    "ticks",
    "agent_every",
    "seed",
    "collisions",
    "boxes_placed",
    "unexplored",
    "cell",
    "replicate",
    "root_seed",
)
_NUMBER = ("goodness", "coverage", "distance_m", "wall_seconds")
_PART = re.compile(r"^part-(\d+)-(\d+)-(\d+)\.parquet$")
_TMP = re.compile(r"^\.part-(\d+)-(\d+)-(\d+)\.parquet\.tmp$")


def run_key(config: RunConfig, seed: int) -> str:
    """The identity of a run: a hash of the configuration and the seed.

    Two runs with the same key compute the same thing (whatever their labels,
    the machine or the order they ran in), so a store holds at most one of them.
    Fields at their default are left out of the hash, so a field added to
    :class:`RunConfig` later leaves the keys of the runs stored before it alone.
    """
    fields = {f.name: getattr(config, f.name) for f in dataclasses.fields(config)
              if getattr(config, f.name) != f.default}  # fmt: skip
    text = json.dumps({**fields, "seed": int(seed)}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def _dtype(column: str, values: pd.Series) -> str:
    if column in _TEXT:
        return "string"
    if column in _WHOLE or column.startswith("n_") or re.fullmatch(r"t\d+", column):
        return "Int64"
    if column.startswith("share_") or column in _NUMBER:
        return "float64"
    # another column (a controller parameter): typed from its values
    if pd.api.types.is_bool_dtype(values.dtype):
        return "boolean"
    if pd.api.types.is_integer_dtype(values.dtype):
        return "Int64"
    if pd.api.types.is_float_dtype(values.dtype):
        return "float64"
    known = values.dropna()
    if len(known) and all(isinstance(v, str) for v in known):
        return "string"
    if len(known) and all(isinstance(v, int) and not isinstance(v, bool) for v in known):
        return "Int64"
    return "float64"


def _typed(frame: pd.DataFrame) -> pd.DataFrame:
    """``frame`` with the store's column types (nullable, so a failed run fits)."""
    frame = frame.copy()
    for column in frame.columns:
        kind = _dtype(column, frame[column])
        if kind == "float64":
            frame[column] = pd.to_numeric(frame[column], errors="coerce").astype("float64")
        else:
            frame[column] = frame[column].astype(kind)
    return frame


def _write_atomic(frame: pd.DataFrame, folder: Path, name: str) -> Path:
    """Write ``frame`` as ``folder/name``: a hidden temporary file, fsync, atomic rename."""
    tmp = folder / f".{name}.tmp"
    final = folder / name
    frame.to_parquet(tmp, index=False, engine="pyarrow")
    with open(tmp, "rb") as handle:
        os.fsync(handle.fileno())
    os.replace(tmp, final)
    try:  # make the rename itself durable (not possible on every OS)
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return final
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)
    return final


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _newest_per_key(frame: pd.DataFrame) -> pd.DataFrame:
    if frame.empty or "run_key" not in frame.columns:
        return frame
    return frame.drop_duplicates("run_key", keep="last").reset_index(drop=True)


def read_results(path: str | os.PathLike) -> pd.DataFrame:
    """Every run in a store, newest row per run key (a store folder or one Parquet/CSV file).

    Raises:
        SwarmConfigError: if ``path`` is neither a store folder nor a results file.

    """
    path = Path(path)
    if path.is_dir():
        return ResultsStore(path, clean=False).read()
    if path.suffix == ".parquet" and path.is_file():
        return _newest_per_key(pd.read_parquet(path))
    if path.suffix == ".csv" and path.is_file():
        return _newest_per_key(pd.read_csv(path))
    raise SwarmConfigError(
        "no results there",
        key="RESULTS",
        value=str(path),
        allowed="a results store folder (swarm-abm sweep --store) or a .parquet or .csv file",
    )


class ResultsStore:
    """A folder of Parquet part files, written in small atomic batches.

    Args:
        path: the store folder (created if missing).
        batch_rows: rows buffered before a batch is written.
        batch_seconds: a batch is also written once its oldest row is this old.
        clean: remove the temporary files of writers that are no longer running.

    One process writes a store at a time (several may read it). Use it as a
    context manager, or call :meth:`flush` yourself: rows still buffered when
    the process dies are lost, nothing else.
    """

    def __init__(
        self,
        path: str | os.PathLike,
        *,
        batch_rows: int = 8,
        batch_seconds: float = 5.0,
        clean: bool = True,
    ) -> None:
        self.path = Path(path)
        if self.path.exists() and not self.path.is_dir():
            raise SwarmConfigError(
                "exists and is not a folder",
                key="--store",
                value=str(self.path),
                allowed="a folder path",
            )
        if clean:
            try:
                self.path.mkdir(parents=True, exist_ok=True)
            except OSError as err:
                raise SwarmConfigError(
                    f"cannot create the folder ({err.strerror or err})",
                    key="--store",
                    value=str(self.path),
                ) from None
            self._remove_dead_temporaries()
        self.batch_rows = batch_rows
        self.batch_seconds = batch_seconds
        self._pending: list[dict] = []
        self._oldest = 0.0
        self._counter = 0

    # ------------------------------------------------------------------ reading

    def parts(self) -> list[Path]:
        """The part files, oldest first (their names sort by the time they were written)."""
        if not self.path.is_dir():
            return []
        return sorted(p for p in self.path.iterdir() if _PART.match(p.name))

    def read(self, columns: Iterable[str] | None = None) -> pd.DataFrame:
        """Every run written so far, the newest row per run key, oldest first."""
        wanted = None if columns is None else list(dict.fromkeys([*columns, "run_key"]))
        frames = []
        for part in self.parts():
            present = None
            if wanted is not None:  # only the columns asked for (and that this part has)
                names = pq.read_schema(part).names
                present = [c for c in wanted if c in names]
            frames.append(pd.read_parquet(part, columns=present))
        frames = [f for f in frames if not f.empty]
        if not frames:
            return pd.DataFrame(columns=wanted or ["run_key"])
        return _newest_per_key(pd.concat(frames, ignore_index=True))

    def finished(self) -> set[str]:
        """Run keys of the runs that finished without an error."""
        frame = self.read(["error"])
        if frame.empty:
            return set()
        ok = frame["error"].isna() if "error" in frame.columns else True
        return set(frame.loc[ok, "run_key"])

    def failed(self) -> set[str]:
        """Run keys of the runs whose last attempt raised."""
        frame = self.read(["error"])
        if frame.empty or "error" not in frame.columns:
            return set()
        return set(frame.loc[frame["error"].notna(), "run_key"])

    # ------------------------------------------------------------------ writing

    def append(self, row: Mapping) -> None:
        """Buffer one run's row; write the batch when it is full or old enough."""
        if "run_key" not in row:
            raise ValueError("a stored row needs its run_key")
        if not self._pending:
            self._oldest = time.monotonic()
        self._pending.append(dict(row))
        if (
            len(self._pending) >= self.batch_rows
            or time.monotonic() - self._oldest >= self.batch_seconds
        ):
            self.flush()

    def flush(self) -> Path | None:
        """Write the buffered rows as one new part file (atomically); return its path."""
        if not self._pending:
            return None
        written = _write_atomic(_typed(pd.DataFrame(self._pending)), self.path, self._new_name())
        self._pending = []
        return written

    def compact(self) -> Path | None:
        """Merge every part into one (newest row per run key) when there is more than one.

        The merged part is written before the old ones are removed, so a crash in
        between leaves duplicates (which :meth:`read` drops and the next
        ``compact`` removes), never a loss.
        """
        self.flush()
        parts = self.parts()
        if len(parts) < 2:
            return parts[0] if parts else None
        frames = [pd.read_parquet(p) for p in parts]
        merged = _newest_per_key(pd.concat([f for f in frames if not f.empty], ignore_index=True))
        written = _write_atomic(_typed(merged), self.path, self._new_name())
        for part in parts:
            part.unlink(missing_ok=True)
        return written

    def __enter__(self) -> ResultsStore:
        return self

    def __exit__(self, *exc) -> None:
        self.flush()

    # ------------------------------------------------------------------ helpers

    def _new_name(self) -> str:
        self._counter += 1
        return f"part-{time.time_ns():020d}-{os.getpid()}-{self._counter:04d}.parquet"

    def _remove_dead_temporaries(self) -> None:
        for entry in self.path.iterdir():
            match = _TMP.match(entry.name)
            if match and not (int(match.group(2)) != os.getpid() and _alive(int(match.group(2)))):
                entry.unlink(missing_ok=True)
