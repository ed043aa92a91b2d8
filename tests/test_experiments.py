"""Experiments as data: the study's grids shipped, bad files one clear error, paired seeds."""

import subprocess
import sys

import pytest

from swarm_abm.cli import main
from swarm_abm.errors import InvalidFileError
from swarm_abm.experiment import (
    PARAMETERS,
    builtin_experiments,
    experiment_from_dict,
    load_experiment,
)
from swarm_abm.store import run_key


def test_with_no_grid_a_sweep_is_the_studys_27_configurations_with_10_seeds():
    jobs = load_experiment("study").jobs()
    assert len(jobs) == 270 and len({run_key(j.config, j.seed) for j in jobs}) == 270
    configs = {(j.config.robots, j.config.cluster_size, j.config.boxes) for j in jobs}
    assert configs == {(r, n, b) for r in (20, 30, 40) for n in (1, 3, 5) for b in (0, 10, 20)}
    assert {(j.config.arena, j.config.ticks, j.config.join) for j in jobs} == {
        ("side", 3000, "always")
    }


def test_the_study_experiments_are_shipped_in_the_package():
    assert set(builtin_experiments()) >= {"study", "random_layouts", "arena_6x6"}
    rnd = load_experiment("random_layouts").jobs()
    assert {(j.config.arena, j.config.cluster_size, j.config.boxes) for j in rnd} == {
        ("random", 3, 10)
    }
    assert {j.config.robots for j in rnd} == {20, 30, 40}
    assert {j.config.arena for j in load_experiment("arena_6x6").jobs()} == {"side_6x6"}


def test_seeds_depend_on_the_experiment_only_not_on_the_order_of_its_keys():
    a = experiment_from_dict({"grid": {"robots": [4, 6], "boxes": [0, 2]}})
    b = experiment_from_dict({"grid": {"boxes": [0, 2], "robots": [4, 6]}})
    key = lambda jobs: sorted(run_key(j.config, j.seed) for j in jobs)  # noqa: E731
    assert key(a.jobs()) == key(b.jobs())


def test_walks_are_paired_on_the_seeds_of_each_cell():
    e = experiment_from_dict({"seeds": 3, "grid": {"robots": [4], "walk": ["levy", "ballistic"]}})
    seeds = {w: [j.seed for j in e.jobs() if j.variant == w] for w in ("levy", "ballistic")}
    assert seeds["levy"] == seeds["ballistic"] and len(set(seeds["levy"])) == 3


