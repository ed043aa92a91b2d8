"""Ballistic walks: straight ahead at cruise speed, a fresh random turn at obstacles."""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from swarm_abm.behaviour import Behaviour, Param, RobotView
from swarm_abm.compiling import njit


class Ballistic(Behaviour):
    """The study's exploration walk, as its controller code does it (docs/model.md §6).

    Away from obstacles the force is ``speed`` straight ahead. While an
    obstacle is near (a proximity reading above the robot's threshold) it is
    ``speed`` at a fresh random angle every tick: a whole number of degrees
    drawn uniformly from 0 … 360, fed to the wheel mapping as it is. The angle is
    never negative, so the robot always turns counter-clockwise; above about
    3.6 rad both wheels clamp and it spins in place at full speed, and near 0
    it keeps pushing ahead, until the way is clear. :class:`BallisticUniform`
    draws the angle in [−π, π) instead.
    """

    kind = "walk"
    name = "ballistic"
    params = {
        "speed": Param(0.10, 0.0, 0.15, "force length, m/s (the cruise speed)", low_open=True),
    }

    #: At an obstacle: a whole number of degrees in 0 … 360, else an angle in [−π, π).
    whole_degrees: ClassVar[bool] = True

    def forces(self, view: RobotView) -> np.ndarray:
        """Straight ahead, or a random turn where an obstacle is near."""
        out = np.empty((view.size, 2))
        degrees = float(self.whole_degrees)
        ballistic_forces(view.rng, view.near_obstacle, self.values["speed"], degrees, out)
        return out

    def compiled_form(self) -> tuple[str, tuple[float, ...]]:
        """The compiled tick's kernel of this walk (swarm_abm.tick)."""
        return "ballistic", (self.values["speed"], float(self.whole_degrees))


class BallisticUniform(Ballistic):
    """Ballistic walk turning either way: at obstacles a fresh angle uniform in [−π, π).

    The plain reading of "pick a new direction uniformly at random": it turns
    left or right with equal chance, and by less than the study's walk does.
    """

    name = "ballistic_uniform"
    whole_degrees = False


@njit
def ballistic_forces(rng, near, speed, whole_degrees, out):
    """``speed`` straight ahead; where ``near``, at a fresh random angle (one draw per robot)."""
    m = 0
    for q in range(near.shape[0]):
        if near[q]:
            m += 1
    angles = np.zeros(near.shape[0])
    if m:
        if whole_degrees:
            turn = np.radians(rng.integers(0, 361, m).astype(np.float64))
        else:
            turn = rng.uniform(-np.pi, np.pi, m)
        m = 0
        for q in range(near.shape[0]):
            if near[q]:
                angles[q] = turn[m]
                m += 1
    for q in range(near.shape[0]):
        out[q, 0] = speed
        out[q, 1] = angles[q]
