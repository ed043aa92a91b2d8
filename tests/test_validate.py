"""``swarm-abm validate``: the model against a reference simulator's runs."""

import numpy as np
import pandas as pd
import pytest
from scipy.stats import mannwhitneyu, norm

from swarm_abm import validation as val
from swarm_abm.cli import main
from swarm_abm.errors import SwarmConfigError
from swarm_abm.metrics import goodness_rows

HEADER = "robots,cluster_size,obstacles,layout,seed,t1,t2,t3,t4\n"


def reference_file(tmp_path, rows, name="ref.csv"):
    path = tmp_path / name
    path.write_text(HEADER + "".join(",".join(map(str, r)) + "\n" for r in rows))
    return path


def test_validate_runs_every_configuration_of_the_file_and_writes_table_runs_and_figure(
    tmp_path, capsys
):
    ref = reference_file(tmp_path, [
        (4, 1, 0, "side", 1, 100, 200, 300, 300), (4, 1, 0, "side", 2, 150, 300, 300, 300),
        (4, 1, 2, "side", 1, 300, 300, 300, 300), (4, 1, 2, "side", 2, 250, 300, 300, 300),
    ])  # fmt: skip
    out = tmp_path / "out"
    code = main(["validate", "--reference", str(ref), "--ticks", "300", "--seeds", "3",
                 "--jobs", "1", "--out-dir", str(out)])  # fmt: skip
    assert code == 0
    table = pd.read_csv(out / "validation.csv")
    # the model's names, as in model_runs.csv (the reference file's are obstacles, layout)
    assert table[["robots", "cluster_size", "boxes"]].values.tolist() == [[4, 1, 0], [4, 1, 2]]
    assert table["runs_reference"].tolist() == [2, 2] and table["runs_model"].tolist() == [3, 3]
    # goodness = sum(T - t_i) / (T M): (200 + 100) / 1200 and 150 / 1200; 0 and 50 / 1200
    assert table["goodness_reference"].tolist() == pytest.approx([0.1875, 50 / 2400])
    runs = pd.read_csv(out / "model_runs.csv")
    assert len(runs) == 6 and set(runs["boxes"]) == {0, 2}
    assert (np.diff(runs[["t1", "t2", "t3", "t4"]].to_numpy(), axis=1) >= 0).all()  # sorted
    assert (out / "validation.png").stat().st_size > 1000
    text = capsys.readouterr().out
    assert "mean |difference| of mean goodness" in text and "root seed 1" in text
    assert "a model matching the reference exactly (2000 resamples" in text
    assert table["null_times_ok_share"].between(0, 1).all()
    assert (table["null_difference_median"] >= 0).all()


def test_reference_goodness_is_the_mean_of_its_runs(tmp_path):
    ref = val.read_reference(reference_file(tmp_path, [
        (30, 1, 0, "side", 1, 500, 1500, 2000, 2300), (30, 1, 0, "side", 2, 161, 258, 343, 1081),
    ]))  # fmt: skip
    model = ref.frame.assign(cell=0)
    table = val.compare(ref, model, 3000, 0.01, np.random.default_rng(0))
    assert table["goodness_reference"][0] == pytest.approx((0.475 + 0.846) / 2, abs=1e-3)
    assert table["difference"][0] == 0.0 and not table["flagged"][0]


def test_two_clearly_different_samples_are_flagged_with_the_mann_whitney_p_value(tmp_path):
    rows = [(30, 3, 0, "side", s, 3000 - 50 * s, 3000, 3000, 3000) for s in range(1, 11)]
    ref = val.read_reference(reference_file(tmp_path, rows))
    model = ref.frame.assign(cell=0, t1=100 + ref.frame["seed"], t2=200, t3=300, t4=400)
    table = val.compare(ref, model, 3000, 0.01, np.random.default_rng(0))
    g_ref = goodness_rows(ref.frame[["t1", "t2", "t3", "t4"]].to_numpy(float), 3000)
    g_mod = goodness_rows(model[["t1", "t2", "t3", "t4"]].to_numpy(float), 3000)
    assert table["p_value"][0] == pytest.approx(mannwhitneyu(g_mod, g_ref).pvalue)
    assert table["flagged"][0] and not table["times_ok"][0]
    assert table["difference_lo"][0] <= table["difference"][0] <= table["difference_hi"][0]


