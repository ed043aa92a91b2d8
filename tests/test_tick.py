"""Every behaviour run compiled gives the run of its Python ``forces``; plugins are called back."""

import os

import numpy as np
import pytest

from swarm_abm import register
from swarm_abm.behaviour import Behaviour, polar
from swarm_abm.behaviours.ballistic import Ballistic
from swarm_abm.errors import SwarmConfigError
from swarm_abm.model import SwarmModel
from swarm_abm.registry import REGISTRY
from swarm_abm.tick import compiled_form

#: Every registered behaviour with a compiled form, and walks at parameters far from the defaults.
COMPILED = [s.name for s in REGISTRY.available() if compiled_form(s.factory()) is not None]
VARIANTS = ["levy:alpha=1.0", "levy_correlated:alpha=0.6,rho=0.9"]


def ends(m):
    """Everything a run ends with, bit for bit, and what the data collector recorded."""
    return (m.exploration_times.tolist(), m.state.tolist(), m.t_in_state.tolist(),
            m.transitions.tolist(), m.state_ticks.tolist(), m.collisions.tolist(),
            m.distance.tolist(), m.positions.tolist(), m.heading.tolist(),
            m.sensors.broadcast.tolist(), m.coverage.fraction,
            m.datacollector.get_model_vars_dataframe().to_dict("list"))  # fmt: skip


def both(**config):
    runs = []
    for compiled in (True, False):
        m = SwarmModel(compiled=compiled, **config)
        assert m.compiled is compiled
        m.run()
        runs.append(m)
    return runs


def test_every_built_in_behaviour_has_a_compiled_form():
    built_in = [s.name for s in REGISTRY.available()
                if s.factory.__module__.startswith("swarm_abm.")]  # fmt: skip
    assert set(built_in) <= set(COMPILED) and "phototaxis" in COMPILED


def setting(name, tmp_path):
    """Model arguments that run behaviour ``name`` (a walk explores; another helps it)."""
    if name in VARIANTS or REGISTRY.get(name).kind == "walk":
        return {"walk": name}
    path = tmp_path / f"{name}.toml"
    path.write_text(f'[states.exploring]\nbehaviours = [{{ name = "ballistic" }}, '
                    f'{{ name = "{name}", weight = 0.5 }}]\n'
                    '[states.biased_exploration]\nbehaviours = [{ name = "ballistic" }]\n'
                    '[states.returning]\nbehaviours = [{ name = "phototaxis" }]\n')  # fmt: skip
    return {"controller": path}


@pytest.mark.parametrize("name", COMPILED + VARIANTS)
@pytest.mark.parametrize("seed", range(3))
def test_every_compiled_behaviour_gives_the_run_of_its_python_forces(name, seed, tmp_path):
    # crowded, with boxes and clusters of 2, so every state and every sensor is used
    fast, slow = both(robots=25, cluster_size=2, boxes=20, ticks=500, rng=seed,
                      **setting(name, tmp_path))  # fmt: skip
    assert ends(fast) == ends(slow)
    assert fast.transitions.sum() > 0


@pytest.mark.parametrize("seed", range(6))
def test_the_study_controller_runs_the_same_compiled_over_a_whole_run(seed):
    fast, slow = both(robots=30, cluster_size=3, boxes=10, rng=100 + seed, ticks=3000)
    assert ends(fast) == ends(slow)
    assert fast.transitions[fast.machine.code["waiting"]].sum() > 0  # robots joined


@pytest.mark.parametrize("seed", range(2))
def test_a_noisy_run_is_the_same_compiled_and_with_every_behaviour_in_python(seed, tmp_path):
    noise = (
        "proximity.noise_level=0.1,light.noise_level=0.1,ground.noise_level=0.1,"
        "range_and_bearing.noise_std_dev=0.05,range_and_bearing.packet_drop_prob=0.2,"
        "differential_steering.factor_stddev=0.1,differential_steering.bias_stddev=0.005"
    )
    for name in ("ballistic", "levy", "tangential_avoidance"):
        fast, slow = both(robots=25, cluster_size=2, boxes=20, ticks=500, rng=seed, noise=noise,
                          **setting(name, tmp_path))  # fmt: skip
        assert ends(fast) == ends(slow)
        plain = SwarmModel(robots=25, cluster_size=2, boxes=20, ticks=500, rng=seed,
                           **setting(name, tmp_path))  # fmt: skip
        plain.run()
        assert ends(plain) != ends(fast)  # the noise changed the run


def test_contact_friction_runs_the_same_compiled():
    from swarm_abm.robot import RobotSpec

    spec = RobotSpec(friction_bodies=0.49, friction_walls=0.07)
    fast, slow = both(robots=25, cluster_size=2, boxes=20, ticks=500, robot=spec, rng=5)
    assert ends(fast) == ends(slow)
    plain = SwarmModel(robots=25, cluster_size=2, boxes=20, ticks=500, rng=5)
    plain.run()
    assert ends(plain) != ends(fast)  # friction changed the run


@pytest.mark.parametrize(
    "params",
    [dict(join="formula"), dict(p_return_rule="time", p_return=0.004)],
    ids=["paper's P2 formula", "P3 growing with time"],
)
def test_the_rules_options_run_the_same_compiled(params):
    from swarm_abm.controller import ControllerParams

    p = ControllerParams(cluster_size=2, shift=100.0, **params)
    for seed in range(3):
        fast, slow = both(robots=25, boxes=10, ticks=800, params=p, rng=seed)
        assert ends(fast) == ends(slow)


