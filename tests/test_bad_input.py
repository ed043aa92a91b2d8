"""Malformed input, table-driven: one line on stderr naming the key, exit 2, no traceback."""

import os
import subprocess
import sys

import pytest
from malformed import ARENA_FILES, STUDY_STATES

from swarm_abm.cli import main

# (controller file text, words the message must contain)
CONTROLLERS = [
    (STUDY_STATES + "[parameters]\njoin_distance = [0.3]\n", ["join_distance"]),
    (STUDY_STATES + '[parameters]\nshift = "500"\n', ["shift", "'500'"]),
    (STUDY_STATES + "[parameters]\nshift = nan\n", ["shift"]),
    (STUDY_STATES + "[parameters]\nkappa = inf\n", ["kappa"]),
    (STUDY_STATES + "[parameters]\nlam = -1\n", ["lam"]),
    (STUDY_STATES + "[parameters]\npatience = 0\n", ["patience"]),
    (STUDY_STATES + "[parameters]\np_return = 1.5\n", ["p_return"]),
    (STUDY_STATES + "[parameters]\ncluster_size = 0\n", ["cluster_size"]),
    (STUDY_STATES + "[parameters]\ncluster_size = true\n", ["cluster_size"]),
    (STUDY_STATES + "[parameters]\nbiased_ticks = -5\n", ["biased_ticks"]),
    (STUDY_STATES + '[parameters]\njoin = "sometimes"\n', ["join", "always"]),
    (STUDY_STATES + "[parameters]\nclustersize = 3\n", ["clustersize"]),
    (STUDY_STATES.replace('name = "phototaxis", weight = 0.5', 'name = "phototaxis", weight = nan'),
     ["weight"]),
    (STUDY_STATES.replace("gain = 0.1", "gain = nan"), ["gain"]),
    (STUDY_STATES.replace("gain = 0.1", "gain = inf"), ["gain"]),
    (STUDY_STATES.replace('{ name = "ballistic" }]\n[states.biased',
                          '{ name = "levy", params = { alpha = nan } }]\n[states.biased', 1),
     ["alpha"]),
    ("", ["exploring", "stand still"]),
    ("[states.exploring]\nbehaviours = []\n", ["exploring"]),
    (STUDY_STATES + '[states.resting]\nbehaviours = [{ name = "ballistic" }]\n',
     ["resting", "stand still"]),
    (STUDY_STATES.replace('name = "ballistic"', 'name = "balistic"', 1), ["balistic"]),
    (STUDY_STATES.replace('{ name = "ballistic" }]\n[states.biased',
                          '{ name = "levy", params = { alpah = 1.2 } }]\n[states.biased', 1),
     ["alpah", "did you mean 'alpha'?"]),
    ("[states\n", ["TOML"]),
    (STUDY_STATES + "[parameters]\njoin_distance = [0.3, 0.2]\n", ["join_distance", "low <= high"]),
    (STUDY_STATES + '[parameters]\np_return_rule = "sometimes"\n', ["p_return_rule", "constant"]),
    (STUDY_STATES + "[parameters]\nreconnaissance_ticks = 2.5\n", ["reconnaissance_ticks"]),
    ("parameters = 3\n" + STUDY_STATES, ["parameters", "table"]),
    (STUDY_STATES + "[parameters]\nlandmark_range = 0\n", ["landmark_range", "> 0"]),
    ("states = 3\n", ["states", "table"]),
    ("[states.exploring]\nbehaviours = 3\n", ["states.exploring.behaviours", "list"]),
    ("[states.exploring]\nbehaviours = [3]\n", ["states.exploring.behaviours[0]"]),
    ("[states.exploring]\nbehaviours = [{ weight = 1.0 }]\n",
     ["states.exploring.behaviours[0].name", "missing"]),
    ('[states.exploring]\nbehaviours = [{ name = "levy", params = 3 }]\n',
     ["states.exploring.behaviours[0].params"]),
    ('[states.exploring]\nbehaviours = [{ name = "levy", weight = "heavy" }]\n',
     ["states.exploring.behaviours[0].weight", "'heavy'"]),
    (STUDY_STATES.replace('{ name = "ballistic" }]\n[states.biased',
                          '{ name = "levy", params = { beta = 1 } }]\n[states.biased', 1),
     ["beta", "alpha"]),
    (STUDY_STATES.replace('{ name = "ballistic" }]\n[states.biased',
                          '{ name = "ballistic", params = { speed = 1 } }]\n[states.biased', 1),
     ["speed", "0.15"]),
    ('[states.flying]\nbehaviours = [{ name = "levy" }]\n', ["states.flying", "exploring"]),
    (STUDY_STATES + '[states.waiting]\nbehaviours = [{ name = "ballistic" }]\n',
     ["waiting", "stand still"]),
    (STUDY_STATES + "[extras]\nx = 1\n", ["extras", "states, parameters"]),
    (STUDY_STATES + "[sensors.proximity]\nnoise_level = -0.1\n",
     ["sensors.proximity.noise_level", "must not be negative"]),
    (STUDY_STATES + "[sensors.range_and_bearing]\npacket_drop_prob = 1.5\n",
     ["sensors.range_and_bearing.packet_drop_prob", "at most 1"]),
    (STUDY_STATES + "[sensors.proxmity]\nnoise_level = 0.1\n",
     ["sensors.proxmity", "did you mean 'proximity'?"]),
    (STUDY_STATES + "[sensors.light]\nnoise = 0.1\n", ["sensors.light.noise", "noise_level"]),
    (STUDY_STATES + "[sensors.differential_steering]\nfactor_stddev = 0.1\n",
     ["sensors.differential_steering", "proximity"]),
    (STUDY_STATES + "[actuators.differential_steering]\nfactor_stddev_left = -1\n",
     ["actuators.differential_steering.factor_stddev_left", "must not be negative"]),
    (STUDY_STATES + "[actuators.differential_steering]\nbias_avg = nan\n",
     ["actuators.differential_steering.bias_avg"]),
]  # fmt: skip


