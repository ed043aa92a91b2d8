"""swarm-abm viz in a real browser: Debian's chromium, headless, driven by Playwright.

Starts ``swarm-abm viz`` on 127.0.0.1 at a free port, opens the app, presses
Step and checks that the robots moved and the E(t) plot changed. Skipped, with
how to get them, when chromium or Playwright is missing (``.ci/run`` installs
both).
"""

from __future__ import annotations

import os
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


def test_the_app_steps_in_a_real_browser(served, browser_page, tmp_path):
    page = browser_page
    page.goto(served, wait_until="domcontentloaded", timeout=120_000)
    status = page.locator(".swarm-status")
    status.wait_for(timeout=120_000)
    assert status.inner_text().startswith("tick 0 · 20 robots")
    arena = _image(page, ".swarm-arena-image")
    plot = _image(page, ".swarm-plot-image")
    step = page.get_by_role("button", name="Step")
    for tick in range(1, 6):
        step.click()
        page.wait_for_function(
            "t => document.querySelector('.swarm-status').innerText.startsWith('tick ' + t + ' ')",
            arg=tick, timeout=60_000,
        )  # fmt: skip
    page.wait_for_timeout(500)  # the images follow the status text
    assert _image(page, ".swarm-arena-image") != arena, "the robots did not move"
    assert _image(page, ".swarm-plot-image") != plot, "the E(t) plot did not change"
    shot = os.environ.get("SWARM_ABM_SCREENSHOT")  # README's screenshot: set to a .png path
    if shot:
        page.screenshot(path=shot)


def screenshot(path: str, ticks: int = 800) -> None:
    """The README's screenshot: the app after ``ticks`` ticks (``python tests/test_browser.py``).

    Steps with Mesa's *Render Interval* slider at its maximum (100 ticks a press).
    """
    import tempfile

    from playwright.sync_api import sync_playwright

    port = _free_port()
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "swarm_abm.cli",
            "viz",
            "--port",
            str(port),
            "--seed",
            "7",
            "--join",
            "always",
            "--robots",
            "30",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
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
            page.locator(".v-slider").nth(1).click()  # Render Interval (steps)
            page.keyboard.press("End")
            for _ in range(ticks // 100):
                page.get_by_role("button", name="Step").click()
                page.wait_for_timeout(1500)
            page.wait_for_timeout(2000)
            page.screenshot(path=path)
            print(page.locator(".swarm-status").inner_text())
            context.close()
    finally:
        proc.terminate()
        proc.wait(timeout=20)


if __name__ == "__main__":
    screenshot(sys.argv[1] if len(sys.argv) > 1 else "app.png")
