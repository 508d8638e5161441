"""A long run of a million robots, recorded whole and every m-th period (issue 32, item 3).

Scenario: the scale benchmark's consensus world (benchmarks/scale.py: ideal
unicycles, 0.69 robots/m^2, R_c = 2 m, T = 1 s, the Jadbabaie rule with
uniform weights) at N = 10^6 for K = 24 periods, recorded whole
(`[run] record_every = 1`, K + 1 rows) and every 8th period (4 rows), each
in a fresh process: its peak RSS, the run loop's cost per period (periods
2..K), and the metrics after the run (`Simulation.result()`). The rows the
decimated run keeps equal the whole run's at those periods bit for bit
(tests/sim/test_record_every.py); here only the memory and time are
measured. Target (the issue's): a recording that keeps a run of 10^6 robots
within this machine, peak RSS < 4 GiB.
Run: python -m benchmarks.record_every
"""

from __future__ import annotations

import json
import subprocess
import sys
import time

from benchmarks.common import peak_rss_mib, report
from benchmarks.scale import world_for
from sim2d import Simulation
from sim2d.world.loading import world_of

N = 1_000_000
PERIODS = 24
EVERY = (1, 8)


def measure_one(every: int) -> dict[str, float]:
    """In this process: one run's cost per period, its metrics' time and the peak RSS."""
    world = world_of(world_for("consensus", N),
                     [f"run.duration={float(PERIODS)}", f"run.record_every={every}"])
    sim = Simulation(world)
    sim.reset()
    sim.step()
    started = time.perf_counter()
    while not sim.done:
        sim.step()
    cost = (time.perf_counter() - started) / (PERIODS - 1)
    started = time.perf_counter()
    result = sim.result()
    metrics = time.perf_counter() - started
    return {"rows": len(result.trajectory.t), "cost": cost, "metrics": metrics, "peak_mib": peak_rss_mib()}


def main() -> None:
    rows = []
    for every in EVERY:
        out = subprocess.run([sys.executable, "-m", "benchmarks.record_every", str(every)],
                             capture_output=True, text=True, check=True)
        r = json.loads(out.stdout.strip().splitlines()[-1])
        rows.append([every, r["rows"], 1.0 / r["cost"], r["metrics"], r["peak_mib"]])
    report("record_every", f"consensus, N = {N:,} ideal unicycles, K = {PERIODS} periods, recorded "
           "every m-th period; one fresh process per row",
           ["record_every", "rows", "periods/s", "metrics s", "peak RSS MiB"], rows)
    for every, _, _, _, peak in rows:
        print(f"record_every = {every}: peak RSS {peak / 1024:.2f} GiB "
              f"({'met' if peak < 4096 else 'NOT met'}, target < 4)")


if __name__ == "__main__":
    if len(sys.argv) == 2:
        print(json.dumps(measure_one(int(sys.argv[1]))))
    else:
        main()
