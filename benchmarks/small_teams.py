"""World-steps per second of small teams: seeds in lockstep against the same seeds one at a time.

Scenario: `sweep_line` on `diff_drive` (6 robots, T = 1 s, dt = 1/60 s, 200
periods), seeds 0..63. One at a time: `Simulation(world with seed s).run()`
for each seed. In lockstep: `Batch(world, seeds=...)` over the same 64
seeds in chunks of B = 4, 16, 32 and 64. Whole runs are timed (set-up,
loop and metrics), in one process, in interleaved rounds. A second part
runs 256 worlds of `sweep_arbitrary` on `diff_drive` in lockstep, to the
end, in a fresh process and reports its peak RSS.
It also times pymunk's own calls per world and physics step (read, write,
step of each space, nothing else), which bounds what any lockstep of
separate spaces can gain, the lockstep's physics alone (the drive law and
those calls, no control period), and one world's physics step alone with
the drive law compiled and in numpy (issue 12, item 4).
Targets: B = 64 >= 10x one at a time (issue 12); 256 worlds < 2 GiB.
Run: python -m benchmarks.small_teams
"""

from __future__ import annotations

import json
import subprocess
import sys
import time

from benchmarks.common import median_times, report
from sim2d import Batch, Simulation, load_world
from tests.drive_reference import numpy_drive

SEEDS = list(range(64))
CHUNKS = (4, 16, 32, 64)
PERIODS = 200


def one_at_a_time(world) -> float:
    started = time.perf_counter()
    for seed in SEEDS:
        Simulation(world.with_seed(seed)).run()
    return time.perf_counter() - started


def lockstep(world, chunk: int) -> float:
    started = time.perf_counter()
    for i in range(0, len(SEEDS), chunk):
        Batch(world, seeds=SEEDS[i:i + chunk]).run()
    return time.perf_counter() - started


def pymunk_floor(world) -> float:
    """Seconds per world-step of the pymunk calls alone that lockstep makes for each of 64 worlds
    (bulk read, bulk write, step), with no drive law and no control period: what no batch of
    separate spaces can go below."""
    sim = Batch(world, seeds=SEEDS)
    sim.reset()
    io = sim.model._io
    dt = world.run.control_period / world.run.substeps
    steps = 600
    started = time.perf_counter()
    for _ in range(steps):
        io.read()
        io.write_and_step(dt)
    return (time.perf_counter() - started) / (steps * len(SEEDS))


def lockstep_physics(world) -> float:
    """Seconds per world-step of the 64 worlds' physics in lockstep alone (the drive law once over
    all robots, then each space's read, write and step; no control period): the batch's cost if
    everything a period does besides moving the robots were free."""
    sim = Batch(world, seeds=SEEDS)
    sim.reset()
    dt = world.run.control_period / world.run.substeps
    steps = 600
    started = time.perf_counter()
    for _ in range(steps):
        sim.model.step_physics(dt)
    return (time.perf_counter() - started) / (steps * len(SEEDS))


def physics_step_alone(world) -> dict[str, float]:
    """Seconds per physics step of one world alone (best of 15 rounds of 200 steps, interleaved):
    `step_physics` with the compiled drive law, the same with the law in numpy
    (tests/drive_reference.py, as it ran before it was compiled), and pymunk's own calls."""
    sim = Simulation(world)
    sim.reset()
    model = sim.model
    dt = world.run.control_period / world.run.substeps
    io = model._io

    def in_numpy(dt: float) -> None:
        model._read_bodies()
        model._write[...] = numpy_drive(model, dt)
        io.write_and_step(dt)

    def pymunk_calls(dt: float) -> None:
        io.read()
        io.write_and_step(dt)

    steps = {"compiled": model.step_physics, "numpy": in_numpy, "pymunk's calls": pymunk_calls}
    best = dict.fromkeys(steps, float("inf"))
    for _ in range(15):
        for name, step in steps.items():
            started = time.perf_counter()
            for _ in range(200):
                step(dt)
            best[name] = min(best[name], (time.perf_counter() - started) / 200)
    return best


def peak_rss_of_256_worlds() -> tuple[float, float]:
    """Peak RSS (MiB) and wall time (s) of 256 worlds of sweep_arbitrary on diff_drive, to the end."""
    code = ("import json, time\n"
            "from benchmarks.common import peak_rss_mib\n"
            "from sim2d import Batch, load_world\n"
            "w = load_world('sweep_arbitrary', ['robots.model=diff_drive'])\n"
            "t = time.perf_counter()\n"
            "results = Batch(w, seeds=range(256)).run()\n"
            "assert len(results) == 256\n"
            "print(json.dumps([peak_rss_mib(),"
            " time.perf_counter() - t]))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    rss, seconds = json.loads(out.stdout.strip().splitlines()[-1])
    return rss, seconds


def main() -> None:
    world = load_world("sweep_line", ["robots.model=diff_drive", f"run.duration={PERIODS}"])
    steps = len(SEEDS) * PERIODS * world.run.substeps
    times = median_times([lambda: one_at_a_time(world),
                          *(lambda c=c: lockstep(world, c) for c in CHUNKS)], repeats=1)
    rows = [["one at a time", steps / times[0], 1.0]]
    rows += [[f"lockstep, B = {c}", steps / t, times[0] / t] for c, t in zip(CHUNKS, times[1:], strict=True)]
    report("small_teams",
           f"sweep_line on diff_drive (6 robots), {PERIODS} periods of 60 physics steps, seeds "
           "0..63; whole runs; one round after a warm-up round, interleaved",
           ["how", "world-steps/s", "ratio"], rows)
    ratio = rows[-1][2]
    print(f"target B = 64 >= 10x one at a time: {'met' if ratio >= 10 else 'NOT met'} ({ratio:.2f}x)")
    floor = pymunk_floor(world)
    alone = times[0] / steps
    physics = lockstep_physics(world)
    print(f"pymunk's own calls per world and physics step: {floor * 1e6:.1f} us; the lockstep's "
          f"physics alone (drive law and pymunk): {physics * 1e6:.1f} us; one at a time, a world-step "
          f"costs {alone * 1e6:.1f} us in all: no lockstep of separate spaces passes "
          f"{alone / floor:.1f}x, nor this one {alone / physics:.1f}x with its control periods free")
    step_alone = physics_step_alone(world)
    print("one world alone, per physics step: " + ", ".join(
        f"{name} {seconds * 1e6:.1f} us" for name, seconds in step_alone.items()))
    rss, seconds = peak_rss_of_256_worlds()
    print(f"256 worlds of sweep_arbitrary on diff_drive in lockstep: peak RSS {rss:.0f} MiB, "
          f"{seconds:.0f} s; target < 2048 MiB: {'met' if rss < 2048 else 'NOT met'}")


if __name__ == "__main__":
    main()
