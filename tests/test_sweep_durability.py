"""A sweep survives SIGKILL and resumes; a Dask cluster gives the rows local processes give."""

import dataclasses
import os
import signal
import subprocess
import sys
import time

import pandas as pd
import pytest

from swarm_abm.experiment import experiment_from_dict, load_experiment
from swarm_abm.store import MANIFEST, ResultsStore, run_key
from swarm_abm.sweep import run_sweep

SMALL = ["--robots", "4", "--cluster-size", "1", "--boxes", "0", "--ticks", "200"]


def sweep_command(store, seeds):
    return [sys.executable, "-m", "swarm_abm.cli", "sweep", *SMALL, "--seeds", str(seeds),
            "--jobs", "1", "--store", str(store), "--quiet"]  # fmt: skip


def test_a_sweep_killed_with_sigkill_resumes_to_exactly_the_expected_runs(tmp_path):
    store = tmp_path / "store"
    seeds = 80  # a batch is 8 runs of ~15 ms: 72 left outlast the 0.3 s before the kill
    proc = subprocess.Popen(sweep_command(store, seeds), cwd=tmp_path, start_new_session=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)  # fmt: skip
    deadline = time.monotonic() + 120
    while not ResultsStore(store, clean=False).parts():  # the first batch is on disk
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "no batch written in 120 s"
        time.sleep(0.02)
    time.sleep(0.3)  # into the next batch
    assert proc.poll() is None, "the sweep ended before it could be killed"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    kept = pd.read_parquet(store)  # whatever the kill interrupted, the store reads
    assert 0 < len(kept) < seeds and kept["run_key"].is_unique
    again = subprocess.run(sweep_command(store, seeds), cwd=tmp_path, capture_output=True,
                           text=True, timeout=300)  # fmt: skip
    assert again.returncode == 0, again.stderr
    assert f"{seeds - len(kept)} succeeded, 0 failed ({len(kept)} of {seeds} runs" in again.stdout
    frame = pd.read_parquet(store)
    experiment = load_experiment("study").with_values(
        robots=[4], cluster_size=[1], boxes=[0], ticks=[200]
    )
    expected = {run_key(j.config, j.seed)
                for j in dataclasses.replace(experiment, seeds=seeds).jobs()}  # fmt: skip
    assert len(frame) == seeds and set(frame["run_key"]) == expected
    assert frame["error"].isna().all()
    assert [p.name for p in store.iterdir() if not p.name.startswith("part-")] == [MANIFEST]


def comparable(frame):
    return (frame.drop(columns=["wall_seconds"]).sort_values("run_key")
            .reset_index(drop=True))  # fmt: skip


def test_a_dask_local_cluster_gives_the_rows_local_processes_give(tmp_path):
    distributed = pytest.importorskip("distributed")
    experiment = experiment_from_dict(
        {"seeds": 2, "fixed": {"ticks": 60, "boxes": 1},
         "grid": {"robots": [4, 5], "walk": ["ballistic", "levy"]}}
    )  # fmt: skip
    jobs = experiment.jobs()
    local = run_sweep(jobs, tmp_path / "local", root_seed=1, processes=2, progress=False)
    assert local.succeeded == len(jobs) == 8
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None) as cluster:  # fmt: skip
        with distributed.Client(cluster) as client:
            remote = run_sweep(jobs, tmp_path / "dask", root_seed=1, scheduler=client, batch=3,
                               progress=False)  # fmt: skip
    assert remote.succeeded == 8 and remote.failed == 0
    a = comparable(ResultsStore(tmp_path / "local").read())
    b = comparable(ResultsStore(tmp_path / "dask").read())
    pd.testing.assert_frame_equal(a, b)
