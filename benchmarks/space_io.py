"""One world-step of bulk body I/O: pymunk's public batch calls against sim2d.chipmunk.SpaceIO.

Per physics step a robot model reads every body (angle, position, velocity, angular velocity),
writes their velocities and steps the space. For a world of 6 robots (a lockstep batch pays this
once per world per physics step) this times the public `pymunk.batch.get_space_bodies`,
`set_space_bodies` and `Space.step` against `SpaceIO`'s direct C calls, interleaved rounds.
"""

from __future__ import annotations

import time

import numpy as np
import pymunk
from pymunk import batch

from benchmarks.common import median_times, report
from sim2d.chipmunk import SpaceIO

FIELDS = batch.BodyFields
READ = FIELDS.ANGLE | FIELDS.POSITION | FIELDS.VELOCITY | FIELDS.ANGULAR_VELOCITY
WRITE = FIELDS.VELOCITY | FIELDS.ANGULAR_VELOCITY
ROBOTS, STEPS = 6, 20_000


def space() -> pymunk.Space:
    """6 discs in a row, apart."""
    out = pymunk.Space()
    for i in range(ROBOTS):
        body = pymunk.Body(1.0, 1.0)
        body.position = (float(i), 0.0)
        out.add(body, pymunk.Circle(body, 0.15))
    return out


def public() -> float:
    """Seconds per world-step through pymunk's public calls."""
    world, read, write = space(), batch.Buffer(), batch.Buffer()
    velocities = np.zeros(3 * ROBOTS)
    started = time.perf_counter()
    for _ in range(STEPS):
        read.clear()
        batch.get_space_bodies(world, READ, read)
        write.set_float_buf(velocities)
        batch.set_space_bodies(world, WRITE, write)
        world.step(1 / 60)
    return (time.perf_counter() - started) / STEPS


def direct() -> float:
    """Seconds per world-step through SpaceIO."""
    world = space()
    io = SpaceIO([world], READ, [np.zeros((ROBOTS + 1, 6))], WRITE, [np.zeros((ROBOTS, 3))])
    started = time.perf_counter()
    for _ in range(STEPS):
        io.read()
        io.write_and_step(1 / 60)
    return (time.perf_counter() - started) / STEPS


def main() -> None:
    public_s, direct_s = median_times([public, direct], repeats=5)
    report("space_io", f"one world-step (read, write, step) of {ROBOTS} robots, {STEPS:,} steps a round",
           ["path", "us per world-step", "vs public"],
           [["pymunk.batch + Space.step", 1e6 * public_s, 1.0],
            ["SpaceIO", 1e6 * direct_s, public_s / direct_s]])
    print(f"SpaceIO is {public_s / direct_s:.2f}x the public calls: "
          f"{'kept' if direct_s < public_s else 'the public calls would do'}")


if __name__ == "__main__":
    main()
