"""Sensor readings against hand-computed geometry (docs/model.md §4)."""

import math

import numpy as np
import pytest

from swarm_abm.controller import ControllerParams
from swarm_abm.sensors import NEIGHBOUR_SIGNAL

R = 0.085037  # a foot-bot's radius in ARGoS
K, OFF = 0.0100527, 0.000163
RAY0 = math.radians(7.5)


def reading(d):
    return 1.0 if d < 0.0099 else K / (d + OFF)


def read_proximity(m, i=0):
    m.sensors.begin_tick()
    return m.sensors.proximity(np.array([i]))[0]


def test_proximity_ray_facing_a_wall_reads_the_spec_formula(scene):
    # ray 0 points along +x; the wall's inner face is at x = 1.85
    x = 1.85 - R - 0.05
    m = scene([(x, 0.0, -RAY0, "resting")])
    r = read_proximity(m)
    assert r[0] == pytest.approx(reading(0.05), rel=1e-9)
    d15 = (1.85 - x) / math.cos(math.radians(15)) - R
    assert r[1] == pytest.approx(reading(d15), rel=1e-9)
    assert r[23] == pytest.approx(reading(d15), rel=1e-9)
    assert np.all(r[6:18] == 0.0)  # rays pointing away see nothing


def test_proximity_of_another_robot_and_nothing_beyond_ten_centimetres(scene):
    m = scene([(0.0, 0.0, -RAY0, "resting"), (0.25, 0.0, 0.0, "resting")])
    assert read_proximity(m)[0] == pytest.approx(reading(0.25 - 2 * R), rel=1e-9)
    m = scene([(0.0, 0.0, -RAY0, "resting"), (0.28, 0.0, 0.0, "resting")])
    assert read_proximity(m)[0] == 0.0


def test_proximity_saturates_at_one_in_contact(scene):
    m = scene([(1.85 - R - 0.005, 0.0, -RAY0, "resting")])
    assert read_proximity(m)[0] == 1.0


def test_proximity_sees_landmarks_and_boxes(scene):
    m = scene([(0.0, 0.0, -RAY0, "resting")], landmarks=[(0.25, 0.0)])
    assert read_proximity(m)[0] == pytest.approx(reading(0.25 - 2 * R), rel=1e-9)
    box = {"centre": [0.25, 0.0], "size": [0.2, 0.2]}
    m = scene([(0.0, 0.0, -RAY0, "resting")], obstacles=[box])
    assert read_proximity(m)[0] == pytest.approx(reading(0.15 - R), rel=1e-9)


def light_value(horizontal, height=0.5, ring=0.0, intensity=1.0):
    d = math.hypot(horizontal, height - ring) / intensity
    return math.exp(-2 * d) if d <= 2.5 else 0.0


def read_light(m, i=0):
    m.sensors.begin_tick()
    return m.sensors.light(np.array([i]))[0]


def test_light_sensor_facing_the_light_reads_exp_minus_two_d(scene):
    # robot 1 m east of the light, sensor 0 pointing west at it
    m = scene([(1.0, 0.0, math.pi - RAY0, "resting")])
    r = read_light(m)
    v = light_value(1.0)
    assert r[0] == pytest.approx(v, rel=1e-9)
    assert r[1] == pytest.approx(v * (1 - 2 * math.radians(15) / math.pi), rel=1e-9)
    assert r[12] == 0.0  # facing away


def test_light_reading_never_exceeds_exp_minus_one_under_the_light(scene):
    # ARGoS's footbot_light casts its rays from the robot's origin on the floor: d >= 0.5 m
    m = scene([(0.0, 0.0, -RAY0, "resting")])
    assert read_light(m).max() == pytest.approx(math.exp(-1.0), rel=1e-12)
    assert m.robot.light.ring_height == 0.0


def test_light_out_of_range_reads_zero(scene):
    m = scene(
        [(1.0, 0.0, math.pi - RAY0, "resting")],
        lights=[{"position": [0.0, 0.0], "height": 0.5, "intensity": 0.3}],
    )
    assert np.all(read_light(m) == 0.0)


def test_a_box_between_robot_and_light_hides_it(scene):
    box = {"centre": [0.6, 0.0], "size": [0.2, 0.2]}
    m = scene([(1.0, 0.0, math.pi - RAY0, "resting")], obstacles=[box])
    assert np.all(read_light(m) == 0.0)


def test_a_robot_hides_the_light_only_when_close_enough_to_cut_the_ray(scene):
    # the 3-D ray climbs from the floor to 0.5 m; a 0.1469 m robot cuts it over the
    # first 29.4 % of the way (ARGoS: the ray starts at the robot's origin)
    # (a body hides it when its near side is within 0.294 m: x + R > 0.706)
    for x, hidden in ((0.82, True), (0.65, True), (0.60, False), (0.5, False)):
        m = scene([(1.0, 0.0, math.pi - RAY0, "resting"), (x, 0.0, 0.0, "resting")])
        got = read_light(m)[0]
        assert got == (0.0 if hidden else pytest.approx(light_value(1.0), rel=1e-9)), x


