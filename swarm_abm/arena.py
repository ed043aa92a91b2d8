"""Arenas: the arena file format, its validation, and the random layout of one run.

An arena is a TOML file. :func:`load_arena` reads one (a built-in name such as
``"side"`` or a path to any ``.toml`` file) into an immutable :class:`ArenaSpec`;
:func:`build_layout` draws one concrete :class:`Layout` from it for one run
(random landmarks, random boxes, robot start poses), using only the generator it
is given. Built-in arenas live in the package ``swarm_abm.arenas``; list them with
:func:`list_builtin_arenas`. :func:`arena_from_dict` validates the same structure
given as a mapping (for arenas built in code).

Coordinates are metres. The space is centred at the origin: x in [-w/2, w/2],
y in [-h/2, h/2]; +y is north.

File format
-----------
Every key is optional and has the default of the study's basic arena
(docs/model.md §3), except the base (a centred disc where the study's floor image
had a slight ellipse, see ``side.toml``) and the box count (0). Unknown keys, at any level, are
errors. Numbers may be written as integers or floats; pairs are ``[x, y]``::

    name = "side"            # default: the file name without .toml
    description = "one line shown by list_builtin_arenas()"

    [arena]
    size = [4.0, 4.0]        # whole space, w x h, centred at the origin
    wall_thickness = 0.1
    wall_centre = [1.9, 1.9] # half-extents of the wall centre-lines;
                             # default: size / 2 - wall_thickness
                             # free interior = wall_centre - wall_thickness / 2
    wall_height = 0.5        # for light occlusion

    [base]                   # black floor region
    centre = [0.0, 0.0]      # a disc ...
    radius = 0.65
    # semi_axes = [a, b]         ... or an axis-aligned ellipse (instead of radius)
    # vertices = [[x, y], ...]   ... or a polygon (then no centre / radius;
    #                            base_centre is the polygon's centroid)

    [[lights]]               # any number >= 1; default: one light as below
    position = [0.0, 0.0]    # default: the base centre
    height = 0.5
    intensity = 1.0

    [landmarks]
    layout = "side"          # side | cardinal | corners | random | explicit
    radius = 0.085
    # side:     `count` (4) landmarks on the line y = `distance`, x spread evenly
    #           across the arena width: x_i = -w/2 + (i + 1/2) w / count
    # cardinal: N, E, S, W at `distance` from the centre
    # corners:  NW, NE, SE, SW at (+-distance, +-distance)
    #   `distance` defaults to 0.35 m inside the inner wall face (1.5 m in the
    #   basic arena); `positions` may replace the computed points (the layout
    #   name is kept as a label); `count`, if given, must match.
    # random:   `count` (4) landmarks drawn per run, uniform in the interior,
    #           none touching the base or an obstacle, centres at least
    #           `min_separation` (0.65 m) apart.
    # explicit: `positions = [[x, y], ...]` is required.

    [boxes]                  # random boxes drawn per run
    count = 0                # build_layout(n_boxes=...) overrides it
    size = [0.2, 0.2]
    height = 0.2             # height of every obstacle, boxes and fixed ones
    clear_of_start = false   # true: no box overlaps the start area (the study's
                             # boxes could stand anywhere, start area included)

    [[obstacles]]            # fixed obstacles, any number
    vertices = [[x, y], ...] # a simple polygon, at least 3 vertices
    # or an axis-aligned rectangle: centre = [x, y], size = [w, h]

    [start]                  # robots start in this rectangle
    centre = [0.0, 0.0]      # default: the base centre
    half_size = [0.7, 0.7]

Checked when the file is loaded: types ("expected a number", "expected a list
of 2 numbers"), positive sizes, non-negative counts, the base, lights,
obstacles, fixed landmarks and start area inside the interior, fixed landmarks
clear of obstacles and of each other, layout names. Every problem raises
:class:`~swarm_abm.errors.SwarmConfigError` naming the file, the dotted key
(``lights[0].position``; list items count from 0), the value found and what is
allowed.

Random placement (:func:`build_layout`) draws, in this order, landmarks (random
layout only), boxes, then robots; when the robots cannot be placed among the
boxes, the boxes are drawn again (up to :data:`LAYOUT_REDRAWS` times); an
impossible request (too many boxes or
robots for the room) raises :class:`~swarm_abm.errors.SwarmConfigError` after a
bounded number of attempts. Boxes (uniform position and orientation) stay inside
the interior and clear of obstacles, landmarks and each other (and of the start
area with ``clear_of_start``);
robot centres are uniform in the start area, discs inside the interior, at least
1 mm clear of obstacles, landmarks and each other.
"""

from __future__ import annotations

import difflib
import math
import os
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cache, lru_cache
from importlib import resources
from pathlib import Path
from typing import Any, NoReturn

import numpy as np
import shapely
import shapely.affinity
from shapely import STRtree
from shapely.geometry import Point, Polygon, box
from shapely.geometry.base import BaseGeometry

from swarm_abm.errors import InvalidFileError, LayoutError, SwarmConfigError, UnknownNameError