@pytest.mark.parametrize(("text", "words"), CONTROLLERS)
def test_a_malformed_controller_file_is_one_line_naming_the_key(tmp_path, capsys, text, words):
    path = tmp_path / "controller.toml"
    path.write_text(text)
    assert main(["run", "--controller", str(path), "--ticks", "5", "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("swarm-abm: error:") and "\n" not in err and "Traceback" not in err
    assert str(path) in err
    for word in words:
        assert word in err


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["run", "--walk", "levy:alpha=nan"], ["alpha"]),
        (["run", "--walk", "levy:alpha=inf"], ["alpha"]),
        (["run", "--walk", "levvy"], ["levvy", "levy"]),
        (["run", "--robots", "-3"], ["--robots"]),
        (["run", "--boxes", "-1"], ["--boxes"]),
        (["run", "--ticks", "0"], ["--ticks"]),
        (["run", "--arena", "sidee"], ["sidee", "side"]),
        (["validate", "--reference", "study", "--alpha", "2"], ["--alpha"]),
        (["run", "--walk", "levy:alpha"], ["alpha", "param=value"]),
        (["run", "--walk", "levy:alpha=x"], ["alpha", "'x'"]),
        (["run", "--walk", "levy:beta=1"], ["beta", "alpha"]),
        (["run", "--walk", "levy:alpah=1.2"], ["alpah", "did you mean 'alpha'?"]),
        (["run", "--walk", "levy_correlated:rh=0.5"], ["rh", "did you mean 'rho'?"]),
        (["run", "--walk", "levy:alpha=3"], ["alpha", "(0, 2]"]),
        (["run", "--walk", "ballistic:speed=-1"], ["speed"]),
        (["run", "--walk", "brownian:sigma=1e999"], ["sigma"]),
        (["run", "--walk", "phototaxis"], ["phototaxis", "walk"]),
        (["run", "--walk", "tangential_avoidance"], ["tangential_avoidance", "walk"]),
        (["run", "--walk", ""], ["--walk"]),
        (["run", "--robots", "many"], ["--robots", "'many'"]),
        (["run", "--cluster-size", "0"], ["--cluster-size"]),
        (["run", "--ticks", "1e13"], ["--ticks", "1e13"]),
        (["run", "--join", "sometimes"], ["--join", "always"]),
        (["run", "--arena", "/no/such/arena.toml"], ["/no/such/arena.toml", "no such arena"]),
        (["run", "--controller", "/no/such/ctl.toml"], ["/no/such/ctl.toml", "no such"]),
        (["run", "--seed", "-1"], ["--seed"]),
        (["run", "--agent-every", "-2"], ["--agent-every"]),
        (["compare", "--walk", "levy"], ["--walk", "two or more"]),
        (["compare", "--walk", "levy", "levvy"], ["levvy"]),
        (["schema", "arenas"], ["arena", "controller"]),
        (["nope"], ["nope"]),
        (["run", "--noise", "proximity.noise_level=-0.1"], ["--noise", "proximity.noise_level"]),
        (
            ["run", "--noise", "range_and_bearing.packet_drop_prob=1.5"],
            ["packet_drop_prob", "from 0 to 1"],
        ),
        (["run", "--noise", "proxmity.noise_level=0.1"], ["proxmity", "did you mean 'proximity'?"]),
        (["run", "--noise", "proximity.level=0.1"], ["level", "did you mean 'noise_level'?"]),
        (["run", "--noise", "proximity.noise_level"], ["--noise", "device.attribute=value"]),
        (["run", "--noise", "ground.noise_level=x"], ["ground.noise_level", "'x'"]),
        (
            ["sweep", "--noise", "light.noise_level=-1", "--store", "/tmp/never"],
            ["light.noise_level", ">= 0"],
        ),
    ],
)
def test_bad_flags_are_one_line_naming_the_flag(capsys, argv, words):
    try:
        code = main([*argv, "--quiet"] if argv[0] == "run" else argv)
    except SystemExit as exit:  # argparse's own checks
        code = exit.code
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("swarm-abm: error:"), err
    for word in words:
        assert word in err[0]


