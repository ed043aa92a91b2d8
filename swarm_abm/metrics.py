"""Metrics of an exploration run: goodness, E(t), worst case, time per state (docs/model.md §7).

A run's result is an array of M landmark *exploration times* in ticks; a landmark
never explored has time T, the horizon. As one explored exactly at tick T looks the
same, the functions where it matters take an optional boolean ``explored`` mask: the
times of the landmarks it marks unexplored are ignored (NaN included) and taken as T.
Several runs of one configuration are an ``(R, M)`` array, one row per run.

Everything here is pure and vectorised; the only randomness (:func:`bootstrap_ci`)
comes from a caller's :class:`numpy.random.Generator`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from swarm_abm.errors import SwarmConfigError
from swarm_abm.schema import whole

__all__ = [
    "RunSummary",
    "WorstCase",
    "bootstrap_ci",
    "cluster_weighted_goodness",
    "explored_curve",
    "goodness",
    "summarise_runs",
    "time_in_states",
    "worst_case",
]


def _readonly(a: np.ndarray) -> np.ndarray:
    """Return ``a`` marked read-only, so frozen results cannot be changed in place."""
    a.setflags(write=False)
    return a


def _prepare_times(
    times: Any, horizon: Any, explored: Any = None, *, ndim: int = 1
) -> tuple[np.ndarray, np.ndarray, int]:
    """The checked ``ndim``-D times (landmarks last) in [0, T], unexplored at T; mask; horizon.

    Without ``explored``, a landmark is explored if and only if its time is below T.
    """
    horizon = whole(horizon, "horizon", 1)
    t = np.array(times, dtype=np.float64, copy=True)
    if t.ndim != ndim:
        raise SwarmConfigError(
            f"exploration times must be a {ndim}-D array",
            key="times",
            value=t.shape,
            allowed="(M,) landmarks" if ndim == 1 else "(R, M): runs x landmarks",
        )
    if t.shape[-1] == 0 or t.size == 0:
        raise SwarmConfigError(
            "there are no landmarks (or no runs): nothing to explore, nothing to score",
            key="times",
            value=t.shape,
        )
    if explored is None:
        if not np.all(np.isfinite(t)):
            raise SwarmConfigError(
                "exploration times must be finite (use T for a landmark never explored)",
                key="times",
            )
        mask = t < horizon
    else:
        mask = np.asarray(explored)
        if mask.shape != t.shape or mask.dtype != np.bool_:
            raise SwarmConfigError(
                "the explored mask must be a boolean array shaped like the times",
                key="explored",
                value=(mask.dtype.name, mask.shape),
                allowed=f"bool array of shape {t.shape}",
            )
        if not np.all(np.isfinite(t[mask])):
            raise SwarmConfigError(
                "exploration times of explored landmarks must be finite", key="times"
            )
    t = np.where(mask, np.clip(t, 0.0, float(horizon)), float(horizon))
    return t, mask, horizon


def _at_least_one(value: Any, key: str, problem: str, allowed: str) -> None:
    """Raise ``problem`` unless ``value`` is an integer >= 1 (not a bool)."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
        raise SwarmConfigError(problem, key=key, value=value, allowed=allowed)


def goodness_rows(t: np.ndarray, horizon: int) -> np.ndarray:
    """Goodness along the last axis of times already in [0, T] (no checks: the fast path)."""
    return np.sum(horizon - t, axis=-1) / (horizon * t.shape[-1])


def goodness(times: Any, horizon: int, explored: Any = None) -> float:
    """Goodness of one run: the normalised area under E(t), ``sum_i (T - t_i) / (T * M)``.

    Args:
        times: The M landmark exploration ticks (T for a landmark never explored).
        horizon: The horizon T in ticks.
        explored: Optional boolean mask; landmarks marked ``False`` count as time T
            whatever their time says (which may then be NaN).

    Returns:
        The goodness, in [0, 1].

    Raises:
        SwarmConfigError: No landmarks (nothing to score), a horizon that is not a
            positive integer, or a non-finite time.

    Examples:
        >>> goodness([500, 1500, 2000, 2300], 3000)
        0.475

    """
    t, _, horizon = _prepare_times(times, horizon, explored)
    return float(goodness_rows(t, horizon))


def explored_curve(times: Any, horizon: int, explored: Any = None) -> np.ndarray:
    """E(t): the number of landmarks explored by tick t, for t = 0, 1, ..., T.

    The arguments are those of :func:`goodness`. A landmark counts from tick
    ``ceil(t_i)`` on; without a mask, one whose time is T counts as never explored.
    For integer times, :func:`goodness` is the mean of E(t)/M over t = 0, ..., T-1.

    Returns:
        An int64 array of length T + 1, non-decreasing, from E(0) to E(T) <= M.

    Raises:
        SwarmConfigError: As for :func:`goodness`.

    """
    t, mask, horizon = _prepare_times(times, horizon, explored)
    ticks = np.ceil(t[mask]).astype(np.intp)
    return np.cumsum(np.bincount(ticks, minlength=horizon + 1), dtype=np.int64)


