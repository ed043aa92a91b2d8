"""The random-walk family: its samplers (swarm_abm.sampling) and behaviours (walks)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from swarm_abm.behaviour import RobotView
from swarm_abm.behaviours.walks import (
    MAX_STEP,
    BrownianWalk,
    CorrelatedWalk,
    LevyCorrelatedWalk,
    LevyWalk,
    StableWalk,
)
from swarm_abm.controller import ControllerParams
from swarm_abm.errors import SwarmConfigError
from swarm_abm.model import TICK_SECONDS
from swarm_abm.robot import forces_to_motion
from swarm_abm.sampling import (
    stable_step_lengths,
    symmetric_stable,
    wrapped_cauchy,
    wrapped_cauchy_cdf,
)

N = 100_000
KS_P = 1e-3
#: Two DKW half-widths at confidence 1 − 0.001: sampling error plus slack for
#: scipy's numerical levy_stable CDF.
DKW = 2.0 * math.sqrt(math.log(2.0 / 0.001) / (2.0 * N))

#: Free interior of the basic arena: |x|, |y| < 1.85 m.
WALL_X = 1.85


def gen(seed: int = 0) -> np.random.Generator:
    return np.random.default_rng(seed)


# -- wrapped Cauchy --------------------------------------------------------------------


@pytest.mark.parametrize("rho", [0.0, 0.3, 0.9])
def test_wrapped_cauchy_draws_follow_the_closed_form_cdf(rho):
    x = wrapped_cauchy(gen(1), rho, N)
    assert stats.kstest(x, lambda t: wrapped_cauchy_cdf(t, rho)).pvalue > KS_P


def test_wrapped_cauchy_with_rho_zero_is_uniform_on_the_circle():
    x = wrapped_cauchy(gen(2), 0.0, N)
    assert stats.kstest(x, stats.uniform(loc=-np.pi, scale=2 * np.pi).cdf).pvalue > KS_P
    t = np.linspace(-np.pi, np.pi, 41)
    np.testing.assert_allclose(wrapped_cauchy_cdf(t, 0.0), (t + np.pi) / (2 * np.pi), atol=1e-12)


@pytest.mark.parametrize("rho", [0.0, 0.5, 0.999])
def test_wrapped_cauchy_draws_lie_in_minus_pi_to_pi(rho):
    x = wrapped_cauchy(gen(3), rho, N)
    assert x.shape == (N,)
    assert np.all(x >= -np.pi) and np.all(x < np.pi)


@pytest.mark.parametrize("rho", [0.0, 0.3, 0.9])
def test_wrapped_cauchy_cdf_agrees_with_scipy_wrapcauchy_shifted_to_minus_pi(rho):
    theta = np.linspace(-np.pi + 1e-9, np.pi - 1e-9, 201)
    # scipy lives on [0, 2π): mass on [-π, θ] is F(θ + 2π) − F(π) for θ < 0, ½ + F(θ) else.
    shifted = np.where(theta < 0, theta + 2 * np.pi, theta)
    c = max(rho, 1e-12)  # scipy wants 0 < c < 1
    ref = stats.wrapcauchy.cdf(shifted, c) + np.where(theta < 0, -0.5, 0.5)
    np.testing.assert_allclose(wrapped_cauchy_cdf(theta, rho), ref, atol=1e-9)


def test_wrapped_cauchy_cdf_runs_from_zero_to_one_and_is_monotone():
    theta = np.linspace(-4.0, 4.0, 1001)
    cdf = wrapped_cauchy_cdf(theta, 0.7)
    assert np.all(np.diff(cdf) >= 0)
    assert wrapped_cauchy_cdf(-np.pi, 0.7) == 0.0 and wrapped_cauchy_cdf(np.pi, 0.7) == 1.0
    assert wrapped_cauchy_cdf(0.0, 0.7) == pytest.approx(0.5)


# -- symmetric stable ------------------------------------------------------------------


def test_symmetric_stable_at_alpha_two_is_normal_with_sd_root_two_times_scale():
    scale = 0.3
    x = symmetric_stable(gen(4), 2.0, N, scale=scale)
    assert stats.kstest(x, stats.norm(scale=math.sqrt(2.0) * scale).cdf).pvalue > KS_P


def test_symmetric_stable_at_alpha_one_is_cauchy():
    x = symmetric_stable(gen(5), 1.0, N, scale=2.0)
    assert stats.kstest(x, stats.cauchy(scale=2.0).cdf).pvalue > KS_P


@pytest.mark.parametrize("alpha", [0.5, 1.5])
def test_symmetric_stable_matches_scipy_levy_stable_within_dkw_bound(alpha):
    x = symmetric_stable(gen(6), alpha, N)
    points = np.quantile(x, np.linspace(0.02, 0.98, 30))
    empirical = np.searchsorted(np.sort(x), points, side="right") / N
    exact = stats.levy_stable.cdf(points, alpha, 0.0)
    assert np.max(np.abs(empirical - exact)) < DKW


def test_stable_step_lengths_are_absolute_stable_draws_times_scale():
    a = stable_step_lengths(gen(7), 1.5, 1000, scale=0.25)
    b = np.abs(symmetric_stable(gen(7), 1.5, 1000)) * 0.25
    np.testing.assert_array_equal(a, b)
    brownian = stable_step_lengths(gen(8), 2.0, N, scale=0.25)
    assert np.all(brownian >= 0)
    assert stats.kstest(brownian, stats.halfnorm(scale=math.sqrt(2.0) * 0.25).cdf).pvalue > KS_P


def test_samplers_take_shapes():
    assert wrapped_cauchy(gen(), 0.5, (3, 4)).shape == (3, 4)
    assert symmetric_stable(gen(), 1.2, (2, 5)).shape == (2, 5)
    assert stable_step_lengths(gen(), 1.0, 0, 1.0).shape == (0,)


@pytest.mark.parametrize(
    ("call", "word"),
    [
        (lambda r: wrapped_cauchy(r, 1.0, 3), "rho"),
        (lambda r: wrapped_cauchy(r, -0.1, 3), "rho"),
        (lambda r: wrapped_cauchy(r, float("nan"), 3), "rho"),
        (lambda r: wrapped_cauchy_cdf(0.0, 1.5), "rho"),
        (lambda r: symmetric_stable(r, 0.0, 3), "alpha"),
        (lambda r: symmetric_stable(r, 2.1, 3), "alpha"),
        (lambda r: symmetric_stable(r, float("inf"), 3), "alpha"),
        (lambda r: symmetric_stable(r, 1.5, 3, scale=0.0), "scale"),
        (lambda r: stable_step_lengths(r, 1.5, 3, scale=-1.0), "scale"),
    ],
)
def test_samplers_reject_bad_arguments_with_a_message_naming_them(call, word):
    with pytest.raises(ValueError, match=word):
        call(gen())


def test_samplers_refuse_anything_but_a_generator():
    with pytest.raises(TypeError, match="Generator"):
        wrapped_cauchy(np.random, 0.5, 3)
    with pytest.raises(TypeError, match="Generator"):
        symmetric_stable(np.random.RandomState(0), 1.5, 3)


def test_same_seed_gives_identical_draws():
    for draw in (
        lambda r: wrapped_cauchy(r, 0.6, 500),
        lambda r: symmetric_stable(r, 0.7, 500),
        lambda r: stable_step_lengths(r, 1.9, 500, 0.25),
    ):
        np.testing.assert_array_equal(draw(gen(11)), draw(gen(11)))
        assert not np.array_equal(draw(gen(11)), draw(gen(12)))


def test_samplers_leave_the_global_random_state_alone():
    before = np.random.get_state()
    wrapped_cauchy(gen(), 0.3, 1000)
    symmetric_stable(gen(), 1.5, 1000)
    stable_step_lengths(gen(), 0.5, 1000, 1.0)
    after = np.random.get_state()
    assert before[1].tolist() == after[1].tolist() and before[2:] == after[2:]


def test_tiny_alpha_never_gives_nan():
    x = symmetric_stable(gen(13), 0.05, N)
    assert not np.any(np.isnan(x))


# -- the walk behaviours: declarations -------------------------------------------------


@pytest.mark.parametrize(
    ("cls", "name", "alpha", "rho", "exposed"),
    [
        (BrownianWalk, "brownian", 2.0, 0.0, {"step_scale", "speed"}),
        (LevyWalk, "levy", 1.5, 0.0, {"alpha", "step_scale", "speed"}),
        (CorrelatedWalk, "correlated", 2.0, 0.5, {"rho", "step_scale", "speed"}),
        (LevyCorrelatedWalk, "levy_correlated", 1.5, 0.5, {"alpha", "rho", "step_scale", "speed"}),
    ],
)
def test_walks_declare_name_kind_parameters_and_defaults(cls, name, alpha, rho, exposed):
    walk = cls()
    assert cls.name == name and cls.kind == "walk"
    assert set(cls.params) == exposed
    assert (walk.alpha, walk.rho) == (alpha, rho)
    assert walk.values["step_scale"] == 0.25 and walk.values["speed"] == 0.10
    assert issubclass(cls, StableWalk)


def test_levy_correlated_walk_is_the_general_stable_walk():
    assert LevyCorrelatedWalk is StableWalk
    walk = StableWalk(alpha=0.8, rho=0.9, step_scale=1.0, speed=0.15)
    assert (walk.alpha, walk.rho) == (0.8, 0.9)


@pytest.mark.parametrize("alpha", [2.5, 0.0, -1.0])
def test_alpha_out_of_range_is_a_config_error_naming_alpha_and_its_range(alpha):
    with pytest.raises(SwarmConfigError) as err:
        LevyWalk(alpha=alpha)
    assert "alpha" in str(err.value) and "(0, 2]" in str(err.value)
    assert err.value.key == "alpha"


@pytest.mark.parametrize("rho", [1.0, -0.1])
def test_rho_out_of_range_is_a_config_error_naming_rho_and_its_range(rho):
    with pytest.raises(SwarmConfigError) as err:
        CorrelatedWalk(rho=rho)
    assert "rho" in str(err.value) and "[0, 1)" in str(err.value)


@pytest.mark.parametrize(
    ("cls", "kwargs"),
    [
        (LevyWalk, {"speed": 0.2}),
        (LevyWalk, {"speed": 0.0}),
        (BrownianWalk, {"step_scale": 0.0}),
        (LevyWalk, {"alpha": "fast"}),
    ],
)
def test_out_of_range_common_parameters_are_config_errors(cls, kwargs):
    with pytest.raises(SwarmConfigError, match=next(iter(kwargs))):
        cls(**kwargs)


@pytest.mark.parametrize(
    ("cls", "kwargs"),
    [(LevyWalk, {"bogus": 1.0}), (LevyWalk, {"rho": 0.3}), (BrownianWalk, {"alpha": 1.5}),
     (CorrelatedWalk, {"alpha": 1.0})],
)  # fmt: skip
def test_unknown_or_fixed_parameters_are_config_errors_listing_the_real_ones(cls, kwargs):
    with pytest.raises(SwarmConfigError) as err:
        cls(**kwargs)
    assert next(iter(kwargs)) in str(err.value)
    assert "step_scale" in str(err.value)


# -- the walk behaviours in a model ----------------------------------------------------

NO_RETURN = ControllerParams(p_return=0.0)


def with_walk(scene, robots, walk, seed=0):
    """A scene whose exploring robots walk with ``walk``."""
    model = scene(robots, controller=NO_RETURN, seed=seed)
    schema = model.machine.schemas[model.machine.code["exploring"]]
    schema.behaviours[0] = (walk, 1.0)
    schema.bind(model.n_robots)
    return model


def view_of(model, idx=None):
    """A view of robots ``idx`` (all by default) with the sensors indexed where they stand."""
    model.sensors.begin_tick()
    return RobotView(
        model, np.arange(model.n_robots) if idx is None else np.asarray(idx, dtype=np.int64)
    )


OPEN_SPACE = [(x, y, 0.0, "exploring") for x in (-0.3, 0.3) for y in (-0.3, 0.0, 0.3)]
#: Six robots 0.3 m from the centre, facing outwards: their paths never cross.
RADIAL = [(0.3 * math.cos(a), 0.3 * math.sin(a), a, "exploring")
          for a in np.linspace(-np.pi, np.pi, 6, endpoint=False)]  # fmt: skip


@pytest.mark.parametrize(
    "walk",
    [BrownianWalk(), LevyWalk(), LevyWalk(alpha=0.2), CorrelatedWalk(rho=0.9), StableWalk()],
    ids=repr,
)
def test_walk_forces_have_one_finite_row_per_robot_over_many_ticks(scene, walk):
    model = with_walk(scene, OPEN_SPACE, walk)
    for _ in range(200):
        model.step()
        force = walk.forces(view_of(model, [0, 2, 5]))
        assert force.shape == (3, 2) and np.all(np.isfinite(force))
    assert np.all(np.isfinite(model.positions))
    assert np.all(np.isfinite(walk.remaining)) and np.all(walk.remaining <= MAX_STEP)
    assert walk.forces(view_of(model, [])).shape == (0, 2)


def test_walk_must_be_bound_before_it_gives_forces(scene):
    model = scene([(0.0, 0.0, 0.0, "exploring")])
    with pytest.raises(RuntimeError, match="bind"):
        LevyWalk().forces(view_of(model))


def test_robot_with_fresh_memory_starts_a_new_step(scene):
    walk = LevyWalk()
    model = with_walk(scene, OPEN_SPACE, walk)
    view = view_of(model)
    force = walk.forces(view)
    assert np.all(walk.remaining > 0)
    error = np.remainder(walk.target - view.heading + np.pi, 2 * np.pi) - np.pi
    straight = np.abs(error) <= 0.05
    assert np.all(force[straight, 0] == 0.10) and np.all(force[straight, 1] == 0.0)
    turning = ~straight
    assert turning.any()
    # a turn in place towards the target: no forward speed, rotation of the error's sign
    v, omega = forces_to_motion(force[turning], model.robot)
    np.testing.assert_allclose(v, 0.0, atol=1e-8)
    assert np.all(np.sign(omega) == np.sign(error[turning]))

    old_target = walk.target.copy()
    walk.reset(np.array([1, 4]))
    assert walk.remaining[1] == 0.0 and walk.remaining[4] == 0.0
    walk.forces(view_of(model))
    assert walk.remaining[1] > 0 and walk.remaining[4] > 0
    assert walk.target[1] != old_target[1] and walk.target[4] != old_target[4]
    # robots that were not reset keep their step
    np.testing.assert_array_equal(walk.target[[0, 2, 3, 5]], old_target[[0, 2, 3, 5]])


def test_turn_in_place_closes_a_small_heading_gap_in_one_tick(scene):
    walk = CorrelatedWalk()
    model = with_walk(scene, [(0.0, 0.0, 0.0, "exploring")], walk)
    walk.remaining[0], walk.target[0] = 1.0, 0.12
    force = walk.forces(view_of(model))
    v, omega = forces_to_motion(force, model.robot)
    assert v[0] == pytest.approx(0.0, abs=1e-8)
    assert omega[0] * TICK_SECONDS == pytest.approx(0.12)
    assert walk.remaining[0] == 1.0


def test_aligned_robot_goes_straight_and_uses_up_its_step(scene):
    walk = LevyWalk(speed=0.12)
    model = with_walk(scene, [(0.0, 0.0, 0.4, "exploring")], walk)
    walk.remaining[0], walk.target[0] = 0.5, 0.42
    state = model.rng.bit_generator.state
    force = walk.forces(view_of(model))
    np.testing.assert_allclose(force, [[0.12, 0.0]])
    assert walk.remaining[0] == pytest.approx(0.5 - 0.12 * TICK_SECONDS)
    assert model.rng.bit_generator.state == state  # nothing to draw mid-step


def test_exploring_robot_with_rho_near_one_walks_nearly_straight(scene):
    def straightness(rho):
        model = with_walk(scene, RADIAL, CorrelatedWalk(rho=rho), seed=3)
        start = model.positions.copy()
        for _ in range(100):
            model.step()
        assert all(s == "exploring" for s in np.array(model.machine.names)[model.state])
        return np.hypot(*(model.positions - start).T) / model.distance

    persistent, brownian = straightness(0.99), straightness(0.0)
    # the heavy tail of the wrapped Cauchy still allows a rare large turn
    assert np.median(persistent) > 0.99 and persistent.mean() > 0.9
    assert brownian.mean() < persistent.mean() - 0.2


@pytest.mark.parametrize("seed", range(5))
def test_robot_facing_a_wall_turns_away_and_leaves_it(scene, seed):
    walk = LevyWalk()
    x0 = WALL_X - 0.085 - 0.005  # 5 mm from the wall, facing it
    model = with_walk(scene, [(x0, 0.0, 0.0, "exploring")], walk, seed=seed)
    walk.remaining[0], walk.target[0] = 10.0, 0.0  # mid-step, straight into the wall
    view = view_of(model)
    assert view.near_obstacle[0]
    walk.forces(view)
    assert np.cos(walk.target[0]) < 0.14  # away from the wall, ±90° spread
    assert walk.remaining[0] > 0
    xs, near = [], []
    for _ in range(40):
        model.step()
        xs.append(model.positions[0, 0])
        near.append(view_of(model).near_obstacle[0])
    # it pulls away (its next, random, step may of course lead back)
    assert min(xs) < x0 - 0.01 and not all(near)


def test_robot_near_an_obstacle_heading_away_keeps_its_step(scene):
    walk = LevyWalk()
    x0 = WALL_X - 0.085 - 0.005  # 5 mm from the wall, back to it
    model = with_walk(scene, [(x0, 0.0, np.pi, "exploring")], walk)
    walk.remaining[0], walk.target[0] = 0.5, -np.pi
    view = view_of(model)
    assert view.near_obstacle[0]
    force = walk.forces(view)
    np.testing.assert_allclose(force, [[0.10, 0.0]])
    assert walk.target[0] == -np.pi


def test_same_seed_gives_the_same_walk(scene):
    def trajectory(seed):
        walk = StableWalk(alpha=1.2, rho=0.4)
        model = with_walk(scene, OPEN_SPACE, walk, seed=seed)
        out = []
        for _ in range(60):
            model.step()
            out.append(model.positions.copy())
        return np.array(out)

    np.testing.assert_array_equal(trajectory(5), trajectory(5))
    assert not np.array_equal(trajectory(5), trajectory(6))


def test_walk_draws_only_from_the_views_generator(scene):
    walk = LevyCorrelatedWalk()
    model = with_walk(scene, OPEN_SPACE, walk)
    before = np.random.get_state()
    state = model.rng.bit_generator.state
    walk.forces(view_of(model))  # every robot draws a fresh step
    after = np.random.get_state()
    assert before[1].tolist() == after[1].tolist() and before[2:] == after[2:]
    assert model.rng.bit_generator.state != state
