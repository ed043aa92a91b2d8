"""``swarm-abm compare``: exploration walks on paired seeds, with statistics and a figure.

Every walk runs in every grid cell (arena × robots × cluster size × boxes) on
the same seeds (:func:`swarm_abm.sweep.paired_seeds`), so two walks meet the
same arenas, boxes and start poses, and their goodness can be compared run by
run with a paired test (Wilcoxon signed-rank; Holm-adjusted over the pairs of
a cell).

:func:`compare` is the whole command as a library function: it runs the walks
as a sweep into a results store (:func:`swarm_abm.sweep.run_sweep`: resumable,
on local processes or a Dask cluster) and returns a :class:`Comparison` with
the per-run frame, the summary, the paired tests and ``write(dir)``; the
package root exports it: ``swarm_abm.compare(["levy", "ballistic"])``.
"""

from __future__ import annotations

import itertools
import json
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import pandas as pd

from swarm_abm import __version__, defaults, sweep
from swarm_abm.errors import SwarmConfigError
from swarm_abm.metrics import bootstrap_ci, explored_curve
from swarm_abm.report import _et_axes, _figure, time_columns
from swarm_abm.runner import RunConfig
from swarm_abm.sweep import (
    Job,
    RunsFailedError,
    SweepInterrupted,
    SweepOutcome,
    SweepResult,
    check_compare_store,
    run_sweep,
)

#: The run parameters a comparison's grid varies: every combination of their values is a cell.
GRID = ("arena", "robots", "cluster_size", "boxes")


def cell_label(cell: RunConfig) -> str:
    """A grid cell's short label: ``side, 30 robots, N=3, 10 boxes``."""
    return f"{cell.arena}, {cell.robots} robots, N={cell.cluster_size}, {cell.boxes} boxes"


def make_jobs(walks: Sequence[str], cells: Sequence[RunConfig], replicates: int,
              root: int) -> list[Job]:  # fmt: skip
    """Every (cell, replicate, walk) run, walks paired on the cell's seeds (sweep.make_jobs)."""
    return sweep.make_jobs([{w: replace(cell, walk=w) for w in walks} for cell in cells],
                           replicates, root)  # fmt: skip


def _labelled(row: dict, job: Job, root: int) -> dict:
    """A run's row with the comparison's labels: walk (``variant``), cell, replicate, root."""
    return dict(row, variant=job.variant, cell=job.cell, replicate=job.replicate, root_seed=root)


def results_frame(result: SweepResult, root: int) -> pd.DataFrame:
    """One row per finished run: labels, seed, configuration and metrics."""
    return pd.DataFrame([_labelled(record.row(), job, root) for job, record in result.records])


def _times(frame: pd.DataFrame) -> np.ndarray:
    return frame[time_columns(frame)].to_numpy(dtype=float)


def summary_table(frame: pd.DataFrame, rng: np.random.Generator) -> pd.DataFrame:
    """Per cell and walk: goodness (mean, median, 95 % bootstrap CIs), times, coverage."""
    rows = []
    for (cell, variant), group in frame.groupby(["cell", "variant"], sort=False):
        g = group["goodness"].to_numpy()
        times = _times(group)
        horizon = int(group["ticks"].iloc[0])
        lo, hi = bootstrap_ci(g, rng) if len(g) > 1 else (math.nan, math.nan)
        mlo, mhi = bootstrap_ci(g, rng, statistic=np.median) if len(g) > 1 else (math.nan,) * 2
        row = {"cell": cell, "walk": variant, "runs": len(g), "mean_goodness": g.mean(),
               "mean_lo": lo, "mean_hi": hi, "median_goodness": float(np.median(g)),
               "median_lo": mlo, "median_hi": mhi,
               "never_explored": float((times >= horizon).sum(axis=1).mean()),
               "coverage": float(group["coverage"].mean())}  # fmt: skip
        row.update({f"mean_t{i + 1}": float(col.mean()) for i, col in enumerate(times.T)})
        rows.append(row)
    return pd.DataFrame(rows)


#: The columns of :func:`paired_tests` (a comparison with no pair of walks has them too).
TEST_COLUMNS = ("cell", "walk_a", "walk_b", "pairs", "median_difference", "statistic",
                "p_value", "p_holm")  # fmt: skip


