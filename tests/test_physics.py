"""Kinematics and contacts: bodies never interpenetrate nor leave the walls (docs/model.md §4)."""

import math

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from swarm_abm.model import SwarmModel

R = 0.085037  # a foot-bot (RobotSpec.radius)
TOL = 1e-3


def assert_no_overlap(m: SwarmModel) -> None:
    p = m.positions
    d = np.hypot(*(p[:, None, :] - p[None, :, :]).transpose(2, 0, 1))
    np.fill_diagonal(d, np.inf)
    assert d.min() >= 2 * R - TOL, f"robots overlap by {2 * R - d.min():.4f} m"
    lm = m.layout.landmarks
    dl = np.hypot(*(p[:, None, :] - lm[None, :, :]).transpose(2, 0, 1))
    assert dl.min() >= R + m.layout.landmark_radius - TOL
    if m.layout.obstacles:
        obstacles = shapely.union_all(m.layout.obstacles)
        assert shapely.distance(obstacles, shapely.points(p)).min() >= R - TOL
    half = m.layout.spec.wall_centre[0] - m.layout.spec.wall_thickness / 2
    assert np.abs(p).max() <= half - R + TOL, "a robot is in or beyond a wall"


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 2**31 - 1), robots=st.integers(2, 40), boxes=st.sampled_from([0, 10, 20])
)
def test_no_interpenetration_and_nobody_outside_the_walls_over_long_random_runs(
    seed, robots, boxes
):
    m = SwarmModel(robots=robots, cluster_size=3, boxes=boxes, join="always", rng=seed)
    for _ in range(400):
        m.step()
        assert_no_overlap(m)


def test_dense_swarm_in_a_small_arena_keeps_bodies_apart():
    m = SwarmModel(robots=40, cluster_size=5, boxes=20, rng=3)
    m.t_in_state[:] = 10_000  # everybody leaves the base at once
    for _ in range(600):
        m.step()
        assert_no_overlap(m)


def test_robots_driving_head_on_stop_in_contact(scene):
    m = scene([(-0.3, 0.0, 0.0, "exploring"), (0.3, 0.0, math.pi, "exploring")])
    gap = []
    for _ in range(40):
        m.step()
        gap.append(np.hypot(*(m.positions[0] - m.positions[1])))
    assert min(gap) >= 2 * R - TOL


def test_a_robot_pushing_into_a_wall_slides_but_stays_inside(scene):
    m = scene([(1.6, 0.0, 0.3, "returning")])  # returning: phototaxis pulls it west,
    m.place(np.array([[1.85 - R, 0.0]]), np.array([0.0]))  # but start it touching the wall
    for _ in range(50):
        m.step()
        assert m.positions[0, 0] <= 1.85 - R + TOL


def test_unicycle_moves_straight_at_cruise_speed_in_free_space(scene):
    m = scene([(-1.0, -1.0, 0.0, "exploring")])
    m.step()  # exploring uses the ballistic walk: 0.10 m/s straight ahead for 0.1 s
    assert m.positions[0].tolist() == pytest.approx([-0.99, -1.0], abs=1e-12)
    assert m.heading[0] == 0.0


def _slide(scene, mu_bodies, mu_walls, neighbour):
    """One tick of a robot driving 30° off the normal into the east wall or into a standing robot.

    Returns the robot's displacement along the surface (y) and how far it got into it (x).
    """
    from swarm_abm import physics

    if neighbour:  # a standing robot straight east of it, touching
        m = scene([(0.0, 0.0, math.radians(30), "exploring"), (2 * R, 0.0, 0.0, "resting")])
    else:  # touching the east wall (inner face at x = 1.85)
        m = scene([(1.85 - R, 0.0, math.radians(30), "exploring")])
    n = m.n_robots
    start = m.positions[0].copy()
    v, omega = np.zeros(n), np.zeros(n)
    v[0] = 0.10
    moving = np.zeros(n, dtype=bool)
    moving[0] = True
    physics.move_and_collide(
        m.bodies, m.heading, v, omega, 0.1, moving, m.radius, physics.CONTACT_SWEEPS,
        physics.CONTACT_TOLERANCE, (mu_bodies, mu_walls),
        np.zeros(n), np.zeros(n, np.int64), m.world.disc_grid.packed, m.world.segs,
    )  # fmt: skip
    return m.positions[0] - start


@pytest.mark.parametrize("neighbour", [False, True], ids=["wall", "standing robot"])
def test_without_friction_a_robot_slides_along_what_it_drives_into(scene, neighbour):
    step = _slide(scene, 0.0, 0.0, neighbour)
    # 1 cm at 30° off the normal: 0.5 cm along a flat surface, nothing into it;
    # around a disc the push out along the new normal adds a little to the slide
    assert 0.005 - 1e-6 <= step[1] <= (0.007 if neighbour else 0.005 + 1e-6)
    assert step[0] == pytest.approx(0.0, abs=2e-4)


def test_wall_friction_takes_back_mu_times_the_push_from_the_slide(scene):
    step = _slide(scene, 0.0, 0.07, neighbour=False)
    # Coulomb: the slide 0.005 m loses 0.07 x the 0.00866 m push
    assert step[1] == pytest.approx(0.005 - 0.07 * 0.01 * math.cos(math.radians(30)), abs=1e-5)
    assert _slide(scene, 0.07, 0.0, neighbour=False)[1] == pytest.approx(0.005, abs=1e-9)


@pytest.mark.parametrize("neighbour", [False, True], ids=["wall", "standing robot"])
def test_a_robot_sticks_when_friction_exceeds_the_tangent_of_its_angle(scene, neighbour):
    # tan 30° = 0.58 < 1: the slide is shorter than mu x push, so all of it is taken back
    step = _slide(scene, 1.0, 1.0, neighbour)
    assert abs(step[1]) < 2e-4
    assert step[0] == pytest.approx(0.0, abs=1e-4)


def test_friction_keeps_bodies_apart_in_a_dense_swarm():
    from swarm_abm.robot import RobotSpec

    runs = []
    for spec in (RobotSpec(friction_bodies=0.49, friction_walls=0.07), RobotSpec()):
        m = SwarmModel(robots=40, cluster_size=5, boxes=20, rng=3, robot=spec)
        m.t_in_state[:] = 10_000  # everybody leaves the base at once
        for _ in range(600):
            m.step()
            assert_no_overlap(m)
        runs.append(m)
    rubbing, sliding = runs
    # friction changes the run, yet the swarm keeps moving: contacts slow robots, and
    # never leave them stuck where the overlap fallback would send them back
    assert rubbing.positions.tolist() != sliding.positions.tolist()
    assert rubbing.distance.sum() > 0.8 * sliding.distance.sum()
