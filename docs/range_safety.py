"""The safety layer from the map (the obstacle detector) and from range readings alone, on every shipped
world with obstacles, over 50 seeds no test or golden uses (docs/algorithms.md, "Safety"): per world
and source, the runs with an obstacle violation, the least clearance, and the runs that formed; and
barrier_obstacle_field, which has no safety layer, with its [avoid] layer.

    .venv/bin/python docs/range_safety.py [SEEDS]   # 50 by default, from seed 1000; both cores
"""

from __future__ import annotations

import sys
from concurrent.futures import ProcessPoolExecutor

from sim2d import load_world
from sim2d.sim.simulation import Batch

FIRST, CHUNK = 1000, 10
SENSOR = ["robots.range_sensor.rays=16", "robots.range_sensor.max_range=2.0"]
WORLDS = ["barrier_obstacle", "corridor_obstacles", "sweep_obstacle", "corridor_warehouse_aisle",
          "blanket_lloyd_office"]
ROWS = ([(name, "map", []) for name in WORLDS] +
        [(name, "ranges", [*SENSOR, "safety.obstacles=ranges"]) for name in WORLDS] +
        [("barrier_obstacle_field", "avoid, no safety", [])])


def measure(job: tuple[str, tuple[str, ...], tuple[int, ...]]) -> list[tuple[int, float, bool]]:
    name, overrides, seeds = job
    results = Batch(load_world(name, list(overrides)), seeds=list(seeds)).run()
    for seed, r in zip(seeds, results, strict=True):
        if r.status != "ok":
            raise RuntimeError(f"{name} seed {seed}: {r.error}")
    return [(r.metrics["obstacle_violations"], r.metrics["min_clearance"],
             r.metrics.get("periods_to_form") is not None) for r in results]


def main(seeds: int) -> None:
    chunks = [tuple(range(s, min(s + CHUNK, FIRST + seeds))) for s in range(FIRST, FIRST + seeds, CHUNK)]
    jobs = [(name, tuple(o), c) for name, _, o in ROWS for c in chunks]
    with ProcessPoolExecutor(2) as pool:
        done = list(pool.map(measure, jobs))
    print(f"| world | obstacles known by | runs with a violation | least clearance, m | formed |  "
          f"({seeds} seeds from {FIRST})")
    print("|---|---|---|---|---|")
    for i, (name, source, _) in enumerate(ROWS):
        rows = [row for chunk in done[i * len(chunks):(i + 1) * len(chunks)] for row in chunk]
        print(f"| {name} | {source} | {sum(v > 0 for v, _, _ in rows)}/{len(rows)} | "
              f"{min(c for _, c, _ in rows):.4f} | {sum(f for _, _, f in rows)}/{len(rows)} |")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 50)