def paired_tests(frame: pd.DataFrame) -> pd.DataFrame:
    """Wilcoxon signed-rank test of goodness for each pair of walks in each cell."""
    from scipy.stats import wilcoxon

    rows = []
    if frame.empty:  # nothing finished (an interrupted or failed comparison)
        return pd.DataFrame(columns=list(TEST_COLUMNS))
    for cell, group in frame.groupby("cell", sort=False):
        wide = group.pivot(index="replicate", columns="variant", values="goodness").dropna()
        walks = list(dict.fromkeys(group["variant"]))
        cell_rows = []
        for a, b in itertools.combinations(walks, 2):
            d = wide[a].to_numpy() - wide[b].to_numpy()
            if len(d) == 0 or np.all(d == 0):
                stat, p = math.nan, 1.0
            else:
                res = wilcoxon(wide[a], wide[b])
                stat, p = float(res.statistic), float(res.pvalue)
            cell_rows.append({"cell": cell, "walk_a": a, "walk_b": b, "pairs": len(d),
                              "median_difference": float(np.median(d)) if len(d) else math.nan,
                              "statistic": stat, "p_value": p})  # fmt: skip
        # Holm's step-down adjustment over the pairs of this cell
        order = np.argsort([r["p_value"] for r in cell_rows])
        running = 0.0
        for rank, i in enumerate(order):
            running = max(running, min(1.0, (len(cell_rows) - rank) * cell_rows[i]["p_value"]))
            cell_rows[i]["p_holm"] = running
        rows.extend(cell_rows)
    return pd.DataFrame(rows, columns=list(TEST_COLUMNS))


def format_summary(summary: pd.DataFrame, tests: pd.DataFrame, cells: Sequence[RunConfig]) -> str:
    """The tables as text, one block per cell."""
    if summary.empty:
        return "no run finished"
    out = []
    for c, cell in enumerate(cells):
        block = summary[summary["cell"] == c]
        if block.empty:
            continue
        t_cols = [k for k in block.columns if k.startswith("mean_t")]
        head = ["walk", "runs", "mean goodness [95% CI]", "median [95% CI]", "never expl.",
                "coverage"] + [f"mean t{k[6:]}" for k in t_cols]  # fmt: skip
        lines = [[r["walk"], str(r["runs"]), _with_ci(r, "mean"), _with_ci(r, "median"),
                  f"{r['never_explored']:.2f}", f"{r['coverage']:.3f}",
                  *(f"{r[k]:.0f}" for k in t_cols)] for _, r in block.iterrows()]  # fmt: skip
        out += [f"\n{cell_label(cell)}", format_rows(head, lines)]
        pairs = tests[tests["cell"] == c]
        if not pairs.empty:
            out.append("paired Wilcoxon signed-rank test of goodness (Holm-adjusted):")
            rows = [[f"{r['walk_a']} vs {r['walk_b']}", str(r["pairs"]),
                     f"{r['median_difference']:+.3f}", f"{r['p_value']:.3g}",
                     f"{r['p_holm']:.3g}"] for _, r in pairs.iterrows()]  # fmt: skip
            out.append(format_rows(["pair", "pairs", "median diff", "p", "p (Holm)"], rows))
    return "\n".join(out)


def _with_ci(row: pd.Series, stat: str) -> str:
    """``0.512 [0.480, 0.544]``: a summary's mean or median goodness with its interval."""
    return f"{row[stat + '_goodness']:.3f} [{row[stat + '_lo']:.3f}, {row[stat + '_hi']:.3f}]"


def format_rows(head: list[str], rows: list[list[str]]) -> str:
    """A plain-text table: a header, a rule, and one line per row, columns aligned."""
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(head)]
    fmt = "  ".join(f"{{:<{w}}}" for w in widths)
    return "\n".join([fmt.format(*head), fmt.format(*("-" * w for w in widths))]
                     + [fmt.format(*r) for r in rows])  # fmt: skip


