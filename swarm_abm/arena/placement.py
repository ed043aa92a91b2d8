"""Random placement: one concrete layout of an arena for one run.

:func:`build_layout` draws, in this order, landmarks (random layout only), boxes,
then robots; when the robots do not fit among the boxes, the boxes are drawn again
(up to :data:`LAYOUT_REDRAWS` times). An impossible request (too many boxes or
robots for the room) raises :class:`~swarm_abm.errors.SwarmConfigError` after a
bounded number of attempts. Boxes (uniform position and orientation) stay inside
the interior, clear of obstacles, landmarks, each other (and of the start area with
``clear_of_start``); robot centres are uniform in the start area, discs inside the
interior, at least 1 mm clear of obstacles, landmarks and each other.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import shapely
import shapely.affinity
from shapely import STRtree
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from swarm_abm.arena.checks import _landmark_capacity
from swarm_abm.arena.spec import ArenaSpec, Layout, _fmt
from swarm_abm.errors import LayoutError, SwarmConfigError
from swarm_abm.schema import whole

LAYOUT_REDRAWS = 20
"""Box layouts drawn, one after another, until the robots fit among the boxes (the
study's simulator skipped such seeds; a redraw keeps the run's seed usable)."""

ROBOT_CLEARANCE = 0.001
"""Gap (m) kept between a starting robot and walls, obstacles, landmarks and other robots."""


# ---------------------------------------------------------------------- placement


def build_layout(
    spec: ArenaSpec,
    *,
    n_robots: int,
    rng: np.random.Generator,
    n_boxes: int | None = None,
    robot_radius: float = 0.085037,
    max_tries: int = 2000,
    argos_seed: int | None = None,
) -> Layout:
    """Draw one concrete layout of an arena for one run.

    Randomness comes only from ``rng`` and is drawn in a fixed order (landmarks,
    boxes, robot positions, robot headings), so the same seed gives the same
    layout.

    Args:
        spec: The arena.
        n_robots: Number of robots to place in the start area (>= 1).
        rng: The run's random generator.
        n_boxes: Number of random boxes; ``None`` uses ``spec.boxes``.
        robot_radius: Robot body radius, metres.
        max_tries: Bound on redraws: of the whole landmark set, and of
            consecutive rejected candidates for one box or one robot.
        argos_seed: When given, the boxes and robots are those ARGoS placed for
            this ``random_seed`` (:mod:`swarm_abm.arena.argos`), and ``rng`` is
            not drawn from.

    Returns:
        The layout.

    Raises:
        SwarmConfigError: If an argument is invalid or the landmarks, boxes or
            robots cannot be placed within ``max_tries`` attempts.

    """
    src = spec.source
    n_robots = whole(n_robots, "robots", 1, source=src)
    n_boxes = whole(spec.boxes if n_boxes is None else n_boxes, "boxes", 0, source=src)
    max_tries = whole(max_tries, "max_tries", 1, source=src)
    if (
        isinstance(robot_radius, bool)
        or not isinstance(robot_radius, int | float | np.floating)
        or not math.isfinite(robot_radius)
        or robot_radius <= 0
    ):
        raise SwarmConfigError(
            "must be a positive number",
            source=src,
            key="robot_radius",
            value=robot_radius,
            allowed="a number > 0",
        )
    robot_radius = float(robot_radius)

    landmarks = _place_landmarks(spec, rng, max_tries)
    if argos_seed is not None:
        from swarm_abm.arena.argos import argos_placement

        boxes, positions, headings = argos_placement(spec, seed=argos_seed, n_robots=n_robots,
                                                     n_boxes=n_boxes)  # fmt: skip
    else:
        for attempt in range(LAYOUT_REDRAWS):
            boxes = _place_boxes(spec, n_boxes, landmarks, rng, max_tries)
            try:
                positions = _place_robots(spec, n_robots, spec.obstacles + boxes, landmarks,
                                          robot_radius, rng, max_tries)  # fmt: skip
                break
            except SwarmConfigError as err:
                if n_boxes == 0:
                    raise
                if attempt == LAYOUT_REDRAWS - 1:
                    raise LayoutError(
                        f"{err.problem}, among {n_boxes} boxes drawn {LAYOUT_REDRAWS} times",
                        source=err.source,
                        key=err.key,
                        value=err.value,
                        allowed="enlarge [start] half_size or use fewer robots or boxes",
                    ) from None
        headings = rng.uniform(-math.pi, math.pi, n_robots)
        headings[headings >= math.pi] = -math.pi
    return Layout(
        spec=spec,
        walls=spec.walls,
        obstacles=spec.obstacles + boxes,
        n_boxes=len(boxes),
        landmarks=landmarks,
        landmark_radius=spec.landmark_radius,
        robot_positions=positions,
        robot_headings=headings,
        robot_radius=robot_radius,
        base=spec.base,
        base_centre=spec.base_centre,
        base_radius=spec.base_radius,
        lights=spec.lights,
        interior=spec.interior,
        bounds=spec.bounds,
        free_space=_free_space(spec, boxes, landmarks),
    )


def _free_space(spec: ArenaSpec, boxes: tuple[Polygon, ...], landmarks: np.ndarray) -> BaseGeometry:
    """Return the interior minus obstacles and landmark discs.

    Placement keeps boxes and landmark discs disjoint from each other and from
    the fixed obstacles, so only the fixed obstacles need a (slow) union; the
    rest is one valid multipolygon.
    """
    discs = shapely.buffer(shapely.points(landmarks), spec.landmark_radius, quad_segs=16)
    fixed = shapely.get_parts(shapely.union_all(spec.obstacles)) if spec.obstacles else []
    parts = np.concatenate(
        [np.asarray(fixed, dtype=object), np.asarray(boxes, dtype=object), discs]
    )
    if len(parts) == 0:
        return spec.interior
    return spec.interior.difference(shapely.multipolygons(parts))


def _kd_tree(points: np.ndarray) -> Any:
    from scipy.spatial import cKDTree  # imported here: slow to import, rarely needed

    return cKDTree(points)


def _place_landmarks(spec: ArenaSpec, rng: np.random.Generator, max_tries: int) -> np.ndarray:
    """Return fixed landmarks as given; redraw random ones as a whole set until valid."""
    if spec.landmark_layout != "random":
        return np.array(spec.landmark_positions, dtype=np.float64).reshape(-1, 2)
    m, rad = spec.landmark_count, spec.landmark_radius
    x0, y0, x1, y1 = spec.interior.bounds
    lo, hi = np.array([x0 + rad, y0 + rad]), np.array([x1 - rad, y1 - rad])
    sep = max(spec.landmark_min_separation, 2 * rad)
    few = m <= 64
    upper = np.triu_indices(m, 1) if few else None
    if m > _landmark_capacity(spec.interior, rad, spec.landmark_min_separation):
        max_tries = 0  # impossible: report at once
    tree = STRtree(spec.obstacles)
    for _ in range(max_tries):
        pts = rng.uniform(lo, hi, size=(m, 2))
        if spec.base_radius is not None:
            d = np.hypot(*(pts - np.asarray(spec.base_centre)).T)
            if np.any(d < spec.base_radius + rad):
                continue
        elif np.any(shapely.distance(shapely.points(pts), spec.base) < rad):
            continue
        if tree.query(shapely.points(pts), predicate="dwithin", distance=rad).size:
            continue
        if few:
            diff = pts[:, None, :] - pts[None, :, :]
            if np.any((diff**2).sum(-1)[upper] < sep**2):
                continue
        elif len(_kd_tree(pts).query_pairs(sep, output_type="ndarray")):
            continue
        return pts
    raise LayoutError(
        f"could not draw {m} random landmarks clear of the base and obstacles and "
        f"{_fmt(spec.landmark_min_separation)} m apart in {max_tries} tries",
        source=spec.source,
        key="landmarks.count",
        value=m,
        allowed="fewer landmarks, a smaller min_separation or a larger arena",
    )


_BATCH = 64
"""Candidates drawn per vectorised batch when placing boxes and robots."""

_MAX_CELLS = 4_000_000
"""Largest spatial-hash grid; beyond it (absurdly large start areas) check all pairs."""

_CORNERS = np.array([(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)])
"""A box's corners in its own frame, in units of its half-extents."""


