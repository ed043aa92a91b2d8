"""The light sensors (docs/model.md §4): readings with occlusion."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from swarm_abm.compiling import njit
from swarm_abm.noise import LIGHT, perturb
from swarm_abm.sensors.readings import Ring, unread
from swarm_abm.spatial import _EPS, _segment_blocked_by_discs, _segment_blocked_by_segments, _wrap


@dataclass(frozen=True)
class Light(Ring):
    """The light sensors' numbers (docs/model.md §4), a foot-bot's by default.

    Attributes:
        count: number of sensors, evenly spaced (:class:`~swarm_abm.sensors.readings.Ring`).
        first_angle: angle of the first sensor from the heading (rad), as the
            proximity ring's.
        ring_height: height above the floor the rays start from (m); 0, the robot's
            origin on the floor, as ARGoS's foot-bot light sensor casts them.
        max_distance: beyond this (3-D distance / intensity) a light reads 0 (m).
        decay: the on-axis reading is exp(-decay * distance).

    """

    ring_height: float = 0.0
    max_distance: float = 2.5
    decay: float = 2.0

    def parameters(self, body_height: float, lights: np.ndarray, n: int) -> tuple:
        """The light sensors as :func:`light` takes them, with this tick's readings.

        ``(body height, ring height, angles, lights, max distance, decay, readings,
        valid)``: the readings of the ``n`` robots, ``valid`` where computed since the
        tick began.
        """
        return (float(body_height), float(self.ring_height),
                np.ascontiguousarray(self.angles, np.float64),
                np.ascontiguousarray(lights, np.float64), float(self.max_distance),
                float(self.decay), np.zeros((n, self.count)), np.zeros(n, np.bool_))  # fmt: skip


@njit
def light(idx, body, world, sensor, noise):
    """Light readings of robots ``idx`` (docs/model.md §4), with occlusion, into the readings.

    ``lights`` rows are ``x, y, height, intensity``; the rays start at the robot's
    centre at the ring height (:class:`Light`). A light is hidden when a body (box,
    wall, robot, landmark) of height h cuts the 3-D ray to it below h: the horizontal
    crossing must happen before the fraction ``(h - ring) / (light height - ring)`` of
    the way. Each robot's readings are computed once per tick; with ``noise_level``
    (docs/model.md §4, *Noise*), uniform noise in ±level is added to every reading and
    the reading clamped to [0, 1], as ARGoS does.
    """
    pos, heading, radius = body
    (d_start, d_items, d_grid), (xy, seg_height, s_start, s_items, s_grid), _ = world
    body_height, ring_height, angles, lights, max_distance, decay, out, valid = sensor
    robots = unread(idx, valid)
    k = robots.shape[0]
    na = angles.shape[0]
    rmax = radius.max()
    for q in range(k):
        out[robots[q], :] = 0.0
    for li in range(lights.shape[0]):
        lx = lights[li, 0]
        ly = lights[li, 1]
        lh = lights[li, 2]
        inten = lights[li, 3]
        rise = lh - ring_height
        seg_smax = np.empty(seg_height.shape[0])
        for g in range(seg_height.shape[0]):
            seg_smax[g] = (seg_height[g] - ring_height) / rise if rise > _EPS else 2.0
        disc_smax = (body_height - ring_height) / rise if rise > _EPS else 2.0
        for q in range(k):
            i = robots[q]
            px = pos[i, 0]
            py = pos[i, 1]
            dx = lx - px
            dy = ly - py
            d = math.sqrt(dx * dx + dy * dy + rise * rise) / inten
            if d > max_distance:
                continue
            # a disc can only cut the ray within its first disc_smax: check that part only
            cut = min(disc_smax, 1.0)
            ex = px + cut * (lx - px)
            ey = py + cut * (ly - py)
            if cut > 0.0 and _segment_blocked_by_discs(
                px, py, ex, ey, i, -1, pos, radius, rmax, d_start, d_items, d_grid
            ):
                continue
            if _segment_blocked_by_segments(px, py, lx, ly, xy, s_start, s_items, s_grid, seg_smax):
                continue
            value = math.exp(-decay * d)
            bearing = math.atan2(dy, dx) - heading[i]
            for a in range(na):
                alpha = abs(_wrap(angles[a] - bearing))
                if alpha < 0.5 * math.pi:
                    out[i, a] += value * (1.0 - 2.0 * alpha / math.pi)
    for q in range(k):
        i = robots[q]
        for a in range(na):
            if out[i, a] > 1.0:
                out[i, a] = 1.0
    perturb(out, robots, noise, LIGHT)
