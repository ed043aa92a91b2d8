"""Noise as ARGoS has it: each device's distribution on its readings, its own stream, its input."""

import numpy as np
import pytest
from scipy import stats

from swarm_abm import physics
from swarm_abm.cli import main
from swarm_abm.errors import SwarmConfigError
from swarm_abm.experiment import experiment_from_dict, load_experiment
from swarm_abm.model import SwarmModel
from swarm_abm.noise import _BIAS, NONE, Noise, kernel_noise, parse_noise, uniform
from swarm_abm.parameters import run_config
from swarm_abm.sensors import NEIGHBOUR_SIGNAL

ALL = ("proximity.noise_level=0.1,light.noise_level=0.1,ground.noise_level=0.1,"
       "range_and_bearing.noise_std_dev=0.05,range_and_bearing.packet_drop_prob=0.2,"
       "differential_steering.factor_stddev=0.1,"
       "differential_steering.bias_stddev=0.005")  # fmt: skip


def placed(noise, positions, headings=None, states=None, boxes=0, rng=7):
    """A model of len(positions) robots put where a test needs them."""
    m = SwarmModel(robots=len(positions), cluster_size=1, boxes=boxes, ticks=10, rng=rng,
                   noise=noise)  # fmt: skip
    m.place(np.asarray(positions, float), headings, states)
    return m


def at_tick(m, tick):
    """The model's sensors as they read during tick ``tick`` (the noise draws of that tick)."""
    m.sensors.noise[1][0] = tick
    m.sensors.begin_tick()
    return m.sensors


# ------------------------------------------------------------------ the streams


def test_uniform_draws_are_uniform_and_a_pure_function_of_key_tick_and_index():
    u = np.array([uniform(np.uint64(12345), t, a) for t in range(200) for a in range(24)])
    assert stats.kstest(u, "uniform").pvalue > 1e-3
    assert uniform(np.uint64(12345), 3, 4) == uniform(np.uint64(12345), 3, 4)
    assert uniform(np.uint64(12345), 3, 4) != uniform(np.uint64(12346), 3, 4)


def test_no_noise_spelled_any_way_is_no_noise_and_keeps_the_run_key():
    for text in (None, NONE, "proximity.noise_level=0,differential_steering.factor_avg=1"):
        assert run_config(noise=text).noise is None
        assert parse_noise(text).label() == NONE
    assert run_config(noise="light.noise_level=0.10").noise == "light.noise_level=0.1"


def test_a_wheels_own_attribute_overrides_the_one_of_both_wheels():
    n = parse_noise("differential_steering.factor_avg=2,differential_steering.factor_avg_left=3")
    from swarm_abm.noise import wheel_values

    assert wheel_values(n)[:2] == (3.0, 2.0)
    # a wheel's own no-noise value over the other attribute is kept in the label
    n = parse_noise("differential_steering.factor_avg=2,differential_steering.factor_avg_left=1")
    assert wheel_values(parse_noise(n.label()))[:2] == (1.0, 2.0)


def test_a_label_reads_back_as_the_same_values():
    n = parse_noise("proximity.noise_level=0.1234567,light.noise_level=0.05")
    assert parse_noise(n.label()) == n and "light.noise_level=0.05" in n.label()


# ------------------------------------------------------------------ the distributions


def test_proximity_noise_is_uniform_in_plus_minus_level_on_every_reading_even_out_of_range():
    level = 0.1
    # one robot facing a wall at a few centimetres (readings in range) and one far from all
    positions = [[-1.92, 0.0], [0.6, -0.6]]
    clean = placed(None, positions, [np.pi, 0.0], boxes=0)
    noisy = placed(f"proximity.noise_level={level}", positions, [np.pi, 0.0], boxes=0)
    exact = clean.sensors.proximity(np.arange(2))
    inside = (exact[0] > level) & (exact[0] < 1 - level)
    assert inside.any() and not exact[1].any()
    offsets, far = [], []
    for t in range(300):
        read = at_tick(noisy, t).proximity(np.arange(2))
        offsets.append(read[0, inside] - exact[0, inside])
        far.append(read[1])
    offsets, far = np.concatenate(offsets), np.concatenate(far)
    # where the reading is inside [level, 1 - level]: uniform in [-level, level] (KS test)
    assert stats.kstest(offsets, stats.uniform(-level, 2 * level).cdf).pvalue > 1e-3
    # nothing in range: 0 + U(-level, level) clamped to [0, 1]: half at 0, the rest U(0, level)
    zero = np.mean(far == 0.0)
    assert abs(zero - 0.5) < 4 * np.sqrt(0.25 / far.size)
    assert stats.kstest(far[far > 0], stats.uniform(0, level).cdf).pvalue > 1e-3


