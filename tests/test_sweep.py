"""Sweeps keep every finished run: a run that raises is recorded and the others go on."""

import numpy as np

from swarm_abm.behaviour import Behaviour, polar
from swarm_abm.registry import REGISTRY
from swarm_abm.runner import RunConfig
from swarm_abm.sweep import Job, paired_seeds, run_jobs


class FailingWalk(Behaviour):
    """Walks straight for a few ticks, then raises (a plugin with a bug)."""

    name = "failing_walk_for_tests"
    kind = "walk"

    def forces(self, view):
        """Straight ahead until tick 5."""
        if view.model.steps > 5:
            raise RuntimeError("plugin bug at tick 6")
        return polar(0.1, np.zeros(view.size))


def jobs_with(bad_config, good_config, n_good=3):
    seeds = paired_seeds(3, 1, n_good + 1)[0]
    jobs = [Job(good_config, int(s), 0, r, "good") for r, s in enumerate(seeds[:n_good])]
    jobs.insert(1, Job(bad_config, int(seeds[-1]), 0, n_good, "bad"))
    return jobs


def run_with_a_failing_walk(ticks, processes):
    """Three good runs and one of FailingWalk (registered meanwhile: shipped to workers)."""
    REGISTRY.register(FailingWalk)
    try:
        good = RunConfig(robots=4, ticks=ticks)
        jobs = jobs_with(RunConfig(robots=4, ticks=ticks, walk=FailingWalk.name), good)
        return jobs, run_jobs(jobs, processes=processes, progress=False)
    finally:
        REGISTRY.unregister(FailingWalk.name)


def test_a_run_that_raises_anything_is_recorded_and_the_others_finish():
    jobs, result = run_with_a_failing_walk(ticks=30, processes=1)
    assert [j.variant for j, _ in result.records] == ["good"] * 3
    assert len(result.failures) == 1 and not result.complete and not result.interrupted
    job, error = result.failures[0]
    assert job.variant == "bad" and error == "RuntimeError: plugin bug at tick 6"
    assert result.summary(len(jobs)) == (
        f"1 run FAILED (bad: 1 of 1); first failure: seed {job.seed}, bad: RuntimeError: plugin "
        "bug at tick 6; 3 succeeded, 1 failed"
    )


def test_a_failing_run_in_a_worker_process_does_not_stop_the_pool():
    _, result = run_with_a_failing_walk(ticks=20, processes=2)  # it raises in a worker
    assert len(result.records) == 3 and len(result.failures) == 1
    assert result.failures[0][1] == "RuntimeError: plugin bug at tick 6"


def test_run_jobs_refuses_a_layout_it_cannot_place_before_any_run():
    # 200 robots do not fit in the start square: one error, not a failed run per seed
    import pytest

    from swarm_abm.errors import LayoutError

    jobs = jobs_with(RunConfig(robots=200, boxes=0, ticks=20), RunConfig(robots=4, ticks=20))
    with pytest.raises(LayoutError, match="placed only"):
        run_jobs(jobs, processes=2, progress=False)


def test_a_sweep_stores_a_run_that_raises_with_its_error_and_a_rerun_retries_only_it(tmp_path):
    from swarm_abm.store import ResultsStore
    from swarm_abm.sweep import run_sweep

    REGISTRY.register(FailingWalk)
    try:
        jobs = jobs_with(RunConfig(robots=4, ticks=30, walk=FailingWalk.name),
                         RunConfig(robots=4, ticks=30))  # fmt: skip
        outcome = run_sweep(jobs, tmp_path, processes=1, progress=False)
        again = run_sweep(jobs, tmp_path, processes=1, progress=False)
    finally:
        REGISTRY.unregister(FailingWalk.name)
    # the failure comes first, with the variant whose runs failed
    assert outcome.summary().startswith("1 run FAILED (bad: 1 of 1); first failure: seed ")
    assert "plugin bug at tick" in outcome.summary()
    assert "; 3 succeeded, 1 failed" in outcome.summary()
    assert again.skipped == 3 and again.failed == 1 and again.succeeded == 0
    frame = ResultsStore(tmp_path).read()
    assert len(frame) == 4 and frame["run_key"].is_unique
    bad = frame[frame["variant"] == "bad"].iloc[0]
    assert (
        bad["error"] == "RuntimeError: plugin bug at tick 6" and bad["goodness"] != bad["goodness"]
    )
    assert frame.loc[frame["variant"] == "good", "error"].isna().all()


def test_force_runs_finished_runs_again_and_the_store_keeps_one_row_per_run(tmp_path):
    from swarm_abm.store import ResultsStore
    from swarm_abm.sweep import run_sweep

    jobs = jobs_with(RunConfig(robots=4, ticks=20), RunConfig(robots=5, ticks=20), n_good=2)
    assert run_sweep(jobs, tmp_path, processes=1, progress=False).succeeded == 3
    assert (
        run_sweep(jobs, tmp_path, processes=1, progress=False)
        .summary()
        .startswith("0 succeeded, 0 failed (3 of 3 runs were already in the store)")
    )
    assert run_sweep(jobs, tmp_path, processes=1, progress=False, force=True).succeeded == 3
    frame = ResultsStore(tmp_path).read()
    assert len(frame) == 3 and len(ResultsStore(tmp_path).parts()) == 1


def test_run_sweep_refuses_a_grid_it_cannot_place_before_any_run(tmp_path):
    # the Python path refuses as `swarm-abm sweep` does: one error, no run, no error rows
    import dataclasses

    import pytest

    from swarm_abm.errors import SwarmConfigError
    from swarm_abm.experiment import load_experiment
    from swarm_abm.store import ResultsStore
    from swarm_abm.sweep import run_sweep

    experiment = load_experiment("study").with_values(robots=[10, 80], cluster_size=[3],
                                                      boxes=[10])  # fmt: skip
    jobs = dataclasses.replace(experiment, seeds=2).jobs()
    store = ResultsStore(tmp_path / "store")
    with pytest.raises(SwarmConfigError, match="80"):
        run_sweep(jobs, store, progress=False, processes=1)
    assert ResultsStore(tmp_path / "store").read().empty


def test_ctrl_c_while_a_run_is_stored_leaves_it_stored_and_counted(tmp_path, monkeypatch):
    # the summary's count and the store agree, whenever Ctrl-C comes
    import signal

    import pytest

    from swarm_abm.experiment import experiment_from_dict
    from swarm_abm.store import ResultsStore
    from swarm_abm.sweep import SweepInterrupted, run_sweep

    real, calls = ResultsStore.append, []

    def append(self, row):
        calls.append(row)
        real(self, row)
        if len(calls) == 2:  # SIGINT while the second run is being stored
            signal.raise_signal(signal.SIGINT)

    monkeypatch.setattr(ResultsStore, "append", append)
    grid = experiment_from_dict({"name": "x", "seeds": 4, "root_seed": 1,
                                 "fixed": {"ticks": 20}, "grid": {"robots": [4]}})  # fmt: skip
    with pytest.raises(SweepInterrupted) as stop:
        run_sweep(grid.jobs(), tmp_path / "s", processes=1, progress=False)
    assert stop.value.partial.succeeded == 2 == len(ResultsStore(tmp_path / "s").read())
