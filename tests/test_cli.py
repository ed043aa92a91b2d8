"""The swarm-abm command as a user types it."""

import json
import subprocess
import sys

import pandas as pd
import pytest

from swarm_abm.cli import main


def test_run_prints_times_goodness_seed_and_wall_time(capsys):
    assert main(["run", "--ticks", "200", "--seed", "11", "--robots", "10", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "seed=11" in out and "goodness" in out and "wall time" in out
    assert out.count("never (T = 200)") + out.count("tick ") >= 4


def test_run_writes_parquet_data_and_a_json_record_with_the_seed(tmp_path, capsys):
    out = tmp_path / "run.parquet"
    assert (
        main(
            [
                "run",
                "--ticks",
                "100",
                "--seed",
                "5",
                "--robots",
                "8",
                "--quiet",
                "--out",
                str(out),
                "--agent-every",
                "50",
            ]
        )
        == 0
    )
    frame = pd.read_parquet(out)
    assert len(frame) == 101 and (frame["seed"] == 5).all()
    agents = pd.read_parquet(tmp_path / "run.agents.parquet")
    assert set(agents["state"]) <= {
        "resting",
        "exploring",
        "returning",
        "waiting",
        "biased_exploration",
        "reconnaissance",
        "unexplored",
        "explored",
    }
    record = json.loads((tmp_path / "run.parquet.json").read_text())
    assert record["seed"] == 5 and record["config"]["robots"] == 8
    assert len(record["exploration_times"]) == 4


def test_run_writes_csv(tmp_path):
    out = tmp_path / "run.csv"
    assert (
        main(["run", "--ticks", "20", "--seed", "1", "--robots", "4", "--quiet", "--out", str(out)])
        == 0
    )
    assert len(pd.read_csv(out)) == 21


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_run_out_writes_exploration_times_as_integer_columns_t1_to_tk(tmp_path, suffix):
    out = tmp_path / f"run{suffix}"
    args = ["run", "--ticks", "200", "--seed", "1", "--robots", "10", "--cluster-size", "1"]
    assert main([*args, "--quiet", "--out", str(out)]) == 0
    frame = pd.read_csv(out) if suffix == ".csv" else pd.read_parquet(out).reset_index()
    record = json.loads((tmp_path / f"run{suffix}.json").read_text())
    times = [f"t{i + 1}" for i in range(len(record["exploration_times"]))]
    assert "exploration_times" not in frame.columns
    assert list(frame.columns[frame.columns.get_loc("t1") :][: len(times)]) == times
    assert all(frame[t].dtype == "int64" for t in times)
    assert frame[times].iloc[-1].tolist() == record["exploration_times"]  # the run's own
    assert frame[times].iloc[0].tolist() == [200] * len(times)  # the horizon: not yet
    assert (frame["landmarks_explored"] == (frame[times] < 200).sum(axis=1)).all()


def test_run_out_creates_the_missing_folders_as_the_help_example_needs(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    args = ["run", "--ticks", "20", "--seed", "1", "--robots", "4", "--quiet"]
    assert main([*args, "--out", "runs/x.csv"]) == 0
    assert len(pd.read_csv(tmp_path / "runs" / "x.csv")) == 21
    assert (tmp_path / "runs" / "x.csv.json").is_file()
    assert main([*args, "--out", "deeper/still/x.parquet"]) == 0
    assert (tmp_path / "deeper" / "still" / "x.parquet").is_file()


def cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "swarm_abm.cli", *args], capture_output=True, text=True
    )


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["run", "--arena", "nope"], "unknown built-in arena"),
        (["run", "--robots", "-3"], "--robots"),
        (["run", "--boxes", "-1"], "--boxes"),
        (["run", "--boxes", "400", "--ticks", "5"], "boxes"),
        (["run", "--robots", "300", "--ticks", "5"], "robots"),
        (["run", "--out", "results.xlsx"], ".parquet or .csv"),
        (["run", "--out", "/dev/null/r.csv"], "exists and is not a folder"),
        (["run", "--join", "sometimes"], "--join"),
        (["bench", "--only", "fastest"], "unknown benchmark scenario"),
    ],
)
def test_bad_input_is_one_clear_line_and_exit_2_without_traceback(args, expected):
    res = cli(*args)
    assert res.returncode == 2
    assert expected in res.stderr
    assert "Traceback" not in res.stderr


