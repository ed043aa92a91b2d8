"""Noise as ARGoS has it: the settings per device, and the streams the devices draw from.

Each noisy device keeps ARGoS's XML element name without the robot's prefix and
ARGoS's attribute names (:data:`DEVICES`); every setting is off by default
(docs/model.md §4, *Noise*). The settings come from a controller file's
``[sensors.<device>]`` and ``[actuators.<device>]`` tables, then from the run's
``noise`` parameter (``--noise proximity.noise_level=0.05,...``), which replaces the file's.

Randomness: a device's draws never touch the model's generator. Each device of
each body has its own 64-bit key, the words of a ``numpy.random.SeedSequence``
of the run's seed keyed by the device (:func:`keys`); a draw is a hash of
``(key, tick, index)`` (:func:`uniform`, splitmix64's mixer), so it is a pure
function of the robot, the tick and the reading: turning one device's noise on
shifts no other draw, readings computed lazily or twice agree, and the compiled
and the Python paths read the same numbers. A device whose noise is off has no
keys, and its kernels skip the noise entirely: a run without noise is today's,
bit for bit.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from swarm_abm.compiling import njit
from swarm_abm.errors import InvalidFileError, SwarmConfigError, did_you_mean


@dataclass(frozen=True)
class Setting:
    """One noise attribute of a device: ARGoS's name, its no-noise value and its range."""

    name: str
    help: str
    default: float = 0.0
    minimum: float | None = 0.0
    maximum: float | None = None
    unit: str = ""

    def allowed(self) -> str:
        """What a value may be, in words."""
        if self.minimum is not None and self.maximum is not None:
            return f"a number from {self.minimum:g} to {self.maximum:g}"
        if self.minimum is not None:
            return f"a number >= {self.minimum:g}"
        return "a finite number"

    def annotation(self) -> Any:
        """The pydantic type of a value (every check's, a controller file's schema's)."""
        from swarm_abm import schema

        bounds = {"ge": self.minimum, "le": self.maximum}
        return schema.number(**{k: v for k, v in bounds.items() if v is not None})


def _wheel_settings() -> tuple[Setting, ...]:
    base = (
        Setting("bias_avg", "mean of each wheel's bias, drawn once per robot", 0.0, None,
                unit="m/s"),
        Setting("bias_stddev", "standard deviation of each wheel's bias", 0.0, unit="m/s"),
        Setting("factor_avg", "mean of the factor each wheel command is multiplied by", 1.0,
                None),
        Setting("factor_stddev", "standard deviation of that factor, drawn at every command"),
    )  # fmt: skip
    out = list(base)
    for side in ("left", "right"):
        out += [Setting(f"{s.name}_{side}", f"{s.help}, {side} wheel only", s.default, s.minimum,
                        unit=s.unit) for s in base]  # fmt: skip
    return tuple(out)


_LEVEL = (Setting("noise_level", "uniform noise in [-level, level] added to each reading"),)

#: Every noisy device, by ARGoS's element name: its kind (a controller file's table) and
#: settings; the code that keys its stream.
DEVICES: dict[str, tuple[str, int, tuple[Setting, ...]]] = {
    "proximity": ("sensors", 1, _LEVEL),
    "light": ("sensors", 2, _LEVEL),
    "ground": ("sensors", 3, _LEVEL),
    "range_and_bearing": ("sensors", 4, (
        Setting("noise_std_dev", "standard deviation of the length of the random vector added "
                "to each message's vector", 0.0, unit="m"),
        Setting("packet_drop_prob", "probability that a message is lost", 0.0, 0.0, 1.0))),
    "differential_steering": ("actuators", 5, _wheel_settings()),
}  # fmt: skip


def setting(device: str, name: str) -> Setting:
    """The declaration of ``device.name``."""
    return next(s for s in DEVICES[device][2] if s.name == name)


def _names() -> list[str]:
    return [f"{d}.{s.name}" for d, (_, _, ss) in DEVICES.items() for s in ss]


