"""What an arena is: the validated data of one arena file and the layout of one run."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from shapely.geometry import Polygon, box
from shapely.geometry.base import BaseGeometry

LANDMARK_LAYOUTS = ("side", "cardinal", "corners", "random", "explicit")
"""Allowed values of ``[landmarks] layout``."""

Pair = tuple[float, float]


def _fmt(x: float) -> str:
    """A number as short text (for messages)."""
    return f"{x:g}"


# --------------------------------------------------------------------------- data


@dataclass(frozen=True)
class Light:
    """A point light source above the floor.

    Attributes:
        position: (x, y) of the light on the floor plane, metres.
        height: Height above the floor, metres.
        intensity: Scale of the light's range: a sensor at 3-D distance d reads
            as if it were at d / intensity.

    """

    position: Pair
    height: float = 0.5
    intensity: float = 1.0


@dataclass(frozen=True)
class ArenaSpec:
    """A parsed, validated arena file: everything fixed across runs.

    Attributes:
        name: Arena name (the file's ``name``, else its file name).
        description: One-line description.
        source: Where it came from (the file path), used in error messages.
        size: (w, h) of the whole space, centred at the origin.
        wall_thickness: Thickness of the four walls.
        wall_centre: Half-extents (x, y) of the wall centre-lines.
        walls: The four wall rectangles: north, east, south, west.
        interior: The free interior rectangle inside the walls.
        base: The black floor region (a 64-segments-per-quadrant disc or a polygon).
        base_centre: Centre of the base disc, or the centroid of a polygon base.
        base_radius: Radius of the base disc; ``None`` for a polygon base.
        lights: The light sources (at least one).
        landmark_layout: One of :data:`LANDMARK_LAYOUTS`.
        landmark_positions: Landmark centres for fixed layouts; empty for ``random``.
        landmark_count: Number of landmarks M.
        landmark_radius: Radius of the landmark discs.
        landmark_min_separation: Minimum centre distance of random landmarks.
        obstacles: Fixed obstacle polygons from the file.
        obstacle_height: Height of every obstacle (fixed ones and boxes).
        wall_height: Height of the walls.
        base_axes: Semi-axes ``(a, b)`` of a disc (``a == b``) or ellipse base,
            ``None`` for a polygon base.
        boxes_clear_of_start: Whether boxes are kept out of the start area.
        boxes: Default number of random boxes per run.
        box_size: (w, h) of a box.
        start_centre: Centre of the robots' start rectangle.
        start_half_size: Half-extents of the start rectangle.

    """

    name: str
    description: str
    source: str
    size: Pair
    wall_thickness: float
    wall_centre: Pair
    walls: tuple[Polygon, ...]
    interior: Polygon
    base: Polygon
    base_centre: Pair
    base_radius: float | None
    lights: tuple[Light, ...]
    landmark_layout: str
    landmark_positions: tuple[Pair, ...]
    landmark_count: int
    landmark_radius: float
    landmark_min_separation: float
    obstacles: tuple[Polygon, ...]
    obstacle_height: float
    wall_height: float
    base_axes: Pair | None
    boxes_clear_of_start: bool
    boxes: int
    box_size: Pair
    start_centre: Pair
    start_half_size: Pair

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """(xmin, xmax, ymin, ymax) of the whole space."""
        w, h = self.size
        return (-w / 2, w / 2, -h / 2, h / 2)

    @property
    def start_area(self) -> Polygon:
        """The robots' start rectangle as a polygon."""
        (cx, cy), (hx, hy) = self.start_centre, self.start_half_size
        return box(cx - hx, cy - hy, cx + hx, cy + hy)


@dataclass(eq=False)
class Layout:
    """One concrete draw of an arena for one run.

    Attributes:
        spec: The arena this layout was drawn from.
        walls: The wall rectangles (as in the spec).
        obstacles: Fixed obstacles first, then the ``n_boxes`` random boxes.
        n_boxes: Number of random boxes placed (the last ``n_boxes`` obstacles).
        landmarks: Landmark centres, shape (M, 2), float64.
        landmark_radius: Radius of the landmark discs.
        robot_positions: Robot centres, shape (n, 2), float64.
        robot_headings: Robot headings in [-pi, pi), shape (n,).
        robot_radius: Robot radius used for placement.
        base: The base region.
        base_centre: Centre of the base.
        base_radius: Radius of a disc base, else ``None``.
        lights: The light sources.
        interior: The free interior rectangle inside the walls.
        bounds: (xmin, xmax, ymin, ymax) of the whole space.
        free_space: Interior minus obstacles minus landmark discs.

    """

    spec: ArenaSpec
    walls: tuple[Polygon, ...]
    obstacles: tuple[Polygon, ...]
    n_boxes: int
    landmarks: np.ndarray
    landmark_radius: float
    robot_positions: np.ndarray
    robot_headings: np.ndarray
    robot_radius: float
    base: Polygon
    base_centre: Pair
    base_radius: float | None
    lights: tuple[Light, ...]
    interior: Polygon
    bounds: tuple[float, float, float, float]
    free_space: BaseGeometry
