"""``swarm-abm report``: the study's results table and figures from a results store.

The table has one row per configuration (robots, cluster size, boxes, and any
other parameter that varies in the results, e.g. the walk): the number of runs,
the four worst-case exploration times (for each rank, the latest time over the
runs, :func:`swarm_abm.metrics.worst_case`), the worst-case goodness, and the
mean goodness with its 95 % percentile bootstrap interval. The figures are the
study's: E(t) step plots comparing swarm sizes in each configuration (mean over
runs, solid, and worst case, dashed), goodness bars per configuration for each
cluster size, and a heatmap of mean goodness over robots x boxes per cluster
size. ``by`` names the axis the figures compare (swarm size by default; any
column, e.g. ``walk``). Results whose runs vary one kind of noise at a time
(the ``noise`` column, e.g. the shipped ``noise`` experiment) also get
``goodness_noise``: mean goodness against the level of each kind of noise.

Only runs that finished count; a run stored with an error is left out (and
counted in :attr:`Report.failed`).
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from swarm_abm.errors import SwarmConfigError
from swarm_abm.experiment import PARAMETERS
from swarm_abm.metrics import bootstrap_ci, explored_curve, summarise_runs
from swarm_abm.outputs import make_output_dir

#: The study's configuration axes, in the table's order.
CONFIG_AXES = ("robots", "cluster_size", "boxes")
#: Other parameters of a run (state-machine numbers included): a column of the table
#: whenever it varies in the results.
OTHER_AXES = tuple(name for name in PARAMETERS if name not in CONFIG_AXES)
#: Headers of the Markdown table that are not their column's name.
HEADERS = {"cluster_size": "cluster size"}
#: The columns of a results table that hold what was measured, not the configuration.
_MEASURES = re.compile(r"runs|worst_goodness|worst_t\d+|mean_.*", re.DOTALL)


def time_columns(frame: pd.DataFrame) -> list[str]:
    """``t1..tM`` in order."""
    cols = [c for c in frame.columns if re.fullmatch(r"t\d+", str(c))]
    return sorted(cols, key=lambda c: int(c[1:]))


def finished_runs(frame: pd.DataFrame) -> pd.DataFrame:
    """The runs that finished (no error), with missing labels filled in for grouping."""
    if "error" in frame.columns:
        frame = frame[frame["error"].isna()]
    frame = frame.copy()
    for column in ("walk", "controller"):
        if column in frame.columns:
            frame[column] = frame[column].astype(object).where(frame[column].notna(), "default")
    return frame.reset_index(drop=True)


def group_keys(frame: pd.DataFrame, by: str | None = None) -> list[str]:
    """The columns that define a configuration: ``by``, other varying parameters, the study's.

    Raises:
        SwarmConfigError: if ``by`` is not a column of the results.

    """
    if by is not None and by not in frame.columns:
        columns = [c for c in (*CONFIG_AXES, *OTHER_AXES) if c in frame.columns]
        allowed = ", ".join(columns) + ", or any other column"
        raise SwarmConfigError("not a column of the results", key="--by", value=by, allowed=allowed)
    varying = [c for c in OTHER_AXES if c in frame.columns and frame[c].nunique() > 1]
    extra = [by] if by is not None and by not in CONFIG_AXES else []
    return [*extra, *(c for c in varying if c not in extra), *CONFIG_AXES]


def _groups(frame: pd.DataFrame, keys: Sequence[str]):
    return frame.groupby(list(keys), sort=True, dropna=False)


def _times(group: pd.DataFrame) -> tuple[np.ndarray, int]:
    """A group's (runs, landmarks) exploration times and its horizon."""
    cols = [c for c in time_columns(group) if group[c].notna().all()]
    horizons = group["ticks"].unique()
    if len(horizons) != 1:  # cannot happen when ticks is a group key whenever it varies
        raise SwarmConfigError(
            "runs of one configuration with different horizons", key="ticks", value=sorted(horizons)
        )
    return group[cols].to_numpy(dtype=float), int(horizons[0])


