"""Arena files, their validation, and random layouts (docs/model.md §3)."""

from __future__ import annotations

import math
import pickle
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from malformed import ARENA_FILES
from shapely.geometry import Point

from swarm_abm.arena import (
    BUILTIN_DEFAULT,
    LANDMARK_LAYOUTS,
    ArenaSpec,
    Layout,
    Light,
    arena_from_dict,
    build_layout,
    list_builtin_arenas,
    load_arena,
)
from swarm_abm.errors import SwarmConfigError

ROBOT_R = 0.085
BUILTINS = sorted(list_builtin_arenas())
EXPECTED_BUILTINS = {
    "side",
    "cardinal",
    "corners",
    "random",
    "side_6x6",
    "side_8x8",
    "open_10x10",
    "open_20x20",
}


def write(tmp_path: Path, text: str, name: str = "bad_arena.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def layout(name: str = "side", seed: int = 0, **kwargs) -> Layout:
    kwargs.setdefault("n_robots", 20)
    return build_layout(load_arena(name), rng=np.random.default_rng(seed), **kwargs)


# ------------------------------------------------------------------- built-ins


def test_builtin_arenas_are_the_toml_files_found_through_importlib_resources():
    files = {
        entry.name.removesuffix(".toml")
        for entry in resources.files("swarm_abm.arenas").iterdir()
        if entry.name.endswith(".toml")
    }
    assert set(BUILTINS) == files
    assert EXPECTED_BUILTINS <= files


@pytest.mark.parametrize("name", BUILTINS)
def test_every_builtin_loads_by_name_with_a_description(name):
    spec = load_arena(name)
    assert isinstance(spec, ArenaSpec)
    assert spec.name == name
    assert spec.description and "\n" not in spec.description
    assert list_builtin_arenas()[name] == spec.description
    assert spec.source.endswith(f"{name}.toml")


@pytest.mark.parametrize("name", BUILTINS)
def test_every_builtin_builds_a_layout_with_its_default_boxes(name):
    spec = load_arena(name)
    lay = build_layout(spec, n_robots=20, rng=np.random.default_rng(1))
    assert lay.n_boxes == spec.boxes
    assert len(lay.obstacles) == len(spec.obstacles) + spec.boxes
    assert lay.landmarks.shape == (spec.landmark_count, 2)


def test_builtin_loads_through_a_path_too():
    path = resources.files("swarm_abm.arenas").joinpath("side.toml")
    with resources.as_file(path) as real:
        spec = load_arena(real)
    assert spec.landmark_positions == load_arena("side").landmark_positions


def test_default_builtin_is_the_basic_side_arena_with_ten_boxes():
    spec = load_arena(BUILTIN_DEFAULT)
    assert BUILTIN_DEFAULT == "side"
    assert spec.landmark_layout == "side"
    assert spec.size == (4.0, 4.0)
    assert spec.boxes == 10


def test_basic_arena_walls_are_centred_at_1_9_and_interior_is_1_85():
    spec = load_arena("side")
    assert spec.wall_thickness == 0.1
    assert spec.wall_centre == (1.9, 1.9)
    assert spec.interior.bounds == pytest.approx((-1.85, -1.85, 1.85, 1.85), abs=1e-12)
    assert len(spec.walls) == 4
    walls = shapely.union_all(spec.walls)
    assert walls.bounds == pytest.approx((-1.95, -1.95, 1.95, 1.95))
    assert walls.area == pytest.approx(3.9**2 - 3.7**2)
    assert not any(w.overlaps(spec.interior) for w in spec.walls)
    assert spec.bounds == (-2.0, 2.0, -2.0, 2.0)


def test_basic_arena_is_the_studys():
    spec = load_arena("side")
    assert spec.base_centre == (-0.13, 0.08)  # the floor image's black spot
    assert spec.base_radius is None and spec.base_axes == (0.663, 0.686)
    assert spec.base.area == pytest.approx(math.pi * 0.663 * 0.686, rel=1e-3)
    assert spec.lights == (Light(position=(0.0, 0.0), height=0.5, intensity=1.0),)
    assert spec.landmark_count == 4
    assert spec.landmark_radius == 0.085037
    assert spec.landmark_min_separation == 0.65
    assert spec.box_size == (0.2, 0.2)
    assert spec.obstacle_height == 0.2 and spec.wall_height == 0.2
    assert spec.obstacles == ()
    assert spec.start_centre == (0.0, 0.0)
    assert spec.start_half_size == (0.7, 0.7)


def test_an_empty_file_is_the_basic_arena_with_a_centred_disc_base_and_no_boxes(tmp_path):
    spec = load_arena(write(tmp_path, "", "minimal.toml"))
    basic = load_arena("side")
    assert spec.name == "minimal"
    for field in (
        "size",
        "wall_centre",
        "wall_height",
        "lights",
        "landmark_positions",
        "start_centre",
        "start_half_size",
        "box_size",
        "obstacle_height",
    ):
        assert getattr(spec, field) == getattr(basic, field), field
    assert spec.interior.equals(basic.interior)
    assert (spec.base_centre, spec.base_radius, spec.boxes) == ((0.0, 0.0), 0.65, 0)


def test_side_landmarks_are_a_line_at_y_1_5():
    assert load_arena("side").landmark_positions == (
        (-1.5, 1.5),
        (-0.5, 1.5),
        (0.5, 1.5),
        (1.5, 1.5),
    )


def test_cardinal_landmarks_are_the_compass_points_1_5_m_from_the_centre():
    assert set(load_arena("cardinal").landmark_positions) == {
        (0.0, 1.5),
        (1.5, 0.0),
        (0.0, -1.5),
        (-1.5, 0.0),
    }


def test_corners_landmarks_are_at_plus_minus_1_5():
    assert set(load_arena("corners").landmark_positions) == {
        (-1.5, 1.5),
        (1.5, 1.5),
        (1.5, -1.5),
        (-1.5, -1.5),
    }


def test_random_builtin_draws_four_landmarks():
    spec = load_arena("random")
    assert spec.landmark_layout == "random"
    assert spec.landmark_count == 4
    assert spec.landmark_positions == ()


@pytest.mark.parametrize(
    ("name", "half", "xs", "y"),
    [
        ("side_6x6", 2.9, (-2.25, -0.75, 0.75, 2.25), 2.5),
        ("side_8x8", 3.9, (-3.0, -1.0, 1.0, 3.0), 3.5),
    ],
)
def test_larger_side_arenas_keep_landmarks_0_35_m_from_the_north_wall(name, half, xs, y):
    spec = load_arena(name)
    assert spec.wall_centre == (half, half)
    inner = spec.interior.bounds[3]
    assert inner == pytest.approx(half - 0.05)
    assert spec.landmark_positions == tuple((x, y) for x in xs)
    assert inner - y == pytest.approx(0.35)


def test_named_layouts_default_to_0_35_m_inside_the_walls_of_any_arena(tmp_path):
    text = '[arena]\nsize = [6.0, 4.0]\n[landmarks]\nlayout = "corners"'
    spec = load_arena(write(tmp_path, text))
    assert spec.interior.bounds == pytest.approx((-2.85, -1.85, 2.85, 1.85))
    assert set(spec.landmark_positions) == {(-2.5, 1.5), (2.5, 1.5), (2.5, -1.5), (-2.5, -1.5)}


def test_side_count_spreads_landmarks_evenly_across_the_width(tmp_path):
    spec = load_arena(write(tmp_path, "[landmarks]\ncount = 2\ndistance = 1.0"))
    assert spec.landmark_positions == ((-1.0, 1.0), (1.0, 1.0))


@pytest.mark.parametrize("name", ["side_6x6", "side_8x8", "open_10x10", "open_20x20"])
def test_light_is_in_range_from_the_whole_floor_of_larger_arenas(name):
    spec = load_arena(name)
    (light,) = spec.lights
    x0, y0, x1, y1 = spec.interior.bounds
    far = max(math.dist(light.position, (x, y)) for x in (x0, x1) for y in (y0, y1))
    far_robot = far - math.sqrt(2) * ROBOT_R  # robot centres stay a radius from the walls
    distance_3d = math.hypot(far_robot, light.height - 0.06)  # light ring 6 cm up
    assert distance_3d / light.intensity <= 2.5


@pytest.mark.parametrize(
    ("name", "half", "base_r", "start", "count", "intensity", "boxes"),
    [
        ("open_10x10", 4.9, 1.5, 3.0, 8, 2.8, 40),
        ("open_20x20", 9.9, 3.0, 7.0, 16, 5.6, 200),
    ],
)
def test_benchmark_arenas_have_their_documented_settings(
    name, half, base_r, start, count, intensity, boxes
):
    spec = load_arena(name)
    assert spec.wall_centre == (half, half)
    assert spec.base_radius == base_r
    assert spec.start_half_size == (start, start)
    assert spec.landmark_layout == "random"
    assert spec.landmark_count == count
    assert spec.lights[0].intensity == intensity
    assert spec.boxes == boxes


# -------------------------------------------------------------- custom files


def test_polygon_base_obstacles_lights_and_explicit_landmarks_load(tmp_path):
    spec = load_arena(
        write(
            tmp_path,
            """
name = "custom"
description = "test"
[base]
vertices = [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]
[[lights]]
position = [0.0, 0.0]
[[lights]]
position = [1.0, 1.0]
height = 1.0
intensity = 2
[landmarks]
layout = "explicit"
positions = [[1.5, 0.0], [-1.5, 0.0], [0.0, -1.5]]
[[obstacles]]
vertices = [[1.0, -1.0], [1.4, -1.0], [1.2, -0.6]]
[[obstacles]]
centre = [-1.0, -1.0]
size = [0.4, 0.2]
""",
            "custom.toml",
        )
    )
    assert spec.name == "custom"
    assert spec.base_radius is None
    assert spec.base.area == pytest.approx(1.0)
    assert spec.base_centre == pytest.approx((0.0, 0.0))
    assert spec.lights[1] == Light((1.0, 1.0), 1.0, 2.0)
    assert spec.landmark_layout == "explicit"
    assert spec.landmark_count == 3
    assert len(spec.obstacles) == 2
    assert spec.obstacles[1].bounds == pytest.approx((-1.2, -1.1, -0.8, -0.9))
    lay = build_layout(spec, n_robots=10, n_boxes=5, rng=np.random.default_rng(3))
    assert lay.obstacles[:2] == spec.obstacles
    assert lay.n_boxes == 5


def test_arena_from_dict_validates_like_a_file():
    spec = arena_from_dict({"landmarks": {"layout": "cardinal"}}, source="<test>")
    assert set(spec.landmark_positions) == set(load_arena("cardinal").landmark_positions)
    with pytest.raises(SwarmConfigError, match="<test>: landmarks.layuot"):
        arena_from_dict({"landmarks": {"layuot": "side"}}, source="<test>")


def test_loaded_specs_are_immutable():
    spec = load_arena("side")
    with pytest.raises(AttributeError):
        spec.boxes = 3  # type: ignore[misc]


# ----------------------------------------------------------------- bad input

BAD = ARENA_FILES


@pytest.mark.parametrize(("text", "key", "value"), BAD, ids=[f"{k}:{v}" for _, k, v in BAD])
def test_bad_input_raises_an_error_naming_the_file_the_key_and_the_value(
    tmp_path, text, key, value
):
    path = write(tmp_path, text)
    with pytest.raises(SwarmConfigError) as info:
        load_arena(path)
    message = str(info.value)
    assert "bad_arena.toml" in message
    assert f": {key}: " in message
    assert value in message
    assert info.value.key == key


def test_unknown_key_lists_the_allowed_keys(tmp_path):
    with pytest.raises(SwarmConfigError) as info:
        load_arena(write(tmp_path, "[boxes]\nnumber = 3"))
    assert info.value.allowed == "count, size, height, clear_of_start"
    assert "allowed: count, size, height" in str(info.value)


def test_unknown_layout_lists_the_allowed_layouts(tmp_path):
    with pytest.raises(SwarmConfigError) as info:
        load_arena(write(tmp_path, '[landmarks]\nlayout = "grid"'))
    assert info.value.allowed == ", ".join(LANDMARK_LAYOUTS)


def test_invalid_toml_names_the_file_and_the_line(tmp_path):
    with pytest.raises(SwarmConfigError, match=r"bad_arena\.toml: not valid TOML.*line 2"):
        load_arena(write(tmp_path, "[arena]\nsize = = 4\n"))


def test_non_utf8_file_raises_swarm_config_error(tmp_path):
    path = tmp_path / "latin1.toml"
    path.write_bytes(b'description = "caf\xe9"\n')
    with pytest.raises(SwarmConfigError, match="latin1.toml: not UTF-8"):
        load_arena(path)


def test_missing_file_lists_the_builtin_names(tmp_path):
    with pytest.raises(SwarmConfigError) as info:
        load_arena(tmp_path / "nowhere.toml")
    message = str(info.value)
    assert "nowhere.toml" in message and "no such arena file" in message
    for name in EXPECTED_BUILTINS:
        assert name in message


def test_directory_instead_of_file_raises_swarm_config_error(tmp_path):
    folder = tmp_path / "arena.toml"
    folder.mkdir()
    with pytest.raises(SwarmConfigError, match="is a directory"):
        load_arena(folder)


def test_unknown_builtin_name_suggests_a_close_match_and_lists_builtins():
    with pytest.raises(SwarmConfigError) as info:
        load_arena("sides")
    message = str(info.value)
    assert "'sides'" in message and "did you mean 'side'" in message
    assert "cardinal" in message and "open_20x20" in message


def test_wrong_argument_type_raises_swarm_config_error():
    with pytest.raises(SwarmConfigError, match="expected an arena name or a path"):
        load_arena(42)  # type: ignore[arg-type]


# -------------------------------------------------------------------- layouts


@pytest.mark.parametrize("seed", range(12))
@pytest.mark.parametrize("name", ["random", "open_10x10", "open_20x20"])
def test_random_landmarks_stay_out_of_the_base_inside_the_interior_and_apart(name, seed):
    spec = load_arena(name)
    lay = build_layout(spec, n_robots=5, n_boxes=0, rng=np.random.default_rng(seed))
    pts, r = lay.landmarks, spec.landmark_radius
    assert pts.shape == (spec.landmark_count, 2) and pts.dtype == np.float64
    assert np.all(shapely.distance(shapely.points(pts), spec.base) >= r)
    x0, y0, x1, y1 = spec.interior.bounds
    assert np.all((pts[:, 0] - r >= x0) & (pts[:, 0] + r <= x1))
    assert np.all((pts[:, 1] - r >= y0) & (pts[:, 1] + r <= y1))
    gaps = np.hypot(*(pts[:, None] - pts[None, :]).transpose(2, 0, 1))
    assert np.all(gaps[np.triu_indices(len(pts), 1)] >= 0.65)


def test_random_landmarks_avoid_a_polygon_base(tmp_path):
    spec = load_arena(
        write(
            tmp_path,
            """
[base]
vertices = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]
[landmarks]
layout = "random"
count = 5
""",
        )
    )
    for seed in range(10):
        lay = build_layout(spec, n_robots=3, rng=np.random.default_rng(seed))
        assert np.all(shapely.distance(shapely.points(lay.landmarks), spec.base) >= 0.085)


def test_many_random_landmarks_keep_their_separation():
    spec = arena_from_dict(
        {
            "arena": {"size": [20.0, 20.0]},
            "base": {"radius": 0.5},
            "landmarks": {"layout": "random", "count": 100, "min_separation": 0.2},
        }
    )
    pts = build_layout(spec, n_robots=3, rng=np.random.default_rng(0)).landmarks
    gaps = np.hypot(*(pts[:, None] - pts[None, :]).transpose(2, 0, 1))
    assert pts.shape == (100, 2)
    assert np.all(gaps[np.triu_indices(100, 1)] >= 0.2)


def test_random_landmarks_avoid_fixed_obstacles(tmp_path):
    spec = load_arena(
        write(
            tmp_path,
            """
[landmarks]
layout = "random"
count = 6
min_separation = 0.3
[[obstacles]]
centre = [1.0, 0.0]
size = [1.5, 3.5]
[start]
centre = [-1.0, 0.0]
half_size = [0.5, 0.5]
[base]
centre = [-1.0, 0.0]
radius = 0.3
""",
            "obstacle_room.toml",
        )
    )
    for seed in range(10):
        lay = build_layout(spec, n_robots=3, rng=np.random.default_rng(seed))
        dist = shapely.distance(shapely.points(lay.landmarks), spec.obstacles[0])
        assert np.all(dist >= spec.landmark_radius)


@pytest.mark.parametrize("seed", range(8))
def test_boxes_never_overlap_walls_each_other_landmarks_or_robots(seed):
    spec = load_arena("side")
    lay = build_layout(spec, n_robots=30, n_boxes=20, rng=np.random.default_rng(seed))
    boxes = lay.obstacles[len(spec.obstacles) :]
    assert lay.n_boxes == len(boxes) == 20
    interior = spec.interior.buffer(1e-9)
    discs = [Point(p).buffer(spec.landmark_radius, quad_segs=32) for p in lay.landmarks]
    robots = [Point(p).buffer(lay.robot_radius, quad_segs=32) for p in lay.robot_positions]
    for i, b in enumerate(boxes):
        assert b.area == pytest.approx(0.04)
        assert interior.covers(b)
        assert not any(b.intersects(w) and b.intersection(w).area > 1e-12 for w in spec.walls)
        assert not any(b.intersects(d) for d in discs)
        assert not any(b.intersects(r) for r in robots)
        assert not any(b.intersects(o) for o in boxes[i + 1 :])


def test_boxes_may_stand_in_the_start_square_as_in_the_study():
    spec = load_arena("side")
    inside = 0
    for seed in range(10):
        lay = build_layout(spec, n_robots=30, n_boxes=20, rng=np.random.default_rng(seed))
        inside += sum(b.intersects(spec.start_area) for b in lay.obstacles)
    # the start square is 1.96 of 13.7 m^2: about one box in seven lands on it
    assert 10 <= inside <= 60


@pytest.mark.parametrize("seed", range(4))
def test_clear_of_start_keeps_boxes_out_of_the_start_area(tmp_path, seed):
    spec = load_arena(write(tmp_path, "[boxes]\nclear_of_start = true"))
    lay = build_layout(spec, n_robots=40, n_boxes=20, rng=np.random.default_rng(seed))
    assert not any(b.intersects(spec.start_area) for b in lay.obstacles)


def test_a_layout_whose_robots_do_not_fit_among_the_boxes_is_redrawn_from_the_same_seed():
    spec = load_arena("side")
    # 40 robots and 20 boxes: the study's simulator gave up on most such seeds
    for seed in range(6):
        a = build_layout(spec, n_robots=40, n_boxes=20, rng=np.random.default_rng(seed))
        b = build_layout(spec, n_robots=40, n_boxes=20, rng=np.random.default_rng(seed))
        assert len(a.robot_positions) == 40
        np.testing.assert_array_equal(a.robot_positions, b.robot_positions)


def test_boxes_have_varied_orientations():
    lay = layout(n_boxes=20, seed=5)
    angles = set()
    for b in lay.obstacles:
        (x0, y0), (x1, y1) = np.asarray(b.exterior.coords)[:2]
        angles.add(round(math.atan2(y1 - y0, x1 - x0) % (math.pi / 2), 3))
    assert len(angles) > 10


def test_boxes_avoid_fixed_obstacles(tmp_path):
    spec = load_arena(write(tmp_path, "[[obstacles]]\ncentre = [1.2, -1.0]\nsize = [0.8, 1.0]"))
    for seed in range(5):
        lay = build_layout(spec, n_robots=10, n_boxes=30, rng=np.random.default_rng(seed))
        assert not any(b.intersects(spec.obstacles[0]) for b in lay.obstacles[1:])


def test_n_boxes_overrides_the_arena_default():
    spec = load_arena("open_10x10")
    assert build_layout(spec, n_robots=5, rng=np.random.default_rng(0)).n_boxes == 40
    lay = build_layout(spec, n_robots=5, n_boxes=3, rng=np.random.default_rng(0))
    assert lay.n_boxes == 3 and len(lay.obstacles) == 3


def assert_robots_placed_validly(lay: Layout, n: int) -> None:
    spec, pos, r = lay.spec, lay.robot_positions, lay.robot_radius
    assert pos.shape == (n, 2) and pos.dtype == np.float64
    (cx, cy), (hx, hy) = spec.start_centre, spec.start_half_size
    assert np.all(np.abs(pos[:, 0] - cx) <= hx) and np.all(np.abs(pos[:, 1] - cy) <= hy)
    x0, y0, x1, y1 = spec.interior.bounds
    assert np.all((pos[:, 0] - r > x0) & (pos[:, 0] + r < x1))
    assert np.all((pos[:, 1] - r > y0) & (pos[:, 1] + r < y1))
    gaps = np.hypot(*(pos[:, None] - pos[None, :]).transpose(2, 0, 1))
    assert np.all(gaps[np.triu_indices(n, 1)] >= 2 * r + 0.002 - 1e-12)
    if len(lay.landmarks):
        to_lm = np.hypot(*(pos[:, None] - lay.landmarks[None, :]).transpose(2, 0, 1))
        assert np.all(to_lm >= r + lay.landmark_radius + 0.001 - 1e-12)
    if lay.obstacles:
        to_ob = shapely.distance(shapely.points(pos)[:, None], np.array(lay.obstacles)[None, :])
        assert np.all(to_ob >= r + 0.001 - 1e-12)
    assert lay.robot_headings.shape == (n,)
    assert np.all((lay.robot_headings >= -math.pi) & (lay.robot_headings < math.pi))


@pytest.mark.parametrize("seed", range(10))
def test_forty_robots_start_apart_inside_the_start_square_and_the_interior(seed):
    lay = layout(n_robots=40, n_boxes=20, seed=seed)
    assert_robots_placed_validly(lay, 40)


def test_robots_keep_clear_of_obstacles_and_landmarks_in_the_start_area(tmp_path):
    spec = load_arena(
        write(
            tmp_path,
            """
[landmarks]
layout = "explicit"
positions = [[0.3, 0.3], [1.5, 1.5]]
[[obstacles]]
vertices = [[-0.5, -0.5], [-0.1, -0.5], [-0.3, 0.0]]
[start]
half_size = [1.0, 1.0]
""",
        )
    )
    for seed in range(5):
        assert_robots_placed_validly(
            build_layout(spec, n_robots=30, n_boxes=5, rng=np.random.default_rng(seed)), 30
        )


def test_robots_next_to_walls_stay_inside_the_interior(tmp_path):
    spec = load_arena(write(tmp_path, "[start]\ncentre = [-1.5, -1.5]\nhalf_size = [0.35, 0.35]"))
    assert_robots_placed_validly(build_layout(spec, n_robots=8, rng=np.random.default_rng(0)), 8)


@settings(max_examples=30, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(1, 40),
    boxes=st.integers(0, 20),
    name=st.sampled_from(["side", "cardinal", "corners", "random"]),
)
def test_any_seed_gives_a_valid_layout(seed, n, boxes, name):
    lay = layout(name, seed=seed, n_robots=n, n_boxes=boxes)
    assert_robots_placed_validly(lay, n)
    assert lay.n_boxes == boxes


def test_robot_headings_cover_minus_pi_to_pi():
    h = layout(n_robots=40, seed=2).robot_headings
    assert h.min() < -2.5 and h.max() > 2.5


def test_same_seed_gives_an_identical_layout():
    a = layout("random", seed=7, n_robots=30, n_boxes=10)
    b = layout("random", seed=7, n_robots=30, n_boxes=10)
    np.testing.assert_array_equal(a.landmarks, b.landmarks)
    np.testing.assert_array_equal(a.robot_positions, b.robot_positions)
    np.testing.assert_array_equal(a.robot_headings, b.robot_headings)
    assert len(a.obstacles) == len(b.obstacles)
    assert all(map(shapely.equals_exact, a.obstacles, b.obstacles))
    assert a.free_space.equals(b.free_space)


def test_another_seed_gives_a_different_layout():
    a = layout("random", seed=7, n_robots=30, n_boxes=10)
    b = layout("random", seed=8, n_robots=30, n_boxes=10)
    assert not np.array_equal(a.landmarks, b.landmarks)
    assert not np.array_equal(a.robot_positions, b.robot_positions)
    assert not all(map(shapely.equals_exact, a.obstacles, b.obstacles))


def test_layout_carries_the_arena_geometry():
    spec = load_arena("side")
    lay = build_layout(spec, n_robots=4, rng=np.random.default_rng(0))
    assert lay.spec is spec
    assert lay.walls == spec.walls
    assert lay.bounds == (-2.0, 2.0, -2.0, 2.0)
    assert lay.base is spec.base and lay.base_centre == (-0.13, 0.08)
    assert lay.lights == spec.lights
    assert lay.landmark_radius == 0.085037
    np.testing.assert_array_equal(lay.landmarks, np.array(spec.landmark_positions))


def test_the_spatial_grid_only_speeds_placement_up(monkeypatch):
    import swarm_abm.arena.placement as arena_module

    with_grid = layout("random", seed=11, n_robots=40, n_boxes=20)
    monkeypatch.setattr(arena_module, "_MAX_CELLS", 0)  # force the all-pairs fallback
    without = layout("random", seed=11, n_robots=40, n_boxes=20)
    np.testing.assert_array_equal(with_grid.robot_positions, without.robot_positions)
    assert all(map(shapely.equals_exact, with_grid.obstacles, without.obstacles))


def test_specs_and_layouts_pickle_for_parallel_sweeps():
    lay = layout("random", n_boxes=5, seed=1)
    back = pickle.loads(pickle.dumps(lay))
    np.testing.assert_array_equal(back.robot_positions, lay.robot_positions)
    assert back.spec == lay.spec
    assert back.free_space.equals(lay.free_space)


def test_dense_boxes_never_overlap_each_other():
    lay = layout(n_robots=10, n_boxes=100, seed=3)
    boxes = np.array(lay.obstacles)
    first, second = shapely.STRtree(boxes).query(boxes, predicate="intersects")
    assert np.all(first == second)


def test_free_space_is_the_interior_minus_obstacles_and_landmark_discs():
    lay = layout(n_boxes=10, seed=4)
    blocked = sum(o.area for o in lay.obstacles) + 4 * math.pi * 0.085**2
    assert lay.free_space.area == pytest.approx(3.7**2 - blocked, rel=1e-3)
    for o in lay.obstacles:
        assert lay.free_space.intersection(o).area < 1e-9
    for p in lay.landmarks:
        assert not lay.free_space.contains(Point(p))
    assert lay.free_space.contains(Point(0.0, 0.0))


# ------------------------------------------------------- impossible and bad calls


def test_too_many_robots_fails_cleanly_saying_how_many_were_placed():
    spec = load_arena("side")
    with pytest.raises(SwarmConfigError) as info:
        build_layout(spec, n_robots=200, rng=np.random.default_rng(0))
    message = str(info.value)
    assert "side.toml" in message and info.value.key == "robots"
    assert "of 200 robots" in message and "placed only" in message
    assert "enlarge [start] half_size or use fewer robots" in message


def test_absurd_robot_and_box_counts_fail_cleanly():
    spec = load_arena("side")
    with pytest.raises(SwarmConfigError, match="of 1000000000000 robots"):
        build_layout(spec, n_robots=10**12, rng=np.random.default_rng(0))
    with pytest.raises(SwarmConfigError, match="of 1000000000000 boxes"):
        build_layout(spec, n_robots=1, n_boxes=10**12, rng=np.random.default_rng(0))


def test_too_many_boxes_fails_cleanly_saying_how_many_were_placed():
    spec = load_arena("side")
    with pytest.raises(SwarmConfigError) as info:
        build_layout(spec, n_robots=10, n_boxes=1000, rng=np.random.default_rng(0))
    message = str(info.value)
    assert info.value.key == "boxes" and "of 1000 boxes" in message
    assert "use fewer boxes or a larger arena" in message


def test_boxes_larger_than_the_room_fail_cleanly(tmp_path):
    spec = load_arena(write(tmp_path, "[boxes]\nsize = [5.0, 5.0]\ncount = 1"))
    with pytest.raises(SwarmConfigError, match="placed only 0 of 1 boxes"):
        build_layout(spec, n_robots=1, rng=np.random.default_rng(0))


def test_impossible_random_landmarks_fail_cleanly(tmp_path):
    spec = load_arena(write(tmp_path, '[landmarks]\nlayout = "random"\ncount = 40'))
    with pytest.raises(SwarmConfigError) as info:
        build_layout(spec, n_robots=1, rng=np.random.default_rng(0))
    assert info.value.key == "landmarks.count" and "40" in str(info.value)


@pytest.mark.parametrize(
    ("kwargs", "key", "value"),
    [
        ({"n_robots": 0}, "robots", "0"),
        ({"n_robots": 2.0}, "robots", "2.0"),
        ({"n_robots": 5, "n_boxes": -1}, "boxes", "-1"),
        ({"n_robots": 5, "robot_radius": 0.0}, "robot_radius", "0.0"),
        ({"n_robots": 5, "max_tries": 0}, "max_tries", "0"),
    ],
)
def test_bad_build_arguments_raise_swarm_config_error(kwargs, key, value):
    with pytest.raises(SwarmConfigError) as info:
        build_layout(load_arena("side"), rng=np.random.default_rng(0), **kwargs)
    assert info.value.key == key
    assert f"side.toml: {key}: " in str(info.value) and f"(got {value})" in str(info.value)


def test_numpy_integer_counts_are_accepted():
    lay = build_layout(
        load_arena("side"), n_robots=np.int64(5), n_boxes=np.int32(2), rng=np.random.default_rng(0)
    )
    assert lay.robot_positions.shape == (5, 2) and lay.n_boxes == 2
