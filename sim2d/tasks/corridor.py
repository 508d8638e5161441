"""Corridor sweep: a barrier across a corridor that moves along it at v_0 (Cheng & Savkin 2011).

Targets (docs/algorithms.md, "Corridor"): robots sorted across the corridor;
evenly spaced (d1 - d2) / (n + 1) between the walls, at the team's mean
position along it, in the frame every robot is told (`CorridorInfo.frame`).
"""

from __future__ import annotations

import numpy as np
from pydantic import Field

from sim2d.params import Finite, Parameters
from sim2d.tasks.registry import TASKS
from sim2d.tasks.targets import TargetTask, check_sweep_speed
from sim2d.types import CorridorInfo
from sim2d.world.geometry import WALL_RADIUS
from sim2d.world.schema import WorldCheckError


class CorridorParams(Parameters):
    """The corridor sweep's own `[task]` key, told to every robot."""

    sweep_speed: Finite = Field(description="v_0, m/s: the speed along the corridor")


@TASKS.register("corridor")
class Corridor(TargetTask):
    """A barrier across the world's [corridor], sweeping along it."""

    Params = CorridorParams

    def check(self) -> None:
        """A corridor sweep needs a [corridor]."""
        if self.world.corridor is None:
            raise WorldCheckError("task.kind", "a corridor task needs a [corridor]")
        check_sweep_speed(self.world, self.settings.sweep_speed)
        world = self.world
        n, radius, width = world.team_size, world.largest_radius, world.corridor.width
        gap = width / (n + 1)  # between targets across, and from the walls' centre lines
        if gap < 2 * radius or gap < radius + WALL_RADIUS:
            need = (n + 1) * max(2 * radius, radius + WALL_RADIUS)
            raise WorldCheckError("corridor.width", f"{width:g} m is too narrow for the team's {n} robots of "
                                  f"radius {radius:g} m side by side across it: its targets would be "
                                  f"{gap:.3g} m apart; it needs at least {need:.3g} m")

    def told(self) -> dict[str, CorridorInfo]:
        """The corridor (axis and width) and the sweep speed, told to every robot."""
        corridor = self.world.corridor
        return {"corridor": CorridorInfo(corridor.axis, corridor.width, self.settings.sweep_speed)}

    def targets(self, position: np.ndarray) -> np.ndarray:
        """Each robot's target: evenly spaced across the corridor, at the team's mean position along it."""
        m, normal, d2, d1 = self.info.corridor.frame()
        order = np.argsort(position @ normal, kind="stable")
        i = np.arange(1, len(position) + 1)
        across = d2 + i * (d1 - d2) / (len(position) + 1)
        out = np.empty_like(position)
        out[order] = across[:, None] * normal + (position @ m).mean() * m
        return out
