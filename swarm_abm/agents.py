"""Mesa agents: robots and landmarks.

The agents are thin: their state lives in the model's arrays (one row per
robot), so that a tick works on all robots at once. An agent is a named handle
onto its row, which is what Mesa's ``DataCollector``, ``AgentSet`` queries and
notebooks use.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from swarm_abm.space import ContinuousSpaceAgent

if TYPE_CHECKING:
    from swarm_abm.model import SwarmModel


class _Body(ContinuousSpaceAgent):
    """A body on the arena floor: a handle onto row ``index`` of its kind's position array."""

    model: SwarmModel

    def __init__(self, model: SwarmModel, space, index: int) -> None:
        super().__init__(space, model)
        self.index = int(index)

    def _positions(self):
        raise NotImplementedError

    @property
    def x(self) -> float:
        """X position (m)."""
        return float(self._positions()[self.index, 0])

    @property
    def y(self) -> float:
        """Y position (m)."""
        return float(self._positions()[self.index, 1])


class Robot(_Body):
    """A foot-bot-like robot; ``index`` is its row in the model's robot arrays."""

    kind = "robot"

    def _positions(self):
        return self.model.positions

    @property
    def state(self) -> str:
        """Name of the robot's current state."""
        return self.model.machine.names[self.model.state[self.index]]

    @property
    def heading(self) -> float:
        """Heading (rad, counter-clockwise from +x)."""
        return float(self.model.heading[self.index])

    @property
    def led(self) -> str:
        """LED colour of the current state (for display)."""
        return self.model.machine.leds[self.model.state[self.index]]


class Landmark(_Body):
    """A landmark: a robot-sized disc that is explored once by a cluster."""

    kind = "landmark"
    heading = float("nan")

    def _positions(self):
        return self.model.layout.landmarks

    @property
    def state(self) -> str:
        """The state in agent-level data: "explored" or "unexplored"."""
        return "explored" if self.explored else "unexplored"

    @property
    def explored(self) -> bool:
        """Whether a cluster has explored this landmark."""
        return bool(self.model.landmark_explored[self.index])

    @property
    def explored_at(self) -> int | None:
        """The tick the landmark became explored, or None."""
        t = self.model.landmark_time[self.index]
        return None if t < 0 else int(t)

    @property
    def led(self) -> str:
        """Red until explored, then green."""
        return "green" if self.explored else "red"
