"""The random-walk family: Brownian, Lévy, correlated and Lévy-correlated walks (docs/model.md §6).

A walk is a sequence of straight steps. Each robot remembers, in arrays of size
``n_robots`` allocated by :meth:`StableWalk.bind`, how much of its current step
is left (``remaining``, m) and the step's heading (``target``, world frame, rad).
Every tick, for the robots in the view:

1. **New steps.** A robot whose step is used up (``remaining <= 0``, which
   includes a robot that has just entered the state: :meth:`StableWalk.reset`
   zeroes its memory) draws a turning angle from the wrapped Cauchy
   distribution with concentration ρ (:func:`~swarm_abm.sampling.wrapped_cauchy`)
   relative to its current heading — that is its new target — and a step length
   ``|S_α| · step_scale`` (:func:`~swarm_abm.sampling.stable_step_lengths`),
   clipped to :data:`MAX_STEP` so heavy tails never give inf or nan.
2. **Obstacles.** A robot near an obstacle (``view.near_obstacle``) whose
   target points into the obstacle's half-plane (within π/2 of the direction of
   its strongest proximity reading), or that needs a new step anyway, aborts its
   step: its new target is its heading + the angle of that reading + π +
   ``U(−π/2, π/2)`` — away from the obstacle with a random spread — and it draws
   a fresh step length. A robot near an obstacle whose target already points
   away keeps its step, so it is not re-aimed every tick while it turns or
   pulls away (aborting on every near tick would leave it spinning in place).
3. **Motion.** Farther than :data:`ALIGNED` from its target the robot turns in
   place: force length 0, angle ``wrap(target − heading) / dt`` clipped to
   :data:`MAX_TURN_ANGLE`, which the wheel mapping (docs/model.md §6) makes a
   pure rotation that closes the gap in one tick unless the wheel limit clamps
   it. Otherwise it goes straight at ``speed`` and ``remaining`` shrinks by
   ``speed · dt``.

Random draws come only from ``view.rng``, vectorised over the robots that need
them, always in the same order (obstacle spreads, wrapped-Cauchy turns, step
lengths), so a generator state gives the same forces.

The classes differ only in which of α (step-length exponent) and ρ (turn
concentration) they fix (``fixed``, tabled in docs/model.md §6); their ``params``
are the general walk's less those. A fixed value is not a parameter: passing it
(``LevyWalk(rho=0.3)``) is the unknown-parameter error, which lists the
parameters the walk has. :data:`LevyCorrelatedWalk` is another name for
:class:`StableWalk`.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from swarm_abm.behaviour import Behaviour, Param, RobotView
from swarm_abm.compiling import njit
from swarm_abm.sampling import _stable, _wrapped_cauchy
from swarm_abm.spatial import _wrap

__all__ = [
    "MAX_STEP",
    "BrownianWalk",
    "CorrelatedWalk",
    "LevyCorrelatedWalk",
    "LevyWalk",
    "StableWalk",
]

#: Longest step a robot draws (m); heavy tails beyond it are clipped.
MAX_STEP = 1e3
#: Largest force angle of a turn in place (rad); the wheel limit saturates before it.
MAX_TURN_ANGLE = 3.0
#: A robot within this angle of its target goes straight (rad).
ALIGNED = 0.05

_SPEED = Param(0.10, 0.0, 0.15, "straight-line speed, m/s", low_open=True)
_STEP_SCALE = Param(0.25, 0.0, None, "scale of the step lengths, m", low_open=True)
_ALPHA = Param(1.5, 0.0, 2.0, "stability index of the step lengths (2: Brownian)", low_open=True)
_RHO = Param(0.5, 0.0, 1.0, "concentration of the turning angles (0: uniform)", high_open=True)


class StableWalk(Behaviour):
    """Lévy-modulated correlated random walk: α-stable steps, wrapped-Cauchy turns.

    The general member of the family (see the module docstring for the
    mechanics); the other walks fix α and/or ρ.

    Attributes:
        alpha: the step-length stability index in use.
        rho: the turning-angle concentration in use.
        remaining: ``(n_robots,)`` step length left per robot (m), after :meth:`bind`.
        target: ``(n_robots,)`` target heading per robot (rad), after :meth:`bind`.

    """

    kind = "walk"
    name = "levy_correlated"
    params: ClassVar[dict[str, Param]] = {
        "alpha": _ALPHA,
        "rho": _RHO,
        "step_scale": _STEP_SCALE,
        "speed": _SPEED,
    }
    #: Values of α and ρ that are not parameters of the class.
    fixed: ClassVar[dict[str, float]] = {}

    def __init_subclass__(cls, **kwargs: Any) -> None:
        """A walk of the family has the general walk's parameters less those it fixes.

        A subclass that declares its own ``params`` keeps them.
        """
        super().__init_subclass__(**kwargs)
        if "params" not in cls.__dict__:
            cls.params = {k: p for k, p in StableWalk.params.items() if k not in cls.fixed}

    def __init__(self, **values: Any) -> None:
        super().__init__(**values)
        self.alpha = self.values.get("alpha", self.fixed.get("alpha"))
        self.rho = self.values.get("rho", self.fixed.get("rho"))
        self.remaining: np.ndarray | None = None
        self.target: np.ndarray | None = None

    def bind(self, n_robots: int) -> None:
        """Allocate step memory for ``n_robots`` robots (every step used up)."""
        self.remaining = np.zeros(n_robots)
        self.target = np.zeros(n_robots)

    def reset(self, idx: np.ndarray) -> None:
        """Robots ``idx`` start a fresh step on their next tick."""
        self.remaining[idx] = 0.0

    def forces(self, view: RobotView) -> np.ndarray:
        """Turn in place towards the step's heading, then go straight (module docstring)."""
        if self.remaining is None:
            raise RuntimeError(f"behaviour {self.name!r} is not bound: call bind(n_robots) first")
        near = view.near_obstacle
        prox = view.proximity if near.any() else np.zeros((view.size, view.spec.proximity.count))
        out = np.empty((view.size, 2))
        walk_forces(view.rng, view.idx, near, view.model.heading, prox, np.arange(view.size),
                    view.spec.proximity.angles, self.remaining, self.target,
                    np.array(self.compiled_form()[1]), view.dt, out)  # fmt: skip
        return out

    def compiled_form(self) -> tuple[str, tuple[float, ...]]:
        """The compiled tick's kernel of the walk family (swarm_abm.tick): α, ρ, scale, speed."""
        v = self.values
        return "walk", (float(self.alpha), float(self.rho), v["step_scale"], v["speed"])