__all__ = [
    "BUILTIN_DEFAULT",
    "LANDMARK_LAYOUTS",
    "ArenaSpec",
    "Layout",
    "Light",
    "arena_from_dict",
    "build_layout",
    "list_builtin_arenas",
    "load_arena",
]

BUILTIN_DEFAULT = "side"
"""Name of the built-in arena used when none is given (the study's basic arena)."""

LANDMARK_LAYOUTS = ("side", "cardinal", "corners", "random", "explicit")
"""Allowed values of ``[landmarks] layout``."""

WALL_GAP = 0.35
"""Default distance (m) from the inner wall face to the landmarks of a named layout."""

LAYOUT_REDRAWS = 20
"""Box layouts drawn, one after another, until the robots fit among the boxes (the
study's simulator skipped such seeds; a redraw keeps the run's seed usable)."""

ROBOT_CLEARANCE = 0.001
"""Gap (m) kept between a starting robot and walls, obstacles, landmarks and other robots."""

_TOP_KEYS = (
    "name",
    "description",
    "arena",
    "base",
    "lights",
    "landmarks",
    "boxes",
    "obstacles",
    "start",
)
_ARENA_KEYS = ("size", "wall_thickness", "wall_centre", "wall_height")
_BASE_KEYS = ("centre", "radius", "semi_axes", "vertices")
_LIGHT_KEYS = ("position", "height", "intensity")
_LANDMARK_KEYS = ("layout", "positions", "count", "distance", "radius", "min_separation")
_LAYOUT_KEYS = {
    "side": ("layout", "radius", "count", "distance", "positions"),
    "cardinal": ("layout", "radius", "count", "distance", "positions"),
    "corners": ("layout", "radius", "count", "distance", "positions"),
    "random": ("layout", "radius", "count", "min_separation"),
    "explicit": ("layout", "radius", "count", "positions"),
}
_BOX_KEYS = ("count", "size", "height", "clear_of_start")
_OBSTACLE_KEYS = ("vertices", "centre", "size")
_START_KEYS = ("centre", "half_size")

_DEFAULTS = {
    "size": (4.0, 4.0),
    "wall_thickness": 0.1,
    "base_radius": 0.65,
    "light_height": 0.5,
    "light_intensity": 1.0,
    "landmark_count": 4,
    "landmark_radius": 0.085,
    "landmark_min_separation": 0.65,
    "boxes": 0,
    "box_size": (0.2, 0.2),
    "obstacle_height": 0.2,
    "wall_height": 0.5,
    "start_half_size": (0.7, 0.7),
}

Pair = tuple[float, float]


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


# ------------------------------------------------------------------------ loading


def _builtin_dir() -> Any:
    return resources.files("swarm_abm.arenas")


@lru_cache(maxsize=1)
def _builtin_names() -> tuple[str, ...]:
    names = [
        entry.name[: -len(".toml")]
        for entry in _builtin_dir().iterdir()
        if entry.name.endswith(".toml") and entry.is_file()
    ]
    return tuple(sorted(names))


@cache
def _load_builtin(name: str) -> ArenaSpec:
    entry = _builtin_dir().joinpath(f"{name}.toml")
    return _parse_bytes(entry.read_bytes(), source=str(entry), default_name=name)


def list_builtin_arenas() -> dict[str, str]:
    """List the arenas shipped with the package.

    Returns:
        A mapping from arena name (what :func:`load_arena` accepts) to its
        one-line description, sorted by name.

    """
    return {name: _load_builtin(name).description for name in _builtin_names()}


