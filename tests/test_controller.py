"""The state machine (docs/model.md §5): formulas, parameters, every edge in a crafted scene."""

import math

import numpy as np
import pytest

from swarm_abm.controller import ControllerParams, f, p_join, p_leave
from swarm_abm.errors import SwarmConfigError

NO_GIVING_UP = dict(kappa=1e9)


def numbers(p):
    """The numbers of P2 and P4 after t and n."""
    return p.shift, p.patience, p.lam, p.kappa  # P2 and P4 ~ 0: only deterministic edges fire


def test_time_response_matches_the_spec_values():
    assert f(0) == pytest.approx(0.013, abs=5e-4)
    assert f(100) == pytest.approx(0.036, abs=5e-4)
    assert f(500) == pytest.approx(1.0)
    assert f(10_000) == pytest.approx(2.0)


def test_join_probability_formula():
    p = ControllerParams()
    t, n = 700.0, 3
    expected = (math.tanh((t - 500) / 200) + 1) * math.tanh(n / 5) / 50
    assert p_join(t, n, *numbers(p)) == pytest.approx(expected)


def test_leave_probability_formula_and_more_neighbours_make_leaving_less_likely():
    p = ControllerParams()
    expected = (math.tanh((300 - 500) / 200) + 1) / math.tanh(2 / 5) / 50
    assert p_leave(300, 2, *numbers(p)) == pytest.approx(expected)
    assert p_leave(300, 4, *numbers(p)) < p_leave(300, 2, *numbers(p))
    assert p_join(300, 4, *numbers(p)) > p_join(300, 2, *numbers(p))


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("cluster_size", 0),
        ("join", "sometimes"),
        ("p_return", 1.5),
        ("patience", -1.0),
        ("join_distance", (0.3, 0.2)),
        ("p_return_rule", "never"),
        ("biased_ticks", -1),
    ],
)
def test_bad_controller_parameters_name_the_key_and_value(key, value):
    with pytest.raises(SwarmConfigError) as err:
        ControllerParams(**{key: value})
    assert key in str(err.value) and repr(value) in str(err.value)


def states(model):
    return [model.machine.names[s] for s in model.state]


def test_resting_robot_leaves_with_probability_f_t(scene):
    m = scene([(0.0, 0.0, 0.0, "resting")])
    m.t_in_state[:] = 100_000  # f = 2: P1 clipped to 1
    m.step()
    assert states(m) == ["exploring"]


def test_resting_robots_stay_when_f_is_tiny(scene):
    m = scene([(x, 0.0, 0.0, "resting") for x in (-0.4, -0.2, 0.0, 0.2, 0.4)])
    m.step()  # P1 = f(0) = 0.013: all five stay with probability 0.94; seed 0 keeps them
    assert states(m) == ["resting"] * 5


def test_explorer_near_a_landmark_starts_waiting_with_join_always(scene):
    m = scene(
        [(0.0, 1.25, -math.pi / 2, "exploring")],
        landmarks=[(0.0, 1.5)],
        controller=ControllerParams(join="always"),
    )
    m.step()
    assert states(m) == ["waiting"]


def test_explorer_beyond_its_join_distance_keeps_exploring(scene):
    m = scene(
        [(0.0, 1.1, -math.pi / 2, "exploring")],
        landmarks=[(0.0, 1.5)],
        controller=ControllerParams(join="always", p_return=0.0),
    )
    m.step()
    assert states(m) == ["exploring"]


def test_the_studys_join_rule_is_the_default_and_joins_at_once(scene):
    assert ControllerParams().join == "always"
    m = scene(
        [(0.0, 1.25, -math.pi / 2, "exploring")],
        landmarks=[(0.0, 1.5)],
        controller=ControllerParams(p_return=0.0),
    )
    m.step()
    assert states(m) == ["waiting"]


