"""The study simulator's random placement, reproduced draw for draw from its seed.

ARGoS 3 (3.0.0-beta59, the version the study's reference runs used) places the
boxes and robots of an arena file's ``<distribute>`` blocks with its own random
stream, seeded by the experiment's ``random_seed``. :func:`argos_placement`
repeats that stream and those draws, so a model run can start from exactly the
layout of a given ARGoS run: the same boxes, the same robot positions and
headings. ``swarm-abm validate`` uses it to pair each model run with the layout
of a reference run (docs/model.md §10).

How ARGoS draws (read from its sources and checked against the reference's
tracked runs, where every robot still resting at tick 10 sits where this module
puts it, to the file's 4 decimals):

- The seed starts a Mersenne Twister (MT19937, the reference seeding). The
  stream the placement uses is the first one made from it: its seed is that
  generator's first 32-bit output, mapped to [1, 2³² − 1].
- A uniform value in [lo, hi] is one 32-bit output u, as lo + (hi − lo)·u/(2³² − 1).
  A coordinate whose range is empty (z, pitch, roll) draws nothing.
- Each try of an entity draws x, then y, then its yaw in degrees in [0, 360).
  ARGoS passes these through its XML tree as text, so each is rounded to 6
  significant digits first.
- Boxes come first, uniform over the whole arena; then the robots, one after
  another, uniform in the start area. A try that overlaps a wall, a fixed
  obstacle, a landmark or an entity placed before is thrown away; after
  ``max_trials + 1`` tries of one entity ARGoS gives up (and the study skipped
  that seed).
- Foot-bots (robots and landmarks) are discs of radius
  :data:`ARGOS_BODY_RADIUS`; boxes are the arena's box rectangles.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.geometry import Polygon

from swarm_abm.arena.placement import _box_corners
from swarm_abm.arena.spec import ArenaSpec
from swarm_abm.errors import LayoutError, SwarmConfigError

ARGOS_BODY_RADIUS = 0.085036758
"""A foot-bot's body radius in ARGoS (m): robots and the study's landmarks."""

ARGOS_MAX_TRIALS = 100
"""The ``max_trials`` of the study's ``<distribute>`` blocks."""

_U32 = 4294967295.0  # 2**32 - 1: ARGoS maps a 32-bit output by this


class MersenneTwister:
    """MT19937 with the reference seeding (``init_genrand``), 32-bit outputs.

    It is NumPy's legacy ``RandomState``, whose stream NumPy keeps frozen.
    """

    def __init__(self, seed: int) -> None:
        self._mt = np.random.RandomState(seed & 0xFFFFFFFF)

    def next_u32(self) -> int:
        """The next 32-bit output."""
        return int(self._mt.randint(2**32, dtype=np.uint64))

    def uniform(self, lo: float, hi: float) -> float:
        """A uniform value in [lo, hi], as ARGoS maps one output."""
        return self.next_u32() / _U32 * (hi - lo) + lo


def placement_stream(seed: int) -> MersenneTwister:
    """The stream ARGoS places entities with, for an experiment's ``random_seed``."""
    seeder = MersenneTwister(seed)
    return MersenneTwister(int(seeder.next_u32() / _U32 * (_U32 - 1.0) + 1.0))


def _text(value: float) -> float:
    """A value written as ARGoS writes it into its XML tree (6 significant digits), read back."""
    return float(f"{value:g}")


def _yaw(degrees: float) -> float:
    """The heading of a rotation by ``degrees`` about z, in [−π, π)."""
    yaw = math.remainder(math.radians(degrees), 2 * math.pi)
    return -math.pi if yaw >= math.pi else yaw


def _draw(stream: MersenneTwister, lo: tuple[float, float], hi: tuple[float, float],
          ) -> tuple[float, float, float]:  # fmt: skip
    x = _text(stream.uniform(lo[0], hi[0]))
    y = _text(stream.uniform(lo[1], hi[1]))
    return x, y, _yaw(_text(stream.uniform(0.0, 360.0)))


