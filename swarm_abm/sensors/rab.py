"""Range and bearing (docs/model.md §4): links from emitters to receivers in line of sight."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from swarm_abm.compiling import njit
from swarm_abm.noise import RANGE_AND_BEARING, is_on, normal, tick_of, uniform, value
from swarm_abm.spatial import (
    _discs_near,
    _segment_blocked_by_discs,
    _segment_blocked_by_segments,
    build_grid,
)


@dataclass(frozen=True)
class RangeAndBearing:
    """The range-and-bearing device's numbers (docs/model.md §4), a foot-bot's by default.

    Attributes:
        range: communication range, centre to centre (m).

    """

    range: float = 3.0


@njit
def line_of_sight_summary(receivers, emitters, max_range, pos, radius, discs, segs, noise, out):
    """Per receiver: links and nearest link range, into ``out[receivers] = (count, range)``.

    The same links as :func:`line_of_sight_pairs`, summarised instead of listed
    (the range is inf when there is no link).
    """
    d_start, d_items, d_grid = discs
    xy, _, s_start, s_items, s_grid = segs
    keys = noise[0]
    noisy, tick, std, drop, full = _noise_numbers(noise)
    search = _link_search(emitters, _reach(max_range, noisy, full), pos, radius, d_grid, xy)
    e_start, e_items, e_grid, found, heard, ones, rmax = search
    if not noisy:  # the loop without noise: _heard's noise code compiled away
        for q in range(receivers.shape[0]):
            i = receivers[q]
            count, nearest = _heard(i, emitters, max_range, pos, radius, rmax, d_start, d_items,
                                    d_grid, xy, s_start, s_items, s_grid, e_start, e_items,
                                    e_grid, ones, found, heard, False, np.uint64(0), 0, 0.0, 0.0,
                                    0.0)  # fmt: skip
            out[i, 0] = count
            out[i, 1] = nearest
        return
    for q in range(receivers.shape[0]):
        i = receivers[q]
        count, nearest = _heard(i, emitters, max_range, pos, radius, rmax, d_start, d_items,
                                d_grid, xy, s_start, s_items, s_grid, e_start, e_items, e_grid,
                                ones, found, heard, True, keys[RANGE_AND_BEARING, i], tick, std,
                                drop, full)  # fmt: skip
        out[i, 0] = count
        out[i, 1] = nearest


@njit(inline="always")
def _noise_numbers(noise):
    """``(noisy, tick, noise_std_dev, packet_drop_prob, RAB range)`` as scalars.

    :func:`_heard` takes scalars: arrays passed to it per receiver would cost
    reference counts, as much as a query (see its docstring).
    """
    if not is_on(noise, RANGE_AND_BEARING):
        return False, np.int64(0), 0.0, 0.0, 0.0
    return (True, tick_of(noise), value(noise, RANGE_AND_BEARING, 0),
            value(noise, RANGE_AND_BEARING, 1), value(noise, RANGE_AND_BEARING, 2))  # fmt: skip


@njit(inline="always")
def _reach(max_range, noisy, full):
    """How far messages are looked for: the reader's range; the RAB range ``full`` under noise.

    Under noise a message from farther than the reader's range may read closer (ARGoS
    perturbs every message the medium delivers, then the controller filters).
    """
    return max(max_range, full) if noisy else max_range


@njit(inline="always")
def _message(key, tick, j, dx, dy, std, drop):
    """A message from body ``j`` at ``(dx, dy)`` under ARGoS's noise: ``(kept, dx, dy, range)``.

    Dropped with probability ``packet_drop_prob``; else, with ``noise_std_dev``, a
    random vector is added to the vector to the emitter: its length Gaussian of that
    standard deviation, its inclination uniform in [0, π] and its azimuth uniform in
    [0, 2π), as ARGoS draws them; the range is the perturbed vector's 3-D length.
    The draws are the receiver's stream's at index ``j`` (one packet per emitter per
    tick, whatever the channel).
    """
    if drop > 0.0 and uniform(key, tick, 8 * j) < drop:
        return False, dx, dy, 0.0
    if std > 0.0:
        rho = std * normal(key, tick, 4 * j + 1)  # the uniforms of indices 8j+2, 8j+3
        incl = math.pi * uniform(key, tick, 8 * j + 4)
        azimuth = 2.0 * math.pi * uniform(key, tick, 8 * j + 5)
        dx += rho * math.sin(incl) * math.cos(azimuth)
        dy += rho * math.sin(incl) * math.sin(azimuth)
        dz = rho * math.cos(incl)
        return True, dx, dy, math.sqrt(dx * dx + dy * dy + dz * dz)
    return True, dx, dy, math.sqrt(dx * dx + dy * dy)


@njit
def line_of_sight_pairs(receivers, emitters, max_range, pos, radius, discs, segs, noise):
    """Range-and-bearing links from emitters to receivers (docs/model.md §4, RAB).

    A link exists when the centres are within ``max_range`` and no other body
    (disc or static segment) crosses the segment between them. Only the
    emitters near each receiver are looked at (an emitter grid), and only the
    links found are kept: the work and the memory grow with the receivers and
    their links, not with receivers × emitters.

    Returns:
        ``(ids, geo)``: per link, ``ids[m] = (position of the receiver in
        receivers, emitter body index)`` and ``geo[m] = (centre distance,
        world-frame angle from receiver to emitter)``; a receiver's links in
        the order of ``emitters``. Under noise (:func:`_message`) a link is a
        message kept, its range and angle those of the perturbed vector.

    """
    d_start, d_items, d_grid = discs
    xy, _, s_start, s_items, s_grid = segs
    keys = noise[0]
    noisy, tick, std, drop, full = _noise_numbers(noise)
    search = _link_search(emitters, _reach(max_range, noisy, full), pos, radius, d_grid, xy)
    e_start, e_items, e_grid, found, heard, ones, rmax = search
    cap = max(16, receivers.shape[0])
    ids = np.empty((cap, 2), np.int64)
    geo = np.empty((cap, 2))
    m = 0
    for q in range(receivers.shape[0]):
        i = receivers[q]
        key = keys[RANGE_AND_BEARING, i] if noisy else np.uint64(0)
        count, _ = _heard(i, emitters, max_range, pos, radius, rmax, d_start, d_items, d_grid,
                          xy, s_start, s_items, s_grid, e_start, e_items, e_grid, ones, found,
                          heard, noisy, key, tick, std, drop, full)  # fmt: skip
        if m + count > cap:  # grow the buffers: only the links found are ever held
            cap = max(2 * cap, m + count)
            ids = _grown(ids, m, cap)
            geo = _grown(geo, m, cap)
        for t in range(1, count):  # a receiver's links in the order of emitters (few: insertion)
            h = heard[t]
            u = t - 1
            while u >= 0 and heard[u] > h:
                heard[u + 1] = heard[u]
                u -= 1
            heard[u + 1] = h
        for t in range(count):
            j = emitters[heard[t]]
            dx = pos[j, 0] - pos[i, 0]
            dy = pos[j, 1] - pos[i, 1]
            ids[m, 0] = q
            ids[m, 1] = j
            if noisy:
                _, dx, dy, geo[m, 0] = _message(key, tick, j, dx, dy, std, drop)
            else:
                geo[m, 0] = math.sqrt(dx**2 + dy**2)
            geo[m, 1] = math.atan2(dy, dx)
            m += 1
    return _grown(ids, m, m), _grown(geo, m, m)


@njit
def _emitter_grid(emitters, pos, grid, reach):
    """The emitters in a grid over the disc grid's area, for searches within ``reach``.

    Its cells are a whole number of the disc grid's, about ``reach`` wide, or
    wider when the emitters are few (about one emitter per cell), so building
    it costs O(emitters) and a search looks at a few cells.

    Returns:
        ``(start, items, grid)`` as :func:`build_grid`; ``items`` are positions
        in ``emitters``.

    """
    x0, y0, cell, nx, ny = grid
    e = emitters.shape[0]
    wide = max(reach, cell * math.sqrt(nx * ny / max(e, 1)))
    f = max(1, min(int(wide / cell), max(nx, ny)))
    coarse = (x0, y0, cell * f, (nx + f - 1) // f, (ny + f - 1) // f)
    return build_grid(pos[emitters], coarse)


@njit
def _link_search(emitters, max_range, pos, radius, d_grid, xy):
    """What a line-of-sight query needs once: the emitter grid, scratch lists, bounds."""
    e_start, e_items, e_grid = _emitter_grid(emitters, pos, d_grid, max_range)
    found = np.empty(emitters.shape[0], np.int64)
    heard = np.empty(emitters.shape[0], np.int64)
    ones = np.ones(xy.shape[0])  # a segment blocks the whole line
    return e_start, e_items, e_grid, found, heard, ones, radius.max()


@njit(inline="always")
def _heard(i, emitters, max_range, pos, radius, rmax, d_start, d_items, d_grid, xy, s_start,
           s_items, s_grid, e_start, e_items, e_grid, ones, found, heard, noisy, key, tick, std,
           drop, full):  # fmt: skip
    """The emitters body ``i`` hears: ``(count, nearest range)``, their positions in ``heard``.

    An emitter j is heard at receiver i when it is another body, its centre is
    closer than ``max_range`` (a strict test, as the study's code's) and no other
    disc nor a static segment crosses the segment between the centres. Only the
    emitters of the emitter grid ``e_*`` (:func:`_emitter_grid`) close to the
    receiver are looked at. The grids come as bare arrays (a tuple of arrays passed
    per receiver would cost reference counts), and the helper is inlined: called per
    receiver, a call with this many arguments cost 0.1 µs, a third of a query with
    no emitter in range.

    Under noise (``noisy``: ``key`` the receiver's stream, ``std`` and ``drop``
    noise_std_dev and packet_drop_prob, ``full`` the RAB range) every message
    within the RAB range goes through :func:`_message`, and those kept whose
    perturbed range is within ``max_range`` are heard.
    """
    reach = _reach(max_range, noisy, full)
    r2 = reach * reach
    ax = pos[i, 0]
    ay = pos[i, 1]
    count = 0
    nearest = np.inf
    for t in range(_discs_near(ax, ay, reach, e_start, e_items, e_grid, found)):
        j = emitters[found[t]]
        bx = pos[j, 0]
        by = pos[j, 1]
        d2 = (bx - ax) ** 2 + (by - ay) ** 2
        if j == i or d2 >= r2:  # strict (the study's `range < limit`); line of sight last
            continue
        if _segment_blocked_by_discs(
            ax, ay, bx, by, i, j, pos, radius, rmax, d_start, d_items, d_grid
        ) or _segment_blocked_by_segments(ax, ay, bx, by, xy, s_start, s_items, s_grid, ones):
            continue
        if noisy:
            kept, _, _, d = _message(key, tick, j, bx - ax, by - ay, std, drop)
            if not kept or d > max_range:
                continue
        else:
            d = math.sqrt(d2)
        heard[count] = found[t]
        count += 1
        nearest = min(nearest, d)
    return count, nearest


@njit
def _grown(rows, m, cap):
    """A ``(cap, w)`` copy of ``rows`` whose first ``m`` rows are kept."""
    out = np.empty((cap, rows.shape[1]), rows.dtype)
    for r in range(m):
        for c in range(rows.shape[1]):
            out[r, c] = rows[r, c]
    return out


@njit
def heard(receivers, channel, max_range, body, world, broadcast, noise):
    """Rows ``receivers``: ``(count, nearest range)`` of last tick's messages on ``channel``.

    ``noise``: the devices' noise (:func:`swarm_abm.noise.kernel_noise`; this one's:
    :func:`_message`).
    """
    pos, _, radius = body
    discs, segs, _ = world
    m = 0
    for j in range(broadcast.shape[0]):
        if broadcast[j, channel] != 0:
            m += 1
    emitters = np.empty(m, np.int64)
    m = 0
    for j in range(broadcast.shape[0]):
        if broadcast[j, channel] != 0:
            emitters[m] = j
            m += 1
    summary = np.empty((pos.shape[0], 2))
    line_of_sight_summary(receivers, emitters, max_range, pos, radius, discs, segs, noise,
                          summary)  # fmt: skip
    return summary