@dataclass(frozen=True)
class Noise:
    """Noise settings: ``(("proximity", "noise_level"), 0.05)`` pairs, in declaration order.

    Only the settings given are held (an explicit zero included, so that it can
    override a controller file's value); :meth:`value` gives a device's value,
    its no-noise default when not given.
    """

    given: tuple[tuple[tuple[str, str], float], ...] = ()

    @classmethod
    def of(cls, values: Mapping[tuple[str, str], float]) -> Noise:
        """The settings ``{(device, attribute): value}`` (checked already), in their order."""
        keys = [(d, s.name) for d, (_, _, ss) in DEVICES.items() for s in ss]
        order = {k: i for i, k in enumerate(keys)}
        items = sorted(values.items(), key=lambda kv: order[kv[0]])
        return cls(tuple((k, float(v)) for k, v in items))

    def value(self, device: str, name: str) -> float:
        """The value of ``device.name`` (its default when not given)."""
        return dict(self.given).get((device, name), setting(device, name).default)

    def active(self) -> Noise:
        """Only the settings that make noise.

        A wheel's own no-noise value over a both-wheels attribute is kept: it makes
        that wheel noiseless.
        """
        given = dict(self.given)

        def needed(key: tuple[str, str], v: float) -> bool:
            device, name = key
            if v != setting(device, name).default:
                return True
            both = (device, name.rsplit("_", 1)[0])
            return name.endswith(("_left", "_right")) and given.get(both, v) != v

        return Noise.of({k: v for k, v in self.given if needed(k, v)})

    def label(self) -> str:
        """``proximity.noise_level=0.05,...`` of the settings that make noise; ``none``."""
        items = self.active().given
        return ",".join(f"{d}.{n}={_number(v)}" for (d, n), v in items) or NONE

    def on(self, device: str) -> bool:
        """Whether any value of ``device`` (the wheels' resolved) is not its no-noise one."""
        return bool((kernel_params(self, device) != kernel_params(Noise(), device)).any())


#: The label of no noise at all (the ``noise`` parameter's default).
NONE = "none"


def _number(v: float) -> str:
    """``v`` in its shortest spelling that reads back as ``v`` (``0.05``, ``2``)."""
    short = f"{v:g}"
    return short if float(short) == v else repr(v)


def check(device: str, name: str, value: Any, *, source: str | None, key: str) -> float:
    """``value`` of ``device.name``, checked; else one :class:`InvalidFileError`."""
    if device not in DEVICES:
        raise InvalidFileError(f"unknown device{did_you_mean(device, list(DEVICES))}",
                               source=source, key=key, allowed=", ".join(DEVICES))  # fmt: skip
    names = [s.name for s in DEVICES[device][2]]
    if name not in names:
        raise InvalidFileError(f"unknown attribute of {device}{did_you_mean(name, names)}",
                               source=source, key=key, allowed=", ".join(names))  # fmt: skip
    from pydantic import TypeAdapter

    from swarm_abm import schema

    s = setting(device, name)
    number = value
    if isinstance(value, str):  # a flag's or a reference column's text
        try:
            number = float(value)
        except ValueError:
            pass  # not a number: the check below says so, showing the text
    return schema.checked(TypeAdapter(s.annotation()), number, key, source=source,
                          allowed=s.allowed(), error=InvalidFileError)  # fmt: skip


def parse_noise(text: str | None, source: str = "--noise") -> Noise:
    """``proximity.noise_level=0.05,range_and_bearing.packet_drop_prob=0.1`` (or ``none``)."""
    if text is None or text.strip() in ("", NONE):
        return Noise()
    values: dict[tuple[str, str], float] = {}
    for item in filter(None, (t.strip() for t in text.split(","))):
        key, eq, value = item.partition("=")
        device, dot, name = key.strip().partition(".")
        if not eq or not dot:
            raise SwarmConfigError("expected device.attribute=value", source=source,
                                   value=item, allowed="e.g. proximity.noise_level=0.05; "
                                   "settings: " + ", ".join(_names()))  # fmt: skip
        values[(device, name)] = check(device, name, value.strip(), source=source, key=key)
    return Noise.of(values)


def wheel_values(noise: Noise) -> tuple[float, ...]:
    """``(factor_avg l, r, factor_stddev l, r, bias_avg l, r, bias_stddev l, r)``.

    A wheel's own attribute (``factor_avg_left``) overrides the one of both wheels,
    as in ARGoS; an attribute given for neither is its no-noise default.
    """
    out = []
    for name in ("factor_avg", "factor_stddev", "bias_avg", "bias_stddev"):
        both = noise.value("differential_steering", name)
        for side in ("left", "right"):
            given = dict(noise.given).get(("differential_steering", f"{name}_{side}"))
            out.append(both if given is None else given)
    return tuple(out)


# ------------------------------------------------------------- the streams


def keys(seed: int, device: str, count: int) -> np.ndarray:
    """``count`` 64-bit keys of ``device`` (one per robot, or per body): a SeedSequence's words."""
    code = DEVICES[device][1]
    seq = np.random.SeedSequence(int(seed), spawn_key=(code,))
    return seq.generate_state(count, np.uint64) if count else np.zeros(0, np.uint64)


#: The devices' rows in :func:`kernel_noise`'s arrays (DEVICES' codes, from 0).
PROXIMITY, LIGHT, GROUND, RANGE_AND_BEARING, DIFFERENTIAL_STEERING = 0, 1, 2, 3, 4
_WIDTH = 10  # per device: an on flag, then its values
_BIAS = 1 + len(DEVICES) * _WIDTH  # where the robots' wheel biases start


