"""The study's controller: its parameters, transition rules and state graph (docs/model.md §5).

:func:`study_controller` returns the probabilistic state machine of the study
as a :class:`networkx.DiGraph` (see :mod:`swarm_abm.statemachine` for the
format); :func:`transitions` is its rules, compiled, which every tick runs.
Every number is a field of :class:`ControllerParams`, whose defaults are the
study's.
"""

from __future__ import annotations

import math
from typing import Annotated, Any

import networkx as nx
import numpy as np
from pydantic import AfterValidator, Field, ValidationError
from pydantic_core import PydanticCustomError

from swarm_abm import defaults
from swarm_abm.behaviour import MotorSchema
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
from swarm_abm.sensors import EXPLORED_NOTIFICATION, LANDMARK_SIGNAL, NEIGHBOUR_SIGNAL
from swarm_abm.sensors.ground import in_base
from swarm_abm.sensors.rab import heard
from swarm_abm.statemachine import Rule, after, chance, fire, groups, select, when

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

    :class:`ControllerParams` is this schema as the model takes it. Each field's
    description says what it is; docs/model.md §5 gives the formulas, the join rules
    ("always", the study's code; "formula", the paper's P2) and the parameters' table.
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

    def join_interval(self) -> tuple[float, float]:
        """The interval join distances are drawn from under the chosen join rule."""
        if self.join == "always":
            return self.landmark_range, self.landmark_range
        return self.join_distance


@njit(inline="always")
def f(t, shift=500.0, patience=200.0):
    """Time response of the state machine: tanh((t − shift)/patience) + 1 (docs/model.md §5)."""
    return math.tanh((t - shift) * (1.0 / patience)) + 1.0


@njit(inline="always")
def p_join(t, n, shift, patience, lam, kappa):
    """P2 = f(t) · tanh(n/λ) / (λ·κ): an explorer near a landmark starts waiting."""
    return f(t, shift, patience) * math.tanh(n / lam) / (lam * kappa)


@njit(inline="always")
def p_leave(t, n, shift, patience, lam, kappa):
    """P4 = f(t) / tanh(n/λ) / (λ·κ): a waiting robot gives up."""
    return f(t, shift, patience) / math.tanh(n / lam) / (lam * kappa)


@njit(inline="always")
def entry_ticks(codes, state):
    """The time in state at the end of the tick a robot entered ``state`` (docs/model.md §5).

    t counts completed ticks, so 1; but resting starts at 0, as in the study's
    code, whose first draw after a homecoming uses t = 0.
    """
    return 0 if state == codes[0] else 1


def compiled_rules(params: ControllerParams, machine, sensors) -> tuple[np.ndarray, tuple]:
    """What :func:`transitions` takes of a model: the state codes and the rules' numbers."""
    p = params
    codes = np.array([machine.code[s] for s in STATES], np.int64)
    numbers = (float(p.shift), float(p.patience), float(p.lam), float(p.kappa),
               float(p.p_return), p.p_return_rule == "time", p.join == "always",
               int(p.cluster_size), int(p.reconnaissance_ticks), int(p.biased_ticks),
               sensors.reach(p.landmark_range), sensors.reach(p.neighbour_range))  # fmt: skip
    return codes, numbers


@njit
def transitions(rng, codes, rules, body, world, ground, swarm, broadcast, noise):
    """The states after this tick's transitions: the rules of :func:`study_controller`.

    ``noise``: the devices' noise (:func:`swarm_abm.noise.kernel_noise`).

    Per state in state order, the state's rules in edge order; a stochastic rule draws
    one uniform per robot still in the state (:func:`swarm_abm.statemachine.fire`).
    """
    state, t_in_state, join_distance = swarm[0], swarm[1], swarm[4]
    (shift, patience, lam, kappa, p_return, p_time, join_always, cluster_size, recon_ticks,
     biased_ticks, r_landmark, r_neighbour) = rules  # fmt: skip
    resting, exploring, biased, waiting, recon, returning = (
        codes[0], codes[1], codes[2], codes[3], codes[4], codes[5])  # fmt: skip
    new = state.copy()
    order, start = groups(state, codes.shape[0])
    for s in range(codes.shape[0]):
        idx = order[start[s] : start[s + 1]].copy()  # one array type for every callee
        k = idx.shape[0]
        if k == 0:
            continue
        prob = np.empty(k)
        if s == resting:  # P1 = f(t)
            for q in range(k):
                prob[q] = f(t_in_state[idx[q]], shift, patience)
            fire(rng, idx, prob, new, exploring)
        elif s == exploring:  # near a landmark: join (always, or P2); else P3
            nearest = heard(idx, LANDMARK_SIGNAL, r_landmark, body, world, broadcast, noise)
            near = np.zeros(k, np.bool_)
            for q in range(k):
                near[q] = nearest[idx[q], 1] < join_distance[idx[q]]  # strict, as the study's
                prob[q] = 1.0 if near[q] and join_always else 0.0
            sub = select(idx, near, True)
            if not join_always and sub.shape[0]:
                count = heard(sub, NEIGHBOUR_SIGNAL, r_neighbour, body, world, broadcast, noise)
                for q in range(k):
                    if near[q]:
                        i = idx[q]
                        prob[q] = p_join(t_in_state[i], count[i, 0] + 1, shift, patience, lam,
                                         kappa)  # fmt: skip
            left = fire(rng, idx, prob, new, waiting)
            if left.shape[0]:
                prob = np.full(left.shape[0], p_return)
                if p_time:
                    for q in range(left.shape[0]):
                        prob[q] = p_return * f(t_in_state[left[q]], shift, patience)
                fire(rng, left, prob, new, returning)
        elif s == biased or s == recon:  # after t2 (biased) or t1 (reconnaissance)
            ticks, dest = (biased_ticks, exploring) if s == biased else (recon_ticks, returning)
            for q in range(k):
                if t_in_state[idx[q]] >= ticks:
                    new[idx[q]] = dest
        elif s == waiting:  # the cluster is complete; else P4
            count = heard(idx, NEIGHBOUR_SIGNAL, r_neighbour, body, world, broadcast, noise)
            complete = np.zeros(k, np.bool_)
            for q in range(k):
                complete[q] = count[idx[q], 0] >= cluster_size - 1
                if complete[q]:
                    new[idx[q]] = recon
            left = select(idx, complete, False)
            if left.shape[0]:
                prob = np.empty(left.shape[0])
                for q in range(left.shape[0]):
                    i = left[q]
                    prob[q] = p_leave(t_in_state[i], count[i, 0] + 1, shift, patience, lam, kappa)
                fire(rng, left, prob, new, biased)
        elif s == returning:  # in the base
            home = in_base(idx, body, world, ground, noise)
            for q in range(k):
                if home[q]:
                    new[idx[q]] = resting
    return new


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
        (RESTING, EXPLORING, chance("P1 = f(t)")),
        (EXPLORING, WAITING, chance(p2_label)),
        (EXPLORING, RETURNING, chance(p3_label)),
        (WAITING, RECONNAISSANCE, when(f"neighbours >= {p.cluster_size - 1}")),
        (WAITING, BIASED, chance("P4 = f(t)/tanh(n/λ)/(λκ)")),
        (RECONNAISSANCE, RETURNING, after(p.reconnaissance_ticks)),
        (BIASED, EXPLORING, after(p.biased_ticks)),
        (RETURNING, RESTING, when("in base")),
    ]
    for order, (u, v, rule) in enumerate(edges):
        g.add_edge(u, v, rule=rule, order=order)
    return g
