"""Compiled kernels for the hot geometric work of a tick.

Everything here loops over robots and nearby bodies, which NumPy cannot do
without large temporary arrays; Numba compiles each function once and caches
the machine code on disk (``cache=True``), so only the first run after an
install pays the compile. Plugin authors never see this module: behaviours
receive ready sensor arrays.

Geometry conventions (shared by every kernel):

* *Discs* are all round bodies, robots first then landmarks, in one ``(B, 2)``
  position array with a radius per body. Robots are the first ``n`` rows.
* *Segments* are the edges of static polygons (walls, boxes, user obstacles)
  as ``(S, 4)`` rows ``x1, y1, x2, y2`` with a height per segment.

Calling convention: a kernel takes the bodies as arrays and each grid as one
plain tuple, always in this layout:

* ``grid = (x0, y0, cell, nx, ny)``: a uniform grid of ``nx`` by ``ny`` square
  cells of side ``cell`` from the corner ``(x0, y0)``; cell ``(ix, iy)`` is
  number ``iy * nx + ix``, and a point outside the grid belongs to the nearest
  border cell (:class:`swarm_abm.geometry.Grid` gives it as ``Grid.packed``).
* ``discs = (start, items, grid)``: the *disc grid*, rebuilt every tick
  (:func:`build_grid`, :func:`fill_grid`). The bodies in cell ``c`` are
  ``items[start[c]:start[c + 1]]`` (CSR: ``start`` has ``nx * ny + 1`` entries).
* ``segs = (xy, height, start, items, grid)``: the *segment grid*, built once
  per layout (``StaticWorld.segs`` in :mod:`swarm_abm.geometry`): the ``(S, 4)``
  segments, their heights, and per cell, in the same CSR form, every segment
  within a reach of the cell, so one lookup finds all walls near a robot.

Plain tuples, not named ones: Numba's dispatcher recognises a plain tuple of
arrays and numbers as fast as the items themselves, while a ``NamedTuple``
argument costs several microseconds more per call. Inside the kernels, the
helpers that run once per candidate (a neighbour, a pair of bodies) take the
arrays themselves and only the grid tuple, which holds numbers: a tuple of
arrays passed to a helper costs a reference count of its arrays per call
(tens of nanoseconds, as much as the geometry itself), a bare array nothing.
"""

from __future__ import annotations

import math

import numpy as np

from swarm_abm.compiling import njit

_EPS = 1e-12
#: The contact solver's Gauss–Seidel sweeps and overlap tolerance (m), for both ticks.
CONTACT_SWEEPS = 4
CONTACT_TOLERANCE = 5e-4


@njit
def build_grid(points, grid):
    """Bucket points into a uniform grid (counting sort).

    Args:
        points: ``(B, 2)`` positions.
        grid: ``(x0, y0, cell, nx, ny)``.

    Returns:
        The disc grid ``(start, items, grid)``: the indices of the points in
        cell ``c`` are ``items[start[c]:start[c + 1]]``. Points outside the
        grid are clamped to the border cells.

    """
    nx, ny = grid[3], grid[4]
    discs = (np.empty(nx * ny + 1, np.int64), np.empty(points.shape[0], np.int64), grid)
    fill_grid(points, discs)
    return discs


@njit
def fill_grid(points, discs):
    """:func:`build_grid` into a disc grid's ``start`` (cells + 1) and ``items`` (points) arrays."""
    start, items, grid = discs
    nx, ny = grid[3], grid[4]
    n = points.shape[0]
    cells = np.empty(n, np.int64)
    counts = np.zeros(nx * ny + 1, np.int64)
    for i in range(n):
        c = _cell(points[i, 0], points[i, 1], grid)
        cells[i] = c
        counts[c + 1] += 1
    total = 0
    for c in range(nx * ny + 1):
        total += counts[c]
        start[c] = total
    fill = start[:-1].copy()
    for i in range(n):
        c = cells[i]
        items[fill[c]] = i
        fill[c] += 1


