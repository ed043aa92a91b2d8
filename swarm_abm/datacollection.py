"""Mesa data collection: named, picklable reporters.

Model-level data is collected every tick: landmarks explored, the number of
robots in each state, and arena coverage. Agent-level data (state, x, y,
heading) is costly (a Python call per agent), so it is off by default and,
when on, collected every ``agent_every`` ticks. Every reporter is a module
function or a ``functools.partial`` of one, so collectors pickle and a model
can be sent to another process.
"""

from __future__ import annotations

from functools import partial
from operator import attrgetter
from typing import TYPE_CHECKING

from mesa import DataCollector

if TYPE_CHECKING:
    from swarm_abm.model import SwarmModel

#: Agent-level variables; ``attrgetter`` objects pickle, unlike Mesa's wrappers of strings.
AGENT_REPORTERS = {name: attrgetter(name) for name in ("kind", "state", "x", "y", "heading")}


def landmarks_explored(model: SwarmModel) -> int:
    """Landmarks explored so far: E(t)."""
    return model.n_explored


def coverage(model: SwarmModel) -> float:
    """Fraction of the free floor visited by some robot so far."""
    return model.coverage.fraction


def robots_in_state(model: SwarmModel, code: int) -> int:
    """Number of robots in the state with index ``code`` (see ``model.machine.names``)."""
    return model.counts[code]


class SwarmDataCollector(DataCollector):
    """A DataCollector that records agent variables only every ``agent_every`` ticks.

    Model variables are recorded every tick by calling each reporter and
    appending its value to ``model_vars`` (what Mesa's own ``collect`` does,
    without its per-value ``deepcopy``: every reporter here returns a fresh
    number). Agent variables go through Mesa's ``collect`` unchanged.
    """

    def __init__(self, model_reporters, agent_reporters, agent_every: int) -> None:
        super().__init__(model_reporters=model_reporters, agent_reporters=agent_reporters)
        self.agent_every = agent_every

    def collect(self, model) -> None:
        """Record model variables; agent variables too on every ``agent_every``-th tick."""
        for name, reporter in self.model_reporters.items():
            self.model_vars[name].append(reporter(model))
        if self.agent_reporters and model.steps % self.agent_every == 0:
            model_reporters, self.model_reporters = self.model_reporters, {}
            try:
                super().collect(model)
            finally:
                self.model_reporters = model_reporters


def make_datacollector(model: SwarmModel) -> SwarmDataCollector:
    """The model's collector: every tick for the model, every k ticks for agents."""
    reporters = {"landmarks_explored": landmarks_explored, "coverage": coverage}
    for code, name in enumerate(model.machine.names):
        reporters[name] = partial(robots_in_state, code=code)
    agents = AGENT_REPORTERS if model.agent_every else None
    return SwarmDataCollector(reporters, agents, model.agent_every)
