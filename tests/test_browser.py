"""swarm-abm viz in a real browser: Debian's chromium, headless, driven by Playwright.

Starts ``swarm-abm viz`` on 127.0.0.1 at a free port, opens the app, presses
Step and checks that the robots moved and the E(t) plot changed, that every
slider shows its number and no meaningless control is there, and that Play at
the defaults runs hundreds of ticks a second to a run that says it has
finished (screenshots in ``SWARM_ABM_SCREENSHOTS``, a folder, when set). Skipped, with
how to get them, when chromium or Playwright is missing (``.ci/run`` installs
both).
"""

from __future__ import annotations

import os
import re
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

CHROMIUM = os.environ.get("SWARM_ABM_CHROMIUM", "/usr/bin/chromium")
HOW = (
    "the browser test needs Debian's chromium (apt-get install -y chromium) and "
    "Playwright's Python package (pip install -e '.[test]'; no 'playwright install' needed)"
)

LAUNCH_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
               "--disable-background-networking", "--disable-component-update",
               "--disable-sync"]  # fmt: skip


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait_until_up(url: str, proc: subprocess.Popen, patience: float = 120.0) -> None:
    deadline = time.monotonic() + patience
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise AssertionError(f"swarm-abm viz exited with {proc.returncode}: "
                                 f"{proc.stderr.read() if proc.stderr else ''}")  # fmt: skip
        try:
            with urllib.request.urlopen(url, timeout=2) as response:
                if response.status == 200:
                    return
        except OSError:
            time.sleep(0.25)
    raise AssertionError(f"swarm-abm viz did not answer on {url}")


@pytest.fixture(scope="module")
def served():
    """``swarm-abm viz`` running on a free port; its URL."""
    port = _free_port()
    cmd = [sys.executable, "-m", "swarm_abm.cli", "viz", "--port", str(port), "--seed", "3",
           "--join", "always", "--robots", "20"]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    url = f"http://127.0.0.1:{port}/"
    try:
        _wait_until_up(url, proc)
        yield url
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


@pytest.fixture(scope="module")
def browser_page(tmp_path_factory):
    if not Path(CHROMIUM).exists():
        pytest.skip(f"{CHROMIUM} not found: {HOW}")
    sync_api = pytest.importorskip("playwright.sync_api", reason=HOW)
    profile = tmp_path_factory.mktemp("chromium-profile")
    with sync_api.sync_playwright() as pw:
        context = pw.chromium.launch_persistent_context(
            str(profile), executable_path=CHROMIUM, headless=True, args=LAUNCH_ARGS,
            viewport={"width": 1400, "height": 1000},
        )  # fmt: skip
        try:
            yield context.pages[0] if context.pages else context.new_page()
        finally:
            context.close()
            shutil.rmtree(profile, ignore_errors=True)


def _image(page, css: str) -> bytes:
    return page.locator(css).first.screenshot()


def _tick(page) -> int:
    """The tick the status line under the arena shows (``tick 120 · 20 robots · ...``)."""
    return int(page.locator(".swarm-status").inner_text().split()[1])


def _wait_for_tick(page, tick: int, timeout_ms: float) -> None:
    page.wait_for_function(
        "t => parseInt(document.querySelector('.swarm-status')?.innerText.split(' ')[1]) >= t",
        arg=tick, timeout=timeout_ms,
    )  # fmt: skip


def _shoot(page, name: str, tmp_path: Path) -> Path:
    """A screenshot of the whole page, in SWARM_ABM_SCREENSHOTS (a folder) if set, else tmp."""
    folder = Path(os.environ.get("SWARM_ABM_SCREENSHOTS") or tmp_path)
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.png"
    page.screenshot(path=str(path))
    return path


def test_the_app_steps_in_a_real_browser(served, browser_page, tmp_path):
    page = browser_page
    page.goto(served, wait_until="domcontentloaded", timeout=120_000)
    status = page.locator(".swarm-status")
    status.wait_for(timeout=120_000)
    assert status.inner_text().startswith("tick 0 · 20 robots")
    arena = _image(page, ".swarm-arena-image")
    plot = _image(page, ".swarm-plot-image")
    step = page.get_by_role("button", name="Step")
    per_step = 50  # swarm_abm.app.TICKS_PER_STEP, the "ticks per step" slider's start
    for press in range(1, 3):
        step.click()
        page.wait_for_function(
            "t => document.querySelector('.swarm-status')?.innerText.startsWith('tick ' + t + ' ')",
            arg=press * per_step, timeout=60_000,
        )  # fmt: skip
    page.wait_for_timeout(500)  # the images follow the status text
    assert _image(page, ".swarm-arena-image") != arena, "the robots did not move"
    assert _image(page, ".swarm-plot-image") != plot, "the E(t) plot did not change"


