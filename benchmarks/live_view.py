"""The live page under load: drawn frames per second at 1,000 robots, and what a viewer costs a run.

Scenario: 1,000 `ideal_unicycle` robots running Vicsek consensus in a 30 m
square (R_c = 1.5 m, links drawn, trails on), served by `sim2d.live` at full
speed (`speed = 0`) to Debian's headless Chromium (Playwright, 1280 x 800).
(1) Frames the page draws per second over 5 s (each drawn row is counted
by the page: `document.body.dataset.drawn`). (2) Wall time of a 400-period
run at full speed with the page attached against the same run with no
viewer (the rows are made either way), median of 3 interleaved rounds.
Targets (issue 30): >= 30 frames/s; a viewer costs <= 10 % more wall time.
Run: python -m benchmarks.live_view
"""

from __future__ import annotations

import shutil
import statistics
import time

from benchmarks.common import report
from sim2d.live.server import serve
from sim2d.world.loading import validate_world

ROBOTS = 1000
FLAGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
         "--disable-sync", "--no-first-run"]


def world(periods: int):
    doc = {
        "run": {"duration": periods * 0.5, "control_period": 0.5},
        "robots": {"count": ROBOTS, "model": "ideal_unicycle", "radius": 0.1, "comm_range": 1.5,
                   "speed": 0.5, "deploy": {"region": [[0, 0], [30, 0], [30, 30], [0, 30]]}},
        "controller": {"name": "consensus", "rule": "vicsek"},
    }
    return validate_world(doc, "bench-live")


def timed_run(browser, periods: int) -> float:
    """Seconds from resume to the end of a `periods`-period run (with a page when `browser`)."""
    live = serve(world(periods), speed=0, block=False)
    live.run.command("pause").wait(10)
    page = None
    if browser is not None:
        page = browser.new_page(viewport={"width": 1280, "height": 800})
        page.goto(live.url)
        page.wait_for_function("document.body.dataset.period !== undefined", timeout=30_000)
    started = time.perf_counter()
    live.run.command("resume")
    while live.run.result is None:
        time.sleep(0.005)
    seconds = time.perf_counter() - started
    if page is not None:
        page.close()
    live.stop()
    live.wait()
    return seconds


def drawn_rate(browser, seconds: float = 5.0) -> float:
    """Rows the page draws per second while a long run goes at full speed."""
    live = serve(world(100_000), speed=0, block=False)
    page = browser.new_page(viewport={"width": 1280, "height": 800})
    page.goto(live.url)
    page.wait_for_function("Number(document.body.dataset.drawn) > 5", timeout=30_000)
    first = int(page.evaluate("document.body.dataset.drawn"))
    time.sleep(seconds)
    drawn = int(page.evaluate("document.body.dataset.drawn")) - first
    page.close()
    live.stop()
    live.wait()
    return drawn / seconds


def main() -> None:
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=shutil.which("chromium"), args=FLAGS)
        fps = drawn_rate(browser)
        alone, watched = [], []
        timed_run(None, 50)  # warm-up
        for _ in range(3):
            alone.append(timed_run(None, 400))
            watched.append(timed_run(browser, 400))
        browser.close()
    a, w = statistics.median(alone), statistics.median(watched)
    report("live_view", f"{ROBOTS} ideal robots, Vicsek consensus, served at full speed to headless "
           "Chromium; drawn frames/s over 5 s, and a 400-period run's wall time with and without the page "
           "(median of 3 interleaved rounds)",
           ["drawn frames/s", "run alone (s)", "run watched (s)", "watched / alone"],
           [[fps, a, w, w / a]])
    print(f"drawn {fps:.1f} frames/s (target >= 30); a viewer costs {100 * (w / a - 1):.1f} % "
          "(target <= 10 %)")


if __name__ == "__main__":
    main()
