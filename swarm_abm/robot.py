"""The foot-bot-like robot: body, drive, its sensors' numbers and the wheel mapping.

All numbers are docs/model.md §4 defaults and can be changed per model by passing a
different :class:`RobotSpec`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from swarm_abm import physics
from swarm_abm.noise import no_noise
from swarm_abm.sensors.ground import Ground
from swarm_abm.sensors.light import Light
from swarm_abm.sensors.proximity import Proximity
from swarm_abm.sensors.rab import RangeAndBearing


@dataclass(frozen=True)
class RobotSpec:
    """A robot's constants (SI units): its body and drive, and each sensor's numbers.

    Each sensor's numbers are that sensor's own (its module in
    :mod:`swarm_abm.sensors`): ``RobotSpec(proximity=Proximity(range=0.15))``.

    Attributes:
        radius: body radius (m); a foot-bot's in ARGoS.
        height: body height, used for light occlusion (m); a foot-bot's in ARGoS.
        wheel_separation: distance L between the wheels (m).
        max_wheel_speed: wheel speed limit, both directions (m/s).
        cruise_speed: straight-line exploration speed (m/s).
        friction_bodies: Coulomb friction of a contact with another robot or a
            landmark (dimensionless; 0 slides freely).
        friction_walls: Coulomb friction of a contact with a wall or a box.
        proximity: the proximity ring (:class:`~swarm_abm.sensors.proximity.Proximity`).
        light: the light sensors (:class:`~swarm_abm.sensors.light.Light`).
        ground: the ground sensors (:class:`~swarm_abm.sensors.ground.Ground`).
        rab: range and bearing (:class:`~swarm_abm.sensors.rab.RangeAndBearing`).

    """

    radius: float = 0.085037
    height: float = 0.1469
    wheel_separation: float = 0.14
    max_wheel_speed: float = 0.15
    cruise_speed: float = 0.10
    friction_bodies: float = 0.0
    friction_walls: float = 0.0
    proximity: Proximity = Proximity()
    light: Light = Light()
    ground: Ground = Ground()
    rab: RangeAndBearing = RangeAndBearing()

    @property
    def friction(self) -> tuple[float, float]:
        """``(friction_bodies, friction_walls)``, as the contact kernel takes them."""
        return (float(self.friction_bodies), float(self.friction_walls))


def _floats(a) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64)


def wheel_speeds(
    length: np.ndarray, angle: np.ndarray, spec: RobotSpec
) -> tuple[np.ndarray, np.ndarray]:
    """Map force vectors to wheel speeds ``(v_left, v_right)`` (m/s), clamped to the wheel limit.

    ``v_l = ℓ − (L/2)·θ`` and ``v_r = ℓ + (L/2)·θ`` (docs/model.md §6) with ℓ the
    vector ``length`` as a speed (m/s) and θ its ``angle`` in the robot frame (rad),
    used as given (so an angle of 3π/2 turns left, clamped by the wheel limit, not right).
    """
    angle = _floats(angle)
    length = np.broadcast_to(_floats(length), angle.shape).copy()
    return physics.wheel_speeds(length, angle, 0.5 * spec.wheel_separation, spec.max_wheel_speed)


def unicycle(
    v_left: np.ndarray, v_right: np.ndarray, spec: RobotSpec
) -> tuple[np.ndarray, np.ndarray]:
    """Differential drive to unicycle: ``v = (v_r + v_l)/2``, ``ω = (v_r − v_l)/L``."""
    return physics.unicycle(_floats(v_left), _floats(v_right), spec.wheel_separation)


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
        _floats(force), idx, v, omega, spec.wheel_separation, spec.max_wheel_speed, no_noise()
    )
