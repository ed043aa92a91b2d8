"""Coverage: the share of the free arena the robots have swept, kept with the model's state.

The model owns one :class:`CoverageGrid` and updates it every tick with the robot
centres; ``model.coverage.fraction`` is the coverage metric (docs/model.md §7).
"""

from __future__ import annotations

import numpy as np
import shapely

from swarm_abm.compiling import njit
from swarm_abm.errors import SwarmConfigError


class CoverageGrid:
    """Fraction of the free arena swept by robot centres, on a square grid.

    The rectangle ``bounds`` is cut into square cells of side ``cell`` (the last
    row/column may reach past ``xmax``/``ymax`` if the size is not a multiple of the
    cell). A cell is *coverable* if its centre lies in ``free_space``; a cell is
    *visited* once a point passed to :meth:`update` falls in it. :attr:`fraction` is
    the share of coverable cells visited.

    Args:
        free_space: The free region (arena interior minus obstacles), any shapely
            geometry.
        bounds: ``(xmin, xmax, ymin, ymax)`` of the grid, in metres.
        cell: The cell side, in metres.

    Raises:
        SwarmConfigError: On empty or inverted bounds, a non-positive cell, or a
            free space that covers no cell centre.

    """

    def __init__(
        self,
        free_space: shapely.Geometry,
        bounds: tuple[float, float, float, float],
        cell: float = 0.1,
    ) -> None:
        xmin, xmax, ymin, ymax = (float(b) for b in bounds)
        if not (np.isfinite([xmin, xmax, ymin, ymax]).all() and xmax > xmin and ymax > ymin):
            raise SwarmConfigError(
                "coverage bounds must be finite with xmin < xmax and ymin < ymax",
                key="bounds",
                value=bounds,
                allowed="(xmin, xmax, ymin, ymax)",
            )
        if not (np.isfinite(cell) and cell > 0):
            raise SwarmConfigError(
                "the coverage cell must be a positive length", key="cell", value=cell
            )
        self.cell = float(cell)
        self.bounds = (xmin, xmax, ymin, ymax)
        # a tiny tolerance so that 4.0 / 0.1 gives 40 cells, not 41
        nx = max(1, int(np.ceil((xmax - xmin) / self.cell - 1e-9)))
        ny = max(1, int(np.ceil((ymax - ymin) / self.cell - 1e-9)))
        self.shape = (ny, nx)
        xc = xmin + (np.arange(nx) + 0.5) * self.cell
        yc = ymin + (np.arange(ny) + 0.5) * self.cell
        gx, gy = np.meshgrid(xc, yc)  # row = y index, column = x index
        coverable = np.asarray(shapely.contains_xy(free_space, gx, gy), dtype=bool)
        self._n_coverable = int(np.count_nonzero(coverable))
        if self._n_coverable == 0:
            raise SwarmConfigError(
                "the free space contains no coverage cell centre",
                key="free_space",
                value=(self.bounds, self.cell),
                allowed="a geometry overlapping the bounds, or a smaller cell",
            )
        coverable.setflags(write=False)  # a fixed property of the arena
        self._coverable = coverable
        # Visits are recorded in a grid padded by one cell on every side: a point
        # outside the grid (or NaN) is clamped into the padding, which is never read
        # and never coverable, so marking a point needs no bounds test
        # (:func:`mark_visited`).
        self._padded = np.zeros((ny + 2, nx + 2), dtype=bool)
        self._n_visited = 0  # visited coverable cells, counted as they are first visited
        inv_cell = 1.0 / self.cell
        # padded cell coordinate = xy / cell - (lo / cell - 1)
        off_x, off_y = np.array([xmin, ymin]) * inv_cell - 1.0
        marks = self._padded.reshape(-1)  # a view: writes land in _padded
        free = np.pad(coverable, 1).reshape(-1)  # coverable, padded
        #: The arguments of :func:`mark_visited` after the points.
        self.kernel_args = (inv_cell, off_x, off_y, nx + 1.0, ny + 1.0, nx + 2, marks, free)

    def update(self, xy: np.ndarray) -> None:
        """Mark the cells containing the given points as visited.

        Cells are half-open, ``[x0, x0 + cell)``; points falling in no cell (outside
        the grid, or NaN) are ignored.

        Args:
            xy: An ``(n, 2)`` array of positions in metres (a single ``(2,)`` point
                is accepted).

        """
        xy = np.ascontiguousarray(xy, dtype=np.float64).reshape(-1, 2)
        self._n_visited += mark_visited(xy, *self.kernel_args)

    def add_visited(self, count: int) -> None:
        """Count ``count`` coverable cells newly marked by the compiled tick."""
        self._n_visited += count

    def reset(self) -> None:
        """Forget every visit."""
        self._padded[...] = False
        self._n_visited = 0

    @property
    def fraction(self) -> float:
        """Visited coverable cells over coverable cells, in [0, 1]."""
        return self._n_visited / self._n_coverable

    @property
    def visited(self) -> np.ndarray:
        """Boolean ``(ny, nx)`` array of visited cells (row = y index), a read-only view.

        It includes visited cells that are not coverable (a robot centre in a cell
        whose centre lies inside an obstacle); mask with :attr:`coverable` if needed.
        """
        view = self._padded[1:-1, 1:-1]
        view.setflags(write=False)
        return view

    @property
    def coverable(self) -> np.ndarray:
        """Boolean ``(ny, nx)`` array of the cells whose centre lies in the free space."""
        return self._coverable

    @property
    def n_coverable(self) -> int:
        """The number of coverable cells."""
        return self._n_coverable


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
