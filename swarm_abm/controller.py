"""The study's controller: its parameters, transition rules and state graph (docs/model.md §5).

:func:`study_controller` returns the probabilistic state machine of the study
as a :class:`networkx.DiGraph` (see :mod:`swarm_abm.statemachine` for the
format). Every number is a field of :class:`ControllerParams`, whose defaults
are the study's.
"""

from __future__ import annotations

import math
from typing import Annotated, Any

import networkx as nx
import numpy as np
from pydantic import AfterValidator, Field, ValidationError
from pydantic_core import PydanticCustomError

from swarm_abm import defaults
from swarm_abm.behaviour import MotorSchema, RobotView
from swarm_abm.compiling import njit
from swarm_abm.errors import SwarmConfigError
from swarm_abm.schema import (
    Count,
    Finite,
    Pair,
    Positive,
    Table,
    config_error,
    integer,
    literal,
    number,
)
from swarm_abm.sensors import (
    EXPLORED_NOTIFICATION,
    LANDMARK_SIGNAL,
    NEIGHBOUR_SIGNAL,
)
from swarm_abm.statemachine import Rule, after, chance, when

RESTING = "resting"
EXPLORING = "exploring"
BIASED = "biased_exploration"
WAITING = "waiting"
RECONNAISSANCE = "reconnaissance"
RETURNING = "returning"
STATES = (RESTING, EXPLORING, BIASED, WAITING, RECONNAISSANCE, RETURNING)
#: The states whose robots move; the others stand still and take no motor schema.
MOVING_STATES = (EXPLORING, BIASED, RETURNING)

JOIN_RULES = defaults.JOIN_RULES
P3_RULES = ("constant", "time")


def _interval(value: tuple[float, float]) -> tuple[float, float]:
    if not 0.0 < value[0] <= value[1]:
        raise PydanticCustomError(
            "interval", "expected an interval [low, high] with 0 < low <= high (m)"
        )
    return value


class StateMachineNumbers(Table):
    """The schema of the state machine's numbers (a controller file's ``[parameters]``).

    :class:`ControllerParams` is this schema as the model takes it.

    Attributes:
        cluster_size: expected cluster size N.
        shift: f(t) = tanh((t − shift)/patience) + 1.
        patience: see ``shift``.
        lam: neighbour influence limiter λ.
        kappa: patience enhancer κ.
        p_return: P3, per tick probability that an explorer goes home.
        p_return_rule: "constant" (P3) or "time" (P3 · f(t), growing with exploration time).
        join: "always" (the study's controller code, the default: an explorer that
            hears a landmark within ``landmark_range`` joins at once) or "formula"
            (the paper's equation P2 = f(t)·tanh(n/λ)/(λκ) with each robot's own join
            distance drawn from ``join_distance``; the study's code never used it).
        join_distance: interval each robot's own join distance is drawn from (m),
            under the "formula" join rule.
        landmark_range: range of the landmark signal a robot reacts to (m).
        neighbour_range: range within which neighbour signals are counted (m).
        explored_range: a landmark hearing an explored notification within this
            range becomes explored (m).
        reconnaissance_ticks: t1, ticks spent in reconnaissance.
        biased_ticks: t2, ticks of biased exploration (landmark signals ignored).

    """

    cluster_size: integer(ge=1) = Field(
        defaults.CLUSTER_SIZE, description="expected cluster size N"
    )
    shift: Finite = Field(500.0, description="f(t) = tanh((t - shift)/patience) + 1 (ticks)")
    patience: Positive = Field(200.0, description="see shift (ticks)")
    lam: Positive = Field(5.0, description="neighbour influence limiter lambda")
    kappa: Positive = Field(10.0, description="patience enhancer kappa")
    p_return: number(ge=0.0, le=1.0) = Field(
        0.001, description="P3: per-tick probability that an explorer goes home"
    )
    p_return_rule: literal(P3_RULES) = Field("constant", description="constant: P3; time: P3 f(t)")
    join: literal(JOIN_RULES) = Field(
        defaults.JOIN, description="always: the study's code; formula: the paper's P2"
    )
    join_distance: Annotated[Pair, AfterValidator(_interval)] = Field(
        (0.20, 0.30), description="interval of per-robot join distances under formula (m)"
    )
    landmark_range: Positive = Field(0.30, description="range of the landmark signal (m)")
    neighbour_range: Positive = Field(0.65, description="range neighbours are counted in (m)")
    explored_range: Positive = Field(
        0.30, description="a landmark hearing an explored notification this close is explored"
    )
    reconnaissance_ticks: Count = Field(20, description="t1: ticks in reconnaissance")
    biased_ticks: Count = Field(100, description="t2: ticks of biased exploration")


class ControllerParams(StateMachineNumbers):
    """Every number of the state machine (docs/model.md §5), with the study's defaults.

    A pydantic model: the declaration of :class:`StateMachineNumbers` validates
    keyword arguments, a controller file's ``[parameters]`` table and the command
    line's values, and gives the JSON Schema. Invalid values raise
    :class:`~swarm_abm.errors.SwarmConfigError` naming the parameter. The fields
    are listed in :class:`StateMachineNumbers`.
    """

    def __init__(self, **values: Any) -> None:
        try:
            super().__init__(**values)
        except ValidationError as exc:
            raise config_error(exc, model=ControllerParams, error=SwarmConfigError) from None

    def replace(self, **changes: Any) -> ControllerParams:
        """A copy with ``changes`` (validated like the constructor's arguments)."""
        return ControllerParams(**{**self.model_dump(), **changes})

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """Names of all parameters."""
        return tuple(cls.model_fields)

    def join_interval(self) -> tuple[float, float]:
        """The interval join distances are drawn from under the chosen join rule."""
        if self.join == "always":
            return self.landmark_range, self.landmark_range
        return self.join_distance


