"""What the study's own code did, pinned: the walk's turns, the tick delays, the base, defaults."""

import math

import numpy as np
import pytest

from swarm_abm.arena import load_arena
from swarm_abm.behaviour import MotorSchema, RobotView, polar, resultant
from swarm_abm.controller import ControllerParams
from swarm_abm.model import SwarmModel
from swarm_abm.registry import make
from swarm_abm.robot import forces_to_motion, wheel_speeds
from swarm_abm.runner import RunConfig

NEAR_WALL = [(1.76, 0.0, 0.0, "exploring")]  # facing the east wall, 5 mm away
FULL_SPIN = 2 * 0.15 / 0.14  # both wheels at the limit, opposite ways (rad/s)


def near_wall_forces(scene, walk, draws=40):
    model = scene(NEAR_WALL * 1)
    behaviour = make(walk)
    view = RobotView(model, np.zeros(draws, dtype=np.int64))  # one robot, many draws
    assert view.near_obstacle.all()
    return behaviour.forces(view), model


def test_study_walk_turns_by_whole_degrees_from_0_to_360_fed_unnormalised(scene):
    force, _ = near_wall_forces(scene, "ballistic", draws=4000)
    degrees = np.degrees(force[:, 1])
    np.testing.assert_allclose(degrees, np.round(degrees), atol=1e-9)
    assert degrees.min() >= 0 and degrees.max() <= 360
    assert len(np.unique(np.round(degrees))) > 300
    np.testing.assert_allclose(force[:, 0], 0.10)


def test_study_walk_always_turns_counter_clockwise_and_mostly_spins_at_full_speed(scene):
    force, model = near_wall_forces(scene, "ballistic", draws=4000)
    v, omega = forces_to_motion(force, model.robot)
    assert np.all(omega >= 0)
    spinning = np.isclose(omega, FULL_SPIN) & np.isclose(v, 0.0, atol=1e-12)
    # angles above 0.25 / 0.07 = 3.57 rad clamp both wheels: 155 of the 361 whole degrees
    assert spinning.mean() == pytest.approx(155 / 361, abs=0.03)


def test_uniform_ballistic_walk_turns_both_ways(scene):
    force, model = near_wall_forces(scene, "ballistic_uniform", draws=2000)
    _, omega = forces_to_motion(force, model.robot)
    assert (omega < 0).mean() == pytest.approx(0.5, abs=0.05)
    assert np.all(np.abs(force[:, 1]) <= math.pi)


def test_ballistic_walk_goes_straight_at_cruise_speed_in_open_space(scene):
    model = scene([(0.0, 0.0, 0.3, "exploring")])
    force = make("ballistic").forces(RobotView(model, np.array([0])))
    np.testing.assert_array_equal(force, [[0.10, 0.0]])


def test_one_behaviour_keeps_its_angle_several_add_as_vectors():
    left = polar(0.1, np.array([1.5 * math.pi]))
    alone = resultant([(left, 2.0)], 1)
    np.testing.assert_allclose(alone, [[0.2, 1.5 * math.pi]])
    vl, vr = wheel_speeds(alone[:, 0], alone[:, 1], SwarmModel().robot)
    assert vl[0] < 0 < vr[0]  # a hard left turn, as the study's controller made it
    summed = resultant([(left, 1.0), (polar(0.1, np.array([0.0])), 1.0)], 1)
    # (0, -0.1) + (0.1, 0) = (0.1, -0.1): length 0.1 sqrt 2 at -45 degrees
    np.testing.assert_allclose(summed, [[0.1 * math.sqrt(2), -math.pi / 4]], atol=1e-12)
    # a negative weight reverses the vector, it does not drive backwards
    np.testing.assert_allclose(
        resultant([(polar(0.1, np.array([0.0])), -1.0)], 1), [[0.1, math.pi]]
    )


def test_motor_schema_of_the_study_returns_home_with_the_summed_vectors(scene):
    model = scene([(1.0, 0.0, 0.0, "returning")])
    schema = model.machine.schemas[model.machine.code["returning"]]
    assert isinstance(schema, MotorSchema)
    force = schema.forces(RobotView(model, np.array([0])))
    # the light is behind the robot (at the origin): turn towards it, slowly
    assert abs(force[0, 1]) > 2.5 and 0 < force[0, 0] <= 0.05


