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


def test_a_run_that_raises_anything_is_recorded_and_the_others_finish():
    REGISTRY.register(FailingWalk)
    try:
        good = RunConfig(robots=4, ticks=30)
        jobs = jobs_with(RunConfig(robots=4, ticks=30, walk=FailingWalk.name), good)
        result = run_jobs(jobs, processes=1, progress=False)
    finally:
        REGISTRY.unregister(FailingWalk.name)
    assert [j.variant for j, _ in result.records] == ["good"] * 3
    assert len(result.failures) == 1 and not result.complete and not result.interrupted
    job, error = result.failures[0]
    assert job.variant == "bad" and error == "RuntimeError: plugin bug at tick 6"
    assert "3 of 4 runs finished, 1 failed" in result.summary(len(jobs))


def test_a_failing_run_in_a_worker_process_does_not_stop_the_pool():
    # 200 robots do not fit in the start square: the worker's run raises
    jobs = jobs_with(RunConfig(robots=200, boxes=0, ticks=20), RunConfig(robots=4, ticks=20))
    result = run_jobs(jobs, processes=2, progress=False)
    assert len(result.records) == 3 and len(result.failures) == 1
    assert result.failures[0][1].startswith("LayoutError:") and "robots" in result.failures[0][1]