def _tanh(x):
    """The tanh the compiled tick computes (:func:`tanh_of`), bit for bit."""
    a = np.asarray(x, dtype=np.float64)
    out = tanh_of(a.reshape(-1)).reshape(a.shape)
    return out if out.ndim else float(out)


def f(t: np.ndarray | float, shift: float = 500.0, patience: float = 200.0) -> np.ndarray:
    """Time response of the state machine: tanh((t − shift)/patience) + 1 (docs/model.md §5)."""
    return _tanh((t - shift) * (1.0 / patience)) + 1.0


def p_join(t, n, params: ControllerParams) -> np.ndarray:
    """P2 = f(t) · tanh(n/λ) / (λ·κ): an explorer near a landmark starts waiting."""
    return f(t, params.shift, params.patience) * _tanh(n / params.lam) / (params.lam * params.kappa)


def p_leave(t, n, params: ControllerParams) -> np.ndarray:
    """P4 = f(t) / tanh(n/λ) / (λ·κ): a waiting robot gives up."""
    return f(t, params.shift, params.patience) / _tanh(n / params.lam) / (params.lam * params.kappa)


def study_controller(
    params: ControllerParams, schemas: dict[str, MotorSchema | None]
) -> nx.DiGraph:
    """The study's state machine with the given motor schemas.

    Args:
        params: the controller's numbers.
        schemas: motor schema per moving state (exploring, biased_exploration,
            returning); states absent or None stand still.

    """
    p = params

    def neighbours(view: RobotView) -> np.ndarray:
        return view.rab_count(NEIGHBOUR_SIGNAL, p.neighbour_range)

    def rest_over(view: RobotView) -> np.ndarray:
        return f(view.t, p.shift, p.patience)

    def join(view: RobotView) -> np.ndarray:
        nearest = view.rab_nearest(LANDMARK_SIGNAL, p.landmark_range)
        near = nearest <= view.model.join_distance[view.idx]
        if not np.logical_or.reduce(near):
            return 0.0
        prob = np.zeros(view.size)
        if p.join == "always":
            prob[near] = 1.0
            return prob
        sub = RobotView(view.model, view.idx[near])
        prob[near] = p_join(sub.t, neighbours(sub) + 1, p)
        return prob

    def give_up_exploring(view: RobotView) -> np.ndarray | float:
        if p.p_return_rule == "time":
            return p.p_return * f(view.t, p.shift, p.patience)
        return p.p_return

    def cluster_complete(view: RobotView) -> np.ndarray:
        return neighbours(view) >= p.cluster_size - 1

    def give_up_waiting(view: RobotView) -> np.ndarray:
        return p_leave(view.t, neighbours(view) + 1, p)

    def home(view: RobotView) -> np.ndarray:
        return view.in_base

    g = nx.DiGraph(name="study")
    g.add_node(RESTING, led="red", schema=None, broadcast=())
    g.add_node(EXPLORING, led="green", schema=schemas.get(EXPLORING), broadcast=())
    g.add_node(BIASED, led="black", schema=schemas.get(BIASED), broadcast=())
    g.add_node(WAITING, led="yellow", schema=None, broadcast=(NEIGHBOUR_SIGNAL,))
    g.add_node(RECONNAISSANCE, led="white", schema=None,
               broadcast=(EXPLORED_NOTIFICATION, NEIGHBOUR_SIGNAL))  # fmt: skip
    g.add_node(RETURNING, led="blue", schema=schemas.get(RETURNING), broadcast=())

    p2_label = "near landmark" if p.join == "always" else "near landmark, P2 = f(t) tanh(n/λ)/(λκ)"
    p3_label = "P3 f(t)" if p.p_return_rule == "time" else f"P3 = {p.p_return:g}"
    edges: list[tuple[str, str, Rule]] = [
        (RESTING, EXPLORING, chance(rest_over, "P1 = f(t)")),
        (EXPLORING, WAITING, chance(join, p2_label)),
        (EXPLORING, RETURNING, chance(give_up_exploring, p3_label)),
        (WAITING, RECONNAISSANCE, when(cluster_complete, f"neighbours >= {p.cluster_size - 1}")),
        (WAITING, BIASED, chance(give_up_waiting, "P4 = f(t)/tanh(n/λ)/(λκ)")),
        (RECONNAISSANCE, RETURNING, after(p.reconnaissance_ticks)),
        (BIASED, EXPLORING, after(p.biased_ticks)),
        (RETURNING, RESTING, when(home, "in base")),
    ]
    for order, (u, v, rule) in enumerate(edges):
        g.add_edge(u, v, rule=rule, order=order)
    return g


@njit
def tanh_of(x):
    """``math.tanh`` of each value of the float64 array ``x`` (the state machine's f and P2, P4)."""
    out = np.empty(x.shape[0])
    for q in range(x.shape[0]):
        out[q] = math.tanh(x[q])
    return out