def test_the_join_formula_is_a_small_probability_at_first(scene):
    m = scene(
        [(0.0, 1.25, -math.pi / 2, "exploring")],
        landmarks=[(0.0, 1.5)],
        controller=ControllerParams(p_return=0.0, join="formula"),
    )
    m.step()  # P2 = f(0) tanh(1/5)/50 ~ 5e-5
    assert states(m) == ["exploring"]
    m2 = scene(
        [(0.0, 1.31, -math.pi / 2, "exploring")],
        landmarks=[(0.0, 1.5)],
        controller=ControllerParams(p_return=0.0, lam=0.2, kappa=1e-3, join="formula"),
    )
    m2.t_in_state[:] = 10_000  # P2 = 2 tanh(5)/(2e-4): certain
    m2.step()
    assert states(m2) == ["waiting"]


def test_explorer_goes_home_with_probability_p3(scene):
    m = scene([(0.0, 0.0, 0.0, "exploring")], controller=ControllerParams(p_return=1.0))
    m.step()
    assert states(m) == ["returning"]


def test_time_dependent_p3_grows_with_exploration_time(scene):
    ctl = ControllerParams(p_return=0.5, p_return_rule="time")
    m = scene([(0.0, 0.0, 0.0, "exploring")], controller=ctl)
    m.step()  # 0.5 f(0) = 0.007
    assert states(m) == ["exploring"]
    m.t_in_state[:] = 100_000  # 0.5 f = 1
    m.step()
    assert states(m) == ["returning"]


def test_waiting_cluster_completes_when_enough_neighbours_signal(scene):
    robots = [(0.0, 1.2, 0.0, "waiting"), (0.3, 1.2, 0.0, "waiting"), (0.15, 1.45, 0.0, "waiting")]
    m = scene(robots, controller=ControllerParams(cluster_size=3, **NO_GIVING_UP))
    m.step()
    assert states(m) == ["reconnaissance"] * 3


def test_robots_in_a_line_hide_each_other_from_the_cluster_count(scene):
    robots = [(0.0, 1.2, 0.0, "waiting"), (0.3, 1.2, 0.0, "waiting"), (-0.3, 1.2, 0.0, "waiting")]
    m = scene(robots, controller=ControllerParams(cluster_size=3, **NO_GIVING_UP))
    m.step()  # the middle robot sees both; the outer two see only the middle one
    assert states(m) == ["reconnaissance", "waiting", "waiting"]


def test_waiting_cluster_one_short_keeps_waiting(scene):
    robots = [(0.0, 1.2, 0.0, "waiting"), (0.3, 1.2, 0.0, "waiting")]
    m = scene(robots, controller=ControllerParams(cluster_size=3, **NO_GIVING_UP))
    for _ in range(5):
        m.step()
    assert states(m) == ["waiting"] * 2


def test_neighbours_beyond_the_neighbour_range_do_not_count(scene):
    robots = [(0.0, 1.2, 0.0, "waiting"), (0.7, 1.2, 0.0, "waiting")]
    m = scene(robots, controller=ControllerParams(cluster_size=2, **NO_GIVING_UP))
    m.step()
    assert states(m) == ["waiting"] * 2


def test_waiting_robot_gives_up_into_biased_exploration(scene):
    m = scene([(0.0, 1.2, 0.0, "waiting")], controller=ControllerParams(kappa=1e-3))
    m.step()
    assert states(m) == ["biased_exploration"]


def test_reconnaissance_lasts_t1_ticks_then_returns(scene):
    m = scene([(1.0, 1.2, 0.0, "reconnaissance")])
    for _ in range(20):
        m.step()
    assert states(m) == ["reconnaissance"]
    m.step()
    assert states(m) == ["returning"]


def test_biased_exploration_lasts_t2_ticks_and_ignores_landmarks(scene):
    m = scene(
        [(0.0, 1.25, 0.0, "biased_exploration")],
        landmarks=[(0.0, 1.5)],
        controller=ControllerParams(join="always", p_return=0.0),
    )
    for _ in range(100):
        m.step()
        assert states(m) == ["biased_exploration"]
    m.step()
    assert states(m) == ["exploring"]


