"""``swarm-abm compare``: exploration walks on paired seeds, with statistics and a figure.

Every walk runs in every grid cell (arena × robots × cluster size × boxes) on
the same seeds (:func:`swarm_abm.sweep.paired_seeds`), so two walks meet the
same arenas, boxes and start poses, and their goodness can be compared run by
run with a paired test (Wilcoxon signed-rank; Holm-adjusted over the pairs of
a cell).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from swarm_abm.metrics import bootstrap_ci, explored_curve
from swarm_abm.runner import RunConfig
from swarm_abm.sweep import Job, SweepResult, paired_seeds


@dataclass(frozen=True)
class Cell:
    """One grid cell: everything but the walk and the seed."""

    arena: str
    robots: int
    cluster_size: int
    boxes: int | None

    def label(self) -> str:
        """Short text label."""
        boxes = "the arena's boxes" if self.boxes is None else f"{self.boxes} boxes"
        return f"{self.arena}, {self.robots} robots, N={self.cluster_size}, {boxes}"

    def config(self, base: RunConfig, walk: str | None = None) -> RunConfig:
        """``base`` with this cell's arena, robots, cluster size and boxes (and ``walk``)."""
        return replace(base, arena=self.arena, robots=self.robots,
                       cluster_size=self.cluster_size, boxes=self.boxes,
                       walk=walk if walk is not None else base.walk)  # fmt: skip


def make_jobs(walks: Sequence[str], cells: Sequence[Cell], replicates: int, root: int,
              base: RunConfig) -> list[Job]:  # fmt: skip
    """Every (cell, replicate, walk) run, walks paired on the cell's seeds."""
    seeds = paired_seeds(root, len(cells), replicates)
    jobs = []
    for c, cell in enumerate(cells):
        for r in range(replicates):
            for walk in walks:
                jobs.append(Job(cell.config(base, walk), int(seeds[c, r]), c, r, walk))
    return jobs


def results_frame(result: SweepResult, root: int) -> pd.DataFrame:
    """One row per finished run: labels, seed, configuration and metrics."""
    rows = []
    for job, record in result.records:
        row = record.row()
        row.update(variant=job.variant, cell=job.cell, replicate=job.replicate, root_seed=root)
        rows.append(row)
    return pd.DataFrame(rows)


def _times(frame: pd.DataFrame) -> np.ndarray:
    cols = sorted((c for c in frame.columns if c[:1] == "t" and c[1:].isdigit()),
                  key=lambda c: int(c[1:]))  # fmt: skip
    return frame[cols].to_numpy(dtype=float)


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
        for i, col in enumerate(times.T):
            row[f"mean_t{i + 1}"] = float(col.mean())
        rows.append(row)
    return pd.DataFrame(rows)


def paired_tests(frame: pd.DataFrame) -> pd.DataFrame:
    """Wilcoxon signed-rank test of goodness for each pair of walks in each cell."""
    from scipy.stats import wilcoxon

    rows = []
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
            adj = min(1.0, (len(cell_rows) - rank) * cell_rows[i]["p_value"])
            running = max(running, adj)
            cell_rows[i]["p_holm"] = running
        rows.extend(cell_rows)
    return pd.DataFrame(rows)


def format_summary(summary: pd.DataFrame, tests: pd.DataFrame, cells: Sequence[Cell]) -> str:
    """The tables as text, one block per cell."""
    out = []
    for c, cell in enumerate(cells):
        block = summary[summary["cell"] == c]
        if block.empty:
            continue
        out.append(f"\n{cell.label()}")
        t_cols = [k for k in block.columns if k.startswith("mean_t")]
        head = ["walk", "runs", "mean goodness [95% CI]", "median [95% CI]", "never expl.",
                "coverage"] + [f"mean t{k[6:]}" for k in t_cols]  # fmt: skip
        lines = []
        for _, r in block.iterrows():
            lines.append([r["walk"], str(r["runs"]),
                          f"{r['mean_goodness']:.3f} [{r['mean_lo']:.3f}, {r['mean_hi']:.3f}]",
                          f"{r['median_goodness']:.3f} "
                          f"[{r['median_lo']:.3f}, {r['median_hi']:.3f}]",
                          f"{r['never_explored']:.2f}", f"{r['coverage']:.3f}",
                          *(f"{r[k]:.0f}" for k in t_cols)])  # fmt: skip
        out.append(format_rows(head, lines))
        pairs = tests[tests["cell"] == c]
        if not pairs.empty:
            out.append("paired Wilcoxon signed-rank test of goodness (Holm-adjusted):")
            rows = [[f"{r['walk_a']} vs {r['walk_b']}", str(r["pairs"]),
                     f"{r['median_difference']:+.3f}", f"{r['p_value']:.3g}",
                     f"{r['p_holm']:.3g}"] for _, r in pairs.iterrows()]  # fmt: skip
            out.append(format_rows(["pair", "pairs", "median diff", "p", "p (Holm)"], rows))
    return "\n".join(out)


def format_rows(head: list[str], rows: list[list[str]]) -> str:
    """A plain-text table: a header, a rule, and one line per row, columns aligned."""
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(head)]
    fmt = "  ".join(f"{{:<{w}}}" for w in widths)
    return "\n".join([fmt.format(*head), fmt.format(*("-" * w for w in widths))]
                     + [fmt.format(*r) for r in rows])  # fmt: skip


def plot_curves(frame: pd.DataFrame, cells: Sequence[Cell], path) -> None:
    """Mean E(t) per walk with a 95 % band (normal approximation), one panel per cell."""
    from matplotlib.figure import Figure  # no pyplot: leaves the user's backend alone

    used = [c for c in range(len(cells)) if (frame["cell"] == c).any()]
    cols = min(3, len(used))
    rows_n = math.ceil(len(used) / cols)
    fig = Figure(figsize=(5.0 * cols, 3.6 * rows_n))
    axes = fig.subplots(rows_n, cols, squeeze=False)
    for ax, c in zip(axes.flat, used, strict=False):
        group = frame[frame["cell"] == c]
        horizon = int(group["ticks"].iloc[0])
        t = np.arange(horizon + 1)
        for variant, runs in group.groupby("variant", sort=False):
            times = _times(runs)
            explored = times < horizon
            curves = np.array([explored_curve(tt, horizon, explored=e)
                               for tt, e in zip(times, explored, strict=True)])  # fmt: skip
            mean = curves.mean(axis=0)
            half = 1.96 * curves.std(axis=0, ddof=1) / math.sqrt(len(curves)) if len(curves) > 1 \
                else np.zeros_like(mean)  # fmt: skip
            ax.step(t, mean, where="post", label=f"{variant} (n={len(curves)})")
            ax.fill_between(t, mean - half, mean + half, step="post", alpha=0.25)
        ax.set_title(cells[c].label(), fontsize=9)
        ax.set_xlabel("tick")
        ax.set_ylabel("landmarks explored E(t)")
        ax.set_ylim(0, times.shape[1] + 0.2)
        ax.legend(fontsize=8, loc="upper left")
    for ax in list(axes.flat)[len(used) :]:
        ax.axis("off")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
