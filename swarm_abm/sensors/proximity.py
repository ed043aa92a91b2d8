"""The proximity ring (docs/model.md §4): readings and the near-obstacle test."""

from __future__ import annotations

import math

import numpy as np

from swarm_abm.compiling import njit
from swarm_abm.spatial import (
    _closest_on_segment,
    _discs_near,
    _ray_circle,
    _ray_segment,
    _segments_at,
    _wrap,
)


@njit
def proximity(
    robots, pos, heading, radius, angles, ray_len, discs, segs, near_value, k_num, k_off, out
):
    """Proximity readings of the given robots (docs/model.md §4), written to rows ``out[robots]``.

    Each ray starts on the body surface; with d the distance from the surface
    to the nearest hit within ``ray_len`` the reading is 1 if d < near_value
    else ``k_num / (d + k_off)``; 0 when nothing is in range.
    """
    _proximity_rays(robots, pos, heading, radius, angles, ray_len, ray_len, discs, segs,
                    near_value, k_num, k_off, 0.0, out, np.zeros(0, np.bool_))  # fmt: skip


@njit
def near_obstacle(
    robots, pos, heading, radius, angles, ray_len, discs, segs, near_value, k_num, k_off,
    threshold, out,
):  # fmt: skip
    """Whether some proximity reading of each robot exceeds ``threshold``, into ``out[robots]``.

    The same answer as reading :func:`proximity` and comparing, for a reading
    that never grows with the distance (``near_value > 0``, ``k_off > 0``,
    ``0 <= k_num / (near_value + k_off) <= 1``: the caller checks): then a ray
    reads above the threshold only if something is closer than the distance
    where the reading falls to it, so only bodies that close are looked at
    (about a centimetre with the study's numbers instead of the rays' 10 cm).
    """
    # the distance from which on every reading is <= threshold, with a margin for rounding
    reach = ray_len
    if threshold > 0.0:
        beyond = k_num / threshold - k_off
        if threshold < 1.0:  # closer than near_value a ray reads 1
            beyond = max(beyond, near_value)
        reach = min(max(beyond, 0.0) * (1.0 + 1e-6) + 1e-9, ray_len)
    _proximity_rays(robots, pos, heading, radius, angles, ray_len, reach, discs, segs,
                    near_value, k_num, k_off, threshold, np.zeros((0, 0)), out)  # fmt: skip


@njit
def _proximity_rays(
    robots, pos, heading, radius, angles, ray_len, reach, discs, segs, near_value, k_num, k_off,
    threshold, readings, near,
):  # fmt: skip
    """:func:`proximity` into ``readings``, or, when ``near`` is not empty, :func:`near_obstacle`.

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


@njit
def need_proximity(idx, body, world, prox, buf, valid):
    """Proximity readings of robots ``idx`` into rows of ``buf`` (once per tick each)."""
    pos, heading, radius = body
    discs, segs, _ = world
    angles, ray_len, sat, num, off, _, _ = prox
    count = 0
    for i in idx:
        if not valid[i]:
            count += 1
    if count == 0:
        return
    missing = np.empty(count, np.int64)
    count = 0
    for i in idx:
        if not valid[i]:
            missing[count] = i
            valid[i] = True
            count += 1
    proximity(missing, pos, heading, radius, angles, ray_len, discs, segs, sat, num,
                      off, buf)  # fmt: skip


@njit
def near_flags(idx, body, world, prox, buf, valid):
    """Whether some proximity reading of each robot of ``idx`` exceeds the near threshold."""
    pos, heading, radius = body
    discs, segs, _ = world
    angles, ray_len, sat, num, off, threshold, use_kernel = prox
    k = idx.shape[0]
    out = np.zeros(k, np.bool_)
    if use_kernel:
        flags = np.zeros(pos.shape[0], np.bool_)
        near_obstacle(idx, pos, heading, radius, angles, ray_len, discs, segs, sat, num,
                              off, threshold, flags)  # fmt: skip
        for q in range(k):
            out[q] = flags[idx[q]]
        return out
    need_proximity(idx, body, world, prox, buf, valid)
    for q in range(k):
        for r in range(buf.shape[1]):
            if buf[idx[q], r] > threshold:
                out[q] = True
                break
    return out
