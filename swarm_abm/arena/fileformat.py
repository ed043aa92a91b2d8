"""The arena file format: reading and validating arena TOML files.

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
    wall_height = 0.2        # for light occlusion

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
    radius = 0.085037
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

The file's shape is declared once, as the pydantic schema :class:`ArenaFile`
(types, positive sizes, non-negative counts, layout names, unknown keys; its JSON
Schema is ``swarm-abm schema arena``). What no schema can say is checked after it:
the base, lights, obstacles, fixed landmarks and start area inside the interior,
fixed landmarks clear of obstacles and of each other, keys a layout does not use.
Every problem raises :class:`~swarm_abm.errors.InvalidFileError` naming the file,
the dotted key (``lights[0].position``; list items count from 0), the value found
and what is allowed.

"""

from __future__ import annotations

import os
import tomllib
from collections.abc import Mapping
from functools import cache
from pathlib import Path
from typing import Annotated, Any, NoReturn

import shapely
import shapely.affinity
from pydantic import BaseModel, Field
from shapely.geometry import Point, Polygon, box

from swarm_abm.arena.builtin import builtin_file, builtin_names
from swarm_abm.arena.checks import (
    _check_fixed_landmarks,
    _interior_text,
    _landmark_capacity,
    _walls,
)
from swarm_abm.arena.spec import LANDMARK_LAYOUTS, ArenaSpec, Light, _fmt
from swarm_abm.errors import InvalidFileError, SwarmConfigError, UnknownNameError, did_you_mean
from swarm_abm.schema import (
    Count,
    Finite,
    Flag,
    NonNegative,
    Pair,
    Positive,
    PositivePair,
    Table,
    Text,
    integer,
    json_schema,
    literal,
    validate,
)

BUILTIN_DEFAULT = "side"
"""Name of the built-in arena used when none is given (the study's basic arena)."""

WALL_GAP = 0.35
"""Default distance (m) from the inner wall face to the landmarks of a named layout."""

BASE_RADIUS = 0.65
"""Radius (m) of the base disc when a file gives neither radius, semi-axes nor vertices."""

LANDMARK_COUNT = 4
"""Landmarks of the side and random layouts when a file gives no count."""

_LAYOUT_KEYS = {
    "side": ("layout", "radius", "count", "distance", "positions"),
    "cardinal": ("layout", "radius", "count", "distance", "positions"),
    "corners": ("layout", "radius", "count", "distance", "positions"),
    "random": ("layout", "radius", "count", "min_separation"),
    "explicit": ("layout", "radius", "count", "positions"),
}
"""The ``[landmarks]`` keys each layout uses (any other is an error)."""


# ------------------------------------------------------------------------ schema

Vertices = Annotated[list[Pair], Field(min_length=3)]  # a polygon [[x, y], ...]


class ArenaTable(Table):
    """``[arena]``: the space and its four walls."""

    size: PositivePair = Field((4.0, 4.0), description="whole space [w, h] (m), centred at 0")
    wall_thickness: Positive = Field(0.1, description="thickness of the walls (m)")
    wall_centre: PositivePair | None = Field(
        None, description="half-extents of the wall centre-lines (m); default size/2 - thickness"
    )
    wall_height: Positive = Field(0.2, description="height of the walls, for light occlusion (m)")


class BaseTable(Table):
    """``[base]``: the black floor region; a disc, an ellipse or a polygon."""

    centre: Pair | None = Field(None, description="centre of a disc or ellipse (m); default [0, 0]")
    radius: Positive | None = Field(None, description="radius of a disc (m); default 0.65")
    semi_axes: PositivePair | None = Field(
        None, description="semi-axes [a, b] of an axis-aligned ellipse (instead of radius)"
    )
    vertices: Vertices | None = Field(
        None, description="a polygon [[x, y], ...] (instead of centre and radius)"
    )


