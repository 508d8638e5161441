"""Env-steps per second of the lockstep vector env against a SyncVectorEnv of central envs.

Scenario: `sweep_line` (6 robots) on `diff_drive` and on `ideal_unicycle`,
64 and 512 sub-envs, normalised random actions drawn beforehand (the same
for both), STEPS steps after a reset (set-up out of the figure), no
episode ending inside them. The reference is Gymnasium's `SyncVectorEnv`
of `sim2d.envs.central_env`s (`gymnasium.make_vec(..., vectorization_mode=
"sync")`), the form `vector_env` had before issue 29: each sub-env its own
`Simulation`, stepped one after another. Target (issue 29): >= 10x at 64.

VMAS beside the lockstep: benchmarks/vmas_side_by_side.py.
Run: python -m benchmarks.vector_env [STEPS]
"""

from __future__ import annotations

import sys
import time

import gymnasium
import numpy as np

from benchmarks.common import median_times, report
from sim2d.envs import ENV_ID

MODELS = ("diff_drive", "ideal_unicycle")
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
        times = median_times([stepper(mode, model, envs, steps) for model in MODELS for mode in MODES],
                             repeats=3)
        for i, model in enumerate(MODELS):
            native, sync = times[2 * i], times[2 * i + 1]
            rows.append([model, envs, envs * steps / native, envs * steps / sync, sync / native])
    report("vector_env", f"sweep_line (6 robots), {steps} steps of random normalised actions after a "
           "reset; env-steps/s of vector_env (lockstep) and of a SyncVectorEnv of central envs; median of "
           "3 interleaved rounds",
           ["model", "sub-envs", "lockstep env-steps/s", "sync env-steps/s", "lockstep / sync"], rows)
    for model, envs, _, _, ratio, *_ in rows:
        if envs == 64:
            print(f"{model} at 64 sub-envs: {ratio:.2f}x the SyncVectorEnv (target >= 10)")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 40)
