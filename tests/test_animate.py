"""swarm-abm animate: frames, streaming (flat memory), formats and bad input."""

import importlib.util
import subprocess
import sys
import tracemalloc

import pytest
from PIL import Image

from swarm_abm.animate import animate, check_out, frame_ticks, n_frames
from swarm_abm.cli import main
from swarm_abm.drawing import arena_figure, make_model
from swarm_abm.errors import SwarmConfigError


def test_every_kth_tick_and_the_last_become_frames():
    assert len(frame_ticks(3000, 10)) == n_frames(3000, 10) == 300
    assert frame_ticks(25, 10) == [10, 20, 25]
    assert frame_ticks(5, 10) == [5]


def test_the_gif_has_one_frame_per_kth_tick_and_loops(tmp_path, capsys):
    out = tmp_path / "run.gif"
    assert (
        main(
            [
                "animate",
                "--ticks",
                "45",
                "--every",
                "10",
                "--robots",
                "5",
                "--boxes",
                "2",
                "--seed",
                "3",
                "--size",
                "160",
                "--quiet",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    assert "seed=3" in capsys.readouterr().out
    with Image.open(out) as gif:
        assert gif.n_frames == 5  # ticks 10, 20, 30, 40, 45
        assert gif.info["loop"] == 0 and gif.info["duration"] == 50
        first = gif.convert("RGB").tobytes()
        gif.seek(4)
        assert gif.convert("RGB").tobytes() != first  # the robots moved


def test_the_decoded_gif_frames_are_the_pictures(tmp_path):
    import numpy as np

    out = tmp_path / "run.gif"
    assert (
        animate(make_model(robots=6, boxes=3, ticks=30, seed=4), out, every=10, height_px=160) == 3
    )
    twin = make_model(robots=6, boxes=3, ticks=30, seed=4)  # the same run, drawn directly
    painter = arena_figure(twin, height_px=160)[1]
    with Image.open(out) as gif:
        for frame in range(3):
            for _ in range(10):
                twin.step()
            gif.seek(frame)
            got = np.asarray(gif.convert("RGB")).astype(int)
            want = painter.render()[:, :, :3].astype(int)
            assert got.shape == want.shape
            off = np.abs(got - want).max(axis=-1)
            assert off.mean() < 4 and (off > 48).mean() < 0.002, frame


def test_each_frame_shows_the_tick_explored_count_and_goodness():
    model = make_model(robots=4, boxes=0, ticks=30, seed=1, join="always")
    painter = arena_figure(model)[1]
    for _ in range(12):
        model.step()
    painter.update()
    assert painter.caption.get_text() == f"tick   12  explored 0/4  goodness {model.goodness:.3f}"


def _peak_bytes(tmp_path, frames):
    model = make_model(robots=8, boxes=3, ticks=frames, seed=5)
    tracemalloc.start()
    try:
        written = animate(model, tmp_path / f"{frames}.gif", every=1, height_px=160)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert written == frames
    return peak


def test_memory_does_not_grow_with_the_number_of_frames(tmp_path):
    _peak_bytes(tmp_path, 2)  # warm caches (fonts, kernels) first
    short, long = _peak_bytes(tmp_path, 12), _peak_bytes(tmp_path, 48)
    # 36 more frames of 240 x 160 RGB would be >= 4.1 MB if they were kept
    assert long < short + 1_000_000, (short, long)


@pytest.mark.skipif(
    importlib.util.find_spec("imageio_ffmpeg") is None,
    reason="MP4 needs the video extra: pip install -e '.[video]'",
)
def test_mp4_has_one_frame_per_kth_tick(tmp_path):
    import imageio_ffmpeg

    out = tmp_path / "run.mp4"
    model = make_model(robots=4, boxes=0, ticks=24, seed=2)
    assert animate(model, out, every=3, height_px=160) == 8
    frames, _ = imageio_ffmpeg.count_frames_and_secs(str(out))
    assert frames == 8


def test_mp4_without_imageio_ffmpeg_says_how_to_get_it(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)  # import fails
    with pytest.raises(SwarmConfigError) as err:
        check_out(tmp_path / "run.mp4")
    assert "swarm-abm[video]" in str(err.value) and "--out" in str(err.value)


def run_cli(args, capsys):
    """Exit status and stderr of ``swarm-abm ARGS`` (in this process: no interpreter start-up)."""
    try:
        status = main(args)
    except SystemExit as stop:  # argparse's errors
        status = stop.code
    return status, capsys.readouterr().err


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["--arena", "nope", "--out", "x.gif"], "unknown built-in arena"),
        (["--every", "0", "--out", "x.gif"], "--every"),
        (["--every", "ten", "--out", "x.gif"], "--every"),
        (["--out", "run.webm"], ".gif or .mp4"),
        (["--out", "/dev/null/run.gif"], "exists and is not a folder"),
        (["--out", "/proc/run.gif"], "cannot write"),
        (["--robots", "300", "--ticks", "5", "--out", "x.gif"], "robots"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(args, expected, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    status, err = run_cli(["animate", *args], capsys)
    assert status == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("swarm-abm: error:"), err
    assert expected in lines[0]
    assert not (tmp_path / "x.gif").exists()


def test_bad_input_from_the_command_line_has_no_traceback(tmp_path):
    res = subprocess.run(
        [sys.executable, "-m", "swarm_abm.cli", "animate", "--every", "0", "--out", "x.gif"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert res.returncode == 2
    assert res.stderr == (
        "swarm-abm: error: argument --every: must be >= 1, got 0 (see 'swarm-abm animate --help')\n"
    )
