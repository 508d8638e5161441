"""Runs per second of a batch with 1 and with 2 local Dask workers; the batch machinery's overhead.

Scenario: `sweep_line` (ideal robots, 800 periods: about 0.8 s a run alone,
0.16 s in lockstep chunks of 50 since 2026-12-17), seeds 0..199, through
`run_batch` with a fresh local cluster (start-up included) and its
automatic chunks (seeds run in lockstep per task). Overhead per
run = 1 - (sum of the runs' own wall times) / (elapsed x workers): the share
of worker time not spent simulating. Targets: 2 workers >= 1.8x of 1 worker
with chunks (issue 12; 1.7x without, issue 6); overhead < 5 %.
Run: python -m benchmarks.batch_rate [RUNS]
"""

from __future__ import annotations

import sys
import tempfile
import time

from benchmarks.common import report
from sim2d.experiments.batch import run_batch


def measure(workers: int, runs: int) -> tuple[float, float]:
    """(runs per second, overhead fraction) of one batch."""
    out = tempfile.mkdtemp()
    start = time.perf_counter()
    rows = run_batch("sweep_line", list(range(runs)), None, out, workers=workers)
    elapsed = time.perf_counter() - start
    assert all(r["status"] == "ok" for r in rows)
    busy = sum(r["wall_time"] for r in rows)
    return runs / elapsed, 1.0 - busy / (elapsed * workers)


def main(runs: int = 200) -> None:
    one = measure(1, runs)
    two = measure(2, runs)
    report("batch_rate", f"sweep_line, ideal robots, {runs} runs (0.8 s alone, 0.16 s in lockstep) in "
           "automatic chunks, local cluster start-up included; one batch each (each is minutes long)",
           ["workers", "runs/s", "overhead per run"],
           [[1, one[0], f"{100 * one[1]:.1f}%"], [2, two[0], f"{100 * two[1]:.1f}%"]])
    print(f"speed-up 2 / 1 workers = {two[0] / one[0]:.2f} (target >= 1.8)")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 200)
