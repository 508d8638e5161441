"""Robot-physics-steps per second: sim2d's full loop against a bare pymunk loop.

Scenario: N diff-drive discs (r = 0.2 m) in a walled square of side 2 sqrt(N) m,
consensus controller, T = 0.5 s, dt = 1/60 s (30 physics steps per period).
The reference is a bare loop over the same bodies and the same drive
mechanism (body velocities set in bulk with pymunk's batch API, then
`space.step`), with no sensing, controller, drive law or recording: the limit.
Both are timed over periods 2..K, set-up and post-run metrics excluded.
Target (issue 2): ratio >= 0.5 at N = 1000. Run: python benchmarks/physics_step_rate.py
"""

from __future__ import annotations

import math
import time

import numpy as np
from pymunk import batch

from benchmarks.common import median_times, report
from robots.diff_drive import DiffDrive
from sim2d.engine import check_deployment, robot_spec, simulate
from sim2d.geometry import world_walls
from sim2d.loading import validate_world
from sim2d.space import build_space

PERIODS = 40
SUBSTEPS = 30


def world_for(n: int):
    side = 2.0 * math.sqrt(n)
    doc = {
        "run": {"duration": PERIODS * 0.5, "control_period": 0.5, "physics_dt": 1 / 60},
        "arena": {"min": [0, 0], "max": [side, side]},
        "robots": {"count": n, "model": "diff_drive", "radius": 0.2, "wheel_base": 0.3,
                   "comm_range": 1.4, "speed": 0.5, "v_max": 0.8, "w_max": 1.5,
                   "deploy": {"region": [[0.3, 0.3], [side - 0.3, 0.3], [side - 0.3, side - 0.3],
                                         [0.3, side - 0.3]]}},
        "controller": {"name": "consensus", "rule": "vicsek"},
    }
    return validate_world(doc, f"bench-{n}")


def sim2d_loop(world) -> float:
    """Wall time of sim2d's run loop from the end of period 1 to the end of the run (s).

    Timed through the progress callback, so that set-up (deployment, body
    creation) and the metrics after the run stay out of the figure, as they
    stay out of the bare loop's.
    """
    stamps: list[float] = []
    simulate(world, progress=lambda k: stamps.append(time.perf_counter()))
    return stamps[-1] - stamps[0]


def bare_loop(world) -> float:
    """Wall time of stepping the same bodies (velocities set in bulk) over PERIODS - 1 periods (s)."""
    poses = check_deployment(world)
    space = build_space(world_walls(world))
    DiffDrive(robot_spec(world), poses, space)  # adds the same bodies and shapes
    fields = batch.BodyFields.VELOCITY | batch.BodyFields.ANGULAR_VELOCITY
    read = batch.Buffer()
    batch.get_space_bodies(space, fields, read)
    values = np.frombuffer(read.float_buf(), dtype=np.float64).copy().reshape(-1, 3)
    n = len(poses)
    values[:n, 0] = 0.5 * np.cos(poses[:, 2])
    values[:n, 1] = 0.5 * np.sin(poses[:, 2])
    values[:n, 2] = 0.1
    buf = batch.Buffer()
    buf.set_float_buf(values.reshape(-1))
    dt = world.run.control_period / SUBSTEPS
    for _ in range(SUBSTEPS):  # period 1, untimed like sim2d's
        batch.set_space_bodies(space, fields, buf)
        space.step(dt)
    start = time.perf_counter()
    for _ in range((PERIODS - 1) * SUBSTEPS):
        batch.set_space_bodies(space, fields, buf)
        space.step(dt)
    return time.perf_counter() - start


def main() -> None:
    rows = []
    for n in (10, 100, 1000):
        world = world_for(n)
        steps = n * (PERIODS - 1) * SUBSTEPS
        t_sim, t_bare = median_times([lambda w=world: sim2d_loop(w), lambda w=world: bare_loop(w)],
                                     repeats=5)
        rows.append([n, steps / t_sim, steps / t_bare, t_bare / t_sim])
    report("physics_step_rate",
           f"diff_drive consensus (vicsek), T = 0.5 s, dt = 1/60 s, {PERIODS} periods; "
           "median of 5 interleaved rounds after a warm-up",
           ["N", "sim2d robot-steps/s", "bare robot-steps/s", "ratio"], rows)
    ratio = rows[-1][3]
    print(f"target ratio >= 0.5 at N = 1000: {'met' if ratio >= 0.5 else 'NOT met'} ({ratio:.2f})")


if __name__ == "__main__":
    main()