def test_a_robot_that_senses_a_landmark_stops_where_it_sensed_it(scene):
    # heading straight at a landmark 0.40 m away: it moves 1 cm a tick
    model = scene([(0.0, 0.0, 0.0, "exploring")], landmarks=[(0.40, 0.0)])
    xs = []
    while model.state[0] == model.machine.code["exploring"]:
        model.step()
        xs.append(model.positions[0, 0])
    # the tick it joined, it did not move: its command came from the readings it joined on
    assert xs[-1] == pytest.approx(xs[-2])
    assert 0.40 - xs[-1] == pytest.approx(0.30, abs=0.011)


def test_with_cluster_size_one_a_landmark_is_explored_four_ticks_after_a_robot_is_in_range(
    scene,
):
    params = ControllerParams(cluster_size=1)
    model = scene([(0.0, 0.0, 0.0, "exploring")], landmarks=[(0.40, 0.0)], controller=params)
    in_range = None
    while not model.landmark_explored[0]:
        model.step()
        if in_range is None and 0.40 - model.positions[0, 0] < 0.30:  # the study's `<`
            in_range = model.steps
    # tick k: it moves into range; k+1: it hears the landmark and waits; k+2: the cluster
    # of one is complete (reconnaissance); k+3: it sends the notification (the study's
    # reconnaissance function sets it, first run the tick after entry); k+4: the landmark
    # hears it. ARGoS: explored 3 ticks after the physics step that brought it in range,
    # which is the model's tick k + 1 (docs/model.md §8)
    assert model.landmark_time[0] == in_range + 4


def test_a_robot_that_starts_waiting_is_counted_by_its_neighbour_two_ticks_later(scene):
    params = ControllerParams(cluster_size=2)
    # robot 0 waits; robot 1 explores towards a landmark and joins the cluster
    model = scene(
        [(0.0, 0.3, 0.0, "waiting"), (0.0, 0.0, 0.0, "exploring")],
        landmarks=[(0.40, 0.0)],
        controller=params,
    )
    code = model.machine.code
    while model.state[1] == code["exploring"]:
        model.step()
    assert model.state.tolist() == [code["waiting"], code["waiting"]]
    model.step()  # it hears robot 0 and completes; it sets its own signal this tick ...
    assert model.state.tolist() == [code["waiting"], code["reconnaissance"]]
    model.step()  # ... and robot 0 hears it on the next
    assert model.state.tolist() == [code["reconnaissance"]] * 2


def test_the_study_base_is_the_floor_images_off_centre_ellipse(scene):
    spec = load_arena("side")
    assert spec.base_centre == (-0.13, 0.08)
    assert spec.base_axes == (0.663, 0.686)
    assert spec.base.area == pytest.approx(math.pi * 0.663 * 0.686, rel=1e-3)
    model = SwarmModel(arena=spec, robots=2, boxes=0, rng=0)
    # inside the ellipse but outside a centred 0.65 m disc, and the reverse
    model.place(np.array([[-0.13 - 0.58, 0.08], [0.60, 0.0]]), np.zeros(2))
    assert model.sensors.in_base(np.arange(2)).tolist() == [True, False]


def test_the_study_boxes_are_cubes_of_0_2_m_that_may_stand_in_the_start_square():
    spec = load_arena("side")
    assert spec.box_size == (0.2, 0.2) and spec.obstacle_height == 0.2
    assert spec.boxes == 10 and not spec.boxes_clear_of_start


def test_the_model_the_run_configuration_and_the_controller_default_to_the_study():
    model = SwarmModel(rng=3)
    built = RunConfig().build(3)
    for m in (model, built):
        assert (m.n_robots, m.params.cluster_size, m.layout.n_boxes, m.horizon) == (30, 3, 10, 3000)
        assert m.params.join == "always" and m.layout.spec.name == "side"
    np.testing.assert_array_equal(model.positions, built.positions)
    assert ControllerParams().join == "always"


# -- the one-tick timings of the study's code (issue 18), each in a staged run ---------


def test_an_explored_landmark_still_signals_on_the_tick_it_was_explored(scene):
    from swarm_abm.sensors import LANDMARK_SIGNAL

    params = ControllerParams(cluster_size=1)
    model = scene([(0.0, 0.0, 0.0, "reconnaissance")], landmarks=[(0.25, 0.0)],
                  controller=params)  # fmt: skip
    while not model.landmark_explored[0]:
        model.step()
    assert model.landmark_time[0] == model.steps
    assert model.sensors.broadcast[1, LANDMARK_SIGNAL] == 1  # heard once more next tick
    model.step()
    assert model.sensors.broadcast[1, LANDMARK_SIGNAL] == 0