def test_returning_robot_in_the_base_rests(scene):
    m = scene([(0.0, 0.0, 0.0, "returning"), (1.2, 0.0, 0.0, "returning")])
    m.step()
    assert states(m) == ["resting", "returning"]


def test_every_state_machine_edge_is_covered_by_a_test():
    from swarm_abm.composition import load_composition
    from swarm_abm.controller import study_controller

    g = study_controller(ControllerParams(), load_composition().build())
    edges = {(u, v) for u, v in g.edges}
    assert edges == {
        ("resting", "exploring"),
        ("exploring", "waiting"),
        ("exploring", "returning"),
        ("waiting", "reconnaissance"),
        ("waiting", "biased_exploration"),
        ("reconnaissance", "returning"),
        ("biased_exploration", "exploring"),
        ("returning", "resting"),
    }


def test_landmark_becomes_explored_when_reconnaissance_is_heard_within_range(scene):
    m = scene([(0.0, 1.25, 0.0, "reconnaissance")], landmarks=[(0.0, 1.5)])
    m.step()
    assert m.landmark_explored.tolist() == [True]
    assert m.landmark_time.tolist() == [1]


def test_reconnaissance_beyond_the_explored_range_does_not_explore(scene):
    m = scene([(0.0, 1.15, 0.0, "reconnaissance")], landmarks=[(0.0, 1.5)])
    m.step()
    assert m.landmark_explored.tolist() == [False]


def test_a_landmark_is_explored_once_and_keeps_its_first_time(scene):
    m = scene([(0.0, 1.25, 0.0, "reconnaissance")], landmarks=[(0.0, 1.5)])
    m.step()
    m.place(m.positions.copy(), states=["reconnaissance"])
    for _ in range(5):
        m.step()
    assert m.landmark_time.tolist() == [1]
    assert m.sensors.broadcast[m.n_robots :, 0].tolist() == [0]  # no more landmark signal


def test_explored_landmark_no_longer_attracts_explorers(scene):
    m = scene(
        [(0.0, 1.25, 0.0, "reconnaissance"), (0.3, 1.3, 0.0, "exploring")],
        landmarks=[(0.0, 1.5)],
        controller=ControllerParams(join="always", p_return=0.0),
    )
    m.step()  # landmark explored at tick 1; its signal was still heard at tick 1
    m.place(m.positions.copy(), states=["returning", "exploring"])
    m.step()
    m.step()
    assert states(m)[1] == "exploring"


def test_join_distance_is_drawn_per_robot_from_the_interval_under_the_formula(scene):
    m = scene(
        [(x, -0.3, 0.0, "resting") for x in (-0.4, -0.2, 0.0, 0.2, 0.4)],
        controller=ControllerParams(join="formula"),
    )
    assert np.all((m.join_distance >= 0.20) & (m.join_distance <= 0.30))
    assert len(set(m.join_distance)) == 5
    always = scene([(0.0, 0.0, 0.0, "resting")], controller=ControllerParams(join="always"))
    assert always.join_distance.tolist() == [0.30]


def test_the_study_machine_describes_its_transitions_in_spec_order():
    from swarm_abm.composition import load_composition
    from swarm_abm.controller import study_controller
    from swarm_abm.statemachine import StateMachine

    machine = StateMachine(
        study_controller(ControllerParams(), load_composition().build()), initial="resting"
    )
    assert machine.describe().splitlines() == [
        "resting -> exploring: P1 = f(t)",
        "exploring -> waiting: near landmark",
        "exploring -> returning: P3 = 0.001",
        "biased_exploration -> exploring: t >= 100",
        "waiting -> reconnaissance: neighbours >= 2",
        "waiting -> biased_exploration: P4 = f(t)/tanh(n/λ)/(λκ)",
        "reconnaissance -> returning: t >= 20",
        "returning -> resting: in base",
    ]
    assert machine.leds == ("red", "green", "black", "yellow", "white", "blue")
