"""The model as users drive it: reproducibility, Mesa integration, data collection."""

import json
import os
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from swarm_abm.agents import Landmark, Robot
from swarm_abm.errors import SwarmConfigError
from swarm_abm.model import SwarmModel
from swarm_abm.noise import DEVICES

SNIPPET = """
import json, sys
from swarm_abm.model import SwarmModel
m = SwarmModel(robots=30, cluster_size=1, boxes=10, ticks=600, join="always", rng=1234)
m.run()
print(json.dumps({"t": m.exploration_times.tolist(), "xy": m.positions.round(12).tolist(),
                  "h": m.heading.round(12).tolist()}))
"""


def fingerprint(m):
    return {
        "t": m.exploration_times.tolist(),
        "xy": m.positions.round(12).tolist(),
        "h": m.heading.round(12).tolist(),
    }


def run(seed, **kw):
    m = SwarmModel(robots=30, cluster_size=1, boxes=10, ticks=600, join="always", rng=seed, **kw)
    m.run()
    return m


def test_same_seed_gives_identical_runs_in_this_process():
    a, b = run(1234), run(1234)
    assert fingerprint(a) == fingerprint(b)
    assert a.datacollector.get_model_vars_dataframe().equals(
        b.datacollector.get_model_vars_dataframe()
    )


def test_same_seed_gives_identical_runs_in_another_process():
    out = subprocess.run(
        [sys.executable, "-c", SNIPPET], capture_output=True, text=True, check=True
    )
    assert json.loads(out.stdout) == fingerprint(run(1234))


def test_another_seed_gives_another_run():
    assert fingerprint(run(1)) != fingerprint(run(2))


#: Runs recorded in tests/data/golden_runs.json; a run of the same seed must equal its record.
GOLDEN = Path(__file__).parent / "data" / "golden_runs.json"
GOLDEN_RUNS = {
    "study controller, N=3": dict(robots=30, cluster_size=3, boxes=10, ticks=800, rng=3),
    "levy walk, N=1": dict(robots=30, cluster_size=1, boxes=20, walk="levy", ticks=800, rng=0),
}


def outcome(m):
    """Everything a run ends with, exactly (JSON keeps every float bit for bit)."""
    return {
        "exploration_times": m.exploration_times.tolist(),
        "state": m.state.tolist(),
        "transitions": m.transitions.tolist(),
        "collisions": m.collisions.tolist(),
        "distance": m.distance.tolist(),
        "positions": m.positions.tolist(),
        "heading": m.heading.tolist(),
    }


@pytest.mark.parametrize("name", GOLDEN_RUNS)
def test_a_seed_gives_exactly_the_run_recorded_for_it(name):
    """A refactor keeps every result bit for bit; a change meant to alter runs re-records them.

    Re-record (and say why in the commit) with
    ``SWARM_ABM_RECORD_GOLDEN=1 pytest tests/test_model.py -k recorded``.
    """
    m = SwarmModel(**GOLDEN_RUNS[name])
    m.run()
    got = outcome(m)
    if os.environ.get("SWARM_ABM_RECORD_GOLDEN"):
        record = json.loads(GOLDEN.read_text()) if GOLDEN.exists() else {}
        record[name] = got
        GOLDEN.parent.mkdir(exist_ok=True)
        lines = (f"{json.dumps(key)}: {json.dumps(ends)}" for key, ends in record.items())
        GOLDEN.write_text("{\n" + ",\n".join(lines) + "\n}\n")  # one line per run
    expected = json.loads(GOLDEN.read_text())[name]
    for key, value in expected.items():
        assert got[key] == value, f"{name}: {key} differs from the recorded run"


#: No noise, spelled out: every device's every attribute at its no-noise value.
ZERO_NOISE = ",".join(f"{d}.{s.name}={s.default:g}" for d, (_, _, settings) in DEVICES.items()
                      for s in settings)  # fmt: skip


@pytest.mark.parametrize("noise", [None, "none", ZERO_NOISE], ids=["omitted", "none", "zeros"])
@pytest.mark.parametrize("name", GOLDEN_RUNS)
def test_zero_noise_gives_exactly_the_run_recorded_for_the_seed(name, noise):
    m = SwarmModel(**GOLDEN_RUNS[name], noise=noise)
    m.run()
    got = outcome(m)
    for key, value in json.loads(GOLDEN.read_text())[name].items():
        assert got[key] == value, f"{name}, noise {noise}: {key} differs from the recorded run"


def test_unseeded_model_records_the_seed_it_drew():
    m = SwarmModel(robots=10, ticks=50)
    again = SwarmModel(robots=10, ticks=50, rng=m.seed)
    m.run()
    again.run()
    assert fingerprint(m) == fingerprint(again)