def kernel_noise(noise: Noise, seed: int, n_robots: int, n_bodies: int, rab_range: float) -> tuple:
    """Every device's noise as the kernels take it: ``(keys, values)``, two arrays.

    ``keys[d, i]``: the stream of device ``d`` (:data:`PROXIMITY`, ...) of body ``i``
    (robots first; landmarks receive range and bearing too), ``(5, 0)`` when no device
    makes noise. ``values``: ``[0]`` the tick being run (the kernels' clock, set by
    :func:`swarm_abm.tick.run_tick`); per device, from ``1 + 10 d``, an on flag and its
    values (:func:`kernel_params`; the range and bearing's then the RAB range); from
    :data:`_BIAS`, each robot's ``(left, right)`` wheel bias, drawn once here from the
    robot's stream as ARGoS draws it when the actuator starts. A device without noise
    is off, and its kernels skip the noise. Two arrays, whatever the devices: each array
    the tick takes costs it a conversion per call.
    """
    wheels_on = noise.on("differential_steering")
    values = np.zeros(_BIAS + (2 * n_robots if wheels_on else 0))
    any_on = any(noise.on(d) for d in DEVICES)
    table = np.zeros((len(DEVICES), n_bodies if any_on else 0), np.uint64)
    for d, device in enumerate(DEVICES):
        if not noise.on(device):
            continue
        params = kernel_params(noise, device)
        if device == "range_and_bearing":
            params = np.append(params, rab_range)
        start = 1 + _WIDTH * d
        values[start] = 1.0
        values[start + 1 : start + 1 + params.size] = params
        count = n_bodies if device == "range_and_bearing" else n_robots
        table[d, :count] = keys(seed, device, count)
    if wheels_on:
        bias = values[_BIAS:].reshape(n_robots, 2)
        params = kernel_params(noise, "differential_steering")
        for w in range(2):
            bias[:, w] = params[4 + w]
            if params[6 + w] > 0.0:
                bias[:, w] += params[6 + w] * np.array(
                    [normal(k, 0, 2 + w) for k in table[DIFFERENTIAL_STEERING, :n_robots]]
                )
    return table, values


def no_noise() -> tuple:
    """The kernels' noise of a run without any (kernels called without a model)."""
    return kernel_noise(Noise(), 0, 0, 0, 0.0)


def kernel_params(noise: Noise, device: str) -> np.ndarray:
    """A device's values as an array: its settings in declaration order; the wheels' resolved."""
    if device == "differential_steering":
        return np.array(wheel_values(noise), np.float64)
    return np.array([noise.value(device, s.name) for s in DEVICES[device][2]], np.float64)


@njit(inline="always")
def is_on(noise, device):
    """Whether ``device`` makes noise (:func:`kernel_noise`)."""
    return noise[1][1 + _WIDTH * device] != 0.0


@njit(inline="always")
def value(noise, device, k):
    """The ``k``-th value of ``device``'s noise."""
    return noise[1][2 + _WIDTH * device + k]


@njit(inline="always")
def tick_of(noise):
    """The tick the draws are keyed by."""
    return np.int64(noise[1][0])


@njit(inline="always")
def bias(noise, robot, wheel):
    """A robot's wheel bias (m/s): ``wheel`` 0 left, 1 right."""
    return noise[1][_BIAS + 2 * robot + wheel]


_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_STEP = np.uint64(0xD1B54A32D192ED03)


@njit(inline="always")
def _mix(z):
    """splitmix64's finaliser: a bijection of 64-bit words that scatters every bit."""
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


@njit
def uniform(key, tick, index):
    """A uniform number in [0, 1), a pure function of a stream's ``key``, the tick and an index."""
    z = _mix(key + _GOLDEN * np.uint64(tick + 1))
    z = _mix(z + _STEP * np.uint64(index + 1))
    return float(z >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@njit
def normal(key, tick, index):
    """A standard normal number (Box–Muller on the uniforms of indices 2·index and 2·index + 1)."""
    u = 1.0 - uniform(key, tick, 2 * index)  # in (0, 1]
    v = uniform(key, tick, 2 * index + 1)
    return math.sqrt(-2.0 * math.log(u)) * math.cos(2.0 * math.pi * v)


@njit(inline="always")  # a call per reading kernel would cost even without noise
def perturb(readings, robots, noise, device):
    """Uniform noise in ±level on every reading of rows ``robots``, then clamped to [0, 1].

    ARGoS's ``noise_level`` of the proximity, light and ground sensors (``device``).
    Nothing happens when the device makes no noise.
    """
    if not is_on(noise, device):
        return
    keys = noise[0]
    level = value(noise, device, 0)
    tick = tick_of(noise)
    for q in range(robots.shape[0]):
        i = robots[q]
        for a in range(readings.shape[1]):
            reading = readings[i, a] + level * (2.0 * uniform(keys[device, i], tick, a) - 1.0)
            readings[i, a] = min(max(reading, 0.0), 1.0)


__all__ = ["DEVICES", "NONE", "Noise", "Setting", "kernel_noise", "keys", "no_noise", "normal",
           "parse_noise", "perturb", "uniform", "wheel_values"]  # fmt: skip
