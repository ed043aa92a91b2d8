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
    import pandas as pd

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


def goodness_so_far(model: SwarmModel) -> float:
    """Goodness of the run so far: the final goodness once the horizon is reached."""
    return model.goodness


def exploration_times(model: SwarmModel) -> tuple[int, ...]:
    """Tick each landmark was explored, the horizon T for those not (yet) explored."""
    return model._so_far()[0]


def seed(model: SwarmModel) -> int:
    """The seed the run can be repeated with (so mesa.batch_run's rows carry it)."""
    return model.seed


#: The model reporters every run records, every tick.
BUILTIN_REPORTERS = {
    "seed": seed,
    "landmarks_explored": landmarks_explored,
    "goodness": goodness_so_far,
    "exploration_times": exploration_times,
    "coverage": coverage,
}


class SwarmDataCollector(DataCollector):
    """A Mesa DataCollector with fast built-in model reporters and agent data every k ticks.

    The built-in model reporters (:data:`BUILTIN_REPORTERS` and robots per state)
    are recorded every tick by calling each and appending its value to
    ``model_vars`` (what Mesa's own ``collect`` does, without its per-value
    ``deepcopy``: each returns a fresh value). A user's extra model reporters, in
    any form Mesa takes, go through Mesa's ``collect`` every tick; agent
    reporters (built-in and the user's) every ``agent_every`` ticks.
    """

    def __init__(self, builtin, extra, agent_reporters, agent_every: int) -> None:
        clash = sorted(set(builtin) & set(extra))
        if clash:
            raise ValueError(f"model reporter names taken by swarm-abm: {', '.join(clash)}")
        super().__init__(model_reporters={**builtin, **extra}, agent_reporters=agent_reporters)
        self._builtin = builtin
        self._reporters = list(builtin.values())
        self._columns = [self.model_vars[name] for name in builtin]  # the row's order
        self._extra = extra
        self.agent_every = agent_every

    def collect(self, model) -> None:
        """Record model variables; agent variables too on every ``agent_every``-th tick.

        A tick's row is added whole or not at all: Ctrl-C while it is read or added
        (an interrupted run is saved afterwards) would otherwise leave columns of
        different lengths, which no table can hold.
        """
        values = [reporter(model) for reporter in self._reporters]
        columns = self._columns
        rows = len(columns[0])
        try:
            for column, value in zip(columns, values, strict=True):
                column.append(value)
        except BaseException:
            for column in columns:
                del column[rows:]
            raise
        # Mesa >= 3.5 stamps each collection (mesa.batch_run reads the stamps)
        stamps = getattr(self, "_collection_steps", None)
        if stamps is not None:
            stamps.append(getattr(model, "time", model.steps))
        agents_due = bool(self.agent_reporters) and model.steps % self.agent_every == 0
        if not self._extra and not agents_due:
            return
        model_reporters, agent_reporters = self.model_reporters, self.agent_reporters
        self.model_reporters = self._extra
        if not agents_due:
            self.agent_reporters = {}
        stamped = len(stamps) if stamps is not None else 0
        try:
            super().collect(model)
        finally:
            self.model_reporters, self.agent_reporters = model_reporters, agent_reporters
            if stamps is not None:
                del stamps[stamped:]  # Mesa's own stamp of this collection: one is enough


def tick_table(model: SwarmModel) -> pd.DataFrame:
    """The model data of every tick as flat columns of numbers, as ``run --out`` writes it.

    The ``exploration_times`` reporter's tuple becomes one whole-number column per
    landmark, ``t1`` … ``tK``: the names of a results row's times
    (:meth:`swarm_abm.runner.RunRecord.row`), so the last tick's row holds the
    run's times. A CSV then reads back as integers, with no parsing, and a
    Parquet file has the same columns.
    """
    import pandas as pd

    frame = model.datacollector.get_model_vars_dataframe()
    frame.index.name = "tick"
    times = pd.DataFrame(frame["exploration_times"].tolist(), index=frame.index, dtype="int64")
    times.columns = [f"t{i + 1}" for i in range(times.shape[1])]
    at = frame.columns.get_loc("exploration_times")
    return pd.concat([frame.iloc[:, :at], times, frame.iloc[:, at + 1 :]], axis=1)


def make_datacollector(
    model: SwarmModel, model_reporters: dict | None = None, agent_reporters: dict | None = None
) -> SwarmDataCollector:
    """The model's collector: built-ins and ``model_reporters`` every tick, agents every k."""
    builtin = dict(BUILTIN_REPORTERS)
    for code, name in enumerate(model.machine.names):
        builtin[name] = partial(robots_in_state, code=code)
    agents = dict(AGENT_REPORTERS) if model.agent_every or agent_reporters else {}
    agents.update(agent_reporters or {})
    every = model.agent_every or 1
    return SwarmDataCollector(builtin, dict(model_reporters or {}), agents or None, every)
