"""The two mixed-team worlds measured over seeds (docs/blanket.md, "Mixed teams: Lloyd on power cells",
and docs/consensus.md, "A team of fast and slow robots").

`blanket_lloyd_mixed`: Lloyd's law on the power cells (the shipped world) against the Voronoi cells
(`cells = "heard"`, every robot heard, so the Voronoi cells exactly), each on the world's own robots and
on ideal ones: runs formed, periods to form, covered fraction, largest hole, and the runs in which the
power cost H_P = sum_i int_{P_i} (|q - p_i|^2 - R_i^2) dq rose in some period.
`consensus_mixed_speeds`: the mixed team against all fast and all slow robots: runs agreed, iterations
(round4) to agree, the final heading spread, and the fast team's lead over the slow one.

    .venv/bin/python docs/mixed_teams.py [SEEDS]   # 50 by default; both cores
"""

from __future__ import annotations

import sys
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from sim2d import load_world, simulate
from sim2d.cells import power_cell
from sim2d.measure.blanket import second_moment
from sim2d.tasks.blanket import Blanket

IDEAL = ["team.0.model=ideal_unicycle", "team.1.model=ideal_unicycle"]
LLOYD = {("power", "physics"): [], ("power", "ideal"): IDEAL,
         ("voronoi", "physics"): ["controller.cells=heard", "task.target=centroid"],
         ("voronoi", "ideal"): ["controller.cells=heard", "task.target=centroid", *IDEAL]}
CONSENSUS = {"mixed": [], "all fast": ["team.1.v_max=0.5"], "all slow": ["team.0.v_max=0.15"]}
RISE = 1e-9  # m^4: a rise beyond rounding


def power_cost(position: np.ndarray, ranges: np.ndarray, task: Blanket) -> float:
    """H_P of one period's positions (every robot alive)."""
    weight = ranges**2
    total = 0.0
    for i in range(len(position)):
        others = np.arange(len(position)) != i
        cell = power_cell(task.covered, position[i], weight[i], position[others], weight[others])
        if not cell.is_empty and cell.area > 0:
            total += second_moment(cell, position[i]) - weight[i] * cell.area
    return total


def lloyd(job: tuple[tuple[str, str], int]) -> tuple:
    kind, seed = job
    world = load_world("blanket_lloyd_mixed", [*LLOYD[kind], f"run.seed={seed}"])
    result = simulate(world)
    m = result.metrics
    task = Blanket(world)
    cost = [power_cost(p, world.sensing_ranges, task) for p in result.trajectory.position]
    return (kind, m["periods_to_form"], m["covered_fraction"], m["largest_hole"],
            bool(np.diff(cost).max() > RISE), cost[-1])


def consensus(job: tuple[str, int]) -> tuple:
    kind, seed = job
    m = simulate(load_world("consensus_mixed_speeds", [*CONSENSUS[kind], f"run.seed={seed}"])).metrics
    return kind, m["iterations_round4"], m["heading_spread"], m["fast.path_length"] - m["slow.path_length"]


def spread(values: list[float], digits: int = 3) -> str:
    """Median (p5-p95)."""
    p5, p50, p95 = np.percentile(values, [5, 50, 95])
    return f"{p50:.{digits}g} ({p5:.{digits}g}-{p95:.{digits}g})"


def main(seeds: int) -> None:
    with ProcessPoolExecutor(2) as pool:
        rows = list(pool.map(lloyd, [(kind, s) for kind in LLOYD for s in range(seeds)]))
        talks = list(pool.map(consensus, [(kind, s) for kind in CONSENSUS for s in range(seeds)]))
    print("| cells | robots | formed | periods to form, median (p5-p95) | covered fraction | largest hole, "
          "m^2 | H_P rose (runs) | final H_P, m^4 |")
    print("|---|---|---|---|---|---|---|---|")
    for kind in LLOYD:
        mine = [r for r in rows if r[0] == kind]
        formed = [r[1] for r in mine if r[1] is not None]
        print(f"| `{kind[0]}` | {kind[1]} | {len(formed)}/{len(mine)} | "
              f"{spread(formed) if formed else '-'} | {spread([r[2] for r in mine])} | "
              f"{spread([r[3] for r in mine])} | "
              f"{sum(r[4] for r in mine)}/{len(mine)} | {spread([r[5] for r in mine], 4)} |")
    print()
    print("| team | agreed (round4) | iterations, median (p5-p95) | final heading spread, rad | fast team's "
          "lead in path length, m |")
    print("|---|---|---|---|---|")
    for kind in CONSENSUS:
        mine = [r for r in talks if r[0] == kind]
        agreed = [r[1] for r in mine if r[1] is not None]
        print(f"| {kind} | {len(agreed)}/{len(mine)} | {spread(agreed) if agreed else '-'} | "
              f"{spread([r[2] for r in mine])} | {spread([r[3] for r in mine])} |")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 50)
