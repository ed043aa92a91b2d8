"""The robots' sensors (docs/model.md §4), computed lazily for the robots that read them.

A :class:`Sensors` object belongs to one model. At the start of each tick
:meth:`Sensors.begin_tick` indexes the bodies in a grid and forgets last tick's
readings; each reading is then computed on first request, for the requested
robots only, and cached for the rest of the tick. So a resting robot never
casts a ray, and the light is read only by robots that are going home.

Range and bearing (RAB) has one-tick delay: :meth:`Sensors.rab` delivers what
emitters broadcast on the previous tick (:attr:`Sensors.broadcast`, set by
the model after the controllers ran), received at the current positions.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import shapely

from swarm_abm.geometry import StaticWorld
from swarm_abm.noise import GROUND, Noise, kernel_noise, perturb
from swarm_abm.sensors import ground as _ground
from swarm_abm.sensors import light as _light
from swarm_abm.sensors import proximity as _proximity
from swarm_abm.sensors.rab import heard, line_of_sight_pairs
from swarm_abm.sensors.readings import unread
from swarm_abm.spatial import fill_grid

if TYPE_CHECKING:
    from swarm_abm.robot import RobotSpec

#: RAB channel indices (docs/model.md §4): landmark signal, explored notification, neighbour signal.
LANDMARK_SIGNAL, EXPLORED_NOTIFICATION, NEIGHBOUR_SIGNAL = 0, 1, 2
N_CHANNELS = 3


@dataclass(frozen=True)
class Links:
    """RAB messages received on one channel.

    One entry per (receiver, emitter) link. ``receiver`` is the position in the
    queried receiver array; ``emitter`` is a body index (robots first, then
    landmarks); ``range`` is centre to centre (m); ``world_angle`` is the
    direction from receiver to emitter in the world frame. ``receiver_bodies``
    are the queried receivers and ``body_heading`` every body's heading, from
    which :attr:`bearing` is derived on demand.
    """

    receiver: np.ndarray
    emitter: np.ndarray
    range: np.ndarray
    world_angle: np.ndarray
    receiver_bodies: np.ndarray
    body_heading: np.ndarray

    @property
    def n_receivers(self) -> int:
        """Number of receivers queried."""
        return self.receiver_bodies.shape[0]

    @property
    def bearing(self) -> np.ndarray:
        """Direction of each emitter in the receiver's frame, in [-π, π) (rad)."""
        heading = self.body_heading[self.receiver_bodies[self.receiver]]
        return np.remainder(self.world_angle - heading + np.pi, 2 * np.pi) - np.pi

    def count(self) -> np.ndarray:
        """Number of messages each receiver got."""
        return np.bincount(self.receiver, minlength=self.n_receivers)

    def nearest_range(self) -> np.ndarray:
        """Range of the nearest emitter per receiver (inf when none)."""
        out = np.full(self.n_receivers, np.inf)
        np.minimum.at(out, self.receiver, self.range)
        return out


