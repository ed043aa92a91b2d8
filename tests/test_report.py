"""swarm-abm report: the study's table on a hand-made results file, and its figures."""

import math

import pandas as pd
import pytest

from swarm_abm.cli import main
from swarm_abm.errors import SwarmConfigError
from swarm_abm.report import make_report

T = 100


def hand_made():
    def run(robots, n, boxes, times, walk=None, error=None):
        row = {"arena": "side", "robots": robots, "cluster_size": n, "boxes": boxes, "ticks": T,
               "walk": walk, "error": error}  # fmt: skip
        row.update({f"t{i + 1}": t for i, t in enumerate(times)})
        return row

    return pd.DataFrame(
        [
            run(20, 1, 0, [10, 20, 30, 40]),  # goodness (90+80+70+60)/400 = 0.75
            run(20, 1, 0, [50, 5, T, 15]),  # sorted 5 15 50 T: (95+85+50+0)/400 = 0.575
            run(20, 1, 0, [25, 35, 45, 55]),  # (75+65+55+45)/400 = 0.6
            run(20, 1, 0, [None] * 4, error="RuntimeError: boom"),  # left out
            run(30, 3, 10, [T, T, T, T]),  # never explored: goodness 0
        ]
    )


def test_the_table_has_the_worst_case_times_per_rank_and_their_goodness():
    report = make_report(hand_made())
    table = report.table.set_index(["robots", "cluster_size", "boxes"])
    a = table.loc[(20, 1, 0)]
    # for each rank the latest time over the runs: max of (10 20 30 40), (5 15 50 100), (25 ...)
    assert [a[f"worst_t{i}"] for i in range(1, 5)] == [25, 35, 50, T]
    assert a["worst_goodness"] == pytest.approx((75 + 65 + 50 + 0) / 400)
    assert a["mean_goodness"] == pytest.approx((0.75 + 0.575 + 0.6) / 3)
    assert a["mean_goodness_lo"] <= a["mean_goodness"] <= a["mean_goodness_hi"]
    assert a["runs"] == 3 and report.failed == 1
    b = table.loc[(30, 3, 10)]
    assert b["worst_goodness"] == 0 and b["runs"] == 1 and math.isnan(b["mean_goodness_lo"])
    assert "| 20 | 1 | 0 | 3 | 25 | 35 | 50 | 100 | 0.475 | 0.642 [" in report.markdown
    assert report.markdown.splitlines()[0].startswith("| robots | cluster size | boxes | runs |")


def test_by_walk_adds_the_walk_to_every_row(tmp_path):
    frame = hand_made()
    frame.loc[2, "walk"] = "levy"
    table = make_report(frame, by="walk").table
    assert list(table.columns[:4]) == ["walk", "robots", "cluster_size", "boxes"]
    assert sorted(table["walk"]) == ["default", "default", "levy"]
    with pytest.raises(SwarmConfigError, match="--by: not a column"):
        make_report(frame, by="wlak")


def test_report_prints_markdown_and_writes_csv_and_figures(tmp_path, capsys):
    path = tmp_path / "runs.csv"
    hand_made().to_csv(path, index=False)
    assert main(["report", str(path), "--out-dir", str(tmp_path / "out")]) == 0
    out = capsys.readouterr().out
    assert "| robots | cluster size | boxes |" in out and "0.475" in out
    csv = pd.read_csv(tmp_path / "out" / "results.csv")
    assert list(csv["worst_t3"]) == [50, T]
    for name in ("et", "goodness_bars", "goodness_heatmap"):
        for suffix in (".png", ".svg"):
            assert (tmp_path / "out" / f"{name}{suffix}").stat().st_size > 5_000


def test_report_of_nothing_is_one_clear_error(tmp_path, capsys):
    assert main(["report", str(tmp_path / "missing")]) == 2
    assert "no results there" in capsys.readouterr().err
