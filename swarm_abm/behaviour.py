"""The behaviour contract: what a motor-schema plugin receives and returns.

A behaviour turns the sensor readings of all robots currently in one state into
one force per robot: a ``(k, 2)`` array of ``(length, angle)`` rows in the robot
frame, the length in m/s, the angle in radians counter-clockwise from the heading
(make them with :func:`polar`). A state's :class:`MotorSchema` combines its
behaviours' forces with weights and a gain (docs/model.md §6, force convention).

Behaviours see robots through a :class:`RobotView`: readings are computed on
first access, only for the robots in the view, and each behaviour draws its
randomness from ``view.rng`` (the model's generator) and nowhere else.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from swarm_abm.errors import BehaviourError, SwarmConfigError, did_you_mean

if TYPE_CHECKING:
    from pydantic import BaseModel

    from swarm_abm.model import SwarmModel
    from swarm_abm.robot import RobotSpec
    from swarm_abm.sensors import Links


class RobotView:
    """The robots ``idx`` of a model as a behaviour or a transition rule sees them.

    Attributes:
        idx: robot row indices.
        rng: the model's ``numpy.random.Generator``.
        spec: the robot constants.
        size: number of robots in the view.
        dt: the length of a tick (s).

    """

    def __init__(self, model: SwarmModel, idx: np.ndarray) -> None:
        self.model = model
        self.idx = idx
        self.size = int(idx.size)
        self.rng: np.random.Generator = model.rng
        self.spec: RobotSpec = model.robot
        self.dt: float = model.dt

    @cached_property
    def proximity(self) -> np.ndarray:
        """``(k, 24)`` proximity readings."""
        return self.model.sensors.proximity(self.idx)

    @cached_property
    def light(self) -> np.ndarray:
        """``(k, 24)`` light readings."""
        return self.model.sensors.light(self.idx)

    @cached_property
    def ground(self) -> np.ndarray:
        """``(k, 4)`` ground readings."""
        return self.model.sensors.ground(self.idx)

    @cached_property
    def in_base(self) -> np.ndarray:
        """Whether each robot is in the base."""
        return self.model.sensors.in_base(self.idx)

    @cached_property
    def near_obstacle(self) -> np.ndarray:
        """Whether some proximity reading exceeds the robot's near-obstacle limit."""
        return self.model.sensors.near_obstacle(self.idx)

    @property
    def t(self) -> np.ndarray:
        """Ticks each robot has spent in its current state."""
        return self.model.t_in_state[self.idx]

    @property
    def position(self) -> np.ndarray:
        """``(k, 2)`` positions (m)."""
        return self.model.positions[self.idx]

    @property
    def heading(self) -> np.ndarray:
        """Headings (rad)."""
        return self.model.heading[self.idx]

    def rab(self, channel: int, max_range: float | None = None) -> Links:
        """RAB messages received on ``channel`` (see :meth:`swarm_abm.sensors.Sensors.rab`)."""
        return self.model.sensors.rab(self.idx, channel, max_range)

    def rab_count(self, channel: int, max_range: float | None = None) -> np.ndarray:
        """Number of RAB messages each robot received on ``channel``."""
        return self.model.sensors.rab_count(self.idx, channel, max_range)

    def rab_nearest(self, channel: int, max_range: float | None = None) -> np.ndarray:
        """Range of the nearest emitter each robot heard on ``channel`` (inf: none)."""
        return self.model.sensors.rab_nearest(self.idx, channel, max_range)


#: Allowed values of :attr:`Behaviour.kind`.
KINDS = ("walk", "avoidance", "taxis", "other")


