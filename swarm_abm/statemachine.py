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
first that fires. A controller's rules run compiled, on *all* robots of a
state at once (the study's: :func:`swarm_abm.controller.transitions`, built on
:func:`groups` and :func:`fire`).
"""

from __future__ import annotations

from dataclasses import dataclass

import networkx as nx
import numpy as np

from swarm_abm.behaviour import MotorSchema
from swarm_abm.compiling import njit
from swarm_abm.sensors import N_CHANNELS


@njit
def groups(state, n_states):
    """Robot indices per state in increasing order: ``order[start[s]:start[s + 1]]``."""
    counts = np.zeros(n_states + 1, np.int64)
    for i in range(state.shape[0]):
        counts[state[i] + 1] += 1
    for s in range(n_states):
        counts[s + 1] += counts[s]
    order = np.empty(state.shape[0], np.int64)
    fill = counts[:-1].copy()
    for i in range(state.shape[0]):
        order[fill[state[i]]] = i
        fill[state[i]] += 1
    return order, counts


@njit
def select(idx, mask, keep):
    """The entries of ``idx`` where ``mask`` is ``keep``, in order."""
    m = 0
    for q in range(idx.shape[0]):
        if mask[q] == keep:
            m += 1
    out = np.empty(m, np.int64)
    m = 0
    for q in range(idx.shape[0]):
        if mask[q] == keep:
            out[m] = idx[q]
            m += 1
    return out


@njit
def fire(rng, idx, prob, new, dest):
    """A stochastic rule: one uniform per robot of ``idx``, in order; below ``prob[q]``: ``dest``.

    (``u < p`` with ``u`` uniform in [0, 1) is the same as clipping ``p`` to [0, 1]
    first.) Returns the robots that stayed, for the state's next rule.
    """
    u = rng.random(idx.shape[0])
    fired = np.zeros(idx.shape[0], np.bool_)
    for q in range(idx.shape[0]):
        if u[q] < prob[q]:
            fired[q] = True
            new[idx[q]] = dest
    return select(idx, fired, False)


@dataclass(frozen=True)
class Rule:
    """A transition condition, as drawn and described.

    Attributes:
        label: the rule as a formula.
        stochastic: whether the rule draws one uniform number per robot (drawn dashed).

    """

    label: str
    stochastic: bool = False


def chance(label: str) -> Rule:
    """A stochastic rule: fires with a probability (one draw per robot)."""
    return Rule(label, True)


def when(label: str) -> Rule:
    """A deterministic rule: fires where its condition holds."""
    return Rule(label)


def after(ticks: int) -> Rule:
    """Fires once a robot has spent ``ticks`` ticks in its state."""
    return Rule(f"t >= {ticks}")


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
        self.code = code = {name: i for i, name in enumerate(self.names)}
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

    def describe(self) -> str:
        """The transitions as text, one per line."""
        lines = []
        for s, edges in enumerate(self._edges):
            for dest, rule in edges:
                lines.append(f"{self.names[s]} -> {self.names[dest]}: {rule.label}")
        return "\n".join(lines)
