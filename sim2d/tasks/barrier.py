"""Barrier coverage: the robots spread evenly on the segment between two landmarks L1 and L2.

Targets (Cheng & Savkin 2009; docs/algorithms.md, "Barrier"): robots sorted
by q = u . (s - L1); robot z_i's target is h_i = L1 + i D / (n + 1) u, with
the frame (L1, u, D) every robot is told (`TaskInfo.landmark_frame`).
"""

from __future__ import annotations

import numpy as np

from sim2d.tasks.registry import TASKS
from sim2d.tasks.targets import TargetTask
from sim2d.world.schema import MIN_LENGTH, WorldCheckError, apart


@TASKS.register("barrier")
class Barrier(TargetTask):
    """Evenly spaced points between the world's first two [[landmark]]s."""

    def check(self) -> None:
        """A barrier needs two landmarks."""
        if len(self.world.landmark) < 2:
            raise WorldCheckError("task.kind", "a barrier task needs two [[landmark]]s")
        if not apart(self.world.landmark[0].at, self.world.landmark[1].at):
            raise WorldCheckError("landmark[1].at", f"the barrier's two landmarks must be at least "
                                  f"{MIN_LENGTH:g} m apart")

    def targets(self, position: np.ndarray) -> np.ndarray:
        """Each robot's evenly spaced point h_i between L1 and L2 (ordered along u)."""
        l1, u, span = self.info.landmark_frame()
        order = np.argsort((position - l1) @ u, kind="stable")
        i = np.arange(1, len(position) + 1)[:, None]
        out = np.empty_like(position)
        out[order] = l1 + i * span / (len(position) + 1) * u
        return out
