"""A conformance checker for behaviour plugins; run it in your own CI.

:func:`check_behaviour` builds a small real scene (robots in open space, at a
wall, next to each other, in the base, far from the light), feeds the
behaviour the robots' readings for a number of ticks, and checks the
contract of :mod:`swarm_abm.behaviour`:

* parameters: every declared default lies in its declared range, and the
  behaviour can be built with its defaults;
* forces: shape ``(robots, 2)`` of ``(length, angle)``, finite, lengths at most a
  sane speed;
* determinism: two instances fed the same readings and generator states give
  bit-identical forces;
* memory reset: after ``reset`` of every robot an instance behaves exactly as
  a fresh one;
* randomness: only the generator it is given (NumPy's global state untouched).

Our own test suite runs it on every registered behaviour::

    from swarm_abm.conformance import check_behaviour
    check_behaviour("spiral")            # a registered name, or the class itself
"""

from __future__ import annotations

import numpy as np

from swarm_abm import registry
from swarm_abm.arena import arena_from_dict
from swarm_abm.behaviour import KINDS, Behaviour, RobotView, forces_problem
from swarm_abm.model import SwarmModel

#: Robots of the test scene: open floor, facing a wall, a tight pair, in the base, far away.
SCENE = (
    (0.0, 0.0, 0.3),
    (1.85 - 0.085 - 0.004, 0.5, 0.0),
    (-1.0, 1.0, 1.0),
    (-1.0 + 0.175, 1.0, -2.0),
    (1.2, -1.5, 2.5),
    (-1.6, -1.6, -0.7),
)
MAX_FORCE = 100.0  # m/s: far above any wheel limit; a larger force is a unit bug


class ConformanceError(AssertionError):
    """A behaviour breaks the plugin contract; the message lists every problem."""


def _scene(seed: int) -> SwarmModel:
    spec = arena_from_dict({"landmarks": {"layout": "explicit", "positions": [[1.5, 1.5]]}},
                           source="<conformance scene>", name="conformance")  # fmt: skip
    model = SwarmModel(arena=spec, robots=len(SCENE), boxes=0, rng=seed)
    scene = np.array(SCENE)
    model.place(scene[:, :2], scene[:, 2], ["exploring"] * len(SCENE))
    model.sensors.begin_tick()
    return model


def _forces(behaviour: Behaviour, model: SwarmModel, seed: int, ticks: int) -> list[np.ndarray]:
    """Forces over ``ticks`` calls, the robots held in place (same readings each call)."""
    view_rng = np.random.default_rng(seed)
    out = []
    for t in range(ticks):
        model.t_in_state[:] = t
        view = RobotView(model, np.arange(model.n_robots))
        view.rng = view_rng
        out.append(np.array(behaviour.forces(view), dtype=float, copy=True))
    return out


def _fresh(factory, n: int) -> Behaviour:
    behaviour = factory()
    behaviour.bind(n)
    behaviour.reset(np.arange(n))
    return behaviour


def _same(first: list[np.ndarray], second: list[np.ndarray]) -> bool:
    return all(np.array_equal(x, y) for x, y in zip(first, second, strict=True))


def check_behaviour(behaviour: str | type[Behaviour], *, ticks: int = 30, seed: int = 0) -> None:
    """Check a behaviour class (or registered name) against the plugin contract.

    Raises:
        ConformanceError: listing every problem found.
    """
    factory = registry.get(behaviour).factory if isinstance(behaviour, str) else behaviour
    label = getattr(factory, "name", None) or repr(factory)
    problems: list[str] = []
    if not getattr(factory, "name", ""):
        problems.append("has no name")
    if getattr(factory, "kind", None) not in KINDS:
        problems.append(f"kind {getattr(factory, 'kind', None)!r} is not one of {KINDS}")
    for key, p in getattr(factory, "params", {}).items():
        if not p.check(p.default):
            problems.append(f"default of parameter {key!r} ({p.default}) is outside "
                            f"{p.allowed()}")  # fmt: skip
    if problems:
        raise ConformanceError(f"{label}: " + "; ".join(problems))

    model = _scene(seed)
    n = model.n_robots
    state = np.random.get_state()
    a, b = _fresh(factory, n), _fresh(factory, n)
    first = _forces(a, model, seed, ticks)
    if not _same(first, _forces(b, model, seed, ticks)):
        problems.append("two instances given the same readings and generator state differ "
                        "(hidden state or a generator other than view.rng?)")  # fmt: skip
    for t, f in enumerate(first):
        problem = forces_problem(f, n)
        if problem is not None:
            problems.append(f"{problem} at call {t}")
            break
        if np.abs(f[:, 0]).max(initial=0.0) > MAX_FORCE:
            problems.append(f"force of {np.abs(f[:, 0]).max():.3g} m/s at call {t} (units?)")
            break
    # memory reset: a used instance, reset, behaves as a fresh one
    a.reset(np.arange(n))
    fresh = _fresh(factory, n)
    if not _same(_forces(a, model, seed + 1, ticks), _forces(fresh, model, seed + 1, ticks)):
        problems.append("after reset() of every robot it does not behave as a fresh instance")
    # a subset of robots: forces keep the subset's shape
    sub = RobotView(model, np.array([0, 2]))
    if np.asarray(a.forces(sub)).shape != (2, 2):
        problems.append("forces of a 2-robot view do not have shape (2, 2)")
    if any(not np.array_equal(x, y) if isinstance(x, np.ndarray) else x != y
           for x, y in zip(state, np.random.get_state(), strict=True)):  # fmt: skip
        problems.append("it touched NumPy's global random state (use view.rng)")
    if problems:
        raise ConformanceError(f"{label}: " + "; ".join(problems))


__all__ = ["ConformanceError", "check_behaviour"]