@njit(inline="always")
def _wrap(a):
    """Angle wrapped to [-π, π)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@njit(inline="always")
def _index(v, v0, cell, n):
    """Column (or row) of a grid holding coordinate ``v``, clamped to ``0 .. n - 1``."""
    return min(max(int((v - v0) / cell), 0), n - 1)


@njit(inline="always")
def _cell(x, y, grid):
    """Number of the grid cell holding (x, y)."""
    x0, y0, cell, nx, ny = grid
    return _index(y, y0, cell, ny) * nx + _index(x, x0, cell, nx)


@njit(inline="always")
def _cell_box(xmin, xmax, ymin, ymax, grid):
    """Columns ``cx0 .. cx1`` and rows ``cy0 .. cy1`` of the cells overlapping a box."""
    x0, y0, cell, nx, ny = grid
    cx0 = _index(xmin, x0, cell, nx)
    cx1 = _index(xmax, x0, cell, nx)
    cy0 = _index(ymin, y0, cell, ny)
    cy1 = _index(ymax, y0, cell, ny)
    return cx0, cx1, cy0, cy1


@njit(inline="always")
def _discs_near(x, y, reach, start, items, grid, near):
    """The bodies listed in the cells within ``reach`` of (x, y), into ``near``.

    This is the one neighbour search over the disc grid ``(start, items,
    grid)``: cell by cell, rows upwards, so every caller visits the candidates
    in the same order.

    Returns:
        How many were written: the candidates are ``near[:m]``.

    """
    nx = grid[3]
    cx0, cx1, cy0, cy1 = _cell_box(x - reach, x + reach, y - reach, y + reach, grid)
    m = 0
    for cy in range(cy0, cy1 + 1):
        # the cells cx0 .. cx1 of a row are consecutive, so are their items
        for t in range(start[cy * nx + cx0], start[cy * nx + cx1 + 1]):
            near[m] = items[t]
            m += 1
    return m


@njit(inline="always")
def _segments_at(x, y, start, grid):
    """Range ``lo, hi`` of the segment grid's items listing the segments near (x, y)."""
    c = _cell(x, y, grid)
    return start[c], start[c + 1]


@njit(inline="always")
def _closest_on_segment(px, py, xy, g):
    """Point of segment ``xy[g]`` closest to (px, py)."""
    x1 = xy[g, 0]
    y1 = xy[g, 1]
    dx = xy[g, 2] - x1
    dy = xy[g, 3] - y1
    ll = dx * dx + dy * dy
    t = 0.0
    if ll > _EPS:
        t = ((px - x1) * dx + (py - y1) * dy) / ll
        t = min(max(t, 0.0), 1.0)
    return x1 + t * dx, y1 + t * dy


@njit(inline="always")
def _ray_circle(ox, oy, ux, uy, cx, cy, r):
    """Smallest s >= 0 with |o + s u - c| = r (u unit); inf if none; 0 if o is inside."""
    fx = ox - cx
    fy = oy - cy
    c = fx * fx + fy * fy - r * r
    if c <= 0.0:
        return 0.0
    b = fx * ux + fy * uy
    disc = b * b - c
    if disc < 0.0 or b > 0.0:
        return np.inf
    return -b - math.sqrt(disc)


@njit(inline="always")
def _ray_segment(ox, oy, ux, uy, xy, g):
    """Distance s >= 0 along the ray o + s u to segment ``xy[g]``; inf if missed."""
    x1 = xy[g, 0]
    y1 = xy[g, 1]
    ex = xy[g, 2] - x1
    ey = xy[g, 3] - y1
    den = ux * ey - uy * ex
    if abs(den) < _EPS:
        return np.inf
    wx = x1 - ox
    wy = y1 - oy
    s = (wx * ey - wy * ex) / den
    q = (wx * uy - wy * ux) / den
    if s < 0.0 or q < 0.0 or q > 1.0:
        return np.inf
    return s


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
def _band(cy, ax, ay, ux, uy, width, grid, cx0, cx1):
    """Columns ``lo .. hi`` of row ``cy`` whose cell centres may lie within ``width`` of a line.

    The line passes through (ax, ay) with unit direction (ux, uy); the result is
    clipped to ``cx0 .. cx1`` and widened by a cell on each side, so every cell
    whose centre is within ``width`` of the line is in it (a few more may be).
    A walk along a line visits the cells near it row by row: O(length / cell)
    cells instead of the O((length / cell)²) of its bounding box.
    """
    x0, y0, cell = grid[0], grid[1], grid[2]
    if abs(uy) < 1e-6:  # (nearly) along the row: the whole row may be near
        return cx0, cx1
    # centre distance to the line: |(ccx - ax) uy - (ccy - ay) ux| <= width, solved for ccx
    ccy = y0 + (cy + 0.5) * cell
    e1 = ax + ((ccy - ay) * ux - width) / uy
    e2 = ax + ((ccy - ay) * ux + width) / uy
    c1 = max((min(e1, e2) - x0) / cell - 0.5, cx0 - 2.0)
    c2 = min((max(e1, e2) - x0) / cell - 0.5, cx1 + 2.0)
    return max(int(math.floor(c1)) - 1, cx0), min(int(math.ceil(c2)) + 1, cx1)


