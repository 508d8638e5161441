"""Many copies of a world as one Gymnasium `VectorEnv`, stepped in lockstep.

Each sub-environment is `sim2d.envs.central_env`'s episode (the whole team as
one agent: stacked observations, (n, 2) actions, the summed reward). The
sub-environments run as the worlds of one `Batch(world, seeds=...)`:
one step of every sub-environment is one control period of the batch (the
robot model moves every world's robots in one call, the graphs and sensors
are computed over all of them, the observations are built in one pass),
and each sub-environment's episode equals, bit for bit, the central env's
episode of the same run seed with the same actions.

Seeds: `reset(seed=s)` gives sub-environment i the run seed drawn from the
i-th child of `numpy.random.SeedSequence(s).spawn(num_envs)`; a list gives
each its own; then each sub-environment draws its next episodes' seeds
from its own generator, as a central env does (`sim2d.envs.team`).
`infos["seed"]` holds every sub-environment's current run seed.

Autoreset is Gymnasium's next-step mode (`metadata["autoreset_mode"]`): the
step after a sub-environment terminates or is truncated resets it, ignoring
its action, and returns its first observation with reward 0. Every episode
of a world has the same length and the same failure events, so the
sub-environments end together and reset together as a new batch. One that
ends early (a fault: a join onto another robot, a controller of a plugin
raising) starts again on its own, as a batch of its own, while the others
run on; such batches are stepped one after another, so a run of many
faults slows, but never changes, the rest. No `render_mode`: render a
central env of the episode's seed.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from sim2d.envs.team import Team, next_start, team_rewards
from sim2d.sim.simulation import Batch, Observation, Observations


class _Cohort:
    """Sub-environments whose episodes run as the worlds of one Simulation: `envs[b]` is the one world
    b serves (-1 once that one has started again elsewhere)."""

    def __init__(self, team: Team, envs: list[int], seeds: list[int]) -> None:
        self.envs = envs
        self.sim = Batch(team.world, seeds=seeds)
        self.observations: Observations = self.sim.reset()


class Sim2dVectorEnv(VectorEnv):
    """`num_envs` copies of a world's team in lockstep (see the module docstring; options:
    `sim2d.envs.team.Team`, without `render_mode`)."""

    metadata: ClassVar[dict[str, Any]] = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, world: Any, num_envs: int, **options: Any) -> None:
        if options.get("render_mode") is not None:
            raise ValueError("a vector env does not render: render a central_env of the episode's seed")
        if int(num_envs) < 1:
            raise ValueError(f"num_envs must be 1 or more, got {num_envs}")
        self.team = Team(world, **options)
        self.world = self.team.world
        self.num_envs = int(num_envs)
        n = self.world.team_size
        self.single_observation_space = self.team.observations.space(n)
        self.single_action_space = self.team.actions.space(n)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.run_seeds = np.zeros(self.num_envs, dtype=np.int64)
        self._rngs: list[np.random.Generator | None] = [None] * self.num_envs
        self._cohorts: list[_Cohort] = []
        self._ended = np.zeros(self.num_envs, dtype=bool)
        self._status = np.full(self.num_envs, "ok", dtype=object)
        self._error = np.full(self.num_envs, None, dtype=object)

    @property
    def batches(self) -> int:
        """How many lockstep batches the sub-environments run in now (1 unless some ended early)."""
        return len(self._cohorts)

    def reset(self, *, seed: int | list[int] | None = None, options: dict | None = None
              ) -> tuple[Any, dict[str, Any]]:
        """Start every sub-environment's episode (seeds: see the module docstring)."""
        if seed is None:
            seeds = [None] * self.num_envs
        elif isinstance(seed, int | np.integer):
            children = np.random.SeedSequence(int(seed)).spawn(self.num_envs)
            seeds = [int(c.generate_state(1)[0]) for c in children]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"reset got {len(seeds)} seeds for {self.num_envs} sub-environments")
        for i, s in enumerate(seeds):
            self._rngs[i], self.run_seeds[i] = next_start(self._rngs[i], s)
        obs = self._empty()
        self._cohorts = []
        self._start(list(range(self.num_envs)), obs)
        self._ended[:] = False
        return obs, self._infos()

    def step(self, actions: np.ndarray) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """One control period of every sub-environment (next-step autoreset for those that ended)."""
        if not self._cohorts:
            raise RuntimeError("call reset() first")
        actions = np.asarray(actions)
        n = self.world.team_size
        if actions.shape != (self.num_envs, n, 2):
            raise ValueError(f"expected actions of shape {(self.num_envs, n, 2)}, got {actions.shape}")
        restart = np.flatnonzero(self._ended)
        restarting = set(restart.tolist())
        obs = self._empty()
        reward = np.zeros(self.num_envs)
        terminated = np.zeros(self.num_envs, dtype=bool)
        truncated = np.zeros(self.num_envs, dtype=bool)
        for cohort in list(self._cohorts):
            cohort.envs = [-1 if env in restarting else env for env in cohort.envs]
            lanes = [b for b, env in enumerate(cohort.envs) if env >= 0]
            if not lanes:
                self._cohorts.remove(cohort)
                continue
            envs = [cohort.envs[b] for b in lanes]
            heading = cohort.observations.side_by_side().perception.heading
            wanted = self.team.actions.still(heading).reshape(len(cohort.envs), n, 2)
            wanted[lanes] = actions[envs]
            command = self.team.actions.command(wanted.reshape(-1, 2))
            cohort.observations = cohort.sim.step(command)
            here = cohort.observations.side_by_side(lanes)
            self._observe(here, envs, obs)
            reward[envs] = team_rewards(here, len(lanes))
            alive = here.perception.alive.reshape(len(lanes), n).any(axis=1)
            ended = np.array(cohort.sim.ended)[lanes]
            terminated[envs] = ~alive
            truncated[envs] = ended & alive
            self._status[envs] = np.array(cohort.sim.status, dtype=object)[lanes]
            self._error[envs] = np.array(cohort.sim.error, dtype=object)[lanes]
        if len(restart):
            for i in restart:
                self._rngs[i], self.run_seeds[i] = next_start(self._rngs[i], None)
            self._start(restart.tolist(), obs)
        self._ended = terminated | truncated
        return obs, reward, terminated, truncated, self._infos()

    def _start(self, envs: list[int], obs: Any) -> None:
        """A new batch of the sub-environments `envs` at their run seeds; their first observations into
        `obs`."""
        cohort = _Cohort(self.team, envs, [int(self.run_seeds[i]) for i in envs])
        self._cohorts.append(cohort)
        self._observe(cohort.observations.side_by_side(), envs, obs)
        self._status[envs] = "ok"
        self._error[envs] = None

    def _observe(self, observation: Observation, envs: list[int], obs: Any) -> None:
        """The observation of several worlds side by side (one pass over all their robots) into rows
        `envs` of `obs`."""
        layout, n = self.team.observations, self.world.team_size
        rows = layout.observe(observation.perception)
        if isinstance(obs, dict):
            for key, value in rows.items():
                obs[key][envs] = value.reshape(len(envs), n, *value.shape[1:])
        else:
            obs[envs] = rows.reshape(len(envs), n, -1)

    def _empty(self) -> Any:
        space = self.observation_space
        if isinstance(space, spaces.Dict):
            return {key: np.zeros(sub.shape, sub.dtype) for key, sub in space.spaces.items()}
        return np.zeros(space.shape, space.dtype)

    def _infos(self) -> dict[str, Any]:
        """Every sub-environment's run seed and status ("ok", or "error" after a fault), and the fault's
        message where there is one (`"error"`, masked by `"_error"` as Gymnasium's vector infos are)."""
        infos = {"seed": self.run_seeds.copy(), "status": self._status.copy()}
        faulted = self._error != None  # noqa: E711 - elementwise over an object array
        if faulted.any():
            infos["error"], infos["_error"] = self._error.copy(), faulted
        return infos

    def close_extras(self, **kwargs: Any) -> None:
        """Nothing to release."""


def vector_env(world: Any, num_envs: int, **options: Any) -> Sim2dVectorEnv:
    """A Gymnasium VectorEnv of `num_envs` copies of `world`'s team in lockstep: a World, a shipped
    world's name or a path, with `set=["key=value", ...]` overrides and the options of
    `sim2d.envs.team.Team` (but `render_mode`)."""
    return Sim2dVectorEnv(world, num_envs, **options)
