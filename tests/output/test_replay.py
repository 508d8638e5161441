"""The interactive HTML replay: self-contained, faithful to the recorded run, and working in a browser.

The browser checks run Debian's chromium headless (`.ci/run` installs it):
the page loads with no script error, the first frame draws robot 0 at the
pixel its recorded position maps to, and moving the slider changes the frame.
"""

from __future__ import annotations

import base64
import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from sim2d import load_world, simulate
from sim2d.cli import main
from sim2d.output import replay
from sim2d.output.replay import BYTES_PER_ROBOT_PERIOD, COLOURS, LEVELS, write_replay

CHROMIUM = shutil.which("chromium")


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    world = load_world("sweep_failure", ["run.duration=600"])
    traj = simulate(world).trajectory
    path = tmp_path_factory.mktemp("replay") / "run.html"
    size = write_replay(world, traj, path)
    return world, traj, path, size


def embedded(path) -> dict:
    text = path.read_text()
    return json.loads(re.search(r'<script id="run" type="application/json">(.*?)</script>', text, re.S)[1])


def decode(b64: str, dtype: str) -> np.ndarray:
    return np.frombuffer(base64.b64decode(b64), dtype=dtype)


def test_the_page_is_self_contained(sweep):
    text = sweep[2].read_text()
    assert "http://" not in text and "https://" not in text
    assert not re.search(r"<(script|link|img)[^>]*\b(src|href)=", text)


def test_the_page_holds_the_recorded_run(sweep):
    _, traj, path, size = sweep
    data = embedded(path)
    n, rows = traj.position.shape[1], len(traj.t)
    xy = decode(data["position"], "<u2").reshape(rows, n, 2) * data["step"] + np.array(data["lo"])
    assert np.abs(xy - traj.position).max() <= data["step"] / 2 + 1e-12
    heading = decode(data["heading"], "<u2").reshape(rows, n) / LEVELS * 2 * np.pi
    assert np.abs(np.angle(np.exp(1j * (heading - traj.heading)))).max() < 1e-4
    assert np.array_equal(decode(data["links"], "<u2").reshape(-1, 2), traj.links)
    assert np.array_equal(decode(data["link_offsets"], "<u4"), traj.link_offsets)
    assert np.array_equal(decode(data["period"], "<u4"), traj.period)
    state = decode(data["state"], "u1").reshape(rows, n)
    assert np.array_equal(state == 1, traj.alive) and (state[traj.t >= 500] == 2).any()  # a robot fails
    error = decode(data["metrics"]["formation_error"], "<f4")
    alive = traj.alive[-1]
    final = np.linalg.norm(traj.position[-1][alive] - traj.target[-1][alive], axis=1).max()
    assert error[-1] == pytest.approx(final)
    packed = (rows * n * (BYTES_PER_ROBOT_PERIOD + 4)  # with targets
              + len(traj.links) * 2 * 2 + (rows + 1) * 4 + rows * 4 * (len(data["metrics"]) + 1))  # and periods
    page = sum(len((Path(replay.__file__).with_name(f)).read_bytes()) for f in ("replay.html", "player.js"))
    assert size < 4 / 3 * packed + page + 2_000  # base64, the player, and the JSON around them


def test_sim2d_render_writes_a_replay(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "barrier_landmarks", "--out", str(out), "--quiet", "--no-plot", "--set",
                 "run.duration=50", "--render", str(tmp_path / "a.html")]) == 0
    assert main(["render", str(out), "--out", str(tmp_path / "b.html"), "--quiet"]) == 0
    said = capsys.readouterr().out
    assert "replay of 51 periods x 6 robots" in said and "bytes per robot-period" in said
    assert (tmp_path / "a.html").read_text() == (tmp_path / "b.html").read_text()
    assert main(["render", str(out), str(out), "--out", str(tmp_path / "c.html")]) == 2


