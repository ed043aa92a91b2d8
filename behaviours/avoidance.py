"""Obstacle avoidance fields computed from the proximity ring."""

from __future__ import annotations

import numpy as np

from swarm_abm.behaviour import Behaviour, Param, RobotView


class TangentialAvoidance(Behaviour):
    """Tangential field (SPEC §6): steer around obstacles, not away from them.

    Each proximity reading r_i gives a vector of length r_i at angle
    (sensor angle − π/2); their sum divided by the number of sensors and
    multiplied by ``gain`` is the force.
    """

    kind = "avoidance"
    name = "tangential_avoidance"
    params = {"gain": Param(5.0, 0.0, None, "multiplier of the averaged field")}

    def forces(self, view: RobotView) -> np.ndarray:
        """The tangential field of each robot."""
        a = view.spec.proximity_angles - 0.5 * np.pi
        r = view.proximity
        scale = self.values["gain"] / r.shape[1]
        return scale * np.column_stack([r @ np.cos(a), r @ np.sin(a)])


class WallField(Behaviour):
    """Perpendicular (repulsive) field: push straight away from what the rays see.

    Each reading r_i gives a vector of length r_i pointing opposite to its
    sensor (angle + π); the sum divided by the number of sensors times ``gain``
    is the force. Combine it with the tangential field to keep a margin from
    walls (the study's suggested extension).
    """

    kind = "avoidance"
    name = "wall_field"
    params = {"gain": Param(5.0, 0.0, None, "multiplier of the averaged field")}

    def forces(self, view: RobotView) -> np.ndarray:
        """The repulsive field of each robot."""
        a = view.spec.proximity_angles + np.pi
        r = view.proximity
        scale = self.values["gain"] / r.shape[1]
        return scale * np.column_stack([r @ np.cos(a), r @ np.sin(a)])