def test_times_within_twenty_percent_or_two_hundred_ticks_count_as_agreeing(tmp_path):
    ref = val.read_reference(
        reference_file(tmp_path, [(30, 1, 0, "side", 1, 100, 1000, 2000, 3000)])
    )
    close = ref.frame.assign(cell=0, t1=290, t2=1190, t3=2390, t4=3000)
    far = ref.frame.assign(cell=0, t1=310, t2=1000, t3=2000, t4=3000)
    rng = np.random.default_rng(0)
    assert val.compare(ref, close, 3000, 0.01, rng)["times_ok"][0]
    assert not val.compare(ref, far, 3000, 0.01, rng)["times_ok"][0]


def test_the_noise_floor_of_identical_constant_samples_is_zero_with_times_always_agreeing(
    tmp_path,
):
    ref = val.read_reference(reference_file(
        tmp_path, [(30, 1, 0, "side", s, 100, 200, 300, 400) for s in range(1, 6)]
    ))  # fmt: skip
    floor = val.noise_floor(ref, ref.frame.assign(cell=0), 3000, np.random.default_rng(0), 500)
    assert floor.difference_median.tolist() == [0.0] and floor.times_ok_share.tolist() == [1.0]
    assert floor.exceeded(0.0) == 1.0 and floor.exceeded(0.01) == 0.0
    assert floor.times_ok.tolist() == [1] * 500


def test_the_noise_floor_median_difference_is_that_of_two_sample_means_of_the_pool(tmp_path):
    # goodness = (3000 - t1) / 12000 with t2..t4 never explored: a spread of known size
    rng = np.random.default_rng(3)
    t1 = rng.integers(0, 3000, 40)
    ref = val.read_reference(reference_file(
        tmp_path, [(30, 3, 0, "side", s, t, 3000, 3000, 3000) for s, t in enumerate(t1[:10])]
    ))  # fmt: skip
    model = pd.DataFrame({"cell": 0, "t1": t1[10:], "t2": 3000, "t3": 3000, "t4": 3000})
    floor = val.noise_floor(ref, model, 3000, np.random.default_rng(0), 4000)
    g = (3000 - t1) / 12000
    # |mean of 30 - mean of 10| is |normal| with sd sigma * sqrt(1/10 + 1/30); median 0.674 sd
    expected = 0.6745 * g.std() * np.sqrt(1 / 10 + 1 / 30)
    assert floor.difference_median[0] == pytest.approx(expected, rel=0.1)
    again = val.noise_floor(ref, model, 3000, np.random.default_rng(0), 4000)
    assert np.array_equal(again.mean_difference, floor.mean_difference)  # seeded


def test_a_far_off_model_exceeds_every_noise_floor_resample(tmp_path):
    rows = [(30, 1, 0, "side", s, 100 + s, 200, 300, 400) for s in range(1, 11)]
    ref = val.read_reference(reference_file(tmp_path, rows))
    model = ref.frame.assign(cell=0, t1=2000, t2=3000, t3=3000, t4=3000)
    rng = np.random.default_rng(0)
    table = val.compare(ref, model, 3000, 0.01, rng)
    floor = val.noise_floor(ref, model, 3000, rng, 1000)
    assert floor.exceeded(float(table["difference"].abs().mean())) < 0.005
    assert "in 0% of resamples" in val.noise_line(table, floor)


def test_reference_times_are_sorted_per_run(tmp_path):
    ref = val.read_reference(reference_file(tmp_path, [(30, 1, 0, "side", 1, 900, 100, 3000, 50)]))
    assert ref.frame[["t1", "t2", "t3", "t4"]].values.tolist() == [[50, 100, 900, 3000]]


@pytest.mark.parametrize(("name", "runs"), [("study", 20), ("study-unseeded", 10)])
def test_the_shipped_study_references_have_nine_configurations(name, runs):
    ref = val.read_reference(val.shipped(name))
    assert len(ref.configurations()) == 9
    assert all(len(ref.runs(c)) == runs for c in ref.configurations())
    states = val.read_states(val.shipped(name, "states"))
    assert {"frac_exploring", "departures", "joins"} <= set(states.columns)
    assert len(states) == 9 * runs