def test_an_explorer_still_joins_at_a_landmark_explored_on_the_tick_before(scene):
    params = ControllerParams(cluster_size=1, p_return=0.0)
    # robot 0 explores the landmark; robot 1 stands by in reconnaissance's shadow, then
    # explores: placed exploring next to the landmark on the tick after it was explored
    model = scene([(0.0, 0.0, 0.0, "reconnaissance"), (1.0, -1.0, 0.0, "resting")],
                  landmarks=[(0.25, 0.0)], controller=params)  # fmt: skip
    while not model.landmark_explored[0]:
        model.step()
    xy = model.positions.copy()
    xy[1] = (0.25, 0.27)
    model.positions[:] = xy
    model.state[1] = model.machine.code["exploring"]
    model.sensors.begin_tick()
    model.step()
    assert model.state[1] == model.machine.code["waiting"]


def test_resting_starts_with_t_zero_after_a_homecoming(scene):
    params = ControllerParams(shift=1e9)  # P1 = 0: the robot stays at rest
    model = scene([(-0.13, 0.08, 0.0, "returning")], controller=params)
    model.step()
    assert model.state[0] == model.machine.code["resting"]
    assert model.t_in_state[0] == 0  # its first draw uses t = 0, as the study's code did
    model.step()
    assert model.t_in_state[0] == 1


def test_other_states_start_with_t_one(scene):
    params = ControllerParams(reconnaissance_ticks=0)
    model = scene([(0.0, 0.0, 0.0, "reconnaissance")], controller=params)
    model.step()
    assert model.state[0] == model.machine.code["returning"] and model.t_in_state[0] == 1


@pytest.mark.parametrize(
    ("state", "params", "entered"),
    [
        ("resting", dict(shift=-1e9), "exploring"),  # departure: P1 = 2
        ("waiting", dict(kappa=1e-9, cluster_size=3), "biased_exploration"),  # leave
        ("reconnaissance", dict(reconnaissance_ticks=0), "returning"),
    ],
)
def test_a_robot_leaving_a_still_state_stands_still_one_more_tick(scene, state, params, entered):
    model = scene([(1.0, -1.0, 0.5, state)], controller=ControllerParams(**params))
    start = model.positions[0].copy(), float(model.heading[0])
    model.step()
    assert model.machine.names[model.state[0]] == entered
    assert model.positions[0].tolist() == start[0].tolist() and model.heading[0] == start[1]
    model.step()
    assert model.positions[0].tolist() != start[0].tolist() or model.heading[0] != start[1]


def test_a_robot_that_gives_up_drives_its_exploring_command_one_more_tick(scene):
    # in open space, heading away from the light: exploring goes straight at 0.1 m/s,
    # homing would turn towards the light
    model = scene([(1.0, -1.0, 0.0, "exploring")], controller=ControllerParams(p_return=1.0))
    model.step()
    assert model.state[0] == model.machine.code["returning"]
    assert model.heading[0] == 0.0
    assert model.positions[0].tolist() == pytest.approx([1.01, -1.0], abs=1e-12)
    model.step()
    assert model.heading[0] > 0.01  # now it homes


def test_a_homing_robot_that_sees_no_light_circles_left(scene):
    # the light out of range everywhere: phototaxis steers by sensor 1 (length 1 at
    # 7.5 degrees), as the study's motor schema did, so the robot circles counter-clockwise
    dim = [{"position": [0.0, 0.0], "height": 0.5, "intensity": 0.1}]
    model = scene([(1.0, -1.0, 0.0, "returning")], lights=dim, horizon=200)
    centre = np.array([1.0, -1.0])
    turned, far = 0.0, 0.0
    for _ in range(200):
        before = float(model.heading[0])
        model.step()
        turned += (model.heading[0] - before + math.pi) % (2 * math.pi) - math.pi
        far = max(far, float(np.hypot(*(model.positions[0] - centre))))
    assert turned > 2.0  # about 0.013 rad a tick, always left
    assert 0.5 < far < 1.0  # a circle of radius about 0.4 m
