"""The static world compiled for the kernels: segments, their grid, the disc grid.

A :class:`~swarm_abm.arena.Layout` describes walls, boxes and obstacles as
shapely polygons. The kernels (:mod:`swarm_abm.spatial`) want flat arrays, so
:func:`compile_world` turns every polygon edge into a segment and indexes the
segments in a uniform grid: a cell lists every segment within ``reach`` of the
cell (queried once with a shapely ``STRtree``), so a robot anywhere in a cell
finds all the walls its rays or its body can touch in one lookup, and a cell
with an empty list means "nothing static nearby" at no cost. The kernels take
each grid as one tuple (:attr:`StaticWorld.segs`, :attr:`Grid.packed`; the
layouts are described in :mod:`swarm_abm.spatial`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import shapely

from swarm_abm.arena import Layout


@dataclass(frozen=True)
class Grid:
    """A uniform grid over the arena: origin, cell size and cell counts."""

    x0: float
    y0: float
    cell: float
    nx: int
    ny: int

    @classmethod
    def covering(cls, bounds: tuple[float, float, float, float], cell: float) -> Grid:
        """A grid with cells of ``cell`` metres covering ``bounds`` (xmin, xmax, ymin, ymax)."""
        xmin, xmax, ymin, ymax = bounds
        nx = max(1, int(np.ceil((xmax - xmin) / cell)))
        ny = max(1, int(np.ceil((ymax - ymin) / cell)))
        return cls(float(xmin), float(ymin), float(cell), nx, ny)

    @cached_property
    def packed(self) -> tuple[float, float, float, int, int]:
        """The grid as the kernels take it: ``(x0, y0, cell, nx, ny)``."""
        return self.x0, self.y0, self.cell, self.nx, self.ny

    def cell_boxes(self) -> np.ndarray:
        """One shapely box per cell, row-major (cell index = iy * nx + ix)."""
        ix, iy = np.meshgrid(np.arange(self.nx), np.arange(self.ny))
        x = self.x0 + ix.ravel() * self.cell
        y = self.y0 + iy.ravel() * self.cell
        return shapely.box(x, y, x + self.cell, y + self.cell)


@dataclass(frozen=True)
class StaticWorld:
    """Static geometry of one layout in kernel form.

    Attributes:
        segments: ``(S, 4)`` polygon edges ``x1, y1, x2, y2``.
        segment_height: ``(S,)`` height of the body each edge belongs to.
        seg_grid: the grid whose cells list nearby segments.
        seg_start: CSR offsets into ``seg_items`` per cell.
        seg_items: segment indices.
        disc_grid: the grid used for discs (robots and landmarks) each tick.
        reach: the distance from a cell within which segments are listed.

    """

    segments: np.ndarray
    segment_height: np.ndarray
    seg_grid: Grid
    seg_start: np.ndarray
    seg_items: np.ndarray
    disc_grid: Grid
    reach: float

    @cached_property
    def segs(self) -> tuple:
        """The segment grid as the kernels take it (:mod:`swarm_abm.spatial` has the layout)."""
        return (
            self.segments,
            self.segment_height,
            self.seg_start,
            self.seg_items,
            self.seg_grid.packed,
        )


def polygon_segments(polygons: list[shapely.Polygon]) -> tuple[np.ndarray, np.ndarray]:
    """The polygons' exterior and interior edges as ``(S, 4)`` rows, and each edge's polygon."""
    rows: list[np.ndarray] = []
    owner: list[np.ndarray] = []
    for k, poly in enumerate(polygons):
        for ring in [poly.exterior, *poly.interiors]:
            xy = np.asarray(ring.coords)
            edges = np.hstack([xy[:-1], xy[1:]])
            rows.append(edges)
            owner.append(np.full(len(edges), k))
    if not rows:
        return np.zeros((0, 4)), np.zeros(0, dtype=np.int64)
    return np.vstack(rows), np.concatenate(owner)


def compile_world(
    layout: Layout, *, reach: float, seg_cell: float = 0.25, disc_cell: float = 0.3
) -> StaticWorld:
    """Compile a layout's walls and obstacles for the kernels.

    Args:
        layout: the arena layout of one run.
        reach: segments within this distance of a cell are listed in it; it must
            cover a robot's radius plus its sensor range (plus a margin for
            motion within a tick).
        seg_cell: cell size of the segment grid (m).
        disc_cell: cell size of the per-tick disc grid (m).

    """
    polygons = list(layout.walls) + list(layout.obstacles)
    heights = np.full(len(polygons), float(layout.spec.obstacle_height))
    heights[: len(layout.walls)] = layout.spec.wall_height
    segments, owner = polygon_segments(polygons)
    segment_height = heights[owner]
    seg_grid = Grid.covering(layout.bounds, seg_cell)
    cells = shapely.buffer(seg_grid.cell_boxes(), reach, quad_segs=2)
    counts = np.zeros(seg_grid.nx * seg_grid.ny + 1, dtype=np.int64)
    items = np.zeros(0, dtype=np.int64)
    if len(segments):
        tree = shapely.STRtree(shapely.linestrings(segments.reshape(-1, 2, 2)))
        cell_idx, seg_idx = tree.query(cells, predicate="intersects")
        order = np.lexsort((seg_idx, cell_idx))
        cell_idx, items = cell_idx[order], seg_idx[order].astype(np.int64)
        np.add.at(counts, cell_idx + 1, 1)
    start = np.cumsum(counts)
    return StaticWorld(
        segments=np.ascontiguousarray(segments, dtype=np.float64),
        segment_height=np.ascontiguousarray(segment_height, dtype=np.float64),
        seg_grid=seg_grid,
        seg_start=start,
        seg_items=np.ascontiguousarray(items),
        disc_grid=Grid.covering(layout.bounds, disc_cell),
        reach=reach,
    )