class _Grid:
    """Spatial hash of placed centres: at most one per cell, so neighbours are cheap.

    Cells have side ``spacing / sqrt(2)``, ``spacing`` being a lower bound on the
    distance between placed centres, so no cell holds two; every placed centre within
    ``reach`` of a point lies in the ``(2k+1)^2`` cells around it. Each placed item is
    a row of ``width`` numbers: its centre (:attr:`pos`), then what the caller keeps
    (a box's angle).
    """

    def __init__(
        self,
        lo: np.ndarray,
        hi: np.ndarray,
        spacing: float,
        reach: float,
        capacity: int,
        width: int = 2,
    ) -> None:
        self.lo = lo
        self.cell = spacing / math.sqrt(2)
        self.k = k = math.ceil(reach / self.cell)
        self.offsets = np.arange(-k, k + 1)
        self.rows = np.empty((capacity, width))
        self.pos = self.rows[:, :2]
        self.count = 0
        shape = np.floor((hi - lo) / self.cell).astype(np.int64) + 1 + 2 * k
        cells = int(shape[0]) * int(shape[1])
        self.grid = np.full(tuple(shape), -1, dtype=np.int64) if cells <= _MAX_CELLS else None

    def _cells(self, c: np.ndarray) -> np.ndarray:
        return np.floor((c - self.lo) / self.cell).astype(np.int64) + self.k

    def near(self, c: np.ndarray) -> np.ndarray:
        """Return, per point, indices of placed centres that may be within reach (-1 = none)."""
        if self.count == 0:
            return np.full((len(c), 0), -1, dtype=np.int64)
        if self.grid is None:
            return np.broadcast_to(np.arange(self.count), (len(c), self.count))
        ij = self._cells(c)
        occ = self.grid[
            ij[:, 0, None, None] + self.offsets[None, :, None],
            ij[:, 1, None, None] + self.offsets[None, None, :],
        ]
        return occ.reshape(len(c), -1)

    def add(self, rows: np.ndarray) -> None:
        """Record accepted items, shape (m, width), centre first."""
        m = len(rows)
        self.rows[self.count : self.count + m] = rows
        if self.grid is not None:
            ij = self._cells(rows[:, :2])
            self.grid[ij[:, 0], ij[:, 1]] = np.arange(self.count, self.count + m)
        self.count += m


