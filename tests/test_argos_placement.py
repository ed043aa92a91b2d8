"""ARGoS's random placement, reproduced from its seed (swarm_abm.arena.argos)."""

import numpy as np
import pandas as pd
import pytest
import shapely

from swarm_abm import SwarmModel
from swarm_abm import validation as val
from swarm_abm.arena import load_arena
from swarm_abm.arena.argos import ARGOS_BODY_RADIUS, MersenneTwister, argos_placement
from swarm_abm.errors import LayoutError, SwarmConfigError
from swarm_abm.runner import RunConfig

# Poses at tick 10 of robots still resting (so never moved) in the study's tracked
# ARGoS runs, to the file's 4 decimals: (robot index, x, y, heading).
TRACKED = {
    (1, 0): [(0, -0.3646, 0.632, -2.0288), (1, 0.6616, 0.6289, 1.4695),
             (2, -0.1635, 0.238, -2.6501), (28, -0.308, -0.5759, -2.8992),
             (29, -0.5329, -0.0567, -1.32)],
    (2, 20): [(0, 0.3392, 0.1046, 0.4132), (1, -0.0603, 0.0873, -2.1859),
              (2, 0.6429, -0.5949, -1.5016), (28, 0.1344, 0.6718, 2.5412),
              (29, 0.4507, -0.524, 1.0067)],
}  # fmt: skip


def test_the_mersenne_twister_gives_the_reference_outputs_of_seed_5489():
    mt = MersenneTwister(5489)
    assert [mt.next_u32() for _ in range(3)] == [3499211612, 581869302, 3890346734]
    for _ in range(9996):
        mt.next_u32()
    assert mt.next_u32() == 4123659995  # the 10000th output


@pytest.mark.parametrize(("seed", "boxes"), list(TRACKED))
def test_robots_start_where_argos_placed_them_in_the_tracked_runs(seed, boxes):
    spec = load_arena("side")
    placed, positions, headings = argos_placement(spec, seed=seed, n_robots=30, n_boxes=boxes)
    assert len(placed) == boxes
    for i, x, y, heading in TRACKED[(seed, boxes)]:
        assert positions[i] == pytest.approx((x, y), abs=5.1e-5)
        assert np.angle(np.exp(1j * (headings[i] - heading))) == pytest.approx(0, abs=5.1e-5)


def test_argos_placement_keeps_bodies_apart_and_boxes_inside_and_off_landmarks():
    spec = load_arena("side")
    boxes, positions, _ = argos_placement(spec, seed=7, n_robots=30, n_boxes=20)
    landmarks = shapely.points(np.array(spec.landmark_positions))
    for i, b in enumerate(boxes):
        assert spec.interior.contains(b)
        assert shapely.distance(b, landmarks).min() >= ARGOS_BODY_RADIUS
        assert not any(b.intersects(other) for other in boxes[i + 1 :])
    gaps = np.hypot(*(positions[:, None] - positions[None]).transpose(2, 0, 1))
    assert gaps[np.triu_indices(30, 1)].min() >= 2 * ARGOS_BODY_RADIUS
    robots = shapely.points(positions)
    assert min(shapely.distance(robots, b).min() for b in boxes) >= ARGOS_BODY_RADIUS
    # boxes may stand in the start square, as in the study
    starts = [argos_placement(spec, seed=s, n_robots=30, n_boxes=20)[0] for s in (2, 3, 4)]
    assert any(b.intersects(spec.start_area) for layout in starts for b in layout)


@pytest.mark.parametrize("seed", [1, 5])
def test_the_seeds_argos_could_not_place_fail_with_one_clear_error(seed):
    # the reference skipped seeds 1 and 5 with 20 boxes: ARGoS aborted them
    with pytest.raises(LayoutError, match="ARGoS aborted such runs") as err:
        argos_placement(load_arena("side"), seed=seed, n_robots=30, n_boxes=20)
    assert err.value.value == seed and err.value.key == "argos_seed"


