"""Env-steps per second of the lockstep vector env against a SyncVectorEnv of central envs.

Scenario: `sweep_line` (6 robots) on `diff_drive` and on `ideal_unicycle`,
64 and 512 sub-envs, normalised random actions drawn beforehand (the same
for both), STEPS steps after a reset (set-up out of the figure), no
episode ending inside them. The reference is Gymnasium's `SyncVectorEnv`
of `sim2d.envs.central_env`s (`gymnasium.make_vec(..., vectorization_mode=
"sync")`), the form `vector_env` had before issue 29: each sub-env its own
`Simulation`, stepped one after another. Target (issue 29): >= 10x at 64.

Beside them, VMAS on the CPU (`benchmarks/vmas.py`: its `navigation`
scenario, 6 agents with collisions, 12-ray lidar and goals, the same
number of worlds, random actions), as agent-steps per second. What differs:
VMAS's agents are holonomic point masses (2 physics substeps of its own
vectorised solver per step, force actions), sim2d's are `diff_drive`
bodies in pymunk (60 steps of 1/60 s per control period, a wheel-speed
drive law) or ideal unicycles (kinematic), with neighbour graphs,
boundary and wall sensing, recording for metrics; each simulator times
its own stepping loop.
Run: python -m benchmarks.vector_env [STEPS]
"""

from __future__ import annotations

import functools
import sys
import time

import gymnasium
import numpy as np

from benchmarks.common import median_times, report
from benchmarks.vmas import vmas_seconds
from sim2d.envs import ENV_ID

MODELS = ("diff_drive", "ideal_unicycle")
ROBOTS = 6  # sweep_line's team, and VMAS's agents
SIZES = (64, 512)
MODES = ("vector_entry_point", "sync")  # the lockstep vector env, the SyncVectorEnv


def stepper(mode: str, model: str, envs: int, steps: int):
    """A function that resets a vector env of `envs` sub-envs and times `steps` steps of it."""
    vector = gymnasium.make_vec(ENV_ID, num_envs=envs, vectorization_mode=mode, world="sweep_line",
                                set=[f"robots.model={model}"])
    actions = np.random.default_rng(0).uniform(-1, 1, (steps, *vector.action_space.shape)).astype(np.float32)

    def timed() -> float:
        vector.reset(seed=0)
        started = time.perf_counter()
        for a in actions:
            vector.step(a)
        return time.perf_counter() - started
    return timed


def main(steps: int = 40) -> None:
    rows = []
    for envs in SIZES:
        fns = [stepper(mode, model, envs, steps) for model in MODELS for mode in MODES]
        times = median_times([*fns, functools.partial(vmas_seconds, envs, steps)], repeats=3)
        vmas = ROBOTS * envs * steps / times[-1]
        for i, model in enumerate(MODELS):
            native, sync = times[2 * i], times[2 * i + 1]
            rows.append([model, envs, envs * steps / native, envs * steps / sync, sync / native,
                         ROBOTS * envs * steps / native, vmas, ROBOTS * envs * steps / native / vmas])
    report("vector_env", f"sweep_line ({ROBOTS} robots), {steps} steps of random normalised actions after "
           "a reset; env-steps/s of vector_env (lockstep) and of a SyncVectorEnv of central envs; "
           "agent-steps/s of the lockstep and of VMAS navigation (6 agents, CPU, one thread); median of 3 "
           "interleaved rounds",
           ["model", "sub-envs", "lockstep env-steps/s", "sync env-steps/s", "lockstep / sync",
            "lockstep agent-steps/s", "VMAS agent-steps/s", "lockstep / VMAS"], rows)
    for model, envs, _, _, ratio, *_ in rows:
        if envs == 64:
            print(f"{model} at 64 sub-envs: {ratio:.1f}x the SyncVectorEnv (target >= 10)")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 40)