def _accept_in_order(
    ok: np.ndarray, clash: np.ndarray, need: int, misses: int, max_tries: int
) -> tuple[np.ndarray, int]:
    """Accept batch candidates one by one, in draw order, like sequential sampling.

    ``ok`` says which candidates are clear of everything placed before the batch,
    ``clash`` (symmetric, over the ``ok`` ones) which pairs conflict. Stops once
    ``need`` are accepted or ``max_tries`` consecutive candidates were rejected
    (``misses`` of them before the batch). Returns the draw indices accepted and the
    updated miss count.
    """
    idx = np.flatnonzero(ok)
    blocked = np.zeros(len(idx), dtype=bool)
    accepted: list[int] = []
    last = -1  # draw index of the last candidate looked at
    for j, i in enumerate(idx.tolist()):
        misses += i - last - 1  # candidates rejected before this one
        last = i
        if misses >= max_tries:
            break
        if blocked[j]:
            misses += 1
            continue
        accepted.append(i)
        misses = 0
        if len(accepted) == need:
            break
        blocked |= clash[j]
    else:
        misses += len(ok) - last - 1
    return np.array(accepted, dtype=np.int64), misses


def _rects_overlap(
    c1: np.ndarray, u1: np.ndarray, h1: np.ndarray, c2: np.ndarray, u2: np.ndarray, h2: np.ndarray
) -> np.ndarray:
    """Return, per pair, whether two rotated rectangles intersect (touching counts).

    Separating-axis test. Each rectangle is its centre ``c`` (P, 2), the unit
    vector ``u`` (P, 2) along its first side and its half-extents ``h`` (2,) or
    (P, 2).
    """
    v1 = np.stack([-u1[:, 1], u1[:, 0]], -1)
    v2 = np.stack([-u2[:, 1], u2[:, 0]], -1)
    h1 = np.broadcast_to(h1, c1.shape)
    h2 = np.broadcast_to(h2, c2.shape)
    axes = np.stack([u1, v1, u2, v2], 1)  # (P, 4, 2)

    def extent(u: np.ndarray, v: np.ndarray, h: np.ndarray) -> np.ndarray:
        return h[:, None, 0] * np.abs(np.einsum("pad,pd->pa", axes, u)) + h[:, None, 1] * np.abs(
            np.einsum("pad,pd->pa", axes, v)
        )

    gap = np.abs(np.einsum("pad,pd->pa", axes, c2 - c1))
    return np.all(gap <= extent(u1, v1, h1) + extent(u2, v2, h2), axis=1)


