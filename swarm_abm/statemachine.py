"""Probabilistic finite state machines declared as data and run on arrays.

A controller is a :class:`networkx.DiGraph`. Each node is a state with the
attributes

* ``led`` — the colour shown for robots in it,
* ``schema`` — the :class:`~swarm_abm.behaviour.MotorSchema` that moves the
  robots in it, or ``None`` for a state whose robots stand still,
* ``broadcast`` — the RAB channels its robots send 1 on (a tuple of channel
  indices),

and each edge ``u → v`` carries a ``rule`` (a :class:`Rule`) and an ``order``:
the rules leaving a state are tried in increasing order, and a robot takes the
first that fires. :meth:`StateMachine.step` evaluates each rule once per tick
on *all* robots of its state at once.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import networkx as nx
import numpy as np

from swarm_abm.behaviour import MotorSchema, RobotView
from swarm_abm.sensors import N_CHANNELS

RuleFn = Callable[[RobotView], np.ndarray]


def group_by_state(state: np.ndarray, n_states: int) -> list[np.ndarray]:
    """Robot indices per state, in increasing index order (one sort for all states)."""
    # a stable sort of small integers is a radix sort: a few times faster than of int64
    small = np.int8 if n_states <= 127 else np.int16 if n_states <= 32767 else state.dtype
    order = state.astype(small).argsort(kind="stable")
    groups, start = [], 0
    for end in np.bincount(state, minlength=n_states).cumsum().tolist():
        groups.append(order[start:end])
        start = end
    return groups


@dataclass(frozen=True)
class Rule:
    """A transition condition evaluated on a :class:`RobotView`.

    Attributes:
        fn: for a stochastic rule, the per-robot probability (clipped to [0, 1];
            one number applies to every robot); otherwise a boolean mask.
        stochastic: whether the rule draws one uniform number per robot.
        label: the rule as a formula, for display.

    """

    fn: RuleFn
    stochastic: bool
    label: str

    def fires(self, view: RobotView) -> np.ndarray:
        """Which robots of the view take this transition now."""
        if self.stochastic:
            # u < p with u uniform in [0, 1) is the same as clipping p to [0, 1] first
            return view.rng.random(view.size) < self.fn(view)
        return np.asarray(self.fn(view), dtype=bool)


def chance(fn: RuleFn, label: str) -> Rule:
    """A stochastic rule: fires with probability ``fn(view)`` (one draw per robot)."""
    return Rule(fn, True, label)


def when(fn: RuleFn, label: str) -> Rule:
    """A deterministic rule: fires where ``fn(view)`` is true."""
    return Rule(fn, False, label)


def after(ticks: int) -> Rule:
    """Fires once a robot has spent ``ticks`` ticks in its state."""

    def elapsed(view: RobotView) -> np.ndarray:
        return view.t >= ticks

    return Rule(elapsed, False, f"t >= {ticks}")


class StateMachine:
    """A compiled controller graph.

    Attributes:
        graph: the declared graph.
        names: state names; a robot's state is an index into this tuple.
        leds: LED colour per state.
        schemas: motor schema per state (None: stands still).
        broadcast: ``(n_states, n_channels)`` int8 table of what each state sends.
        initial: index of the initial state.

    """

    def __init__(self, graph: nx.DiGraph, initial: str) -> None:
        if initial not in graph:
            raise ValueError(f"initial state {initial!r} is not a node of the controller graph")
        self.graph = graph
        self.names: tuple[str, ...] = tuple(graph.nodes)
        code = {name: i for i, name in enumerate(self.names)}
        self.code = code
        self.initial = code[initial]
        self.leds = tuple(graph.nodes[s].get("led", "grey") for s in self.names)
        self.schemas: tuple[MotorSchema | None, ...] = tuple(
            graph.nodes[s].get("schema") for s in self.names
        )
        self.broadcast = np.zeros((len(self.names), N_CHANNELS), dtype=np.int8)
        for s in self.names:
            for channel in graph.nodes[s].get("broadcast", ()):
                self.broadcast[code[s], channel] = 1
        self._edges: list[list[tuple[int, Rule]]] = []
        for s in self.names:
            out = sorted(graph.out_edges(s, data=True), key=lambda e: e[2].get("order", 0))
            for _, v, data in out:
                if not isinstance(data.get("rule"), Rule):
                    raise ValueError(f"edge {s} -> {v} has no rule")
            self._edges.append([(code[v], data["rule"]) for _, v, data in out])

    def step(self, model, state: np.ndarray) -> np.ndarray:
        """The states after this tick's transitions (``state`` is not modified)."""
        new = state.copy()
        for s, remaining in enumerate(group_by_state(state, len(self.names))):
            edges = self._edges[s]
            for dest, rule in edges:
                if remaining.size == 0:
                    break
                fired = rule.fires(RobotView(model, remaining))
                if np.logical_or.reduce(fired):  # (ndarray.any() costs a Python call more)
                    new[remaining[fired]] = dest
                    remaining = remaining[~fired]
        return new

    def describe(self) -> str:
        """The transitions as text, one per line."""
        lines = []
        for s, edges in enumerate(self._edges):
            for dest, rule in edges:
                lines.append(f"{self.names[s]} -> {self.names[dest]}: {rule.label}")
        return "\n".join(lines)
