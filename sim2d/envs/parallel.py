"""The world as a PettingZoo `ParallelEnv`: one agent per robot, every agent's action in one period.

Agents are "robot_0", "robot_1", ... in team order; `agents` holds the
robots alive this period (a robot that joins later becomes an agent when it
joins; a failed one is terminated). Each agent observes what its robot
senses (`sim2d.envs.observations`) and acts as its robot's command
(`sim2d.envs.actions`); an agent whose action is missing holds still. Its
reward comes from the task (`sim2d.envs.team.rewards`). The end of the run
truncates every agent; a fault that ends the run early (a join onto
another robot, say) truncates them too, its message in each info's
`"error"`.

PettingZoo's parallel API is one environment: a step takes the actions of
all its agents at once, and sim2d moves them in one control period (one
call of the robot model over the whole team). It has no batch of
environments; for many worlds at once, `sim2d.envs.vector_env` (each
sub-environment the whole team) runs them in lockstep.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from sim2d.envs.team import RENDER_MODES, Team, next_start, rewards
from sim2d.sim.simulation import Observation, Simulation


class Sim2dParallelEnv(Team, ParallelEnv):
    """A PettingZoo parallel environment over a world (see the module docstring; options:
    `sim2d.envs.team.Team`)."""

    metadata: ClassVar[dict[str, Any]] = {"name": "sim2d_v1", "render_modes": RENDER_MODES,
                                          "is_parallelizable": True}

    def __init__(self, world: Any, **options: Any) -> None:
        Team.__init__(self, world, **options)
        self.possible_agents = [f"robot_{i}" for i in range(self.world.team_size)]
        self._index = {agent: i for i, agent in enumerate(self.possible_agents)}
        self.agents: list[str] = []
        self._observation_space = self.observations.space()
        self._action_space = self.actions.space()
        self._rng: np.random.Generator | None = None
        self.sim: Simulation | None = None
        self.run_seed: int | None = None

    def observation_space(self, agent: str) -> spaces.Space:
        """Every agent's observation space (`sim2d.envs.observations`)."""
        return self._observation_space

    def action_space(self, agent: str) -> spaces.Box:
        """Every agent's action space (`sim2d.envs.actions`)."""
        return self._action_space

    def _alive(self, obs: Observation) -> list[str]:
        return [a for a, here in zip(self.possible_agents, obs.perception.alive, strict=True) if here]

    def _split(self, rows: Any, agents: list[str]) -> dict[str, Any]:
        if isinstance(rows, dict):
            return {a: {key: value[self._index[a]] for key, value in rows.items()} for a in agents}
        return {a: rows[self._index[a]] for a in agents}

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        """Start an episode (`sim2d.envs.team`: `seed`, or the next one drawn); the alive agents'
        observations, and infos holding the run seed."""
        self._rng, self.run_seed = next_start(self._rng, seed)
        self.sim = Simulation(self.world.with_seed(self.run_seed))
        obs = self.sim.reset()
        self.show_live()
        self.agents = self._alive(obs)
        return (self._split(self.observations.observe(obs.perception), self.agents),
                {a: {"seed": self.run_seed} for a in self.agents})

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        """One control period with every agent's action (a missing agent holds still)."""
        if self.sim is None or not self.agents:
            raise RuntimeError("the episode is over (or never began): call reset()")
        heading = self.sim.observation.perception.heading
        team = self.actions.still(heading)
        for agent, act in actions.items():
            team[self._index[agent]] = act
        before = self.agents
        obs = self.sim.step(self.actions.command(team, self.possible_agents))
        self.show_live()
        reward = rewards(obs)
        alive, ended = obs.perception.alive, self.sim.ended
        error = self.sim.error
        self.agents = [] if ended else self._alive(obs)
        info = {"seed": self.run_seed} if error is None else {"seed": self.run_seed, "error": error}
        return (self._split(self.observations.observe(obs.perception), before),
                {a: float(reward[self._index[a]]) for a in before},
                {a: not alive[self._index[a]] for a in before},  # a failed robot is terminated
                {a: bool(ended and alive[self._index[a]]) for a in before},  # the run's end truncates
                {a: dict(info) for a in before})


def parallel_env(world: Any, **options: Any) -> Sim2dParallelEnv:
    """A PettingZoo ParallelEnv over `world`: a World, a shipped world's name or a path, with
    `set=["key=value", ...]` overrides and the options of `sim2d.envs.team.Team`."""
    return Sim2dParallelEnv(world, **options)