def results_table(frame: pd.DataFrame, by: str | None = None, seed: int = 0) -> pd.DataFrame:
    """One row per configuration: runs, worst-case times and goodness, mean goodness [95 % CI].

    Args:
        frame: stored runs (failed runs are left out).
        by: a column to group by besides the configuration (e.g. ``walk``).
        seed: seed of the bootstrap (the same seed gives the same intervals).

    """
    runs = finished_runs(frame)
    keys = group_keys(runs, by)
    rows = []
    for values, group in _groups(runs, keys):
        times, horizon = _times(group)
        summary = summarise_runs(times, horizon)
        g = summary.goodness
        lo, hi = bootstrap_ci(g, np.random.default_rng(seed)) if len(g) > 1 else (math.nan,) * 2
        row = dict(zip(keys, values, strict=True), runs=summary.n_runs)
        row.update({f"worst_t{i + 1}": int(t) for i, t in enumerate(summary.worst_times)})
        row.update(worst_goodness=summary.worst_goodness, mean_goodness=summary.mean_goodness)
        row.update(mean_goodness_lo=lo, mean_goodness_hi=hi, ticks=horizon)
        rows.append(row)
    table = pd.DataFrame(rows)
    if "ticks" not in keys and not table.empty:
        table = table.drop(columns="ticks")
    return table


