"""SwarmModel is a Mesa model like any other: keywords, rng forms, reporters, batch_run."""

import mesa
import numpy as np
import pytest

import swarm_abm
from swarm_abm import SwarmModel
from swarm_abm.agents import Landmark


def test_arguments_are_keywords_only():
    with pytest.raises(TypeError):
        SwarmModel("side", 10)  # noqa - positional arguments are refused


def test_rng_takes_an_int_a_seed_sequence_or_a_generator_and_records_an_int_seed():
    by_int = SwarmModel(robots=5, ticks=50, rng=11).run()
    again = SwarmModel(robots=5, ticks=50, rng=by_int.seed).run()
    np.testing.assert_array_equal(by_int.positions, again.positions)
    seq = SwarmModel(robots=5, ticks=50, rng=np.random.SeedSequence(4)).run()
    assert isinstance(seq.seed, int)
    np.testing.assert_array_equal(
        seq.positions, SwarmModel(robots=5, ticks=50, rng=np.random.SeedSequence(4)).run().positions
    )
    np.testing.assert_array_equal(
        seq.positions, SwarmModel(robots=5, ticks=50, rng=seq.seed).run().positions
    )
    gen = SwarmModel(robots=5, ticks=50, rng=np.random.default_rng(9))
    assert gen.seed == int(np.random.default_rng(9).integers(0, 2**63))
    with pytest.raises(TypeError, match="rng"):
        SwarmModel(rng="7")


def test_goodness_exploration_times_and_coverage_are_model_reporters():
    model = SwarmModel(robots=20, cluster_size=1, ticks=400, rng=2).run()
    frame = model.datacollector.get_model_vars_dataframe()
    assert {"goodness", "exploration_times", "coverage", "landmarks_explored"} <= set(frame)
    assert frame["goodness"].iloc[-1] == pytest.approx(model.goodness)
    assert frame["exploration_times"].iloc[-1] == tuple(model.exploration_times.tolist())
    assert frame["goodness"].is_monotonic_increasing


def test_extra_reporters_in_mesas_own_forms():
    def explorers(m):
        return m.counts[m.machine.code["exploring"]]

    model = SwarmModel(
        robots=6, ticks=20, rng=1, agent_every=10,
        model_reporters={"explorers": explorers, "the_seed": "seed",
                         "scaled": [lambda a, b: a * b, [2, 3]]},
        agent_reporters={"double_x": lambda a: 2 * a.x},
    ).run()  # fmt: skip
    frame = model.datacollector.get_model_vars_dataframe()
    assert len(frame) == 21 and frame["the_seed"].eq(1).all() and frame["scaled"].eq(6).all()
    assert frame["explorers"].tolist() == model.datacollector.model_vars["exploring"]
    agents = model.datacollector.get_agent_vars_dataframe()
    assert sorted(set(agents.index.get_level_values(0))) == [0, 10, 20]
    np.testing.assert_allclose(agents["double_x"], 2 * agents["x"])


def test_a_reporter_may_not_take_a_builtin_name():
    with pytest.raises(ValueError, match="goodness"):
        SwarmModel(robots=3, ticks=5, rng=0, model_reporters={"goodness": "seed"})


def test_mesa_batch_run_gives_goodness_per_run():
    results = mesa.batch_run(
        SwarmModel, parameters={"robots": [10, 20], "cluster_size": 1, "ticks": 300},
        iterations=2, max_steps=300, number_processes=1, display_progress=False,
    )  # fmt: skip
    assert len(results) == 4
    for row in results:
        assert 0.0 <= row["goodness"] <= 1.0 and len(row["exploration_times"]) == 4
        again = SwarmModel(robots=row["robots"], cluster_size=1, ticks=300, rng=row["seed"])
        assert again.run().goodness == pytest.approx(row["goodness"], abs=0.01)
        assert row["Step"] >= 299  # Mesa reports the last or second-to-last collected tick


def test_adding_an_agent_is_caught_instead_of_moving_a_stale_array():
    model = SwarmModel(robots=3, ticks=10, rng=0)
    model.step()
    Landmark(model, model.space, index=99)
    with pytest.raises(RuntimeError, match="fixed set"):
        model.step()


def test_the_package_root_exports_the_public_api():
    for name in (
        "SwarmModel",
        "Behaviour",
        "Param",
        "polar",
        "register",
        "goodness",
        "worst_case",
        "SwarmConfigError",
        "UnknownNameError",
        "LayoutError",
    ):
        assert getattr(swarm_abm, name) is not None
    assert swarm_abm.goodness([500, 1500, 2000, 2300], 3000) == pytest.approx(0.475)
    with pytest.raises(AttributeError):
        swarm_abm.no_such_thing  # noqa: B018