def test_malformed_arena_file_names_the_file_and_key(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[arena]\nsize = [4.0, 'wide']\n")
    res = cli("run", "--arena", str(bad), "--ticks", "5")
    assert res.returncode == 2 and "bad.toml" in res.stderr and "arena.size" in res.stderr
    assert "Traceback" not in res.stderr
    broken = tmp_path / "broken.toml"
    broken.write_text("[arena\n")
    res = cli("run", "--arena", str(broken), "--ticks", "5")
    assert res.returncode == 2 and "broken.toml" in res.stderr


def test_arenas_lists_the_built_ins(capsys):
    assert main(["arenas"]) == 0
    out = capsys.readouterr().out
    for name in ("side", "cardinal", "corners", "random", "side_6x6", "side_8x8"):
        assert name in out


def test_help_explains_every_run_flag(capsys):
    with pytest.raises(SystemExit):
        main(["run", "--help"])
    out = capsys.readouterr().out
    for flag in (
        "--arena",
        "--robots",
        "--cluster-size",
        "--boxes",
        "--ticks",
        "--seed",
        "--join",
        "--out",
        "--agent-every",
    ):
        assert flag in out


def test_a_flag_that_must_be_given_tells_no_default(capsys):
    with pytest.raises(SystemExit):
        main(["compare", "--help"])
    out = capsys.readouterr().out
    walk = out[out.index("\n  --walk") : out.index("\n  --arena")]
    assert "two or more walks" in walk and "default" not in walk
    assert "(default:" in out[out.index("\n  --arena") :]  # the others still tell theirs


def test_run_that_cannot_write_its_output_saves_it_elsewhere_and_says_where(
    tmp_path, monkeypatch, capsys
):
    monkeypatch.setenv("TMPDIR", str(tmp_path / "rescue"))
    (tmp_path / "rescue").mkdir()
    import tempfile

    monkeypatch.setattr(tempfile, "tempdir", None)
    from swarm_abm import cli

    folder = tmp_path / "disk"
    folder.mkdir()
    blocked = folder / "out.csv"
    write = cli._write_frame

    def folder_gone_during_the_run(frame, path):
        if folder.exists():
            folder.rmdir()  # e.g. an unmounted disk: writing fails after the run
        write(frame, path)

    monkeypatch.setattr(cli, "_write_frame", folder_gone_during_the_run)
    assert (
        main(
            [
                "run",
                "--ticks",
                "30",
                "--seed",
                "9",
                "--robots",
                "4",
                "--quiet",
                "--out",
                str(blocked),
            ]
        )
        == 1
    )
    err = capsys.readouterr().err
    assert "could not write" in err and "saved the run" in err
    saved = tmp_path / "rescue" / "swarm-abm-run-9.csv"
    assert len(pd.read_csv(saved)) == 31
    assert json.loads((tmp_path / "rescue" / "swarm-abm-run-9.csv.json").read_text())["seed"] == 9


def test_an_output_path_that_is_a_folder_is_refused_before_the_run(tmp_path, capsys):
    folder = tmp_path / "out.csv"
    folder.mkdir()
    assert main(["run", "--ticks", "5", "--quiet", "--out", str(folder)]) == 2
    assert "--out: is a folder, not a file" in capsys.readouterr().err


def test_a_long_run_shows_progress_lines_when_stderr_is_not_a_terminal(monkeypatch, capsys):
    from swarm_abm import cli, console

    monkeypatch.setattr(console, "PROGRESS_EVERY", 0.0)
    assert cli.main(["run", "--robots", "3", "--ticks", "40", "--seed", "1"]) == 0
    lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.startswith("swarm-abm: tick")]
    assert lines and lines[0].startswith("swarm-abm: tick 1 of 40")
    assert main_quiet_prints_nothing(capsys)


