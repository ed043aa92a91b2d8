"""``swarm-abm validate``: the model against runs of a reference simulator.

:func:`validate` is the whole command as a library function (the package root
exports it: ``swarm_abm.validate("study")``); the functions below are its steps.
A *reference file* is a CSV with one row per run of the reference simulator::

    robots,cluster_size,obstacles,layout,seed,t1,t2,t3,t4
    30,1,0,side,1,86,127,180,749

with, optionally, noise settings as columns ``device.attribute`` (ARGoS's names, see
:mod:`swarm_abm.noise`; an empty cell: no noise). An optional *states file* holds the
same runs' ``frac_<state>`` shares and transition counts. docs/model.md §10 describes
the comparison, the noise floor and the homing measures (:func:`homing`,
:func:`light_exposure`, :func:`returning_contacts`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from swarm_abm import sweep
from swarm_abm.arena import load_arena
from swarm_abm.comparison import format_rows
from swarm_abm.errors import InvalidFileError, LayoutError, SwarmConfigError
from swarm_abm.metrics import bootstrap_ci, goodness_rows
from swarm_abm.runner import RunConfig
from swarm_abm.sweep import Job, SweepResult

#: The columns that define a configuration, and the model's name for each.
CONFIG_COLUMNS = {"robots": "robots", "cluster_size": "cluster_size", "obstacles": "boxes",
                  "layout": "arena"}  # fmt: skip
#: The columns that define a configuration in a states or tracks file (one layout).
SIZE_COLUMNS = ["robots", "cluster_size", "obstacles"]
#: Those columns under the model's names, as the comparison tables have them.
MODEL_SIZE_COLUMNS = [CONFIG_COLUMNS[c] for c in SIZE_COLUMNS]
#: The reference's state names (as in its controller) and the model's.
STATE_NAMES = {
    "resting": "resting",
    "exploring": "exploring",
    "waiting_for_cluster": "waiting",
    "reconnaissance": "reconnaissance",
    "biased_exploration": "biased_exploration",
    "returning_base": "returning",
}
#: Either side's state name, to the model's (tracks carry the reference's or the model's).
MODEL_STATE = {**STATE_NAMES, **{v: v for v in STATE_NAMES.values()}}
#: The reference's transition counts and the model's transitions.
TRANSITIONS = {
    "departures": ("resting", "exploring"),
    "joins": ("exploring", "waiting"),
    "completions": ("waiting", "reconnaissance"),
    "leaves": ("waiting", "biased_exploration"),
    "give_ups": ("exploring", "returning"),
    "recon_done": ("reconnaissance", "returning"),
    "bias_done": ("biased_exploration", "exploring"),
    "homecomings": ("returning", "resting"),
}
#: Relative and absolute tolerance on mean exploration times used for the ``times ok`` column.
TIME_TOLERANCE = (0.20, 200.0)
#: Largest difference of a state's share of robot-time counted as agreeing.
SHARE_TOLERANCE = 0.01


@dataclass(frozen=True)
class Reference:
    """A reference file, read and checked.

    Attributes:
        path: where it was read from.
        frame: one row per run; ``t1..tM`` sorted ascending per run.
        times: the names of the time columns, ``t1..tM``.

    """

    path: str
    frame: pd.DataFrame
    times: tuple[str, ...]

    @property
    def columns(self) -> dict[str, str]:
        """:data:`CONFIG_COLUMNS`, and ``noise`` (the runs' noise label) if the file has any."""
        return {**CONFIG_COLUMNS, **({"noise": "noise"} if "noise" in self.frame else {})}

    def configurations(self) -> list[tuple]:
        """The distinct configurations, in the order they first appear."""
        keys = list(self.columns)
        return list(dict.fromkeys(map(tuple, self.frame[keys].itertuples(index=False))))

    def runs(self, configuration: tuple) -> pd.DataFrame:
        """The reference's runs of one configuration."""
        return _rows_of(self.frame, self.columns, configuration)


def _rows_of(frame: pd.DataFrame, columns: Sequence[str], configuration: tuple) -> pd.DataFrame:
    """The rows of ``frame`` in ``configuration`` (on those of ``columns`` it has)."""
    mask = np.ones(len(frame), dtype=bool)
    for key, value in zip(columns, configuration, strict=True):
        if key in frame:
            mask &= (frame[key] == value).to_numpy()
    return frame[mask]


def _time_columns(columns: Sequence[str]) -> tuple[str, ...]:
    times = [c for c in columns if c[:1] == "t" and c[1:].isdigit()]
    return tuple(sorted(times, key=lambda c: int(c[1:])))


def _read_csv(path: str | Path, flag: str, allowed: str) -> pd.DataFrame:
    """A CSV file as a frame; a missing or unreadable file is one clear error."""
    try:
        return pd.read_csv(path)
    except FileNotFoundError:
        raise InvalidFileError("no such file", key=flag, value=str(path),
                               allowed=allowed) from None  # fmt: skip
    except (OSError, ValueError, pd.errors.ParserError) as err:
        raise InvalidFileError(f"cannot read it as CSV ({err})", source=str(path)) from None


def read_reference(path: str | Path) -> Reference:
    """Read a reference CSV; every problem names the file, the column and the row.

    Raises:
        SwarmConfigError: if the file is missing or unreadable, a column is missing, or
            a count or a time (ticks) is not a whole number in range.

    """
    source = str(path)
    frame = _read_csv(path, "--reference", "a reference CSV file")
    times = _time_columns(frame.columns)
    needed = [*CONFIG_COLUMNS, "seed"]
    missing = [c for c in needed if c not in frame.columns]
    if missing or not times:
        raise InvalidFileError(
            "missing columns", source=source, value=missing or "t1..tM",
            allowed="columns " + ", ".join(needed) + ", t1, t2, ... (exploration times)",
        )  # fmt: skip
    if frame.empty:
        raise InvalidFileError("the file has no runs", source=source,
                               allowed="one row per reference run")  # fmt: skip
    lows = {"robots": 1, "cluster_size": 1, "obstacles": 0, "seed": 0,
            **dict.fromkeys(times, 0)}  # fmt: skip
    for column, low in lows.items():
        values = pd.to_numeric(frame[column], errors="coerce")
        bad = values.isna() | (values != values.round()) | (values < low)
        if bad.any():
            row = int(np.flatnonzero(bad.to_numpy())[0])
            raise InvalidFileError(
                "not a whole number in range", source=f"{source}, row {row + 2}", key=column,
                value=frame[column].iloc[row], allowed=f"a whole number >= {low}",
            )  # fmt: skip
        frame[column] = values.astype(np.int64)
    frame["layout"] = frame["layout"].astype(str)
    for layout in frame["layout"].unique():  # each an arena, named by the first row that has it
        try:
            load_arena(layout)
        except SwarmConfigError as err:
            row = int(np.flatnonzero((frame["layout"] == layout).to_numpy())[0])
            raise InvalidFileError(err.problem, source=f"{source}, row {row + 2}", key="layout",
                                   value=layout, allowed=err.allowed) from None  # fmt: skip
    frame[list(times)] = np.sort(frame[list(times)].to_numpy(), axis=1)
    noise = [c for c in frame.columns if "." in str(c)]
    if noise:
        rows = enumerate(frame[noise].itertuples(index=False))
        frame["noise"] = [_noise_of(row, noise, f"{source}, row {r + 2}") for r, row in rows]
    return Reference(source, frame, times)


def _noise_of(row: Sequence, columns: Sequence[str], source: str) -> str:
    """The noise label of a reference row's noise settings (empty cells: not set)."""
    from swarm_abm.noise import Noise, check

    values = {}
    for column, value in zip(columns, row, strict=True):
        if not pd.isna(value):
            device, _, name = column.partition(".")
            values[(device, name)] = check(device, name, value, source=source, key=column)
    return Noise.of(values).label()


#: How ``validate`` lays out the model's runs: ``reference``, run r of a configuration on
#: ARGoS's layout for the seed of its reference run r mod n; ``model``, from its own seed.
LAYOUTS = ("reference", "model")


def make_jobs(reference: Reference, seeds: int | None, root: int, base: RunConfig,
              arena: str | None = None, layouts: str = "reference") -> list[Job]:  # fmt: skip
    """The model's runs: per configuration, ``seeds`` runs (default: as many as the reference).

    ``arena``, when given, replaces the reference's ``layout`` for every configuration;
    ``layouts`` is one of :data:`LAYOUTS`.
    """
    if layouts not in LAYOUTS:
        raise SwarmConfigError("unknown layouts", key="--layouts", value=layouts,
                               allowed=" or ".join(LAYOUTS))  # fmt: skip
    configurations = reference.configurations()
    cells = []
    for configuration in configurations:
        values = dict(zip(reference.columns.values(), configuration, strict=True))
        cells.append({"model": replace(base, **(values | ({"arena": arena} if arena else {})))})
    counts = [seeds or len(reference.runs(c)) for c in configurations]
    jobs = sweep.make_jobs(cells, counts, root)
    if layouts == "model":
        return jobs
    ref_seeds = [reference.runs(c)["seed"].tolist() for c in configurations]
    return [replace(j, config=replace(j.config, argos_seed=int(
        ref_seeds[j.cell][j.replicate % len(ref_seeds[j.cell])]))) for j in jobs]  # fmt: skip


def place_layouts(reference: Reference, jobs: Sequence[Job]) -> tuple[list[Job], list[str]]:
    """Place every reference layout the jobs start from, before any run.

    Returns:
        The jobs, those of seeds that ARGoS's placement as reproduced here cannot place
        without ``argos_seed`` (their runs draw their own layouts), and one line per
        such seed (for a warning).

    """
    from swarm_abm.arena import load_arena
    from swarm_abm.arena.argos import argos_placement

    def layout_of(cfg: RunConfig) -> tuple:
        return (cfg.arena, cfg.robots, cfg.boxes, cfg.argos_seed)

    layouts = {layout_of(j.config): j.config for j in jobs if j.config.argos_seed is not None}
    unplaced, problems = set(), []
    for key, cfg in layouts.items():
        spec = load_arena(cfg.arena)
        boxes = spec.boxes if cfg.boxes is None else cfg.boxes
        try:
            argos_placement(spec, seed=cfg.argos_seed, n_robots=cfg.robots, n_boxes=boxes)
        except LayoutError as err:
            unplaced.add(key)
            problems.append(f"{reference.path}: seed {cfg.argos_seed} (robots {cfg.robots}, "
                            f"boxes {boxes}): {err.problem}; its model runs draw their own "
                            "layouts")  # fmt: skip
    out = [replace(job, config=replace(job.config, argos_seed=None))
           if layout_of(job.config) in unplaced else job for job in jobs]  # fmt: skip
    return out, problems


def _mean_difference_ci(a: np.ndarray, b: np.ndarray, rng: np.random.Generator,
                        n_boot: int = 10_000) -> tuple[float, float]:  # fmt: skip
    """95 % percentile bootstrap interval of mean(a) − mean(b), each sample resampled."""
    if len(a) < 2 or len(b) < 2:
        return math.nan, math.nan
    ma = a[rng.integers(0, len(a), (n_boot, len(a)))].mean(axis=1)
    mb = b[rng.integers(0, len(b), (n_boot, len(b)))].mean(axis=1)
    lo, hi = np.quantile(ma - mb, [0.025, 0.975])
    return float(lo), float(hi)


def _pooled(ref: pd.DataFrame, mod: pd.DataFrame, rng: np.random.Generator, resamples: int):
    """``resamples`` draws of each side's runs from the two sides pooled, with replacement."""
    pool = np.vstack([ref.to_numpy(dtype=float), mod.to_numpy(dtype=float)])
    ref_s = pool[rng.integers(0, len(pool), (resamples, len(ref)))]
    return ref_s, pool[rng.integers(0, len(pool), (resamples, len(mod)))]


def _mann_whitney(a: np.ndarray, b: np.ndarray) -> float:
    from scipy.stats import mannwhitneyu

    if np.all(a == a[0]) and np.all(b == a[0]):
        return 1.0  # identical constant samples: no evidence of a difference
    return float(mannwhitneyu(a, b, alternative="two-sided").pvalue)


def model_frame(result: SweepResult, times: Sequence[str]) -> pd.DataFrame:
    """The model's runs as rows: configuration, seed, sorted times, states and transitions."""
    rows = []
    for job, record in result.records:
        row = record.row()
        row["cell"] = job.cell
        sorted_times = sorted(record.exploration_times)
        if len(sorted_times) != len(times):
            raise SwarmConfigError(
                f"the model's arena has {len(sorted_times)} landmarks, the reference "
                f"{len(times)}", key="layout", value=job.config.arena,
                allowed=f"an arena with {len(times)} landmarks",
            )  # fmt: skip
        row.update(zip(times, sorted_times, strict=True))
        rows.append(row)
    return pd.DataFrame(rows)


def compare(reference: Reference, model: pd.DataFrame, horizon: int, alpha: float,
            rng: np.random.Generator) -> pd.DataFrame:  # fmt: skip
    """One row per configuration: both samples' means, the difference, its interval, the test.

    The intervals of each mean (``reference_lo/hi``, ``model_lo/hi``, for the figure)
    draw from a child of ``rng``, so the difference's interval is as without them.
    """
    rows = []
    times = list(reference.times)
    means_rng = rng.spawn(1)[0]
    for configuration, ref, mod in _paired_runs(
        reference.frame, model, reference.configurations(), reference.columns
    ):
        ref_t, mod_t = ref[times].to_numpy(dtype=float), mod[times].to_numpy(dtype=float)
        g_ref, g_mod = goodness_rows(ref_t, horizon), goodness_rows(mod_t, horizon)
        lo, hi = _mean_difference_ci(g_mod, g_ref, rng)
        p = _mann_whitney(g_mod, g_ref)
        row = dict(zip(reference.columns.values(), configuration, strict=True))
        row.update(runs_reference=len(g_ref), runs_model=len(g_mod),
                   goodness_reference=float(g_ref.mean()), goodness_model=float(g_mod.mean()),
                   difference=float(g_mod.mean() - g_ref.mean()), difference_lo=lo,
                   difference_hi=hi, p_value=p, flagged=bool(p < alpha))  # fmt: skip
        for side, g in (("reference", g_ref), ("model", g_mod)):
            bounds = bootstrap_ci(g, means_rng) if len(g) > 1 else (float(g.mean()),) * 2
            row[f"{side}_lo"], row[f"{side}_hi"] = bounds
        mean_mod, mean_ref = mod_t.mean(axis=0), ref_t.mean(axis=0)
        for k, name in enumerate(times):
            row[f"{name}_reference"], row[f"{name}_model"] = float(mean_ref[k]), float(mean_mod[k])
        row["times_ok"] = bool(times_agree(mean_mod, mean_ref))
        rows.append(row)
    return pd.DataFrame(rows)


def times_agree(model_means: np.ndarray, reference_means: np.ndarray) -> np.ndarray:
    """Whether every mean exploration time (last axis) is within :data:`TIME_TOLERANCE`."""
    rel, absolute = TIME_TOLERANCE
    allowed = np.maximum(rel * reference_means, absolute)
    return np.all(np.abs(model_means - reference_means) <= allowed, axis=-1)


@dataclass(frozen=True)
class NoiseFloor:
    """What a model that matched the reference exactly would score, from resampling.

    Each resample draws, per configuration, as many runs as each side has from the
    two sides' runs pooled (with replacement) and scores them as :func:`compare` does.

    Attributes:
        resamples: how many resamples.
        difference_median: per configuration, the median |difference| of mean goodness.
        times_ok_share: per configuration, the share of resamples whose mean times agree.
        mean_difference: per resample, the mean |difference| over configurations.
        times_ok: per resample, the number of configurations whose mean times agree.

    """

    resamples: int
    difference_median: np.ndarray
    times_ok_share: np.ndarray
    mean_difference: np.ndarray
    times_ok: np.ndarray

    def exceeded(self, observed: float) -> float:
        """The share of resamples whose mean |difference| is at least ``observed``."""
        return float(np.mean(self.mean_difference >= observed - 1e-12))


def noise_floor(reference: Reference, model: pd.DataFrame, horizon: int,
                rng: np.random.Generator, resamples: int = 2000) -> NoiseFloor:  # fmt: skip
    """Resample the scores of a model identical to the reference (see :class:`NoiseFloor`).

    Only configurations the model ran are used, in the order of :func:`compare`'s rows.
    """
    times = list(reference.times)
    diffs, agree = [], []
    for _, ref, mod in _paired_runs(
        reference.frame, model, reference.configurations(), reference.columns
    ):
        ref_s, mod_s = _pooled(ref[times], mod[times], rng, resamples)
        g_ref, g_mod = goodness_rows(ref_s, horizon), goodness_rows(mod_s, horizon)
        diffs.append(np.abs(g_mod.mean(axis=1) - g_ref.mean(axis=1)))
        agree.append(times_agree(mod_s.mean(axis=1), ref_s.mean(axis=1)))
    d, a = np.array(diffs).reshape(-1, resamples), np.array(agree).reshape(-1, resamples)
    return NoiseFloor(resamples=resamples, difference_median=np.median(d, axis=1),
                      times_ok_share=a.mean(axis=1), mean_difference=d.mean(axis=0),
                      times_ok=a.sum(axis=0))  # fmt: skip


def compare_states(states: pd.DataFrame, model: pd.DataFrame, configurations: Sequence[tuple],
                   columns: dict[str, str] = CONFIG_COLUMNS) -> pd.DataFrame:  # fmt: skip
    """Per configuration (of ``columns``, :attr:`Reference.columns`) and quantity: both means."""
    quantities = [
        *((f"share {o}", f"frac_{t}", f"share_{o}") for t, o in STATE_NAMES.items()),
        *((f"{u} -> {v}", t, f"n_{u}_to_{v}") for t, (u, v) in TRANSITIONS.items()),
    ]
    rows = []
    for configuration, ref, mod in _paired_runs(states, model, configurations, columns):
        base = dict(zip(columns.values(), configuration, strict=True))
        for quantity, theirs, ours in quantities:
            if theirs in ref and ours in mod:
                row = {"quantity": quantity, "reference": float(ref[theirs].mean())}
                rows.append({**base, **row, "model": float(mod[ours].mean())})
    return pd.DataFrame(rows)


def _paired_runs(states: pd.DataFrame, model: pd.DataFrame, configurations: Sequence[tuple],
                 columns: dict[str, str]):  # fmt: skip
    """Per configuration both sides ran: ``(configuration, reference runs, model runs)``."""
    for c, configuration in enumerate(configurations):
        ref, mod = _rows_of(states, columns, configuration), model[model["cell"] == c]
        if not (ref.empty or mod.empty):
            yield configuration, ref, mod


def share_floor(states: pd.DataFrame, model: pd.DataFrame, configurations: Sequence[tuple],
                rng: np.random.Generator, columns: dict[str, str] = CONFIG_COLUMNS,
                resamples: int = 2000) -> np.ndarray:  # fmt: skip
    """Per resample, the configurations whose state shares all agree within the tolerance.

    :class:`NoiseFloor`'s resampling of the shares of robot-time, for :func:`share_line`.
    """
    both = [(t, o) for t, o in STATE_NAMES.items()
            if f"frac_{t}" in states and f"share_{o}" in model]  # fmt: skip
    ok = np.zeros(resamples, dtype=np.int64)
    for _, ref, mod in _paired_runs(states, model, configurations, columns):
        frac, share = [f"frac_{t}" for t, _ in both], [f"share_{o}" for _, o in both]
        r_s, m_s = _pooled(ref[frac], mod[share], rng, resamples)
        gap = np.abs(m_s.mean(axis=1) - r_s.mean(axis=1))
        ok += np.all(gap <= SHARE_TOLERANCE + 1e-12, axis=1)
    return ok


def read_states(path: str | Path) -> pd.DataFrame:
    """Read a states CSV (configuration columns, ``frac_<state>``, transition counts)."""
    source = str(path)
    frame = _read_csv(path, "--states", "a states CSV file")
    missing = [c for c in SIZE_COLUMNS if c not in frame.columns]
    known = [c for c in frame.columns if c.startswith("frac_") or c in TRANSITIONS]
    if missing or not known:
        raise InvalidFileError(
            "missing columns", source=source, value=missing or "frac_<state> / counts",
            allowed=", ".join(SIZE_COLUMNS) + " and frac_<state> or " + ", ".join(TRANSITIONS),
        )  # fmt: skip
    return frame


def share_line(states: pd.DataFrame, floor: np.ndarray | None = None) -> str:
    """How many configurations' shares of robot-time per state agree within SHARE_TOLERANCE.

    With ``floor`` (:func:`share_floor`), also what an exactly matching model would count.
    """
    shares = states[states["quantity"].str.startswith("share ")]
    gap = (shares["model"] - shares["reference"]).abs()
    ranked = shares.assign(gap=gap).sort_values("gap")
    worst = ranked.groupby(MODEL_SIZE_COLUMNS, sort=False).tail(1)
    ok = int((worst["gap"] <= SHARE_TOLERANCE + 1e-12).sum())
    largest = worst["gap"].idxmax()
    w = worst.loc[largest]
    return (f"share of robot-time in every state within {SHARE_TOLERANCE:g} of the reference's "
            f"in {ok} of {len(worst)} configurations (largest gap: {w['quantity'][6:]} at "
            f"{_labels(worst.loc[[largest]])[0]}, {w['model']:.3f} against "
            f"{w['reference']:.3f})"
            + ("" if floor is None else
               f"; a model matching the reference exactly: {np.median(floor):.0f} of "
               f"{len(worst)} (median of {len(floor)} resamples), all {len(worst)} in "
               f"{np.mean(floor == len(worst)):.0%}, {ok} or fewer in "
               f"{np.mean(floor <= ok):.0%}"))  # fmt: skip


def give_up_line(rates: dict) -> str:
    """The give-up rates of :func:`give_up_rates`, in one line."""
    (r, rlo, rhi), (m, mlo, mhi) = rates["reference"], rates["model"]
    verdict = "within" if rates["within"] else "outside"
    return (f"give-ups per exploring tick: reference {r:.6f} (95% {rlo:.6f}-{rhi:.6f}), model "
            f"{m:.6f} (95% {mlo:.6f}-{mhi:.6f}): {verdict} the reference's interval; "
            f"two-sample p = {rates['p_value']:.2g}"
            + ("" if "identical_within" not in rates else
               f"; a model giving up exactly as the reference does lands within it in "
               f"{rates['identical_within']:.0%} of resamples"))  # fmt: skip


def summary_line(table: pd.DataFrame) -> str:
    """Mean |difference|, flagged configurations and time agreement, in one line."""
    flagged = int(table["flagged"].sum())
    times_ok = int(table["times_ok"].sum())
    return (f"mean |difference| of mean goodness {table['difference'].abs().mean():.3f} over "
            f"{len(table)} configurations; {flagged} flagged; mean times within "
            f"{TIME_TOLERANCE[0]:.0%} or {TIME_TOLERANCE[1]:.0f} ticks in {times_ok} of "
            f"{len(table)}")  # fmt: skip


def noise_line(table: pd.DataFrame, floor: NoiseFloor) -> str:
    """How the summary compares with what sampling noise alone gives, in two lines."""
    observed, n = float(table["difference"].abs().mean()), len(table)
    lo, hi = np.quantile(floor.times_ok, [0.05, 0.95])
    return (f"a model matching the reference exactly ({floor.resamples} resamples of the pooled "
            f"runs) would show:\n  mean |difference| {np.median(floor.mean_difference):.3f} "
            f"(median; 95th percentile {np.quantile(floor.mean_difference, 0.95):.3f}; "
            f">= {observed:.3f} in {floor.exceeded(observed):.0%} of resamples), mean times "
            f"within tolerance in {np.median(floor.times_ok):.0f} of {n} (90% range "
            f"{lo:.0f}-{hi:.0f}; all {n} in {np.mean(floor.times_ok == n):.0%})")  # fmt: skip


def format_table(table: pd.DataFrame, times: Sequence[str], alpha: float) -> str:
    """The comparison as a text table."""
    head = ["robots", "N", "boxes", "runs", "goodness ref", "model", "diff [95% CI]",
            "p (MW)", *(f"{t} ref/model" for t in times), "",
            *(["noise"] if "noise" in table else [])]  # fmt: skip
    rows = []
    for _, r in table.iterrows():
        rows.append([
            str(r["robots"]), str(r["cluster_size"]), str(r["boxes"]),
            f"{r['runs_reference']}/{r['runs_model']}",
            f"{r['goodness_reference']:.3f}", f"{r['goodness_model']:.3f}",
            f"{r['difference']:+.3f} [{r['difference_lo']:+.3f}, {r['difference_hi']:+.3f}]",
            f"{r['p_value']:.3g}",
            *(f"{r[f'{t}_reference']:.0f}/{r[f'{t}_model']:.0f}" for t in times),
            ("DIFFERS" if r["flagged"] else "") + ("" if r["times_ok"] else " times"),
            *([r["noise"]] if "noise" in table else []),
        ])  # fmt: skip
    note = (
        f"DIFFERS: Mann-Whitney p < {alpha:g}; times: a mean exploration time off by more "
        f"than {TIME_TOLERANCE[0]:.0%} and {TIME_TOLERANCE[1]:.0f} ticks"
    )
    return format_rows(head, rows) + "\n" + note


def _labels(frame: pd.DataFrame) -> list[str]:
    """Each row's configuration, ``robots/cluster_size/boxes``."""
    rows = frame[MODEL_SIZE_COLUMNS].itertuples(index=False)
    return ["/".join(map(str, row)) for row in rows]


def format_states(states: pd.DataFrame) -> str:
    """The states comparison as a text table, one column per configuration."""
    if states.empty:
        return ""
    states = states.assign(config=_labels(states))
    configs = list(dict.fromkeys(states["config"]))
    head = ["quantity (reference / model)", *configs]
    rows = []
    for quantity in dict.fromkeys(states["quantity"]):
        block = states[states["quantity"] == quantity].set_index("config")
        fmt = "{:.3f}" if quantity.startswith("share") else "{:.1f}"
        rows.append([quantity, *(
            f"{fmt.format(block.loc[c, 'reference'])} / {fmt.format(block.loc[c, 'model'])}"
            if c in block.index else "" for c in configs)])  # fmt: skip
    return "robots/N/boxes\n" + format_rows(head, rows)


def plot(table: pd.DataFrame, path: str | Path) -> None:
    """Mean goodness per configuration, reference vs model, with 95 % bootstrap intervals."""
    from matplotlib.figure import Figure

    x = np.arange(len(table))
    fig = Figure(figsize=(max(6.0, 0.75 * len(table) + 2), 4.0))
    ax = fig.subplots()
    width = 0.38
    sides = (("reference", "reference", "#7f7f7f"), ("model", "swarm-abm", "#1f77b4"))
    for k, (side, label, color) in enumerate(sides):
        mean = table[f"goodness_{side}"].to_numpy()
        err = np.vstack([mean - table[f"{side}_lo"], table[f"{side}_hi"] - mean])
        ax.bar(x + (k - 0.5) * width, mean, width, yerr=err, capsize=3, label=label, color=color)
    top = np.maximum(table["goodness_reference"], table["goodness_model"]).to_numpy()
    for i in np.flatnonzero(table["flagged"].to_numpy()):
        ax.annotate("*", (x[i], top[i] + 0.05), ha="center", fontsize=14)
    ax.set_xticks(x, _labels(table), rotation=45, ha="right", fontsize=8)
    ax.set_xlabel("robots / cluster size / boxes")
    ax.set_ylabel("mean goodness (95% CI)")
    ax.set_ylim(0, 1.05)
    ax.legend(fontsize=8)
    ax.set_title(f"reference vs model; * Mann-Whitney p < alpha. {summary_line(table)}",
                 fontsize=7)  # fmt: skip
    fig.tight_layout()
    fig.savefig(path, dpi=120)


#: The reference runs shipped with the package, by name (``--reference study``): the
#: seeded runs, the unseeded ones made as the study made its own, and the trajectories of
#: 9 unseeded runs (:func:`homing`). See ``swarm_abm/data/README.md`` and docs/model.md §10.
SHIPPED = {
    "study": {"reference": "argos_side_30robots_seeded.csv",
              "states": "argos_side_30robots_seeded_states.csv",
              "tracks": "argos_side_30robots_tracks.csv.gz"},
    "study-unseeded": {"reference": "argos_side_30robots.csv",
                       "states": "argos_side_30robots_states.csv"},
}  # fmt: skip


def shipped(name: str | None, kind: str = "reference") -> str | None:
    """``name``, or the path of the shipped file when ``name`` is one of :data:`SHIPPED`."""
    if name not in SHIPPED:
        return name
    from importlib import resources

    return str(resources.files("swarm_abm.data").joinpath(SHIPPED[name][kind]))


@dataclass
class Validation:
    """What :func:`validate` found.

    Attributes:
        reference: the reference runs.
        model: one row per finished model run (configuration, seed, sorted times, states).
        table: one row per configuration (see :func:`compare`), with the noise floor's
            ``null_difference_median`` and ``null_times_ok_share``; empty if runs failed.
        floor: the noise floor, or None if runs failed.
        states: the states comparison (with a states file), else None.
        result: what the runs did (``complete``, ``failures``, ``interrupted``).
        warnings: reference seeds whose layout could not be placed (their runs drew their own).
        settings: root seed, ticks, alpha and the number of model runs.
        give_ups: with a states file, :func:`give_up_rates`.
        share_floor: with a states file, :func:`share_floor`'s counts.

    """

    reference: Reference
    model: pd.DataFrame
    table: pd.DataFrame
    floor: NoiseFloor | None
    states: pd.DataFrame | None
    result: SweepResult
    warnings: list[str]
    settings: dict
    give_ups: dict | None = None
    share_floor: np.ndarray | None = None

    def text(self) -> str:
        """The tables, the summary and the noise floor (what ``swarm-abm validate`` prints)."""
        out = [format_table(self.table, self.reference.times, self.settings["alpha"])]
        if self.states is not None:
            out += ["\nwhere the time goes (share of robot-time; transitions per run):",
                    format_states(self.states)]  # fmt: skip
            if not self.states.empty:
                out.append(share_line(self.states, self.share_floor))
            if self.give_ups is not None:
                out.append(give_up_line(self.give_ups))
        out += ["\n" + summary_line(self.table), noise_line(self.table, self.floor)]
        return "\n".join(out)

    def write(self, out_dir: str | Path) -> list[str]:
        """model_runs.csv, and if every run finished validation.csv, .png and states.csv."""
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        written = []
        if not self.model.empty:
            self.model.to_csv(out / "model_runs.csv", index=False)
            written.append("model_runs.csv")
        if self.floor is None:
            return written
        self.table.to_csv(out / "validation.csv", index=False)
        plot(self.table, out / "validation.png")
        written = ["validation.csv", *written, "validation.png"]
        if self.states is not None:
            self.states.to_csv(out / "states.csv", index=False)
            written.append("states.csv")
        return written


def validate(reference: str | Path = "study", *, states: str | Path | None = None,
             seeds: int | None = None, root_seed: int = 1, alpha: float = 0.01,
             layouts: str = "reference", processes: int | None = None, progress: bool = True,
             on_start=None, **run: Any) -> Validation:  # fmt: skip
    """Run every configuration of a reference file with the model and compare the two.

    Args:
        reference: a reference CSV, or ``"study"`` for the shipped ARGoS runs.
        states: a states CSV (``"study"``: the shipped one), or None.
        seeds: model runs per configuration (default: as many as the reference has).
        root_seed: root of the model's seeds.
        alpha: level of the Mann-Whitney test.
        layouts: ``"reference"`` (each model run on a reference run's layout) or ``"model"``.
        processes: worker processes (default: all cores).
        progress: show progress.
        on_start: called with the reference, the jobs and the layout warnings before any
            run starts (a caller's line saying what runs).
        **run: run parameters of every model run (``ticks``, ``join``, ``controller``,
            ``walk``, ``arena``: see :data:`swarm_abm.parameters.PARAMETERS`).

    Raises:
        SwarmConfigError: on bad input, before anything runs.
        SweepInterrupted: Ctrl-C; its ``partial`` is the Validation of the runs that
            finished (``model_runs`` only, no table).

    """
    if not 0.0 < alpha < 1.0:
        raise SwarmConfigError("not a test level", key="--alpha", value=alpha,
                               allowed="a number in (0, 1)")  # fmt: skip
    ref = read_reference(shipped(str(reference)))
    state_runs = read_states(shipped(str(states), "states")) if states is not None else None
    arena = run.pop("arena", None)
    base = RunConfig(**{k: v for k, v in run.items() if v is not None})
    jobs, unplaced = place_layouts(ref, make_jobs(ref, seeds, root_seed, base, arena, layouts))
    sweep.check_layouts(jobs)
    if on_start is not None:
        on_start(ref, jobs, unplaced)
    try:
        result = sweep.run_jobs(jobs, processes, progress)
    except sweep.SweepInterrupted as stop:
        result = stop.partial
    model = model_frame(result, ref.times)
    settings = {"root_seed": root_seed, "ticks": base.ticks, "alpha": alpha, "runs": len(jobs)}
    if not result.complete:
        partial = Validation(ref, model, pd.DataFrame(), None, None, result, unplaced, settings)
        if result.interrupted:
            raise sweep.SweepInterrupted(partial, f"interrupted: {result.summary(len(jobs))}")
        return partial
    rng = np.random.default_rng(root_seed)
    table = compare(ref, model, base.ticks, alpha, rng)
    floor = noise_floor(ref, model, base.ticks, rng)
    table["null_difference_median"] = floor.difference_median
    table["null_times_ok_share"] = floor.times_ok_share
    compared = rates = shares = None
    if state_runs is not None:
        compared = compare_states(state_runs, model, ref.configurations(), ref.columns)
        shares = share_floor(state_runs, model, ref.configurations(), rng, ref.columns)
        if {"give_ups", "frac_exploring", "robots"} <= set(state_runs.columns):
            rates = give_up_rates(state_runs, model, base.ticks, rng)
    return Validation(ref, model, table, floor, compared, result, unplaced, settings, rates,
                      shares)  # fmt: skip


# -- homing and give-ups ------------------------------------------------------------

#: Distance bins (m, from the base's centre) of :func:`homing_times`.
HOMING_BINS = (0.5, 1.0, 1.5, 2.0, 2.5)


def mean_return_bout(model) -> float:
    """Mean length (ticks) of a finished model's returning bouts that ended in the base.

    As the reference's ``mean_return_bout``: from entering returning to the homecoming's
    tick, over the bouts that ended before the horizon (nan when none did).
    """
    returning = model.machine.code["returning"]
    homecomings = int(model.transitions[returning, model.machine.code["resting"]])
    unfinished = int(model.t_in_state[model.state == returning].sum())
    done = int(model.state_ticks[:, returning].sum()) - unfinished
    return done / homecomings if homecomings else math.nan


def homing_times(tracks: pd.DataFrame, base_centre: tuple[float, float],
                 bins: Sequence[float] = HOMING_BINS,
                 by_origin: bool = False) -> pd.DataFrame:  # fmt: skip
    """Mean time to reach the base from a distance, per configuration and distance bin.

    ``tracks`` has the reference's tracks file's columns (either side's state names). A
    bout runs from the first sample in returning to the first at rest after it (open
    bouts are left out); its distance is from the base's centre at its first sample.
    With ``by_origin`` the bouts are also split by the state of the sample before the
    bout (``origin``: ``exploring`` after a give-up, ``reconnaissance``, ...).
    """
    rows = []
    frame = tracks.sort_values([*SIZE_COLUMNS, "seed", "robot", "tick"])
    for (*config, _, _), g in frame.groupby([*SIZE_COLUMNS, "seed", "robot"], sort=False):
        state = g["state"].map(MODEL_STATE).to_numpy()
        tick, x, y = g["tick"].to_numpy(), g["x"].to_numpy(), g["y"].to_numpy()
        start = None
        for k in range(len(state)):
            if state[k] == "returning" and start is None:
                start = k
            elif state[k] != "returning" and start is not None:
                if state[k] == "resting":
                    d = math.hypot(x[start] - base_centre[0], y[start] - base_centre[1])
                    origin = state[start - 1] if start else "unknown"
                    rows.append((*config, d, origin, tick[k] - tick[start]))
                start = None
    bouts = pd.DataFrame(rows, columns=[*SIZE_COLUMNS, "distance", "origin", "ticks"])
    bouts["bin"] = pd.cut(bouts["distance"], list(bins), right=False)
    split = [*SIZE_COLUMNS, "bin", *(["origin"] if by_origin else [])]
    out = bouts.dropna(subset=["bin"]).groupby(split, observed=True)["ticks"]
    return out.agg(["mean", "sem", "count"]).reset_index()


def model_tracks(robots: int, cluster_size: int, boxes: int, argos_seed: int, seed: int,
                 every: int | None = 10, **run: Any) -> tuple[pd.DataFrame, float]:  # fmt: skip
    """One model run on ARGoS's layout of ``argos_seed``: its tracks and mean return bout.

    The tracks are sampled every ``every`` ticks, as the reference's are (None: none).
    """
    model = RunConfig(robots=robots, cluster_size=cluster_size, boxes=boxes,
                      argos_seed=argos_seed, **run).build(seed)  # fmt: skip
    if not every:
        return pd.DataFrame(), mean_return_bout(model.run())
    names, parts = model.machine.names, []
    while model.running:
        model.step()
        if model.steps % every == 0:
            parts.append(pd.DataFrame({
                "robot": np.arange(robots), "tick": model.steps, "x": model.positions[:, 0],
                "y": model.positions[:, 1], "heading": model.heading.copy(),
                "state": [names[s] for s in model.state]}))  # fmt: skip
    frame = pd.concat(parts, ignore_index=True)
    frame = frame.assign(robots=robots, cluster_size=cluster_size, obstacles=boxes,
                         seed=seed)  # fmt: skip
    return frame, mean_return_bout(model)


def homing(states: str | Path = "study", tracks: str | Path = "study", runs: int = 10,
           root_seed: int = 1, by_origin: bool = False,
           **run: Any) -> tuple[pd.DataFrame, pd.DataFrame]:  # fmt: skip
    """Homing, model against reference: mean return bout, and time to the base by distance.

    Per configuration of the states file, ``runs`` model runs on its reference's layouts
    (their seeds in turn) give the mean :func:`mean_return_bout`; per tracked run, ``runs``
    model runs on its layout, sampled as the tracks are, give :func:`homing_times`
    (``by_origin`` passed on). Returns the two tables, with standard errors and the
    model's relative difference (``"study"``: the shipped files; docs/model.md §10).
    """
    from swarm_abm.arena import load_arena

    ref_states = read_states(shipped(str(states), "states"))
    ref_tracks = pd.read_csv(shipped(str(tracks), "tracks"))
    rng = np.random.default_rng(root_seed)
    bouts = []
    for config, g in ref_states.groupby(SIZE_COLUMNS, sort=False):
        seeds = g["seed"].tolist()
        model = [model_tracks(*config, argos_seed=int(seeds[r % len(seeds)]),
                              seed=int(rng.integers(2**62)), every=None, **run)[1]
                 for r in range(runs)]  # fmt: skip
        model = np.array(model)[np.isfinite(model)]
        mean = float(model.mean()) if len(model) else math.nan
        sem = float(model.std(ddof=1) / math.sqrt(len(model))) if len(model) > 1 else math.nan
        bouts.append((*config, float(g["mean_return_bout"].mean()), mean,
                      float(g["mean_return_bout"].sem()), sem))  # fmt: skip
    bout_table = pd.DataFrame(bouts, columns=[*SIZE_COLUMNS, "reference", "model", "sem_reference",
                                              "sem_model"])  # fmt: skip
    centre = load_arena("side").base_centre
    sampled = []
    for (*config, seed), _ in ref_tracks.groupby([*SIZE_COLUMNS, "seed"], sort=False):
        for _ in range(runs):
            frame, _ = model_tracks(*config, argos_seed=int(seed), seed=int(rng.integers(2**62)),
                                    **run)  # fmt: skip
            sampled.append(frame.assign(seed=f"{seed}/{len(sampled)}"))
    ref_times = homing_times(ref_tracks, centre, by_origin=by_origin)
    mod_times = homing_times(pd.concat(sampled, ignore_index=True), centre, by_origin=by_origin)
    on = [*SIZE_COLUMNS, "bin", *(["origin"] if by_origin else [])]
    times = ref_times.merge(mod_times, on=on, suffixes=("_reference", "_model"))
    for table, (a, b) in ((bout_table, ("reference", "model")),
                          (times, ("mean_reference", "mean_model"))):  # fmt: skip
        table["relative"] = table[b] / table[a] - 1.0
    return bout_table, times


def _wilson(events, trials) -> tuple:
    """A binomial rate and its Wilson 95 % interval (element-wise on arrays)."""
    p, z = events / trials, 1.959963984540054
    centre = (p + z * z / (2 * trials)) / (1 + z * z / trials)
    half = z * np.sqrt(p * (1 - p) / trials + z * z / (4 * trials**2)) / (1 + z * z / trials)
    return p, centre - half, centre + half


#: :func:`light_exposure`'s classes of a returning robot's sample.
EXPOSURE = ("lit", "hidden", "out of range")


def _in_model_terms(tracks: pd.DataFrame) -> pd.DataFrame:
    """Tracks with the model's state names and robot indices (ARGoS's ``fb3``: 3)."""
    robot = tracks["robot"].astype(str).str.lstrip("fb").astype(int)
    return tracks.assign(state=tracks["state"].map(MODEL_STATE), robot=robot)


def _exposure(frame: pd.DataFrame, probe, every: int) -> tuple[pd.DataFrame, int]:
    """One tracked run's returning samples, classed (:data:`EXPOSURE`), and its homecomings.

    ``frame``: the run's tracks (:func:`_in_model_terms`); ``probe``: a model on its layout,
    into which each sample's positions go to read its light sensors. ``progress``: the
    distance gained toward the light per tick until the next sample, if that is returning.
    """
    light = probe.layout.lights[0]
    (lx, ly), rise2 = light.position, (light.height - probe.robot.light.ring_height) ** 2
    frame = frame.sort_values(["tick", "robot"])
    rows = []
    for tick, g in frame.groupby("tick", sort=True):
        back = g[g["state"] == "returning"]
        if back.empty:
            continue
        probe.positions[g["robot"].to_numpy()] = g[["x", "y"]].to_numpy()
        probe.sensors.begin_tick()
        idx = back["robot"].to_numpy()
        seen = probe.sensors.light(idx).max(axis=1) > 0
        dist = np.hypot(back["x"].to_numpy() - lx, back["y"].to_numpy() - ly)
        far = np.sqrt(dist**2 + rise2) / light.intensity > probe.robot.light.max_distance
        cls = np.where(seen, EXPOSURE[0], np.where(far, EXPOSURE[2], EXPOSURE[1]))
        rows.append(pd.DataFrame({"robot": idx, "tick": tick, "cls": cls, "dist": dist}))
    out = pd.concat(rows, ignore_index=True).sort_values(["robot", "tick"])
    following = out.groupby("robot")[["tick", "dist"]].shift(-1)
    steps = following["tick"] - out["tick"]
    out["progress"] = ((out["dist"] - following["dist"]) / steps).where(steps == every)
    by_robot = frame.sort_values(["robot", "tick"])
    before = by_robot.groupby("robot")["state"].shift()
    return out, int(((before == "returning") & (by_robot["state"] == "resting")).sum())


def _tracked(tracks: str | Path, runs: int, root_seed: int, run: dict, detail=None):
    """The returning samples of a tracks file and of model runs on its layouts, classed.

    :func:`_exposure` of each tracked run and of ``runs`` model runs on its layout, with
    the columns ``detail(frame, samples, probe, every)`` adds; yields ``(configuration,
    source, every, homecomings, samples)``, pooled over a configuration's tracked runs.
    """
    ref_tracks = pd.read_csv(shipped(str(tracks), "tracks"))
    rng = np.random.default_rng(root_seed)
    parts = []
    for (*config, seed), ref in ref_tracks.groupby([*SIZE_COLUMNS, "seed"], sort=False):
        every = int(np.diff(np.sort(ref["tick"].unique())).min())
        probe = RunConfig(robots=config[0], cluster_size=config[1], boxes=config[2],
                          argos_seed=int(seed), **run).build(0)  # fmt: skip
        models = [model_tracks(*config, argos_seed=int(seed), seed=int(rng.integers(2**62)),
                               every=every, **run)[0] for _ in range(runs)]  # fmt: skip
        for source, t in [("reference", ref), *(("model", m) for m in models)]:
            frame = _in_model_terms(t)
            samples, homes = _exposure(frame, probe, every)
            if detail is not None:
                samples = detail(frame, samples, probe, every)
            parts.append((*config, source, every, homes, samples))
    for (*config, source), group in pd.DataFrame(parts).groupby([0, 1, 2, 3], sort=False):
        yield (config, source, int(group[4].iloc[0]), int(group[5].sum()),
               pd.concat(list(group[6]), ignore_index=True))  # fmt: skip


def light_exposure(tracks: str | Path = "study", runs: int = 4, root_seed: int = 1,
                   **run: Any) -> pd.DataFrame:  # fmt: skip
    """How returning robots see the light, model against reference, on the tracked layouts.

    Every returning sample of the tracks, and of ``runs`` model runs on each tracked
    layout, is classed by the model's own light sensors (:data:`EXPOSURE`; docs/model.md
    §10). One row per configuration and source: the homecomings; per homecoming, the
    returning ticks in each class; the hidden share of the returning samples; the mean
    progress toward the light (mm per tick) while lit and while hidden.
    """
    rows = []
    for config, source, every, homes, samples in _tracked(tracks, runs, root_seed, run):
        count = samples["cls"].value_counts()
        per = {f"ticks {c}": every * int(count.get(c, 0)) / homes if homes else math.nan
               for c in EXPOSURE}  # fmt: skip
        progress = samples.groupby("cls")["progress"].mean() * 1000.0
        rows.append({**dict(zip(SIZE_COLUMNS, config, strict=True)), "source": source,
                     "homecomings": homes, **per,
                     "hidden share": float(count.get("hidden", 0)) / len(samples),
                     "progress lit": float(progress.get("lit", math.nan)),
                     "progress hidden": float(progress.get("hidden", math.nan))})  # fmt: skip
    return pd.DataFrame(rows)


#: Gaps (m) within which :func:`returning_contacts` counts a returning robot as touching
#: another robot or a landmark (between the two bodies), or a box or a wall.
TOUCH_GAP = {"robot": 0.005, "static": 0.002}


def _touching(frame: pd.DataFrame, samples: pd.DataFrame, layout, radius: float) -> np.ndarray:
    """What each of :func:`_exposure`'s ``samples`` touches, within :data:`TOUCH_GAP`.

    ``robot:<the nearest body's state>`` (``landmark`` for a landmark) before ``box``,
    before ``wall``, else ``free``; ``frame`` holds every robot's samples.
    """
    import shapely

    boxes = shapely.union_all(list(layout.obstacles)) if len(layout.obstacles) else None
    wall = layout.interior.exterior
    marks = np.asarray(layout.landmarks, dtype=float).reshape(-1, 2)
    by_tick = {tick: g for tick, g in frame.groupby("tick", sort=False)}
    out = np.empty(len(samples), dtype=object)
    for tick, rows in samples.groupby("tick", sort=False):
        g = by_tick[tick]
        bodies = np.vstack([g[["x", "y"]].to_numpy(), marks])
        states = np.concatenate([g["state"].to_numpy(dtype=object), ["landmark"] * len(marks)])
        at = pd.Index(g["robot"]).get_indexer(rows["robot"])
        xy = bodies[at]
        gap = np.linalg.norm(xy[:, None, :] - bodies[None, :, :], axis=2)
        gap[np.arange(len(at)), at] = np.inf
        nearest = gap.argmin(axis=1)
        gap = gap[np.arange(len(at)), nearest] - 2.0 * radius
        points = shapely.points(xy[:, 0], xy[:, 1])
        box = shapely.distance(boxes, points) - radius if boxes is not None else np.inf
        side = shapely.distance(wall, points) - radius
        what = np.where(box < TOUCH_GAP["static"], "box",
                        np.where(side < TOUCH_GAP["static"], "wall", "free"))  # fmt: skip
        robots = np.char.add("robot:", states[nearest].astype(str))
        out[rows.index.to_numpy()] = np.where(gap < TOUCH_GAP["robot"], robots, what)
    return out


def returning_contacts(tracks: str | Path = "study", runs: int = 4, root_seed: int = 1,
                       **run: Any) -> pd.DataFrame:  # fmt: skip
    """What returning robots touch, and how fast they go home meanwhile, model against reference.

    The samples of :func:`light_exposure`, classed also by what they touch
    (:func:`_touching`). One row per configuration, source, contact and light class:
    ``samples``, ``share``, ``ticks per homecoming``, and, over the samples whose next one
    is returning too, ``progress`` toward the light, ``speed`` (mm per tick) and
    ``still`` (the share moving less than 0.2 mm per tick).
    """

    def contacts(frame, samples, probe, every):
        samples = samples.reset_index(drop=True)
        xy = frame.set_index(["robot", "tick"])[["x", "y"]]
        here = xy.loc[list(zip(samples["robot"], samples["tick"], strict=True))].to_numpy()
        later = list(zip(samples["robot"], samples["tick"] + every, strict=True))
        there = xy.reindex(later).to_numpy()
        samples["speed"] = np.where(samples["progress"].notna(),
                                    np.hypot(*(there - here).T) / every, np.nan)  # fmt: skip
        samples["touching"] = _touching(frame, samples, probe.layout, probe.robot.radius)
        return samples

    rows = []
    for config, source, every, homes, samples in _tracked(tracks, runs, root_seed, run,
                                                          contacts):  # fmt: skip
        for (touching, cls), s in samples.groupby(["touching", "cls"], sort=True):
            moved = s.dropna(subset=["progress"])
            rows.append({**dict(zip(SIZE_COLUMNS, config, strict=True)), "source": source,
                         "touching": touching, "light": cls, "samples": len(s),
                         "share": len(s) / len(samples),
                         "ticks per homecoming": every * len(s) / homes if homes else math.nan,
                         "progress": float(moved["progress"].mean()) * 1000.0,
                         "speed": float(moved["speed"].mean()) * 1000.0,
                         "still": float((moved["speed"] < 2e-4).mean())})  # fmt: skip
    return pd.DataFrame(rows)


def give_up_rates(states: pd.DataFrame, model: pd.DataFrame, ticks: int,
                  rng: np.random.Generator | None = None,
                  resamples: int = 2000) -> dict:  # fmt: skip
    """Give-ups per exploring tick, pooled over every run, with Wilson 95 % intervals.

    A run's exploring ticks: ``frac_exploring`` (model: ``share_exploring``) x robots x
    ``ticks``. With ``rng``, ``"identical_within"`` is the noise floor of ``"within"``: in
    how many of ``resamples`` binomial draws of both sides at the pooled rate the model's
    rate lands inside the reference's interval.
    """
    events = (float(states["give_ups"].sum()), float(model["n_exploring_to_returning"].sum()))
    trials = (float((states["frac_exploring"] * states["robots"]).sum() * ticks),
              float((model["share_exploring"] * model["robots"]).sum() * ticks))  # fmt: skip
    ref, mod = (tuple(map(float, _wilson(e, n))) for e, n in zip(events, trials, strict=True))
    out = {"reference": ref, "model": mod, "within": ref[1] <= mod[0] <= ref[2],
           "p_value": _two_rates_p(*ref, *mod)}  # fmt: skip
    if rng is not None:
        pooled = sum(events) / sum(trials)
        n_ref, n_mod = (round(n) for n in trials)
        _, lo, hi = _wilson(rng.binomial(n_ref, pooled, resamples).astype(float), n_ref)
        m = rng.binomial(n_mod, pooled, resamples) / n_mod
        out["identical_within"] = float(np.mean((lo <= m) & (m <= hi)))
    return out


def _two_rates_p(r, rlo, rhi, m, mlo, mhi) -> float:
    """Two-sided p of a z test that two rates are equal, from their 95 % intervals."""
    from scipy.stats import norm

    se = math.hypot((rhi - rlo) / 3.919927969080108, (mhi - mlo) / 3.919927969080108)
    return float(2 * norm.sf(abs(m - r) / se)) if se > 0 else math.nan
