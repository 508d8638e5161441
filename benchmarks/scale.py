"""Control periods per second, reset time and peak memory of large teams (issues 7 and 32): N = 1,000
to 1,000,000.

Scenario: ideal unicycles (r = 0.2 m) at random in a square of side
1.2 sqrt(N) m (0.69 robots per m^2), R_c = R_b = 2 m (about 8.7 neighbours
each), T = 1 s. Consensus: the Jadbabaie rule with uniform weights, headings
U[0, pi). Sweep: the straight boundary x = 0 along the square's left side,
d = 1.5 m, v_0 = 0.05 m/s, uniform weights. Each configuration runs in a
fresh process (its peak RSS is the process's): a warm-up run, then 3 timed
runs of K periods; the cost per period is the run loop's wall time over
periods 2..K (sensing, neighbour search, controller, robot model,
recording; deployment and the metrics after the run excluded), median of
the 3, and the reset (deployment, the first sensing) of the same runs,
median, and the metrics after the last of them (`result()`). The fitted
exponent b of cost ~ N^b from 10^4 to 10^6 is compared with that of
N log N over the same N. Targets: b no larger than N log N's
and at most 1.05; N = 10,000 at >= 5 periods per second; at N = 10^6,
consensus >= 1 and sweep >= 0.5 periods per second, reset < 5 s, peak RSS
< 4 GiB.
Run: python -m benchmarks.scale
"""

from __future__ import annotations

import json
import math
import statistics
import subprocess
import sys
import time

import numpy as np

from benchmarks.common import peak_rss_mib, report
from sim2d import Simulation
from sim2d.world.loading import validate_world

SIZES = (1_000, 10_000, 100_000, 1_000_000)
PERIODS = {1_000: 60, 10_000: 20, 100_000: 8, 1_000_000: 4}
FITTED = (10_000, 100_000, 1_000_000)  # the sizes the exponent is fitted over
CONTROLLERS = {
    "consensus": {"name": "consensus", "rule": "jadbabaie", "weights": "uniform"},
    "sweep": {"name": "sweep", "weights": "uniform"},
}


def world_for(controller: str, n: int):
    """The scale world of `controller` with n robots."""
    side = 1.2 * math.sqrt(n)
    doc = {
        "run": {"duration": float(PERIODS[n]), "control_period": 1.0},
        "robots": {"count": n, "model": "ideal_unicycle", "radius": 0.2, "comm_range": 2.0,
                   "boundary_range": 2.0, "speed": 0.05, "v_max": 0.8,
                   "deploy": {"region": [[0.2, 0], [side, 0], [side, side], [0.2, side]],
                              "heading": [0.0, "pi"]}},
        "controller": CONTROLLERS[controller],
    }
    if controller == "sweep":
        doc["boundary"] = [{"points": [[0.0, -1.0], [0.0, side + 100.0]], "side": "right"}]
        doc["task"] = {"kind": "sweep", "spacing": 1.5, "sweep_speed": 0.05}
    return validate_world(doc, f"scale-{controller}-{n}")


def period_cost(world, metrics: bool = False) -> tuple[float, float, float | None]:
    """Wall time (s) per period of one run's loop, over periods 2..K, of its reset, and of its metrics
    after the run (`result()`) if `metrics`."""
    sim = Simulation(world)
    started = time.perf_counter()
    sim.reset()
    reset = time.perf_counter() - started
    sim.step()
    started = time.perf_counter()
    while not sim.done:
        sim.step()
    cost = (time.perf_counter() - started) / (world.run.periods - 1)
    if not metrics:
        return cost, reset, None
    started = time.perf_counter()
    sim.result()
    return cost, reset, time.perf_counter() - started


def measure_one(controller: str, n: int) -> dict[str, float]:
    """In this process: the median cost per period and reset of 3 runs after a warm-up, the metrics
    after the last of them, and the peak RSS."""
    world = world_for(controller, n)
    period_cost(world)
    costs, resets, metrics = zip(*(period_cost(world, metrics=k == 2) for k in range(3)), strict=True)
    return {"cost": statistics.median(costs), "reset": statistics.median(resets), "metrics": metrics[-1],
            "peak_mib": peak_rss_mib()}


def measure(controller: str, n: int) -> dict[str, float]:
    """measure_one in a fresh Python process."""
    out = subprocess.run([sys.executable, "-m", "benchmarks.scale", controller, str(n)],
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def exponent(sizes: np.ndarray, values: np.ndarray) -> float:
    """Least-squares slope of log(values) against log(sizes)."""
    return float(np.polyfit(np.log(sizes), np.log(values), 1)[0])


def met(ok: bool) -> str:
    return "met" if ok else "NOT met"


def main() -> None:
    fitted = np.array(FITTED, dtype=float)
    nlogn = exponent(fitted, fitted * np.log(fitted))
    rows, verdicts = [], []
    for controller, target in (("consensus", 1.0), ("sweep", 0.5)):
        results = {n: measure(controller, n) for n in SIZES}
        b = exponent(fitted, np.array([results[n]["cost"] for n in FITTED]))
        for n, r in results.items():
            rows.append([controller, n, PERIODS[n], 1.0 / r["cost"], 1e6 * r["cost"] / n, r["reset"],
                         r["metrics"], r["peak_mib"], round(b, 3)])
        rate_10k, top = 1.0 / results[10_000]["cost"], results[1_000_000]
        verdicts.append(f"{controller}: exponent {b:.2f} from 10^4 to 10^6 against N log N's {nlogn:.2f} "
                        f"({met(b <= min(nlogn, 1.05))}, target <= 1.05); {rate_10k:.1f} periods/s at "
                        f"N = 10,000 ({met(rate_10k >= 5)}, target >= 5); at N = 10^6 "
                        f"{1.0 / top['cost']:.2f} periods/s ({met(1.0 / top['cost'] >= target)}, target >= "
                        f"{target:g}), reset {top['reset']:.1f} s ({met(top['reset'] < 5)}, target < 5), "
                        f"peak RSS {top['peak_mib'] / 1024:.2f} GiB ({met(top['peak_mib'] < 4096)}, "
                        "target < 4)")
    report("scale", "ideal unicycles, 0.69 robots/m^2, R_c = 2 m, T = 1 s; cost per period over "
           "periods 2..K and the reset, medians of 3 runs after a warm-up, and the metrics after the "
           "last; one fresh process per row",
           ["controller", "N", "K", "periods/s", "us per robot-period", "reset s", "metrics s",
            "peak RSS MiB", "fitted exponent"], rows)
    print(*verdicts, sep="\n")


if __name__ == "__main__":
    if len(sys.argv) == 3:
        print(json.dumps(measure_one(sys.argv[1], int(sys.argv[2]))))
    else:
        main()