#: The Lévy-modulated correlated walk under its registry name's spelling.
LevyCorrelatedWalk = StableWalk


class BrownianWalk(StableWalk):
    """Brownian walk: α = 2 (half-normal steps) and ρ = 0 (uniform turns), both fixed."""

    name = "brownian"
    fixed: ClassVar[dict[str, float]] = {"alpha": 2.0, "rho": 0.0}


class LevyWalk(StableWalk):
    """Lévy walk: heavy-tailed steps (α default 1.5 in (0, 2]) and uniform turns (ρ = 0, fixed)."""

    name = "levy"
    fixed: ClassVar[dict[str, float]] = {"rho": 0.0}


class CorrelatedWalk(StableWalk):
    """Correlated random walk: α = 2 (fixed) and persistent turns (ρ default 0.5 in [0, 1))."""

    name = "correlated"
    fixed: ClassVar[dict[str, float]] = {"alpha": 2.0}


@njit(error_model="numpy")
def walk_forces(rng, idx, near, pos_heading, prox_buf, rows, prox_angles, remaining, target, par,
                dt, out):  # fmt: skip
    """The walk family's forces (the module docstring) of robots ``idx``.

    ``prox_buf[rows[q]]`` are robot ``idx[q]``'s proximity readings (read where ``near[q]``).
    """
    alpha, rho, step_scale, speed = par[0], par[1], par[2], par[3]
    k = idx.shape[0]
    away = np.zeros(k, np.bool_)
    obstacle = np.zeros(k)
    new_step = np.zeros(k, np.bool_)
    n_away = 0
    n_turn = 0
    for q in range(k):
        i = idx[q]
        new_step[q] = remaining[i] <= 0.0
        if near[q]:
            best = 0
            row = rows[q]
            for r in range(1, prox_buf.shape[1]):
                if prox_buf[row, r] > prox_buf[row, best]:
                    best = r
            obstacle[q] = prox_angles[best]
            into = abs(_wrap(target[i] - pos_heading[i] - obstacle[q])) < 0.5 * np.pi
            away[q] = into or new_step[q]
        if away[q]:
            n_away += 1
        elif new_step[q]:
            n_turn += 1
    if n_away:
        spread = rng.uniform(-0.5 * np.pi, 0.5 * np.pi, n_away)
        m = 0
        for q in range(k):
            if away[q]:
                i = idx[q]
                target[i] = pos_heading[i] + obstacle[q] + np.pi + spread[m]
                m += 1
    if n_turn:
        u = rng.random(n_turn)
        m = 0
        for q in range(k):
            if new_step[q] and not away[q]:
                i = idx[q]
                target[i] = pos_heading[i] + _wrapped_cauchy(u[m], rho)
                m += 1
    if n_away or n_turn:
        count = n_away + n_turn
        v = rng.uniform(-0.5 * np.pi, 0.5 * np.pi, count)
        w = rng.standard_exponential(count) if alpha != 1.0 else np.ones(count)
        m = 0
        for q in range(k):
            if away[q] or new_step[q]:
                i = idx[q]
                step = abs(_stable(v[m], w[m], alpha)) * step_scale
                if step != step or step > MAX_STEP:
                    step = MAX_STEP
                remaining[i] = step
                target[i] = _wrap(target[i])
                m += 1
    for q in range(k):
        i = idx[q]
        error = _wrap(target[i] - pos_heading[i])
        if abs(error) <= ALIGNED:
            remaining[i] -= speed * dt
            out[q, 0] = speed
            out[q, 1] = 0.0
        else:
            out[q, 0] = 0.0
            out[q, 1] = min(max(error / dt, -MAX_TURN_ANGLE), MAX_TURN_ANGLE)