class Sensors:
    """All sensors of all robots of one model.

    Args:
        world: compiled static geometry.
        spec: robot constants.
        positions: live ``(B, 2)`` body positions, robots first then landmarks.
        heading: live ``(B,)`` body headings (robots first; landmarks 0).
        radius: ``(B,)`` body radii.
        body_height: height of robots and landmarks (for light occlusion).
        lights: ``(L, 4)`` rows ``x, y, height, intensity``.
        base: the black floor region (shapely geometry).
        base_ellipse: ``(cx, cy, a, b)`` when the base is a disc or an axis-aligned
            ellipse (fast path), else None.
        n_robots: the first ``n_robots`` bodies are robots.
        noise: the devices' noise (docs/model.md §4, *Noise*); none when None.
        seed: the run's seed, which the noise streams derive from.

    Attributes:
        noise: the devices' noise as the kernels take it
            (:func:`swarm_abm.noise.kernel_noise`); ``noise[1][0]`` the tick the draws
            are keyed by.

    """

    def __init__(
        self,
        world: StaticWorld,
        spec: RobotSpec,
        positions: np.ndarray,
        heading: np.ndarray,
        radius: np.ndarray,
        body_height: float,
        lights: np.ndarray,
        base,
        base_ellipse: tuple[float, float, float, float] | None,
        n_robots: int,
        noise: Noise | None = None,
        seed: int = 0,
    ) -> None:
        self.world = world
        self.spec = spec
        self.positions = positions
        self.heading = heading
        self.radius = radius
        self.body_height = float(body_height)
        self.base = base
        self.n = int(n_robots)
        self.broadcast = np.zeros((positions.shape[0], N_CHANNELS), dtype=np.int8)
        self.noise = kernel_noise(noise or Noise(), seed, self.n, positions.shape[0],
                                  spec.rab.range)  # fmt: skip
        #: the proximity ring's parameters and this tick's readings, as the kernels take them
        self.prox = spec.proximity.parameters(self.n)
        #: the light sensors' parameters and this tick's readings
        self.light_sensors = spec.light.parameters(body_height, lights, self.n)
        #: the ground sensors' parameters and this tick's readings
        self.ground_sensors = spec.ground.parameters(base_ellipse, self.n)
        self._expired = True
        g = world.disc_grid
        #: the bodies' disc grid as the kernels take it, refilled each tick
        self.discs = (np.zeros(g.nx * g.ny + 1, np.int64),
                       np.zeros(positions.shape[0], np.int64), g.packed)  # fmt: skip
        #: the bodies and the world as the kernels take them
        self.body = (positions, heading, radius)
        self.kernel_world = (self.discs, world.segs, g.packed)
        shapely.prepare(base)

    def expire(self) -> None:
        """Forget the readings: the next one indexes the bodies afresh (after a compiled tick)."""
        self._expired = True

    def begin_tick(self) -> None:
        """Index the bodies at their current positions and forget cached readings."""
        self._expired = False
        fill_grid(self.positions, self.discs)
        self.prox[-1][:] = False
        self.light_sensors[-1][:] = False
        self.ground_sensors[-1][:] = False

    def _index(self) -> None:
        """Index the bodies afresh unless this tick's readings are still valid."""
        if self._expired:
            self.begin_tick()

    def _read(self, kernel, sensor: tuple, idx: np.ndarray) -> np.ndarray:
        """Rows ``idx`` of a sensor's readings, which ``kernel`` computes where not read yet."""
        self._index()
        kernel(idx, self.body, self.kernel_world, sensor, self.noise)
        return sensor[-2][idx]

    def proximity(self, idx: np.ndarray) -> np.ndarray:
        """``(k, 24)`` proximity readings of robots ``idx`` (0 … 1)."""
        return self._read(_proximity.proximity, self.prox, idx)

    def near_obstacle(self, idx: np.ndarray) -> np.ndarray:
        """Whether some proximity reading of each robot exceeds ``spec.proximity.near_obstacle``.

        The same as comparing :meth:`proximity`, at a fraction of its cost: only
        the bodies close enough to give such a reading are looked at.
        """
        self._index()
        return _proximity.near_obstacle(idx, self.body, self.kernel_world, self.prox, self.noise)

    def light(self, idx: np.ndarray) -> np.ndarray:
        """``(k, 24)`` light readings of robots ``idx``, occlusion included."""
        return self._read(_light.light, self.light_sensors, idx)

    def ground(self, idx: np.ndarray) -> np.ndarray:
        """``(k, 4)`` floor grey levels under the ground sensors (0 black … 1 white)."""
        if not self.ground_sensors[6]:  # a base that is not an ellipse: shapely tests it
            self._index()
            robots = unread(idx, self.ground_sensors[-1])
            offsets, values = self.ground_sensors[0], self.ground_sensors[-2]
            c, s = np.cos(self.heading[robots])[:, None], np.sin(self.heading[robots])[:, None]
            px = self.positions[robots, 0][:, None] + c * offsets[:, 0] - s * offsets[:, 1]
            py = self.positions[robots, 1][:, None] + s * offsets[:, 0] + c * offsets[:, 1]
            values[robots] = np.where(shapely.contains_xy(self.base, px, py), 0.0, 1.0)
            perturb(values, robots, self.noise, GROUND)  # ARGoS's noise_level, when set
        return self._read(_ground.readings, self.ground_sensors, idx)

    def in_base(self, idx: np.ndarray) -> np.ndarray:
        """Whether each robot is in the base: every ground reading <= the threshold."""
        self.ground(idx)
        return _ground.in_base(idx, self.body, self.kernel_world, self.ground_sensors, self.noise)

    def rab(self, receivers: np.ndarray, channel: int, max_range: float | None = None) -> Links:
        """Messages with a non-zero value on ``channel`` received by ``receivers``.

        Args:
            receivers: body indices (robots, or landmarks for the explored notification).
            channel: one of :data:`LANDMARK_SIGNAL`, :data:`EXPLORED_NOTIFICATION`,
                :data:`NEIGHBOUR_SIGNAL`.
            max_range: only links up to this range (m), at most the RAB range. A
                reader that ignores farther messages passes its own range: this
                only saves work, it changes no reading.

        """
        self._index()
        rng = self.reach(max_range)
        emitters = self.broadcast[:, channel].nonzero()[0]
        if receivers.size == 0 or emitters.size == 0:
            empty = np.zeros(0, dtype=np.int64)
            return Links(empty, empty, np.zeros(0), np.zeros(0), receivers, self.heading)
        ids, geo = line_of_sight_pairs(receivers, emitters, rng, self.positions, self.radius,
                                       self.discs, self.world.segs, self.noise)  # fmt: skip
        return Links(ids[:, 0], ids[:, 1], geo[:, 0], geo[:, 1], receivers, self.heading)

    def rab_count(
        self, receivers: np.ndarray, channel: int, max_range: float | None = None
    ) -> np.ndarray:
        """Number of messages each receiver got on ``channel``."""
        return self._rab_summary(receivers, channel, max_range)[:, 0]

    def rab_nearest(
        self, receivers: np.ndarray, channel: int, max_range: float | None = None
    ) -> np.ndarray:
        """Range of the nearest emitter each receiver heard on ``channel`` (inf: none)."""
        return self._rab_summary(receivers, channel, max_range)[:, 1]

    def _rab_summary(
        self, receivers: np.ndarray, channel: int, max_range: float | None
    ) -> np.ndarray:
        self._index()
        summary = heard(receivers, channel, self.reach(max_range), self.body, self.kernel_world,
                        self.broadcast, self.noise)  # fmt: skip
        return summary[receivers]

    def reach(self, max_range: float | None) -> float:
        """A reader's range, at most the RAB range."""
        return self.spec.rab.range if max_range is None else min(max_range, self.spec.rab.range)
