"""Learning environments over any world: a PettingZoo `ParallelEnv`, a Gymnasium `Env`, a `VectorEnv`.

An optional extra (`pip install -e '.[rl]'`): PettingZoo and Gymnasium are
imported here only.

- `parallel_env(world)`: one agent per robot (`sim2d.envs.parallel`);
- `central_env(world)`: the whole team as one agent (`sim2d.envs.central`);
- `vector_env(world, num_envs)`: many central envs in lockstep
  (`sim2d.envs.vector`).

Each takes a World, a shipped world's name or a path, `set=["key=value",
...]` overrides and `plugins`, and the options every environment shares
(`sim2d.envs.team.Team`): `action` ("turn_rate" or "heading") and `units`
("normalised" or "physical", `sim2d.envs.actions`); `neighbours` (slots of
an observation), `flat` (one vector per robot) and `dtype` (float32 or
float64) of the observations (`sim2d.envs.observations`); `render_mode`
("rgb_array": the frames `sim2d render` draws; "human": the live page,
`sim2d.live.watch`). Episodes are seeded as
Gymnasium defines it, each reset a new start (`sim2d.envs.team`).

Importing `sim2d.envs` registers the team env with Gymnasium as
`"sim2d/Team-v1"`: `gymnasium.make("sim2d/Team-v1", world="sweep_line")`,
and `gymnasium.make_vec("sim2d/Team-v1", num_envs=64,
vectorization_mode="vector_entry_point", world="sweep_line")` for the
lockstep vector env.
docs/learning.md shows them at work, a policy trained on a shipped task
included.
"""

from __future__ import annotations

try:
    import gymnasium
    import pettingzoo  # noqa: F401
except ImportError as exc:  # pragma: no cover - the extra is missing
    raise ImportError("sim2d.envs needs the rl extra: pip install -e '.[rl]'") from exc

from sim2d.envs.actions import ActionLayout
from sim2d.envs.central import Sim2dCentralEnv, central_env
from sim2d.envs.observations import ObservationLayout
from sim2d.envs.parallel import Sim2dParallelEnv, parallel_env
from sim2d.envs.team import rewards
from sim2d.envs.vector import Sim2dVectorEnv, vector_env

ENV_ID = "sim2d/Team-v1"
if ENV_ID not in gymnasium.registry:
    gymnasium.register(ENV_ID, entry_point="sim2d.envs.central:Sim2dCentralEnv",
                       vector_entry_point="sim2d.envs.vector:Sim2dVectorEnv")

__all__ = ["ENV_ID", "ActionLayout", "ObservationLayout", "Sim2dCentralEnv", "Sim2dParallelEnv",
           "Sim2dVectorEnv", "central_env", "parallel_env", "rewards", "vector_env"]
