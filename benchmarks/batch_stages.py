"""What each stage costs a batch: seeds in lockstep against the same seeds one at a time.

Scenario: `sweep_line` (ideal robots, 6 of them, 200 periods), as shipped and
with one stage added each: links lost at random (`network.dropout = 0.1`),
position and heading noise (0.01 m, 0.01 rad), a range sensor (16 rays to
2 m with 0.01 m noise), a delayed and rounded channel (`delay = 2`,
`bits = 10`), the safety layer (clearance 0.05 m), the avoidance layer
(0.5 m, on 16 rays to 2 m), and links lost by distance (`network.loss =
"distance"`, half at 1.5 m, fade 0.2 m). Whole runs are timed (set-up,
loop and metrics), per world: 64 seeds as one `Batch` against 16 single
runs, in interleaved rounds in one process. A second table does the same
for two shipped worlds of other stages: `consensus_two_cliques` (a fixed
network, `[diagnostics] weight_matrices`: each world's SVD of its own
product) and `blanket_lloyd` (the law hears its Voronoi neighbours), 60 s
each.
No target of its own: a stage made once over the batch keeps about the
ratio of the world without it (issue 32, item 1).
Run: python -m benchmarks.batch_stages
"""

from __future__ import annotations

import time

from benchmarks.common import median_times, report
from sim2d import Batch, Simulation, load_world

STAGES = {
    "none": [],
    "dropout": ["network.dropout=0.1"],
    "noise": ["noise.position=0.01", "noise.heading=0.01"],
    "range sensor": ["robots.range_sensor={rays = 16, max_range = 2.0, noise = 0.01}"],
    "channel": ["network.delay=2", "network.bits=10"],
    "safety": ["safety={clearance = 0.05}"],
    "avoid": ["robots.range_sensor={rays = 16, max_range = 2.0}", "avoid={distance = 0.5}"],
    "loss by distance": ["network.loss=\"distance\"", "network.half_distance=1.5", "network.fade=0.2"],
}
BATCH, SINGLE = 64, 16


def per_world(world, batch: bool) -> float:
    """Seconds per world of whole runs: BATCH seeds in lockstep, or SINGLE seeds one at a time."""
    started = time.perf_counter()
    if batch:
        Batch(world, seeds=range(BATCH)).run()
    else:
        for seed in range(SINGLE):
            Simulation(world.with_seed(seed)).run()
    return (time.perf_counter() - started) / (BATCH if batch else SINGLE)


def ratios(worlds: list[tuple[str, object]]) -> list[list[object]]:
    """Per labelled world: ms per world in lockstep and alone, and their ratio (interleaved rounds)."""
    rows = []
    for label, world in worlds:
        lockstep, alone = median_times([lambda w=world: per_world(w, True),
                                        lambda w=world: per_world(w, False)])
        rows.append([label, 1e3 * lockstep, 1e3 * alone, alone / lockstep])
    return rows


def main() -> None:
    stages = [(stage, load_world("sweep_line", ["run.duration=200", *sets]))
              for stage, sets in STAGES.items()]
    report("batch_stages",
           f"sweep_line, ideal robots, 200 periods, whole runs per world: {BATCH} seeds as one Batch "
           f"against {SINGLE} one at a time; median of 3 interleaved rounds after a warm-up",
           ["stage", "lockstep ms/world", "alone ms/world", "ratio"], ratios(stages))
    shipped = [(name, load_world(name, ["run.duration=60"]))
               for name in ("consensus_two_cliques", "blanket_lloyd")]
    report("batch_stages_worlds",
           f"shipped worlds, 60 s, whole runs per world: {BATCH} seeds as one Batch against {SINGLE} one "
           "at a time; median of 3 interleaved rounds after a warm-up",
           ["world", "lockstep ms/world", "alone ms/world", "ratio"], ratios(shipped))


if __name__ == "__main__":
    main()