def test_a_box_hides_the_light_over_the_first_40_percent_of_the_ray(scene):
    # a 0.2 m box whose near side is within 0.4 m of the robot cuts the ray: hidden
    # (0.19 m, 0.35 m); one whose near side is 0.42 m away does not
    for centre, hidden in ((0.71, True), (0.55, True), (0.48, False)):
        box = {"centre": [centre, 0.0], "size": [0.2, 0.2]}
        m = scene([(1.0, 0.0, math.pi - RAY0, "resting")], obstacles=[box])
        assert (read_light(m)[0] == 0.0) == hidden, centre


def test_a_sensor_s_numbers_are_its_own_and_reach_its_kernel(scene):
    from swarm_abm.robot import RobotSpec
    from swarm_abm.sensors.light import Light
    from swarm_abm.sensors.proximity import Proximity
    from swarm_abm.sensors.rab import RangeAndBearing

    robots = [(0.0, 0.0, -RAY0, "resting"), (2 * R + 0.08, 0.0, 0.0, "resting")]
    assert read_proximity(scene(robots))[0] == pytest.approx(reading(0.08), rel=1e-9)
    short = RobotSpec(proximity=Proximity(range=0.05))
    assert read_proximity(scene(robots, robot=short))[0] == 0.0  # beyond a 5 cm ray
    m = scene([(0.0, 0.0, -RAY0, "resting")], robot=RobotSpec(light=Light(decay=3.0)))
    assert read_light(m).max() == pytest.approx(math.exp(-1.5), rel=1e-12)
    m = scene(robots, robot=RobotSpec(rab=RangeAndBearing(range=0.1)))
    assert m.sensors.reach(None) == 0.1 and m.sensors.reach(0.65) == 0.1
    assert RobotSpec().proximity == Proximity()
    assert RobotSpec().light.angles[0] == pytest.approx(RAY0, rel=1e-12)


def test_the_study_walls_are_0_2_m_high_and_robots_are_foot_bots():
    from swarm_abm.arena import load_arena
    from swarm_abm.robot import RobotSpec

    spec = load_arena("side")
    assert spec.wall_height == 0.2 and spec.landmark_radius == 0.085037
    assert (RobotSpec().radius, RobotSpec().height) == (0.085037, 0.1469)


def test_two_lights_add_up(scene):
    lights = [{"position": [-1.0, 0.0]}, {"position": [1.0, 0.0]}]
    m = scene([(0.0, 0.0, -RAY0, "resting")], lights=lights)
    r = read_light(m)
    assert r[0] == pytest.approx(light_value(1.0), rel=1e-9)  # only the east light in front
    assert r[12] == pytest.approx(light_value(1.0), rel=1e-9)  # only the west one behind


def in_base(m, i=0):
    m.sensors.begin_tick()
    return bool(m.sensors.in_base(np.array([i]))[0])


def test_ground_in_base_needs_all_four_points_on_black(scene):
    reach = math.hypot(0.063, 0.0116)
    inside = 0.65 - reach - 1e-4
    assert in_base(scene([(inside, 0.0, 0.3, "resting")]))
    # half on the edge: heading radial, front points at 0.65 - 0.06 + 0.063 > 0.65
    assert not in_base(scene([(0.59, 0.0, 0.0, "resting")]))
    assert not in_base(scene([(0.65, 0.0, 0.0, "resting")]))
    m = scene([(0.59, 0.0, math.pi / 2, "resting")])  # tangential: all points within 0.65
    m.sensors.begin_tick()
    g = m.sensors.ground(np.array([0]))[0]
    assert g.tolist() == [0.0, 0.0, 0.0, 0.0]


def test_a_polygon_base_is_read_with_shapely_on_both_roads(scene):
    # A square base: its readings come from shapely in Python, for the Python reader
    # and, before each tick, for the compiled rule that takes returning robots home.
    square = {"vertices": [[-0.4, -0.4], [0.4, -0.4], [0.4, 0.4], [-0.4, 0.4]]}
    robots = [(0.0, 0.0, 0.0, "returning"), (0.4, 0.0, 0.0, "returning"),
              (0.0, 0.39, 0.0, "resting")]  # fmt: skip
    m = scene(robots, base=square)
    m.sensors.begin_tick()
    g = m.sensors.ground(np.arange(3))
    assert g[0].tolist() == [0.0, 0.0, 0.0, 0.0]
    assert g[1].tolist() == [1.0, 1.0, 0.0, 0.0]  # the front points are past the edge
    assert g[2].tolist() == [1.0, 0.0, 1.0, 0.0]  # the left points are past the edge
    assert m.sensors.in_base(np.arange(3)).tolist() == [True, False, False]
    m = scene(robots, base=square)  # nothing read before its first tick
    m.step()
    assert [m.machine.names[s] for s in m.state[:2]] == ["resting", "returning"]


