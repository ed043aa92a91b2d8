"""The ground sensors (docs/model.md §4): the floor's grey level under the body."""

from __future__ import annotations

import math

from swarm_abm.compiling import njit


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
