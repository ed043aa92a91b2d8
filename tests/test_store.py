"""The results store: atomic part files, one row per run key, readable by pandas."""

import os

import pandas as pd
import pytest

from swarm_abm.errors import SwarmConfigError
from swarm_abm.runner import RunConfig
from swarm_abm.store import ResultsStore, read_results, run_key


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
