"""The coverage benchmark suite: every shipped law on its task over generated worlds (`sim2d suite`).

A fixed, versioned suite (`VERSION`): for each kind of task, the worlds `sim2d generate KIND --seed s`
draws for s in the seeds given (0:50 by default) with the suite's own parameters (`PARAMS`), and
the shipped laws of that task (`LAWS`, each a label and its world overrides), every (law, world)
run once to its end on a local Dask cluster. Per kind, one table: per law, the share of worlds
where the run converged (the task's own `converged` metric: formed, covered, or agreed), the
periods it took, the final error (the task's formation error, or the heading spread for
consensus), the closest approach of two robots (and the least over the worlds), each with a 95 %
percentile-bootstrap interval
(10,000 resamples of the worlds, seeded); and which worlds failed, with their final error or the
run's error. A law of your own runs beside them on the same worlds: `sim2d suite --plugin
FILE.py --law LABEL --set controller.name=FILE:Class`.
"""

from __future__ import annotations

from collections.abc import Callable
from contextlib import ExitStack
from typing import Any

import numpy as np

from sim2d.experiments.stats import bootstrap_interval

VERSION = 1
PARAMS: dict[str, dict[str, Any]] = {  # the suite's generator parameters, per kind
    "consensus": {"robots": 12}, "formation": {"robots": 7}, "barrier": {"robots": 6, "obstacles": 2},
    "sweep": {"robots": 6, "obstacles": 2}, "corridor": {"robots": 5}, "blanket": {"robots": 8}}
LAWS: dict[str, list[tuple[str, list[str]]]] = {
    "consensus": [("consensus, linear", []), ("consensus, Vicsek", ["controller.rule=vicsek"])],
    "formation": [("formation, leaderless", []), ("formation, led", ["controller.leader=true"])],
    "barrier": [("barrier", [])],
    "sweep": [("sweep, uniform weights", []), ("sweep, boundary weights", ["controller.weights=boundary"])],
    "corridor": [("corridor", [])],
    "blanket": [("lloyd", []),
                ("forces (VFF), lattice targets", ['controller={name = "forces"}', "task.target=lattice"]),
                ("lattice", ['controller={name = "lattice"}', "task.target=lattice"])],
}


def run_one(kind: str, seed: int, label: str, overrides: list[str], plugins: list[str]) -> dict[str, Any]:
    """One law on one generated world: its row (never raises: a failure is the row's `error`)."""
    from sim2d.sim.simulation import Simulation
    from sim2d.world.generate import generate
    from sim2d.world.loading import world_of

    row: dict[str, Any] = {"kind": kind, "seed": seed, "law": label}
    try:
        world = world_of(generate(kind, seed, **PARAMS[kind]), overrides, plugins)
        sim = Simulation(world)
        result = sim.run()
    except Exception as exc:  # a law that cannot run there: its row says so
        return row | {"status": "error", "error": f"{type(exc).__name__}: {exc}"}
    metrics = result.metrics
    lattice = world.task.params.get("target") == "lattice"  # judged by what it covers (docs/blanket.md)
    converged = "periods_to_cover" if lattice else type(sim.task).converged
    error = metrics.get("formation_error")
    if error is None:
        error = metrics.get("heading_spread")
    return row | {"status": result.status, "error": result.error, "converged": metrics.get(converged),
                  "converged_metric": converged, "final_error": error,
                  "min_separation": metrics.get("min_separation")}


def interval(values: list[float], statistic: Callable[..., np.ndarray], seed: int = 0
             ) -> tuple[float | None, float | None, float | None]:
    """(statistic, 95 % percentile-bootstrap interval low, high) of `values` (None without any)."""
    got = np.asarray(values, dtype=float)
    if not len(got):
        return None, None, None
    return float(statistic(got)), *bootstrap_interval(got, statistic, seed)