def cluster_weighted_goodness(times: Any, horizon: int, cluster_size: int) -> float:
    """Cluster-size-aware score: ``cluster_size * goodness``, in [0, N].

    ``times`` and ``horizon`` are those of :func:`goodness`, ``cluster_size`` is N, the
    robots per landmark. The score counts robot-visits, the normalised area under
    N * E(t), so that cluster sizes compare; it does not normalise for swarm size
    (docs/model.md §7).

    Raises:
        SwarmConfigError: If ``cluster_size`` is not an integer >= 1, or as for
            :func:`goodness`.

    """
    problem = "the cluster size must be a positive whole number of robots"
    _at_least_one(cluster_size, "cluster_size", problem, "an integer >= 1")
    return int(cluster_size) * goodness(times, horizon)


@dataclass(frozen=True, eq=False)
class WorstCase:
    """The minimum guaranteed level of service over several runs.

    Attributes:
        times: For each rank k (first landmark explored, second, ...), the latest
            k-th exploration time over the runs; ascending, length M, read-only.
        goodness: The goodness of those times.

    """

    times: np.ndarray
    goodness: float


@dataclass(frozen=True, eq=False)
class RunSummary:
    """Worst case, central tendency and spread of one configuration's runs.

    Attributes:
        n_runs: R, the number of runs.
        n_landmarks: M, the number of landmarks.
        horizon: T, in ticks.
        worst: The worst case (:func:`worst_case`).
        goodness: Per-run goodness, length R, read-only.
        mean_goodness: Mean of ``goodness``.
        std_goodness: Sample standard deviation (ddof = 1) of ``goodness``; NaN for one run.
        median_goodness: Median of ``goodness``.
        rank_mean_times: For each rank, the mean over runs of the sorted times.
        rank_std_times: The same ranks' sample standard deviations; NaN for one run.
        unexplored_fraction: Fraction of all R * M landmark slots never explored.

    """

    n_runs: int
    n_landmarks: int
    horizon: int
    worst: WorstCase
    goodness: np.ndarray
    mean_goodness: float
    std_goodness: float
    median_goodness: float
    rank_mean_times: np.ndarray
    rank_std_times: np.ndarray
    unexplored_fraction: float

    @property
    def worst_times(self) -> np.ndarray:
        """The worst-case times per rank (shortcut for ``worst.times``)."""
        return self.worst.times

    @property
    def worst_goodness(self) -> float:
        """The goodness of the worst case (shortcut for ``worst.goodness``)."""
        return self.worst.goodness


def _ranked_runs(times_runs: Any, horizon: int) -> tuple[np.ndarray, int]:
    """The checked (R, M) times with each run sorted ascending, and the horizon as an int."""
    t, _, horizon = _prepare_times(times_runs, horizon, ndim=2)
    return np.sort(t, axis=1), horizon


def _worst_of(ranked: np.ndarray, horizon: int) -> WorstCase:
    """The worst case of runs sorted by :func:`_ranked_runs`: the latest time of each rank."""
    worst = ranked.max(axis=0)
    return WorstCase(times=_readonly(worst), goodness=float(goodness_rows(worst, horizon)))


def _sample_std(a: np.ndarray) -> np.ndarray:
    """Sample standard deviation (ddof = 1) along axis 0; NaN with a single row."""
    if a.shape[0] < 2:
        return np.full(a.shape[1:], np.nan)
    return a.std(axis=0, ddof=1)


def worst_case(times_runs: Any, horizon: int) -> WorstCase:
    """Worst case over runs: sort each run, take the latest time of each rank.

    As it alone misleads, :func:`summarise_runs` reports means and spread beside it.

    Args:
        times_runs: An (R, M) array, one row of exploration times per run.
        horizon: The horizon T in ticks.

    Returns:
        The worst-case times per rank and their goodness.

    Raises:
        SwarmConfigError: If the array is not 2-D with R, M >= 1, or as for
            :func:`goodness`.

    """
    return _worst_of(*_ranked_runs(times_runs, horizon))


def summarise_runs(times_runs: Any, horizon: int) -> RunSummary:
    """The :class:`RunSummary` of several runs (the arguments of :func:`worst_case`).

    Raises:
        SwarmConfigError: As for :func:`worst_case`.

    """
    ranked, horizon = _ranked_runs(times_runs, horizon)
    n_runs, n_landmarks = ranked.shape
    per_run = goodness_rows(ranked, horizon)
    return RunSummary(
        n_runs=n_runs,
        n_landmarks=n_landmarks,
        horizon=horizon,
        worst=_worst_of(ranked, horizon),
        goodness=_readonly(per_run),
        mean_goodness=float(per_run.mean()),
        std_goodness=float(_sample_std(per_run)),
        median_goodness=float(np.median(per_run)),
        rank_mean_times=_readonly(ranked.mean(axis=0)),
        rank_std_times=_readonly(_sample_std(ranked)),
        unexplored_fraction=float(np.mean(ranked >= horizon)),
    )