def test_a_flag_replaces_one_axis_and_defaults_are_stored_explicitly():
    e = load_experiment("study").with_values(robots=[4], cluster_size=None)
    jobs = e.jobs()
    assert {j.config.robots for j in jobs} == {4} and len(jobs) == 90
    one = experiment_from_dict({"grid": {"robots": [4]}}).jobs()[0].config
    assert (one.cluster_size, one.join, one.boxes) == (3, "always", 10)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[grid]\nrobots = [4]\nclustr_size = [1]\n",
         "bad.toml: grid.clustr_size: unknown parameter; did you mean 'cluster_size'?"),
        ("sedes = 3\n[grid]\nrobots = [4]\n", "sedes: unknown key; did you mean 'seeds'?"),
        ("[grid]\n", "bad.toml: grid: the grid is empty"),
        ("[fixed]\nrobots = 4\n", "bad.toml: grid: the grid is empty"),
        ("[grid]\nrobots = []\n", "bad.toml: grid.robots: an empty grid axis"),
        ("[grid]\nrobots = [0]\n", "grid.robots: invalid value (got 0); allowed: a whole number"),
        ("[grid]\njoin = ['sometimes']\n", "allowed: 'always' or 'formula'"),
        ("[grid]\nrobots = 4\n", "grid.robots: a grid axis is a list of values"),
    ],
)  # fmt: skip
def test_a_bad_experiment_file_is_one_clear_error_naming_file_key_value_and_allowed(
    tmp_path, capsys, text, message
):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(InvalidFileError):
        load_experiment(path)
    assert main(["sweep", "--experiment", str(path), "--store", str(tmp_path / "s")]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1 and "Traceback" not in err
    assert not (tmp_path / "s").exists()  # nothing ran


def test_every_mistake_of_an_experiment_file_is_reported_at_once_one_line_each(tmp_path, capsys):
    path = tmp_path / "two.toml"
    path.write_text(
        'seeds = 0\n[grid]\nrobots = [20, -3]\nwalk = ["levy:alpah=1.2"]\n[fixed]\narean = "side"\n'
    )
    with pytest.raises(InvalidFileError) as caught:
        load_experiment(path)
    assert len(caught.value.problems) == 4
    assert main(["sweep", "--experiment", str(path), "--store", str(tmp_path / "s")]) == 2
    lines = capsys.readouterr().err.splitlines()
    assert lines == [
        f"swarm-abm: error: {path}: seeds: invalid value (got 0); allowed: a whole number >= 1",
        f"swarm-abm: error: {path}: fixed.arean: unknown parameter; did you mean 'arena'?; "
        f"allowed: {', '.join(PARAMETERS)}",
        f"swarm-abm: error: {path}: grid.robots: invalid value (got -3); "
        "allowed: a whole number >= 1",
        f"swarm-abm: error: {path}: grid.walk: alpah: behaviour 'levy' has no parameter "
        "'alpah'; did you mean 'alpha'? (got 'levy:alpah=1.2'); allowed: alpha, speed, step_scale",
    ]
    assert not (tmp_path / "s").exists()  # nothing ran


def test_an_unknown_experiment_name_suggests_the_close_one(capsys):
    assert main(["sweep", "--experiment", "stduy"]) == 2
    assert "did you mean 'study'?" in capsys.readouterr().err


def test_the_cli_says_how_to_install_dask_when_it_is_missing(tmp_path):
    # a Python that cannot import distributed (hidden from the import system)
    code = (
        "import sys; sys.modules['distributed'] = None\n"
        "from swarm_abm.cli import main\n"
        f"sys.exit(main(['sweep', '--robots', '4', '--cluster-size', '1', '--boxes', '0', "
        f"'--ticks', '5', '--seeds', '1', '--scheduler', 'tcp://127.0.0.1:1', "
        f"'--store', {str(tmp_path / 's')!r}]))"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert 'pip install "swarm-abm[dask]"' in res.stderr.splitlines()[-1]


def test_a_state_machine_parameter_can_be_a_grid_axis_and_is_a_column_of_its_name(tmp_path):
    from swarm_abm.report import make_report
    from swarm_abm.store import ResultsStore
    from swarm_abm.sweep import run_sweep

    e = experiment_from_dict({"seeds": 1, "fixed": {"robots": 4, "boxes": 0, "ticks": 20},
                              "grid": {"p_return": [0.001, 0.5]}})  # fmt: skip
    jobs = e.jobs()
    assert [j.config.params for j in jobs] == [(("p_return", 0.001),), (("p_return", 0.5),)]
    assert jobs[1].config.build(0).params.p_return == 0.5
    assert run_sweep(jobs, tmp_path, processes=1, progress=False).succeeded == 2
    frame = ResultsStore(tmp_path).read()
    assert sorted(frame["p_return"]) == [0.001, 0.5]
    assert list(make_report(frame).table["p_return"]) == [0.001, 0.5]
    with pytest.raises(InvalidFileError, match="grid.p_return: must be at most 1"):
        experiment_from_dict({"grid": {"p_return": [2.0]}})


def test_a_run_key_leaves_out_fields_at_their_default():
    from swarm_abm.runner import RunConfig

    assert run_key(RunConfig(robots=4), 1) == run_key(RunConfig(robots=4, params=()), 1)
    assert run_key(RunConfig(robots=4), 1) != run_key(
        RunConfig(robots=4, params=(("p_return", 0.5),)), 1
    )
