"""The spatial grid and the geometry of discs, segments and rays, for the compiled kernels.

The sensors (:mod:`swarm_abm.sensors`) and the physics (:mod:`swarm_abm.physics`)
build on these. Everything loops over robots and nearby bodies, which NumPy
cannot do without large temporary arrays; the kernels are compiled once and
cached (:mod:`swarm_abm.compiling`).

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


@njit
def build_grid(points, grid):
    """The disc grid ``(start, items, grid)`` of the ``(B, 2)`` points (a counting sort)."""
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
    length = math.sqrt((bx - ax) ** 2 + (by - ay) ** 2)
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
