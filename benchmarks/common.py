"""Helpers shared by the benchmark scripts: timing medians, tables, JSON output."""

from __future__ import annotations

import json
import platform
import statistics
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from sim2d.sim.simulation import Batch, RunResult, Simulation

RESULTS = Path(__file__).parent / "results"


def median_times(fns: list[Callable[[], float]], repeats: int = 3) -> list[float]:
    """Median of the times (s) each function returns, over `repeats` rounds after a warm-up round.

    Each function times its own measured part and returns it. The functions
    run interleaved, round by round, so that a slow spell of the shared
    machine hits every one of them alike and their ratios stay fair.
    """
    for fn in fns:
        fn()
    times: list[list[float]] = [[] for _ in fns]
    for _ in range(repeats):
        for fn, out in zip(fns, times, strict=True):
            out.append(fn())
    return [statistics.median(t) for t in times]


def peak_rss_mib() -> float:
    """This process's peak resident set size (MiB): the kernel's VmHWM, which starts afresh in a new
    program (getrusage's ru_maxrss does not: a child keeps its parent's peak from before it started
    the new program, so a fresh process started by a large one reports the large one's)."""
    status = Path("/proc/self/status").read_text()
    return int(next(line.split()[1] for line in status.splitlines() if line.startswith("VmHWM:"))) / 1024


def timed_run(world, seeds: list[int] | None = None) -> tuple[float, int, RunResult]:
    """Wall time (s) of sim2d's run loop over periods 2..K, the periods that covers, and the result
    (with `seeds`, of that batch in lockstep, and one result per seed).

    The simulation is stepped by hand: set-up (deployment, body creation,
    `reset`), the first period (warm caches) and the metrics after the run
    stay out of the figure.
    """
    sim = Simulation(world) if seeds is None else Batch(world, seeds)
    sim.reset()
    sim.step()
    started = time.perf_counter()
    while not sim.done:
        sim.step()
    seconds = time.perf_counter() - started
    return seconds, world.run.periods - 1, sim.result()


def report(name: str, scenario: str, columns: list[str], rows: list[list[Any]]) -> None:
    """Print a table and write it, with the scenario, to benchmarks/results/NAME.json."""
    print(scenario)
    widths = [max(len(str(c)), *(len(_fmt(r[i])) for r in rows)) for i, c in enumerate(columns)]
    print("  ".join(str(c).rjust(w) for c, w in zip(columns, widths, strict=True)))
    for r in rows:
        print("  ".join(_fmt(v).rjust(w) for v, w in zip(r, widths, strict=True)))
    RESULTS.mkdir(exist_ok=True)
    out = {"scenario": scenario, "machine": platform.platform(), "columns": columns, "rows": rows}
    (RESULTS / f"{name}.json").write_text(json.dumps(out, indent=2) + "\n")


def _fmt(v: Any) -> str:
    return f"{v:.3g}" if isinstance(v, float) else str(v)
