"""Example swarm-abm plugin: one vectorised walk and one per-robot function walk."""

from __future__ import annotations

import math

import numpy as np

from swarm_abm.behaviour import Behaviour, Param, RobotView, polar
from swarm_abm.registry import function_behaviour


class Spiral(Behaviour):
    """Outward spiral: the turn eases off as time in the state grows; random turn at obstacles."""

    name = "spiral"
    kind = "walk"
    params = {
        "speed": Param(0.10, 0.0, 0.15, "forward speed, m/s", low_open=True),
        "tightness": Param(1.5, 0.0, None, "initial turn (rad of force angle)"),
        "growth": Param(0.01, 0.0, None, "how fast the spiral opens, per tick", low_open=True),
    }

    def forces(self, view: RobotView) -> np.ndarray:
        """Forward with a turn that decays with the ticks spent in the state."""
        v = self.values
        angle = v["tightness"] / (1.0 + v["growth"] * view.t)
        near = view.near_obstacle
        if near.any():
            angle = np.where(near, 0.0, angle)
            angle[near] = view.rng.uniform(-math.pi, math.pi, int(near.sum()))
        return polar(v["speed"], angle)


def zigzag(robot, rng, memory, period, speed):
    """Zig-zag: alternate left and right every `period` ticks (a per-robot function)."""
    side = memory.setdefault("side", 1.0 if rng.random() < 0.5 else -1.0)
    memory["ticks"] = memory.get("ticks", 0) + 1
    if memory["ticks"] % int(period) == 0:
        memory["side"] = side = -side
    if robot.near_obstacle:
        return speed, rng.uniform(-math.pi, math.pi)
    return speed, 0.4 * side


Zigzag = function_behaviour(
    zigzag,
    name="zigzag",
    kind="walk",
    params={
        "period": Param(30, 1, None, "ticks per leg"),
        "speed": Param(0.10, 0.0, 0.15, "forward speed, m/s", low_open=True),
    },
)
