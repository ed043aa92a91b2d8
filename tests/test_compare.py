"""swarm-abm compare: paired seeds, tables, tests, files."""

import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from swarm_abm.comparison import make_jobs, paired_tests
from swarm_abm.runner import RunConfig
from swarm_abm.sweep import paired_seeds


def test_paired_seeds_come_from_one_root_and_do_not_depend_on_the_grid_size():
    a = paired_seeds(7, 2, 5)
    b = paired_seeds(7, 3, 8)
    assert np.array_equal(a, b[:2, :5])
    assert len(set(a.ravel())) == a.size
    assert not np.array_equal(a, paired_seeds(8, 2, 5))


def test_every_walk_gets_the_same_seeds_in_a_cell():
    cell = RunConfig(robots=10, cluster_size=3, boxes=0)
    jobs = make_jobs(["levy", "ballistic"], [cell], 4, 1)
    by_walk = {w: [j.seed for j in jobs if j.variant == w] for w in ("levy", "ballistic")}
    assert by_walk["levy"] == by_walk["ballistic"] and len(by_walk["levy"]) == 4


def test_paired_test_of_identical_walks_is_not_significant_and_holm_adjusts():
    frame = pd.DataFrame(
        {
            "cell": 0,
            "replicate": list(range(6)) * 3,
            "variant": ["a"] * 6 + ["b"] * 6 + ["c"] * 6,
            "goodness": [0.1, 0.2, 0.3, 0.4, 0.5, 0.6] * 2 + [0.9, 0.8, 0.95, 0.85, 0.99, 0.7],
        }
    )
    tests = paired_tests(frame)
    ab = tests[(tests.walk_a == "a") & (tests.walk_b == "b")].iloc[0]
    assert ab.p_value == 1.0
    assert (tests.p_holm >= tests.p_value).all()


def run_cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "swarm_abm.cli", *args], capture_output=True, text=True
    )


def test_compare_runs_paired_walks_and_writes_results_tables_and_figure(tmp_path):
    out = tmp_path / "cmp"
    res = run_cli(
        "compare",
        "--walk",
        "levy",
        "ballistic",
        "--seeds",
        "3",
        "--ticks",
        "200",
        "--robots",
        "12",
        "--boxes",
        "2",
        "--root-seed",
        "5",
        "--jobs",
        "2",
        "--out-dir",
        str(out),
    )
    assert res.returncode == 0, res.stderr
    assert "mean goodness [95% CI]" in res.stdout and "levy vs ballistic" in res.stdout
    frame = pd.read_csv(out / "results.csv")
    assert len(frame) == 6 and set(frame["variant"]) == {"levy", "ballistic"}
    seeds = frame.pivot(index="replicate", columns="variant", values="seed")
    assert (seeds["levy"] == seeds["ballistic"]).all()
    assert (frame["root_seed"] == 5).all()
    meta = json.loads((out / "compare.json").read_text())
    assert meta["root_seed"] == 5 and meta["walks"] == ["levy", "ballistic"]
    assert (out / "et.png").stat().st_size > 10_000


@pytest.mark.parametrize(
    ("args", "text"),
    [
        (["--walk", "levvy", "ballistic"], "did you mean 'levy'"),
        (["--walk", "levy"], "at least two walks"),
        (["--walk", "levy", "levy"], "twice"),
        (["--walk", "levy", "ballistic", "--robots", "500"], "robots"),
        (["--walk", "levy", "phototaxis"], "not a walk"),
        (
            ["--walk", "levy", "ballistic", "--noise", "light.noise_level=-1"],
            "must not be negative",
        ),
    ],
)
def test_compare_bad_input_is_a_clear_error_before_anything_runs(tmp_path, args, text):
    res = run_cli("compare", *args, "--out-dir", str(tmp_path / "x"))
    assert res.returncode == 2 and text in res.stderr and "Traceback" not in res.stderr
    assert not (tmp_path / "x" / "results.csv").exists()


def test_swarm_abm_compare_returns_frames_and_tests_writes_them_and_resumes_from_its_store(
    tmp_path,
):
    import swarm_abm

    kwargs = dict(robots=[5], boxes=[0], seeds=3, root_seed=2, ticks=60, jobs=1,
                  progress=False, store=tmp_path / "runs")  # fmt: skip
    result = swarm_abm.compare(["levy", "ballistic"], **kwargs)
    assert result.complete and len(result.frame) == 6
    assert set(result.summary["walk"]) == {"levy", "ballistic"} and len(result.tests) == 1
    seeds = result.frame.pivot(index="replicate", columns="variant", values="seed")
    assert (seeds["levy"] == seeds["ballistic"]).all()
    again = swarm_abm.compare(["levy", "ballistic"], **kwargs)
    assert again.outcome.skipped == 6 and again.outcome.succeeded == 0
    pd.testing.assert_frame_equal(again.frame, result.frame)
    written = result.write(tmp_path / "out")
    assert [p.name for p in written] == ["results.csv", "summary.csv", "tests.csv", "et.png",
                                         "compare.json"]  # fmt: skip
    assert "levy vs ballistic" in result.text()