@pytest.mark.parametrize(("text", "key", "value"), ARENA_FILES, ids=[k for _, k, _ in ARENA_FILES])
def test_a_malformed_arena_file_is_one_line_naming_the_file_and_key(
    tmp_path, capsys, text, key, value
):
    path = tmp_path / "arena.toml"
    path.write_text(text)
    assert main(["run", "--arena", str(path), "--ticks", "5", "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("swarm-abm: error:") and "\n" not in err and "Traceback" not in err
    assert f"{path}: {key}: " in err and value in err


def test_the_tables_cover_at_least_sixty_malformed_inputs():
    flags = test_bad_flags_are_one_line_naming_the_flag.pytestmark[0].args[1]
    assert len(CONTROLLERS) + len(flags) + len(ARENA_FILES) >= 60


def test_a_cluster_larger_than_the_swarm_is_a_one_line_warning(capsys):
    assert main(["run", "--robots", "3", "--cluster-size", "5", "--ticks", "5", "--quiet"]) == 0
    err = capsys.readouterr().err
    assert "swarm-abm: warning: cluster size 5 is larger than the swarm (3 robots)" in err


def test_a_run_too_large_for_the_machine_is_refused_before_anything_is_allocated(capsys):
    assert main(["run", "--ticks", "100000000000000", "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "GiB of memory" in err and "ticks" in err


def test_an_arena_too_large_for_the_machine_is_refused(tmp_path, capsys):
    path = tmp_path / "huge.toml"
    path.write_text("[arena]\nsize = [100000.0, 100000.0]\n")
    assert main(["run", "--arena", str(path), "--quiet"]) == 2
    assert "GiB of memory" in capsys.readouterr().err


@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="needs Linux's /proc")
@pytest.mark.parametrize("argv", [["schema", "arena", "--out"], ["nfa", "--out"]])
def test_an_output_path_that_cannot_be_written_is_one_line_naming_it(capsys, argv):
    # /proc takes no new file, even for root (who may write anywhere else)
    out = f"/proc/swarm-abm-test{'.json' if 'schema' in argv else '.svg'}"
    assert main([*argv, out]) == 1
    err = capsys.readouterr().err
    assert err.strip().splitlines() == [f"swarm-abm: error: {out}: No such file or directory"]


def test_a_reader_that_closes_the_pipe_gets_no_traceback():
    # swarm-abm plugins | head -1: the pipe is closed before the listing is written
    proc = subprocess.Popen([sys.executable, "-m", "swarm_abm.cli", "plugins"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)  # fmt: skip
    proc.stdout.close()
    err = proc.stderr.read().decode()
    proc.wait(timeout=120)
    assert err == "" and proc.returncode == 1


def test_a_numpy_value_reads_as_a_plain_number_in_the_message():
    import numpy as np

    from swarm_abm.errors import SwarmConfigError

    err = SwarmConfigError("a count below zero", key="t3", value=np.int64(-30))
    assert str(err) == "t3: a count below zero (got -30)" and type(err.value) is int


def test_report_of_a_folder_without_runs_names_it_and_leaves_no_output_folder(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    assert main(["report", str(tmp_path / "empty"), "--out-dir", str(tmp_path / "rep")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"swarm-abm: error: {tmp_path / 'empty'}: no finished run")
    assert "allowed: a store written by swarm-abm sweep or compare" in err
    assert not (tmp_path / "rep").exists()


def test_missing_inputs_are_named_for_what_they_are(tmp_path, capsys):
    (tmp_path / "adir").mkdir()
    cases = [
        (["run", "--controller", str(tmp_path / "adir")], "a folder, not a controller file"),
        (["store", "check", str(tmp_path / "nosuch")], "no such folder"),
        (["sweep", "--experiment", str(tmp_path / "nosuch.toml")], "allowed: arena_6x6, noise"),
    ]
    for argv, words in cases:
        assert main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and words in err[0], err


def test_a_reference_layout_that_is_no_arena_names_the_file_and_row(tmp_path, capsys):
    import pandas as pd

    from swarm_abm.validation import shipped

    frame = pd.read_csv(shipped("study"))
    frame.loc[3, "layout"] = "nosuch"
    path = tmp_path / "ref.csv"
    frame.to_csv(path, index=False)
    assert main(["validate", "--reference", str(path), "--out-dir", str(tmp_path / "v")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"swarm-abm: error: {path}, row 5: layout: unknown built-in arena")