def chromium(*args: str) -> str:
    if CHROMIUM is None:
        if os.environ.get("CI"):
            pytest.fail("chromium is missing: .ci/run installs Debian's chromium for this test")
        pytest.skip("no chromium here (apt-get install chromium); CI runs this test")
    run = subprocess.run([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                          "--window-size=900,700", *args], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr[-2000:]
    return run.stdout


def body(url: str) -> dict[str, str]:
    tag = re.search(r"<body([^>]*)>", chromium("--dump-dom", url))[1]
    return dict(re.findall(r'data-([\w-]+)="([^"]*)"', tag))


def screenshot(url: str, path) -> np.ndarray:
    chromium(f"--screenshot={path}", url)
    return np.asarray(Image.open(path).convert("RGB")).astype(int)


@pytest.mark.slow
def test_the_page_plays_in_a_browser(sweep, tmp_path):
    world, traj, path, _ = sweep
    url = f"file://{path}#size=800x500&follow=1"
    first = body(url)
    assert first.get("ready") == "yes" and "error" not in first, first
    assert first["period"] == "0"
    # robot 0 where its recorded position maps to: the camera centred on the team, a window wide
    data = embedded(path)
    n = traj.position.shape[1]
    xy = decode(data["position"], "<u2").reshape(-1, n, 2)[0] * data["step"] + np.array(data["lo"])
    centre = (xy.min(axis=0) + xy.max(axis=0)) / 2
    left, top = map(int, first["canvas"].split(","))
    scale = min(800, 500) / data["window"]
    px = round(left + 400 + (xy[0, 0] - centre[0]) * scale)
    py = round(top + 250 - (xy[0, 1] - centre[1]) * scale)
    assert first["robot0"] == f"{px},{py}"
    image = screenshot(url, tmp_path / "k0.png")
    blue = np.array([int(COLOURS[0][i:i + 2], 16) for i in (1, 3, 5)])
    r = world.robots.radius * scale  # about 9 pixels
    assert r > 6
    disc = image[py - 2:py + 3, round(px - 0.7 * r):round(px - 0.3 * r)]  # left of the centre, clear of lines
    assert (np.abs(disc - blue).sum(axis=-1) < 60).sum() >= 4, disc
    moved = body(f"{url.replace('#', '#k=300&')}")
    assert moved["period"] == "300" and moved["robot0"] != first["robot0"]
    later = screenshot(url.replace("#", "#k=300&"), tmp_path / "k300.png")
    assert np.abs(later - image).sum() > 0



@pytest.mark.slow
def test_a_replay_of_every_m_th_period_shows_the_periods_recorded(tmp_path):
    world = load_world("sweep_line", ["run.duration=50", "run.record_every=5"])
    path = tmp_path / "run.html"
    write_replay(world, simulate(world).trajectory, path)
    page = body(f"file://{path}#k=3")
    assert page.get("ready") == "yes" and "error" not in page and page["period"] == "15", page
    assert "t = 15.0 s, period 15 of 50" in chromium("--dump-dom", f"file://{path}#k=3")
    assert body(f"file://{path}#k=10")["period"] == "50"


HOSTILE = ["<!--<script>", "</script><script>document.body.dataset.pwned = 1</script>", "-->", "<![CDATA[&amp;"]


@pytest.mark.slow
def test_a_world_s_strings_cannot_break_or_script_the_page(tmp_path):
    world = load_world("barrier_landmarks", ["run.duration=20", f"landmark.0.name={json.dumps(HOSTILE[0])}",
                                             f"landmark.1.name={json.dumps(HOSTILE[1] + HOSTILE[2] + HOSTILE[3])}"])
    path = tmp_path / "hostile.html"
    write_replay(world, simulate(world).trajectory, path)
    text = path.read_text()
    element = re.search(r'<script id="run" type="application/json">(.*?)</script>', text, re.S)[1]
    assert "<" not in element and ">" not in element and "&" not in element
    assert [lm["name"] for lm in embedded(path)["landmarks"]] == [HOSTILE[0], "".join(HOSTILE[1:])]
    page = body(f"file://{path}#size=600x400")  # and it plays: the player ran, nothing else did
    assert page.get("ready") == "yes" and "error" not in page and "pwned" not in page, page
