"""The ground sensors (docs/model.md §4): the floor's grey level under the body."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from swarm_abm.compiling import njit
from swarm_abm.noise import GROUND, perturb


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
        """The sensors as :func:`in_base` takes them.

        ``(offsets, cx, cy, a, b, threshold, ellipse, home)``: the base's ellipse when it
        is one, and ``home`` for the ``n`` robots over another base.
        """
        cx, cy, a, b = base_ellipse or (0.0, 0.0, 1.0, 1.0)
        return (np.asarray(self.points, np.float64), float(cx), float(cy), float(a), float(b),
                float(self.threshold), base_ellipse is not None, np.zeros(n, np.bool_))  # fmt: skip


@njit
def ground_ellipse(robots, pos, heading, offsets, cx, cy, a, b, out):
    """Ground readings over a black elliptic (or round) base on a white floor, into ``out``."""
    k = robots.shape[0]
    m = offsets.shape[0]
    for q in range(k):
        i = robots[q]
        out[i, :] = 1.0
        c = math.cos(heading[i])
        s = math.sin(heading[i])
        for p in range(m):
            x = pos[i, 0] + c * offsets[p, 0] - s * offsets[p, 1] - cx
            y = pos[i, 1] + s * offsets[p, 0] + c * offsets[p, 1] - cy
            if (x / a) ** 2 + (y / b) ** 2 <= 1.0:
                out[i, p] = 0.0


@njit
def in_base(idx, body, ground, noise):
    """Whether each robot of ``idx`` is in the base: all its ground readings <= the threshold.

    ``ground`` is ``(offsets, cx, cy, a, b, threshold, ellipse, home)``: the readings
    over an elliptic base are computed here (with their ``noise``); over another base
    ``home`` holds the answer per robot, computed by
    :meth:`swarm_abm.sensors.Sensors.in_base`.
    """
    pos, heading, _ = body
    offsets, cx, cy, a, b, threshold, ellipse, home = ground
    out = np.zeros(idx.shape[0], np.bool_)
    if not ellipse:
        for q in range(idx.shape[0]):
            out[q] = home[idx[q]]
        return out
    readings = np.empty((pos.shape[0], offsets.shape[0]))
    ground_ellipse(idx, pos, heading, offsets, cx, cy, a, b, readings)
    perturb(readings, idx, noise, GROUND)  # ARGoS's noise_level, when set (docs/model.md §4)
    for q in range(idx.shape[0]):
        out[q] = True
        for p in range(offsets.shape[0]):
            if not readings[idx[q], p] <= threshold:
                out[q] = False
    return out
