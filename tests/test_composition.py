"""Controller files: per-state motor schemas as data, and --walk."""

import pytest

from swarm_abm.composition import load_composition, parse_walk
from swarm_abm.errors import SwarmConfigError
from swarm_abm.model import SwarmModel


def test_builtin_composition_is_the_spec_one():
    c = load_composition()
    assert c.describe().splitlines() == [
        "exploring: 1 x (1*ballistic)",
        "biased_exploration: 1 x (1*ballistic)",
        "returning: 0.1 x (0.5*phototaxis + 0.5*tangential_avoidance:gain=5)",
    ]


def test_walk_swaps_the_exploration_walk_of_both_exploring_states_only():
    c = load_composition().with_walk(parse_walk("levy:alpha=1.2"))
    lines = c.describe().splitlines()
    assert lines[0] == "exploring: 1 x (1*levy:alpha=1.2)"
    assert lines[1] == "biased_exploration: 1 x (1*levy:alpha=1.2)"
    assert lines[2].startswith("returning: 0.1 x (0.5*phototaxis")


def test_a_model_built_with_a_walk_uses_it_with_fresh_instances():
    a = SwarmModel(robots=5, boxes=0, ticks=5, walk="levy", rng=1)
    b = SwarmModel(robots=5, boxes=0, ticks=5, walk="levy", rng=1)
    sa = a.machine.schemas[a.machine.code["exploring"]].behaviours[0][0]
    sb = b.machine.schemas[b.machine.code["exploring"]].behaviours[0][0]
    assert sa.name == "levy" and sa is not sb


def test_controller_file_sets_schemas_and_parameters(tmp_path):
    f = tmp_path / "ctl.toml"
    f.write_text(
        '[states.exploring]\nbehaviours = [{ name = "brownian", params = '
        '{ step_scale = 0.5 } }, { name = "tangential_avoidance", weight = 0.2 }]\n'
        '[states.biased_exploration]\nbehaviours = [{ name = "ballistic" }]\n'
        '[states.returning]\nbehaviours = [{ name = "phototaxis" }]\n'
        "[parameters]\ncluster_size = 4\njoin_distance = [0.25, 0.3]\n"
    )
    m = SwarmModel(robots=4, boxes=0, ticks=3, controller=str(f), rng=0)
    assert m.params.cluster_size == 4 and m.params.join_distance == (0.25, 0.3)
    names = [b.name for b, _ in m.machine.schemas[m.machine.code["exploring"]].behaviours]
    assert names == ["brownian", "tangential_avoidance"]
    returning = m.machine.schemas[m.machine.code["returning"]].behaviours
    assert [b.name for b, _ in returning] == ["phototaxis"]
    m.run()


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("[states.flying]\nbehaviours = []", "states.flying: unknown key"),
        ('[states.exploring]\nbehaviours = [{ name = "levvy" }]', "did you mean 'levy'"),
        (
            '[states.exploring]\nbehaviours = [{ name = "levy", params = { alpha = 9 } }]',
            "states.exploring.behaviours[0]",
        ),
        ('[states.exploring]\ngain = "fast"', "states.exploring.gain: expected a number"),
        ("[states.exploring]\nspeed = 1", "states.exploring.speed: unknown key"),
        ("[parameters]\ncluster_size = 0", "parameters.cluster_size"),
        ("[parameters]\nclustersize = 3", "parameters.clustersize: unknown key"),
        ("[states.exploring\n", "not valid TOML"),
    ],
)
def test_bad_controller_files_name_the_file_and_key(tmp_path, text, fragment):
    f = tmp_path / "bad_ctl.toml"
    f.write_text(text)
    with pytest.raises(SwarmConfigError) as err:
        load_composition(f)
    assert "bad_ctl.toml" in str(err.value) and fragment in str(err.value)


def test_walk_syntax_errors():
    with pytest.raises(SwarmConfigError, match="expected param=value"):
        parse_walk("levy:alpha")
    with pytest.raises(SwarmConfigError, match="expected a number"):
        parse_walk("levy:alpha=high")
    with pytest.raises(SwarmConfigError, match="not a walk"):
        load_composition().with_walk(parse_walk("phototaxis"))
