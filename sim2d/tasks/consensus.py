"""Heading consensus: the robots agree on a common heading (the report's chapters 4 to 6)."""

from __future__ import annotations

from typing import Any

import numpy as np

from sim2d.measure.consensus import settled
from sim2d.tasks.base import TaskBase
from sim2d.tasks.registry import TASKS
from sim2d.types import Trajectory


@TASKS.register("consensus")
class Consensus(TaskBase):
    """Agree on a coordination variable; measured by the task-independent consensus metrics.

    No parameters of its own; `[task] consensus_tolerance` is the spread
    counted as agreement (`iterations_to_consensus`).
    """

    headline = ("iterations_to_consensus", "iterations_round4", "heading_spread",
                "min_separation", "max_speed")
    converged = "iterations_to_consensus"

    def team_targets(self, position: np.ndarray, alive: np.ndarray) -> None:
        """No target points, for any team."""
        return None

    def metrics(self, trajectory: Trajectory, physical: bool) -> dict[str, Any]:
        """`headings_settled`: whether the coordination variables (the headings, without any) of the
        alive robots stayed exactly constant over the last 20 periods (a quantized rule that cycles
        never settles)."""
        phi = trajectory.coordination if trajectory.coordination is not None else trajectory.heading
        return {"headings_settled": settled(phi, trajectory.alive, trajectory.period)}
