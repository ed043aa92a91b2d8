"""Kinematics and contacts: bodies never interpenetrate nor leave the walls (docs/model.md §4)."""

import math

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from swarm_abm.model import SwarmModel

R = 0.085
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