@dataclass(frozen=True)
class Param:
    """A behaviour parameter: its default, allowed range and meaning."""

    default: float
    low: float | None = None
    high: float | None = None
    doc: str = ""
    low_open: bool = False
    high_open: bool = False

    def allowed(self) -> str:
        """The allowed range in words."""
        left = "(-inf" if self.low is None else f"{'(' if self.low_open else '['}{self.low:g}"
        right = "inf)" if self.high is None else f"{self.high:g}{')' if self.high_open else ']'}"
        return f"{left}, {right}"

    def annotation(self) -> Any:
        """The declared type: a finite number within the range (for the behaviour's schema)."""
        from swarm_abm.schema import number  # pydantic: imported when a behaviour is built

        bounds = {}
        if self.low is not None:
            bounds["gt" if self.low_open else "ge"] = self.low
        if self.high is not None:
            bounds["lt" if self.high_open else "le"] = self.high
        return number(**bounds)

    def check(self, value: float) -> bool:
        """Whether ``value`` is allowed (a finite number in range; never NaN or infinite)."""
        from pydantic import TypeAdapter, ValidationError

        try:
            TypeAdapter(self.annotation()).validate_python(value)
        except ValidationError:
            return False
        return True


class Behaviour:
    """Base class of behaviours (motor-schema plugins).

    Subclasses set ``name``, ``kind`` and ``params`` and implement
    :meth:`forces`. A behaviour with per-robot memory allocates it in
    :meth:`bind` and clears it in :meth:`reset`, which the model calls for
    robots entering the state.

    Attributes:
        name: the registry name.
        kind: what the behaviour is for: one of :data:`KINDS`. ``--walk``
            replaces the behaviours of kind "walk" in the exploring states.
        params: declared parameters with defaults and allowed ranges.
    """

    name: ClassVar[str] = ""
    kind: ClassVar[str] = "other"
    params: ClassVar[dict[str, Param]] = {}

    def __init__(self, **values: Any) -> None:
        from pydantic import ValidationError

        try:
            checked = self.params_model()(**values)
        except ValidationError as exc:
            first = exc.errors(include_url=False)[0]
            key = str(first["loc"][0])
            if first["type"] == "extra_forbidden":
                raise SwarmConfigError(
                    f"behaviour {self.name!r} has no parameter {key!r}"
                    + did_you_mean(key, self.params),
                    key=key, allowed=", ".join(sorted(self.params)) or "no parameters",
                ) from None  # fmt: skip
            number = first["type"] not in ("float_type", "float_parsing")
            raise SwarmConfigError(
                f"parameter {key!r} of behaviour {self.name!r} "
                + ("is out of range" if number else "must be a number"),
                key=key, value=first.get("input"), allowed=self.params[key].allowed(),
            ) from None  # fmt: skip
        self.values: dict[str, float] = checked.model_dump()

    @classmethod
    def params_model(cls) -> type[BaseModel]:
        """The declared schema of this behaviour's parameters (a pydantic model)."""
        from pydantic import Field, create_model

        from swarm_abm.schema import Table

        model = cls.__dict__.get("_params_model")
        if model is None or model.__params__ is not cls.params:
            fields = {k: (p.annotation(), Field(p.default, description=p.doc))
                      for k, p in cls.params.items()}  # fmt: skip
            model = create_model(f"{cls.__name__}Params", __base__=Table, **fields)
            model.__params__ = cls.params
            cls._params_model = model
        return model

    def bind(self, n_robots: int) -> None:
        """Allocate per-robot memory for a model of ``n_robots`` robots."""

    def reset(self, idx: np.ndarray) -> None:
        """Forget the memory of robots ``idx`` (they have just entered the state)."""

    def forces(self, view: RobotView) -> np.ndarray:
        """Forces ``(view.size, 2)``: rows ``(length in m/s, angle in rad)``, robot frame."""
        raise NotImplementedError

    def compiled_form(self) -> tuple[str, tuple[float, ...]] | None:
        """The name of the kernel in :mod:`swarm_abm.tick` that does :meth:`forces`, and its args.

        Built-in behaviours have one (a model whose behaviours all have one runs each
        tick in one compiled call, with the same results); plugins leave it None. A
        subclass of a built-in that overrides one of its methods runs its own code.
        """
        return None

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v:g}" for k, v in self.values.items())
        return f"{self.name}({args})"


