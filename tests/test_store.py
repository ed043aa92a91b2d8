"""The results store: atomic part files, one row per run key, readable by pandas."""

import os

import pandas as pd
import pytest

from swarm_abm.errors import InvalidFileError, SwarmConfigError, SwarmWarning
from swarm_abm.runner import RunConfig
from swarm_abm.store import (
    MANIFEST,
    QUARANTINE,
    ResultsStore,
    check_store,
    grid_difference,
    read_results,
    run_key,
)


def row(key, **values):
    return {"run_key": key, "robots": 4, "t1": 10, "goodness": 0.5, "error": None, **values}


def test_the_run_key_depends_on_the_configuration_and_the_seed_only():
    a = run_key(RunConfig(robots=4, ticks=30), 7)
    assert a == run_key(RunConfig(robots=4, ticks=30), 7)
    assert a != run_key(RunConfig(robots=4, ticks=30), 8)
    assert a != run_key(RunConfig(robots=5, ticks=30), 7)


def test_rows_are_written_in_batches_and_read_back_by_pandas(tmp_path):
    store = ResultsStore(tmp_path / "s", batch_rows=2, batch_seconds=1e9)
    store.append(row("a"))
    assert store.parts() == []  # buffered until the batch is full
    store.append(row("b", t1=None, goodness=None, error="RuntimeError: boom"))
    assert len(store.parts()) == 1
    store.append(row("c"))
    store.flush()
    frame = pd.read_parquet(tmp_path / "s")
    assert list(frame["run_key"]) == ["a", "b", "c"]
    assert frame["t1"].isna().sum() == 1 and frame.loc[1, "error"] == "RuntimeError: boom"
    assert store.finished() == {"a", "c"} and store.failed() == {"b"}


def test_a_run_written_again_supersedes_the_old_row_and_compact_leaves_one_part(tmp_path):
    store = ResultsStore(tmp_path, batch_rows=1)
    store.append(row("a", t1=None, goodness=None, error="boom"))
    store.append(row("b", t2=30))  # a column the first part does not have
    store.append(row("a", goodness=0.9))
    assert len(store.read()) == 2 and store.read().set_index("run_key").loc["a", "goodness"] == 0.9
    store.compact()
    assert len(store.parts()) == 1
    frame = pd.read_parquet(tmp_path)
    assert sorted(frame["run_key"]) == ["a", "b"] and "t2" in frame.columns
    assert frame.set_index("run_key").loc["a", "error"] is pd.NA


def test_a_temporary_file_of_a_dead_writer_is_ignored_and_removed(tmp_path):
    store = ResultsStore(tmp_path, batch_rows=1)
    store.append(row("a"))
    # a writer killed while writing leaves a hidden half-written file
    dead = tmp_path / ".part-00000000000000000001-999999999-0001.parquet.tmp"
    dead.write_bytes(b"PAR1 half a file")
    assert list(pd.read_parquet(tmp_path)["run_key"]) == ["a"]
    ResultsStore(tmp_path)
    assert not dead.exists()


def test_a_temporary_file_of_a_live_writer_is_left_alone(tmp_path):
    live = tmp_path / f".part-00000000000000000001-{os.getppid()}-0001.parquet.tmp"
    live.write_bytes(b"in progress")
    ResultsStore(tmp_path)
    assert live.exists()


def test_reading_something_that_is_not_a_store_is_one_clear_error(tmp_path):
    with pytest.raises(SwarmConfigError, match="no results there"):
        read_results(tmp_path / "missing")
    (tmp_path / "file").write_text("x")
    with pytest.raises(SwarmConfigError, match="not a folder"):
        ResultsStore(tmp_path / "file")


def two_parts(folder):
    """A store of runs a, b in one part and c in another; returns the second part."""
    store = ResultsStore(folder, batch_rows=2)
    for key in "abc":
        store.append(row(key))
    store.flush()
    first, second = store.parts()
    return first, second


def test_an_unreadable_part_is_skipped_with_one_warning_naming_it_and_its_runs_missing(tmp_path):
    _, second = two_parts(tmp_path)
    os.truncate(second, 20000)  # truncate -s 20000: the footer is gone
    store = ResultsStore(tmp_path, clean=False)
    with pytest.warns(SwarmWarning) as caught:
        frame = read_results(tmp_path)
        assert store.finished() == {"a", "b"}
        assert store.finished() == {"a", "b"}  # warned once per store, not per read
    assert sorted(frame["run_key"]) == ["a", "b"]
    messages = [str(w.message) for w in caught]
    assert len(messages) == 2 and all(str(second) in m for m in messages)
    assert "unreadable part file" in messages[0] and "the runs in it are not read" in messages[0]
    assert f"swarm-abm store check {tmp_path} --fix" in messages[0]
    assert {w.filename for w in caught} == {__file__}  # shown at the caller's line, not ours