def test_each_landmark_is_explored_at_most_once_and_its_time_never_changes():
    m = SwarmModel(robots=40, cluster_size=1, boxes=0, join="always", ticks=1500, rng=5)
    first = np.full(m.n_landmarks, -1)
    while m.running:
        m.step()
        newly = (first < 0) & m.landmark_explored
        first[newly] = m.steps
        assert np.array_equal(m.landmark_time[first >= 0], first[first >= 0])
        assert m.n_explored == int((first >= 0).sum())
    assert m.n_explored > 0
    e = m.datacollector.get_model_vars_dataframe()["landmarks_explored"].to_numpy()
    assert np.all(np.diff(e) >= 0)


def test_exploration_times_are_the_horizon_for_unexplored_landmarks():
    m = SwarmModel(robots=5, cluster_size=5, boxes=0, ticks=30, rng=0)
    m.run()
    assert m.exploration_times.tolist() == [30, 30, 30, 30]
    assert m.goodness == 0.0
    assert m.steps == 30 and not m.running


def test_robots_and_landmarks_are_mesa_agents_on_the_continuous_space():
    m = SwarmModel(robots=12, boxes=0, ticks=20, rng=3)
    m.run()
    robots = m.agents_by_type[Robot]
    assert len(robots) == 12 and len(m.agents_by_type[Landmark]) == 4
    for r in robots:
        assert np.array_equal(r.position, m.positions[r.index])
        assert r.state in m.machine.names
    near, _ = m.space.get_agents_in_radius(m.positions[0], radius=0.5)
    assert robots[0] in near


def test_model_level_data_every_tick_with_state_counts():
    m = SwarmModel(robots=20, boxes=0, ticks=50, rng=3)
    m.run()
    df = m.datacollector.get_model_vars_dataframe()
    assert len(df) == 51  # tick 0 and every tick after
    states = list(m.machine.names)
    assert set(["landmarks_explored", "coverage", *states]) <= set(df.columns)
    assert (df[states].sum(axis=1) == 20).all()


def test_agent_level_data_only_every_k_ticks_and_off_by_default():
    m = SwarmModel(robots=8, boxes=0, ticks=30, rng=3)
    m.run()
    assert m.datacollector.agent_reporters == {}
    m = SwarmModel(robots=8, boxes=0, ticks=30, agent_every=10, rng=3)
    m.run()
    agents = m.datacollector.get_agent_vars_dataframe()
    steps = sorted(set(agents.index.get_level_values(0)))
    assert steps == [0, 10, 20, 30]
    robots = agents[agents["kind"] == "robot"]
    assert {"state", "x", "y", "heading"} <= set(agents.columns)
    assert len(robots) == 8 * 4


@pytest.mark.parametrize("how", ["deepcopy", "pickle"])
def test_a_model_copied_mid_run_goes_on_exactly_as_the_original(how):
    # a notebook branches a run with copy.deepcopy, or saves it with pickle: the copy
    # continues the run tick for tick (it used to run differently from the next tick)
    import copy

    m = SwarmModel(robots=12, boxes=4, ticks=60, rng=5)
    for _ in range(20):
        m.step()
    twin = copy.deepcopy(m) if how == "deepcopy" else pickle.loads(pickle.dumps(m))
    m.run()
    twin.run()
    assert twin.positions is not m.positions
    assert np.array_equal(twin.positions, m.positions) and twin.goodness == m.goodness
    frames = [x.datacollector.get_model_vars_dataframe() for x in (m, twin)]
    pd.testing.assert_frame_equal(*frames)


def test_copying_a_model_changed_by_hand_is_refused_rather_than_wrong():
    import copy

    m = SwarmModel(robots=6, boxes=0, ticks=30, rng=2)
    m.step()
    m.place(m.positions + 0.01)
    with pytest.raises(SwarmConfigError, match="changed by hand since it was built"):
        copy.deepcopy(m)


def test_reporters_are_picklable():
    m = SwarmModel(robots=8, boxes=0, ticks=5, agent_every=1, rng=3)
    pickle.dumps(m.datacollector.model_reporters)
    pickle.dumps(m.datacollector.agent_reporters)


@pytest.mark.parametrize(
    ("kw", "key"),
    [
        ({"robots": 0}, "robots"),
        ({"robots": -3}, "robots"),
        ({"ticks": 0}, "ticks"),
        ({"boxes": -1}, "boxes"),
        ({"cluster_size": 0}, "cluster_size"),
        ({"join": "maybe"}, "join"),
    ],
)
def test_bad_model_parameters_raise_a_clear_error(kw, key):
    with pytest.raises(SwarmConfigError) as err:
        SwarmModel(**kw)
    assert key in str(err.value)


def test_only_the_space_module_imports_mesa_spaces():
    root = Path(__file__).resolve().parents[1]
    offenders = []
    sources = [*(root / "swarm_abm").rglob("*.py"), *(root / "behaviours").rglob("*.py")]
    for path in sources:
        text = path.read_text()
        if ("mesa.space" in text or "continuous_space" in text) and path.name != "space.py":
            offenders.append(path.name)
    assert offenders == []
