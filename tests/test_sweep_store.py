"""Which store a sweep writes to, and a store with a bad file: the issue's cases, replayed."""

import os
import subprocess
import sys

import pandas as pd
import pytest

from swarm_abm.errors import SwarmWarning
from swarm_abm.experiment import load_experiment
from swarm_abm.store import MANIFEST, QUARANTINE, ResultsStore, grid_hash
from swarm_abm.sweep import sweep_store

#: The issue's ad-hoc sweeps, made small: --robots 20 --ticks 300, then --robots 30 --ticks 500.
FIRST = ["--robots", "4", "--cluster-size", "1", "--boxes", "0", "--ticks", "60"]
SECOND = ["--robots", "5", "--cluster-size", "1", "--boxes", "0", "--ticks", "90"]


def cli(cwd, *args):
    return subprocess.run([sys.executable, "-m", "swarm_abm.cli", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=300)  # fmt: skip


def sweep(cwd, grid, seeds, *more):
    return cli(cwd, "sweep", *grid, "--seeds", str(seeds), "--jobs", "1", "--quiet", *more)


def store_of(grid):
    """The store a sweep with these flags chooses (as the CLI builds the experiment)."""
    study = load_experiment("study")
    robots, ticks = int(grid[1]), int(grid[7])
    e = study.with_values(robots=[robots], cluster_size=[1], boxes=[0], ticks=[ticks])
    return f"results/study-{grid_hash(e.manifest())}"


def test_ad_hoc_sweeps_of_two_grids_go_to_two_stores_named_after_their_grids(tmp_path):
    a = sweep(tmp_path, FIRST, 2)
    b = sweep(tmp_path, SECOND, 2)
    assert a.returncode == 0 and b.returncode == 0, a.stderr + b.stderr
    first, second = store_of(FIRST), store_of(SECOND)
    assert first != second
    # the first line says where the runs go, and why not results/study
    assert a.stderr.splitlines()[0] == (
        f"swarm-abm sweep: store {first}: a new store (the flags change study's grid, "
        "so not results/study)"
    )
    assert b.stderr.splitlines()[0].startswith(f"swarm-abm sweep: store {second}: a new store")
    assert not (tmp_path / "results" / "study").exists()  # kept for the study's own grid
    for store, ticks in ((first, 60), (second, 90)):
        report = cli(tmp_path, "report", store, "--out-dir", "report")
        assert report.returncode == 0, report.stderr
        assert "2 runs in 1 configurations" in report.stdout
        assert set(pd.read_parquet(tmp_path / store)["ticks"]) == {ticks}


def test_more_seeds_of_the_same_grid_extend_its_store(tmp_path):
    assert sweep(tmp_path, FIRST, 2).returncode == 0
    more = sweep(tmp_path, FIRST, 3)
    assert more.returncode == 0, more.stderr
    assert f"store {store_of(FIRST)}: resuming the store of this grid" in more.stderr
    assert "2 runs already in the store, 1 to run" in more.stderr
    assert len(pd.read_parquet(tmp_path / store_of(FIRST))) == 3
    assert ResultsStore(tmp_path / store_of(FIRST)).manifest()["seeds"] == 3


def test_a_store_given_with_store_that_holds_another_grid_is_refused_in_one_line(tmp_path):
    assert sweep(tmp_path, FIRST, 2, "--store", "mine").returncode == 0
    before = sorted(p.name for p in (tmp_path / "mine").iterdir())
    other = sweep(tmp_path, SECOND, 2, "--store", "mine")
    assert other.returncode == 2 and "Traceback" not in other.stderr
    assert other.stderr.count("\n") == 1
    assert other.stderr.startswith(
        "swarm-abm: error: --store: the folder holds robots [4] there, [5] here (got 'mine'); "
        "allowed: a store of this sweep's grid (more --seeds extend it), a new folder, or no "
        f"--store (this grid's store is then {store_of(SECOND)})"
    )
    assert sorted(p.name for p in (tmp_path / "mine").iterdir()) == before  # nothing lost
    assert len(pd.read_parquet(tmp_path / "mine")) == 2


def test_the_studys_own_grid_has_its_store_and_another_grid_found_there_moves_aside(tmp_path):
    study = load_experiment("study")
    store, line = sweep_store(study, root=tmp_path)
    assert store.path == tmp_path / "study" and line == f"store {store.path}: a new store"
    assert store.manifest()["values"]["robots"] == [20, 30, 40]
    assert sweep_store(study, root=tmp_path)[1].endswith("resuming the store of this grid")
    other = study.with_values(robots=[4])  # e.g. a study file changed since
    store, line = sweep_store(other, root=tmp_path)
    assert store.path == tmp_path / f"study-{grid_hash(other.manifest())}"
    assert line.endswith(f"a new store ({tmp_path / 'study'} holds robots [20, 30, 40] there, "
                         "[4] here)")  # fmt: skip


def test_a_store_from_before_manifests_is_adopted_by_its_own_grid_only(tmp_path):
    assert sweep(tmp_path, FIRST, 2, "--store", "old").returncode == 0
    (tmp_path / "old" / MANIFEST).unlink()  # as written by an earlier version
    refused = sweep(tmp_path, SECOND, 2, "--store", "old")
    assert refused.returncode == 2
    assert "--store: the folder holds runs of another grid, stored before" in refused.stderr
    adopted = sweep(tmp_path, FIRST, 3, "--store", "old")
    assert adopted.returncode == 0, adopted.stderr
    assert "store old: adopting a store written before stores recorded their grid" in (
        adopted.stderr
    )
    assert "2 runs already in the store, 1 to run" in adopted.stderr
    assert ResultsStore(tmp_path / "old").manifest()["seeds"] == 3


def test_a_store_folder_with_other_files_or_a_bad_manifest_is_refused_in_one_line(tmp_path):
    (tmp_path / "notes").mkdir()
    (tmp_path / "notes" / "todo.txt").write_text("x")
    res = sweep(tmp_path, FIRST, 1, "--store", "notes")
    assert res.returncode == 2 and res.stderr.count("\n") == 1
    assert "--store: the folder holds other files, no results store (got 'notes')" in res.stderr
    assert sweep(tmp_path, FIRST, 1, "--store", "s").returncode == 0
    (tmp_path / "s" / MANIFEST).write_text("{oops")
    res = sweep(tmp_path, FIRST, 1, "--store", "s")
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and "Traceback" not in res.stderr
    assert f"s/{MANIFEST}: not a results store's manifest" in res.stderr
    assert "'swarm-abm store check s --fix' moves it aside" in res.stderr


def test_after_a_part_file_is_truncated_report_warns_and_sweep_reruns_exactly_the_lost_runs(
    tmp_path,
):
    assert sweep(tmp_path, FIRST, 4, "--store", "s").returncode == 0
    store = ResultsStore(tmp_path / "s")
    frame = store.read()
    (single,) = store.parts()
    single.unlink()  # the same runs in two parts, as a sweep writes them before it ends
    with ResultsStore(tmp_path / "s", batch_rows=2) as split:
        for row in frame.to_dict("records"):
            split.append(row)
    _, lost = split.parts()
    lost_keys = set(pd.read_parquet(lost)["run_key"])
    os.truncate(lost, 20000)  # truncate -s 20000

    report = cli(tmp_path, "report", "s", "--out-dir", "report")
    assert report.returncode == 0 and "Traceback" not in report.stderr
    warning = (f"swarm-abm: warning: s/{lost.name}: unreadable part file, skipped (Parquet "
               "magic bytes not found in footer); the runs in it are not read, and a sweep of "
               "this store runs again those it lacks ('swarm-abm store check s --fix' moves "
               "it aside)")  # fmt: skip
    assert report.stderr.splitlines() == [warning]
    assert "2 runs in 1 configurations" in report.stdout

    again = sweep(tmp_path, FIRST, 4, "--store", "s")
    assert again.returncode == 0 and "Traceback" not in again.stderr
    lines = again.stderr.splitlines()
    assert lines.count(warning) == 1
    assert lines.index(warning) < lines.index(
        "swarm-abm sweep: 2 runs already in the store, 2 to run"
    )
    assert "2 succeeded, 0 failed (2 of 4 runs were already in the store)" in again.stdout
    with pytest.warns(SwarmWarning, match=lost.name):  # the bad file is still there
        rerun = ResultsStore(tmp_path / "s").read()
    assert set(rerun["run_key"]) == set(frame["run_key"]) and len(rerun) == 4
    assert lost_keys <= set(rerun["run_key"])

    report = cli(tmp_path, "report", "s", "--out-dir", "report")
    assert "4 runs in 1 configurations" in report.stdout


def test_store_check_lists_the_problems_and_fix_moves_them_aside(tmp_path):
    assert sweep(tmp_path, FIRST, 2, "--store", "s").returncode == 0
    (part,) = ResultsStore(tmp_path / "s").parts()
    os.truncate(part, 20000)
    (tmp_path / "s" / "notes.txt").write_text("x")
    check = cli(tmp_path, "store", "check", "s")
    assert check.returncode == 1 and check.stderr == ""
    assert check.stdout.splitlines() == [
        "s: the store of study (one configuration; root seed 1, 2 seeds): 0 runs in 1 part file",
        f"problem: s/{part.name}: unreadable part file (Parquet magic bytes not found in "
        "footer); the runs in it are not read, and a sweep of this store runs again those it "
        "lacks",
        "problem: s/notes.txt: not a file of the store; swarm-abm ignores it but "
        "pandas.read_parquet('s') fails on it",
        "2 problems; 'swarm-abm store check s --fix' moves the bad files into s/_quarantine and "
        "compacts the store",
    ]
    fixed = cli(tmp_path, "store", "check", "s", "--fix")
    assert fixed.returncode == 0, fixed.stdout + fixed.stderr
    assert f"moved s/{part.name} to s/{QUARANTINE}/{part.name}" in fixed.stdout
    assert (tmp_path / "s" / QUARANTINE / "notes.txt").exists()
    assert cli(tmp_path, "store", "check", "s").returncode == 0
    assert pd.read_parquet(tmp_path / "s").empty  # pandas reads the store again
    assert sweep(tmp_path, FIRST, 2, "--store", "s").returncode == 0
    assert len(pd.read_parquet(tmp_path / "s")) == 2


def test_store_check_of_a_folder_that_is_not_a_store_is_one_line_and_status_2(tmp_path):
    res = cli(tmp_path, "store", "check", ".")
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and "Traceback" not in res.stderr
    assert "not a results store" in res.stderr


def test_a_folder_with_only_hidden_names_or_a_quarantine_is_a_new_store(tmp_path):
    (tmp_path / "s" / QUARANTINE).mkdir(parents=True)  # all store check --fix left
    (tmp_path / "s" / ".DS_Store").write_text("")
    store, line = sweep_store(load_experiment("study"), tmp_path / "s")
    assert line == f"store {tmp_path / 's'}: a new store" and store.manifest() is not None


def test_store_check_finds_runs_of_another_grid_copied_into_a_store(tmp_path):
    # a part file of another sweep copied in reads as sound, and report would count its
    # runs: store check names them (and a sound store has no such problem)
    import shutil

    assert sweep(tmp_path, FIRST, 2).returncode == 0
    assert sweep(tmp_path, SECOND, 1).returncode == 0
    first, second = tmp_path / store_of(FIRST), tmp_path / store_of(SECOND)
    sound = cli(tmp_path, "store", "check", str(first))
    assert sound.returncode == 0 and "no problems" in sound.stdout
    for part in ResultsStore(second).parts():
        shutil.copy(part, first / part.name)
    found = cli(tmp_path, "store", "check", str(first))
    assert found.returncode == 1
    assert f"{first}: 1 run is not of the grid its manifest names" in found.stdout