def test_light_and_ground_noise_are_uniform_and_clamped_to_zero_one():
    # one robot near the light (over the base), one far from it on the white floor
    m = placed("light.noise_level=0.1,ground.noise_level=0.3", [[0.15, 0.0], [0.0, 1.0]])
    clean = placed(None, [[0.15, 0.0], [0.0, 1.0]])
    exact_light = clean.sensors.light(np.arange(2))
    exact_ground = clean.sensors.ground(np.arange(2))
    light = np.stack([at_tick(m, t).light(np.arange(2)) for t in range(200)])
    ground = np.stack([at_tick(m, t).ground(np.arange(2)) for t in range(200)])
    assert light.min() >= 0.0 and light.max() <= 1.0 and ground.min() >= 0 and ground.max() <= 1
    mid = (exact_light > 0.1) & (exact_light < 0.9)
    assert mid.any()
    offsets = (light - exact_light)[:, mid].ravel()
    assert stats.kstest(offsets, stats.uniform(-0.1, 0.2).cdf).pvalue > 1e-3
    white = exact_ground == 1.0  # white floor: 1 - U(0, 0.3) below 1, half at 1
    assert white.any()
    below = (ground[:, white] < 1.0).ravel()
    assert abs(below.mean() - 0.5) < 4 * np.sqrt(0.25 / below.size)


def test_packet_drop_rate_is_within_its_binomial_interval():
    p = 0.3
    # a ring of waiting robots, all within range of each other: each hears the others
    k = 8
    angle = np.linspace(0, 2 * np.pi, k, endpoint=False)
    positions = np.c_[0.4 * np.cos(angle), 0.4 * np.sin(angle)]
    m = placed(f"range_and_bearing.packet_drop_prob={p}", positions, states=["waiting"] * k)
    clean = placed(None, positions, states=["waiting"] * k)
    sent = clean.sensors.rab_count(np.arange(k), NEIGHBOUR_SIGNAL)
    assert (sent == k - 1).all()
    ticks = 400
    heard = sum(at_tick(m, t).rab_count(np.arange(k), NEIGHBOUR_SIGNAL).sum() for t in range(ticks))
    n = ticks * k * (k - 1)
    lo, hi = stats.binom.interval(0.999, n, 1 - p)
    assert lo <= heard <= hi
    # one packet per emitter per tick: a message dropped on one channel is dropped on all
    links = at_tick(m, 5).rab(np.arange(k), NEIGHBOUR_SIGNAL)
    assert (links.count() == at_tick(m, 5).rab_count(np.arange(k), NEIGHBOUR_SIGNAL)).all()


def test_rab_noise_adds_argos_random_vector_to_each_message():
    std = 0.05
    positions = [[0.0, 0.0], [0.5, 0.0]]
    m = placed(f"range_and_bearing.noise_std_dev={std}", positions, states=["waiting"] * 2)
    ranges, angles = [], []
    for t in range(3000):
        links = at_tick(m, t).rab(np.array([0]), NEIGHBOUR_SIGNAL)
        ranges.append(links.range[0])
        angles.append(links.world_angle[0])
    r, a = np.array(ranges), np.array(angles)
    # the random vector v has E[v] = 0 and E|v|^2 = std^2: E|d + v|^2 = |d|^2 + std^2
    se = np.std(r**2) / np.sqrt(r.size)
    assert abs(np.mean(r**2) - (0.25 + std**2)) < 4 * se
    assert abs(np.mean(a)) < 4 * np.std(a) / np.sqrt(a.size) and np.std(a) > 0
    # |v| is |Gaussian|: the range moves by at most a few std devs and spreads around 0.5
    assert np.all(np.abs(r - 0.5) < 6 * std) and 0.3 * std < np.std(r) < std