def test_the_default_study_reference_is_the_seeded_one_and_shares_the_layouts():
    seeded = val.read_reference(val.shipped("study")).frame
    unseeded = val.read_reference(val.shipped("study-unseeded")).frame
    assert val.shipped("study").endswith("argos_side_30robots_seeded.csv")
    # the placement depends on ARGoS's seed only: a seed in both files is one layout
    assert set(unseeded["seed"]) & set(seeded["seed"])


@pytest.mark.parametrize(
    ("content", "words"),
    [
        ("robots,cluster_size,layout,seed,t1\n30,1,side,1,5\n", ["missing columns", "obstacles"]),
        (HEADER + "30,1,0,side,1,10,20,x,40\n", ["row 2", "t3", "'x'", "whole number"]),
        (HEADER + "30,-1,0,side,1,10,20,30,40\n", ["row 2", "cluster_size", ">= 1"]),
        (HEADER, ["no runs"]),
        (
            HEADER.replace("\n", ",proximity.noise_level\n") + "30,1,0,side,1,10,20,30,40,-0.1\n",
            ["row 2", "proximity.noise_level", ">= 0"],
        ),
        (
            HEADER.replace("\n", ",proxmity.noise_level\n") + "30,1,0,side,1,10,20,30,40,0.1\n",
            ["row 2", "proxmity", "did you mean 'proximity'"],
        ),
    ],
)
def test_a_malformed_reference_file_is_one_line_naming_file_row_and_column(
    tmp_path, capsys, content, words
):
    path = tmp_path / "bad.csv"
    path.write_text(content)
    assert main(["validate", "--reference", str(path), "--out-dir", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and str(path) in err and "Traceback" not in err
    for word in words:
        assert word in err


def test_a_missing_reference_file_or_unknown_layout_is_one_clear_line(tmp_path, capsys):
    assert main(["validate", "--reference", str(tmp_path / "nope.csv")]) == 2
    assert "no such file" in capsys.readouterr().err
    ref = reference_file(tmp_path, [(30, 1, 0, "sidee", 1, 10, 20, 30, 40)])
    assert main(["validate", "--reference", str(ref), "--out-dir", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert "sidee" in err and "\n" not in err


def test_read_reference_raises_the_one_error_type(tmp_path):
    with pytest.raises(SwarmConfigError):
        val.read_reference(tmp_path / "nope.csv")


def test_swarm_abm_validate_is_the_function_also_after_its_module_is_imported(tmp_path):
    import subprocess
    import sys

    ref = reference_file(tmp_path, [(3, 1, 0, "side", 1, 10, 20, 30, 30)])
    code = ("import swarm_abm\n"
            "from swarm_abm.validation import validate as defined, read_reference\n"
            "assert swarm_abm.validate is defined and swarm_abm.Validation\n"
            f"found = swarm_abm.validate({str(ref)!r}, ticks=30, processes=1, progress=False)\n"
            "assert found.table['runs_model'].tolist() == [1], found.table\n"
            "assert 'mean |difference|' in found.text()\n")  # fmt: skip
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr


def test_give_up_rates_are_per_exploring_tick_with_wilson_intervals():
    states = pd.DataFrame({"robots": [10, 10], "frac_exploring": [0.5, 0.5],
                           "give_ups": [10, 20]})  # fmt: skip
    model = pd.DataFrame({"robots": [10], "share_exploring": [0.5],
                          "n_exploring_to_returning": [15]})  # fmt: skip
    rates = val.give_up_rates(states, model, ticks=2000)
    r, lo, hi = rates["reference"]
    assert r == pytest.approx(30 / 20_000)
    # Wilson's interval of 30 in 20000
    assert (lo, hi) == pytest.approx((0.0010503, 0.0021415), rel=1e-3)
    assert rates["model"][0] == pytest.approx(15 / 10_000) and rates["within"]
    assert rates["p_value"] == pytest.approx(1.0)
    assert "within the reference's interval" in val.give_up_line(rates)


def test_the_share_line_counts_configurations_whose_every_state_agrees():
    rows = [dict(robots=30, cluster_size=n, boxes=0, quantity=q, reference=r, model=m)
            for n, q, r, m in ((1, "share resting", 0.5, 0.505), (1, "share returning", 0.2, 0.21),
                               (3, "share resting", 0.5, 0.52), (3, "share returning", 0.2, 0.2),
                               (3, "resting -> exploring", 10.0, 20.0))]  # fmt: skip
    line = val.share_line(pd.DataFrame(rows))
    assert "in 1 of 2 configurations" in line
    assert "resting at 30/3/0, 0.520 against 0.500" in line


def _share_runs(frac_returning, share_returning):
    """A states frame and a model frame of one configuration, two states per run."""
    states = pd.DataFrame({"robots": 30, "cluster_size": 3, "obstacles": 0,
                           "frac_returning_base": frac_returning,
                           "frac_exploring": 1.0 - np.asarray(frac_returning)})  # fmt: skip
    model = pd.DataFrame({"cell": 0, "share_returning": share_returning,
                          "share_exploring": 1.0 - np.asarray(share_returning)})  # fmt: skip
    return states, model


def test_the_share_noise_floor_counts_what_resamples_of_the_pooled_runs_agree_on():
    configurations = [(30, 3, 0, "side")]
    rng = np.random.default_rng(0)
    # every run alike: any resample of the pool agrees exactly
    same = _share_runs([0.12] * 20, [0.12] * 30)
    assert np.all(val.share_floor(*same, configurations, rng, resamples=50) == 1)
    # spread runs: the means of 20 and of 30 draws from the pool differ by at most 0.01
    # with probability 2 Phi(0.01 / se) - 1, se = sd(pool) sqrt(1/20 + 1/30)
    ref, mod = np.linspace(0.04, 0.20, 20), np.linspace(0.04, 0.20, 30)
    se = np.concatenate([ref, mod]).std() * np.sqrt(1 / 20 + 1 / 30)
    agree = val.share_floor(*_share_runs(ref, mod), configurations, rng, resamples=4000).mean()
    assert agree == pytest.approx(2 * norm.cdf(0.01 / se) - 1, abs=0.03)
    rows = [dict(robots=30, cluster_size=3, boxes=0, quantity="share returning",
                 reference=0.12, model=0.125)]  # fmt: skip
    line = val.share_line(pd.DataFrame(rows), np.array([1, 0, 0, 1]))
    assert "in 1 of 1 configurations" in line
    assert "exactly: 0 of 1 (median of 4 resamples), all 1 in 50%, 1 or fewer in 100%" in line


def test_the_give_up_noise_floor_is_the_share_of_identical_models_inside_the_interval():
    states = pd.DataFrame({"robots": [30] * 20, "frac_exploring": 0.75, "give_ups": 70})
    model = pd.DataFrame({"robots": [30] * 30, "share_exploring": 0.75,
                          "n_exploring_to_returning": 70})  # fmt: skip
    rates = val.give_up_rates(states, model, ticks=3000, rng=np.random.default_rng(1),
                              resamples=4000)  # fmt: skip
    # with equal rates and 1.5 times the reference's trials, the model's estimate lies
    # within the reference's 95 % interval with probability 2 Phi(1.96 / sqrt(1 + 2/3)) - 1
    assert rates["identical_within"] == pytest.approx(0.870, abs=0.02)
    assert "lands within it in 87% of resamples" in val.give_up_line(rates)
    assert "identical_within" not in val.give_up_rates(states, model, ticks=3000)


def test_light_exposure_classes_returning_samples_with_the_model_s_own_light_sensors(tmp_path):
    # robot 0 homes from (1, 0) with robot 1 between it and the light (0, 0, 0.5 m up):
    # hidden; robot 2 homes from the other side: lit; robot 4 in the corner, farther
    # than 2.5 m from the light: out of range. The others stand along the bottom wall.
    rows = []
    for tick, x0, x2, s0 in ((10, 1.0, -1.0, "returning_base"), (20, 0.95, -0.97, "returning_base"),
                             (30, 0.9, -0.94, "resting")):  # fmt: skip
        for r in range(30):
            x, y, state = -1.5 + 0.1 * r, -1.7, "exploring"
            if r in (0, 1, 2, 4):
                x, y, state = {0: (x0, 0.0, s0), 1: (0.85, 0.0, "exploring"),
                               2: (x2, 0.0, "returning_base"),
                               4: (1.8, 1.8, "returning_base")}[r]  # fmt: skip
            rows.append((30, 3, 0, 1, f"fb{r}", tick, x, y, 0.0, state))
    path = tmp_path / "tracks.csv"
    columns = ["robots", "cluster_size", "obstacles", "seed", "robot", "tick", "x", "y",
               "heading", "state"]  # fmt: skip
    pd.DataFrame(rows, columns=columns).to_csv(path, index=False)
    (row,) = val.light_exposure(path, runs=0).to_dict("records")
    assert row["source"] == "reference" and row["homecomings"] == 1
    # a sample stands for 10 ticks: lit 3, hidden 2, out of range 3 samples
    assert (row["ticks lit"], row["ticks hidden"], row["ticks out of range"]) == (30, 20, 30)
    assert row["hidden share"] == pytest.approx(2 / 8)
    assert row["progress hidden"] == pytest.approx(5.0)  # 0.05 m in 10 ticks, in mm per tick
    assert row["progress lit"] == pytest.approx(3.0)


def test_homing_time_runs_from_the_first_returning_sample_to_the_first_resting_one():
    def sample(robot, tick, x, state):
        return dict(robots=30, cluster_size=1, obstacles=0, seed=1, robot=robot, tick=tick, x=x,
                    y=0.0, state=state)  # fmt: skip

    rows = [
        sample("fb0", 10, 1.2, "exploring"),
        sample("fb0", 20, 1.2, "returning_base"),
        sample("fb0", 30, 0.9, "returning_base"),
        sample("fb0", 60, 0.5, "resting"),
        sample("fb1", 10, 2.2, "returning"),
        sample("fb1", 20, 2.1, "resting"),
        sample("fb2", 10, 1.1, "returning"),
    ]  # fb2: still homing at the end, left out
    times = val.homing_times(pd.DataFrame(rows), (0.0, 0.0))
    assert times["mean"].tolist() == [40.0, 10.0] and times["count"].tolist() == [1, 1]
    assert [b.left for b in times["bin"]] == [1.0, 2.0]
    split = val.homing_times(pd.DataFrame(rows), (0.0, 0.0), by_origin=True)
    assert split["origin"].tolist() == ["exploring", "unknown"]  # fb1 starts returning


def test_mean_return_bout_counts_the_ticks_from_entering_returning_to_the_homecoming(scene):
    model = scene([(1.0, -1.0, 0.0, "returning")], controller=None, horizon=3000)
    model.place(model.positions.copy(), states=["returning"])
    ticks = 0
    while model.state[0] == model.machine.code["returning"]:
        model.step()
        ticks += 1
    assert val.mean_return_bout(model) == ticks - 1  # placed with t = 0: entered at tick 0
    assert np.isnan(val.mean_return_bout(scene([(1.0, -1.0, 0.0, "returning")])))


def test_homing_compares_bouts_and_times_with_the_shipped_tracks():
    bouts, times = val.homing(runs=1, ticks=400)
    assert len(bouts) == 9 and {"reference", "model", "relative"} <= set(bouts.columns)
    assert set(times["cluster_size"]) <= {1, 3} and "mean_model" in times.columns


def test_a_reference_whose_rows_carry_noise_settings_is_run_with_the_same_noise(tmp_path):
    header = HEADER.replace("\n", ",proximity.noise_level,range_and_bearing.packet_drop_prob\n")
    path = tmp_path / "noisy.csv"
    path.write_text(header + "4,1,0,side,1,100,200,300,300,0.05,\n"
                    "4,1,0,side,2,150,300,300,300,0.05,\n"
                    "4,1,0,side,3,150,300,300,300,,0.1\n"
                    "4,1,0,side,4,150,300,300,300,,\n")  # fmt: skip
    ref = val.read_reference(path)
    assert [c[-1] for c in ref.configurations()] == [
        "proximity.noise_level=0.05",
        "range_and_bearing.packet_drop_prob=0.1",
        "none",
    ]
    jobs = val.make_jobs(ref, None, 1, val.RunConfig(ticks=300), layouts="model")
    noise = ["proximity.noise_level=0.05"] * 2 + ["range_and_bearing.packet_drop_prob=0.1", None]
    assert [j.config.noise for j in jobs] == noise  # None: no noise, the study's run
    model = jobs[0].config.build(jobs[0].seed)
    assert model.noise.label() == "proximity.noise_level=0.05"
    out = tmp_path / "out"
    assert main(["validate", "--reference", str(path), "--ticks", "300", "--jobs", "1",
                 "--out-dir", str(out)]) == 0  # fmt: skip
    table = pd.read_csv(out / "validation.csv")
    assert table["noise"].tolist() == [
        "proximity.noise_level=0.05",
        "range_and_bearing.packet_drop_prob=0.1",
        "none",
    ]
    runs = pd.read_csv(out / "model_runs.csv")
    assert sorted(runs["noise"]) == sorted(
        ["proximity.noise_level=0.05"] * 2 + ["range_and_bearing.packet_drop_prob=0.1", "none"]
    )


def test_an_arena_given_to_validate_replaces_the_reference_s_layout(tmp_path):
    path = tmp_path / "ref.csv"
    path.write_text(HEADER + "4,1,0,side,1,100,200,300,300\n4,1,0,side,2,150,300,300,300\n")
    ref = val.read_reference(path)
    jobs = val.make_jobs(ref, 1, 1, val.RunConfig(ticks=300), arena="corners")
    assert [j.config.arena for j in jobs] == ["corners"]
    assert [j.config.arena for j in val.make_jobs(ref, 1, 1, val.RunConfig())] == ["side"]


def test_returning_contacts_classes_what_a_homing_robot_touches_and_how_fast_it_goes(tmp_path):
    # robot 0 homes along y = 0.5 touching robot 1, an explorer 1 mm away beside it; robot 2
    # homes alone from the other side; robot 3 homes against the bottom wall (centre
    # 1 mm off touching). The others stand along the top wall, far from all three.
    gap = 2 * 0.085037 + 0.001
    rows = []
    for tick, x0, x2, s0 in ((10, 1.0, -1.0, "returning_base"), (20, 0.96, -0.97, "returning_base"),
                             (30, 0.92, -0.94, "resting")):  # fmt: skip
        for r in range(30):
            x, y, state = -1.5 + 0.1 * r, 1.7, "exploring"
            if r in (0, 1, 2, 3):
                x, y, state = {0: (x0, 0.5, s0), 1: (x0, 0.5 + gap, "exploring"),
                               2: (x2, 0.0, "returning_base"),
                               3: (0.0, -1.85 + 0.085037 + 0.001, "returning_base")}[r]  # fmt: skip
            rows.append((30, 3, 0, 1, f"fb{r}", tick, x, y, 0.0, state))
    path = tmp_path / "tracks.csv"
    columns = ["robots", "cluster_size", "obstacles", "seed", "robot", "tick", "x", "y",
               "heading", "state"]  # fmt: skip
    pd.DataFrame(rows, columns=columns).to_csv(path, index=False)
    table = val.returning_contacts(path, runs=0).set_index(["touching", "light"])
    assert set(table["source"]) == {"reference"}
    assert table.loc[("robot:exploring", "lit"), "samples"] == 2
    assert table.loc[("free", "lit"), "samples"] == 3
    assert table.loc[("wall", "lit"), "samples"] == 3
    # robot 0 moves 0.04 m in 10 ticks: 4 mm per tick, its last step ending at rest
    assert table.loc[("robot:exploring", "lit"), "speed"] == pytest.approx(4.0)
    assert table.loc[("wall", "lit"), "still"] == 1.0  # robot 3 stands against the wall
    assert table["share"].sum() == pytest.approx(1.0)
    assert table.loc[("free", "lit"), "ticks per homecoming"] == 30.0  # one homecoming
