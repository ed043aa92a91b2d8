"""A sensor's readings of one tick: computed on first request, for the robots that read it."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from swarm_abm.compiling import njit


@njit
def unread(idx, valid):
    """The robots of ``idx`` not yet read this tick (``valid[i]`` False), marked read."""
    count = 0
    for i in idx:
        if not valid[i]:
            count += 1
    missing = np.empty(count, np.int64)
    count = 0
    for i in idx:
        if not valid[i]:
            missing[count] = i
            valid[i] = True
            count += 1
    return missing


@dataclass(frozen=True)
class Ring:
    """Sensors evenly spaced around the body (a foot-bot's 24, the first at 7.5°).

    Attributes:
        count: how many (rays, light sensors).
        first_angle: angle of the first from the heading (rad).

    """

    count: int = 24
    first_angle: float = math.radians(7.5)

    @cached_property
    def angles(self) -> np.ndarray:
        """Their angles in the robot frame, counter-clockwise from the heading, in [-π, π)."""
        a = self.first_angle + 2.0 * np.pi * np.arange(self.count) / self.count
        return np.remainder(a + np.pi, 2.0 * np.pi) - np.pi
