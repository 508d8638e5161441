"""Learning environments over any world: a PettingZoo `ParallelEnv`, a Gymnasium `Env`, a vector env.

An optional extra (`pip install -e '.[rl]'`): PettingZoo and Gymnasium are
imported here only.

- `parallel_env(world)`: one agent per robot ("robot_0", ...). An agent's
  observation is its own local perception in its own frame (`observe`): its
  speed, its `neighbours` nearest neighbours within R_c (relative position
  rotated into its heading, relative heading as sine and cosine, a 1 for a
  slot that holds a neighbour), and its boundary reading (detected, the
  nearest boundary point in its frame, the boundary's direction relative to
  its heading). Its action is a command within its limits: `[speed,
  turn_rate]` (`action="turn_rate"`, the default) or `[speed, heading]` with
  an absolute heading (`action="heading"`, what the shipped controllers
  command). Its reward comes from the task: minus its distance to its target
  point for formation tasks, minus the team's heading spread (shared) for
  consensus. A failed robot is terminated; the end of the run truncates
  every agent. `reset(seed=s)` runs the world with `run.seed = s`.
- `central_env(world)`: the same team as one Gymnasium agent (observations
  and actions stacked robot by robot, the reward summed), for
  `gymnasium.utils.env_checker.check_env` and single-agent learners.
- `vector_env(world, seeds)`: a `gymnasium.vector.SyncVectorEnv` of
  central envs, one per seed.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

try:
    import gymnasium
    from gymnasium import spaces
    from pettingzoo import ParallelEnv
except ImportError as exc:  # pragma: no cover - the extra is missing
    raise ImportError("sim2d.envs needs the rl extra: pip install -e '.[rl]'") from exc

from sim2d.measure.consensus import circular_spread
from sim2d.robots.limits import turn_rate_cap
from sim2d.sim.simulation import Observation, Simulation, robot_spec
from sim2d.types import Command, Perception, link_rows
from sim2d.world.schema import World

NEIGHBOURS = 6  # neighbour slots in an observation
SLOT = 5  # x, y in the robot's frame, sin and cos of the relative heading, present


def observe(p: Perception, neighbours: int = NEIGHBOURS) -> np.ndarray:
    """(n, 1 + 5 neighbours + 5) observations: each row only from robot i's sensors and messages."""
    n = p.n
    out = np.zeros((n, 1 + SLOT * neighbours + 5))
    out[:, 0] = p.speed
    c, s = np.cos(p.heading), np.sin(p.heading)
    g = p.neighbours
    rows = link_rows(g.indptr)
    cols = g.indices
    d = p.position[cols] - p.position[rows]
    x, y = c[rows] * d[:, 0] + s[rows] * d[:, 1], -s[rows] * d[:, 0] + c[rows] * d[:, 1]
    order = np.lexsort((cols, np.hypot(x, y), rows))  # nearest first, ties by index
    rank = np.empty(len(order), dtype=np.int64)
    rank[order] = np.arange(len(order)) - g.indptr[rows[order]]
    keep = rank < neighbours
    base = 1 + SLOT * rank[keep]
    rel = p.heading[cols] - p.heading[rows]
    for offset, value in enumerate((x, y, np.sin(rel), np.cos(rel), np.ones(len(rows)))):
        out[rows[keep], base + offset] = value[keep]
    if p.boundary is not None:
        b = p.boundary
        det = b.detected
        f = np.where(det[:, None], b.point - p.position, 0.0)
        tail = 1 + SLOT * neighbours
        out[det, tail] = 1.0
        out[det, tail + 1] = (c * f[:, 0] + s * f[:, 1])[det]
        out[det, tail + 2] = (-s * f[:, 0] + c * f[:, 1])[det]
        rel = np.where(det, b.direction, 0.0) - p.heading
        out[det, tail + 3] = np.sin(rel)[det]
        out[det, tail + 4] = np.cos(rel)[det]
    return out


def rewards(obs: Observation) -> np.ndarray:
    """(n,) rewards: minus the distance to the target, or minus the team's heading spread."""
    alive = obs.perception.alive
    if obs.target is not None:
        return np.where(alive, -np.linalg.norm(obs.state.position - np.nan_to_num(obs.target), axis=1), 0.0)
    return np.full(len(alive), -circular_spread(obs.perception.heading[alive]))


class _Team:
    """What both environments share: the world, the action bounds, and one simulation."""

    def __init__(self, world: World, action: str, neighbours: int) -> None:
        if action not in ("turn_rate", "heading"):
            raise ValueError(f"action must be 'turn_rate' or 'heading', got {action!r}")
        self.world, self.action, self.neighbours = world, action, neighbours
        spec = robot_spec(world)
        self.v_limit = spec.v_max if spec.v_max is not None else spec.wheel_v_max
        second = (-np.inf, np.inf) if action == "heading" else (-turn_rate_cap(spec), turn_rate_cap(spec))
        self.low = np.array([-self.v_limit, second[0]])
        self.high = np.array([self.v_limit, second[1]])
        self.size = 1 + SLOT * neighbours + 5
        self.sim: Simulation | None = None

    def start(self, seed: int | None) -> Observation:
        world = self.world
        if seed is not None:
            world = world.with_seed(seed)
        self.sim = Simulation(world)
        return self.sim.reset()

    def command(self, actions: np.ndarray) -> Command:
        """The team's Command from (n, 2) actions, speeds and turn rates clipped to the limits."""
        a = np.asarray(actions, dtype=float)
        speed = np.clip(a[:, 0], self.low[0], self.high[0])
        if self.action == "heading":
            return Command(speed=speed, heading=a[:, 1])
        return Command(speed=speed, turn_rate=np.clip(a[:, 1], self.low[1], self.high[1]))