def plot_curves(frame: pd.DataFrame, cells: Sequence[RunConfig], path) -> None:
    """Mean E(t) per walk with a 95 % band (normal approximation), one panel per cell."""
    used = [c for c in range(len(cells)) if (frame["cell"] == c).any()]
    fig, axes = _figure(len(used), width=5.0, height=3.6)
    for ax, c in zip(axes, used, strict=False):
        group = frame[frame["cell"] == c]
        horizon = int(group["ticks"].iloc[0])
        t = np.arange(horizon + 1)
        for variant, runs in group.groupby("variant", sort=False):
            times = _times(runs)
            curves = np.array([explored_curve(tt, horizon, explored=tt < horizon) for tt in times])
            mean = curves.mean(axis=0)
            half = 1.96 * curves.std(axis=0, ddof=1) / math.sqrt(len(curves)) if len(curves) > 1 \
                else np.zeros_like(mean)  # fmt: skip
            ax.step(t, mean, where="post", label=f"{variant} (n={len(curves)})")
            ax.fill_between(t, mean - half, mean + half, step="post", alpha=0.25)
        _et_axes(ax, cell_label(cells[c]), times.shape[1], fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


# ---------------------------------------------------------------- the library function


@dataclass
class Comparison:
    """What :func:`compare` found.

    Attributes:
        walks: the walks compared, in their canonical spelling.
        cells: the grid cells, each the (resolved) configuration its walks replace the walk of.
        root_seed: root of every seed (give it again to resume or repeat).
        seeds: paired seeds per cell.
        frame: one row per finished run (the store's columns, labelled by this comparison).
        summary: per cell and walk: goodness with 95 % intervals, times, coverage.
        tests: the paired Wilcoxon tests, Holm-adjusted per cell.
        outcome: what the sweep did (runs already in the store, succeeded, failed).
        settings: ticks, join rule, controller and noise of every run.

    """

    walks: list[str]
    cells: list[RunConfig]
    root_seed: int
    seeds: int
    frame: pd.DataFrame
    summary: pd.DataFrame
    tests: pd.DataFrame
    outcome: SweepOutcome
    settings: dict = field(default_factory=dict)

    @property
    def complete(self) -> bool:
        """Every run finished, none failed and nobody interrupted."""
        return not self.outcome.failed and not self.outcome.interrupted

    def text(self) -> str:
        """The tables as text, one block per cell (what ``swarm-abm compare`` prints)."""
        return format_summary(self.summary, self.tests, self.cells)

    def write(self, out_dir, format: str = "csv") -> list[Path]:
        """Write results.csv (or .parquet), summary.csv, tests.csv, et.png and compare.json."""
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        results = out / f"results.{format}"
        written = []
        if not self.frame.empty:
            (self.frame.to_csv if format == "csv" else self.frame.to_parquet)(results, index=False)
            written.append(results)
        if self.summary.empty:
            return written
        self.summary.to_csv(out / "summary.csv", index=False)
        self.tests.to_csv(out / "tests.csv", index=False)
        plot_curves(self.frame, self.cells, out / "et.png")
        meta = {
            "version": __version__,
            "root_seed": self.root_seed,
            "walks": self.walks,
            "seeds": self.seeds,
            **self.settings,
            "cells": [{k: getattr(c, k) for k in GRID} for c in self.cells],
            "summary": self.summary.to_dict(orient="records"),
            "tests": self.tests.to_dict(orient="records"),
        }
        (out / "compare.json").write_text(json.dumps(meta, indent=2, default=float))
        return written + [out / n for n in ("summary.csv", "tests.csv", "et.png", "compare.json")]


def check_walks(walks: Sequence[str], controller: str | None = None) -> list[str]:
    """The walks in their canonical spelling; two or more, distinct, each fitting the controller.

    Raises:
        SwarmConfigError: on fewer than two walks, a walk given twice, an unknown
            name or a behaviour that is not a walk.

    """
    from swarm_abm.composition import load_composition, parse_walk

    uses = [parse_walk(w) for w in walks]
    labels = [use.label() for use in uses]
    given = {"key": "--walk", "value": list(walks)}
    if len(labels) < 2:
        raise SwarmConfigError(
            "compare needs at least two walks",
            **given,
            allowed="two or more walk names, e.g. --walk levy ballistic",
        )
    if len(set(labels)) < len(labels):
        raise SwarmConfigError("the same walk is given twice", **given, allowed="distinct walks")
    composition = load_composition(controller)
    for use in uses:  # each walk must fit the controller file before anything runs
        composition.with_walk(use)
    return labels


def stored_frame(store, jobs: Sequence[Job], root: int) -> pd.DataFrame:
    """The finished runs of ``jobs`` in ``store``, labelled with the jobs' cell and replicate."""
    from swarm_abm.store import run_key

    stored = store.read()
    if stored.empty:
        return pd.DataFrame()
    stored = stored[stored["error"].isna()].set_index("run_key", drop=False)
    rows = []
    for job in jobs:
        key = run_key(job.config, job.seed)
        if key in stored.index:
            rows.append(_labelled(stored.loc[key].to_dict(), job, root))
    return pd.DataFrame(rows).drop(columns="error", errors="ignore")


def compare(
    walks: Sequence[str],
    *,
    arena: Sequence[str] = (defaults.ARENA,),
    robots: Sequence[int] = (defaults.ROBOTS,),
    cluster_size: Sequence[int | None] = (None,),
    boxes: Sequence[int | None] = (None,),
    seeds: int = 20,
    root_seed: int | None = None,
    ticks: int | None = defaults.TICKS,
    join: str | None = None,
    controller: str | None = None,
    noise: str | None = None,
    store=None,
    force: bool = False,
    jobs: int | None = None,
    scheduler=None,
    progress: bool = True,
) -> Comparison:
    """Run every walk on the same seeds over a grid of cells, and compare them.

    Args:
        walks: two or more walks, ``NAME[:param=value,...]``.
        arena: arenas of the grid (every combination of the four is a cell).
        robots: swarm sizes of the grid.
        cluster_size: cluster sizes of the grid (None: the controller file's).
        boxes: box counts of the grid (None: the arena file's count).
        seeds: paired seeds per cell.
        root_seed: root of every seed (default: a fresh one, in the result).
        ticks: horizon of every run.
        join: join rule of every run (None: the controller's).
        controller: controller file of every run (None: the study's).
        noise: sensor and actuator noise of every run, as ``--noise``
            (``"proximity.noise_level=0.05,..."``; None: the controller file's).
        store: a results store folder (or :class:`~swarm_abm.store.ResultsStore`) the
            runs are written to and resumed from; None: a temporary one.
        force: run again the runs the store has finished.
        jobs: local worker processes (default: all cores).
        scheduler: a Dask scheduler address or client: run there instead.
        progress: show progress.

    Raises:
        SwarmConfigError: on bad input, before anything runs.
        RunsFailedError: some runs raised; its message names the walks whose runs
            failed and the first error, and its ``partial`` is the comparison of the
            runs that finished (they stay in ``store`` too: the same call resumes).
        SweepInterrupted: Ctrl-C; its ``partial`` compares the runs that finished.

    """
    import tempfile

    from swarm_abm.parameters import fresh_seed, resolve, run_config
    from swarm_abm.store import ResultsStore

    labels = check_walks(walks, controller)
    grid = {"arena": arena, "robots": robots, "cluster_size": cluster_size, "boxes": boxes}
    for name, values in grid.items():  # any iterable but a string: a list, range, array...
        if isinstance(values, str | bytes) or not isinstance(values, Iterable):
            raise SwarmConfigError(f"{name} is one of the grid's axes: a list of values",
                                   key=name, value=values, allowed="a list or tuple, e.g. "
                                   f"{name}=[{values!r}]")  # fmt: skip
        grid[name] = [v.item() if isinstance(v, np.generic) else v for v in values]
    base = run_config(ticks=ticks, join=join, controller=controller, noise=noise)
    cells = []
    for a, r, n, b in itertools.product(*grid.values()):
        cells.append(resolve(replace(base, arena=str(a), robots=r, cluster_size=n, boxes=b)))
    root = root_seed if root_seed is not None else fresh_seed()
    job_list = make_jobs(labels, cells, seeds, root)
    if store is not None and not isinstance(store, ResultsStore):
        check_compare_store(store)
    with tempfile.TemporaryDirectory(prefix="swarm-abm-compare-") as tmp:
        if not isinstance(store, ResultsStore):
            store = ResultsStore(tmp if store is None else store)
        try:
            outcome = run_sweep(job_list, store, root_seed=root, force=force, processes=jobs,
                                scheduler=scheduler, progress=progress)  # fmt: skip
        except SweepInterrupted as stop:
            outcome = stop.partial
        frame = stored_frame(store, job_list, root)
    rng = np.random.default_rng(root)
    summary = summary_table(frame, rng) if not frame.empty else pd.DataFrame()
    tests = paired_tests(frame)
    result = Comparison(labels, cells, root, seeds, frame, summary, tests, outcome,
                        {"ticks": base.ticks, "join": base.join, "controller": controller,
                         "noise": base.noise})  # fmt: skip
    where = (f"; the finished runs are in {store.path} (the same call resumes)"
             if str(store.path) != tmp
             else "") + "; this error's .partial compares the runs that finished"  # fmt: skip
    if outcome.interrupted:
        raise SweepInterrupted(result, f"interrupted: {outcome.summary()}{where}")
    if outcome.failed:
        raise RunsFailedError(outcome, result, where)
    return result