def _place_in_batches(
    spec: ArenaSpec,
    grid: _Grid,
    n: int,
    max_tries: int,
    draw: Callable[[], tuple[np.ndarray, ...]] | None,
    *,
    what: str,
    key: str,
    allowed: str,
) -> None:
    """Random sequential placement in vectorised batches: the loop boxes and robots share.

    ``draw`` draws one batch: its candidates (rows of ``grid``, centre first), whether
    each is clear of everything placed before the batch, and the symmetric clash matrix
    over those; ``None`` when nothing can fit. The batch is accepted in draw order
    (:func:`_accept_in_order`) into ``grid``, until it holds ``n`` items; after
    ``max_tries`` consecutive rejections a :class:`LayoutError` names ``what`` (the
    items and their rules), the arena or model ``key`` and what is ``allowed``.
    """
    misses = 0
    while draw is not None and grid.count < n and misses < max_tries:
        candidates, ok, clash = draw()
        accepted, misses = _accept_in_order(ok, clash, n - grid.count, misses, max_tries)
        grid.add(candidates[accepted])
    if grid.count < n:
        raise LayoutError(
            f"placed only {grid.count} of {n} {what} after {max_tries} consecutive failed tries",
            source=spec.source,
            key=key,
            value=n,
            allowed=allowed,
        )


def _place_boxes(
    spec: ArenaSpec, n: int, landmarks: np.ndarray, rng: np.random.Generator, max_tries: int
) -> tuple[Polygon, ...]:
    """Random sequential placement of rotated boxes, in vectorised candidate batches."""
    if n == 0:
        return ()
    half = np.array(spec.box_size) / 2
    a, b = half
    x0, y0, x1, y1 = spec.interior.bounds
    inset = min(a, b)  # no valid centre is closer than this to a wall
    lo, hi = np.array([x0 + inset, y0 + inset]), np.array([x1 - inset, y1 - inset])
    if np.any(hi < lo):
        hi = lo  # the box cannot fit; every candidate fails the interior test
    inner, outer = 2 * inset, 2 * math.hypot(a, b)  # centre distances: surely / possibly overlap
    start_c = np.repeat([spec.start_centre], _BATCH, 0)
    start_u = np.repeat([[1.0, 0.0]], _BATCH, 0)
    start_h = np.repeat([spec.start_half_size], _BATCH, 0)
    fixed = STRtree(spec.obstacles) if spec.obstacles else None
    # disjoint boxes inside the interior bound how many fit
    capacity = min(n, int(spec.interior.area / (4 * a * b)) + 1)
    grid = _Grid(lo, hi, inner, outer, capacity, width=3)  # rows: x, y, angle

    def overlap(c1: np.ndarray, u1: np.ndarray, c2: np.ndarray, u2: np.ndarray) -> np.ndarray:
        # centres closer than inner surely overlap, farther than outer cannot
        d = np.hypot(*(c2 - c1).T)
        hit = d < inner
        test = ~hit & (d < outer)
        hit[test] = _rects_overlap(c1[test], u1[test], half, c2[test], u2[test], half)
        return hit

    def draw() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        c = rng.uniform(lo, hi, size=(_BATCH, 2))
        theta = rng.uniform(0.0, math.pi, size=_BATCH)
        u = _unit(theta)
        corners = _box_corners(c, u, half)
        ok = np.all((corners >= (x0, y0)) & (corners <= (x1, y1)), axis=(1, 2))
        if spec.boxes_clear_of_start:
            ok &= ~_rects_overlap(c, u, half, start_c, start_u, start_h)
        if len(landmarks):
            # landmark centres in each box's frame, then distance to the rectangle
            rel = landmarks[None, :, :] - c[:, None, :]
            along = np.abs(np.einsum("kmd,kd->km", rel, u))
            across = np.abs(rel[..., 1] * u[:, None, 0] - rel[..., 0] * u[:, None, 1])
            gap = np.hypot(np.maximum(along - a, 0.0), np.maximum(across - b, 0.0))
            ok &= np.all(gap > spec.landmark_radius, axis=1)
        if fixed is not None and ok.any():
            idx = np.flatnonzero(ok)
            hit = fixed.query(shapely.polygons(corners[idx]), predicate="intersects")[0]
            ok[idx[hit]] = False
        # boxes placed before this batch
        near = grid.near(c)
        rows, cols = np.nonzero((near >= 0) & ok[:, None])
        if rows.size:
            j = near[rows, cols]
            hit = overlap(c[rows], u[rows], grid.pos[j], _unit(grid.rows[j, 2]))
            ok[rows[hit]] = False
        # the batch's own survivors against each other
        idx = np.flatnonzero(ok)
        clash = np.zeros((len(idx), len(idx)), dtype=bool)
        p, q = np.triu_indices(len(idx), 1)
        hit = overlap(c[idx[p]], u[idx[p]], c[idx[q]], u[idx[q]])
        clash[p[hit], q[hit]] = clash[q[hit], p[hit]] = True
        return np.column_stack([c, theta]), ok, clash

    _place_in_batches(
        spec, grid, n, max_tries, draw, key="boxes", allowed="use fewer boxes or a larger arena",
        what=f"boxes ({_fmt(2 * a)} x {_fmt(2 * b)} m) clear of the walls, obstacles, "
        "landmarks, start area and each other",
    )  # fmt: skip
    return tuple(shapely.polygons(_box_corners(grid.pos, _unit(grid.rows[:, 2]), half)))