def test_a_new_state_is_heard_two_ticks_after_the_transition_tick(scene):
    # A explores next to a landmark (joins at tick 1); B waits for one neighbour (N = 2).
    # As in the study's code, A sets its data in its waiting function, which first runs
    # at tick 2; B hears them at tick 3.
    ctl = ControllerParams(cluster_size=2, join="always", p_return=0.0, kappa=1e9)
    m = scene(
        [(0.0, 1.25, 0.0, "exploring"), (0.3, 1.1, 0.0, "waiting")],
        landmarks=[(0.0, 1.5)],
        controller=ctl,
    )
    seen = []
    for _ in range(3):
        m.step()
        seen.append([m.machine.names[s] for s in m.state])
    # A hears B (placed waiting, sending since) at tick 2; B hears A at tick 3
    assert seen == [["waiting", "waiting"], ["reconnaissance", "waiting"],
                    ["reconnaissance", "reconnaissance"]]  # fmt: skip


def test_range_tests_are_strict(scene):
    # the study's `range < limit`: a neighbour exactly 0.65 m away is not counted, a
    # landmark exactly 0.30 m away is not joined
    ctl = ControllerParams(cluster_size=2, p_return=0.0, kappa=1e9)
    for x, complete in ((0.65, False), (0.6499, True)):
        m = scene([(0.0, 0.0, 0.0, "waiting"), (x, 0.0, 0.0, "waiting")], controller=ctl)
        m.step()
        assert (m.state[0] == m.machine.code["reconnaissance"]) == complete, x
    for x, joined in ((0.30, False), (0.2999, True)):
        m = scene([(0.0, 0.0, math.pi, "exploring")], landmarks=[(x, 0.0)], controller=ctl)
        m.step()
        assert (m.state[0] == m.machine.code["waiting"]) == joined, x


def neighbour_count(m, i=0):
    m.sensors.begin_tick()
    return int(m.sensors.rab(np.array([i]), NEIGHBOUR_SIGNAL).count()[0])


def test_rab_is_blocked_by_a_box_between_the_centres(scene):
    open_ = scene([(-0.3, 0.0, 0.0, "exploring"), (0.3, 0.0, 0.0, "waiting")])
    assert neighbour_count(open_) == 1
    box = {"centre": [0.0, 0.0], "size": [0.2, 0.2]}
    blocked = scene([(-0.3, 0.0, 0.0, "exploring"), (0.3, 0.0, 0.0, "waiting")], obstacles=[box])
    assert neighbour_count(blocked) == 0


def test_rab_is_blocked_by_a_robot_or_a_landmark_in_between(scene):
    m = scene(
        [(-0.3, 0.0, 0.0, "exploring"), (0.3, 0.0, 0.0, "waiting"), (0.0, 0.0, 0.0, "resting")]
    )
    assert neighbour_count(m) == 0
    m = scene([(-0.3, 0.0, 0.0, "exploring"), (0.3, 0.0, 0.0, "waiting")], landmarks=[(0.0, 0.0)])
    assert neighbour_count(m) == 0


def test_rab_range_and_bearing_in_the_receivers_frame(scene):
    m = scene([(0.0, 0.0, math.pi / 2, "exploring"), (1.0, 0.0, 0.0, "waiting")])
    m.sensors.begin_tick()
    links = m.sensors.rab(np.array([0]), NEIGHBOUR_SIGNAL)
    assert links.range.tolist() == pytest.approx([1.0])
    assert links.bearing.tolist() == pytest.approx([-math.pi / 2])  # to the right


def test_rab_does_not_reach_beyond_three_metres(scene):
    m = scene([(-1.6, 0.0, 0.0, "exploring"), (1.6, 0.0, 0.0, "waiting")])
    assert neighbour_count(m) == 0


def test_rab_summaries_agree_with_the_full_link_list(scene):
    robots = [
        (-0.3, 0.0, 0.0, "exploring"),
        (0.3, 0.0, 0.0, "waiting"),
        (0.0, 0.45, 0.0, "waiting"),
        (0.0, -0.2, 0.0, "reconnaissance"),
        (0.6, 0.5, 0.0, "exploring"),
    ]
    m = scene(robots)
    m.sensors.begin_tick()
    idx = np.arange(5)
    for rng in (0.3, 0.65, None):
        links = m.sensors.rab(idx, NEIGHBOUR_SIGNAL, rng)
        assert m.sensors.rab_count(idx, NEIGHBOUR_SIGNAL, rng).tolist() == links.count().tolist()
        np.testing.assert_allclose(
            m.sensors.rab_nearest(idx, NEIGHBOUR_SIGNAL, rng), links.nearest_range()
        )
