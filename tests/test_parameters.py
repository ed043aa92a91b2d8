"""One declaration per run parameter: every surface of a run is made from it."""

import inspect

import pandas as pd
import pytest

from swarm_abm import cli, parameters, runner
from swarm_abm.errors import InvalidFileError
from swarm_abm.experiment import experiment_from_dict, experiment_json_schema
from swarm_abm.model import SwarmModel
from swarm_abm.parameters import PARAMETERS, Parameter
from swarm_abm.store import _typed
from swarm_abm.sweep import Job, stored_row

DUMMY = Parameter("dummy_gain", int, "a parameter of this test only", default=2, unit="things",
                  minimum=1, metavar="G", control="SliderInt")  # fmt: skip


@pytest.fixture
def declared(monkeypatch):
    """The declaration with one more parameter; RunConfig derived from it again."""
    monkeypatch.setitem(PARAMETERS, DUMMY.name, DUMMY)
    monkeypatch.setattr(runner, "RunConfig", runner.config_class(PARAMETERS))
    return runner.RunConfig


def test_a_parameter_declared_once_is_a_flag_of_every_command_that_runs(declared):
    parser = cli._build_parser()
    assert parser.parse_args(["run", "--dummy-gain", "4"]).dummy_gain == 4
    assert parser.parse_args(["viz", "--dummy-gain", "4"]).dummy_gain == 4
    assert parser.parse_args(["sweep", "--dummy-gain", "1", "3"]).dummy_gain == [1, 3]
    with pytest.raises(SystemExit):  # its declared range
        parser.parse_args(["run", "--dummy-gain", "0"])
    run = parser._subparsers._group_actions[0].choices["run"]
    assert "a parameter of this test only (default: 2)" in " ".join(run.format_help().split())


def test_a_parameter_declared_once_is_a_key_of_experiment_files_and_their_schema(declared):
    schema = experiment_json_schema()["$defs"]
    assert schema["Grid"]["properties"]["dummy_gain"]["items"] == {"minimum": 1, "type": "integer"}
    assert "[things]" in schema["Fixed"]["properties"]["dummy_gain"]["description"]
    jobs = experiment_from_dict({"seeds": 1, "grid": {"dummy_gain": [1, 3]}}).jobs()
    assert [j.config.dummy_gain for j in jobs] == [1, 3]
    with pytest.raises(InvalidFileError, match="allowed: a whole number >= 1"):
        experiment_from_dict({"grid": {"dummy_gain": [0]}})


def test_a_parameter_declared_once_is_a_field_of_the_run_and_a_column_of_the_store(declared):
    config = declared(dummy_gain=5)
    assert declared().dummy_gain == 2 and config.row()["dummy_gain"] == 5
    row = stored_row(Job(config, 1, 0, 0, "x"), None, "failed")
    assert _typed(pd.DataFrame([row]))["dummy_gain"].dtype == "Int64"


def test_a_parameter_declared_once_is_a_control_of_the_app(declared):
    app = pytest.importorskip("swarm_abm.app")
    control = app.model_params()["dummy_gain"]
    assert (control["type"], control["value"], control["min"]) == ("SliderInt", 2, 1)
    assert control["label"] == "dummy gain"


def test_a_parameter_declared_once_is_a_keyword_of_the_model(declared):
    model = declared(dummy_gain=5, robots=2, cluster_size=1, boxes=0, ticks=1).build(1)
    assert model.run_parameters["dummy_gain"] == 5
    assert (
        SwarmModel(robots=2, cluster_size=1, boxes=0, ticks=1, rng=1).run_parameters["dummy_gain"]
        == 2
    )
    with pytest.raises(TypeError, match="unexpected keyword argument 'dummy_gian'.*dummy_gain"):
        SwarmModel(dummy_gian=3)


def test_the_models_keywords_and_defaults_are_the_declared_ones():
    keywords = inspect.signature(SwarmModel).parameters
    assert [k for k in keywords if k in PARAMETERS] == list(PARAMETERS)
    for name, p in PARAMETERS.items():
        assert keywords[name].default == p.default, name
    assert [f for f in runner.RunConfig.__dataclass_fields__ if f != "params"] == list(PARAMETERS)


def test_resolve_spells_out_the_arena_files_and_the_controller_files_values(tmp_path):
    config = parameters.run_config(arena="open_10x10")
    assert (config.boxes, config.cluster_size, config.join) == (40, 3, "always")
    assert parameters.run_config(arena="open_10x10", boxes=0).boxes == 0


def test_noise_is_declared_once_a_flag_an_axis_a_text_control_a_record_field_and_a_column():
    parser = cli._build_parser()
    text = "light.noise_level=0.1"
    assert parser.parse_args(["run", "--noise", text]).noise == text
    assert parser.parse_args(["sweep", "--noise", "none", text]).noise == ["none", text]
    assert "noise" in experiment_json_schema()["$defs"]["Grid"]["properties"]
    jobs = experiment_from_dict({"seeds": 1, "grid": {"noise": ["none", text]}}).jobs()
    config = jobs[1].config
    assert config.noise == text and config.row()["noise"] == text
    assert jobs[0].config.row()["noise"] == "none"
    row = stored_row(Job(config, 1, 0, 0, "x"), None, "failed")
    assert _typed(pd.DataFrame([row]))["noise"].dtype == "string"
    app = pytest.importorskip("swarm_abm.app")
    control = app.model_params({"noise": text})["noise"]
    assert (control["type"], control["value"]) == ("InputText", text)
