"""Two configurations of one world over many seeds: the paired comparison behind a claim.

Every seed runs once with configuration A and once with B (on Dask, as a
batch's runs are: `sim2d.experiments.executor`), so each pair
shares its initial deployment and headings. Summary statistics are over the
runs that reached the metric (a run whose metric is null, e.g. no consensus,
is counted as not reached); p5 and p95 are linear-interpolation percentiles.
A pair is won by the configuration with the smaller metric; a run that
reached beats one that did not; equal values, or neither reaching, tie.
"""

from __future__ import annotations

from collections.abc import Callable
from contextlib import ExitStack
from pathlib import Path
from typing import Any

import numpy as np

from sim2d.experiments.executor import ROW_KEYS, auto_chunk, connected, run_chunk
from sim2d.experiments.stats import paired_tests, percentiles
from sim2d.world.loading import WorldError, load_world, resolve_world

MAX_SEEDS = 1_000_000  # seeds one command runs


def parse_seeds(text: str) -> list[int]:
    """Seeds from "a:b" (a, a + 1, ..., b - 1) or a comma list "1,5,9": each 0 or more (a seed is a
    SeedSequence entropy, as `[run] seed` is), at most MAX_SEEDS of them."""
    try:
        if ":" in text:
            start, _, stop = text.partition(":")
            first, last = int(start), int(stop)
        else:
            listed = [int(s) for s in text.split(",")]
    except ValueError:
        raise WorldError("--seeds", "", f"expected a:b or a comma list of integers, got {text!r}"
                         ) from None
    if ":" in text:
        if last - first > MAX_SEEDS:
            raise WorldError("--seeds", "", f"{text} holds {last - first:,} seeds, more than "
                             f"{MAX_SEEDS:,} in one command (split it into several batches)")
        listed = list(range(first, last))
    if not listed:
        raise WorldError("--seeds", "", f"no seeds in {text!r}")
    if min(listed) < 0:
        raise WorldError("--seeds", "", f"seeds are 0 or more (as run.seed is), got {min(listed)}")
    if len(listed) > MAX_SEEDS:
        raise WorldError("--seeds", "", f"{len(listed):,} seeds, more than {MAX_SEEDS:,} in one command")
    return listed


def summarise(values: list[float | None]) -> dict[str, Any]:
    """Count, reached, median, p5 and p95 of the runs that reached."""
    got = [v for v in values if v is not None]
    return {"runs": len(values), "reached": len(got), **percentiles(got)}


def paired(a: list[float | None], b: list[float | None]) -> dict[str, Any]:
    """Fractions of seeds won by A, won by B and tied, the median paired ratio A / B, and the
    paired tests over the seeds where both reached (`sim2d.experiments.stats.paired_tests`)."""
    wins_a = wins_b = ties = 0
    ratios = []
    for x, y in zip(a, b, strict=True):
        if x is not None and y is not None:
            wins_a += x < y
            wins_b += y < x
            ties += x == y
            if y > 0:
                ratios.append(x / y)
        elif x is not None:
            wins_a += 1
        elif y is not None:
            wins_b += 1
        else:
            ties += 1
    n = len(a)
    both = [(x, y) for x, y in zip(a, b, strict=True) if x is not None and y is not None]
    return {"a_wins": wins_a / n, "b_wins": wins_b / n, "ties": ties / n,
            "median_ratio_a_over_b": float(np.median(ratios)) if ratios else None,
            "pairs_with_ratio": len(ratios), "pairs_both_reached": len(both),
            **paired_tests([x for x, _ in both], [y for _, y in both])}


