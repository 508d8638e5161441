"""Agent-steps per second of sim2d's lockstep vector env beside VMAS on the CPU, 10 robots a world.

sim2d: `sim2d.envs.vector_env` on `sweep_line` with 10 `diff_drive` robots
(pymunk bodies with collisions, the wheel-speed drive law, neighbour
graphs, boundary and wall sensing, observations, rewards and everything
recorded for the task's metrics; episodes of 100 steps), normalised random
actions drawn beforehand, at two control periods: T = 1 s (the report's, 60 physics
steps of 1/60 s a step) and T = 0.1 s (6 steps of 1/60 s). VMAS
(`benchmarks/vmas.py`, its own virtual environment, PyTorch on one thread):
its `navigation` scenario and a differential-drive scenario with collisions
(VMAS's `DiffDrive` dynamics, 6 substeps of its 0.1 s step: 1/60 s), each
with 10 agents and random actions. 64 and 512 worlds, STEPS steps after one,
each simulator timing its own stepping loop, interleaved rounds.

Which columns are like for like: sim2d at T = 0.1 s beside VMAS's
differential drive (a step is 0.1 s simulated in 6 physics steps of
1/60 s in both, both integrate wheel-driven robots with collisions; VMAS's
robots are kinematic unicycles pushed apart by its collision forces and it
senses nothing, sim2d's are rigid bodies in Chipmunk under a drive law with
acceleration limits, and it senses and records). sim2d at T = 1 s beside
`navigation` is issue 32's figure; a sim2d step there is ten times the
simulated time and thirty times the physics steps of VMAS's.
Also reported: the share of sim2d's step its robots' physics takes (the
drive law and each world's pymunk space), which bounds what it can reach
with everything else free.
Targets (issue 32): sim2d >= 1x VMAS at 512 worlds and >= 3x at 64.
Run: python -m benchmarks.vmas_side_by_side [STEPS]
"""

from __future__ import annotations

import functools
import statistics
import sys
import time

import numpy as np

from benchmarks.common import median_times, report
from benchmarks.vmas import SCENARIOS, vmas_seconds
from sim2d.envs import vector_env
from sim2d.robots.diff_drive import DiffDrive

ROBOTS = 10
SIZES = (64, 512)
PERIODS = ("1.0", "0.1")  # sim2d's control periods (s)


def overrides(period: str) -> list[str]:
    """sweep_line with ROBOTS diff-drive robots at control period `period`, episodes of 100 periods
    (a batch's recording is allocated for the whole episode)."""
    return ["robots.model=diff_drive", f"robots.count={ROBOTS}", f"run.control_period={period}",
            f"run.duration={100 * float(period)}"]


def sim2d_stepper(period: str, envs: int, steps: int, physics: list[float]):
    """A function that resets a lockstep vector env of `envs` worlds and times `steps` steps of it,
    appending to `physics` the share of those seconds its robots' physics took."""
    vector = vector_env("sweep_line", envs, set=overrides(period))
    actions = np.random.default_rng(0).uniform(-1, 1, (steps, *vector.action_space.shape)).astype(np.float32)

    def timed() -> float:
        vector.reset(seed=0)
        vector.step(actions[0])
        with PhysicsClock() as clock:
            started = time.perf_counter()
            for a in actions:
                vector.step(a)
            seconds = time.perf_counter() - started
        physics.append(clock.seconds / seconds)
        return seconds
    return timed


class PhysicsClock:
    """Seconds spent in the robots' physics (`DiffDrive.step_physics`: the drive law and each world's
    pymunk space) while on, summed over every call."""

    def __init__(self) -> None:
        self.seconds = 0.0

    def __enter__(self) -> PhysicsClock:
        step = self.step = DiffDrive.step_physics

        def timed(model: DiffDrive, dt: float) -> None:
            started = time.perf_counter()
            step(model, dt)
            self.seconds += time.perf_counter() - started
        DiffDrive.step_physics = timed
        return self

    def __exit__(self, *exc: object) -> None:
        DiffDrive.step_physics = self.step


def main(steps: int = 40) -> None:
    rows = []
    for envs in SIZES:
        physics: dict[str, list[float]] = {period: [] for period in PERIODS}
        fns = [sim2d_stepper(period, envs, steps, physics[period]) for period in PERIODS]
        fns += [functools.partial(vmas_seconds, scenario, envs, ROBOTS, steps) for scenario in SCENARIOS]
        rate = dict(zip([*PERIODS, *SCENARIOS], (ROBOTS * envs * steps / t for t in median_times(fns)),
                        strict=True))
        rows.append([envs, rate["1.0"], statistics.median(physics["1.0"]), rate["navigation"],
                     rate["1.0"] / rate["navigation"], rate["0.1"], statistics.median(physics["0.1"]),
                     rate["diff_drive"], rate["0.1"] / rate["diff_drive"]])
    report("vmas_side_by_side",
           f"{ROBOTS} robots a world, {steps} steps of random actions after one, agent-steps/s, median of 3 "
           "interleaved rounds; sim2d: vector_env on sweep_line, diff_drive, at T = 1 s (60 physics steps) "
           "and T = 0.1 s (6 physics steps); VMAS on the CPU, one thread: navigation, and diff-drive agents "
           "with collisions at 6 substeps of its 0.1 s step",
           ["worlds", "sim2d T = 1 s", "physics share", "VMAS navigation", "ratio", "sim2d T = 0.1 s",
            "physics share", "VMAS diff drive", "ratio (like for like)"], rows)
    for envs, slow, share, navigation, ratio, _, _, _, like in rows:
        target = 3.0 if envs == 64 else 1.0
        print(f"{envs} worlds: sim2d / VMAS {like:.2f}x like for like, {ratio:.2f}x at T = 1 s beside "
              f"navigation (target >= {target:g}x; at T = 1 s the physics alone, {share:.0%} of sim2d's "
              f"step, would give {slow / share / navigation:.2f}x with the control period free)")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 40)
