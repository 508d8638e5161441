"""Formation building: the robots take a given shape (line, wedge, square) and move on at one heading.

The targets (docs/blanket.md, "Formation building"): robot i's target is
slot i of the shape (`sim2d.shapes`), turned and moved to fit the alive
robots best (least squares, slot i to robot i), so the formation error is
the largest distance of a robot from its slot in the shape that fits the
team. With failed robots the task's shape closes ranks over the alive ones.
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
from pydantic import Field

from sim2d import shapes
from sim2d.params import Length, Parameters
from sim2d.tasks.registry import TASKS
from sim2d.tasks.targets import TargetTask, smoothness
from sim2d.types import FormationInfo, Trajectory, wrap


class ShapeParams(Parameters):
    """The formation task's own `[task]` keys, told to every robot."""

    shape: Literal["line", "wedge", "square"] = Field(description="the formation's shape")
    spacing: Length = Field(description="distance between neighbouring slots, m")


@TASKS.register("formation")
class Formation(TargetTask):
    """Take `[task] shape` with `spacing` between slots, moving at `robots.speed`."""

    Params = ShapeParams
    headline = ("formation_error", "periods_to_form", "heading_spread", "max_speed")

    def told(self) -> dict[str, FormationInfo]:
        """The shape and the spacing of its slots, told to every robot."""
        return {"formation": FormationInfo(self.settings.shape, self.settings.spacing)}

    def targets(self, position: np.ndarray) -> np.ndarray:
        """Slot i of the shape that fits the alive robots, for the alive robot i."""
        slot = shapes.slots(self.settings.shape, len(position), self.settings.spacing)
        centre, angle = shapes.fit(position, slot)
        return centre + shapes.turned(slot, angle)

    def shape_metrics(self, traj: Trajectory, position: np.ndarray, alive: np.ndarray) -> dict[str, Any]:
        """The spread of the final headings about their circular mean (rad), and turning."""
        heading = traj.heading[-1][alive]
        mean = np.angle(np.exp(1j * heading).sum())
        return smoothness(traj, None) | {"heading_spread": float(np.abs(wrap(heading - mean)).max())}