def compare(world_ref: str, a: list[str], b: list[str], seeds: list[int],
            metric: str = "iterations_to_consensus", common: list[str] = (),
            progress: Callable[[int], None] | None = None,
            plugins: tuple[str, ...] | list[str] = (), chunk: int | None = None,
            client: Any = None, workers: int | None = None) -> dict[str, Any]:
    """Run every seed under overrides `common + a` and `common + b`; the comparison as a dict.

    The runs go to Dask as `sim2d batch`'s do (`sim2d.experiments.executor`):
    chunks of `chunk` seeds (default `auto_chunk`) of one configuration, each
    run in lockstep and equal to its single run bit for bit, on `client` (a
    `distributed.Client` or a scheduler's address) or a local cluster of
    `workers` (default: one per core). `progress(done)` counts the runs as
    their chunks arrive.
    """
    from distributed import as_completed

    worlds = [load_world(world_ref, [*common, *overrides], plugins) for overrides in (a, b)]
    path = resolve_world(world_ref)
    text = path.read_text(encoding="utf-8")
    plugins = tuple(str(Path(p).resolve()) for p in plugins)
    sides = [[*common, *a], [*common, *b]]
    values: list[dict[int, float | None]] = [{}, {}]
    done = 0
    with ExitStack() as stack:
        client = connected(stack, client, workers)
        size = chunk or auto_chunk(len(seeds), len(client.scheduler_info()["workers"]) or 1)
        futures = {client.submit(run_chunk, text, str(path), path.stem, overrides, {}, seeds[j:j + size],
                                 None, plugins, "", pure=False, retries=2): side
                   for side, overrides in enumerate(sides) for j in range(0, len(seeds), size)}
        for future in as_completed(futures):
            side = futures[future]
            for row in future.result():
                if row["status"] != "ok":
                    raise RuntimeError(f"seed {row['seed']}, configuration {'AB'[side]}: {row['status']}")
                if metric not in row:
                    known = ", ".join(sorted(set(row) - ROW_KEYS))
                    raise WorldError("--metric", "", f"unknown metric {metric!r} (known: {known})")
                values[side][row["seed"]] = row[metric]
                done += 1
            if progress is not None:
                progress(done)
    a_values, b_values = ([side[s] for s in seeds] for side in values)
    return {
        "world": worlds[0].name,
        "metric": metric,
        "seeds": list(seeds),
        "common": list(common),
        "a": {"overrides": list(a), **summarise(a_values), "values": a_values},
        "b": {"overrides": list(b), **summarise(b_values), "values": b_values},
        "paired": paired(a_values, b_values),
    }


def _fmt(v: Any) -> str:
    if v is None:
        return "-"
    return f"{v:.4g}" if isinstance(v, float) else str(v)


def table(report: dict[str, Any]) -> str:
    """The comparison as a plain-text table."""
    seeds = report["seeds"]
    count = f"{len(seeds)} seed{'s' if len(seeds) != 1 else ''}"
    lines = [f"{report['world']}: {report['metric']} over {count} "
             f"({seeds[0]}..{seeds[-1]}), each run under A and under B"]
    if report["common"]:
        lines.append(f"  both: {' '.join(report['common'])}")
    head = ["", "overrides", "runs", "reached", "median", "p5", "p95", "wins"]
    rows = []
    for side, wins in (("a", "a_wins"), ("b", "b_wins")):
        r = report[side]
        rows.append([side.upper(), " ".join(r["overrides"]) or "(world as is)", r["runs"],
                     r["reached"], r["median"], r["p5"], r["p95"],
                     f"{100 * report['paired'][wins]:.1f}%"])
    cells = [head] + [[_fmt(c) for c in row] for row in rows]
    widths = [max(len(row[i]) for row in cells) for i in range(len(head))]
    for row in cells:
        lines.append("  " + "  ".join(c.ljust(w) if i < 2 else c.rjust(w)
                                      for i, (c, w) in enumerate(zip(row, widths, strict=True))))
    p = report["paired"]
    lines.append(f"  ties {100 * p['ties']:.1f}%; median paired ratio A / B = "
                 f"{_fmt(p['median_ratio_a_over_b'])} over {p['pairs_with_ratio']} pairs "
                 f"(95% bootstrap CI {_fmt(p['ratio_ci_low'])}-{_fmt(p['ratio_ci_high'])})")
    lines.append(f"  Wilcoxon signed-rank p = {_fmt(p['wilcoxon_p'])} over {p['pairs_both_reached']} pairs "
                 f"where both reached; seeds for 80% power at alpha 0.05: {_fmt(p['seeds_needed'])}")
    return "\n".join(lines)
