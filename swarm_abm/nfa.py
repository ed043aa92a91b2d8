"""The state machine as a diagram, drawn from the graph the robots execute.

:func:`draw_state_machine` takes the :class:`networkx.DiGraph` of a controller
(``model.machine.graph``, what :class:`~swarm_abm.statemachine.StateMachine`
runs) and draws every state as a disc in its robots' LED colour and every
transition as an arrow labelled with its rule's label (P1 … P4, t1, t2 and the
deterministic conditions), in the order the rules are tried. The study's six
states get a fixed, readable layout; any other graph a spring layout. PNG and
SVG are written; in SVG every label stays text (searchable, testable).
"""

from __future__ import annotations

from pathlib import Path

import networkx as nx
import numpy as np
from matplotlib import rc_context
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Circle, FancyArrowPatch

from swarm_abm.drawing import OUTLINE, led_colour, state_label
from swarm_abm.outputs import check_output_file

FORMATS = (".png", ".svg")
NODE_RADIUS = 0.72

#: Where the study's states go (x, y), roughly in the order a robot visits them.
STUDY_LAYOUT = {
    "resting": (0.0, 0.0),
    "exploring": (4.0, 0.0),
    "waiting": (9.0, 0.0),
    "reconnaissance": (13.0, 0.0),
    "biased_exploration": (6.5, 3.0),
    "returning": (6.5, -3.2),
}


def check_out(out: Path) -> None:
    """Raise a :class:`SwarmConfigError` if ``out`` cannot take a diagram."""
    check_output_file(out, FORMATS, "diagram")


def layout(graph: nx.DiGraph) -> dict[str, np.ndarray]:
    """Positions of the states: the study's layout when it fits, else a spring layout."""
    if set(graph.nodes) <= set(STUDY_LAYOUT):
        return {n: np.array(STUDY_LAYOUT[n]) for n in graph.nodes}
    pos = nx.spring_layout(graph, seed=1, k=2.0)
    return {n: 4.5 * np.asarray(p) for n, p in pos.items()}


def _text_colour(led: str) -> str:
    r, g, b, _ = led_colour(led)
    return "white" if 0.299 * r + 0.587 * g + 0.114 * b < 0.5 else "black"


def transitions(graph: nx.DiGraph) -> list[tuple[str, str, str]]:
    """Every edge as ``(from, to, rule label)``, in the order the rules are tried."""
    edges = sorted(graph.edges(data=True), key=lambda e: e[2].get("order", 0))
    return [(u, v, getattr(d.get("rule"), "label", "")) for u, v, d in edges]


def draw_state_machine(graph: nx.DiGraph, out: Path | None = None, *,
                       title: str | None = None) -> Figure:  # fmt: skip
    """Draw ``graph`` (nodes with ``led``, edges with ``rule``); save it to ``out`` if given."""
    pos = layout(graph)
    xs, ys = np.array(list(pos.values())).T
    pad = 1.6
    width, height = np.ptp(xs) + 2 * pad, np.ptp(ys) + 2 * pad
    fig = Figure(figsize=(max(6.0, width * 0.85), max(4.0, height * 0.85)), dpi=150)
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0, 0, 1, 0.94 if title else 1))
    ax.set_xlim(xs.min() - pad, xs.max() + pad)
    ax.set_ylim(ys.min() - pad, ys.max() + pad)
    ax.set_aspect("equal")
    ax.axis("off")
    for name in graph.nodes:
        led = graph.nodes[name].get("led", "grey")
        ax.add_patch(Circle(pos[name], NODE_RADIUS, facecolor=led_colour(led), edgecolor=OUTLINE,
                            linewidth=1.5, zorder=3))  # fmt: skip
        ax.text(*pos[name], state_label(name).replace(" ", "\n"), ha="center", va="center",
                fontsize=9, color=_text_colour(led), zorder=4, gid=f"state-{name}")  # fmt: skip
    pairs = set(graph.edges)
    for order, (u, v, label) in enumerate(transitions(graph)):
        _edge(ax, pos, u, v, label, curved=(v, u) in pairs, order=order)
    if title:
        fig.suptitle(title, fontsize=11)
    if out is not None:
        out = Path(out)
        with rc_context({"svg.fonttype": "none"}):  # labels stay <text> in SVG
            fig.savefig(out, format=out.suffix.lower().lstrip("."))
    return fig


def _edge(ax, pos, u: str, v: str, label: str, *, curved: bool, order: int) -> None:
    if u == v:  # a self-loop: a small arc above the state, label on top
        c = pos[u]
        start, end = c + NODE_RADIUS * np.array([[-0.5, 0.87], [0.5, 0.87]])
        ax.add_patch(FancyArrowPatch(start, end, connectionstyle="arc3,rad=-1.6",
                                     arrowstyle="-|>", mutation_scale=14, color=OUTLINE,
                                     lw=1.2, zorder=2))  # fmt: skip
        _label(ax, c + np.array([0.0, NODE_RADIUS + 0.9]), label, order)
        return
    a, b = pos[u], pos[v]
    d = (b - a) / np.linalg.norm(b - a)
    rad = 0.18 if curved else 0.0
    start, end = a + NODE_RADIUS * d, b - NODE_RADIUS * d
    ax.add_patch(FancyArrowPatch(start, end, connectionstyle=f"arc3,rad={rad}",
                                 arrowstyle="-|>", mutation_scale=16, color=OUTLINE, lw=1.3,
                                 zorder=2))  # fmt: skip
    dx, dy = end - start
    mid = (start + end) / 2 + 0.5 * rad * np.array([dy, -dx])
    if abs(dy) < 0.3 * abs(dx):  # a level arrow: label just above it, not over it
        mid = mid + np.array([0.0, 0.32])
    _label(ax, mid, label, order)


def _label(ax, xy, label: str, order: int) -> None:
    ax.text(*xy, label, ha="center", va="center", fontsize=8.5, zorder=5, gid=f"rule-{order}",
            bbox={"boxstyle": "round,pad=0.25", "facecolor": "white", "edgecolor": "#999999",
                  "linewidth": 0.6})  # fmt: skip