def test_compact_merges_the_readable_parts_and_leaves_an_unreadable_one_in_place(tmp_path):
    first, second = two_parts(tmp_path)
    store = ResultsStore(tmp_path, batch_rows=1)
    store.append(row("d"))
    second.write_bytes(b"not parquet at all")
    with pytest.warns(SwarmWarning):
        store.compact()
    assert second.exists() and not first.exists()  # nothing unreadable is deleted
    assert len(store.parts()) == 2


def test_a_part_without_run_keys_is_not_a_part_of_the_store(tmp_path):
    two_parts(tmp_path)
    alien = tmp_path / "part-00000000000000000009-1-0001.parquet"
    pd.DataFrame({"x": [1]}).to_parquet(alien)
    with pytest.warns(SwarmWarning, match="no run_key column"):
        assert sorted(read_results(tmp_path)["run_key"]) == ["a", "b", "c"]


def test_runs_of_parts_without_an_error_column_count_as_finished(tmp_path):
    part = tmp_path / "part-00000000000000000001-1-0001.parquet"
    pd.DataFrame({"run_key": ["a", "b"], "goodness": [0.5, 0.7]}).to_parquet(part)
    store = ResultsStore(tmp_path)
    assert store.finished() == {"a", "b"} and store.failed() == set()


def test_store_check_lists_unreadable_parts_foreign_files_and_runs_stored_twice(tmp_path):
    first, second = two_parts(tmp_path)
    os.truncate(second, 20000)
    (tmp_path / "notes.txt").write_text("my notes")
    ResultsStore(tmp_path, batch_rows=1).append(row("a", goodness=0.9))  # a again
    found = check_store(tmp_path)
    assert found.runs == 2 and found.parts == 3 and found.duplicates == 1
    assert list(found.unreadable) == [second] and found.foreign == [tmp_path / "notes.txt"]
    problems = found.problems()
    assert len(problems) == 3
    assert problems[0].startswith(f"{second}: unreadable part file")
    assert "notes.txt: not a file of the store" in problems[1]
    assert "1 rows of runs stored more than once" in problems[2]


def test_store_check_fix_moves_bad_files_into_the_quarantine_that_pandas_skips(tmp_path):
    _, second = two_parts(tmp_path)
    os.truncate(second, 20000)
    (tmp_path / "notes.txt").write_text("my notes")
    with pytest.raises(Exception):  # noqa: B017 - what pandas does with a bad file
        pd.read_parquet(tmp_path)
    moved = check_store(tmp_path).fix()
    quarantine = tmp_path / QUARANTINE
    assert moved == [(second, quarantine / second.name),
                     (tmp_path / "notes.txt", quarantine / "notes.txt")]  # fmt: skip
    assert (quarantine / "notes.txt").read_text() == "my notes"  # moved, not lost
    assert sorted(pd.read_parquet(tmp_path)["run_key"]) == ["a", "b"]
    assert check_store(tmp_path).problems() == []


def test_store_check_of_a_folder_that_is_not_a_store_is_one_clear_error(tmp_path):
    (tmp_path / "notes.txt").write_text("my notes")
    with pytest.raises(SwarmConfigError, match="not a results store"):
        check_store(tmp_path)


def test_the_manifest_is_written_atomically_read_back_and_skipped_by_pandas(tmp_path):
    store = ResultsStore(tmp_path)
    assert store.manifest() is None  # a store from before manifests
    grid = {"experiment": "x", "values": {"robots": [4]}, "root_seed": 1, "seeds": 2}
    store.write_manifest(grid)
    assert store.manifest() == grid
    assert [p.name for p in tmp_path.iterdir()] == [MANIFEST]  # no temporary left
    store.append(row("a"))
    store.flush()
    assert list(pd.read_parquet(tmp_path)["run_key"]) == ["a"]  # pandas skips the manifest


def test_an_unreadable_manifest_is_one_error_naming_the_file(tmp_path):
    (tmp_path / MANIFEST).write_text("{not json")
    with pytest.raises(InvalidFileError, match=f"{MANIFEST}: not a results store's manifest"):
        ResultsStore(tmp_path).manifest()


def test_two_grids_differ_by_the_first_axis_or_root_seed_that_differs():
    a = {"values": {"robots": [20], "ticks": [300]}, "root_seed": 1, "seeds": 2}
    assert grid_difference(a, {**a, "seeds": 10}) is None  # more seeds: the same grid
    b = {**a, "values": {"robots": [30], "ticks": [500]}}
    assert grid_difference(a, b) == "robots [20] there, [30] here"
    assert grid_difference(a, {**a, "root_seed": 2}) == "root seed 1 there, 2 here"
