import math

import numpy as np
import pytest

from swarm_abm.robot import RobotSpec, forces_to_motion, unicycle, wheel_speeds

SPEC = RobotSpec()


def test_straight_force_drives_both_wheels_at_its_length():
    vl, vr = wheel_speeds(np.array([0.10]), np.array([0.0]), SPEC)
    assert vl[0] == pytest.approx(0.10) and vr[0] == pytest.approx(0.10)


def test_wheel_mapping_is_length_minus_and_plus_half_separation_times_angle():
    vl, vr = wheel_speeds(np.array([0.05]), np.array([0.5]), SPEC)
    assert vl[0] == pytest.approx(0.05 - 0.07 * 0.5)
    assert vr[0] == pytest.approx(0.05 + 0.07 * 0.5)


def test_wheel_speeds_are_clamped_to_the_wheel_limit():
    vl, vr = wheel_speeds(np.array([0.10]), np.array([math.pi / 2]), SPEC)
    assert vl[0] == pytest.approx(0.10 - 0.07 * math.pi / 2)
    assert vr[0] == pytest.approx(0.15)
    vl, vr = wheel_speeds(np.array([1.0]), np.array([0.0]), SPEC)
    assert vl[0] == vr[0] == pytest.approx(0.15)


def test_wheel_mapping_uses_the_angle_as_given_so_three_half_pi_spins_left():
    # the study's controller fed angles in [0, 2π) to this mapping unnormalised
    vl, vr = wheel_speeds(np.array([0.10]), np.array([1.5 * math.pi]), SPEC)
    assert vl[0] == pytest.approx(-0.15) and vr[0] == pytest.approx(0.15)
    vl, vr = wheel_speeds(np.array([0.10]), np.array([-0.5 * math.pi]), SPEC)
    assert vl[0] > 0 > vr[0]


def test_unicycle_speeds_from_wheels():
    v, w = unicycle(np.array([0.05]), np.array([0.15]), SPEC)
    assert v[0] == pytest.approx(0.10)
    assert w[0] == pytest.approx(0.10 / 0.14)


def test_force_vector_to_motion_turns_towards_its_side():
    v, w = forces_to_motion(np.array([[0.05, math.pi / 2], [0.05, -math.pi / 2]]), SPEC)
    assert w[0] > 0 > w[1]


def test_proximity_ring_starts_at_7_5_degrees_and_has_24_rays_15_degrees_apart():
    a = np.degrees(SPEC.proximity.angles)
    assert len(a) == 24
    assert a[0] == pytest.approx(7.5)
    np.testing.assert_allclose(np.diff(np.unwrap(np.radians(a))), math.radians(15))
