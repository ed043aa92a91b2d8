from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import shapely
from hypothesis import given
from hypothesis import strategies as st
from shapely.geometry import Polygon, box

from swarm_abm.coverage import CoverageGrid
from swarm_abm.errors import SwarmConfigError
from swarm_abm.metrics import (
    RunSummary,
    WorstCase,
    bootstrap_ci,
    cluster_weighted_goodness,
    explored_curve,
    goodness,
    summarise_runs,
    time_in_states,
    worst_case,
)

T = 3000

# --------------------------------------------------------------------------- goodness


def test_goodness_matches_spec_check_0_475():
    assert goodness([500, 1500, 2000, 2300], T) == pytest.approx(0.475, abs=1e-12)


def test_goodness_matches_spec_check_0_846():
    assert round(goodness([161, 258, 343, 1081], T), 3) == 0.846


def test_goodness_is_one_when_all_explored_at_tick_zero_and_zero_when_none_explored():
    assert goodness([0, 0, 0], T) == 1.0
    assert goodness([T, T, T], T) == 0.0


def test_goodness_clips_times_to_the_horizon():
    assert goodness([-50, 5000], T) == goodness([0, T], T) == 0.5


def test_goodness_explored_mask_treats_unexplored_as_horizon_even_if_nan():
    times = np.array([1000.0, np.nan])
    assert goodness(times, T, explored=np.array([True, False])) == pytest.approx(
        goodness([1000, T], T)
    )


def test_goodness_without_landmarks_raises_value_error():
    with pytest.raises(ValueError, match="no landmarks"):
        goodness([], T)


@pytest.mark.parametrize("horizon", [0, -3, 2.5, True])
def test_goodness_rejects_a_bad_horizon(horizon):
    with pytest.raises(SwarmConfigError, match="horizon"):
        goodness([1, 2], horizon)


def test_goodness_rejects_nan_times_without_a_mask():
    with pytest.raises(SwarmConfigError, match="finite"):
        goodness([1.0, np.nan], T)


times_lists = st.lists(st.integers(min_value=-100, max_value=T + 100), min_size=1, max_size=12)


@given(times_lists)
def test_goodness_lies_in_unit_interval(times):
    assert 0.0 <= goodness(times, T) <= 1.0


@given(times_lists, st.data())
def test_goodness_never_drops_when_a_time_is_made_earlier(times, data):
    i = data.draw(st.integers(min_value=0, max_value=len(times) - 1))
    earlier = data.draw(st.integers(min_value=-100, max_value=times[i]))
    changed = list(times)
    changed[i] = earlier
    assert goodness(changed, T) >= goodness(times, T)


# --------------------------------------------------------------------------- E(t)


def test_explored_curve_steps_at_each_exploration_tick():
    e = explored_curve([3, 7, 7, 10], 10)
    assert e.shape == (11,)
    # a landmark without a mask at time T = 10 counts as never explored
    assert e.tolist() == [0, 0, 0, 1, 1, 1, 1, 3, 3, 3, 3]


def test_explored_curve_mask_counts_a_landmark_explored_exactly_at_the_horizon():
    e = explored_curve([3, 7, 7, 10], 10, explored=np.array([True, True, True, True]))
    assert e[-1] == 4 and e[-2] == 3


def test_explored_curve_mask_drops_unexplored_landmarks():
    e = explored_curve([3, 5], 10, explored=np.array([True, False]))
    assert e[-1] == 1 and e[5] == 1


def test_explored_curve_rejects_a_mask_of_the_wrong_shape_or_type():
    with pytest.raises(SwarmConfigError, match="explored"):
        explored_curve([3, 5], 10, explored=np.array([1, 0]))
    with pytest.raises(SwarmConfigError, match="explored"):
        explored_curve([3, 5], 10, explored=np.array([True]))


@given(times_lists)
def test_goodness_is_the_left_riemann_mean_of_the_normalised_curve(times):
    m = len(times)
    e = explored_curve(times, T)
    assert np.mean(e[:-1] / m) == pytest.approx(goodness(times, T), abs=1e-12)
    # the right sum (t = 1..T) differs by at most one tick's worth
    assert abs(np.mean(e[1:] / m) - goodness(times, T)) <= 1.0 / T + 1e-12