def polar(length: np.ndarray | float, angle: np.ndarray) -> np.ndarray:
    """``(k, 2)`` forces ``(length, angle)``: one length for all, or one per force."""
    angle = np.asarray(angle, dtype=np.float64)
    out = np.empty((angle.shape[0], 2))
    out[:, 0] = length
    out[:, 1] = angle
    return out


def forces_problem(forces: Any, n: int) -> str | None:
    """What breaks the contract (a ``(n, 2)`` array of finite numbers) in ``forces``, or None.

    The words of :func:`swarm_abm.conformance.check_behaviour` too.
    """
    try:
        f = np.asarray(forces, dtype=np.float64)
    except (TypeError, ValueError):
        return f"forces are {type(forces).__name__}, not an array of numbers"
    if f.shape != (n, 2):
        return f"forces have shape {f.shape}, expected ({n}, 2)"
    if not np.all(np.isfinite(f)):
        return "non-finite forces"
    return None


def checked_forces(behaviour: Behaviour, view: RobotView) -> np.ndarray:
    """``behaviour.forces(view)``, checked before the kernels see it (a one-line error).

    The built-in behaviours (module ``swarm_abm.behaviours``, checked by the suite)
    are trusted; any other class, a subclass of a built-in included, is checked.

    Raises:
        BehaviourError: the forces break the contract (see :func:`forces_problem`).

    """
    out = behaviour.forces(view)
    if type(behaviour).__module__.startswith("swarm_abm.behaviours."):
        return out
    if not (isinstance(out, np.ndarray) and out.dtype == np.float64
            and out.shape == (view.size, 2) and np.isfinite(out).all()):  # fmt: skip
        problem = forces_problem(out, view.size)
        if problem is not None:
            raise BehaviourError(
                f"behaviour {behaviour.name!r} ({type(behaviour).__module__}."
                f"{type(behaviour).__qualname__}): {problem}", key="forces",
                allowed="a (robots, 2) float array of finite (length, angle) rows, e.g. from "
                "swarm_abm.polar; swarm_abm.conformance.check_behaviour checks a behaviour",
            )  # fmt: skip
        out = np.asarray(out, dtype=np.float64)
    return out


def resultant(terms: list[tuple[np.ndarray, float]], k: int) -> np.ndarray:
    """The resultant ``(k, 2)`` force of weighted forces ``[(force, scale), ...]``.

    One term with a scale >= 0 keeps its angle; otherwise the forces are added as
    vectors (docs/model.md §6). No term: zero force.
    """
    from swarm_abm.physics import add_force, resultant_of  # Numba: loaded by the first tick

    out = np.zeros((k, 2))
    single = len(terms) == 1 and terms[0][1] >= 0.0
    x, y = np.zeros(k), np.zeros(k)
    for force, scale in terms:
        add_force(np.ascontiguousarray(force, dtype=np.float64), float(scale), single, x, y, out)
    resultant_of(single, x, y, out)
    return out


@dataclass
class MotorSchema:
    """A state's motor schema: ``gain × Σ weight_i · force_i`` (see :func:`resultant`).

    Attributes:
        behaviours: ``(behaviour, weight)`` pairs.
        gain: scale of the weighted sum.

    """

    behaviours: list[tuple[Behaviour, float]]
    gain: float = 1.0

    def bind(self, n_robots: int) -> None:
        """Allocate every behaviour's memory."""
        for behaviour, _ in self.behaviours:
            behaviour.bind(n_robots)

    def reset(self, idx: np.ndarray) -> None:
        """Reset every behaviour's memory for robots entering the state."""
        if idx.size:
            for behaviour, _ in self.behaviours:
                behaviour.reset(idx)

    def forces(self, view: RobotView) -> np.ndarray:
        """The resultant ``(length, angle)`` of each robot in the view."""
        terms = [(checked_forces(behaviour, view), weight * self.gain)
                 for behaviour, weight in self.behaviours]  # fmt: skip
        return resultant(terms, view.size)

    def __repr__(self) -> str:
        terms = " + ".join(f"{w:g}*{b!r}" for b, w in self.behaviours)
        return f"{self.gain:g} x ({terms})"
