"""Running one configuration and recording what came out, seed included.

:class:`RunConfig` is everything that defines a run except the seed;
:func:`run_one` builds the model, runs it to the horizon and returns a
:class:`RunRecord` — the configuration, the seed, the package version and
every metric — which serialises to a flat dict (one row of a results table)
and to JSON.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from swarm_abm import __version__
from swarm_abm.metrics import goodness_rows, time_in_states, transition_counts
from swarm_abm.model import SwarmModel
from swarm_abm.parameters import PARAMETERS, Parameter


class _RunMethods:
    """What a run configuration does (its fields: :data:`swarm_abm.parameters.PARAMETERS`)."""

    def build(self, seed: int, compiled: bool | None = None) -> SwarmModel:
        """The model of this configuration for one seed (``compiled`` as for SwarmModel)."""
        values = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        params = values.pop("params")
        if params:
            from swarm_abm.composition import load_composition

            params = load_composition(self.controller).controller_params(**dict(params))
        return SwarmModel(**values, params=params or None, rng=seed, compiled=compiled)

    def row(self) -> dict:
        """The configuration as flat columns: one per field, one per set parameter."""
        row = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        row.update(row.pop("params"))
        if row["argos_seed"] is None:  # a column only where a run has one
            del row["argos_seed"]
        if row["noise"] is None:  # a run without noise says so (a value to group by)
            from swarm_abm.noise import NONE

            row["noise"] = NONE
        return row


def config_class(parameters: Mapping[str, Parameter]) -> type:
    """A frozen dataclass with a field per parameter (its default) and ``params``."""
    fields = [(p.name, p.kind if p.default is not None else p.kind | None,
               field(default=p.default)) for p in parameters.values()]  # fmt: skip
    fields.append(("params", tuple[tuple[str, Any], ...], field(default=())))
    cls = dataclasses.make_dataclass("RunConfig", fields, bases=(_RunMethods,), frozen=True)
    cls.__module__ = __name__  # so that a RunConfig pickles (to worker processes)
    return cls


RunConfig = config_class(PARAMETERS)
RunConfig.__doc__ = """One simulated configuration (the seed is separate).

Its fields are the run parameters (:data:`swarm_abm.parameters.PARAMETERS`, each
with its declared default; None: the arena's or controller's value, see
:func:`swarm_abm.parameters.resolve`) and ``params``: state-machine parameters set
for this run, as ``(name, value)`` pairs of
:class:`~swarm_abm.controller.ControllerParams` fields over the controller file's,
e.g. ``(("p_return", 0.002),)``; a results row has a column of each name.
"""


@dataclass
class RunRecord:
    """Everything one run produced, with what is needed to reproduce it.

    A run stopped before its horizon (Ctrl-C) is ``interrupted``: its exploration
    times and goodness are then those of the ``ticks_run`` it ran, i.e. with
    ``T = ticks_run`` (a landmark not explored by then has time ``ticks_run``), not
    of a horizon it never reached.
    """

    config: RunConfig
    seed: int
    version: str
    exploration_times: list[int]
    explored: list[bool]
    goodness: float
    coverage: float
    time_in_states: dict[str, float]
    collisions: int
    distance_m: float
    wall_seconds: float
    landmarks: list[list[float]] = field(default_factory=list)
    boxes_placed: int = 0
    transitions: dict[str, int] = field(default_factory=dict)
    ticks_run: int = 0
    interrupted: bool = False

    def row(self) -> dict:
        """A flat dict: one row of a results table."""
        row = self.config.row()
        row.update(seed=self.seed, version=self.version, goodness=self.goodness,
                   coverage=self.coverage, collisions=self.collisions,
                   distance_m=self.distance_m, wall_seconds=self.wall_seconds,
                   boxes_placed=self.boxes_placed,
                   unexplored=int(len(self.explored) - sum(self.explored)))  # fmt: skip
        row.update({f"t{i + 1}": t for i, t in enumerate(self.exploration_times)})
        row.update({f"share_{name}": share for name, share in self.time_in_states.items()})
        row.update({f"n_{name}": count for name, count in self.transitions.items()})
        return row

    def to_json(self) -> dict:
        """The record as JSON-ready data."""
        return dataclasses.asdict(self)


def record(model: SwarmModel, config: RunConfig, wall_seconds: float) -> RunRecord:
    """The record of a model, finished or stopped early (then ``interrupted``, see RunRecord)."""
    ticks_run = int(model.steps)
    interrupted = ticks_run < model.horizon
    if interrupted:
        times = np.where(model.landmark_explored, model.landmark_time, ticks_run)
        value = goodness_rows(times, ticks_run) if ticks_run > 0 and times.size else 0.0
    else:
        times, value = model.exploration_times, model.goodness
    return RunRecord(
        config=config,
        seed=model.seed,
        version=__version__,
        exploration_times=[int(t) for t in times],
        explored=[bool(e) for e in model.landmark_explored],
        goodness=float(value),
        coverage=float(model.coverage.fraction),
        time_in_states=time_in_states(model.state_ticks, model.machine.names),
        collisions=int(model.collisions.sum()),
        distance_m=float(model.distance.sum()),
        wall_seconds=float(wall_seconds),
        landmarks=np.round(model.layout.landmarks, 6).tolist(),
        boxes_placed=int(model.layout.n_boxes),
        transitions=transition_counts(model.transitions, model.machine.names),
        ticks_run=ticks_run,
        interrupted=interrupted,
    )


def run_one(
    config: RunConfig, seed: int, progress: Callable[[int], None] | None = None
) -> tuple[RunRecord, SwarmModel]:
    """Build and run one configuration; return its record and the finished model."""
    model = config.build(seed)
    start = time.perf_counter()
    model.run(progress)
    return record(model, config, time.perf_counter() - start), model
