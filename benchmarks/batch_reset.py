"""The reset and first periods of a long batch: how much of its recording is resident at once.

Scenario: 512 worlds of `sweep_line` with 10 robots on `diff_drive` at T =
0.1 s (8,000 periods, 6 physics steps a period: the vector env's learning
setting with the world's whole duration as an episode), in a fresh process:
the batch's `reset()` and then 20 periods, each of the two timed, with the
process's resident set (VmRSS) after each, and the bytes the whole recording
takes (`sim2d.world.resources.recording_bytes`, times the worlds). A recording
mapped page by page as written holds a few periods' rows after the reset,
not all of them (sim2d.sim.recorder).
Run: python -m benchmarks.batch_reset
"""

from __future__ import annotations

import json
import subprocess
import sys

from benchmarks.common import report

WORLDS, PERIODS = 512, 20

CODE = f"""
import json, time
from pathlib import Path
from sim2d import Batch, load_world
from sim2d.world.resources import recording_bytes

def resident():
    status = Path("/proc/self/status").read_text()
    return int(next(line.split()[1] for line in status.splitlines() if line.startswith("VmRSS:"))) / 1024

world = load_world("sweep_line", ["robots.count=10", "robots.model=diff_drive", "run.control_period=0.1"])
batch = Batch(world, seeds=range({WORLDS}))
started = time.perf_counter()
batch.reset()
reset, after_reset = time.perf_counter() - started, resident()
started = time.perf_counter()
for _ in range({PERIODS}):
    batch.step()
print(json.dumps([world.run.periods, reset, after_reset, time.perf_counter() - started, resident(),
                  {WORLDS} * recording_bytes(world) / 2**20]))
"""


def main() -> None:
    out = subprocess.run([sys.executable, "-c", CODE], capture_output=True, text=True, check=True)
    last = out.stdout.strip().splitlines()[-1]
    periods, reset, after_reset, stepped, after_steps, recording = json.loads(last)
    report("batch_reset",
           f"{WORLDS} worlds of sweep_line, 10 robots on diff_drive, T = 0.1 s ({periods:,} periods); "
           "a fresh process",
           ["reset, s", "RSS after reset, MiB", f"{PERIODS} periods, s", f"RSS after {PERIODS} periods, MiB",
            "whole recording, MiB"],
           [[reset, after_reset, stepped, after_steps, recording]])


if __name__ == "__main__":
    main()
