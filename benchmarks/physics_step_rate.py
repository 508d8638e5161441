"""Robot-physics-steps per second: sim2d's full loop against a bare pymunk loop.

Scenario: N diff-drive discs (r = 0.2 m) deployed at random in a square of side
2 sqrt(N) m, inside walls far enough away that no robot reaches them in the run
(the walls are there, but neither loop pays for wall contacts: those would
depend on where each controller sends the team, not on the loop's overhead);
Vicsek consensus, T = 0.5 s, dt = 1/60 s (30 physics steps per period).
The reference is a bare loop over the same bodies and the same drive
mechanism (body velocities set in bulk with pymunk's batch API, then
`space.step`) replaying the commands sim2d recorded, with no sensing,
controller, drive law or recording: the limit.
Both are timed over periods 2..K, set-up and post-run metrics excluded.
Targets: ratio >= 0.5 at N = 100 (issue 12), >= 0.7 at N = 1000 and 5000 (issue 32; 0.5 in issues 2
and 7).
Run: python -m benchmarks.physics_step_rate
"""

from __future__ import annotations

import math
import time

import numpy as np
from pymunk import batch

from benchmarks.common import median_times, report, timed_run
from sim2d.robots.diff_drive import DiffDrive
from sim2d.sim.simulation import initial_poses, robot_spec, run_rngs
from sim2d.sim.space import build_space
from sim2d.world.geometry import world_walls
from sim2d.world.loading import validate_world

PERIODS = 40
SUBSTEPS = 30
TARGETS = {100: 0.5, 1000: 0.7, 5000: 0.7}


V_MAX = 0.8


def world_for(n: int):
    """The benchmark world for N robots."""
    side = 2.0 * math.sqrt(n)
    margin = V_MAX * PERIODS * 0.5 + 1.0  # farther than any robot can drive in the run
    doc = {
        "run": {"duration": PERIODS * 0.5, "control_period": 0.5, "physics_dt": 1 / 60},
        "arena": {"min": [-margin, -margin], "max": [side + margin, side + margin]},
        "robots": {"count": n, "model": "diff_drive", "radius": 0.2, "wheel_base": 0.3,
                   "comm_range": 1.4, "speed": 0.5, "v_max": V_MAX, "w_max": 1.5,
                   "deploy": {"region": [[0, 0], [side, 0], [side, side], [0, side]]}},
        "controller": {"name": "consensus", "rule": "vicsek"},
    }
    return validate_world(doc, f"bench-{n}")


def sim2d_loop(world) -> tuple[float, np.ndarray, np.ndarray]:
    """Wall time (s) of sim2d's run loop over periods 2..K (set-up and metrics excluded, as they
    are from the bare loop's), and the commands it recorded."""
    seconds, _, result = timed_run(world)
    return seconds, result.trajectory.command_speed, result.trajectory.command_heading


def bare_loop(world, speed: np.ndarray, heading: np.ndarray) -> float:
    """Wall time (s) of replaying sim2d's commands on the same bodies over periods 2..K.

    Each period the commanded velocity v u(theta) of every robot goes into one
    buffer, written to all bodies in bulk before every physics step: no
    sensing, controller, drive law or recording. The robots follow nearly the
    paths of the sim2d run, so both loops meet nearly the same contacts.
    """
    poses = initial_poses(world, run_rngs(world)[0])
    space = build_space(world_walls(world))
    DiffDrive(robot_spec(world), poses, space)  # adds the same bodies and shapes
    fields = batch.BodyFields.VELOCITY | batch.BodyFields.ANGULAR_VELOCITY
    read = batch.Buffer()
    batch.get_space_bodies(space, fields, read)
    values = np.frombuffer(read.float_buf(), dtype=np.float64).copy().reshape(-1, 3)
    buf = batch.Buffer()
    buf.set_float_buf(values.reshape(-1))
    n = len(poses)
    dt = world.run.control_period / SUBSTEPS
    start = 0.0
    for k in range(PERIODS):
        if k == 1:  # period 0 untimed, like sim2d's
            start = time.perf_counter()
        values[:n, 0] = speed[k] * np.cos(heading[k])
        values[:n, 1] = speed[k] * np.sin(heading[k])
        for _ in range(SUBSTEPS):
            batch.set_space_bodies(space, fields, buf)
            space.step(dt)
    return time.perf_counter() - start


def main() -> None:
    rows = []
    for n in TARGETS:
        world = world_for(n)
        steps = n * (PERIODS - 1) * SUBSTEPS
        _, speed, heading = sim2d_loop(world)  # the commands the bare loop replays
        t_sim, t_bare = median_times(
            [lambda w=world: sim2d_loop(w)[0],
             lambda w=world, s=speed, h=heading: bare_loop(w, s, h)],
            repeats=5,
        )
        rows.append([n, steps / t_sim, steps / t_bare, t_bare / t_sim])
    report("physics_step_rate",
           f"diff_drive Vicsek consensus, T = 0.5 s, dt = 1/60 s, {PERIODS} periods, bare loop "
           "replaying sim2d's commands; median of 5 interleaved rounds after a warm-up",
           ["N", "sim2d robot-steps/s", "bare robot-steps/s", "ratio"], rows)
    for n, *_, ratio in rows:
        target = TARGETS[n]
        print(f"target ratio >= {target} at N = {n}: {'met' if ratio >= target else 'NOT met'} ({ratio:.2f})")


if __name__ == "__main__":
    main()