def main_quiet_prints_nothing(capsys):
    from swarm_abm import cli

    cli.main(["run", "--robots", "3", "--ticks", "20", "--seed", "1", "--quiet"])
    return "swarm-abm: tick" not in capsys.readouterr().err


def test_bench_compare_prints_the_speed_up_and_the_machine_normalised_one(tmp_path):
    import json

    from swarm_abm.bench import format_comparison, read_results

    ref = tmp_path / "ref.json"
    ref.write_text(
        json.dumps(
            {
                "machine": {"reference_ms": 20.0},
                "scenarios": [{"scenario": "study-heaviest", "median_s": 4.0}],
            }
        )
    )
    rows = [{"scenario": "study-heaviest", "median_s": 1.0}, {"scenario": "new", "median_s": 2.0}]
    text = format_comparison(rows, {"reference_ms": 10.0}, read_results(ref))
    line = [ln for ln in text.splitlines() if ln.startswith("study-heaviest")][0]
    # 4x faster in seconds; this machine is twice as fast, so 2x per machine speed
    assert "4.00x" in line and line.rstrip().endswith("2.00x")
    assert "not in the reference" in text
    old = tmp_path / "old.json"  # the earlier format: a bare list of rows
    old.write_text(json.dumps([{"scenario": "study-heaviest", "median_s": 2.0}]))
    assert "2.00x" in format_comparison(rows[:1], {"reference_ms": 10.0}, read_results(old))


def test_bench_compare_with_a_bad_file_is_one_line_before_anything_runs(tmp_path, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    assert main(["bench", "--compare", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and str(bad) in err


def test_a_slow_start_says_what_it_is_doing_and_a_quick_one_says_nothing(capsys):
    import time

    from swarm_abm.console import NoticeIfSlow as _NoticeIfSlow

    with _NoticeIfSlow("compiling the simulation kernels", after=0.05):
        time.sleep(0.3)
    assert capsys.readouterr().err == "swarm-abm: compiling the simulation kernels\n"
    with _NoticeIfSlow("compiling", after=0.5):
        pass
    with _NoticeIfSlow("compiling", after=0.05, quiet=True):
        time.sleep(0.2)
    time.sleep(0.6)
    assert capsys.readouterr().err == ""


def _run_lines(capsys, *extra):
    args = ["run", "--ticks", "300", "--seed", "4", "--robots", "12", "--quiet", *extra]
    assert main(args) == 0
    return capsys.readouterr().out.splitlines()


def test_run_says_which_tick_ran_and_both_give_the_same_results(capsys):
    fast = _run_lines(capsys, "--tick", "compiled")
    slow = _run_lines(capsys, "--tick", "python")

    def wall(lines):
        return next(line for line in lines if line.startswith("wall time"))

    def results(lines):  # every line but the wall time (and a first run's compile time)
        return [ln for ln in lines if not ln.startswith("wall time") and "(plus" not in ln]

    assert wall(fast).endswith("compiled)") and wall(slow).endswith("forces in Python)")
    assert results(fast) == results(slow)
    assert sum(line.startswith(("goodness", "  ")) for line in results(fast)) == 5


def test_run_tick_compiled_with_a_plugin_walk_is_one_line_naming_the_flag(capsys):
    import numpy as np

    from swarm_abm import register
    from swarm_abm.behaviour import Behaviour, polar
    from swarm_abm.registry import REGISTRY

    @register
    class _Drift(Behaviour):
        name = "test_cli_drift"
        kind = "walk"

        def forces(self, view):
            return polar(0.05, np.zeros(view.size))

    try:
        assert main(["run", "--walk", "test_cli_drift", "--tick", "compiled", "--quiet"]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1
        assert "--tick" in err and "compiled" in err and "python" in err
    finally:
        REGISTRY.unregister("test_cli_drift")