def load_arena(name_or_path: str | os.PathLike[str]) -> ArenaSpec:
    """Load and validate an arena.

    A bare name (no path separator, no ``.toml`` suffix) names a built-in arena;
    anything else is a path to a TOML file.

    Args:
        name_or_path: A built-in arena name such as ``"side"``, or a path.

    Returns:
        The validated arena.

    Raises:
        SwarmConfigError: If the name is unknown, the file is missing or
            unreadable, or its content is invalid.

    """
    builtins = _builtin_names()
    listing = ", ".join(builtins)
    if isinstance(name_or_path, str):
        text = name_or_path
        is_bare = not (
            text.endswith(".toml")
            or "/" in text
            or os.sep in text
            or (os.altsep is not None and os.altsep in text)
        )
        if is_bare:
            if text in builtins:
                return _load_builtin(text)
            close = difflib.get_close_matches(text, builtins, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise UnknownNameError(
                f"unknown built-in arena{hint}",
                key="arena",
                value=text,
                allowed=f"{listing}, or a path to a .toml file",
            )
        path = Path(text)
    elif isinstance(name_or_path, os.PathLike):
        path = Path(name_or_path)
    else:
        raise SwarmConfigError(
            "expected an arena name or a path",
            key="arena",
            value=name_or_path,
            allowed=f"{listing}, or a path to a .toml file",
        )
    source = str(path)
    if not path.is_file():
        problem = "is a directory, not an arena file" if path.is_dir() else "no such arena file"
        raise InvalidFileError(
            problem, source=source, allowed=f"a path to a .toml file, or a built-in: {listing}"
        )
    try:
        raw = path.read_bytes()
    except OSError as exc:
        reason = exc.strerror or str(exc)
        raise InvalidFileError(f"cannot read the file: {reason}", source=source) from exc
    return _parse_bytes(raw, source=source, default_name=path.stem)


def arena_from_dict(
    data: Mapping[str, Any], *, source: str = "<dict>", name: str = "custom"
) -> ArenaSpec:
    """Validate an arena given as a mapping with the same structure as a file.

    Args:
        data: The arena tables, as ``tomllib`` would return them.
        source: Label used in error messages in place of a file name.
        name: Name used when ``data`` has no ``name`` key.

    Returns:
        The validated arena.

    Raises:
        SwarmConfigError: If the content is invalid.

    """
    return _parse(data, _Reader(source), default_name=name)


def _parse_bytes(raw: bytes, *, source: str, default_name: str) -> ArenaSpec:
    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise InvalidFileError(f"not UTF-8 text: {exc.reason}", source=source) from exc
    except tomllib.TOMLDecodeError as exc:
        raise InvalidFileError(f"not valid TOML: {exc}", source=source) from exc
    return _parse(data, _Reader(source), default_name=default_name)


# ------------------------------------------------------------------- validation


def _join(prefix: str, key: str) -> str:
    return f"{prefix}.{key}" if prefix else key


def _fmt(x: float) -> str:
    return f"{x:g}"


class _Reader:
    """Typed access to the raw TOML values, raising errors that name file and key."""

    def __init__(self, source: str) -> None:
        self.source = source

    def fail(
        self, problem: str, key: str | None = None, value: object = None, allowed: str | None = None
    ) -> NoReturn:
        raise InvalidFileError(problem, source=self.source, key=key, value=value, allowed=allowed)

    def table(self, value: object, key: str, allowed: Sequence[str]) -> Mapping[str, Any]:
        if not isinstance(value, Mapping):
            self.fail(f"expected a table ([{key}])" if key else "expected a table", key, value)
        self.only(value, key, allowed)
        return value

    def only(self, table: Mapping[str, Any], prefix: str, allowed: Sequence[str]) -> None:
        for k in table:
            if k not in allowed:
                close = difflib.get_close_matches(k, allowed, n=1)
                hint = f"; did you mean {close[0]!r}?" if close else ""
                self.fail(f"unknown key{hint}", _join(prefix, k), allowed=", ".join(allowed))

    def tables(self, value: object, key: str) -> list[Mapping[str, Any]]:
        if not isinstance(value, list) or not all(isinstance(v, Mapping) for v in value):
            self.fail(f"expected an array of tables ([[{key}]])", key, value)
        return value

    def string(self, value: object, key: str) -> str:
        if not isinstance(value, str):
            self.fail("expected a string", key, value)
        return value

    def number(self, value: object, key: str) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            self.fail("expected a number", key, value)
        x = float(value)
        if not math.isfinite(x):
            self.fail("expected a finite number", key, value)
        return x

    def positive(self, value: object, key: str) -> float:
        x = self.number(value, key)
        if x <= 0:
            self.fail("must be positive", key, value, allowed="a number > 0")
        return x

    def non_negative(self, value: object, key: str) -> float:
        x = self.number(value, key)
        if x < 0:
            self.fail("must not be negative", key, value, allowed="a number >= 0")
        return x

    def integer(self, value: object, key: str, minimum: int) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail("expected an integer", key, value)
        if value < minimum:
            what = "must not be negative" if minimum == 0 else f"must be at least {minimum}"
            self.fail(what, key, value, allowed=f"an integer >= {minimum}")
        return value

    def pair(self, value: object, key: str) -> Pair:
        if (
            not isinstance(value, list)
            or len(value) != 2
            or any(isinstance(v, bool) or not isinstance(v, int | float) for v in value)
        ):
            self.fail("expected a list of 2 numbers", key, value)
        x, y = (float(v) for v in value)
        if not (math.isfinite(x) and math.isfinite(y)):
            self.fail("expected a list of 2 finite numbers", key, value)
        return (x, y)

    def positive_pair(self, value: object, key: str) -> Pair:
        p = self.pair(value, key)
        if min(p) <= 0:
            self.fail("both numbers must be positive", key, value, allowed="[a, b] with a, b > 0")
        return p

    def points(self, value: object, key: str, minimum: int) -> list[Pair]:
        if not isinstance(value, list) or len(value) < minimum:
            self.fail(f"expected a list of at least {minimum} [x, y] points", key, value)
        return [self.pair(v, f"{key}[{i}]") for i, v in enumerate(value)]

    def polygon(self, value: object, key: str) -> Polygon:
        poly = Polygon(self.points(value, key, 3))
        if not poly.is_valid or poly.area <= 0:
            reason = shapely.is_valid_reason(poly)
            self.fail(
                f"not a simple polygon with positive area ({reason})",
                key,
                value,
                allowed="at least 3 vertices of a non-self-intersecting polygon",
            )
        return poly


def _interior_text(interior: Polygon) -> str:
    x0, y0, x1, y1 = interior.bounds
    return f"inside the arena interior x in [{_fmt(x0)}, {_fmt(x1)}], y in [{_fmt(y0)}, {_fmt(y1)}]"


def _parse(data: Mapping[str, Any], r: _Reader, *, default_name: str) -> ArenaSpec:
    top = r.table(data, "", _TOP_KEYS)
    name = r.string(top.get("name", default_name), "name")
    if not name.strip():
        r.fail("must not be empty", "name", name)
    description = r.string(top.get("description", ""), "description")

    # [arena]: space, walls, interior
    arena = r.table(top.get("arena", {}), "arena", _ARENA_KEYS)
    size = r.positive_pair(arena.get("size", list(_DEFAULTS["size"])), "arena.size")
    thickness = r.positive(
        arena.get("wall_thickness", _DEFAULTS["wall_thickness"]), "arena.wall_thickness"
    )
    wall_height = r.positive(
        arena.get("wall_height", _DEFAULTS["wall_height"]), "arena.wall_height"
    )
    if "wall_centre" in arena:
        wall_centre = r.positive_pair(arena["wall_centre"], "arena.wall_centre")
        wall_key, wall_value = "arena.wall_centre", arena["wall_centre"]
    else:
        wall_centre = (round(size[0] / 2 - thickness, 12), round(size[1] / 2 - thickness, 12))
        wall_key, wall_value = "arena.size", arena.get("size", list(size))
    half_space = (size[0] / 2, size[1] / 2)
    for axis in (0, 1):
        if wall_centre[axis] + thickness / 2 > half_space[axis] + 1e-12:
            r.fail(
                "the walls reach outside the space",
                wall_key,
                wall_value,
                allowed=f"wall_centre + wall_thickness / 2 <= size / 2 = {half_space}",
            )
        if wall_centre[axis] - thickness / 2 <= 0:
            r.fail(
                "the walls leave no interior",
                wall_key,
                wall_value,
                allowed="wall_centre > wall_thickness / 2",
            )
    walls, interior = _walls(wall_centre, thickness)
    inside = _interior_text(interior)
    interior_cover = interior.buffer(1e-9, join_style="mitre")
    shapely.prepare(interior_cover)

    # [base]
    base_t = r.table(top.get("base", {}), "base", _BASE_KEYS)
    base_radius: float | None
    base_axes: Pair | None
    if "vertices" in base_t:
        for k in ("centre", "radius", "semi_axes"):
            if k in base_t:
                r.fail(
                    "give either vertices or centre/radius, not both",
                    f"base.{k}",
                    base_t[k],
                    allowed="vertices, or centre and radius (or semi_axes)",
                )
        base = r.polygon(base_t["vertices"], "base.vertices")
        c = base.centroid
        base_centre = (float(c.x), float(c.y))
        base_radius = base_axes = None
        base_key, base_value = "base.vertices", base_t["vertices"]
    elif "semi_axes" in base_t:
        if "radius" in base_t:
            r.fail(
                "give either radius or semi_axes, not both",
                "base.radius",
                base_t["radius"],
                allowed="radius (a disc) or semi_axes (an ellipse)",
            )
        base_centre = r.pair(base_t.get("centre", [0.0, 0.0]), "base.centre")
        base_axes = r.positive_pair(base_t["semi_axes"], "base.semi_axes")
        base_radius = None
        base = shapely.affinity.scale(
            Point(base_centre).buffer(1.0, quad_segs=64), base_axes[0], base_axes[1]
        )
        base_key, base_value = "base.semi_axes", base_t["semi_axes"]
    else:
        base_centre = r.pair(base_t.get("centre", [0.0, 0.0]), "base.centre")
        base_radius = r.positive(base_t.get("radius", _DEFAULTS["base_radius"]), "base.radius")
        base = Point(base_centre).buffer(base_radius, quad_segs=64)
        base_axes = (base_radius, base_radius)
        base_key = "base.radius" if "radius" in base_t else "base.centre"
        base_value = base_t.get("radius", base_t.get("centre", base_radius))
    if not interior_cover.covers(base):
        r.fail("the base lies outside the arena interior", base_key, base_value, allowed=inside)

    # [[lights]]
    if "lights" in top:
        lights_raw = r.tables(top["lights"], "lights")
        if not lights_raw:
            r.fail("at least one light is required", "lights", lights_raw)
    else:
        lights_raw = [{}]
    lights = []
    for i, lt in enumerate(lights_raw):
        key = f"lights[{i}]"
        r.only(lt, key, _LIGHT_KEYS)
        pos = r.pair(lt.get("position", list(base_centre)), f"{key}.position")
        if not interior_cover.covers(Point(pos)):
            r.fail(
                "the light lies outside the arena interior",
                f"{key}.position",
                lt.get("position"),
                allowed=inside,
            )
        lights.append(
            Light(
                position=pos,
                height=r.positive(lt.get("height", _DEFAULTS["light_height"]), f"{key}.height"),
                intensity=r.positive(
                    lt.get("intensity", _DEFAULTS["light_intensity"]), f"{key}.intensity"
                ),
            )
        )

    # [[obstacles]]
    obstacles = []
    for i, ob in enumerate(r.tables(top.get("obstacles", []), "obstacles")):
        key = f"obstacles[{i}]"
        r.only(ob, key, _OBSTACLE_KEYS)
        if "vertices" in ob:
            for k in ("centre", "size"):
                if k in ob:
                    r.fail(
                        "give either vertices or centre/size, not both",
                        f"{key}.{k}",
                        ob[k],
                        allowed="vertices, or centre and size",
                    )
            poly = r.polygon(ob["vertices"], f"{key}.vertices")
            okey, ovalue = f"{key}.vertices", ob["vertices"]
        elif "centre" in ob and "size" in ob:
            (cx, cy) = r.pair(ob["centre"], f"{key}.centre")
            (w, h) = r.positive_pair(ob["size"], f"{key}.size")
            poly = box(cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2)
            okey, ovalue = f"{key}.centre", ob["centre"]
        else:
            r.fail(
                "an obstacle needs vertices, or centre and size",
                key,
                dict(ob) or None,
                allowed="vertices = [[x, y], ...], or centre = [x, y] with size = [w, h]",
            )
        if not interior_cover.covers(poly):
            r.fail("the obstacle lies outside the arena interior", okey, ovalue, allowed=inside)
        obstacles.append(poly)

    # [landmarks]
    lm = r.table(top.get("landmarks", {}), "landmarks", _LANDMARK_KEYS)
    layout = r.string(lm.get("layout", "side"), "landmarks.layout")
    if layout not in LANDMARK_LAYOUTS:
        close = difflib.get_close_matches(layout, LANDMARK_LAYOUTS, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        r.fail(
            f"unknown landmark layout{hint}",
            "landmarks.layout",
            layout,
            allowed=", ".join(LANDMARK_LAYOUTS),
        )
    for k in lm:
        if k not in _LAYOUT_KEYS[layout]:
            r.fail(
                f"not used by the {layout!r} layout",
                f"landmarks.{k}",
                lm[k],
                allowed=", ".join(_LAYOUT_KEYS[layout]),
            )
    lm_radius = r.positive(lm.get("radius", _DEFAULTS["landmark_radius"]), "landmarks.radius")
    min_sep = r.non_negative(
        lm.get("min_separation", _DEFAULTS["landmark_min_separation"]), "landmarks.min_separation"
    )
    positions, count = _landmark_positions(r, lm, layout, interior, size, lm_radius)
    if layout == "random":
        x0, y0, x1, y1 = interior.bounds
        if 2 * lm_radius >= min(x1 - x0, y1 - y0):
            r.fail(
                "landmarks do not fit in the interior",
                "landmarks.radius",
                lm.get("radius"),
                allowed=f"a radius < {_fmt(min(x1 - x0, y1 - y0) / 2)}",
            )
        most = _landmark_capacity(interior, lm_radius, min_sep)
        if count > most:
            r.fail(
                f"{count} landmarks {_fmt(max(min_sep, 2 * lm_radius))} m apart cannot fit in "
                "the interior",
                "landmarks.count",
                lm.get("count", count),
                allowed=f"at most {most}",
            )
    else:
        _check_fixed_landmarks(r, lm, positions, lm_radius, interior, obstacles)

    # [boxes]
    bx = r.table(top.get("boxes", {}), "boxes", _BOX_KEYS)
    n_boxes = r.integer(bx.get("count", _DEFAULTS["boxes"]), "boxes.count", 0)
    box_size = r.positive_pair(bx.get("size", list(_DEFAULTS["box_size"])), "boxes.size")
    height = r.positive(bx.get("height", _DEFAULTS["obstacle_height"]), "boxes.height")
    clear_of_start = bx.get("clear_of_start", False)
    if not isinstance(clear_of_start, bool):
        r.fail(
            "expected true or false", "boxes.clear_of_start", clear_of_start, allowed="true, false"
        )

    # [start]
    st = r.table(top.get("start", {}), "start", _START_KEYS)
    start_centre = r.pair(st.get("centre", list(base_centre)), "start.centre")
    start_half = r.positive_pair(
        st.get("half_size", list(_DEFAULTS["start_half_size"])), "start.half_size"
    )
    (sx, sy), (hx, hy) = start_centre, start_half
    if not interior_cover.covers(box(sx - hx, sy - hy, sx + hx, sy + hy)):
        skey = "start.half_size" if "half_size" in st else "start.centre"
        r.fail(
            "the start area lies outside the arena interior",
            skey,
            st.get("half_size" if "half_size" in st else "centre", list(start_half)),
            allowed=inside,
        )

    return ArenaSpec(
        name=name,
        description=description,
        source=r.source,
        size=size,
        wall_thickness=thickness,
        wall_centre=wall_centre,
        walls=walls,
        interior=interior,
        base=base,
        base_centre=base_centre,
        base_radius=base_radius,
        lights=tuple(lights),
        landmark_layout=layout,
        landmark_positions=tuple(positions),
        landmark_count=count,
        landmark_radius=lm_radius,
        landmark_min_separation=min_sep,
        obstacles=tuple(obstacles),
        obstacle_height=height,
        wall_height=wall_height,
        base_axes=base_axes,
        boxes_clear_of_start=clear_of_start,
        boxes=n_boxes,
        box_size=box_size,
        start_centre=start_centre,
        start_half_size=start_half,
    )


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


def _landmark_positions(
    r: _Reader, lm: Mapping[str, Any], layout: str, interior: Polygon, size: Pair, radius: float
) -> tuple[list[Pair], int]:
    """Resolve the landmark centres of a layout (empty for ``random``) and their count."""
    if layout == "random":
        return [], r.integer(lm.get("count", _DEFAULTS["landmark_count"]), "landmarks.count", 1)
    if layout == "explicit" and "positions" not in lm:
        r.fail(
            "the 'explicit' layout needs positions",
            "landmarks.positions",
            allowed="positions = [[x, y], ...]",
        )
    if "positions" in lm:
        if "distance" in lm:
            r.fail(
                "give either positions or distance, not both",
                "landmarks.distance",
                lm["distance"],
                allowed="positions, or distance",
            )
        positions = r.points(lm["positions"], "landmarks.positions", 1)
    else:
        _, _, ix, iy = interior.bounds
        if "distance" in lm:
            d = r.number(lm["distance"], "landmarks.distance")
            dx = dy = d
        else:
            dx, dy = round(ix - WALL_GAP, 12), round(iy - WALL_GAP, 12)
        if layout == "side":
            n = r.integer(lm.get("count", _DEFAULTS["landmark_count"]), "landmarks.count", 1)
            w = size[0]
            if n * 2 * radius > w:
                given = "count" if "count" in lm else "radius"
                r.fail(
                    f"{n} landmarks of radius {_fmt(radius)} do not fit on one line across "
                    f"the arena width {_fmt(w)}",
                    f"landmarks.{given}",
                    lm.get(given, radius),
                    allowed=f"count * 2 * radius <= {_fmt(w)}",
                )
            positions = [(round(-w / 2 + (i + 0.5) * w / n, 12), dy) for i in range(n)]
        elif layout == "cardinal":
            positions = [(0.0, dy), (dx, 0.0), (0.0, -dy), (-dx, 0.0)]
        else:  # corners
            positions = [(-dx, dy), (dx, dy), (dx, -dy), (-dx, -dy)]
    if "count" in lm:
        count = r.integer(lm["count"], "landmarks.count", 1)
        if count != len(positions):
            r.fail(
                f"does not match the {len(positions)} landmark positions",
                "landmarks.count",
                lm["count"],
                allowed=f"{len(positions)}, or leave count out",
            )
    return positions, len(positions)


def _check_fixed_landmarks(
    r: _Reader,
    lm: Mapping[str, Any],
    positions: list[Pair],
    radius: float,
    interior: Polygon,
    obstacles: list[Polygon],
) -> None:
    """Check that fixed landmarks lie inside the interior, clear of obstacles and each other."""
    x0, y0, x1, y1 = interior.bounds
    if "positions" in lm:

        def where(i: int) -> tuple[str, object]:
            return f"landmarks.positions[{i}]", lm["positions"][i]
    elif "distance" in lm:

        def where(i: int) -> tuple[str, object]:
            return "landmarks.distance", lm["distance"]
    else:  # the layout's default distance from the walls

        def where(i: int) -> tuple[str, object]:
            return "landmarks.layout", lm.get("layout", "side")

    for i, (x, y) in enumerate(positions):
        key, value = where(i)
        if (
            x - radius < x0 - 1e-9
            or x + radius > x1 + 1e-9
            or y - radius < y0 - 1e-9
            or y + radius > y1 + 1e-9
        ):
            r.fail(
                f"landmark {i} at ({_fmt(x)}, {_fmt(y)}) overlaps a wall or lies outside",
                key,
                value,
                allowed=f"discs of radius {_fmt(radius)} {_interior_text(interior)}",
            )
        for j, ob in enumerate(obstacles):
            if ob.distance(Point(x, y)) <= radius:
                r.fail(
                    f"landmark {i} at ({_fmt(x)}, {_fmt(y)}) overlaps obstacles[{j}]",
                    key,
                    value,
                    allowed="landmark discs clear of every obstacle",
                )
        for j in range(i):
            if math.dist(positions[j], (x, y)) < 2 * radius:
                r.fail(
                    f"landmarks {j} and {i} overlap",
                    key,
                    value,
                    allowed=f"centres at least 2 * radius = {_fmt(2 * radius)} apart",
                )


# ---------------------------------------------------------------------- placement


def build_layout(
    spec: ArenaSpec,
    *,
    n_robots: int,
    rng: np.random.Generator,
    n_boxes: int | None = None,
    robot_radius: float = 0.085,
    max_tries: int = 2000,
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

    Returns:
        The layout.

    Raises:
        SwarmConfigError: If an argument is invalid or the landmarks, boxes or
            robots cannot be placed within ``max_tries`` attempts.

    """
    src = spec.source
    if n_boxes is None:
        n_boxes = spec.boxes
    n_robots = _check_int(n_robots, "robots", 1, src)
    n_boxes = _check_int(n_boxes, "boxes", 0, src)
    max_tries = _check_int(max_tries, "max_tries", 1, src)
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
    for attempt in range(LAYOUT_REDRAWS):
        boxes = _place_boxes(spec, n_boxes, landmarks, rng, max_tries)
        obstacles = spec.obstacles + boxes
        try:
            positions = _place_robots(spec, n_robots, obstacles, landmarks, robot_radius, rng,
                                      max_tries)  # fmt: skip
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

    free_space = _free_space(spec, boxes, landmarks)

    return Layout(
        spec=spec,
        walls=spec.walls,
        obstacles=obstacles,
        n_boxes=n_boxes,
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
        free_space=free_space,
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


def _check_int(value: object, key: str, minimum: int, source: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise SwarmConfigError("expected an integer", source=source, key=key, value=value)
    if value < minimum:
        what = "must not be negative" if minimum == 0 else f"must be at least {minimum}"
        raise SwarmConfigError(
            what, source=source, key=key, value=value, allowed=f"an integer >= {minimum}"
        )
    return int(value)


def _kd_tree(points: np.ndarray) -> Any:
    from scipy.spatial import cKDTree  # imported here: slow to import, rarely needed

    return cKDTree(points)


def _landmark_capacity(interior: Polygon, radius: float, min_separation: float) -> int:
    """Return an upper bound on how many random landmarks fit in the interior.

    Discs of radius sep / 2 around the centres are disjoint and lie in the
    centres' rectangle grown by sep / 2, so their total area bounds the count.
    """
    sep = max(min_separation, 2 * radius)
    x0, y0, x1, y1 = interior.bounds
    w, h = x1 - x0 - 2 * radius + sep, y1 - y0 - 2 * radius + sep
    return int(w * h / (math.pi * (sep / 2) ** 2))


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
    tree = STRtree(spec.obstacles) if spec.obstacles else None
    for _ in range(max_tries):
        pts = rng.uniform(lo, hi, size=(m, 2))
        if spec.base_radius is not None:
            d = np.hypot(*(pts - np.asarray(spec.base_centre)).T)
            if np.any(d < spec.base_radius + rad):
                continue
        elif np.any(shapely.distance(shapely.points(pts), spec.base) < rad):
            continue
        if (
            tree is not None
            and tree.query(shapely.points(pts), predicate="dwithin", distance=rad).size
        ):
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


class _Grid:
    """Spatial hash of placed centres: at most one per cell, so neighbours are cheap.

    Cells have side ``spacing / sqrt(2)`` where ``spacing`` is a lower bound on
    the distance between any two placed centres, so no cell holds two. Every
    placed centre within ``reach`` of a point lies in the ``(2k+1)^2`` cells
    around it.
    """

    def __init__(
        self, lo: np.ndarray, hi: np.ndarray, spacing: float, reach: float, capacity: int
    ) -> None:
        self.lo = lo
        self.cell = spacing / math.sqrt(2)
        k = math.ceil(reach / self.cell)
        self.k = k
        self.offsets = np.arange(-k, k + 1)
        self.pos = np.empty((capacity, 2))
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

    def add(self, points: np.ndarray) -> None:
        """Record accepted centres, shape (m, 2)."""
        m = len(points)
        self.pos[self.count : self.count + m] = points
        if self.grid is not None:
            ij = self._cells(points)
            self.grid[ij[:, 0], ij[:, 1]] = np.arange(self.count, self.count + m)
        self.count += m


def _accept_in_order(
    ok: np.ndarray, clash: np.ndarray, need: int, misses: int, max_tries: int
) -> tuple[np.ndarray, int]:
    """Accept batch candidates one by one, in draw order, like sequential sampling.

    Args:
        ok: Per candidate, whether it is clear of everything placed before the batch.
        clash: Symmetric matrix over the ``ok`` candidates: pairs that conflict.
        need: How many more are wanted.
        misses: Consecutive rejections before this batch.
        max_tries: Stop once this many consecutive candidates were rejected.

    Returns:
        Draw indices of the accepted candidates, and the updated miss count.

    """
    idx = np.flatnonzero(ok)
    blocked = np.zeros(len(idx), dtype=bool)
    accepted: list[int] = []
    last = -1  # draw index of the last candidate looked at
    for j, i in enumerate(idx):
        misses += int(i) - last - 1  # candidates rejected before this one
        last = int(i)
        if misses >= max_tries:
            return np.array(accepted, dtype=np.int64), misses
        if blocked[j]:
            misses += 1
            continue
        accepted.append(int(i))
        misses = 0
        if len(accepted) == need:
            return np.array(accepted, dtype=np.int64), misses
        blocked |= clash[j]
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
    lm_r = spec.landmark_radius
    local = np.array([[-a, -b], [a, -b], [a, b], [-a, b]])
    # disjoint boxes inside the interior bound how many fit
    capacity = min(n, int(spec.interior.area / (4 * a * b)) + 1)
    grid = _Grid(lo, hi, inner, outer, capacity)
    angles = np.empty(capacity)

    misses = 0
    while grid.count < n and misses < max_tries:
        c = rng.uniform(lo, hi, size=(_BATCH, 2))
        theta = rng.uniform(0.0, math.pi, size=_BATCH)
        u = np.stack([np.cos(theta), np.sin(theta)], -1)
        corners = _box_corners(c, u, local)
        ok = np.all(
            (corners[..., 0] >= x0)
            & (corners[..., 0] <= x1)
            & (corners[..., 1] >= y0)
            & (corners[..., 1] <= y1),
            axis=1,
        )
        if spec.boxes_clear_of_start:
            ok &= ~_rects_overlap(c, u, half, start_c, start_u, start_h)
        if len(landmarks):
            # landmark centres in each box's frame, then distance to the rectangle
            rel = landmarks[None, :, :] - c[:, None, :]
            along = np.abs(np.einsum("kmd,kd->km", rel, u))
            across = np.abs(rel[..., 1] * u[:, None, 0] - rel[..., 0] * u[:, None, 1])
            gap = np.hypot(np.maximum(along - a, 0.0), np.maximum(across - b, 0.0))
            ok &= np.all(gap > lm_r, axis=1)
        if fixed is not None and ok.any():
            idx = np.flatnonzero(ok)
            hit = fixed.query(shapely.polygons(corners[idx]), predicate="intersects")[0]
            ok[idx[hit]] = False
        # boxes placed before this batch
        near = grid.near(c)
        rows, cols = np.nonzero((near >= 0) & ok[:, None])
        if rows.size:
            j = near[rows, cols]
            d = np.hypot(*(grid.pos[j] - c[rows]).T)
            maybe = d < outer
            rows, j, d = rows[maybe], j[maybe], d[maybe]
            hit = d < inner
            test = ~hit
            hit[test] = _rects_overlap(
                c[rows[test]], u[rows[test]], half, grid.pos[j[test]], _unit(angles[j[test]]), half
            )
            ok[rows[hit]] = False
        # the batch's own survivors against each other
        idx = np.flatnonzero(ok)
        clash = np.zeros((len(idx), len(idx)), dtype=bool)
        p, q = np.triu_indices(len(idx), 1)
        d = np.hypot(*(c[idx[p]] - c[idx[q]]).T)
        maybe = d < outer
        p, q, d = p[maybe], q[maybe], d[maybe]
        hit = d < inner
        test = ~hit
        hit[test] = _rects_overlap(
            c[idx[p[test]]], u[idx[p[test]]], half, c[idx[q[test]]], u[idx[q[test]]], half
        )
        clash[p[hit], q[hit]] = clash[q[hit], p[hit]] = True
        accepted, misses = _accept_in_order(ok, clash, n - grid.count, misses, max_tries)
        angles[grid.count : grid.count + len(accepted)] = theta[accepted]
        grid.add(c[accepted])
    if grid.count < n:
        raise LayoutError(
            f"placed only {grid.count} of {n} boxes ({_fmt(2 * a)} x {_fmt(2 * b)} m) clear of "
            f"the walls, obstacles, landmarks, start area and each other after {max_tries} "
            "consecutive failed tries",
            source=spec.source,
            key="boxes",
            value=n,
            allowed="use fewer boxes or a larger arena",
        )
    corners = _box_corners(grid.pos, _unit(angles), local)
    return tuple(shapely.polygons(corners))


def _unit(theta: np.ndarray) -> np.ndarray:
    return np.stack([np.cos(theta), np.sin(theta)], -1)


def _box_corners(c: np.ndarray, u: np.ndarray, local: np.ndarray) -> np.ndarray:
    """Return the (k, 4, 2) corners of rectangles centred at ``c`` with first axis ``u``."""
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

    misses = 0
    while fits and grid.count < n and misses < max_tries:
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
        accepted, misses = _accept_in_order(ok, clash, n - grid.count, misses, max_tries)
        grid.add(c[accepted])
    if grid.count < n:
        raise LayoutError(
            f"placed only {grid.count} of {n} robots (radius {_fmt(radius)} m) without overlap "
            f"in the start area {_fmt(2 * hx)} x {_fmt(2 * hy)} m after {max_tries} "
            "consecutive failed tries",
            source=spec.source,
            key="robots",
            value=n,
            allowed="enlarge [start] half_size or use fewer robots",
        )
    return grid.pos
