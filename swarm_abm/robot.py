"""The foot-bot-like robot: body, drive, sensor constants and the wheel mapping.

All numbers are docs/model.md §4 defaults and can be changed per model by passing a
different :class:`RobotSpec`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from swarm_abm import physics
from swarm_abm.noise import no_noise


@dataclass(frozen=True)
class RobotSpec:
    """Physical and sensor constants of a robot (SI units).

    Attributes:
        radius: body radius (m); a foot-bot's in ARGoS.
        height: body height, used for light occlusion (m); a foot-bot's in ARGoS.
        wheel_separation: distance L between the wheels (m).
        max_wheel_speed: wheel speed limit, both directions (m/s).
        cruise_speed: straight-line exploration speed (m/s).
        proximity_rays: number of proximity rays, evenly spaced.
        proximity_first_angle: angle of the first ray from the heading (rad).
        proximity_range: how far a ray reaches beyond the body surface (m).
        proximity_saturation: below this surface distance the reading is 1 (m).
        proximity_numerator: reading = numerator / (d + offset) beyond saturation.
        proximity_offset: see ``proximity_numerator`` (m).
        near_obstacle: a robot is near an obstacle when a reading exceeds this.
        light_sensors: number of light sensors on the ring.
        light_ring_height: height above the floor the light rays start from (m); 0, the
            robot's origin on the floor, as ARGoS's foot-bot light sensor casts them.
        light_max_distance: beyond this (3-D distance / intensity) a light reads 0 (m).
        light_decay: on-axis reading is exp(-decay * distance).
        ground_points: the ground sensors' positions in the robot frame (m).
        ground_threshold: the robot is in the base when every ground reading is <= this.
        rab_range: range-and-bearing communication range, centre to centre (m).
        friction_bodies: Coulomb friction of a contact with another robot or a
            landmark (dimensionless; 0 slides freely).
        friction_walls: Coulomb friction of a contact with a wall or a box.

    """

    radius: float = 0.085037
    height: float = 0.1469
    wheel_separation: float = 0.14
    max_wheel_speed: float = 0.15
    cruise_speed: float = 0.10
    proximity_rays: int = 24
    proximity_first_angle: float = math.radians(7.5)
    proximity_range: float = 0.10
    proximity_saturation: float = 0.0099
    proximity_numerator: float = 0.0100527
    proximity_offset: float = 0.000163
    near_obstacle: float = 0.8
    light_sensors: int = 24
    light_ring_height: float = 0.0
    light_max_distance: float = 2.5
    light_decay: float = 2.0
    ground_points: tuple[tuple[float, float], ...] = (
        (0.063, 0.0116),
        (0.063, -0.0116),
        (-0.063, 0.0116),
        (-0.063, -0.0116),
    )
    ground_threshold: float = 0.5
    rab_range: float = 3.0
    friction_bodies: float = 0.0
    friction_walls: float = 0.0

    @property
    def friction(self) -> tuple[float, float]:
        """``(friction_bodies, friction_walls)``, as the contact kernel takes them."""
        return (float(self.friction_bodies), float(self.friction_walls))

    @cached_property
    def proximity_angles(self) -> np.ndarray:
        """Ray angles in the robot frame, counter-clockwise from the heading (rad)."""
        return ring_angles(self.proximity_rays, self.proximity_first_angle)

    @cached_property
    def light_angles(self) -> np.ndarray:
        """Light sensor angles in the robot frame (rad), on the proximity ring."""
        return ring_angles(self.light_sensors, self.proximity_first_angle)


def ring_angles(count: int, first: float) -> np.ndarray:
    """``count`` angles evenly spaced around the body, the first at ``first``, in [-π, π)."""
    a = first + 2.0 * np.pi * np.arange(count) / count
    return np.remainder(a + np.pi, 2.0 * np.pi) - np.pi


def wheel_speeds(
    length: np.ndarray, angle: np.ndarray, spec: RobotSpec
) -> tuple[np.ndarray, np.ndarray]:
    """Map force vectors to wheel speeds (docs/model.md §6), clamped to the wheel limit.

    ``v_l = ℓ − (L/2)·θ`` and ``v_r = ℓ + (L/2)·θ`` with ℓ the vector length as
    a speed (m/s) and θ its angle in the robot frame, used as given (so an angle
    of 3π/2 turns left, clamped by the wheel limit, not right).

    Args:
        length: vector lengths (m/s).
        angle: vector angles (rad).
        spec: the robot (wheel separation and limit).

    Returns:
        ``(v_left, v_right)`` in m/s.
    """
    length = np.ascontiguousarray(length, dtype=np.float64)
    angle = np.ascontiguousarray(angle, dtype=np.float64)
    return physics.wheel_speeds(
        np.broadcast_to(length, angle.shape).copy(),
        angle,
        0.5 * spec.wheel_separation,
        spec.max_wheel_speed,
    )


def unicycle(
    v_left: np.ndarray, v_right: np.ndarray, spec: RobotSpec
) -> tuple[np.ndarray, np.ndarray]:
    """Differential drive to unicycle: ``v = (v_r + v_l)/2``, ``ω = (v_r − v_l)/L``."""
    return physics.unicycle(
        np.ascontiguousarray(v_left, dtype=np.float64),
        np.ascontiguousarray(v_right, dtype=np.float64),
        spec.wheel_separation,
    )


def forces_to_motion(force: np.ndarray, spec: RobotSpec) -> tuple[np.ndarray, np.ndarray]:
    """Forces ``(k, 2)`` of ``(length m/s, angle rad)`` to linear and angular speed."""
    k = force.shape[0]
    v, omega = np.empty(k), np.empty(k)
    drive(force, np.arange(k), v, omega, spec)
    return v, omega


def drive(
    force: np.ndarray, idx: np.ndarray, v: np.ndarray, omega: np.ndarray, spec: RobotSpec
) -> None:
    """Forces ``(k, 2)`` ``(length, angle)`` of robots ``idx`` to ``v[idx]``, ``omega[idx]``."""
    physics.drive(
        np.ascontiguousarray(force, dtype=np.float64),
        idx,
        v,
        omega,
        spec.wheel_separation,
        spec.max_wheel_speed,
        no_noise(),
    )