def to_markdown(table: pd.DataFrame) -> str:
    """The table as Markdown: times in ticks, goodness to three decimals."""
    worst = [c for c in table.columns if re.fullmatch(r"worst_t\d+", c)]
    keys = _keys(table)
    head = [HEADERS.get(k, k) for k in keys] + ["runs"] + [f"worst t{c[7:]}" for c in worst]
    head += ["worst-case goodness", "mean goodness [95 % CI]"]
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    for r in table.to_dict("records"):
        lo, hi = r["mean_goodness_lo"], r["mean_goodness_hi"]
        ci = "" if math.isnan(lo) else f" [{lo:.3f}, {hi:.3f}]"
        cells = [str(r[k]) for k in keys] + [str(r["runs"])] + [str(r[c]) for c in worst]
        cells += [f"{r['worst_goodness']:.3f}", f"{r['mean_goodness']:.3f}{ci}"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


# ---------------------------------------------------------------- figures


def _keys(table: pd.DataFrame) -> list[str]:
    """The columns of a results table that say its configuration (not what was measured)."""
    return [c for c in table.columns if not _MEASURES.fullmatch(c)]


def _series(table: pd.DataFrame) -> list[str]:
    """The table's key columns beyond the study's axes (``by``, other varying parameters)."""
    return [c for c in _keys(table) if c not in CONFIG_AXES]


def _label(keys: Sequence[str], values: Sequence) -> str:
    names = {"cluster_size": "N"}
    return ", ".join(f"{names.get(k, k)} = {v}" for k, v in zip(keys, values, strict=True))


def _figure(panels: int, width: float = 4.6, height: float = 3.4, cols: int = 3):
    from matplotlib.figure import Figure  # no pyplot: leaves the user's backend alone

    cols = max(1, min(cols, panels))
    rows = max(1, math.ceil(panels / cols))
    fig = Figure(figsize=(width * cols, height * rows))
    axes = fig.subplots(rows, cols, squeeze=False).ravel()
    for ax in axes[panels:]:
        ax.axis("off")
    return fig, axes


def save_figure(fig, stem: str | Path) -> list[Path]:
    """Write ``fig`` as ``stem.png`` and ``stem.svg``."""
    paths = [Path(stem).with_suffix(suffix) for suffix in (".png", ".svg")]
    for path in paths:
        fig.savefig(path, dpi=110)
    return paths


def _et_axes(ax, heading: str, landmarks: int, **legend) -> None:
    """An E(t) panel's title, axes and legend (``legend``: the legend's keywords)."""
    ax.set_title(heading, fontsize=9)
    ax.set(xlabel="tick", ylabel="landmarks explored E(t)", ylim=(0, landmarks + 0.2))
    ax.legend(loc="upper left", **legend)


def curves_figure(frame: pd.DataFrame, by: str | None = None):
    """E(t) per configuration, one line per value of ``by`` (swarm size by default).

    Solid: the mean of E(t) over runs; dashed: the worst case's E(t).
    """
    runs = finished_runs(frame)
    line = by or "robots"
    keys = [k for k in group_keys(runs, by) if k != line]  # two of the study's axes at least
    panels = list(_groups(runs, keys))
    fig, axes = _figure(len(panels))
    colours = {v: f"C{i}" for i, v in enumerate(sorted(runs[line].unique(), key=str))}
    for ax, (values, panel) in zip(axes, panels, strict=False):
        for value, group in panel.groupby(line, sort=True):
            times, horizon = _times(group)
            t = np.arange(horizon + 1)
            mean = np.mean([explored_curve(row, horizon) for row in times], axis=0)
            worst = explored_curve(summarise_runs(times, horizon).worst_times, horizon)
            colour = colours[value]
            ax.step(t, mean, where="post", color=colour, label=f"{line} {value} (n={len(times)})")
            ax.step(t, worst, where="post", color=colour, linestyle="--", linewidth=1)
        legend = {"title": "solid: mean, dashed: worst case", "title_fontsize": 7}
        _et_axes(ax, _label(keys, values), times.shape[1], fontsize=7, **legend)
    fig.tight_layout()
    return fig


def bars_figure(table: pd.DataFrame):
    """Goodness per configuration, one panel per cluster size.

    Bars: mean goodness with its 95 % interval; crosses: worst-case goodness. The
    bars of one configuration are coloured by ``by`` (and other varying parameters).
    """
    hue = _series(table)
    sizes = sorted(table["cluster_size"].unique())
    fig, axes = _figure(len(sizes), width=6.0, height=3.6, cols=2)
    hues = sorted(set(table[hue].itertuples(index=False, name=None))) if hue else [()]
    width = 0.8 / len(hues)
    for ax, size in zip(axes, sizes, strict=False):
        block = table[table["cluster_size"] == size]
        configs = sorted(set(zip(block["robots"], block["boxes"], strict=True)))
        index = {config: i for i, config in enumerate(configs)}
        for h, value in enumerate(hues):
            part = block[(block[hue] == pd.Series(value, index=hue)).all(axis=1)] if hue else block
            pos = np.array([index[c] for c in zip(part["robots"], part["boxes"], strict=True)])
            if len(pos) == 0:
                continue
            mean = part["mean_goodness"].to_numpy()
            err = np.vstack([mean - part["mean_goodness_lo"], part["mean_goodness_hi"] - mean])
            x, label = pos + (h - (len(hues) - 1) / 2) * width, _label(hue, value) or None
            ax.bar(x, mean, width, yerr=np.nan_to_num(err), capsize=2, color=f"C{h}", label=label)
            ax.plot(x, part["worst_goodness"], "kx", markersize=5)
        ax.set_xticks(range(len(configs)), [f"{r} rob.\n{b} boxes" for r, b in configs], fontsize=7)
        ax.set(ylim=(0, 1), ylabel="goodness")
        ax.set_title(f"cluster size N = {size} (bars: mean, 95 % CI; x: worst case)", fontsize=9)
        if hue:
            ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def heatmap_figure(table: pd.DataFrame):
    """Mean goodness over robots x boxes, one panel per cluster size (and ``by`` value)."""
    hue = _series(table)
    panels = list(_groups(table, [*hue, "cluster_size"]))
    fig, axes = _figure(len(panels), width=4.0, height=3.4, cols=3)
    image = None
    for ax, (values, block) in zip(axes, panels, strict=False):
        wide = block.pivot_table(index="robots", columns="boxes", values="mean_goodness")
        grid = wide.to_numpy()
        image = ax.imshow(grid, vmin=0, vmax=1, cmap="viridis", origin="lower", aspect="auto")
        ax.set_xticks(range(len(wide.columns)), [str(c) for c in wide.columns])
        ax.set_yticks(range(len(wide.index)), [str(r) for r in wide.index])
        ax.set(xlabel="boxes", ylabel="robots")
        for (i, j), v in np.ndenumerate(grid):
            if not math.isnan(v):
                colour = "white" if v < 0.5 else "black"
                ax.text(j, i, f"{v:.2f}", ha="center", va="center", fontsize=8, color=colour)
        ax.set_title(_label([*hue, "cluster_size"], values) + ": mean goodness", fontsize=9)
    if image is not None:
        fig.colorbar(image, ax=list(axes[: len(panels)]), shrink=0.8)
        fig.set_layout_engine("compressed")
    return fig


@dataclass
class Report:
    """A results table, its Markdown, and the files written."""

    table: pd.DataFrame
    markdown: str
    failed: int = 0
    files: list[Path] = field(default_factory=list)


def noise_figure(table: pd.DataFrame):
    """Mean goodness [95 % CI] against each kind of noise's level, from no noise; or None.

    One line per setting (``proximity.noise_level``, ...) of the table's runs that set
    one noise setting each, starting from the runs without noise (level 0).
    """
    if "noise" not in table or table["noise"].nunique() < 2:
        return None
    from swarm_abm.noise import NONE, parse_noise

    lines: dict[str, list[tuple[float, pd.Series]]] = {}
    base = [row for _, row in table.iterrows() if row["noise"] == NONE]
    for _, row in table.iterrows():
        given = parse_noise(str(row["noise"])).given
        if len(given) == 1:
            (device, name), value = given[0]
            lines.setdefault(f"{device}.{name}", []).append((value, row))
    if not lines:
        return None
    fig, axes = _figure(len(lines), width=3.6, height=3.0, cols=min(len(lines), 4))
    for ax, (kind, points) in zip(axes, lines.items(), strict=False):
        points = sorted([(0.0, r) for r in base[:1]] + points, key=lambda p: p[0])
        x = [p[0] for p in points]
        y = np.array([p[1]["mean_goodness"] for p in points])
        lo = np.array([p[1]["mean_goodness_lo"] for p in points])
        hi = np.array([p[1]["mean_goodness_hi"] for p in points])
        ax.errorbar(x, y, yerr=[y - lo, hi - y], marker="o", capsize=3)
        ax.set_title(kind, fontsize=9)
        ax.set(xlabel="level", ylim=(0, 1), ylabel="mean goodness (95 % CI)")
        ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def make_report(frame: pd.DataFrame, out_dir: str | Path | None = None, by: str | None = None,
                seed: int = 0, *, source: str | None = None) -> Report:  # fmt: skip
    """The table (and, with ``out_dir``, results.md, results.csv and the figures).

    ``source``: where ``frame`` was read (named by the errors). ``out_dir`` is created
    once the table is made, so that bad input leaves no folder behind.

    Raises:
        SwarmConfigError: if there is no finished run, or ``by`` is not a column.

    """
    failed = int(frame["error"].notna().sum()) if "error" in frame.columns else 0
    runs = finished_runs(frame)
    missing = [c for c in (*CONFIG_AXES, "ticks") if c not in runs.columns]
    if runs.empty or missing or not time_columns(runs):
        problem = "no finished run in the results" if runs.empty else "not a results table"
        value = (f"{failed} failed runs" if failed else "no run") if runs.empty else (
            f"missing {', '.join(missing) or 't1..tM'}")  # fmt: skip
        raise SwarmConfigError(problem, source=source, key=None if source else "RESULTS",
                               value=value, allowed="a store written by swarm-abm sweep or "
                               "compare, or a results table they wrote")  # fmt: skip
    table = results_table(runs, by, seed)
    report = Report(table, to_markdown(table), failed)
    if out_dir is not None:
        out = make_output_dir(Path(out_dir))
        (out / "results.md").write_text(report.markdown + "\n")
        table.to_csv(out / "results.csv", index=False)
        report.files = [out / "results.md", out / "results.csv"]
        report.files += save_figure(curves_figure(runs, by), out / "et")
        report.files += save_figure(bars_figure(table), out / "goodness_bars")
        report.files += save_figure(heatmap_figure(table), out / "goodness_heatmap")
        noise = noise_figure(table)
        if noise is not None:
            report.files += save_figure(noise, out / "goodness_noise")
    return report


__all__ = [
    "Report",
    "finished_runs",
    "group_keys",
    "make_report",
    "bars_figure",
    "curves_figure",
    "heatmap_figure",
    "noise_figure",
    "results_table",
    "save_figure",
    "to_markdown",
]
