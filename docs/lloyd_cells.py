"""The Lloyd law's three kinds of cell measured on blanket_lloyd: per kind, over seeds 0-99, the runs
in which H (and H_{r/2}, r = R_c) rose in some period, the largest rise, the periods to a
centroidal configuration and the final H (docs/blanket.md, "Which cost each cell decreases").

    .venv/bin/python docs/lloyd_cells.py [SEEDS]   # 100 by default; both cores
"""

from __future__ import annotations

import sys
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import shapely

from sim2d import load_world, simulate
from sim2d.measure.blanket import limited_cost, locational_cost

KINDS = {"voronoi": ["robots.comm_range=12"], "limited": ["robots.comm_range=4"],
         "heard": ["robots.comm_range=4"]}
RISE = 1e-9  # m^4: a rise beyond rounding


def measure(job: tuple[str, int]) -> tuple[str, float, float, int | None, float, int]:
    kind, seed = job
    world = load_world("blanket_lloyd", [f"controller.cells={kind}", f"run.seed={seed}", *KINDS[kind]])
    result = simulate(world)
    square = shapely.Polygon(world.task.params["region"])
    positions = result.trajectory.position
    h = np.array([locational_cost(p, square) for p in positions])
    limited = np.array([limited_cost(p, square, world.comm_range) for p in positions])
    return (kind, float(np.diff(h).max()), float(np.diff(limited).max()), result.metrics["periods_to_form"],
            float(h[-1]), result.metrics.get("links_beyond_range") or 0)


def main(seeds: int) -> None:
    jobs = [(kind, seed) for kind in KINDS for seed in range(seeds)]
    with ProcessPoolExecutor(2) as pool:
        rows = list(pool.map(measure, jobs))
    print("| cells | R_c | H rose (runs) | largest rise of H, m^4 | H_{r/2} rose (runs) | formed | "
          "periods to form, median (p5-p95) | final H, median (range) | runs with links beyond R_c |")
    print("|---|---|---|---|---|---|---|---|---|")
    for kind, sets in KINDS.items():
        mine = [r for r in rows if r[0] == kind]
        formed = [r[3] for r in mine if r[3] is not None]
        final = [r[4] for r in mine]
        print(f"| `{kind}` | {sets[0].split('=')[1]} m | {sum(r[1] > RISE for r in mine)}/{len(mine)} | "
              f"{max(max(r[1] for r in mine), 0.0):.3g} | {sum(r[2] > RISE for r in mine)}/{len(mine)} | "
              f"{len(formed)}/{len(mine)} | {np.median(formed):.0f} ({np.percentile(formed, 5):.0f}-"
              f"{np.percentile(formed, 95):.0f}) | {np.median(final):.2f} ({min(final):.2f}-"
              f"{max(final):.2f}) | {sum(r[5] > 0 for r in mine)}/{len(mine)} |")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 100)