def test_wheel_factor_has_its_mean_and_spread_and_the_bias_is_drawn_once():
    n, avg, std = 4000, 0.9, 0.1
    noise = parse_noise(f"differential_steering.factor_avg={avg},"
                        f"differential_steering.factor_stddev={std},"
                        "differential_steering.bias_avg=0.001,"
                        "differential_steering.bias_stddev_right=0.002")  # fmt: skip
    wheels = kernel_noise(noise, 11, n, n, 3.0)
    bias = wheels[1][_BIAS:].reshape(n, 2)
    assert np.all(bias[:, 0] == 0.001)
    assert abs(bias[:, 1].mean() - 0.001) < 4 * 0.002 / np.sqrt(n)
    assert abs(bias[:, 1].std() - 0.002) < 0.0002
    force = np.tile([0.1, 0.0], (n, 1))  # straight ahead at 0.1 m/s: both wheels 0.1
    separation = 0.14
    factors = []
    for tick in range(3):
        wheels[1][0] = tick
        v, omega = np.empty(n), np.empty(n)
        physics.drive(force, np.arange(n), v, omega, separation, 0.3, wheels)
        left = v - 0.5 * separation * omega
        right = v + 0.5 * separation * omega
        factors.append(np.c_[left / (0.1 + bias[:, 0]), right / (0.1 + bias[:, 1])])
    f = np.array(factors)
    assert abs(f.mean() - avg) < 4 * std / np.sqrt(f.size)
    assert abs(f.std() - std) < 0.05 * std
    assert not np.array_equal(f[0], f[1])  # drawn at every command
    # a robot told to stand still stands still (ARGoS adds no noise then)
    v, omega = np.ones(n), np.ones(n)
    physics.drive(np.zeros((n, 2)), np.arange(n), v, omega, separation, 0.3, wheels)
    assert not v.any() and not omega.any()


# ------------------------------------------------------------------ independence


def test_light_noise_leaves_the_controllers_and_the_other_devices_draws_unchanged():
    base = "proximity.noise_level=0.1,range_and_bearing.packet_drop_prob=0.3"
    runs = {}
    for extra in ("", ",light.noise_level=0.2"):
        m = SwarmModel(robots=20, cluster_size=2, boxes=10, ticks=10, rng=4, noise=base + extra)
        m.place(m.positions.copy(), states=["returning"] * 10 + ["waiting"] * 10)
        idx = np.arange(20)
        sensors = at_tick(m, 0)
        runs[extra] = dict(prox=sensors.proximity(idx), light=sensors.light(idx),
                           rab=sensors.rab_count(idx, NEIGHBOUR_SIGNAL))  # fmt: skip
        m.step()  # the controller draws from the model's generator
        runs[extra]["rng"] = m.rng.bit_generator.state
    a, b = runs[""], runs[",light.noise_level=0.2"]
    assert np.array_equal(a["prox"], b["prox"]) and np.array_equal(a["rab"], b["rab"])
    assert a["rng"] == b["rng"]
    assert not np.array_equal(a["light"], b["light"])


def test_a_noisy_run_is_reproducible_and_differs_from_the_noiseless_one():
    runs = [SwarmModel(robots=20, ticks=400, rng=2, noise=n) for n in (ALL, ALL, None)]
    for m in runs:
        m.run()
    assert np.array_equal(runs[0].positions, runs[1].positions)
    assert not np.array_equal(runs[0].positions, runs[2].positions)
    assert runs[0].noise.label() == parse_noise(ALL).label()


# ------------------------------------------------------------------ where it is set


