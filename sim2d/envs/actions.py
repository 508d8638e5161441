"""A learner's action, as a robot's command: a speed, and a turn rate or a heading.

Each robot's action is two numbers, `[speed, turn_rate]` (`action =
"turn_rate"`, the default) or `[speed, heading]` (`action = "heading"`, an
absolute heading, what the shipped controllers command). With `units =
"normalised"` (the default) both lie in [-1, 1]: the speed is that share of
the robots' top speed (`robots.v_max`, else what the wheels give), the turn
rate that share of the largest turn rate (the wheels', at most
`robots.w_max`), the heading that share of pi. With `units = "physical"`
they are m/s and rad/s (or rad, in [-pi, pi]). An action beyond its bounds
is clipped to them; a non-finite one is a ValueError naming the robot.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from gymnasium import spaces

from sim2d.robots.limits import speed_cap, turn_rate_cap
from sim2d.sim.simulation import robot_spec
from sim2d.types import Command, wrap
from sim2d.world.schema import World

KINDS = ("turn_rate", "heading")
UNITS = ("normalised", "physical")


@dataclass(frozen=True)
class ActionLayout:
    """How an action becomes a command: its kind, its units, the robots' limits, its dtype."""

    kind: str
    units: str
    speed: float  # the top speed a command may ask, m/s
    turn: float  # the largest turn rate, rad/s (a heading's bound is pi)
    dtype: type

    @classmethod
    def of(cls, world: World, kind: str = "turn_rate", units: str = "normalised",
           dtype: type = np.float32) -> ActionLayout:
        """The action of `world`'s robots (see the module docstring)."""
        if kind not in KINDS:
            raise ValueError(f"action must be one of {', '.join(map(repr, KINDS))}, got {kind!r}")
        if units not in UNITS:
            raise ValueError(f"units must be one of {', '.join(map(repr, UNITS))}, got {units!r}")
        spec = robot_spec(world)
        return cls(kind, units, speed_cap(spec), turn_rate_cap(spec), dtype)

    @property
    def high(self) -> np.ndarray:
        """The upper bounds of an action in its own units (the lower ones are their negatives)."""
        if self.units == "normalised":
            return np.ones(2)
        return np.array([self.speed, np.pi if self.kind == "heading" else self.turn])

    def space(self, robots: int | None = None) -> spaces.Box:
        """One robot's action space (`robots`: the stacked space of that many)."""
        high = self.high if robots is None else np.tile(self.high, (robots, 1))
        return spaces.Box(-high.astype(self.dtype), high.astype(self.dtype), dtype=self.dtype)

    def command(self, actions: np.ndarray, robots: list[str] | None = None) -> Command:
        """The Command of (n, 2) actions, clipped to their bounds (`robots`: the names a ValueError
        uses for a non-finite action; default robot i)."""
        a = np.asarray(actions, dtype=float)
        bad = np.flatnonzero(~np.isfinite(a).all(axis=1))
        if len(bad):
            who = robots[bad[0]] if robots is not None else f"robot {bad[0]}"
            raise ValueError(f"the action of {who} is not finite: {a[bad[0]].tolist()}")
        high = self.high
        a = np.clip(a, -high, high)
        if self.units == "normalised":
            a = a * [self.speed, np.pi if self.kind == "heading" else self.turn]
        if self.kind == "heading":
            return Command(speed=a[:, 0], heading=a[:, 1])
        return Command(speed=a[:, 0], turn_rate=a[:, 1])

    def still(self, heading: np.ndarray) -> np.ndarray:
        """(n, 2) actions that hold robots where they are (speed 0; no turn, or their `heading`)."""
        if self.kind == "turn_rate":
            return np.zeros((len(heading), 2))
        second = wrap(heading) / (np.pi if self.units == "normalised" else 1.0)
        return np.column_stack([np.zeros(len(heading)), np.broadcast_to(second, len(heading))])
