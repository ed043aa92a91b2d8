"""swarm-abm tune: racing over instances, its outputs, resume after SIGKILL, bad input."""

import os
import signal
import subprocess
import sys
import time

import pandas as pd
import pytest

pytest.importorskip("optuna")

from swarm_abm.cli import main  # noqa: E402
from swarm_abm.composition import load_composition  # noqa: E402
from swarm_abm.errors import SwarmConfigError  # noqa: E402
from swarm_abm.store import read_results  # noqa: E402
from swarm_abm.tune import make_spec, parse_dimension, tune  # noqa: E402

#: A problem small enough for tests: 8 robots, cluster size 1, no boxes, 400 ticks.
SMALL = {"robots": [8], "cluster_size": [1], "boxes": [0], "ticks": [400]}
SMALL_FLAGS = ["--robots", "8", "--cluster-size", "1", "--boxes", "0", "--ticks", "400"]
SPACE = ["p_return=1e-4:0.3:log", "biased_ticks=10:1000"]


def small_tuning(out, **kwargs):
    settings = dict(params=SPACE, seeds=6, budget=40, test_seeds=6, jobs=1, progress=False)
    settings.update(kwargs)
    return tune(out=out, **{**SMALL, **settings})


def test_a_tuning_races_spends_its_budget_and_writes_a_controller_that_run_accepts(tmp_path):
    result = small_tuning(tmp_path / "out")
    trials = result.trials
    assert result.runs_spent == 40 == trials["runs"].sum()
    assert trials.loc[0, "p_return"] == 0.001 and trials.loc[0, "biased_ticks"] == 100  # the start
    assert (trials["race"] == "pruned").any()  # racing: bad configurations stop early
    assert (trials.loc[trials["race"] == "pruned", "runs"] < 6).all()
    complete = trials[trials["race"] == "complete"]
    assert result.best_value == complete["value"].max()
    files = {p.name for p in result.files}
    assert {"best.toml", "trials.csv", "convergence.png", "importances.csv", "test.csv",
            "report.md"} <= files  # fmt: skip
    best = load_composition(tmp_path / "out" / "best.toml").controller_params()
    assert best.p_return == pytest.approx(result.best["p_return"])
    assert best.biased_ticks == result.best["biased_ticks"] and best.cluster_size == 1
    code = main(["run", "--controller", str(tmp_path / "out" / "best.toml"), "--ticks", "50"])
    assert code == 0
    rows = read_results(tmp_path / "out" / "store")
    tuned = rows[rows["variant"].str.startswith("trial-")]
    assert tuned["trial"].notna().all() and rows["run_key"].is_unique
    assert len(tuned) == 40  # no configuration ran twice here: every run a new one
    held_out = rows[rows["variant"].isin(["best", "start"])]
    assert len(held_out) == 12 and not set(held_out["seed"]) & set(tuned["seed"])
    assert list(result.test["arena"]) == ["side"] and result.test.loc[0, "pairs"] == 6


def test_behaviour_parameters_and_categorical_values_are_tuned_through_a_controller_file(
    tmp_path,
):
    space = ["returning.tangential_avoidance.gain=1:10", "p_return_rule=constant,time"]
    result = small_tuning(tmp_path / "out", params=space, budget=18, test=False)
    assert result.trials["p_return_rule"].isin(["constant", "time"]).all()
    written = list((tmp_path / "out" / "controllers").glob("*.toml"))
    assert written  # the configurations' controllers, named by their content
    best = load_composition(tmp_path / "out" / "best.toml")
    (avoid,) = [u for u in best.schemas["returning"].behaviours if u.name != "phototaxis"]
    assert avoid.params["gain"] == pytest.approx(result.best["returning.tangential_avoidance.gain"])
    assert best.controller_params().p_return_rule == result.best["p_return_rule"]


def test_two_tunings_with_one_worker_and_the_same_seed_find_the_same_best(tmp_path):
    a = small_tuning(tmp_path / "a", budget=30, test=False)
    b = small_tuning(tmp_path / "b", budget=30, test=False)
    assert a.best == b.best
    columns = ["trial", "race", "runs", "value", "p_return", "biased_ticks"]
    pd.testing.assert_frame_equal(a.trials[columns], b.trials[columns])
    c = small_tuning(tmp_path / "c", budget=30, test=False, seed=2)
    assert c.trials["p_return"].tolist() != a.trials["p_return"].tolist()


