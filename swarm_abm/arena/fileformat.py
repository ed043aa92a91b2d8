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

"""

from __future__ import annotations

import difflib
import math
import os
import tomllib
from collections.abc import Mapping, Sequence
from functools import cache, lru_cache
from importlib import resources
from pathlib import Path
from typing import Any, NoReturn

import shapely
import shapely.affinity
from shapely.geometry import Point, Polygon, box

from swarm_abm.arena.checks import (
    _check_fixed_landmarks,
    _interior_text,
    _landmark_capacity,
    _walls,
)
from swarm_abm.arena.spec import LANDMARK_LAYOUTS, ArenaSpec, Light, Pair, _fmt
from swarm_abm.errors import InvalidFileError, SwarmConfigError, UnknownNameError

BUILTIN_DEFAULT = "side"
"""Name of the built-in arena used when none is given (the study's basic arena)."""

WALL_GAP = 0.35
"""Default distance (m) from the inner wall face to the landmarks of a named layout."""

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