def test_compare_runs_every_walk_with_the_noise_it_is_given(tmp_path):
    import swarm_abm

    result = swarm_abm.compare(["levy", "ballistic"], robots=[5], boxes=[0], seeds=2,
                               root_seed=2, ticks=40, jobs=1, progress=False,
                               noise="proximity.noise_level=0.1")  # fmt: skip
    assert result.complete and (result.frame["noise"] == "proximity.noise_level=0.1").all()
    assert result.settings["noise"] == "proximity.noise_level=0.1"
    quiet = swarm_abm.compare(["levy", "ballistic"], robots=[5], boxes=[0], seeds=2,
                              root_seed=2, ticks=40, jobs=1, progress=False)  # fmt: skip
    assert (quiet.frame["noise"] == "none").all() and quiet.settings["noise"] is None


def test_swarm_abm_compare_is_callable_straight_after_import_swarm_abm():
    code = ("import swarm_abm\n"
            "assert callable(swarm_abm.compare) and swarm_abm.Comparison\n"
            "from swarm_abm import compare\n"
            "from swarm_abm.comparison import compare as defined, make_jobs\n"
            "assert compare is defined is swarm_abm.compare and make_jobs\n")  # fmt: skip
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr


def test_a_grid_axis_may_be_any_iterable_of_values_but_a_string(tmp_path):
    import numpy as np

    from swarm_abm.comparison import compare

    result = compare(["levy", "ballistic"], robots=np.array([4, 6]), boxes=range(2, 3), seeds=1,
                     ticks=10, jobs=1, progress=False, store=tmp_path / "store")  # fmt: skip
    assert sorted(result.frame["robots"].tolist()) == [4, 4, 6, 6]
    assert set(result.frame["boxes"]) == {2} and [c.robots for c in result.cells] == [4, 6]


@pytest.mark.parametrize("axis, value", [("robots", 10), ("arena", "side"), ("boxes", 20)])
def test_compare_with_one_value_where_the_grid_takes_a_list_says_so(axis, value):
    from swarm_abm.comparison import compare
    from swarm_abm.errors import SwarmConfigError

    with pytest.raises(SwarmConfigError) as e:
        compare(["levy", "ballistic"], seeds=1, ticks=10, progress=False, **{axis: value})
    assert str(e.value) == (f"{axis}: {axis} is one of the grid's axes: a list of values "
                            f"(got {value!r}); allowed: a list or tuple, e.g. "
                            f"{axis}=[{value!r}]")  # fmt: skip


def test_ctrl_c_in_compare_raises_once_the_finished_runs_are_kept(tmp_path, monkeypatch):
    # a notebook loop or a script stops at Ctrl-C, as anywhere in Python; nothing finished
    # is lost: the store has the runs and the exception's .partial compares them
    import swarm_abm
    from swarm_abm import sweep

    real, calls = sweep._run, []

    def run(item):  # Ctrl-C while the third run is under way
        calls.append(item)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real(item)

    monkeypatch.setattr(sweep, "_run", run)
    with pytest.raises(sweep.SweepInterrupted) as stop:
        swarm_abm.compare(["levy", "ballistic"], robots=[8], seeds=2, ticks=100, jobs=1,
                          root_seed=5, store=tmp_path / "s", progress=False)  # fmt: skip
    assert isinstance(stop.value, KeyboardInterrupt)
    partial = stop.value.partial
    assert partial.outcome.interrupted and not partial.complete and len(partial.frame) == 2
    assert len(swarm_abm.read_results(tmp_path / "s")) == 2
    assert "interrupted" in str(stop.value) and "ballistic" in partial.text()
    monkeypatch.setattr(sweep, "_run", real)  # the same call resumes: the two runs left
    again = swarm_abm.compare(["levy", "ballistic"], robots=[8], seeds=2, ticks=100, jobs=1,
                              root_seed=5, store=tmp_path / "s", progress=False)  # fmt: skip
    assert again.complete and again.outcome.skipped == 2 and again.outcome.succeeded == 2


def test_compare_refuses_a_sweeps_store_or_a_folder_of_other_files(tmp_path):
    # their runs would join the sweep's report, or a part file would land among the
    # user's files: one line each, before any run
    import swarm_abm
    from swarm_abm.errors import SwarmConfigError
    from swarm_abm.experiment import load_experiment
    from swarm_abm.store import ResultsStore

    swept = ResultsStore(tmp_path / "swept")
    swept.write_manifest(load_experiment("study").manifest())
    (tmp_path / "notes").mkdir()
    (tmp_path / "notes" / "todo.txt").write_text("hello")
    for folder, words in (("swept", "the store of a sweep"), ("notes", "other files")):
        with pytest.raises(SwarmConfigError, match=words) as refused:
            swarm_abm.compare(["levy", "ballistic"], robots=[8], seeds=1, ticks=50, jobs=1,
                              store=tmp_path / folder, progress=False)  # fmt: skip
        assert refused.value.key == "--store" and "a new folder" in str(refused.value)
    assert list((tmp_path / "notes").iterdir()) == [tmp_path / "notes" / "todo.txt"]
