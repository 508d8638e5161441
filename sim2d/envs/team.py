"""What every environment shares: its world and layouts, each episode's start, rewards and frames.

Episodes start as Gymnasium defines seeding: `reset(seed=s)` runs the world
with `[run] seed = s` (the run `sim2d run --seed s` makes) and seeds the
environment's generator with s; every later `reset()` without a seed draws
the next episode's run seed from that generator, so each episode has a new
deployment, new headings and new noise, and the whole sequence repeats
with the same first seed. An environment never seeded draws its generator
from the operating system's entropy. Each reset's info says the run seed it
used (`"seed"`), so any episode can be run again, or rendered, on its own.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

import numpy as np

from sim2d.envs.actions import ActionLayout
from sim2d.envs.observations import NEIGHBOURS, ObservationLayout
from sim2d.live.watch import Watch
from sim2d.measure.consensus import circular_spread, circular_spreads
from sim2d.output.render import Frames, RenderOptions
from sim2d.sim.simulation import Observation
from sim2d.types import Trajectory
from sim2d.world.loading import world_of
from sim2d.world.schema import World

SEEDS = 2**32  # run seeds an episode draws from [0, SEEDS)
RENDER_MODES = ["rgb_array", "human"]
FRAME_SIZE = (640, 480)  # pixels of a rendered frame


def next_start(rng: np.random.Generator | None, seed: int | None) -> tuple[np.random.Generator, int]:
    """(generator, run seed) of the next episode: `seed` itself, with a generator seeded by it, when
    given; else a draw from `rng` (made from fresh entropy if None)."""
    if seed is not None:
        return np.random.default_rng(seed), int(seed)
    rng = rng if rng is not None else np.random.default_rng()
    return rng, int(rng.integers(SEEDS))


def rewards(obs: Observation) -> np.ndarray:
    """(n,) rewards of one period: minus each alive robot's distance to its target (tasks with
    targets), else minus the team's heading spread, shared (consensus); 0 for the robots not alive."""
    alive = obs.perception.alive
    if obs.target is not None:
        return np.where(alive, -np.linalg.norm(obs.state.position - np.nan_to_num(obs.target), axis=1), 0.0)
    return np.where(alive, -circular_spread(obs.perception.heading[alive]), 0.0)


def team_rewards(obs: Observation, worlds: int) -> np.ndarray:
    """(worlds,) each team's reward of one period, its robots' `rewards` summed, for several worlds'
    observations side by side (`Observations.side_by_side`; a world whose robots are all down has no
    targets and rewards 0)."""
    alive = obs.perception.alive.reshape(worlds, -1)
    if obs.target is None:
        spread = circular_spreads(obs.perception.heading.reshape(worlds, -1), alive)
        return np.where(alive, -spread[:, None], 0.0).sum(axis=1)
    position = obs.state.position.reshape(worlds, -1, 2)
    target = np.nan_to_num(obs.target).reshape(worlds, -1, 2)
    return np.where(alive, -np.linalg.norm(position - target, axis=2), 0.0).sum(axis=1)


class LiveFrames:
    """Frames of a run while it goes (`render_mode = "rgb_array"`): the picture `sim2d render` draws,
    at the last recorded state."""

    def __init__(self, world: World, size: tuple[int, int] = FRAME_SIZE) -> None:
        self.world = world
        self.options = RenderOptions(width=size[0], height=size[1])
        self.frames: Frames | None = None

    def draw(self, trajectory: Trajectory) -> np.ndarray:
        """The (height, width, 3) uint8 image of the last state `trajectory` holds."""
        if self.frames is None:
            self.frames = Frames([(self.world, trajectory)], self.options)
        else:
            self.frames.drawers[0].show(trajectory)
        return self.frames.frame(float(trajectory.t[-1]))


class Team:
    """A world's team as environments see it: the world, the observation and action layouts, the
    render mode; for an env of one run at a time (listed first among its bases), `render` and
    `close` of its `sim`."""

    def __init__(self, world: World | str | Path, *, set: Iterable[str] = (), plugins: Iterable[str] = (),
                 action: str = "turn_rate", units: str = "normalised", neighbours: int = NEIGHBOURS,
                 flat: bool = False, dtype: type = np.float32, render_mode: str | None = None) -> None:
        self.world = world_of(world, tuple(set), tuple(plugins))
        if np.dtype(dtype) not in (np.dtype(np.float32), np.dtype(np.float64)):
            raise ValueError(f"dtype must be float32 or float64, got {np.dtype(dtype)}")
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise ValueError(f"render_mode must be None or one of {', '.join(map(repr, RENDER_MODES))}, "
                             f"got {render_mode!r}")
        self.observations = ObservationLayout.of(self.world, neighbours, np.dtype(dtype).type, flat)
        self.actions = ActionLayout.of(self.world, action, units, np.dtype(dtype).type)
        self.render_mode = render_mode
        self.frames = LiveFrames(self.world) if render_mode == "rgb_array" else None
        self.watch = Watch(self.world) if render_mode == "human" else None

    def render(self) -> np.ndarray | None:
        """The frame of the env's current `sim` (`render_mode = "rgb_array"`); with "human" the live
        page shows it (it is shown after every reset and step too, `show_live`); else None."""
        if self.sim is None:
            return None
        self.show_live()
        return None if self.frames is None else self.frames.draw(self.sim.trajectory())

    def show_live(self) -> None:
        """The env's current `sim` on the live page ("human"; nothing otherwise)."""
        if self.watch is not None:
            self.watch.show(self.sim)

    def close(self) -> None:
        """Stop serving the live page ("human"); nothing else to release."""
        if self.watch is not None:
            self.watch.close()
