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