@njit
def _segment_blocked_by_discs(ax, ay, bx, by, skip1, skip2, pos, radius, rmax, d_start, d_items,
                              d_grid):  # fmt: skip
    """True if a disc (other than skip1, skip2) crosses segment a-b.

    A disc that crosses the segment has its centre within ``rmax`` of it, so
    only the cells of the disc grid near the segment are searched (row by row,
    :func:`_band`), unless the segment comes within ``rmax`` of the grid's
    border: a body outside the grid is kept in a border cell, then every cell
    of the box around the segment is.
    """
    x0, y0, cell, nx, ny = d_grid
    half = 0.5 * math.sqrt((bx - ax) ** 2 + (by - ay) ** 2)
    length = 2.0 * half
    if length < _EPS:
        return False
    ux = (bx - ax) / length
    uy = (by - ay) / length
    xmin = min(ax, bx) - rmax
    xmax = max(ax, bx) + rmax
    ymin = min(ay, by) - rmax
    ymax = max(ay, by) + rmax
    cx0, cx1, cy0, cy1 = _cell_box(xmin, xmax, ymin, ymax, d_grid)
    inside = xmin >= x0 and ymin >= y0 and xmax <= x0 + nx * cell and ymax <= y0 + ny * cell
    width = rmax + 0.7072 * cell
    for cy in range(cy0, cy1 + 1):
        lo, hi = cx0, cx1
        if inside:
            lo, hi = _band(cy, ax, ay, ux, uy, width, d_grid, cx0, cx1)
        for t in range(d_start[cy * nx + lo], d_start[cy * nx + hi + 1]):
            j = d_items[t]
            if j == skip1 or j == skip2:
                continue
            if _ray_circle(ax, ay, ux, uy, pos[j, 0], pos[j, 1], radius[j]) < length:
                return True
    return False


@njit
def _segment_blocked_by_segments(ax, ay, bx, by, xy, start, items, grid, seg_smax):
    """True if a static segment g crosses a-b at a fraction below seg_smax[g].

    The cells searched are those of the segment's bounding box whose centre is
    within ``0.7072 * cell`` of its line (every crossing lies in one of them),
    found row by row (:func:`_band`).
    """
    x0, y0, cell, nx = grid[0], grid[1], grid[2], grid[3]
    length = math.sqrt((bx - ax) ** 2 + (by - ay) ** 2)
    if length < _EPS:
        return False
    ux = (bx - ax) / length
    uy = (by - ay) / length
    cx0, cx1, cy0, cy1 = _cell_box(min(ax, bx), max(ax, bx), min(ay, by), max(ay, by), grid)
    # distance from a cell centre to the line beyond which the cell cannot matter
    slack = cell * 0.7072
    for cy in range(cy0, cy1 + 1):
        ccy = y0 + (cy + 0.5) * cell
        lo, hi = _band(cy, ax, ay, ux, uy, slack, grid, cx0, cx1)
        for cx in range(lo, hi + 1):
            ccx = x0 + (cx + 0.5) * cell
            if abs((ccx - ax) * uy - (ccy - ay) * ux) > slack:
                continue
            c = cy * nx + cx
            for t in range(start[c], start[c + 1]):
                g = items[t]
                s = _ray_segment(ax, ay, ux, uy, xy, g)
                if s < length * seg_smax[g]:
                    return True
    return False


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
    points = np.empty((e, 2))
    for w in range(e):
        points[w, 0] = pos[emitters[w], 0]
        points[w, 1] = pos[emitters[w], 1]
    return build_grid(points, coarse)