class Sim2dParallelEnv(ParallelEnv, _Team):
    """A PettingZoo parallel environment: one agent per robot of a world (see the module docstring)."""

    metadata: ClassVar[dict[str, Any]] = {"name": "sim2d_v0", "render_modes": []}

    def __init__(self, world: World, action: str = "turn_rate", neighbours: int = NEIGHBOURS) -> None:
        _Team.__init__(self, world, action, neighbours)
        self.possible_agents = [f"robot_{i}" for i in range(world.team_size)]
        self._index = {agent: i for i, agent in enumerate(self.possible_agents)}
        self.agents: list[str] = []
        self._obs_space = spaces.Box(-np.inf, np.inf, (self.size,), dtype=np.float64)
        self._act_space = spaces.Box(self.low, self.high, dtype=np.float64)

    def observation_space(self, agent: str) -> spaces.Box:
        """Every agent's observation: speed, neighbour slots, boundary reading (float64)."""
        return self._obs_space

    def action_space(self, agent: str) -> spaces.Box:
        """Every agent's action: [speed, turn rate] or [speed, heading] within its limits."""
        return self._act_space

    def _alive(self, obs: Observation) -> list[str]:
        return [a for a, here in zip(self.possible_agents, obs.perception.alive, strict=True) if here]

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        """Start the run (with `run.seed = seed` when given); observations and infos of the alive."""
        obs = self.start(seed)
        rows = observe(obs.perception, self.neighbours)
        self.agents = self._alive(obs)
        return {a: rows[self._index[a]] for a in self.agents}, {a: {} for a in self.agents}

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        """One control period with every agent's action (missing agents stand still)."""
        n = len(self.possible_agents)
        team = np.zeros((n, 2))
        if self.action == "heading":
            team[:, 1] = self.sim.observation.state.heading
        for agent, act in actions.items():
            team[self._index[agent]] = act
        before = self.agents
        obs = self.sim.step(self.command(team))
        rows = observe(obs.perception, self.neighbours)
        reward = rewards(obs)
        alive, done = obs.perception.alive, self.sim.done
        index = {a: self._index[a] for a in before}
        self.agents = [] if done else self._alive(obs)
        return ({a: rows[i] for a, i in index.items()},
                {a: float(reward[i]) for a, i in index.items()},
                {a: not alive[i] for a, i in index.items()},  # a failed robot is terminated
                {a: bool(done and alive[i]) for a, i in index.items()},  # the run's end truncates
                {a: {} for a in before})

    def render(self) -> None:
        """No live rendering: write the run and use `sim2d render` (a video or an HTML replay)."""

    def close(self) -> None:
        """Nothing to release."""


class Sim2dCentralEnv(gymnasium.Env, _Team):
    """The team as one Gymnasium agent: observations and actions stacked robot by robot."""

    metadata: ClassVar[dict[str, Any]] = {"render_modes": []}

    def __init__(self, world: World, action: str = "turn_rate", neighbours: int = NEIGHBOURS) -> None:
        _Team.__init__(self, world, action, neighbours)
        n = world.team_size
        self.observation_space = spaces.Box(-np.inf, np.inf, (n, self.size), dtype=np.float64)
        self.action_space = spaces.Box(np.tile(self.low, (n, 1)), np.tile(self.high, (n, 1)),
                                       dtype=np.float64)

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        """Start the run; the stacked observation."""
        super().reset(seed=seed)
        obs = self.start(seed)
        return observe(obs.perception, self.neighbours), {}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        """One control period: stacked observation, summed reward, all failed, the run's end."""
        obs = self.sim.step(self.command(action))
        alive = obs.perception.alive
        return (observe(obs.perception, self.neighbours), float(rewards(obs).sum()), not alive.any(),
                self.sim.done and alive.any(), {"status": self.sim.status})


def parallel_env(world: World, **kwargs: Any) -> Sim2dParallelEnv:
    """A PettingZoo ParallelEnv over `world` (PettingZoo's naming convention)."""
    return Sim2dParallelEnv(world, **kwargs)


def central_env(world: World, **kwargs: Any) -> Sim2dCentralEnv:
    """A Gymnasium Env of the whole team over `world`."""
    return Sim2dCentralEnv(world, **kwargs)


def vector_env(world: World, seeds: list[int], **kwargs: Any) -> gymnasium.vector.SyncVectorEnv:
    """A Gymnasium vector env of central envs, one per seed (reset it with `seed=seeds`)."""
    return gymnasium.vector.SyncVectorEnv([lambda: Sim2dCentralEnv(world, **kwargs) for _ in seeds])


__all__ = ["central_env", "observe", "parallel_env", "rewards", "vector_env"]