def test_a_tuning_on_a_dask_cluster_gives_the_trials_local_processes_give(tmp_path):
    distributed = pytest.importorskip("distributed")
    local = small_tuning(tmp_path / "local", budget=24, test=False, jobs=2)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None) as cluster:  # fmt: skip
        with distributed.Client(cluster) as client:
            remote = small_tuning(tmp_path / "dask", budget=24, test=False, jobs=None,
                                  scheduler=client)  # fmt: skip
    pd.testing.assert_frame_equal(local.trials, remote.trials)  # rounds of 2 runs either way
    assert len(read_results(tmp_path / "dask" / "store")) == 24


def tune_command(out):
    return [sys.executable, "-m", "swarm_abm.cli", "tune", *SMALL_FLAGS, "--param", *SPACE,
            "--seeds", "6", "--budget", "90", "--jobs", "1", "--test-seeds", "2", "--quiet",
            "--out", str(out)]  # fmt: skip


def test_a_tuning_killed_with_sigkill_resumes_to_the_trials_of_an_uninterrupted_one(tmp_path):
    import optuna

    whole = subprocess.run(tune_command(tmp_path / "whole"), capture_output=True, text=True,
                           timeout=600)  # fmt: skip
    assert whole.returncode == 0, whole.stderr
    out = tmp_path / "killed"
    proc = subprocess.Popen(tune_command(out), start_new_session=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)  # fmt: skip
    deadline = time.monotonic() + 120
    store = out / "store"
    while not (store.is_dir() and len(list(store.glob("part-*"))) >= 10):  # 10 rounds stored
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "no runs stored in 120 s"
        time.sleep(0.01)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    storage = optuna.storages.JournalStorage(
        optuna.storages.journal.JournalFileBackend(str(out / "tune.journal"))
    )
    before = optuna.load_study(study_name="tune", storage=storage).get_trials()
    done = pd.read_csv(tmp_path / "whole" / "trials.csv")
    assert 0 < len(before) < len(done), "the kill came before the first or after the last trial"
    again = subprocess.run(tune_command(out), capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stderr
    resumed = pd.read_csv(out / "trials.csv")
    assert len(resumed) == len(done) and resumed["runs"].sum() == done["runs"].sum() == 90
    pd.testing.assert_frame_equal(resumed, done)  # the same trials, values and best
    rows = read_results(store)
    assert rows["run_key"].is_unique
    assert (rows["variant"].str.startswith("trial-")).sum() <= 90


def test_a_tune_file_gives_the_space_instances_and_budget(tmp_path):
    path = tmp_path / "tuning.toml"
    path.write_text(
        'name = "t"\nseeds = 3\n[grid]\narena = ["side", "random"]\n[fixed]\nrobots = 8\n'
        'p_return = 0.002\n[tune]\nbudget = 60\nobjective = "coverage"\ntest_arena = ["corners"]\n'
        '[tune.params]\nshift = "0:1000"\nbiased_ticks = { low = 10, high = 500, log = true }\n'
        'p_return_rule = ["constant", "time"]\n'
    )
    spec = make_spec(experiment=path)
    assert [d.name for d in spec.space] == ["shift", "biased_ticks", "p_return_rule"]
    assert spec.space[1].integer and spec.space[1].log and spec.space[2].choices
    assert spec.instances == 6 and spec.budget == 60 and spec.objective == "coverage"
    assert spec.test_arenas == ("side", "random", "corners")
    assert make_spec(experiment=path, budget=100, params=["lam=1:9"]).budget == 100


def test_tune_races_its_instances_under_the_noise_its_flag_gives():
    from swarm_abm import cli

    args = cli._build_parser().parse_args(["tune", "--noise", "light.noise_level=0.1"])
    spec = make_spec(noise=args.noise, robots=[8])
    jobs = spec.experiment.jobs()
    assert jobs and all(j.config.noise == "light.noise_level=0.1" for j in jobs)


@pytest.mark.parametrize(
    ("flags", "says"),
    [
        (["--param", "p_retrun=1e-4:1e-2"], "unknown parameter; did you mean 'p_return'?"),
        (["--param", "shift=500:500"], "an empty range"),
        (["--param", "shift=900:100"], "an inverted range"),
        (["--param", "p_return=0:0.1:log"], "a log range must stay above 0"),
        (["--param", "p_return=1e-4:2"], "p_return"),
        (["--param", "biased_ticks=1.5:9"], "whole-number ends"),
        (["--budget", "5"], "the budget is below one race"),
        (["--objective", "goodnes"], "not a metric column of the results store; did you mean"),
        (["--objective", "arena"], "not a metric column"),
        (["--test-arena", "nowhere"], "--test-arena"),
    ],
)
def test_bad_input_is_one_line_and_exit_status_2_and_leaves_the_folder_alone(
    tmp_path, capsys, flags, says
):
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    code = main(["tune", *SMALL_FLAGS, "--seeds", "6", "--out", str(out), "--quiet", *flags])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len([line for line in err if "error" in line]) == 1 and says in err[-1], err
    assert sorted(p.name for p in out.iterdir()) == ["keep.txt"]


@pytest.mark.parametrize(
    ("tune_table", "says"),
    [
        ("[tune]\nbugdet = 10\n", "tune.bugdet: unknown key; did you mean 'budget'?"),
        ("[tune]\nparams = 3\n", "tune.params: expected a table [tune.params]"),
        ("[tune.params]\nshift = { low = 1 }\n", "tune.params.shift: expected a table"),
        ("[tune.params]\nlam = [2.0]\n", "two or more distinct values"),
        ('[tune]\ndirection = "up"\n', "tune.direction: invalid value"),
    ],
)
def test_a_bad_tune_table_is_one_line_naming_the_file_and_key(tmp_path, capsys, tune_table, says):
    path = tmp_path / "t.toml"
    path.write_text('[grid]\narena = ["side"]\n' + tune_table)
    code = main(["tune", "--experiment", str(path), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and says in err[0] and str(path) in err[0], err
    assert not (tmp_path / "out").exists()


def test_a_folder_of_another_tuning_is_refused_and_kept(tmp_path):
    small_tuning(tmp_path / "out", budget=12, test=False, seeds=3)
    before = sorted(p.name for p in (tmp_path / "out").iterdir())
    with pytest.raises(SwarmConfigError, match="the folder holds another tuning"):
        small_tuning(tmp_path / "out", budget=12, test=False, seeds=3, params=["lam=1:9"])
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == before


def test_parse_dimension_takes_ranges_logs_ints_and_choices():
    assert parse_dimension("p_return=1e-4:1e-2:log").log
    ticks = parse_dimension("reconnaissance_ticks=1:50")
    assert ticks.integer and (ticks.low, ticks.high) == (1, 50)
    assert parse_dimension("p_return_rule=constant,time").choices == ("constant", "time")
    with pytest.raises(SwarmConfigError, match="named values takes a list"):
        parse_dimension("p_return_rule=1:2")


def test_ctrl_c_in_the_held_out_test_raises_with_the_tuning_so_far_and_the_call_resumes(
    tmp_path, monkeypatch
):
    from swarm_abm import tune as tuning
    from swarm_abm.sweep import SweepInterrupted

    real = tuning.run_sweep

    def interrupted(jobs, store, **kwargs):  # Ctrl-C at the held-out test's first run
        raise SweepInterrupted(None, "interrupted")

    monkeypatch.setattr(tuning, "run_sweep", interrupted)
    with pytest.raises(SweepInterrupted) as stop:
        small_tuning(tmp_path / "out", budget=12)
    partial = stop.value.partial
    assert partial.interrupted and partial.runs_spent == 12 and partial.best
    assert partial.test.empty and "held-out test" in str(stop.value)
    assert not (tmp_path / "out" / "test.csv").exists()
    monkeypatch.setattr(tuning, "run_sweep", real)  # the same call resumes: only the test runs
    again = small_tuning(tmp_path / "out", budget=12)
    assert again.runs_spent == 12 and again.best == partial.best and not again.test.empty
