"""The world's whole team as one Gymnasium agent: every robot's observation and action stacked.

The observation is each robot's (`sim2d.envs.observations`) stacked robot
by robot ((n, ...) per entry, or (n, size) when flat), the action (n, 2)
(`sim2d.envs.actions`), the reward the team's rewards summed. An episode
terminates when no robot is alive, and is truncated at the end of the run
or at a fault that ends it early (its message in the info's `"error"`).
Seeding is Gymnasium's (`sim2d.envs.team`). For single-agent learners and
`gymnasium.utils.env_checker.check_env`; `sim2d.envs.vector_env` runs
many of them in lockstep.
"""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium
import numpy as np

from sim2d.envs.team import RENDER_MODES, SEEDS, Team, rewards
from sim2d.sim.simulation import Simulation


class Sim2dCentralEnv(Team, gymnasium.Env):
    """A Gymnasium Env of a world's whole team (see the module docstring; options:
    `sim2d.envs.team.Team`)."""

    metadata: ClassVar[dict[str, Any]] = {"render_modes": RENDER_MODES, "render_fps": 10}

    def __init__(self, world: Any, **options: Any) -> None:
        Team.__init__(self, world, **options)
        n = self.world.team_size
        self.observation_space = self.observations.space(n)
        self.action_space = self.actions.space(n)
        self.sim: Simulation | None = None
        self.run_seed: int | None = None

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[Any, dict]:
        """Start an episode (`seed`, or the next one drawn); the stacked observation, and an info
        holding the run seed."""
        super().reset(seed=seed)  # Gymnasium's generator, seeded with `seed` (as next_start seeds one)
        self.run_seed = int(seed) if seed is not None else int(self.np_random.integers(SEEDS))
        self.sim = Simulation(self.world.with_seed(self.run_seed))
        obs = self.sim.reset()
        self.show_live()
        return self.observations.observe(obs.perception), {"seed": self.run_seed}

    def step(self, action: np.ndarray) -> tuple[Any, float, bool, bool, dict]:
        """One control period: the stacked observation, the summed reward, no robot alive, the end."""
        if self.sim is None or self.sim.ended:
            raise RuntimeError("the episode is over (or never began): call reset()")
        obs = self.sim.step(self.actions.command(action))
        self.show_live()
        alive = obs.perception.alive.any()
        info = {"seed": self.run_seed, "status": self.sim.status}
        if self.sim.error is not None:
            info["error"] = self.sim.error
        return (self.observations.observe(obs.perception), float(rewards(obs).sum()), not alive,
                bool(self.sim.ended and alive), info)


def central_env(world: Any, **options: Any) -> Sim2dCentralEnv:
    """A Gymnasium Env of the whole team over `world`: a World, a shipped world's name or a path, with
    `set=["key=value", ...]` overrides and the options of `sim2d.envs.team.Team`."""
    return Sim2dCentralEnv(world, **options)
