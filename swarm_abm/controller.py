"""The study's controller: its parameters, transition rules and state graph (docs/model.md §5).

:func:`study_controller` returns the probabilistic state machine of the study
as a :class:`networkx.DiGraph` (see :mod:`swarm_abm.statemachine` for the
format). Every number is a field of :class:`ControllerParams`, whose defaults
are the study's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import networkx as nx
import numpy as np

from swarm_abm import defaults
from swarm_abm.behaviour import MotorSchema, RobotView
from swarm_abm.errors import SwarmConfigError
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


@dataclass(frozen=True)
class ControllerParams:
    """Every number of the state machine (docs/model.md §5), with the study's defaults.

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

    cluster_size: int = defaults.CLUSTER_SIZE
    shift: float = 500.0
    patience: float = 200.0
    lam: float = 5.0
    kappa: float = 10.0
    p_return: float = 0.001
    p_return_rule: str = "constant"
    join: str = defaults.JOIN
    join_distance: tuple[float, float] = (0.20, 0.30)
    landmark_range: float = 0.30
    neighbour_range: float = 0.65
    explored_range: float = 0.30
    reconnaissance_ticks: int = 20
    biased_ticks: int = 100

    def __post_init__(self) -> None:
        def bad(key: str, allowed: str) -> SwarmConfigError:
            return SwarmConfigError(
                "invalid controller parameter", key=key, value=getattr(self, key), allowed=allowed
            )

        if (
            isinstance(self.cluster_size, bool)
            or not isinstance(self.cluster_size, int | np.integer)
            or self.cluster_size < 1
        ):
            raise bad("cluster_size", "a whole number >= 1")
        if not _finite(self.shift):
            raise bad("shift", "a finite number (ticks)")
        for key in ("patience", "lam", "kappa", "landmark_range", "neighbour_range",
                    "explored_range"):  # fmt: skip
            if not (_finite(getattr(self, key)) and getattr(self, key) > 0):
                raise bad(key, "a finite number > 0")
        if not (_finite(self.p_return) and 0.0 <= self.p_return <= 1.0):
            raise bad("p_return", "a probability in [0, 1]")
        if self.p_return_rule not in P3_RULES:
            raise bad("p_return_rule", ", ".join(P3_RULES))
        if self.join not in JOIN_RULES:
            raise bad("join", ", ".join(JOIN_RULES))
        interval = self.join_distance
        if (
            not isinstance(interval, tuple | list)
            or len(interval) != 2
            or not all(_finite(v) for v in interval)
            or not 0.0 < interval[0] <= interval[1]
        ):
            raise bad("join_distance", "an interval [low, high] with 0 < low <= high (m)")
        for key in ("reconnaissance_ticks", "biased_ticks"):
            v = getattr(self, key)
            if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < 0:
                raise bad(key, "a whole number >= 0")

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """Names of all parameters."""
        return tuple(f.name for f in fields(cls))

    def join_interval(self) -> tuple[float, float]:
        """The interval join distances are drawn from under the chosen join rule."""
        if self.join == "always":
            return self.landmark_range, self.landmark_range
        return self.join_distance


def _finite(value: object) -> bool:
    """A real number (not a bool, not a string), neither NaN nor infinite."""
    return (
        not isinstance(value, bool)
        and isinstance(value, int | float | np.integer | np.floating)
        and math.isfinite(value)
    )


def f(t: np.ndarray | float, shift: float = 500.0, patience: float = 200.0) -> np.ndarray:
    """Time response of the state machine: tanh((t − shift)/patience) + 1 (docs/model.md §5)."""
    return np.tanh((t - shift) * (1.0 / patience)) + 1.0


def p_join(t, n, params: ControllerParams) -> np.ndarray:
    """P2 = f(t) · tanh(n/λ) / (λ·κ): an explorer near a landmark starts waiting."""
    return (
        f(t, params.shift, params.patience) * np.tanh(n / params.lam) / (params.lam * params.kappa)
    )


def p_leave(t, n, params: ControllerParams) -> np.ndarray:
    """P4 = f(t) / tanh(n/λ) / (λ·κ): a waiting robot gives up."""
    return (
        f(t, params.shift, params.patience) / np.tanh(n / params.lam) / (params.lam * params.kappa)
    )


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
