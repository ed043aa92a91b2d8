"""A sensor's readings of one tick: computed on first request, for the robots that read it."""

from __future__ import annotations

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


def ring_angles(count: int, first: float) -> np.ndarray:
    """``count`` angles evenly spaced around the body, the first at ``first``, in [-π, π)."""
    a = first + 2.0 * np.pi * np.arange(count) / count
    return np.remainder(a + np.pi, 2.0 * np.pi) - np.pi