def _unit(theta: np.ndarray) -> np.ndarray:
    return np.stack([np.cos(theta), np.sin(theta)], -1)


def _box_corners(c: np.ndarray, u: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Return the (k, 4, 2) corners of boxes centred at ``c``, axis ``u``, half-extents ``half``."""
    local = _CORNERS * half
    cos, sin = u[:, None, 0], u[:, None, 1]
    x = c[:, None, 0] + local[None, :, 0] * cos - local[None, :, 1] * sin
    y = c[:, None, 1] + local[None, :, 0] * sin + local[None, :, 1] * cos
    return np.stack([x, y], -1)


def _place_robots(
    spec: ArenaSpec,
    n: int,
    obstacles: tuple[Polygon, ...],
    landmarks: np.ndarray,
    radius: float,
    rng: np.random.Generator,
    max_tries: int,
) -> np.ndarray:
    """Random sequential placement of robot centres in the start rectangle."""
    (sx, sy), (hx, hy) = spec.start_centre, spec.start_half_size
    x0, y0, x1, y1 = spec.interior.bounds
    inset = radius + ROBOT_CLEARANCE
    lo = np.array([max(sx - hx, x0 + inset), max(sy - hy, y0 + inset)])
    hi = np.array([min(sx + hx, x1 - inset), min(sy + hy, y1 - inset)])
    spacing = 2 * radius + 2 * ROBOT_CLEARANCE
    lm_d2 = (radius + spec.landmark_radius + ROBOT_CLEARANCE) ** 2
    tree = STRtree(obstacles) if obstacles else None
    fits = bool(np.all(hi >= lo))
    if not fits:
        hi = lo
    # disjoint discs of radius spacing / 2 around the centres bound how many fit
    span = hi - lo + spacing
    capacity = min(n, int(span[0] * span[1] / (math.pi * (spacing / 2) ** 2)) + 1)
    grid = _Grid(lo, hi, spacing, spacing, capacity)

    def draw() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        c = rng.uniform(lo, hi, size=(_BATCH, 2))
        near = grid.near(c)
        full = near >= 0
        d2 = ((grid.pos[np.where(full, near, 0)] - c[:, None, :]) ** 2).sum(-1)
        ok = ~np.any(full & (d2 < spacing**2), axis=1)
        if len(landmarks):
            d2 = ((c[:, None, :] - landmarks[None, :, :]) ** 2).sum(-1)
            ok &= np.all(d2 >= lm_d2, axis=1)
        if tree is not None and ok.any():
            idx = np.flatnonzero(ok)
            hit = tree.query(shapely.points(c[idx]), predicate="dwithin", distance=inset)[0]
            ok[idx[hit]] = False
        idx = np.flatnonzero(ok)
        diff = c[idx, None, :] - c[None, idx, :]
        clash = (diff**2).sum(-1) < spacing**2
        return c, ok, clash

    _place_in_batches(
        spec, grid, n, max_tries, draw if fits else None, key="robots",
        allowed="enlarge [start] half_size or use fewer robots",
        what=f"robots (radius {_fmt(radius)} m) without overlap in the start area "
        f"{_fmt(2 * hx)} x {_fmt(2 * hy)} m",
    )  # fmt: skip
    return grid.pos