def test_goodness_of_spec_example_equals_mean_of_curve():
    times = [500, 1500, 2000, 2300]
    e = explored_curve(times, T)
    # the right sum counts each explored landmark one tick longer: exactly + 4 / (T * 4)
    assert np.mean(e[1:] / 4) == pytest.approx(0.475 + 1.0 / T, abs=1e-12)


# --------------------------------------------------------------------------- several runs

# Three runs of four landmarks, T = 3000; 3000 = never explored.
RUNS = np.array(
    [
        [400, 100, 900, 3000],
        [200, 300, 1200, 2500],
        [150, 1000, 250, 700],
    ]
)
# Sorted per run:          rank 1, 2,    3,    4
#   run 0:                 100, 400,  900, 3000
#   run 1:                 200, 300, 1200, 2500
#   run 2:                 150, 250,  700, 1000
# Worst (max) per rank:    200, 400, 1200, 3000
WORST_TIMES = [200, 400, 1200, 3000]
# Goodness: (2800 + 2600 + 1800 + 0) / 12000 = 0.6
WORST_GOODNESS = 0.6


def test_worst_case_takes_the_latest_time_of_each_rank_over_runs():
    wc = worst_case(RUNS, T)
    assert isinstance(wc, WorstCase)
    assert wc.times.tolist() == WORST_TIMES
    assert wc.goodness == pytest.approx(WORST_GOODNESS)


def test_worst_case_is_frozen_and_its_times_read_only():
    wc = worst_case(RUNS, T)
    with pytest.raises(dataclasses.FrozenInstanceError):
        wc.goodness = 1.0  # type: ignore[misc]
    with pytest.raises(ValueError):
        wc.times[0] = 0


def test_worst_case_of_one_run_is_that_run_sorted():
    wc = worst_case(RUNS[:1], T)
    assert wc.times.tolist() == [100, 400, 900, 3000]
    assert wc.goodness == pytest.approx(goodness(RUNS[0], T))


def test_worst_case_rejects_a_1d_array():
    with pytest.raises(SwarmConfigError, match="2-D"):
        worst_case(RUNS[0], T)


def test_summarise_runs_reports_worst_case_means_and_spread():
    s = summarise_runs(RUNS, T)
    assert isinstance(s, RunSummary)
    assert (s.n_runs, s.n_landmarks, s.horizon) == (3, 4, T)
    assert s.worst_times.tolist() == WORST_TIMES
    assert s.worst_goodness == pytest.approx(WORST_GOODNESS)
    per_run = [
        (2900 + 2600 + 2100 + 0) / 12000,
        (2800 + 2700 + 1800 + 500) / 12000,
        (2850 + 2750 + 2300 + 2000) / 12000,
    ]
    np.testing.assert_allclose(s.goodness, per_run)
    assert s.mean_goodness == pytest.approx(np.mean(per_run))
    assert s.std_goodness == pytest.approx(np.std(per_run, ddof=1))
    assert s.median_goodness == pytest.approx(np.median(per_run))
    np.testing.assert_allclose(s.rank_mean_times, [150, 950 / 3, 2800 / 3, 6500 / 3])
    np.testing.assert_allclose(s.rank_std_times, np.std(np.sort(RUNS, axis=1), axis=0, ddof=1))
    assert s.unexplored_fraction == pytest.approx(1 / 12)
    assert s.worst_goodness <= s.goodness.min()


def test_summarise_runs_of_one_run_has_nan_spread():
    s = summarise_runs(RUNS[:1], T)
    assert np.isnan(s.std_goodness)
    assert np.isnan(s.rank_std_times).all()
    assert s.mean_goodness == s.median_goodness == s.worst_goodness


# --------------------------------------------------------------------------- cluster-aware


def test_cluster_weighted_goodness_is_cluster_size_times_goodness():
    times = [500, 1500, 2000, 2300]
    assert cluster_weighted_goodness(times, T, 1) == pytest.approx(0.475)
    assert cluster_weighted_goodness(times, T, 3) == pytest.approx(3 * 0.475)