@njit
def _link_search(emitters, max_range, pos, radius, d_grid, xy):
    """What a line-of-sight query needs once: the emitter grid, scratch lists, bounds."""
    e_start, e_items, e_grid = _emitter_grid(emitters, pos, d_grid, max_range)
    found = np.empty(emitters.shape[0], np.int64)
    heard = np.empty(emitters.shape[0], np.int64)
    ones = np.ones(xy.shape[0])  # a segment blocks the whole line
    return e_start, e_items, e_grid, found, heard, ones, radius.max()


@njit
def line_of_sight_summary(receivers, emitters, max_range, pos, radius, discs, segs, out):
    """Per receiver: links and nearest link range, into ``out[receivers] = (count, range)``.

    The same links as :func:`line_of_sight_pairs`, summarised instead of listed
    (the range is inf when there is no link).
    """
    d_start, d_items, d_grid = discs
    xy, _, s_start, s_items, s_grid = segs
    search = _link_search(emitters, max_range, pos, radius, d_grid, xy)
    e_start, e_items, e_grid, found, heard, ones, rmax = search
    for q in range(receivers.shape[0]):
        i = receivers[q]
        count, nearest = _heard(i, emitters, max_range, pos, radius, rmax, d_start, d_items,
                                d_grid, xy, s_start, s_items, s_grid, e_start, e_items, e_grid,
                                ones, found, heard)  # fmt: skip
        out[i, 0] = count
        out[i, 1] = nearest


