"""The behaviour contract: what a motor-schema plugin receives and returns.

A behaviour turns the sensor readings of all robots currently in one state into
one force vector per robot. Forces are ``(k, 2)`` arrays in the robot frame
(x forward, y to the left), with lengths in m/s; a state's
:class:`MotorSchema` adds its behaviours' forces with weights, scales the sum
by a gain, and the robot maps the result to wheel speeds
(:func:`swarm_abm.robot.wheel_speeds`).

Behaviours see robots through a :class:`RobotView`: readings are computed on
first access, only for the robots in the view, and each behaviour draws its
randomness from ``view.rng`` (the model's generator) and nowhere else.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from swarm_abm import kernels
from swarm_abm.errors import SwarmConfigError
from swarm_abm.sensors import Links

if TYPE_CHECKING:
    from swarm_abm.model import SwarmModel
    from swarm_abm.robot import RobotSpec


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
        """Whether some proximity reading exceeds the robot's near-obstacle threshold."""
        return np.logical_or.reduce(self.proximity > self.spec.near_obstacle, axis=1)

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
        lo = "-inf" if self.low is None else f"{self.low:g}"
        hi = "inf" if self.high is None else f"{self.high:g}"
        return f"{'(' if self.low_open or self.low is None else '['}{lo}, {hi}" + (
            ")" if self.high_open or self.high is None else "]"
        )

    def check(self, value: float) -> bool:
        """Whether ``value`` is allowed."""
        if self.low is not None and (value < self.low or (self.low_open and value == self.low)):
            return False
        return not (
            self.high is not None and (value > self.high or (self.high_open and value == self.high))
        )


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
        unknown = sorted(set(values) - set(self.params))
        if unknown:
            raise SwarmConfigError(
                f"behaviour {self.name!r} has no parameter {unknown[0]!r}",
                key=unknown[0],
                allowed=", ".join(sorted(self.params)) or "no parameters",
            )
        self.values: dict[str, float] = {}
        for key, spec in self.params.items():
            value = values.get(key, spec.default)
            try:
                value = float(value)
            except (TypeError, ValueError):
                raise SwarmConfigError(
                    f"parameter {key!r} of behaviour {self.name!r} must be a number",
                    key=key, value=value, allowed=spec.allowed(),
                ) from None  # fmt: skip
            if not spec.check(value):
                raise SwarmConfigError(
                    f"parameter {key!r} of behaviour {self.name!r} is out of range",
                    key=key, value=value, allowed=spec.allowed(),
                )  # fmt: skip
            self.values[key] = value

    def bind(self, n_robots: int) -> None:
        """Allocate per-robot memory for a model of ``n_robots`` robots."""

    def reset(self, idx: np.ndarray) -> None:
        """Forget the memory of robots ``idx`` (they have just entered the state)."""

    def forces(self, view: RobotView) -> np.ndarray:
        """Force vectors ``(view.size, 2)`` in the robot frame (m/s)."""
        raise NotImplementedError

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v:g}" for k, v in self.values.items())
        return f"{self.name}({args})"


def polar(length: np.ndarray | float, angle: np.ndarray) -> np.ndarray:
    """``(k, 2)`` vectors of the given lengths and angles."""
    return kernels.polar(np.array(length, dtype=np.float64, ndmin=1),
                         np.asarray(angle, dtype=np.float64))


@dataclass
class MotorSchema:
    """A state's motor schema: ``gain × Σ weight_i · force_i``.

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
        """The resultant force of each robot in the view (m/s)."""
        total = None
        for behaviour, weight in self.behaviours:
            force = behaviour.forces(view)
            scale = weight * self.gain
            if total is None:
                total = force * scale if scale != 1.0 else force
            else:
                total += force * scale
        return np.zeros((view.size, 2)) if total is None else total

    def __repr__(self) -> str:
        terms = " + ".join(f"{w:g}*{b!r}" for b, w in self.behaviours)
        return f"{self.gain:g} x ({terms})"
