"""Mesa data collection: named, picklable reporters.

Model variables are collected every tick; agent variables (a Python call per
agent) are off by default and, when on, collected every ``agent_every`` ticks.
Every reporter is a module function or a ``functools.partial`` of one, so
collectors pickle and a model can be sent to another process.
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


#: The built-in model variables, in their columns' order; a column per state of
#: ``model.machine.names`` (the robots in it) follows them.
MODEL_VARIABLES = ("seed", "landmarks_explored", "goodness", "exploration_times", "coverage")


def model_row(model: SwarmModel) -> list:
    """The built-in model variables of the model as it is, in their columns' order.

    ``seed``: the seed the run can be repeated with (so mesa.batch_run's rows carry
    it); ``landmarks_explored``: landmarks explored so far, E(t); ``goodness``: the
    goodness of the run so far, the final one once the horizon is reached;
    ``exploration_times``: the tick each landmark was explored, the horizon T for
    those not (yet) explored; ``coverage``: the fraction of the free floor visited
    by some robot so far; then the number of robots in each state.
    """
    explored, times, goodness = model._so_far()
    return [model.seed, explored, goodness, times, model.coverage.fraction, *model.counts]


def model_variable(model: SwarmModel, column: int):
    """Built-in variable ``column`` of :func:`model_row` (its reporter, in Mesa's form)."""
    return model_row(model)[column]


class SwarmDataCollector(DataCollector):
    """A Mesa DataCollector with fast built-in model reporters and agent data every k ticks.

    The built-in model variables (``builtin``, a reporter per column of
    :func:`model_row`) are appended every tick from one call of :func:`model_row`
    (Mesa's own ``collect`` without its per-value ``deepcopy``: each is a fresh
    value). A user's ``extra`` model reporters, in any form Mesa takes, go through
    Mesa's ``collect`` every tick; agent reporters every ``agent_every`` ticks.
    """

    def __init__(self, builtin, extra, agent_reporters, agent_every: int) -> None:
        clash = sorted(set(builtin) & set(extra))
        if clash:
            raise ValueError(f"model reporter names taken by swarm-abm: {', '.join(clash)}")
        super().__init__(model_reporters={**builtin, **extra}, agent_reporters=agent_reporters)
        self._builtin = builtin
        self._columns = [self.model_vars[name] for name in builtin]  # the row's order
        self._extra = extra
        self.agent_every = agent_every

    def collect(self, model) -> None:
        """Record model variables; agent variables too on every ``agent_every``-th tick.

        A tick's row is added whole or not at all: Ctrl-C while it is read or added
        (an interrupted run is saved afterwards) would otherwise leave columns of
        different lengths, which no table can hold.
        """
        values = model_row(model)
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
        self.agent_reporters = agent_reporters if agents_due else {}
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
    names = (*MODEL_VARIABLES, *model.machine.names)
    builtin = {name: partial(model_variable, column=i) for i, name in enumerate(names)}
    agents = dict(AGENT_REPORTERS) if model.agent_every or agent_reporters else {}
    agents.update(agent_reporters or {})
    every = model.agent_every or 1
    return SwarmDataCollector(builtin, dict(model_reporters or {}), agents or None, every)