def argos_placement(
    spec: ArenaSpec,
    *,
    seed: int,
    n_robots: int,
    n_boxes: int,
    max_trials: int = ARGOS_MAX_TRIALS,
) -> tuple[tuple[Polygon, ...], np.ndarray, np.ndarray]:
    """The boxes and robots ARGoS places for ``seed`` in this arena (see the module).

    Args:
        spec: The arena; its landmarks must be at fixed positions.
        seed: ARGoS's ``random_seed`` (a whole number, 0 to 2³² − 1).
        n_robots: Robots to place.
        n_boxes: Boxes to place.
        max_trials: ARGoS's ``max_trials``: each entity gets that many tries plus one.

    Returns:
        The boxes (polygons), robot positions ``(n, 2)`` and headings ``(n,)``.

    Raises:
        SwarmConfigError: If the arena's landmarks are random or the seed is out of range.
        LayoutError: If an entity cannot be placed, as ARGoS then aborted the run.

    """
    if spec.landmark_layout == "random":
        raise SwarmConfigError(
            "ARGoS placement needs landmarks at fixed positions", source=spec.source,
            key="landmarks.layout", value="random", allowed="a fixed landmark layout",
        )  # fmt: skip
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or not 0 <= seed < 2**32:
        raise SwarmConfigError("not an ARGoS random_seed", key="argos_seed", value=seed,
                               allowed="a whole number from 0 to 4294967295")  # fmt: skip
    stream = placement_stream(int(seed))
    landmarks = np.array(spec.landmark_positions, dtype=np.float64).reshape(-1, 2)
    landmark_points = shapely.points(landmarks)
    fixed = shapely.STRtree(list(spec.walls) + list(spec.obstacles))
    half = np.array(spec.box_size) / 2
    x0, x1, y0, y1 = spec.bounds
    boxes: list[Polygon] = []
    for i in range(n_boxes):
        for _ in range(max_trials + 1):
            x, y, yaw = _draw(stream, (x0, y0), (x1, y1))
            corners = _box_corners(np.array([[x, y]]), np.array([[math.cos(yaw), math.sin(yaw)]]),
                                   half)  # fmt: skip
            poly = Polygon(corners[0])
            if (
                not len(fixed.query(poly, predicate="intersects"))
                and not np.any(shapely.distance(poly, landmark_points)
                               < ARGOS_BODY_RADIUS)
                and not any(poly.intersects(b) for b in boxes)
            ):  # fmt: skip
                boxes.append(poly)
                break
        else:
            raise _failed(spec, seed, f"box {i + 1} of {n_boxes}", max_trials)
    solid = shapely.STRtree(list(spec.walls) + list(spec.obstacles) + boxes)
    (cx, cy), (hx, hy) = spec.start_centre, spec.start_half_size
    discs = [tuple(p) for p in landmarks]
    poses = []
    for i in range(n_robots):
        for _ in range(max_trials + 1):
            x, y, yaw = _draw(stream, (cx - hx, cy - hy), (cx + hx, cy + hy))
            point = shapely.Point(x, y)
            near = solid.query(point, predicate="dwithin", distance=ARGOS_BODY_RADIUS)
            if not len(near) and all(math.hypot(x - a, y - b) >= 2 * ARGOS_BODY_RADIUS
                                     for a, b in discs):  # fmt: skip
                poses.append((x, y, yaw))
                discs.append((x, y))
                break
        else:
            raise _failed(spec, seed, f"robot {i + 1} of {n_robots}", max_trials)
    out = np.array(poses, dtype=np.float64).reshape(-1, 3)
    return tuple(boxes), out[:, :2].copy(), out[:, 2].copy()


def _failed(spec: ArenaSpec, seed: int, what: str, max_trials: int) -> LayoutError:
    return LayoutError(
        f"ARGoS's placement for this seed cannot place {what} in {max_trials + 1} tries "
        "(ARGoS aborted such runs)", source=spec.source, key="argos_seed", value=seed,
        allowed="a seed the reference simulator could place, or fewer robots or boxes",
    )  # fmt: skip