def summarise(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """One entry per (kind, law), in the suite's order (a law not in LAWS after them)."""
    order = [(kind, label) for kind, laws in LAWS.items() for label, _ in laws]
    seen = sorted({(r["kind"], r["law"]) for r in rows},
                  key=lambda pair: (order.index(pair) if pair in order else len(order), pair))
    out = []
    for kind, label in seen:
        mine = [r for r in rows if r["kind"] == kind and r["law"] == label]
        ok = [r for r in mine if r["status"] == "ok"]
        formed = [r for r in ok if r["converged"] is not None]
        out.append({
            "kind": kind, "law": label, "worlds": len(mine),
            "converged": len(formed),
            "rate": interval([float(r in formed) for r in mine], np.mean),
            "periods": interval([r["converged"] for r in formed], np.median),
            "final_error": interval([r["final_error"] for r in ok if r["final_error"] is not None],
                                    np.median),
            "closest": interval([r["min_separation"] for r in ok if r["min_separation"] is not None],
                                np.median),
            "closest_least": min((r["min_separation"] for r in ok if r["min_separation"] is not None),
                                 default=None),
            "failed": [{"seed": r["seed"], "status": r["status"],
                        "why": r["error"] or f"final error {r['final_error']:.3g}"}
                       for r in mine if r not in formed],
        })
    return out


def _number(x: float | None, digits: int = 3) -> str:
    if x is None:
        return "-"
    if x == 0 or 1e-3 <= abs(x) < 1e5:
        return f"{x:.{digits}g}"
    return f"{x:.1e}"


def _with_interval(values: tuple, digits: int = 3) -> str:
    value, low, high = values
    if value is None:
        return "-"
    return f"{_number(value, digits)} [{_number(low, digits)}, {_number(high, digits)}]"


def tables(summary: list[dict[str, Any]]) -> str:
    """The suite's tables as Markdown: one per kind, then the failed worlds of each law."""
    lines = []
    for kind in dict.fromkeys(s["kind"] for s in summary):
        lines += [f"### {kind}", "",
                  "| law | worlds | converged | share [95 % CI] | periods, median [CI] "
                  "| final error, median [CI] | closest approach (m), median [CI]; least |",
                  "|---|---|---|---|---|---|---|"]
        for s in (s for s in summary if s["kind"] == kind):
            lines.append(f"| {s['law']} | {s['worlds']} | {s['converged']} | "
                         f"{_with_interval(s['rate'], 2)} | "
                         f"{_with_interval(s['periods'])} | {_with_interval(s['final_error'])} | "
                         f"{_with_interval(s['closest'])}; {_number(s['closest_least'])} |")
        lines.append("")
        for s in (s for s in summary if s["kind"] == kind and s["failed"]):
            failed = "; ".join(f"{f['seed']} ({f['why']})" for f in s["failed"])
            lines += [f"Not converged, {s['law']}: {failed}.", ""]
    return "\n".join(lines)


def run_suite(kinds: list[str], seeds: list[int], workers: int | None = None, plugins: list[str] = (),
              laws: dict[str, list[tuple[str, list[str]]]] | None = None,
              progress: Callable[[int, int], None] | None = None) -> list[dict[str, Any]]:
    """Every (law, world) of the kinds and seeds on a local cluster of `workers` (default: one per
    core); the rows."""
    from distributed import as_completed

    from sim2d.experiments.executor import connected

    chosen = laws or LAWS
    jobs = [(kind, seed, label, overrides) for kind in kinds for label, overrides in chosen.get(kind, [])
            for seed in seeds]
    rows = []
    with ExitStack() as stack:
        client = connected(stack, None, workers)
        futures = [client.submit(run_one, *job, list(plugins), pure=False) for job in jobs]
        for done, future in enumerate(as_completed(futures), 1):
            rows.append(future.result())
            if progress is not None:
                progress(done, len(jobs))
    return sorted(rows, key=lambda r: (r["kind"], r["law"], r["seed"]))