@given(times_lists, st.integers(min_value=1, max_value=10))
def test_cluster_weighted_goodness_lies_between_zero_and_cluster_size(times, n):
    assert 0.0 <= cluster_weighted_goodness(times, T, n) <= n


@pytest.mark.parametrize("n", [0, -1, 1.5])
def test_cluster_weighted_goodness_rejects_a_bad_cluster_size(n):
    with pytest.raises(SwarmConfigError, match="cluster size"):
        cluster_weighted_goodness([1, 2], T, n)


# --------------------------------------------------------------------------- bootstrap


def test_bootstrap_ci_contains_the_sample_mean():
    values = np.random.default_rng(1).normal(0.6, 0.1, size=20)
    low, high = bootstrap_ci(values, np.random.default_rng(2))
    assert low < values.mean() < high


def test_bootstrap_ci_narrows_with_more_data():
    data = np.random.default_rng(3).normal(0.6, 0.1, size=500)
    low_s, high_s = bootstrap_ci(data[:10], np.random.default_rng(4))
    low_l, high_l = bootstrap_ci(data, np.random.default_rng(4))
    assert high_l - low_l < high_s - low_s


def test_bootstrap_ci_is_deterministic_for_a_seed():
    values = np.random.default_rng(5).uniform(0.3, 0.9, size=30)
    a = bootstrap_ci(values, np.random.default_rng(42))
    b = bootstrap_ci(values, np.random.default_rng(42))
    c = bootstrap_ci(values, np.random.default_rng(43))
    assert a == b
    assert a != c


def test_bootstrap_ci_accepts_other_statistics_and_levels():
    values = np.arange(30.0)
    low90, high90 = bootstrap_ci(values, np.random.default_rng(0), np.median, level=0.9)
    low99, high99 = bootstrap_ci(values, np.random.default_rng(0), np.median, level=0.99)
    assert low99 <= low90 <= np.median(values) <= high90 <= high99


def test_bootstrap_ci_of_a_single_value_is_that_value():
    assert bootstrap_ci([0.7], np.random.default_rng(0), n_boot=50) == (0.7, 0.7)


@pytest.mark.parametrize(
    ("values", "kwargs"),
    [([], {}), ([1.0, np.nan], {}), ([1.0], {"n_boot": 0}), ([1.0], {"level": 1.0})],
)
def test_bootstrap_ci_rejects_bad_input(values, kwargs):
    with pytest.raises(SwarmConfigError):
        bootstrap_ci(values, np.random.default_rng(0), **kwargs)


# --------------------------------------------------------------------------- coverage


@pytest.fixture
def square_with_hole() -> CoverageGrid:
    # 1 x 1 m square with a 0.5 x 0.5 m hole in the middle, 0.25 m cells: 4 x 4 = 16
    # cells with centres at 0.125, 0.375, 0.625, 0.875; the four centres at 0.375 /
    # 0.625 lie in the hole, so 12 cells are coverable (the outer ring).
    hole = [(0.25, 0.25), (0.75, 0.25), (0.75, 0.75), (0.25, 0.75)]
    free = Polygon([(0, 0), (1, 0), (1, 1), (0, 1)], holes=[hole])
    return CoverageGrid(free, (0.0, 1.0, 0.0, 1.0), cell=0.25)


def test_coverage_grid_counts_coverable_cells_by_centre(square_with_hole):
    g = square_with_hole
    assert g.shape == (4, 4)
    assert g.n_coverable == 12
    expected = np.ones((4, 4), dtype=bool)
    expected[1:3, 1:3] = False
    assert (g.coverable == expected).all()
    assert g.fraction == 0.0


def test_coverage_grid_fraction_counts_visited_coverable_cells_only(square_with_hole):
    g = square_with_hole
    g.update(
        np.array(
            [
                [0.10, 0.10],  # cell (x 0, y 0), coverable
                [0.12, 0.13],  # same cell again
                [0.90, 0.10],  # cell (x 3, y 0), coverable
                [0.40, 0.40],  # cell in the hole: visited, not coverable
            ]
        )
    )
    assert g.fraction == pytest.approx(2 / 12)
    assert g.visited[0, 3] and not g.visited[3, 0]  # row = y index
    assert g.visited[1, 1]
    assert np.count_nonzero(g.visited) == 3
    g.update(np.array([[0.6, 0.9]]))  # cell (x 2, y 3)
    assert g.fraction == pytest.approx(3 / 12)


