"""Ballistic walk: straight ahead at cruise speed, a fresh random direction at obstacles."""

from __future__ import annotations

import numpy as np

from swarm_abm.behaviour import Behaviour, Param, RobotView, polar


class Ballistic(Behaviour):
    """The study's exploration walk (SPEC §6).

    Away from obstacles the force is ``speed`` straight ahead. While an
    obstacle is near (a proximity reading above the robot's threshold) it is
    ``speed`` at a fresh uniform angle every tick, which through the wheel
    mapping mostly spins the robot in place until the way is clear.
    """

    kind = "walk"
    name = "ballistic"
    params = {
        "speed": Param(0.10, 0.0, 0.15, "force length, m/s (the cruise speed)", low_open=True),
    }

    def forces(self, view: RobotView) -> np.ndarray:
        """Straight ahead, or a uniformly random direction where an obstacle is near."""
        angle = np.zeros(view.size)
        near = view.near_obstacle
        n_near = int(np.add.reduce(near))
        if n_near:
            angle[near] = view.rng.uniform(-np.pi, np.pi, n_near)
        return polar(self.values["speed"], angle)
