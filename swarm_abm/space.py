"""The one place that imports Mesa's space classes.

Mesa 3 ships its continuous space under ``mesa.experimental.continuous_space``
(``mesa.space`` goes away in Mesa 4). Everything else in swarm-abm reaches the
space through this module, so a change of Mesa's layout is a change here only.

The space keeps every agent position in one NumPy array. swarm-abm creates
robots first and landmarks after them, reserves room for exactly that many
agents so that the array is never reallocated, and then uses a view of it as
*the* position array of the simulation: the vectorised physics writes straight
into it, so ``agent.position``, ``space.get_agents_in_radius`` and the rest of
Mesa's API always see the current positions at no extra cost.
"""

from __future__ import annotations

from random import Random

import numpy as np
from mesa.experimental.continuous_space import ContinuousSpace, ContinuousSpaceAgent

__all__ = ["ContinuousSpace", "ContinuousSpaceAgent", "make_space", "position_array"]


def make_space(
    bounds: tuple[float, float, float, float], n_agents: int, random: Random
) -> ContinuousSpace:
    """A bounded (non-torus) continuous space sized for exactly ``n_agents``.

    Args:
        bounds: ``(xmin, xmax, ymin, ymax)`` in metres.
        n_agents: how many agents will be placed (robots and landmarks).
        random: the model's seeded ``random.Random``.

    """
    xmin, xmax, ymin, ymax = bounds
    return ContinuousSpace(
        [[xmin, xmax], [ymin, ymax]], torus=False, random=random, n_agents=max(1, n_agents)
    )


def position_array(space: ContinuousSpace) -> np.ndarray:
    """The live ``(n_agents, 2)`` position array of the space (a view, not a copy)."""
    positions = space.agent_positions
    if not positions.flags.c_contiguous:  # pragma: no cover - guards a Mesa change
        raise RuntimeError("Mesa's ContinuousSpace no longer keeps positions contiguous")
    return positions
