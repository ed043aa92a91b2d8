"""The proximity ring (docs/model.md §4): readings and the near-obstacle test."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from swarm_abm.compiling import njit
from swarm_abm.noise import PROXIMITY, is_on, perturb
from swarm_abm.sensors.readings import Ring, unread
from swarm_abm.spatial import (
    _closest_on_segment,
    _discs_near,
    _ray_circle,
    _ray_segment,
    _segments_at,
    _wrap,
)


@njit
def _proximity_rays(
    robots, pos, heading, radius, angles, ray_len, reach, discs, segs, near_value, k_num, k_off,
    threshold, readings, near,
):  # fmt: skip
    """Readings into ``readings``, or, when ``near`` is not empty, near-obstacle flags.

    Only bodies whose surface comes within ``reach`` of a robot's are looked
    at. The per-robot work is written out here rather than in a helper: an
    inlined helper taking arrays costs reference counts per call, as much as
    the geometry itself.
    """
    d_start, d_items, d_grid = discs
    xy, _, s_start, s_items, s_grid = segs
    flags = near.shape[0] > 0
    na = angles.shape[0]
    ca = np.cos(angles)
    sa = np.sin(angles)
    ux = np.empty(na)
    uy = np.empty(na)
    best = np.empty(na)
    found = np.empty(pos.shape[0], np.int64)
    rmax = radius.max()
    step = 2.0 * math.pi / na  # the rays are evenly spaced from angles[0]
    for q in range(robots.shape[0]):
        i = robots[q]
        px = pos[i, 0]
        py = pos[i, 1]
        ri = radius[i]
        ready = False  # ray directions are computed once something is in reach
        # discs: other robots and landmarks
        for t in range(_discs_near(px, py, ri + reach + rmax, d_start, d_items, d_grid, found)):
            j = found[t]
            if j == i:
                continue
            dx = pos[j, 0] - px
            dy = pos[j, 1] - py
            lim = ri + reach + radius[j]
            d2 = dx * dx + dy * dy
            if d2 > lim * lim:
                continue
            if not ready:
                ready = _ray_directions(heading[i], ca, sa, ux, uy, best)
            # only rays within the disc's angular span seen from the centre can
            # hit it (a ray from the body surface is part of the ray from the centre),
            # unless the bodies overlap: then a ray starts inside the disc
            dist = math.sqrt(d2)
            if dist <= radius[j] + ri + 1e-7:  # overlapping (or within rounding): every ray
                lo, hi = 0, na - 1
            else:
                span = math.asin(radius[j] / dist) + 1e-9
                rel = _wrap(math.atan2(dy, dx) - heading[i] - angles[0])
                lo = int(math.floor((rel - span) / step))
                hi = int(math.ceil((rel + span) / step))
            for aa in range(lo, hi + 1):
                a = aa % na
                s = _ray_circle(
                    px + ri * ux[a], py + ri * uy[a], ux[a], uy[a], pos[j, 0], pos[j, 1], radius[j]
                )
                if s < best[a]:
                    best[a] = s
        # static segments listed for the robot's cell, if within reach of the robot
        lo, hi = _segments_at(px, py, s_start, s_grid)
        lim = ri + reach
        for t in range(lo, hi):
            g = s_items[t]
            qx, qy = _closest_on_segment(px, py, xy, g)
            if (qx - px) ** 2 + (qy - py) ** 2 > lim * lim:
                continue
            if not ready:
                ready = _ray_directions(heading[i], ca, sa, ux, uy, best)
            for a in range(na):
                s = _ray_segment(px + ri * ux[a], py + ri * uy[a], ux[a], uy[a], xy, g)
                if s < best[a]:
                    best[a] = s
        if flags:
            hit = threshold < 0.0  # then even a reading of 0 exceeds it
            if ready:
                for a in range(na):
                    if _reading(best[a], ray_len, near_value, k_num, k_off) > threshold:
                        hit = True
                        break
            near[i] = hit
        elif not ready:
            readings[i, :] = 0.0  # nothing within reach: every reading is 0
        else:
            for a in range(na):
                readings[i, a] = _reading(best[a], ray_len, near_value, k_num, k_off)


@njit(inline="always")
def _reading(d, ray_len, near_value, k_num, k_off):
    """A proximity reading for a hit at distance d from the body surface (inf: none)."""
    if not d <= ray_len:
        return 0.0
    return 1.0 if d < near_value else k_num / (d + k_off)


@njit
def _ray_directions(heading, ca, sa, ux, uy, best):
    """World-frame unit vectors of the rays (rotating the ring by the heading); reset best."""
    ch = math.cos(heading)
    sh = math.sin(heading)
    for a in range(ca.shape[0]):
        ux[a] = ch * ca[a] - sh * sa[a]
        uy[a] = sh * ca[a] + ch * sa[a]
        best[a] = np.inf
    return True


@dataclass(frozen=True)
class Proximity(Ring):
    """The proximity ring's numbers (docs/model.md §4), a foot-bot's by default.

    Attributes:
        count: number of rays, evenly spaced (:class:`~swarm_abm.sensors.readings.Ring`).
        first_angle: angle of the first ray from the heading (rad).
        range: how far a ray reaches beyond the body surface (m).
        saturation: below this surface distance the reading is 1 (m).
        numerator: reading = numerator / (d + offset) beyond saturation.
        offset: see ``numerator`` (m).
        near_obstacle: a robot is near an obstacle when a reading exceeds this.

    """

    range: float = 0.10
    saturation: float = 0.0099
    numerator: float = 0.0100527
    offset: float = 0.000163
    near_obstacle: float = 0.8

    def parameters(self, n: int) -> tuple:
        """The ring as the kernels take it, with this tick's readings.

        ``(angles, range, saturation, numerator, offset, near threshold, near by kernel,
        readings, valid)``: the readings of the ``n`` robots, ``valid`` where computed
        since the tick began (the tick and :class:`swarm_abm.sensors.Sensors` share them).

        The near-obstacle test looks only at bodies closer than the distance where the
        reading falls to the threshold when the reading never grows with the distance
        (``near by kernel``), else it compares the readings.
        """
        sat, num, off = self.saturation, self.numerator, self.offset
        by_kernel = sat > 0 and off > 0 and 0 <= num / (sat + off) <= 1
        return (np.ascontiguousarray(self.angles, np.float64), float(self.range), float(sat),
                float(num), float(off), float(self.near_obstacle), bool(by_kernel),
                np.zeros((n, self.count)), np.zeros(n, np.bool_))  # fmt: skip


@njit
def proximity(idx, body, world, prox, noise):
    """Proximity readings of robots ``idx`` (docs/model.md §4) into rows of the readings.

    Each robot's rays are cast once per tick, from the body surface (the readings:
    :class:`Proximity`). With ``noise_level`` (docs/model.md §4, *Noise*), uniform
    noise in ±level is added to every reading, in range or not, and the reading
    clamped to [0, 1], as ARGoS does (``noise``: :func:`swarm_abm.noise.kernel_noise`).
    """
    pos, heading, radius = body
    discs, segs, _ = world
    angles, ray_len, sat, num, off, _, _, readings, valid = prox
    missing = unread(idx, valid)
    if missing.shape[0]:
        _proximity_rays(missing, pos, heading, radius, angles, ray_len, ray_len, discs, segs,
                        sat, num, off, 0.0, readings, np.zeros(0, np.bool_))  # fmt: skip
        perturb(readings, missing, noise, PROXIMITY)


@njit
def near_obstacle(idx, body, world, prox, noise):
    """Whether some proximity reading of each robot of ``idx`` exceeds the near threshold.

    By kernel (see :func:`parameters`): a ray reads above the threshold only if
    something is closer than the distance where the reading falls to it, so only
    bodies that close are looked at (about a centimetre with the study's numbers
    instead of the rays' 10 cm).
    """
    pos, heading, radius = body
    discs, segs, _ = world
    angles, ray_len, sat, num, off, threshold, by_kernel, readings, _ = prox
    k = idx.shape[0]
    out = np.zeros(k, np.bool_)
    if not by_kernel or is_on(noise, PROXIMITY):  # noisy readings: compared one by one
        proximity(idx, body, world, prox, noise)
        for q in range(k):
            for r in range(readings.shape[1]):
                if readings[idx[q], r] > threshold:
                    out[q] = True
                    break
        return out
    # the distance from which on every reading is <= threshold, with a margin for rounding
    reach = ray_len
    if threshold > 0.0:
        beyond = num / threshold - off
        if threshold < 1.0:  # closer than the saturation a ray reads 1
            beyond = max(beyond, sat)
        reach = min(max(beyond, 0.0) * (1.0 + 1e-6) + 1e-9, ray_len)
    flags = np.zeros(pos.shape[0], np.bool_)
    _proximity_rays(idx, pos, heading, radius, angles, ray_len, reach, discs, segs, sat, num,
                    off, threshold, np.zeros((0, 0)), flags)  # fmt: skip
    for q in range(k):
        out[q] = flags[idx[q]]
    return out