def test_a_controller_files_noise_tables_are_the_runs_unless_noise_is_given(tmp_path):
    from swarm_abm.composition import load_composition

    path = tmp_path / "noisy.toml"
    study = load_composition(None)
    text = "\n".join(
        [f"[states.{s}]\nbehaviours = [" + ", ".join(f'{{ name = "{b.name}" }}'
         for b in schema.behaviours) + "]" for s, schema in study.schemas.items()]
    )  # fmt: skip
    path.write_text(text + "\n[sensors.proximity]\nnoise_level = 0.05\n"
                    "[actuators.differential_steering]\nfactor_stddev_left = 0.1\n")  # fmt: skip
    assert load_composition(path).noise == Noise.of(
        {("proximity", "noise_level"): 0.05, ("differential_steering", "factor_stddev_left"): 0.1}
    )
    assert run_config(controller=str(path)).noise == (
        "proximity.noise_level=0.05,differential_steering.factor_stddev_left=0.1"
    )
    assert run_config(controller=str(path), noise="light.noise_level=0.1").noise == (
        "light.noise_level=0.1"
    )
    assert run_config(controller=str(path), noise="none").noise == NONE  # turned off
    assert SwarmModel(controller=path, noise="none", robots=2, cluster_size=1).noise == Noise()


def test_an_experiment_varies_noise_as_a_grid_axis_and_the_shipped_one_runs_one_kind_at_a_time():
    e = experiment_from_dict(
        {"seeds": 2, "grid": {"noise": ["none", "proximity.noise_level=0.05"]}}
    )
    assert [j.config.noise for j in e.jobs()] == [None, None, "proximity.noise_level=0.05",
                                                 "proximity.noise_level=0.05"]  # fmt: skip
    shipped = load_experiment("noise")
    labels = shipped.values["noise"]
    assert labels[0] == NONE and all(label.count("=") == 1 for label in labels[1:])
    assert len(shipped.jobs()) <= 20 * len(labels)


@pytest.mark.parametrize(
    ("grid", "words"),
    [
        (["proximity.noise_level=-1"], ["grid.noise", "proximity.noise_level", ">= 0"]),
        (["range_and_bearing.packet_drop_prob=2"], ["packet_drop_prob", "from 0 to 1"]),
        (["proxmity.noise_level=0.1"], ["proxmity", "did you mean 'proximity'"]),
        (["light.level=0.1"], ["level", "noise_level"]),
    ],
)
def test_bad_noise_in_an_experiment_file_is_one_line_exit_2(tmp_path, capsys, grid, words):
    path = tmp_path / "bad.toml"
    path.write_text(f"name = 'bad'\nseeds = 1\n[grid]\nnoise = {grid!r}\n".replace("'", '"'))
    assert main(["sweep", "--experiment", str(path), "--store", str(tmp_path / "s")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("swarm-abm: error:"), err
    for word in words:
        assert word in err[0]


def test_bad_noise_given_to_the_model_is_one_clear_error():
    with pytest.raises(SwarmConfigError, match="packet_drop_prob"):
        SwarmModel(robots=2, noise="range_and_bearing.packet_drop_prob=-0.1")


def test_the_report_draws_goodness_against_each_kind_of_noise(tmp_path):
    import pandas as pd

    from swarm_abm.report import make_report

    rows = [dict(arena="side", robots=4, cluster_size=1, boxes=0, ticks=100, noise=noise,
                 seed=s, t1=10 * s + k, t2=100, error=None)
            for k, noise in enumerate(["none", "proximity.noise_level=0.1",
                                       "range_and_bearing.packet_drop_prob=0.3"])
            for s in range(1, 4)]  # fmt: skip
    report = make_report(pd.DataFrame(rows), tmp_path, by="noise")
    assert (tmp_path / "goodness_noise.png").stat().st_size > 1000
    assert set(report.table["noise"]) == {"none", "proximity.noise_level=0.1",
                                          "range_and_bearing.packet_drop_prob=0.3"}  # fmt: skip


def test_active_settings_come_in_declaration_order_whatever_order_they_were_given_in():
    given = Noise(((("light", "noise_level"), 0.1), (("proximity", "noise_level"), 0.05)))
    assert given.active().label() == "proximity.noise_level=0.05,light.noise_level=0.1"
    assert given.active() == parse_noise("light.noise_level=0.1,proximity.noise_level=0.05")