def test_coverage_grid_ignores_points_outside_bounds_and_nan(square_with_hole):
    g = square_with_hole
    g.update(np.array([[-0.1, 0.5], [1.2, 0.5], [0.5, -1e9], [np.inf, 0.1], [np.nan, 0.1], [5, 5]]))
    assert g.fraction == 0.0
    assert not g.visited.any()


def test_coverage_grid_accepts_a_single_point_and_an_empty_batch(square_with_hole):
    g = square_with_hole
    g.update(np.empty((0, 2)))
    g.update(np.array([0.9, 0.9]))
    assert g.visited[3, 3]
    assert g.fraction == pytest.approx(1 / 12)


def test_coverage_grid_reaches_one_when_every_cell_is_visited(square_with_hole):
    g = square_with_hole
    c = (np.arange(4) + 0.5) * 0.25
    gx, gy = np.meshgrid(c, c)
    g.update(np.column_stack([gx.ravel(), gy.ravel()]))
    assert g.fraction == 1.0
    g.reset()
    assert g.fraction == 0.0


def test_coverage_grid_visited_is_read_only(square_with_hole):
    with pytest.raises(ValueError):
        square_with_hole.visited[0, 0] = True


def test_coverage_grid_of_a_4_m_square_has_forty_cells_a_side():
    # centres at -1.95, -1.85, ..., 1.95; those strictly inside +-1.8 are -1.75..1.75
    g = CoverageGrid(box(-1.8, -1.8, 1.8, 1.8), (-2.0, 2.0, -2.0, 2.0), cell=0.1)
    assert g.shape == (40, 40)
    assert g.n_coverable == 36 * 36


def test_coverage_grid_rejects_a_free_space_covering_no_cell():
    with pytest.raises(SwarmConfigError, match="free space"):
        CoverageGrid(shapely.Point(0.5, 0.5).buffer(0.01), (0.0, 1.0, 0.0, 1.0), cell=0.25)


@pytest.mark.parametrize(
    ("bounds", "cell"),
    [((0.0, 0.0, 0.0, 1.0), 0.1), ((0.0, 1.0, 1.0, 0.0), 0.1), ((0, 1, 0, 1), 0)],
)
def test_coverage_grid_rejects_bad_bounds_or_cell(bounds, cell):
    with pytest.raises(SwarmConfigError):
        CoverageGrid(box(0, 0, 1, 1), bounds, cell=cell)


# --------------------------------------------------------------------------- states


def test_time_in_states_fractions_sum_to_one():
    ticks = np.array([[10, 30, 0], [20, 20, 20]])
    shares = time_in_states(ticks, ["rest", "explore", "wait"])
    assert list(shares) == ["rest", "explore", "wait"]
    assert sum(shares.values()) == pytest.approx(1.0)
    assert shares == pytest.approx({"rest": 0.3, "explore": 0.5, "wait": 0.2})


@given(
    st.lists(
        st.lists(st.integers(min_value=0, max_value=10_000), min_size=4, max_size=4),
        min_size=1,
        max_size=40,
    ).filter(lambda rows: sum(map(sum, rows)) > 0)
)
def test_time_in_states_always_sums_to_one(rows):
    shares = time_in_states(np.array(rows), ["a", "b", "c", "d"])
    assert sum(shares.values()) == pytest.approx(1.0)
    assert all(0.0 <= v <= 1.0 for v in shares.values())


@pytest.mark.parametrize(
    ("ticks", "names"),
    [
        (np.ones((2, 3)), ["a", "b"]),
        (np.ones((2, 2)), ["a", "a"]),
        (-np.ones((2, 2)), ["a", "b"]),
        (np.zeros((2, 2)), ["a", "b"]),
    ],
)
def test_time_in_states_rejects_bad_input(ticks, names):
    with pytest.raises(SwarmConfigError):
        time_in_states(ticks, names)