def test_a_model_from_an_argos_seed_has_that_layout_whatever_its_own_seed():
    a = SwarmModel(robots=30, boxes=10, argos_seed=6, rng=1)
    b = SwarmModel(robots=30, boxes=10, argos_seed=6, rng=2)
    drawn = SwarmModel(robots=30, boxes=10, rng=1)
    assert np.array_equal(a.positions, b.positions) and np.array_equal(a.heading, b.heading)
    assert [p.wkt for p in a.layout.obstacles] == [p.wkt for p in b.layout.obstacles]
    assert not np.array_equal(a.positions, drawn.positions)
    _, positions, _ = argos_placement(load_arena("side"), seed=6, n_robots=30, n_boxes=10)
    assert np.array_equal(a.positions, positions)
    assert RunConfig(argos_seed=6).build(1).positions.tolist() == a.positions.tolist()
    assert RunConfig(argos_seed=6).row()["argos_seed"] == 6
    assert "argos_seed" not in RunConfig().row()  # no column for runs without one


def test_an_argos_seed_must_be_a_32_bit_whole_number():
    for bad in (-1, 2**32, 1.5, True):
        with pytest.raises(SwarmConfigError, match="not an ARGoS random_seed"):
            argos_placement(load_arena("side"), seed=bad, n_robots=3, n_boxes=0)


def test_validate_pairs_model_runs_with_the_reference_runs_layouts(tmp_path):
    path = tmp_path / "ref.csv"
    path.write_text("robots,cluster_size,obstacles,layout,seed,t1,t2,t3,t4\n"
                    "30,1,20,side,2,100,263,443,688\n30,1,20,side,3,169,411,439,717\n")  # fmt: skip
    ref = val.read_reference(path)
    jobs = val.make_jobs(ref, 5, 1, RunConfig())
    assert [j.config.argos_seed for j in jobs] == [2, 3, 2, 3, 2]
    assert len({j.seed for j in jobs}) == 5  # the model's own seeds still differ
    assert {
        j.config.argos_seed for j in val.make_jobs(ref, 5, 1, RunConfig(), layouts="model")
    } == {None}
    assert val.place_layouts(ref, jobs) == (jobs, [])
    # a seed the placement cannot place (ARGoS aborted seed 5 with 20 boxes): its model
    # runs draw their own layouts, with one warning line naming file and seed
    path.write_text(path.read_text() + "30,1,20,side,5,3000,3000,3000,3000\n")
    bad = val.read_reference(path)
    placed, problems = val.place_layouts(bad, val.make_jobs(bad, 3, 1, RunConfig()))
    assert [j.config.argos_seed for j in placed] == [2, 3, None]
    assert len(problems) == 1 and "ref.csv: seed 5 (robots 30, boxes 20)" in problems[0]
    with pytest.raises(SwarmConfigError, match="unknown layouts"):
        val.make_jobs(ref, 1, 1, RunConfig(), layouts="argos")


def test_validate_warns_about_an_unplaceable_seed_and_still_compares(tmp_path, capsys):
    from swarm_abm.cli import main

    path = tmp_path / "ref.csv"
    path.write_text("robots,cluster_size,obstacles,layout,seed,t1,t2,t3,t4\n"
                    "30,1,20,side,2,10,20,50,50\n30,1,20,side,5,50,50,50,50\n")  # fmt: skip
    out = tmp_path / "out"
    code = main(["validate", "--reference", str(path), "--ticks", "50", "--jobs", "1",
                 "--out-dir", str(out)])  # fmt: skip
    assert code == 0
    err = capsys.readouterr().err
    assert "warning:" in err and "seed 5 (robots 30, boxes 20)" in err
    runs = pd.read_csv(out / "model_runs.csv")
    assert runs["argos_seed"].tolist()[0] == 2 and runs["argos_seed"].isna().tolist() == [
        False,
        True,
    ]


def test_run_starts_from_an_argos_layout_and_refuses_a_seed_argos_aborted(capsys):
    from swarm_abm.cli import main

    assert main(["run", "--argos-seed", "6", "--boxes", "20", "--ticks", "20", "--seed", "1",
                 "--quiet"]) == 0  # fmt: skip
    assert "layout     ARGoS's placement for its seed 6" in capsys.readouterr().out
    assert main(["run", "--argos-seed", "5", "--boxes", "20", "--ticks", "20", "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "argos_seed" in err[0] and "(got 5)" in err[0]
