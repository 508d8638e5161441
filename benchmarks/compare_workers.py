"""Seconds of a `sim2d compare` of 2 x 200 seeds with 1 and with 2 local Dask workers.

Scenario: `consensus_random_66` (66 ideal robots, 100 periods), i.i.d.
dropout 0.2 against 0.3, seeds 0..199, through `compare` with a fresh local
cluster (start-up included) and its automatic chunks; the two reports must
be equal. Target: 2 workers >= 1.8x of 1 worker (issue 32; `compare` ran in
one process before).
Run: python -m benchmarks.compare_workers [SEEDS]
"""

from __future__ import annotations

import sys
import time

from benchmarks.common import report
from sim2d.experiments.compare import compare


def measure(workers: int, seeds: int) -> tuple[float, dict]:
    """(seconds, report) of one comparison."""
    start = time.perf_counter()
    out = compare("consensus_random_66", ["network.dropout=0.2"], ["network.dropout=0.3"], list(range(seeds)),
                  workers=workers)
    return time.perf_counter() - start, out


def main(seeds: int = 200) -> None:
    one, first = measure(1, seeds)
    two, second = measure(2, seeds)
    assert first == second, "the reports of 1 and 2 workers differ"
    report("compare_workers", f"consensus_random_66, dropout 0.2 vs 0.3, 2 x {seeds} runs, automatic chunks, "
           "local cluster start-up included; one comparison each",
           ["workers", "seconds", "runs/s"], [[1, one, 2 * seeds / one], [2, two, 2 * seeds / two]])
    print(f"speed-up 2 / 1 workers = {one / two:.2f} (target >= 1.8)")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 200)
