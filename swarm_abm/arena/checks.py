"""Geometric checks of an arena: walls, interior, fixed landmarks, capacity.

Plain functions, called while a file is read and while a layout is drawn; those
given a reader ``r`` report a problem through ``r.fail`` (file, key, value, allowed).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from shapely.geometry import Point, Polygon, box

from swarm_abm.arena.spec import Pair, _fmt

if TYPE_CHECKING:
    from swarm_abm.arena.fileformat import _Problems


def _interior_text(interior: Polygon) -> str:
    x0, y0, x1, y1 = interior.bounds
    return f"inside the arena interior x in [{_fmt(x0)}, {_fmt(x1)}], y in [{_fmt(y0)}, {_fmt(y1)}]"


def _walls(wall_centre: Pair, t: float) -> tuple[tuple[Polygon, ...], Polygon]:
    """Return the four wall rectangles (N, E, S, W; no overlaps) and the interior."""
    cx, cy = wall_centre
    ix, iy = round(cx - t / 2, 12), round(cy - t / 2, 12)  # inner faces
    ox, oy = round(cx + t / 2, 12), round(cy + t / 2, 12)  # outer faces
    north = box(-ox, iy, ox, oy)
    south = box(-ox, -oy, ox, -iy)
    east = box(ix, -iy, ox, iy)
    west = box(-ox, -iy, -ix, iy)
    return (north, east, south, west), box(-ix, -iy, ix, iy)


def _check_fixed_landmarks(
    r: _Problems,
    lm: Mapping[str, Any],
    positions: list[Pair],
    radius: float,
    interior: Polygon,
    obstacles: list[Polygon],
) -> None:
    """Check that fixed landmarks lie inside the interior, clear of obstacles and each other."""
    x0, y0, x1, y1 = interior.bounds
    inside = f"discs of radius {_fmt(radius)} {_interior_text(interior)}"
    clear = "landmark discs clear of every obstacle"
    apart = f"centres at least 2 * radius = {_fmt(2 * radius)} apart"
    for i, (x, y) in enumerate(positions):
        if "positions" in lm:
            key, value = f"landmarks.positions[{i}]", lm["positions"][i]
        elif "distance" in lm:
            key, value = "landmarks.distance", lm["distance"]
        else:  # the layout's default distance from the walls
            key, value = "landmarks.layout", lm.get("layout", "side")
        at = f"landmark {i} at ({_fmt(x)}, {_fmt(y)})"
        if (
            x - radius < x0 - 1e-9
            or x + radius > x1 + 1e-9
            or y - radius < y0 - 1e-9
            or y + radius > y1 + 1e-9
        ):
            r.fail(f"{at} overlaps a wall or lies outside", key, value, allowed=inside)
        for j, ob in enumerate(obstacles):
            if ob.distance(Point(x, y)) <= radius:
                r.fail(f"{at} overlaps obstacles[{j}]", key, value, allowed=clear)
        for j in range(i):
            if math.dist(positions[j], (x, y)) < 2 * radius:
                r.fail(f"landmarks {j} and {i} overlap", key, value, allowed=apart)


def _landmark_capacity(interior: Polygon, radius: float, min_separation: float) -> int:
    """Return an upper bound on how many random landmarks fit in the interior.

    Discs of radius sep / 2 around the centres are disjoint and lie in the
    centres' rectangle grown by sep / 2, so their total area bounds the count.
    """
    sep = max(min_separation, 2 * radius)
    x0, y0, x1, y1 = interior.bounds
    w, h = x1 - x0 - 2 * radius + sep, y1 - y0 - 2 * radius + sep
    return int(w * h / (math.pi * (sep / 2) ** 2))
