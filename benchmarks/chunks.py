"""Seconds per world-step of a large physical batch's physics as one model and in chunks of worlds.

Scenario: `sweep_line` with 10 `diff_drive` robots a world, 512 worlds in
one `Batch` (and 256 worlds of 6 robots), every
robot held at a random speed and turn rate; one control period of 60
physics steps of 1/60 s (`model.advance`), best of 5 interleaved rounds,
for the whole batch as one model and for chunks of CHUNK robots
(`sim2d.sim.simulation.CHUNK_ROBOTS`, 512 as shipped), every batch built
before any is timed, the one model last.
Target: none; the shipped chunk size is the one this picks.
Run: python -m benchmarks.chunks
"""

from __future__ import annotations

import time

import numpy as np

from benchmarks.common import report
from sim2d import Batch, load_world
from sim2d.sim import simulation
from sim2d.types import Command

CHUNKS = (80, 160, 320, 512, 640, 1280, None)  # robots a model drives at most; None: one model for all
ROUNDS = 5


def seconds_per_world_step(worlds: int, robots: int) -> dict[int | None, float]:
    """Best seconds per world and physics step of each chunk size's batch over one period."""
    world = load_world("sweep_line", ["robots.model=diff_drive", f"robots.count={robots}"])
    n = worlds * robots
    rng = np.random.default_rng(0)
    command = Command(speed=rng.uniform(0.0, 0.5, n), heading=None, turn_rate=rng.uniform(-1.0, 1.0, n))
    alive = np.ones(n, dtype=bool)
    shipped, batches = simulation.CHUNK_ROBOTS, {}
    try:
        for chunk in CHUNKS:
            simulation.CHUNK_ROBOTS = chunk or n
            batches[chunk] = Batch(world, seeds=range(worlds))
            batches[chunk].reset()
    finally:
        simulation.CHUNK_ROBOTS = shipped
    best = dict.fromkeys(CHUNKS, np.inf)
    for _ in range(ROUNDS):
        for chunk, batch in batches.items():
            started = time.perf_counter()
            batch.model.advance(command, alive, world.run.control_period, world.run.substeps)
            best[chunk] = min(best[chunk], (time.perf_counter() - started) / (world.run.substeps * worlds))
    return best


def main() -> None:
    rows = []
    for worlds, robots in ((512, 10), (256, 6)):
        best = seconds_per_world_step(worlds, robots)
        rows += [[worlds, robots, "one model" if chunk is None else chunk, seconds * 1e6,
                  best[None] / seconds] for chunk, seconds in best.items()]
    report("chunks", f"sweep_line on diff_drive, random held commands, one period of 60 physics steps, "
           f"best of {ROUNDS} interleaved rounds",
           ["worlds", "robots", "chunk (robots)", "us per world-step", "speed-up"], rows)


if __name__ == "__main__":
    main()