class LightTable(Table):
    """``[[lights]]``: one point light."""

    position: Pair | None = Field(None, description="[x, y] on the floor (m); default the base")
    height: Positive = Field(0.5, description="height above the floor (m)")
    intensity: Positive = Field(1.0, description="range scale: d reads as d / intensity")


class LandmarksTable(Table):
    """``[landmarks]``: where the landmarks stand."""

    layout: literal(LANDMARK_LAYOUTS) = Field("side", description="how landmarks are placed")
    positions: Annotated[list[Pair], Field(min_length=1)] | None = Field(
        None, description="fixed centres [[x, y], ...] (explicit, or instead of distance)"
    )
    count: integer(ge=1) | None = Field(
        None, description="number of landmarks (side, random: default 4)"
    )
    distance: Finite | None = Field(
        None, description="distance of a named layout from the centre (m); default 0.35 m "
        "inside the walls"
    )  # fmt: skip
    radius: Positive = Field(0.085037, description="landmark radius (m)")
    min_separation: NonNegative = Field(
        0.65, description="random layout: least distance between centres (m)"
    )


class BoxesTable(Table):
    """``[boxes]``: random boxes drawn per run."""

    count: Count = Field(0, description="number of boxes (the --boxes flag overrides it)")
    size: PositivePair = Field((0.2, 0.2), description="footprint [w, h] (m)")
    height: Positive = Field(0.2, description="height of every obstacle (m)")
    clear_of_start: Flag = Field(False, description="keep boxes off the start area")


class ObstacleTable(Table):
    """``[[obstacles]]``: one fixed obstacle, a polygon or an axis-aligned rectangle."""

    vertices: Vertices | None = Field(None, description="a simple polygon [[x, y], ...]")
    centre: Pair | None = Field(None, description="rectangle centre [x, y] (m), with size")
    size: PositivePair | None = Field(None, description="rectangle [w, h] (m), with centre")


class StartTable(Table):
    """``[start]``: the rectangle robots start in."""

    centre: Pair | None = Field(None, description="[x, y] (m); default the base centre")
    half_size: PositivePair = Field((0.7, 0.7), description="half-extents [hx, hy] (m)")


class ArenaFile(Table):
    """An arena file: every table is optional and defaults to the study's basic arena."""

    name: Annotated[Text, Field(min_length=1)] | None = Field(
        None, description="arena name; default the file name"
    )
    description: Text = Field("", description="one line shown by swarm-abm arenas")
    arena: ArenaTable = ArenaTable()
    base: BaseTable = BaseTable()
    lights: Annotated[list[LightTable], Field(min_length=1)] | None = Field(
        None, description="point lights; default one at the base centre"
    )
    landmarks: LandmarksTable = LandmarksTable()
    boxes: BoxesTable = BoxesTable()
    obstacles: list[ObstacleTable] = []
    start: StartTable = StartTable()


def arena_json_schema() -> dict:
    """The JSON Schema of arena files (``swarm-abm schema arena``)."""
    return json_schema(ArenaFile, "swarm-abm arena file",
                       "An arena for swarm-abm (TOML). Every key is optional.")  # fmt: skip


# ------------------------------------------------------------------------ loading


