"""The live page in headless Chromium (Debian's, driven by Playwright): it draws, pauses, steps, and
moves, fails and adds robots; the folder it leaves runs again with `sim2d run` to the same arrays.

`SIM2D_SCREENSHOTS=DIR` keeps the page's screenshot as DIR/live_page.png (docs/img/ holds one).
"""

from __future__ import annotations

import os
import shutil
import time
from pathlib import Path

import numpy as np
import pytest

from sim2d import load_world, read_trajectory
from sim2d.cli import main
from sim2d.live.server import serve

CHROMIUM = shutil.which("chromium")
FLAGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
         "--disable-sync", "--no-first-run"]


@pytest.fixture
def browser():
    if CHROMIUM is None:
        if os.environ.get("CI"):
            pytest.fail("chromium is missing: .ci/run installs Debian's chromium for this test")
        pytest.skip("no chromium here (apt-get install chromium); CI runs this test")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        yield browser
        browser.close()


def until(check, seconds: float = 10.0):
    """Wait for `check()` to be truthy; its value."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        value = check()
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError("timed out waiting")


@pytest.mark.slow
def test_the_live_page_shows_and_steers_the_run(browser, tmp_path):
    world = load_world("sweep_line", ["run.duration=3000"])
    live = serve(world, speed=10, out=tmp_path / "live", block=False)
    try:
        page = browser.new_page(viewport={"width": 1200, "height": 760})
        errors = []
        page.on("pageerror", lambda exc: errors.append(str(exc)))
        page.goto(live.url)
        data = lambda key: page.evaluate(f"document.body.dataset[{key!r}]")  # noqa: E731
        until(lambda: data("period") and int(data("period")) >= 2)
        canvas = page.locator("#view")
        first, k0 = canvas.screenshot(), int(data("period"))
        until(lambda: int(data("period")) >= k0 + 3)
        assert canvas.screenshot() != first  # the canvas changes as periods advance

        page.click("#pause")
        until(lambda: live.run.paused)
        held = int(until(lambda: data("period")))
        time.sleep(0.3)  # a row already on its way
        held = int(data("period"))
        time.sleep(2.0)
        assert int(data("period")) == held == live.run.k  # paused: the counter stops
        page.click("#step")
        until(lambda: int(data("period")) == held + 1)
        time.sleep(0.5)
        assert int(data("period")) == held + 1 == live.run.k  # one period, exactly

        x, y = map(int, data("robot0").split(","))
        page.mouse.move(x, y)
        page.mouse.down()
        page.mouse.move(x + 40, y + 25, steps=5)
        box = page.evaluate("(() => { const b = canvas.getBoundingClientRect(); return [b.left, b.top]; })()")
        drop = page.evaluate(f"player.toWorld({x + 40 - box[0]}, {y + 25 - box[1]})")
        page.mouse.up()
        until(lambda: np.allclose([float(v) for v in data("robot0World").split(",")], drop, atol=1e-4))
        assert np.allclose(live.run.sim.observation.state.position[0], drop, atol=1e-4)

        page.check("#mode-fail")
        k = live.run.k
        x1, y1 = page.evaluate(f"player.toScreen(source.x({k}, 1), source.y({k}, 1))")
        page.mouse.click(box[0] + x1, box[1] + y1)
        until(lambda: not live.run.sim.observation.perception.alive[1])
        until(lambda: page.evaluate(f"source.has({k}) && source.state({k}, 1)") == 2)  # drawn failed

        page.check("#mode-add")
        position = live.run.sim.observation.state.position
        free = [float(position[:, 0].max() + 1.0), float(position[:, 1].mean())]
        x2, y2 = page.evaluate(f"player.toScreen({free[0]}, {free[1]})")
        page.mouse.click(box[0] + x2, box[1] + y2)
        until(lambda: data("robots") == "7")
        assert live.run.sim.observation.perception.alive[6]
        if os.environ.get("SIM2D_SCREENSHOTS"):
            page.check("#labels")
            page.check("#comm")
            time.sleep(0.3)
            page.screenshot(path=str(Path(os.environ["SIM2D_SCREENSHOTS"]) / "live_page.png"))

        page.click("#stop")
        until(lambda: live.run.result is not None)
        assert not errors, errors
    finally:
        live.stop()
        live.wait()
    periods = read_trajectory(tmp_path / "live").periods
    assert periods == live.run.k
    assert main(["run", str(tmp_path / "live"), "--out", str(tmp_path / "again"), "--quiet", "--no-plot"]) == 0
    a, b = read_trajectory(tmp_path / "live").arrays(), read_trajectory(tmp_path / "again").arrays()
    assert a.keys() == b.keys() and all(a[key].tobytes() == b[key].tobytes() for key in a)
