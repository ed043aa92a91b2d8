"""The declared schemas: JSON Schema output that editors use, and the shared number types."""

import json
import tomllib
from importlib import resources

import jsonschema
import numpy as np
import pytest

from swarm_abm.cli import main
from swarm_abm.errors import SwarmConfigError
from swarm_abm.schema import whole


def _schema(capsys, kind):
    assert main(["schema", kind]) == 0
    schema = json.loads(capsys.readouterr().out)
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


def _builtin(package, suffix=".toml"):
    for entry in resources.files(package).iterdir():
        if entry.name.endswith(suffix):
            yield entry.name, tomllib.loads(entry.read_text())


def test_the_arena_schema_accepts_every_built_in_arena_and_names_mistakes(capsys):
    validator = _schema(capsys, "arena")
    names = []
    for name, data in _builtin("swarm_abm.arenas"):
        assert not list(validator.iter_errors(data)), name
        names.append(name)
    assert "side.toml" in names
    assert not validator.is_valid({"boxes": {"number": 3}})
    assert not validator.is_valid({"arena": {"size": [4, "4"]}})
    assert not validator.is_valid({"arena": {"size": [4, -1]}})
    assert not validator.is_valid({"landmarks": {"layout": "line"}})
    assert not validator.is_valid({"boxes": {"count": 2.5}})


def test_the_experiment_schema_accepts_every_shipped_experiment_and_names_mistakes(capsys):
    validator = _schema(capsys, "experiment")
    names = [name for name, data in _builtin("swarm_abm.experiments") if validator.is_valid(data)]
    assert {"study.toml", "random_layouts.toml", "arena_6x6.toml"} <= set(names)
    assert not validator.is_valid({"grid": {"robots": [0]}})  # the declared range
    assert not validator.is_valid({"grid": {"join": ["sometimes"]}})
    assert not validator.is_valid({"grid": {"robots": []}})
    assert not validator.is_valid({"grid": {"clustr_size": [1]}})
    assert not validator.is_valid({"fixed": {"robots": 4}})  # no grid
    grid = validator.schema["$defs"]["Grid"]["properties"]
    assert "p_return" in grid and "[robots]" in grid["robots"]["description"]


def test_the_controller_schema_knows_every_behaviour_and_its_parameters(capsys):
    validator = _schema(capsys, "controller")
    ((name, study),) = [(n, d) for n, d in _builtin("swarm_abm.behaviours") if n == "study.toml"]
    assert not list(validator.iter_errors(study))
    exploring = {"behaviours": [{"name": "levy", "params": {"alpha": 1.2}}]}
    assert validator.is_valid({"states": {"exploring": exploring}})
    for bad in (
        {"states": {"exploring": {"behaviours": [{"name": "levvy"}]}}},
        {"states": {"exploring": {"behaviours": [{"name": "levy", "params": {"alpha": 3}}]}}},
        {"states": {"exploring": {"behaviours": [{"name": "levy", "params": {"beta": 1}}]}}},
        {"states": {"flying": {}}},
        {"parameters": {"cluster_size": 0}},
        {"parameters": {"join": "sometimes"}},
    ):
        assert not validator.is_valid(bad), bad


def test_schema_out_writes_a_file(tmp_path, capsys):
    out = tmp_path / "arena.schema.json"
    assert main(["schema", "arena", "--out", str(out)]) == 0
    assert json.loads(out.read_text())["title"] == "swarm-abm arena file"
    assert main(["schema", "arena", "--out", str(tmp_path / "x.txt")]) == 2
    assert "JSON Schema format" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("value", "words"),
    [(-1, "must not be negative"), (2.0, "expected an integer"), (True, "expected an integer"),
     ("3", "expected an integer"), (float("nan"), "expected an integer")],
)  # fmt: skip
def test_whole_numbers_are_checked_in_one_place(value, words):
    with pytest.raises(SwarmConfigError) as info:
        whole(value, "boxes", 0, source="<test>")
    assert info.value.key == "boxes" and words in str(info.value)


def test_numpy_integers_are_whole_numbers():
    assert whole(np.int64(3), "robots", 1) == 3