@njit
def line_of_sight_pairs(receivers, emitters, max_range, pos, radius, discs, segs):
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
        the order of ``emitters``.

    """
    d_start, d_items, d_grid = discs
    xy, _, s_start, s_items, s_grid = segs
    search = _link_search(emitters, max_range, pos, radius, d_grid, xy)
    e_start, e_items, e_grid, found, heard, ones, rmax = search
    cap = max(16, receivers.shape[0])
    ids = np.empty((cap, 2), np.int64)
    geo = np.empty((cap, 2))
    m = 0
    for q in range(receivers.shape[0]):
        i = receivers[q]
        count, _ = _heard(i, emitters, max_range, pos, radius, rmax, d_start, d_items, d_grid,
                          xy, s_start, s_items, s_grid, e_start, e_items, e_grid, ones, found,
                          heard)  # fmt: skip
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
            geo[m, 0] = math.sqrt(dx**2 + dy**2)
            geo[m, 1] = math.atan2(dy, dx)
            m += 1
    return _grown(ids, m, m), _grown(geo, m, m)


@njit(inline="always")
def _heard(i, emitters, max_range, pos, radius, rmax, d_start, d_items, d_grid, xy, s_start,
           s_items, s_grid, e_start, e_items, e_grid, ones, found, heard):  # fmt: skip
    """The emitters body ``i`` hears: ``(count, nearest range)``, their positions in ``heard``.

    An emitter j is heard at receiver i when it is another body, its centre is
    within ``max_range`` and no other disc nor a static segment crosses the
    segment between the centres. Only the emitters of the emitter grid
    ``e_*`` (:func:`_emitter_grid`) close to the receiver are looked at. The
    grids come as bare arrays (see the module docstring: a tuple of arrays
    passed per receiver would cost reference counts), and the helper is inlined:
    called per receiver, a call with this many arguments cost 0.1 µs, a third of
    a query with no emitter in range.
    """
    r2 = max_range * max_range
    ax = pos[i, 0]
    ay = pos[i, 1]
    count = 0
    nearest = np.inf
    for t in range(_discs_near(ax, ay, max_range, e_start, e_items, e_grid, found)):
        j = emitters[found[t]]
        bx = pos[j, 0]
        by = pos[j, 1]
        d2 = (bx - ax) ** 2 + (by - ay) ** 2
        if j == i or d2 > r2:  # cheap tests first; line of sight only when in range
            continue
        if _segment_blocked_by_discs(
            ax, ay, bx, by, i, j, pos, radius, rmax, d_start, d_items, d_grid
        ) or _segment_blocked_by_segments(ax, ay, bx, by, xy, s_start, s_items, s_grid, ones):
            continue
        heard[count] = found[t]
        count += 1
        nearest = min(nearest, math.sqrt(d2))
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
def light(
    robots, pos, heading, radius, body_height, ring_height, angles,
    lights, max_distance, decay, discs, segs, out,
):  # fmt: skip
    """Light readings of the given robots (docs/model.md §4), with occlusion, into ``out[robots]``.

    ``lights`` rows are ``x, y, height, intensity``. For the 3-D distance d from
    the sensor ring to a light, divided by its intensity, the on-axis value is
    ``exp(-decay * d)`` for d <= max_distance; a sensor at angular distance α
    from the light's bearing reads that value times ``1 - 2α/π`` for α < π/2.
    Contributions of several lights add up (clipped to 1). A light is hidden
    when a body (box, wall, robot, landmark) of height h cuts the 3-D ray from
    the ring to the light below h: the horizontal crossing must happen before
    the fraction ``(h - ring) / (light height - ring)`` of the way.
    """
    d_start, d_items, d_grid = discs
    xy, seg_height, s_start, s_items, s_grid = segs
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


@njit
def _overlaps(i, pos, radius, tol, reach, d_start, d_items, d_grid, xy, s_start, s_items, s_grid,
              near):  # fmt: skip
    """True if body i overlaps another disc or a static segment by more than tol.

    ``reach`` bounds the centre distance of a disc that can overlap body i;
    ``near`` is scratch for the neighbour search.
    """
    px = pos[i, 0]
    py = pos[i, 1]
    ri = radius[i]
    for t in range(_discs_near(px, py, reach, d_start, d_items, d_grid, near)):
        j = near[t]
        if j == i:
            continue
        lim = ri + radius[j] - tol
        dx = pos[j, 0] - px
        dy = pos[j, 1] - py
        if dx * dx + dy * dy < lim * lim:
            return True
    lo, hi = _segments_at(px, py, s_start, s_grid)
    lim = ri - tol
    for t in range(lo, hi):
        qx, qy = _closest_on_segment(px, py, xy, s_items[t])
        if (qx - px) ** 2 + (qy - py) ** 2 < lim * lim:
            return True
    return False


@njit
def _mark_near(c, ring, n, start, items, grid, dirty):
    """Flag the robots (bodies below ``n``) listed within ``ring`` cells of cell ``c``."""
    nx, ny = grid[3], grid[4]
    cx = c % nx
    cy = c // nx
    lo = max(cx - ring, 0)
    hi = min(cx + ring, nx - 1)
    for row in range(max(cy - ring, 0), min(cy + ring, ny - 1) + 1):
        for t in range(start[row * nx + lo], start[row * nx + hi + 1]):
            if items[t] < n:
                dirty[items[t]] = True


@njit(inline="always")
def _friction(rx, ry, nx, ny, limit):
    """What Coulomb friction takes back of a displacement's slide along a surface.

    The slide is the part of ``(rx, ry)`` along the tangent of the unit normal
    ``(nx, ny)``; all of it is taken back up to length ``limit``, else ``limit`` of it.
    """
    along = rx * nx + ry * ny
    tx = rx - along * nx
    ty = ry - along * ny
    length = math.sqrt(tx * tx + ty * ty)
    if length <= limit:
        return tx, ty
    return tx * (limit / length), ty * (limit / length)


@njit
def move_and_collide(
    pos, heading, v, omega, dt, moving, radius, iterations, tol, friction, distance, contacts,
    grid, segs
):  # fmt: skip
    """Integrate unicycle kinematics and resolve contacts in place.

    Robots are bodies ``0..n-1`` of ``pos`` (``n = v.shape[0]``); the remaining
    discs (landmarks) never move. Moving robots advance by
    ``v dt`` along the mid-tick heading and turn by ``omega dt``; overlaps are
    then pushed apart (moving robots share a push, a robot that stands still,
    a landmark or a wall does not yield) for a few Gauss–Seidel sweeps. Any
    robot still overlapping by more than ``tol`` afterwards returns to where it
    started the tick (its heading change is kept), repeated until no overlap
    is left, so bodies never interpenetrate by more than ``tol``.

    ``friction`` is ``(mu_bodies, mu_walls)``, Coulomb coefficients of
    robot–disc and robot–segment contacts. A push of depth δ along a contact's
    normal also takes back up to μ·δ of the tick's tangential displacement
    relative to the other body (all of it when it is smaller: the robot
    sticks), as position-based contact solvers model friction. Zero gives
    frictionless sliding.

    ``grid`` is the disc grid's ``(x0, y0, cell, nx, ny)``: the bodies are
    indexed in it here, after the move. ``distance`` (per robot, m) grows by
    how far each robot moved, and ``contacts`` (per robot) by one for each
    robot that touched another body.

    Only robots that may find an overlap are visited again (``dirty``): a visit
    that found none finds none again until a body its search can see (one
    listed within ``ring`` cells of its own) has moved, so every move flags
    the robots around the mover's cell. A robot pushed out of its cell is
    visited every time. The sweeps and the checks are those of visiting every
    robot in index order each time, with the same result, at a cost that
    follows the contacts instead of the swarm.
    """
    xy, _, s_start, s_items, s_grid = segs
    mu_bodies, mu_walls = friction
    n = v.shape[0]
    old = pos[:n].copy()
    for i in range(n):
        if moving[i]:
            mid = heading[i] + 0.5 * omega[i] * dt
            pos[i, 0] += v[i] * dt * math.cos(mid)
            pos[i, 1] += v[i] * dt * math.sin(mid)
            heading[i] = _wrap(heading[i] + omega[i] * dt)
    discs = build_grid(pos, grid)
    d_start, d_items, _ = discs
    near = np.empty(pos.shape[0], np.int64)
    contact = np.zeros(n, np.int8)
    pad = 0.05
    home = np.empty(n, np.int64)  # each robot's cell, where the searches find it
    dirty = np.zeros(n, np.bool_)  # may find an overlap on its next visit
    grazing = np.zeros(n, np.bool_)  # centre on a segment: no push, yet an overlap
    reach = 0.0
    for i in range(n):
        home[i] = _cell(pos[i, 0], pos[i, 1], grid)
        dirty[i] = moving[i]
        reach = max(reach, 2.0 * radius[i] + pad)
    ring = int(math.ceil(reach / grid[2] + 1e-6))
    clean = False
    for _ in range(iterations):
        pushed = False
        for i in range(n):
            if not moving[i] or not dirty[i]:
                continue
            ri = radius[i]
            moved = False
            m = _discs_near(pos[i, 0], pos[i, 1], 2.0 * ri + pad, d_start, d_items, grid, near)
            for t in range(m):
                j = near[t]
                if j == i:
                    continue
                dx = pos[i, 0] - pos[j, 0]
                dy = pos[i, 1] - pos[j, 1]
                lim = ri + radius[j]
                d2 = dx * dx + dy * dy
                if d2 >= lim * lim:
                    continue
                d = math.sqrt(d2)
                if d < _EPS:
                    dx = 1.0
                    dy = 0.0
                    d = 1.0
                    depth = lim
                else:
                    depth = lim - d
                depth += 1e-6
                contact[i] = 1
                moved = True
                if j < n:
                    contact[j] = 1
                share = 0.5 if (j < n and moving[j]) else 1.0
                pos[i, 0] += share * depth * dx / d
                pos[i, 1] += share * depth * dy / d
                if share < 1.0:
                    pos[j, 0] -= share * depth * dx / d
                    pos[j, 1] -= share * depth * dy / d
                if mu_bodies > 0.0:  # the tick's tangential displacement relative to j
                    rx = pos[i, 0] - old[i, 0]
                    ry = pos[i, 1] - old[i, 1]
                    if j < n:
                        rx -= pos[j, 0] - old[j, 0]
                        ry -= pos[j, 1] - old[j, 1]
                    fx, fy = _friction(rx, ry, dx / d, dy / d, mu_bodies * depth)
                    pos[i, 0] -= share * fx
                    pos[i, 1] -= share * fy
                    if share < 1.0:
                        pos[j, 0] += share * fx
                        pos[j, 1] += share * fy
                if share < 1.0:
                    _mark_near(home[j], ring, n, d_start, d_items, grid, dirty)
            px = pos[i, 0]
            py = pos[i, 1]
            lo, hi = _segments_at(px, py, s_start, s_grid)
            graze = False
            for t in range(lo, hi):
                qx, qy = _closest_on_segment(px, py, xy, s_items[t])
                dx = px - qx
                dy = py - qy
                d2 = dx * dx + dy * dy
                if d2 < _EPS:
                    graze = True
                if d2 >= ri * ri or d2 < _EPS:
                    continue
                d = math.sqrt(d2)
                push = ri - d + 1e-6
                px += push * dx / d
                py += push * dy / d
                if mu_walls > 0.0:
                    fx, fy = _friction(px - old[i, 0], py - old[i, 1], dx / d, dy / d,
                                       mu_walls * push)  # fmt: skip
                    px -= fx
                    py -= fy
                contact[i] = 1
                moved = True
            pos[i, 0] = px
            pos[i, 1] = py
            if moved:
                pushed = True
                _mark_near(home[i], ring, n, d_start, d_items, grid, dirty)
            else:  # visited again only when something near moves, or if it left its cell
                dirty[i] = _cell(px, py, grid) != home[i]
                grazing[i] = graze
        if not pushed:  # a sweep found no overlap at all: nothing left to resolve
            clean = True
            break
    # guarantee: any robot still overlapping goes back to its start-of-tick position
    changed = not clean
    while changed:
        changed = False
        for i in range(n):
            if pos[i, 0] == old[i, 0] and pos[i, 1] == old[i, 1]:
                continue
            if not dirty[i] and not grazing[i]:
                continue  # found clear, and nothing near it has moved since
            if _overlaps(i, pos, radius, tol, 2.0 * radius[i] + pad, d_start, d_items, grid, xy,
                         s_start, s_items, s_grid, near):  # fmt: skip
                pos[i, 0] = old[i, 0]
                pos[i, 1] = old[i, 1]
                changed = True
                _mark_near(home[i], ring, n, d_start, d_items, grid, dirty)
            else:
                dirty[i] = _cell(pos[i, 0], pos[i, 1], grid) != home[i]
                grazing[i] = False
    for i in range(n):
        distance[i] += math.sqrt((pos[i, 0] - old[i, 0]) ** 2 + (pos[i, 1] - old[i, 1]) ** 2)
        contacts[i] += contact[i]


@njit
def ground_ellipse(robots, pos, heading, offsets, cx, cy, a, b, out):
    """Ground readings over a black elliptic (or round) base on a white floor, into ``out``."""
    k = robots.shape[0]
    m = offsets.shape[0]
    for q in range(k):
        i = robots[q]
        out[i, :] = 1.0
        c = math.cos(heading[i])
        s = math.sin(heading[i])
        for p in range(m):
            x = pos[i, 0] + c * offsets[p, 0] - s * offsets[p, 1] - cx
            y = pos[i, 1] + s * offsets[p, 0] + c * offsets[p, 1] - cy
            if (x / a) ** 2 + (y / b) ** 2 <= 1.0:
                out[i, p] = 0.0


@njit(inline="always")
def _wheels(length, theta, half_separation, max_wheel_speed):
    """The wheel mapping: ``v_l = ℓ − (L/2)·θ``, ``v_r = ℓ + (L/2)·θ``, θ as given, clamped."""
    turn = half_separation * theta
    v_left = min(max(length - turn, -max_wheel_speed), max_wheel_speed)
    v_right = min(max(length + turn, -max_wheel_speed), max_wheel_speed)
    return v_left, v_right


@njit
def wheel_speeds(length, angle, half_separation, max_wheel_speed):
    """Wheel speeds ``(v_left, v_right)`` of force vectors given as length and angle."""
    k = angle.shape[0]
    v_left = np.empty(k)
    v_right = np.empty(k)
    for q in range(k):
        v_left[q], v_right[q] = _wheels(length[q], angle[q], half_separation, max_wheel_speed)
    return v_left, v_right


@njit
def drive(force, idx, v, omega, separation, max_wheel_speed):
    """Forces ``(length, angle)`` of robots ``idx`` to unicycle speeds, into ``v``, ``omega``."""
    for q in range(idx.shape[0]):
        vl, vr = _wheels(force[q, 0], force[q, 1], 0.5 * separation, max_wheel_speed)
        v[idx[q]], omega[idx[q]] = _unicycle(vl, vr, separation)


@njit(inline="always")
def _unicycle(v_left, v_right, separation):
    """Differential drive to unicycle: ``v = (v_r + v_l)/2``, ``ω = (v_r − v_l)/L``."""
    return 0.5 * (v_right + v_left), (v_right - v_left) / separation


@njit
def unicycle(v_left, v_right, separation):
    """:func:`_unicycle` for arrays of wheel speeds."""
    k = v_left.shape[0]
    v = np.empty(k)
    omega = np.empty(k)
    for q in range(k):
        v[q], omega[q] = _unicycle(v_left[q], v_right[q], separation)
    return v, omega


# ----------------------------------------------------------- motor numerics
# The transcendental functions of the built-in behaviours, shared by their NumPy
# code and the compiled tick (swarm_abm.tick). NumPy's own atan2, tan, atan, pow,
# tanh and exp are vectorised differently from the C library's and differ from
# them in the last bit for some inputs; computing them here, once, is what lets
# both paths give the same run for a seed, bit for bit.


@njit(inline="always")
def _polar(x, y):
    """Length and angle of the vector ``(x, y)``."""
    return math.hypot(x, y), math.atan2(y, x)


@njit
def polar_of(x, y):
    """``(k, 2)`` rows ``(hypot(x, y), atan2(y, x))`` of vectors given by their coordinates."""
    k = x.shape[0]
    out = np.empty((k, 2))
    for q in range(k):
        out[q, 0], out[q, 1] = _polar(x[q], y[q])
    return out


@njit
def _ring_vector(readings, q, bx, by, gain):
    """``gain × Σ_i r_i (bx_i, by_i)`` over the readings of row ``q``, summed in ring order."""
    x = 0.0
    y = 0.0
    for i in range(bx.shape[0]):
        x += readings[q, i] * bx[i]
        y += readings[q, i] * by[i]
    return gain * x, gain * y


@njit
def ring_field(readings, bx, by, gain):
    """``(k, 2)`` polar forces of :func:`_ring_vector` for each row of ``readings``."""
    k = readings.shape[0]
    out = np.empty((k, 2))
    for q in range(k):
        x, y = _ring_vector(readings, q, bx, by, gain)
        out[q, 0], out[q, 1] = _polar(x, y)
    return out


@njit
def _wrapped_cauchy(u, rho):
    """The wrapped-Cauchy angle of the uniform ``u`` (inverse CDF), in [-π, π)."""
    theta = 2.0 * math.atan(((1.0 - rho) / (1.0 + rho)) * math.tan(math.pi * (u - 0.5)))
    return -math.pi if theta >= math.pi else theta


@njit
def wrapped_cauchy_angles(u, rho):
    """:func:`_wrapped_cauchy` of each uniform in ``u``."""
    out = np.empty(u.shape[0])
    for q in range(u.shape[0]):
        out[q] = _wrapped_cauchy(u[q], rho)
    return out


@njit(error_model="numpy")
def _stable(v, w, alpha):
    """Chambers–Mallows–Stuck: S_α(β = 0) of ``V ~ U(−π/2, π/2)``, ``W ~ Exp(1)``."""
    if alpha == 1.0:
        return math.tan(v)
    x = (math.sin(alpha * v) / math.cos(v) ** (1.0 / alpha)
         * (math.cos(v - alpha * v) / w) ** ((1.0 - alpha) / alpha))  # fmt: skip
    return 0.0 if x != x else x  # sin(αV) = 0 times inf: the symmetric limit is 0


@njit(error_model="numpy")
def stable_variates(v, w, alpha):
    """:func:`_stable` of each pair ``(v[q], w[q])`` (``w`` unused and may be empty for α = 1)."""
    out = np.empty(v.shape[0])
    for q in range(v.shape[0]):
        out[q] = _stable(v[q], w[q] if alpha != 1.0 else 1.0, alpha)
    return out


@njit
def tanh_of(x):
    """``math.tanh`` of each value of the float64 array ``x`` (the state machine's f and P2, P4)."""
    out = np.empty(x.shape[0])
    for q in range(x.shape[0]):
        out[q] = math.tanh(x[q])
    return out


@njit
def mark_visited(xy, inv_cell, off_x, off_y, hi_x, hi_y, stride, visited, coverable):
    """Mark the padded coverage cells of the points ``xy``; return how many coverable ones are new.

    The cell coordinate is ``xy / cell − offset``, clamped to ``[0, hi]`` with
    NaN sent to ``hi`` (the padding, never coverable): see
    :class:`swarm_abm.coverage.CoverageGrid`.
    """
    added = 0
    for q in range(xy.shape[0]):
        cx = xy[q, 0] * inv_cell - off_x
        cy = xy[q, 1] * inv_cell - off_y
        cx = cx if cx < hi_x else hi_x
        cy = cy if cy < hi_y else hi_y
        cx = cx if cx > 0.0 else 0.0
        cy = cy if cy > 0.0 else 0.0
        c = int(cy) * stride + int(cx)
        if not visited[c]:
            visited[c] = True
            if coverable[c]:
                added += 1
    return added