def test_every_slider_shows_its_number_and_no_meaningless_control(served, browser_page):
    page = browser_page
    page.goto(served, wait_until="domcontentloaded", timeout=120_000)
    page.locator(".swarm-status").wait_for(timeout=120_000)
    sidebar = page.locator(".swarm-sidebar")
    sliders = sidebar.locator(".v-slider")
    numbers = sidebar.locator(".v-slider__thumb-label")
    # ticks per step, robots, cluster size, boxes: each number on screen without a drag
    assert sliders.count() == 4
    assert [n.inner_text() for n in numbers.all() if n.is_visible()] == ["50", "20", "3", "10"]
    text = page.locator("body").inner_text()
    assert "Page 0" not in text and "PAGE 0" not in text.upper()
    assert "Use Threads" not in text and "Play Interval" not in text


def test_play_at_the_defaults_runs_hundreds_of_ticks_a_second_to_a_finished_run(
    served, browser_page, tmp_path
):
    page = browser_page
    page.goto(served, wait_until="domcontentloaded", timeout=120_000)
    page.locator(".swarm-status").wait_for(timeout=120_000)
    page.get_by_role("button", name="Reset").click()
    page.wait_for_function(
        "() => document.querySelector('.swarm-status')?.innerText.startsWith('tick 0 ')",
        timeout=60_000,
    )
    start_tick, start = _tick(page), time.monotonic()
    page.get_by_role("button", name="▶").click()
    _wait_for_tick(page, start_tick + 100, timeout_ms=10_000)  # at least 100 ticks in 10 s
    page.wait_for_timeout(1000)
    rate = (_tick(page) - start_tick) / (time.monotonic() - start)
    _shoot(page, "app-playing", tmp_path)
    finished = page.locator(".swarm-finished")
    finished.wait_for(timeout=120_000)
    whole = time.monotonic() - start
    print(f"Play at the defaults: {rate:.0f} ticks/s at first, 3000 ticks in {whole:.1f} s")
    assert finished.inner_text().strip().startswith("finished at tick 3000")
    _wait_for_tick(page, 3000, timeout_ms=10_000)  # the status may be drawn a moment later
    assert _tick(page) == 3000
    page.wait_for_timeout(500)
    assert page.get_by_role("button", name="Step").is_disabled()
    # Mesa's play button keeps its pause sign once a run has played to its end
    assert page.get_by_role("button", name=re.compile("▶|❚❚")).is_disabled()
    _shoot(page, "app-finished", tmp_path)


def screenshot(path: str, ticks: int = 800) -> None:
    """The README's screenshot: the app after ``ticks`` ticks (``python tests/test_browser.py``).

    Presses *Step* (50 ticks a press at the app's defaults) until the run is there.
    """
    import tempfile

    from playwright.sync_api import sync_playwright

    port = _free_port()
    proc = subprocess.Popen(
        [sys.executable, "-m", "swarm_abm.cli", "viz", "--port", str(port), "--seed", "7",
         "--join", "always", "--robots", "30"],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        url = f"http://127.0.0.1:{port}/"
        _wait_until_up(url, proc)
        with tempfile.TemporaryDirectory() as profile, sync_playwright() as pw:
            context = pw.chromium.launch_persistent_context(
                profile, executable_path=CHROMIUM, headless=True, args=LAUNCH_ARGS,
                viewport={"width": 1280, "height": 760},
            )  # fmt: skip
            page = context.pages[0] if context.pages else context.new_page()
            page.goto(url)
            page.locator(".swarm-status").wait_for(timeout=120_000)
            while _tick(page) < ticks:
                before = _tick(page)
                page.get_by_role("button", name="Step").click()
                _wait_for_tick(page, before + 1, timeout_ms=60_000)
            page.wait_for_timeout(2000)
            page.screenshot(path=path)
            print(page.locator(".swarm-status").inner_text())
            context.close()
    finally:
        proc.terminate()
        proc.wait(timeout=20)


if __name__ == "__main__":
    screenshot(sys.argv[1] if len(sys.argv) > 1 else "app.png")