def test_a_wall_field_composition_runs_the_same_compiled(tmp_path):
    path = tmp_path / "walls.toml"
    path.write_text(
        '[states.exploring]\nbehaviours = [{ name = "levy" }, '
        '{ name = "wall_field", weight = 0.5, params = { gain = 2.0 } }]\n'
        '[states.biased_exploration]\nbehaviours = [{ name = "ballistic" }]\n'
        '[states.returning]\ngain = 0.1\nbehaviours = [{ name = "phototaxis" }, '
        '{ name = "tangential_avoidance", weight = -0.5 }]\n'
    )
    for seed in range(3):
        fast, slow = both(robots=20, cluster_size=2, boxes=20, ticks=600, controller=path,
                          rng=seed)  # fmt: skip
        assert ends(fast) == ends(slow)


@register
class _Spin(Behaviour):
    """A plugin with NumPy forces only: turn in place."""

    name = "test_tick_spin"
    kind = "walk"

    def forces(self, view):
        return polar(0.05, np.full(view.size, 1.0))


def test_a_plugin_without_a_compiled_form_is_called_back_in_python():
    m = SwarmModel(robots=5, ticks=50, walk="test_tick_spin", rng=0)
    assert not m.compiled
    m.place(m.positions.copy(), states=["exploring"] * 5)
    start = m.heading.copy()
    m.run()
    assert np.all(m.heading != start)  # it turned them
    with pytest.raises(SwarmConfigError, match="compiled"):
        SwarmModel(robots=5, ticks=50, walk="test_tick_spin", rng=0, compiled=True)


def test_a_plugin_called_back_in_python_reads_the_same_noisy_sensors_on_both_paths():
    noise = "proximity.noise_level=0.1,range_and_bearing.packet_drop_prob=0.3"
    runs = [SwarmModel(robots=10, boxes=10, ticks=300, walk="test_tick_spin", rng=1, noise=noise,
                       compiled=compiled) for compiled in (None, False)]  # fmt: skip
    for m in runs:
        m.run()
    assert ends(runs[0]) == ends(runs[1])


def test_a_subclass_that_overrides_a_built_in_behaviour_runs_its_own_code():
    class Slower(Ballistic):
        def forces(self, view):
            return super().forces(view) * [0.5, 1.0]

    class Renamed(Ballistic):
        name = "renamed_ballistic"

    assert compiled_form(Slower()) is None
    assert compiled_form(Renamed()) == ("ballistic", (0.1, 1.0))
    assert compiled_form(_Spin()) is None


def test_sensor_readings_after_a_compiled_tick_are_taken_where_the_robots_are_now():
    m = SwarmModel(robots=10, boxes=10, ticks=300, rng=4)
    m.run()
    every = np.arange(m.n_robots)
    after = m.sensors.proximity(every).copy()
    m.sensors.begin_tick()  # index the bodies afresh, as the next tick would
    assert np.array_equal(after, m.sensors.proximity(every))


@pytest.mark.skipif(not hasattr(os, "killpg"), reason="process groups are POSIX")
def test_a_first_tick_after_an_install_compiles_each_phase_once_on_two_cores(tmp_path):
    # From an empty cache (and again after a Ctrl-C in the compile) the phases are
    # compiled in two processes (tick._phases), then run_bundled, which loads them. Had
    # _phases given a phase other argument types than run_tick does, run_bundled would
    # have compiled it again: a second signature.
    import signal
    import subprocess
    import sys
    import time
    from collections import Counter

    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    script = "from swarm_abm.model import warm_up; warm_up()"
    # Ctrl-C in the compile (the helper included: one process group) stops it there:
    # run() holds Ctrl-C back only once the tick is compiled
    first = subprocess.Popen([sys.executable, "-c", script], env=env, start_new_session=True,
                             stderr=subprocess.PIPE, text=True)  # fmt: skip
    deadline = time.monotonic() + 300
    while not list(tmp_path.rglob("compiling.lock")) and time.monotonic() < deadline:
        time.sleep(0.1)  # until the compile has begun
    time.sleep(3.0)
    while first.poll() is None:  # again: Python drops one that lands in a finaliser
        os.killpg(first.pid, signal.SIGINT)
        time.sleep(1.0)
    assert "KeyboardInterrupt" in first.communicate(timeout=120)[1]
    assert not list(tmp_path.rglob("tick.run_bundled-*.nbc"))  # interrupted before its end
    out = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True,
                         text=True, timeout=900)  # fmt: skip
    assert out.returncode == 0, out.stderr
    signatures = Counter(p.name.split(".py")[0] for p in tmp_path.rglob("*.nbc"))
    phases = ["rab.heard", "controller.transitions", "ballistic.ballistic_forces", "light.light",
              "walks.walk_forces", "proximity.near_obstacle", "physics.drive",
              "physics.move_and_collide", "tick.run_bundled"]  # fmt: skip
    found = {name.rsplit("-", 1)[0]: count for name, count in signatures.items()}
    assert {phase: found.get(phase) for phase in phases} == dict.fromkeys(phases, 1)
    assert max(signatures.values()) == 1  # no kernel was compiled for two argument types
    assert list(tmp_path.rglob("compiling.lock"))