_BOOT_CHUNK_ELEMENTS = 1 << 22  # bound the index matrix to ~32 MB at a time


def bootstrap_ci(
    values: Any,
    rng: np.random.Generator,
    statistic: Callable[..., Any] = np.mean,
    n_boot: int = 10_000,
    level: float = 0.95,
) -> tuple[float, float]:
    """Percentile bootstrap confidence interval of a statistic.

    Resamples ``values`` with replacement ``n_boot`` times (index matrices, in blocks
    that bound memory) and returns the ``(1 - level) / 2`` and ``(1 + level) / 2``
    quantiles of ``statistic`` over the resamples.

    Args:
        values: A 1-D sample of at least one finite value.
        rng: The generator the resamples are drawn from (it is advanced).
        statistic: A reduction accepting ``axis=`` (``np.mean``, ``np.median``,
            ``np.std``, ...), applied with ``axis=1`` to the resample matrix.
        n_boot: The number of resamples, >= 1.
        level: The confidence level, in (0, 1).

    Returns:
        ``(low, high)``, with ``low <= high``.

    Raises:
        SwarmConfigError: On an empty or non-finite sample, ``n_boot < 1`` or a level
            outside (0, 1).

    """
    v = np.asarray(values, dtype=np.float64)
    if v.ndim != 1 or v.size == 0 or not np.all(np.isfinite(v)):
        raise SwarmConfigError(
            "bootstrap needs a non-empty 1-D sample of finite values",
            key="values",
            value=v.shape,
        )
    _at_least_one(n_boot, "n_boot", "n_boot must be a positive integer", ">= 1")
    if not 0.0 < level < 1.0:
        raise SwarmConfigError(
            "the confidence level must lie strictly between 0 and 1",
            key="level",
            value=level,
            allowed="0 < level < 1",
        )
    n = v.size
    rows = max(1, _BOOT_CHUNK_ELEMENTS // n)
    stats = np.empty(int(n_boot), dtype=np.float64)
    for start in range(0, int(n_boot), rows):  # one block unless the problem is huge
        stop = min(int(n_boot), start + rows)
        idx = rng.integers(0, n, size=(stop - start, n))
        stats[start:stop] = statistic(v[idx], axis=1)
    alpha = (1.0 - level) / 2.0
    low, high = np.quantile(stats, [alpha, 1.0 - alpha])
    return float(low), float(high)


def time_in_states(state_ticks: Any, state_names: Sequence[str]) -> dict[str, float]:
    """Fraction of the swarm's robot-time spent in each state.

    Args:
        state_ticks: An ``(n_robots, n_states)`` array: ticks each robot spent in
            each state.
        state_names: The ``n_states`` state names, in column order.

    Returns:
        ``{state name: fraction}``, fractions summing to 1, in ``state_names`` order.

    Raises:
        SwarmConfigError: On a shape that does not match the names, duplicate names,
            negative or non-finite ticks, or no time at all.

    """
    names = list(state_names)
    ticks = np.asarray(state_ticks, dtype=np.float64)
    if ticks.ndim != 2 or ticks.shape[1] != len(names):
        raise SwarmConfigError(
            "state ticks must be an (n_robots, n_states) array with one column per name",
            key="state_ticks",
            value=ticks.shape,
            allowed=f"(n_robots, {len(names)})",
        )
    if len(set(names)) != len(names):
        raise SwarmConfigError("state names must be unique", key="state_names", value=names)
    if not np.all(np.isfinite(ticks)) or np.any(ticks < 0):
        raise SwarmConfigError("state ticks must be finite and non-negative", key="state_ticks")
    per_state = ticks.sum(axis=0)
    total = per_state.sum()
    if total <= 0:
        raise SwarmConfigError("no robot-time recorded in any state", key="state_ticks")
    return {name: float(share) for name, share in zip(names, per_state / total, strict=True)}


def transition_counts(transitions: Any, state_names: Sequence[str]) -> dict[str, int]:
    """Named counts of the transitions that happened: ``{"u_to_v": count}``.

    Args:
        transitions: An ``(S, S)`` array; entry ``(i, j)`` counts moves from state
            ``i`` to state ``j`` (the model's ``transitions``).
        state_names: The ``S`` state names.

    Returns:
        One entry per pair ``i != j``, in row-major order, zero counts included.

    """
    names = list(state_names)
    counts = np.asarray(transitions)
    if counts.shape != (len(names), len(names)):
        raise SwarmConfigError(
            "transition counts must be an (S, S) array",
            key="transitions",
            value=counts.shape,
            allowed=f"({len(names)}, {len(names)})",
        )
    return {f"{u}_to_{v}": int(counts[i, j]) for i, u in enumerate(names)
            for j, v in enumerate(names) if i != j}  # fmt: skip
