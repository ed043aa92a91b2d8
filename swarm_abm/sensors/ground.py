"""The ground sensors (docs/model.md §4): the floor's grey level under the body."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from swarm_abm.compiling import njit
from swarm_abm.noise import GROUND, perturb
from swarm_abm.sensors.readings import unread


@dataclass(frozen=True)
class Ground:
    """The ground sensors' numbers (docs/model.md §4), a foot-bot's by default.

    Attributes:
        points: the sensors' positions in the robot frame (m).
        threshold: the robot is in the base when every reading is <= this.

    """

    points: tuple[tuple[float, float], ...] = (
        (0.063, 0.0116),
        (0.063, -0.0116),
        (-0.063, 0.0116),
        (-0.063, -0.0116),
    )
    threshold: float = 0.5

    def parameters(self, base_ellipse: tuple[float, float, float, float] | None, n: int) -> tuple:
        """The sensors as :func:`readings` and :func:`in_base` take them.

        ``(offsets, cx, cy, a, b, threshold, ellipse, readings, read)``: the base's
        ellipse when it is one (``ellipse``), and the ``n`` robots' readings of this
        tick with which of them are read.
        """
        cx, cy, a, b = base_ellipse or (0.0, 0.0, 1.0, 1.0)
        return (np.asarray(self.points, np.float64), float(cx), float(cy), float(a), float(b),
                float(self.threshold), base_ellipse is not None,
                np.zeros((n, len(self.points))), np.zeros(n, np.bool_))  # fmt: skip


@njit
def readings(idx, body, world, sensor, noise):
    """The ground readings of robots ``idx`` not read yet this tick, with their ``noise``.

    Over an elliptic (or round) base, a black floor on white, they are computed here.
    Over another base they are computed in Python with shapely
    (:meth:`swarm_abm.sensors.Sensors.ground`) before they are read.
    """
    pos, heading, _ = body
    offsets, cx, cy, a, b, _, ellipse, values, read = sensor
    if not ellipse:
        return
    robots = unread(idx, read)
    for i in robots:
        values[i, :] = 1.0
        c = math.cos(heading[i])
        s = math.sin(heading[i])
        for p in range(offsets.shape[0]):
            x = pos[i, 0] + c * offsets[p, 0] - s * offsets[p, 1] - cx
            y = pos[i, 1] + s * offsets[p, 0] + c * offsets[p, 1] - cy
            if (x / a) ** 2 + (y / b) ** 2 <= 1.0:
                values[i, p] = 0.0
    perturb(values, robots, noise, GROUND)  # ARGoS's noise_level, when set (docs/model.md §4)


@njit
def in_base(idx, body, world, sensor, noise):
    """Whether each robot of ``idx`` is in the base: all its ground readings <= the threshold."""
    readings(idx, body, world, sensor, noise)
    threshold, values = sensor[5], sensor[7]
    out = np.zeros(idx.shape[0], np.bool_)
    for q in range(idx.shape[0]):
        out[q] = True
        for p in range(values.shape[1]):
            if not values[idx[q], p] <= threshold:
                out[q] = False
    return out
