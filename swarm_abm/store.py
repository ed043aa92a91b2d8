"""A durable results store: a folder of Parquet part files, one row per run.

Layout of a store folder::

    results/
        _experiment.json                               the grid that wrote the store
        part-01760000000000000000-4242-0001.parquet   a batch of finished runs
        .part-...-4242-0003.parquet.tmp                a batch being written (ignored)
        _quarantine/                                   files moved aside (never read)

A row is one run: every field of :class:`~swarm_abm.runner.RunConfig`, the seed, the
package version, the exploration times ``t1..tM`` (per landmark, in the arena's order;
T = never explored), goodness, coverage, ``share_<state>`` (robot-time per state),
``n_<a>_to_<b>`` (transitions), the wall time, the sweep's labels (``variant``, ``cell``,
``replicate``, ``root_seed``), ``run_key`` and ``error`` (null for a run that finished,
else the error as one line of text, and the metrics null).

Each batch is written to a hidden temporary file, flushed to disk and renamed into place
(:func:`os.replace`, atomic): killing the writer at any moment (SIGKILL included) loses
at most the batch it was writing, never leaves half a part. Readers skip the hidden files
(Arrow skips names that start with ``.`` or ``_``); :class:`ResultsStore` removes those a
dead writer left.

``run_key`` hashes the configuration and the seed: a run whose key is stored with no
error is finished, and a sweep skips it. A run written again (``--force``, a failed run
retried) supersedes the earlier row; :meth:`ResultsStore.compact`, which every sweep does
at its end, merges the parts into one, newest row per key.

A part file that cannot be read is skipped with one warning naming it (the next sweep
runs its runs again); files without a part-file name are never read. :func:`check_store`
lists both, runs stored twice and runs not of its grid; its ``fix`` moves the bad files
into ``_quarantine/`` and compacts. The manifest (:data:`MANIFEST`) records the grid
that wrote the store (its parameters' values, root seed and the seeds run so far), so a
sweep of another grid does not pile into it; a store from before manifests gets one at
the next sweep of its grid.

Reading a store: ``swarm_abm.read_results("results")`` gives the newest row per run key
(in the middle of a sweep, after a crash, past a bad file); ``pandas.read_parquet`` of
the folder gives the same once a sweep has ended, if :func:`check_store` finds no problem.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import json
import os
import re
import time
import warnings
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from swarm_abm.errors import InvalidFileError, SwarmConfigError, SwarmWarning, warn
from swarm_abm.parameters import PARAMETERS
from swarm_abm.runner import RunConfig

#: Columns with a declared type (the others are typed from their name, see ``_dtype``).
_TEXT = (*(n for n, p in PARAMETERS.items() if p.kind is str), "version", "error", "run_key",
         "variant")  # fmt: skip
_WHOLE = (
    *(n for n, p in PARAMETERS.items() if p.kind is int),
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
#: The store's manifest: the grid of the experiment that wrote it (Arrow skips ``_`` names).
MANIFEST = "_experiment.json"
#: Where :meth:`StoreCheck.fix` moves the files that do not belong (Arrow skips it too).
QUARANTINE = "_quarantine"
#: The manifest's fields that say which grid a store holds (the seeds may grow).
GRID_FIELDS = ("values", "root_seed")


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


def _write_atomic(content: pd.DataFrame | str, folder: Path, name: str) -> Path:
    """Write ``content`` (a frame as Parquet, or text) as ``folder/name``.

    A hidden temporary file, fsync, atomic rename: a reader sees the old file or the
    new one, never half of one.
    """
    tmp = folder / f".{name}.tmp"
    final = folder / name
    if isinstance(content, str):
        tmp.write_text(content)
    else:
        content.to_parquet(tmp, index=False, engine="pyarrow")
    with open(tmp, "rb") as handle:
        os.fsync(handle.fileno())
    os.replace(tmp, final)
    with contextlib.suppress(OSError):  # make the rename itself durable (not on every OS)
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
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


def grid_of(manifest: Mapping) -> dict:
    """The part of a manifest that says which runs a store holds (:data:`GRID_FIELDS`)."""
    return json.loads(json.dumps({k: manifest.get(k) for k in GRID_FIELDS}, sort_keys=True))


def grid_hash(manifest: Mapping) -> str:
    """A short name of a grid: the same grid, the same eight hex digits."""
    text = json.dumps(grid_of(manifest), sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:8]


def grid_difference(stored: Mapping, wanted: Mapping) -> str | None:
    """``"robots [20] there, [30] here"``: the first way two grids differ (None: the same)."""
    a, b = grid_of(stored), grid_of(wanted)
    if a["root_seed"] != b["root_seed"]:
        return f"root seed {a['root_seed']} there, {b['root_seed']} here"
    old, new = a["values"] or {}, b["values"] or {}
    for key in dict.fromkeys([*old, *new]):
        if old.get(key) != new.get(key):
            return f"{key} {old.get(key, 'not set')} there, {new.get(key, 'not set')} here"
    return None


def _reason(err: Exception) -> str:
    """Why a file could not be read, in a few words (Arrow's message without its preamble)."""
    text = str(err).splitlines()[0] if str(err) else type(err).__name__
    text = re.sub(r"^Could not open Parquet input source '[^']*': ", "", text)
    return text.split(". Either the file", 1)[0].rstrip(".")


def _newest_per_key(frame: pd.DataFrame) -> pd.DataFrame:
    if frame.empty or "run_key" not in frame.columns:
        return frame
    return frame.drop_duplicates("run_key", keep="last").reset_index(drop=True)


def _rows(parts: list[tuple[Path, pd.DataFrame]], columns: list | None = None) -> pd.DataFrame:
    """The rows of the parts read, in one frame (empty: with ``columns``)."""
    frames = [f for _, f in parts if not f.empty]
    if not frames:
        return pd.DataFrame(columns=columns or ["run_key"])
    return pd.concat(frames, ignore_index=True)


def read_results(path: str | os.PathLike) -> pd.DataFrame:
    """Every run in a store, newest row per run key (a store folder or one Parquet/CSV file).

    Raises:
        SwarmConfigError: if ``path`` is neither a store folder nor a results file.

    """
    path = Path(path)
    if path.is_dir():
        return ResultsStore(path, clean=False).read()
    readers = {".parquet": pd.read_parquet, ".csv": pd.read_csv}
    if path.suffix in readers and path.is_file():
        return _newest_per_key(readers[path.suffix](path))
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
        #: Part files that could not be read, with the reason (each warned about once).
        self.unreadable: dict[Path, str] = {}

    # ------------------------------------------------------------------ reading

    def parts(self) -> list[Path]:
        """The part files, oldest first (their names sort by the time they were written)."""
        if not self.path.is_dir():
            return []
        return sorted(p for p in self.path.iterdir() if _PART.match(p.name))

    def read(self, columns: Iterable[str] | None = None) -> pd.DataFrame:
        """Every run written so far, the newest row per run key, oldest first.

        A part file that cannot be read is skipped with one warning (:attr:`unreadable`).
        """
        wanted = None if columns is None else list(dict.fromkeys([*columns, "run_key"]))
        return _newest_per_key(_rows(self._readable_parts(wanted), wanted))

    def _readable_parts(self, columns: list[str] | None = None) -> list[tuple[Path, pd.DataFrame]]:
        """Each part file that can be read, with its rows (``columns`` of them, if given)."""
        out = []
        for part in self.parts():
            try:
                names = pq.read_schema(part).names
                if "run_key" not in names:
                    raise ValueError("no run_key column: not a part of a results store")
                present = None if columns is None else [c for c in columns if c in names]
                out.append((part, pd.read_parquet(part, columns=present)))
            except (pa.ArrowException, OSError, ValueError) as err:
                self._skip(part, err)
        return out

    def _skip(self, part: Path, err: Exception) -> None:
        """Remember an unreadable part and warn once (per store object) that it is skipped."""
        if part in self.unreadable:
            return
        self.unreadable[part] = _reason(err)
        warn(f"{part}: unreadable part file, skipped ({self.unreadable[part]}); the runs in it "
             f"are not read, and a sweep of this store runs again those it lacks ('swarm-abm "
             f"store check {self.path} --fix' moves it aside)")  # fmt: skip

    def finished(self) -> set[str]:
        """Run keys of the runs that finished without an error."""
        frame = self.read(["error"])
        if "error" not in frame.columns:  # parts without the column: no run failed
            return set(frame["run_key"]) if not frame.empty else set()
        return set(frame.loc[frame["error"].isna(), "run_key"])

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
        readable = self._readable_parts()
        if len(readable) < 2:  # an unreadable part is left where it is (see check_store)
            return readable[0][0] if readable else None
        merged = _newest_per_key(_rows(readable))
        written = _write_atomic(_typed(merged), self.path, self._new_name())
        for part, _ in readable:
            part.unlink(missing_ok=True)
        return written

    # ------------------------------------------------------------------ manifest

    def manifest(self) -> dict | None:
        """The manifest (:data:`MANIFEST`): the grid that wrote the store; None if it has none.

        Raises:
            InvalidFileError: if the manifest is there but is not one.

        """
        path = self.path / MANIFEST
        try:
            data = json.loads(path.read_text())
        except FileNotFoundError:
            return None
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
            data = err
        if not isinstance(data, dict) or any(k not in data for k in GRID_FIELDS):
            problem = "not a results store's manifest"
            if isinstance(data, Exception):
                problem += f" ({_reason(data)})"
            raise InvalidFileError(
                problem,
                source=str(path),
                allowed=f"the {MANIFEST} a sweep writes; 'swarm-abm store check {self.path} "
                "--fix' moves it aside and the next sweep of the store's grid writes it again",
            )
        return data

    def write_manifest(self, manifest: Mapping) -> Path:
        """Write the manifest (atomically), replacing the one there."""
        text = json.dumps(manifest, indent=2, sort_keys=True) + "\n"
        return _write_atomic(text, self.path, MANIFEST)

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


# ---------------------------------------------------------------- checking a store


@dataclass
class StoreCheck:
    """What :func:`check_store` found in a store folder.

    Attributes:
        path: the store folder.
        manifest: the grid that wrote the store (None: no manifest, or an unreadable one).
        parts: part files, readable or not.
        runs: runs read (newest row per run key), ``failed`` of them with an error.
        unreadable: part files that cannot be read, with the reason.
        foreign: files and folders that are not the store's (``pandas.read_parquet``
            of the folder fails on them; swarm-abm never reads them).
        bad_manifest: why the manifest cannot be read, if it cannot.
        duplicates: rows of runs stored more than once (the newest counts; pandas
            reads them all).
        outside: runs that are not of the manifest's grid (another grid's, or another
            root seed's: copied in, say); a report of the store counts them.

    """

    path: Path
    manifest: dict | None
    parts: int
    runs: int
    failed: int
    unreadable: dict[Path, str] = field(default_factory=dict)
    foreign: list[Path] = field(default_factory=list)
    bad_manifest: str | None = None
    duplicates: int = 0
    outside: int = 0

    def problems(self) -> list[str]:
        """One line per problem (none: the folder is a sound store)."""
        out = [
            f"{part}: unreadable part file ({reason}); the runs in it are not read, and a "
            "sweep of this store runs again those it lacks"
            for part, reason in self.unreadable.items()
        ]
        out += [
            f"{path}: not a file of the store; swarm-abm ignores it but "
            f"pandas.read_parquet('{self.path}') fails on it"
            for path in self.foreign
        ]
        if self.bad_manifest is not None:
            out.append(self.bad_manifest)
        if self.duplicates:
            out.append(f"{self.path}: {self.duplicates} rows of runs stored more than once "
                       f"(the newest counts; pandas.read_parquet returns them all)")  # fmt: skip
        if self.outside:
            runs = "1 run is" if self.outside == 1 else f"{self.outside} runs are"
            out.append(f"{self.path}: {runs} not of the grid its manifest names "
                       "(another grid's or another root seed's); swarm-abm report counts them, "
                       "and --fix leaves them")  # fmt: skip
        return out

    def fix(self) -> list[tuple[Path, Path]]:
        """Move the unreadable and foreign files into ``_quarantine/``, then compact.

        Nothing is deleted: a moved file can be put back by hand. Returns (from, to)
        of each file moved.
        """
        bad = [*self.unreadable, *self.foreign]
        if self.bad_manifest is not None:
            bad.append(self.path / MANIFEST)
        moved = []
        if bad:
            (self.path / QUARANTINE).mkdir(exist_ok=True)
        for path in bad:
            target = self.path / QUARANTINE / path.name
            n = 0
            while target.exists():
                n += 1
                target = self.path / QUARANTINE / f"{path.name}.{n}"
            os.replace(path, target)
            moved.append((path, target))
        with warnings.catch_warnings(action="ignore", category=SwarmWarning):
            ResultsStore(self.path).compact()
        return moved


def check_store(path: str | os.PathLike) -> StoreCheck:
    """Every problem of a store folder: unreadable parts, foreign files, runs stored twice.

    Raises:
        SwarmConfigError: if ``path`` is not a results store folder.

    """
    path = Path(path)
    names = [p.name for p in path.iterdir()] if path.is_dir() else []
    if not any(_PART.match(n) or n in (MANIFEST, QUARANTINE) for n in names):
        raise SwarmConfigError(
            "not a results store (no part files, no manifest)"
            if path.exists()
            else "no such folder",
            key="DIR",
            value=str(path),
            allowed="a folder written by swarm-abm sweep",
        )
    store = ResultsStore(path, clean=False)
    with warnings.catch_warnings(action="ignore", category=SwarmWarning):  # listed below
        rows = _rows(store._readable_parts(["run_key", "error"]))
    newest = _newest_per_key(rows)
    failed = int(newest["error"].notna().sum()) if "error" in newest.columns else 0
    try:
        manifest, bad_manifest = store.manifest(), None
    except InvalidFileError as err:
        manifest, bad_manifest = None, str(err)
    foreign = sorted(path / n for n in names
                     if not _PART.match(n) and not n.startswith((".", "_")))  # fmt: skip
    outside = 0
    if manifest is not None and len(newest):
        outside = len(set(newest["run_key"]) - _grid_keys(manifest))
    return StoreCheck(
        path=path,
        manifest=manifest,
        parts=len(store.parts()),
        runs=len(newest),
        failed=failed,
        unreadable=dict(store.unreadable),
        foreign=foreign,
        bad_manifest=bad_manifest,
        duplicates=int(rows["run_key"].duplicated().sum()),
        outside=outside,
    )


def _grid_keys(manifest: Mapping) -> set[str]:
    """The run keys of every run of the grid a manifest names (all the seeds it asked for)."""
    from swarm_abm.experiment import Experiment  # here: the experiment module uses the store

    grid = grid_of(manifest)
    experiment = Experiment(str(manifest.get("experiment")),
                            {k: tuple(v) for k, v in (grid["values"] or {}).items()},
                            seeds=int(manifest.get("seeds") or 0),
                            root_seed=int(grid["root_seed"]))  # fmt: skip
    return {run_key(job.config, job.seed) for job in experiment.jobs()}