@cache
def _load_builtin(name: str) -> ArenaSpec:
    entry = builtin_file(name)
    return _parse_bytes(entry.read_bytes(), source=str(entry), default_name=name)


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
    builtins = builtin_names()
    listing = ", ".join(builtins)
    either = f"{listing}, or a path to a .toml file"
    if isinstance(name_or_path, str):
        text = name_or_path
        if not text.endswith(".toml") and not any(
            sep and sep in text for sep in ("/", os.sep, os.altsep)
        ):
            if text in builtins:
                return _load_builtin(text)
            raise UnknownNameError(
                f"unknown built-in arena{did_you_mean(text, builtins)}",
                key="arena",
                value=text,
                allowed=either,
            )
        path = Path(text)
    elif isinstance(name_or_path, os.PathLike):
        path = Path(name_or_path)
    else:
        raise SwarmConfigError(
            "expected an arena name or a path", key="arena", value=name_or_path, allowed=either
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
    return _parse(data, source, default_name=name)


# ------------------------------------------------------------- domain checks


class _Problems:
    """Raises the problems a schema cannot see, naming the file, key and value."""

    def __init__(self, source: str) -> None:
        self.source = source

    def fail(
        self, problem: str, key: str | None = None, value: object = None, allowed: str | None = None
    ) -> NoReturn:
        raise InvalidFileError(problem, source=self.source, key=key, value=value, allowed=allowed)

    def exclusive(self, table: BaseModel, prefix: str, given: str, others: tuple[str, ...],
                  allowed: str) -> None:  # fmt: skip
        """Fail if any of ``others`` is set beside ``given`` in ``table``."""
        for k in others:
            if k in table.model_fields_set:
                self.fail(f"give either {given} or {k}, not both", f"{prefix}.{k}",
                          getattr(table, k), allowed=allowed)  # fmt: skip

    def polygon(self, points: list[Pair], key: str, raw: object) -> Polygon:
        poly = Polygon(points)
        if not poly.is_valid or poly.area <= 0:
            self.fail(
                f"not a simple polygon with positive area ({shapely.is_valid_reason(poly)})",
                key, raw, allowed="at least 3 vertices of a non-self-intersecting polygon",
            )  # fmt: skip
        return poly


def _raw(data: Mapping[str, Any], *path: str | int) -> object:
    """The value as written in the file at ``path`` (for messages), or None."""
    value: Any = data
    for part in path:
        try:
            value = value[part]
        except (KeyError, IndexError, TypeError):
            return None
    return value


def _parse_bytes(raw: bytes, *, source: str, default_name: str) -> ArenaSpec:
    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise InvalidFileError(f"not UTF-8 text: {exc.reason}", source=source) from exc
    except tomllib.TOMLDecodeError as exc:
        raise InvalidFileError(f"not valid TOML: {exc}", source=source) from exc
    return _parse(data, source, default_name=default_name)


def _parse(data: Mapping[str, Any], source: str, *, default_name: str) -> ArenaSpec:
    f: ArenaFile = validate(ArenaFile, data, source=source)
    r = _Problems(source)
    a = f.arena

    # [arena]: walls and interior inside the space
    if a.wall_centre is not None:
        wall_centre, wall_key, wall_value = a.wall_centre, "arena.wall_centre", _raw(
            data, "arena", "wall_centre")  # fmt: skip
    else:
        t = a.wall_thickness
        wall_centre = (round(a.size[0] / 2 - t, 12), round(a.size[1] / 2 - t, 12))
        wall_key, wall_value = "arena.size", _raw(data, "arena", "size") or list(a.size)
    half_space = (a.size[0] / 2, a.size[1] / 2)
    for axis in (0, 1):
        if wall_centre[axis] + a.wall_thickness / 2 > half_space[axis] + 1e-12:
            r.fail(
                "the walls reach outside the space",
                wall_key,
                wall_value,
                allowed=f"wall_centre + wall_thickness / 2 <= size / 2 = {half_space}",
            )
        if wall_centre[axis] - a.wall_thickness / 2 <= 0:
            r.fail("the walls leave no interior", wall_key, wall_value,
                   allowed="wall_centre > wall_thickness / 2")  # fmt: skip
    walls, interior = _walls(wall_centre, a.wall_thickness)
    inside = _interior_text(interior)
    interior_cover = interior.buffer(1e-9, join_style="mitre")
    shapely.prepare(interior_cover)

    # [base]
    b = f.base
    base_radius: float | None
    base_axes: Pair | None
    base_centre = b.centre if b.centre is not None else (0.0, 0.0)
    if b.vertices is not None:
        r.exclusive(b, "base", "vertices", ("centre", "radius", "semi_axes"),
                    "vertices, or centre and radius (or semi_axes)")  # fmt: skip
        base_key, base_value = "base.vertices", _raw(data, "base", "vertices")
        base = r.polygon(b.vertices, base_key, base_value)
        base_centre = (float(base.centroid.x), float(base.centroid.y))
        base_radius = base_axes = None
    elif b.semi_axes is not None:
        r.exclusive(
            b, "base", "semi_axes", ("radius",), "radius (a disc) or semi_axes (an ellipse)"
        )
        base_axes, base_radius = b.semi_axes, None
        base = shapely.affinity.scale(Point(base_centre).buffer(1.0, quad_segs=64), *base_axes)
        base_key, base_value = "base.semi_axes", _raw(data, "base", "semi_axes")
    else:
        base_radius = b.radius if b.radius is not None else BASE_RADIUS
        base = Point(base_centre).buffer(base_radius, quad_segs=64)
        base_axes = (base_radius, base_radius)
        base_key = "base.radius" if b.radius is not None else "base.centre"
        base_value = _raw(data, "base", "radius") or _raw(data, "base", "centre") or base_radius
    if not interior_cover.covers(base):
        r.fail("the base lies outside the arena interior", base_key, base_value, allowed=inside)

    # [[lights]]
    lights = []
    for i, lt in enumerate(f.lights if f.lights is not None else [LightTable()]):
        pos = lt.position if lt.position is not None else base_centre
        if not interior_cover.covers(Point(pos)):
            r.fail("the light lies outside the arena interior", f"lights[{i}].position",
                   _raw(data, "lights", i, "position"), allowed=inside)  # fmt: skip
        lights.append(Light(position=pos, height=lt.height, intensity=lt.intensity))

    # [[obstacles]]
    obstacles = []
    for i, ob in enumerate(f.obstacles):
        key = f"obstacles[{i}]"
        if ob.vertices is not None:
            r.exclusive(ob, key, "vertices", ("centre", "size"), "vertices, or centre and size")
            okey, ovalue = f"{key}.vertices", _raw(data, "obstacles", i, "vertices")
            poly = r.polygon(ob.vertices, okey, ovalue)
        elif ob.centre is not None and ob.size is not None:
            (cx, cy), (w, h) = ob.centre, ob.size
            poly = box(cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2)
            okey, ovalue = f"{key}.centre", _raw(data, "obstacles", i, "centre")
        else:
            r.fail(
                "an obstacle needs vertices, or centre and size",
                key,
                _raw(data, "obstacles", i) or None,
                allowed="vertices = [[x, y], ...], or centre = [x, y] with size = [w, h]",
            )
        if not interior_cover.covers(poly):
            r.fail("the obstacle lies outside the arena interior", okey, ovalue, allowed=inside)
        obstacles.append(poly)

    # [landmarks]
    lm = f.landmarks
    raw_lm = _raw(data, "landmarks") or {}
    for k in sorted(lm.model_fields_set, key=list(LandmarksTable.model_fields).index):
        if k not in _LAYOUT_KEYS[lm.layout]:
            r.fail(f"not used by the {lm.layout!r} layout", f"landmarks.{k}", raw_lm.get(k),
                   allowed=", ".join(_LAYOUT_KEYS[lm.layout]))  # fmt: skip
    positions, count = _landmark_positions(r, lm, raw_lm, interior, a.size)
    if lm.layout == "random":
        x0, y0, x1, y1 = interior.bounds
        if 2 * lm.radius >= min(x1 - x0, y1 - y0):
            r.fail("landmarks do not fit in the interior", "landmarks.radius", lm.radius,
                   allowed=f"a radius < {_fmt(min(x1 - x0, y1 - y0) / 2)}")  # fmt: skip
        most = _landmark_capacity(interior, lm.radius, lm.min_separation)
        if count > most:
            r.fail(f"{count} landmarks {_fmt(max(lm.min_separation, 2 * lm.radius))} m apart "
                   "cannot fit in the interior", "landmarks.count", count,
                   allowed=f"at most {most}")  # fmt: skip
    else:
        _check_fixed_landmarks(r, raw_lm, positions, lm.radius, interior, obstacles)

    # [start]
    st = f.start
    start_centre = st.centre if st.centre is not None else base_centre
    (sx, sy), (hx, hy) = start_centre, st.half_size
    if not interior_cover.covers(box(sx - hx, sy - hy, sx + hx, sy + hy)):
        skey = "half_size" if "half_size" in st.model_fields_set else "centre"
        r.fail("the start area lies outside the arena interior", f"start.{skey}",
               _raw(data, "start", skey) or list(st.half_size), allowed=inside)  # fmt: skip

    return ArenaSpec(
        name=f.name if f.name is not None else default_name,
        description=f.description,
        source=source,
        size=a.size,
        wall_thickness=a.wall_thickness,
        wall_centre=wall_centre,
        walls=walls,
        interior=interior,
        base=base,
        base_centre=base_centre,
        base_radius=base_radius,
        lights=tuple(lights),
        landmark_layout=lm.layout,
        landmark_positions=tuple(positions),
        landmark_count=count,
        landmark_radius=lm.radius,
        landmark_min_separation=lm.min_separation,
        obstacles=tuple(obstacles),
        obstacle_height=f.boxes.height,
        wall_height=a.wall_height,
        base_axes=base_axes,
        boxes_clear_of_start=f.boxes.clear_of_start,
        boxes=f.boxes.count,
        box_size=f.boxes.size,
        start_centre=start_centre,
        start_half_size=st.half_size,
    )


def _landmark_positions(
    r: _Problems, lm: LandmarksTable, raw: Mapping[str, Any], interior: Polygon, size: Pair
) -> tuple[list[Pair], int]:
    """Resolve the landmark centres of a layout (empty for ``random``) and their count."""
    if lm.layout == "random":
        return [], lm.count if lm.count is not None else LANDMARK_COUNT
    if lm.layout == "explicit" and lm.positions is None:
        r.fail("the 'explicit' layout needs positions", "landmarks.positions",
               allowed="positions = [[x, y], ...]")  # fmt: skip
    if lm.positions is not None:
        r.exclusive(lm, "landmarks", "positions", ("distance",), "positions, or distance")
        positions = list(lm.positions)
    else:
        _, _, ix, iy = interior.bounds
        if lm.distance is not None:
            dx = dy = lm.distance
        else:
            dx, dy = round(ix - WALL_GAP, 12), round(iy - WALL_GAP, 12)
        if lm.layout == "side":
            n = lm.count if lm.count is not None else LANDMARK_COUNT
            w = size[0]
            if n * 2 * lm.radius > w:
                given = "count" if lm.count is not None else "radius"
                r.fail(
                    f"{n} landmarks of radius {_fmt(lm.radius)} do not fit on one line "
                    f"across the arena width {_fmt(w)}",
                    f"landmarks.{given}",
                    raw.get(given, lm.radius),
                    allowed=f"count * 2 * radius <= {_fmt(w)}",
                )
            positions = [(round(-w / 2 + (i + 0.5) * w / n, 12), dy) for i in range(n)]
        elif lm.layout == "cardinal":
            positions = [(0.0, dy), (dx, 0.0), (0.0, -dy), (-dx, 0.0)]
        else:  # corners
            positions = [(-dx, dy), (dx, dy), (dx, -dy), (-dx, -dy)]
    if lm.count is not None and lm.count != len(positions):
        r.fail(f"does not match the {len(positions)} landmark positions", "landmarks.count",
               lm.count, allowed=f"{len(positions)}, or leave count out")  # fmt: skip
    return positions, len(positions)
