"""Fault injection: SIGINT, SIGTERM and SIGKILL at random points of `sim2d run` and `sim2d batch`.

After each, the same command again: nothing lost, nothing run twice, no torn
line read as a row, and the final results equal to an uninterrupted run's
apart from wall time. The points are drawn from a seeded generator, so a
failure reproduces.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from sim2d.cli import main
from sim2d.experiments.batch import run_batch
from sim2d.output.results import read_trajectory
from tests.conftest import FAULTY

pytestmark = pytest.mark.slow  # batches on Dask, signals and kills of processes

SIM2D = str(Path(sys.executable).with_name("sim2d"))
WORLD = "consensus_random_66"
SET = ["run.duration=100"]  # 200 periods: long enough to be stopped part of the way
SEEDS = 30


def rows_in(log: Path) -> list[str]:
    return log.read_text().splitlines() if log.exists() else []


def table(path: Path) -> list[dict]:
    rows = pq.read_table(path / "results.parquet").to_pylist()
    for r in rows:  # how long a run took, and how many runs shared that time, are not results
        r.pop("wall_time"), r.pop("chunk_runs")
    return rows


def interrupt(command: list[str], log: Path, after_rows: int, sig: int, group: bool) -> int:
    """Start `command` in its own process group, send `sig` once `after_rows` rows are logged."""
    proc = subprocess.Popen(command, start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and len(rows_in(log)) < after_rows and proc.poll() is None:
        time.sleep(0.05)
    if proc.poll() is None:
        (os.killpg if group else os.kill)(proc.pid, sig)
    err = proc.communicate(timeout=120)[1]
    if sig in (signal.SIGINT, signal.SIGTERM):  # one line, no Dask traceback
        assert len(err.strip().splitlines()) <= 1, err
    return proc.returncode


def test_a_batch_survives_every_signal_at_random_points(tmp_path):
    reference = tmp_path / "reference"
    run_batch(WORLD, list(range(SEEDS)), None, reference, SET, workers=2)
    out = tmp_path / "batch"
    log = out / "rows.jsonl"
    command = [SIM2D, "batch", WORLD, "--seeds", f"0:{SEEDS}", "--out", str(out), "--workers", "2",
               "--quiet", *(a for s in SET for a in ("--set", s))]
    rng = np.random.default_rng(11)
    done = 0
    for sig, group in ((signal.SIGINT, True), (signal.SIGTERM, False), (signal.SIGKILL, True)):
        done += int(rng.integers(2, 6))
        interrupt(command, log, done, sig, group)
        assert done <= len(rows_in(log)) < SEEDS, (sig, len(rows_in(log)))  # stopped part of the way
        with log.open("a") as fh:  # and a kill in the middle of writing a row
            fh.write('{"key": "torn')
    assert subprocess.run(command, capture_output=True).returncode == 0
    keys = [json.loads(line)["key"] for line in rows_in(log)]
    assert len(keys) == len(set(keys)) == SEEDS  # none lost, none run twice, no torn line as a row
    assert table(out) == table(reference)


def test_a_killed_run_leaves_the_last_whole_run_folder_and_reruns_to_the_same(tmp_path):
    out = tmp_path / "run"
    command = [SIM2D, "run", "sweep_line", "--set", "robots.model=diff_drive", "--quiet", "--no-plot",
               "--out", str(out)]
    assert subprocess.run(command, capture_output=True).returncode == 0
    reference = read_trajectory(out).arrays()
    proc = subprocess.Popen(command, start_new_session=True)
    time.sleep(float(np.random.default_rng(3).uniform(1.5, 3.0)))
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert json.loads((out / "summary.json").read_text())["status"] == "ok"  # the previous run, whole
    assert subprocess.run(command, capture_output=True).returncode == 0
    again = read_trajectory(out).arrays()
    assert again.keys() == reference.keys()
    assert all(again[k].tobytes() == reference[k].tobytes() for k in again)


def test_a_task_whose_measures_fail_keeps_the_run_and_says_so(tmp_path):
    out = tmp_path / "run"
    code = main(["run", "blanket_lloyd", "--plugin", str(FAULTY), "--out", str(out), "--quiet",
                 "--set", "task.kind=faulty:BlanketMeasureFails", "--set", "run.duration=5"])
    summary = json.loads((out / "summary.json").read_text())
    assert code == 1 and summary["status"] == "error" and "the task's metrics failed: RuntimeError: no measure today" \
        in summary["error"]
    assert np.load(out / "trajectory.npz")["position"].shape == (6, 12, 2)


def test_a_signal_while_the_cluster_starts_is_one_line_and_is_obeyed(tmp_path):
    """Ctrl-C (to the group, as a terminal sends it) or SIGTERM (to the batch) as soon as the folder is
    taken, while Dask's workers start: the batch stops (it used to run to the end on Ctrl-C, and print
    28-47 lines of traceback on SIGTERM), in one line, and leaves no worker behind."""
    for sig, group in ((signal.SIGINT, True), (signal.SIGTERM, False)):
        out = tmp_path / f"b{sig}"
        proc = subprocess.Popen([SIM2D, "batch", WORLD, "--seeds", "0:8", "--set", "run.duration=100",
                                 "--out", str(out), "--quiet", "--workers", "2"], start_new_session=True,
                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        deadline = time.monotonic() + 60
        while not (out / "batch.json").exists() and time.monotonic() < deadline:
            time.sleep(0.01)
        (os.killpg if group else os.kill)(proc.pid, sig)
        err = proc.communicate(timeout=120)[1]
        assert proc.returncode == 130, err
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("sim2d: batch "), err
        assert not (out / "rows.jsonl").exists() or len(rows_in(out / "rows.jsonl")) < 8
        time.sleep(1.0)
        left = subprocess.run(["pgrep", "-s", str(proc.pid)], capture_output=True, text=True).stdout.split()
        assert not left, f"processes of the batch's session still running: {left}"
