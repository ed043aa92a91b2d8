"""Obstacle avoidance fields computed from the proximity ring."""

from __future__ import annotations

from functools import lru_cache
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from swarm_abm.behaviour import Behaviour, Param, RobotView
from swarm_abm.compiling import njit
from swarm_abm.physics import _polar

if TYPE_CHECKING:
    from swarm_abm.robot import RobotSpec


@lru_cache(maxsize=16)
def basis(spec: RobotSpec, offset: float) -> tuple[np.ndarray, np.ndarray]:
    """Unit vectors at each proximity sensor's angle + offset, divided by the sensor count."""
    a = spec.proximity.angles + offset
    return np.cos(a) / spec.proximity.count, np.sin(a) / spec.proximity.count


def field(view: RobotView, gain: float, offset: float) -> np.ndarray:
    """Sum of the readings as vectors at (sensor angle + offset), / sensors, × gain.

    Computed by :func:`ring_field`, the compiled tick's own code.
    """
    bx, by = basis(view.spec, offset)
    out = np.empty((view.size, 2))
    ring_field(view.proximity, np.arange(view.size), bx, by, gain, out)
    return out


class _RingField(Behaviour):
    """A :func:`field` of the proximity readings, at (sensor angle + ``offset``)."""

    kind = "avoidance"
    params = {"gain": Param(5.0, 0.0, None, "multiplier of the averaged field")}
    #: Angle of each reading's vector from its sensor's (rad).
    offset: ClassVar[float] = 0.0

    def forces(self, view: RobotView) -> np.ndarray:
        """The field of each robot."""
        return field(view, self.values["gain"], self.offset)

    def compiled_form(self) -> tuple[str, tuple[float, ...]]:
        """The compiled tick's kernel: the ring field at sensor angle + offset (swarm_abm.tick)."""
        return "ring_field", (self.values["gain"], self.offset)


class TangentialAvoidance(_RingField):
    """Tangential field (docs/model.md §6): steer around obstacles, not away from them.

    Each proximity reading r_i gives a vector of length r_i at angle
    (sensor angle − π/2); their sum divided by the number of sensors and
    multiplied by ``gain`` is the force.
    """

    name = "tangential_avoidance"
    offset = -0.5 * np.pi


class WallField(_RingField):
    """Perpendicular (repulsive) field: push straight away from what the rays see.

    Each reading r_i gives a vector of length r_i pointing opposite to its
    sensor (angle + π); the sum divided by the number of sensors times ``gain``
    is the force. Combine it with the tangential field to keep a margin from
    walls (the study's suggested extension).
    """

    name = "wall_field"
    offset = np.pi


@njit
def ring_field(readings, rows, bx, by, gain, out):
    """Per row ``rows[q]`` of ``readings``: ``gain × Σ_i r_i (bx_i, by_i)`` (ring order), polar."""
    for q in range(rows.shape[0]):
        x = 0.0
        y = 0.0
        for i in range(bx.shape[0]):
            x += readings[rows[q], i] * bx[i]
            y += readings[rows[q], i] * by[i]
        out[q, 0], out[q, 1] = _polar(gain * x, gain * y)
