"""Barrier coverage: the robots spread evenly on the segment between two landmarks L1 and L2.

Targets (Cheng & Savkin 2009; docs/algorithms.md, "Barrier"): robots sorted
by q = u . (s - L1); robot z_i's target is h_i = L1 + i D / (n + 1) u, with
the frame (L1, u, D) every robot is told (`TaskInfo.landmark_frame`).
"""

from __future__ import annotations

import numpy as np
import shapely

from sim2d.tasks.registry import TASKS
from sim2d.tasks.targets import TargetTask
from sim2d.world.geometry import world_walls
from sim2d.world.schema import MIN_LENGTH, WorldCheckError, apart


def _listed(robots: np.ndarray) -> str:
    """Target numbers (1-based, along the line), a few then how many more."""
    shown = ", ".join(str(int(i) + 1) for i in robots[:5])
    return shown + (f" and {len(robots) - 5} more" if len(robots) > 5 else "")


@TASKS.register("barrier")
class Barrier(TargetTask):
    """Evenly spaced points between the world's first two [[landmark]]s."""

    def check(self) -> None:
        """A barrier needs two landmarks, clear of the obstacles, and targets a robot can stand on."""
        world = self.world
        if len(world.landmark) < 2:
            raise WorldCheckError("task.kind", "a barrier task needs two [[landmark]]s")
        if not apart(world.landmark[0].at, world.landmark[1].at):
            raise WorldCheckError("landmark[1].at", f"the barrier's two landmarks must be at least "
                                  f"{MIN_LENGTH:g} m apart")
        walls = world_walls(world)
        obstacles = [shapely.Polygon(p) for p in walls.polygons]
        for i, landmark in enumerate(world.landmark[:2]):
            for j, obstacle in enumerate(obstacles):
                if obstacle.contains(shapely.Point(landmark.at)):
                    raise WorldCheckError(f"landmark[{i}].at", f"({landmark.at[0]:g}, {landmark.at[1]:g}) is "
                                          f"inside {walls.polygon_key(j)}: the barrier cannot end there")
        l1, l2 = (np.asarray(world.landmark[i].at, dtype=float) for i in (0, 1))
        n = world.team_size
        targets = shapely.points(l1 + np.arange(1, n + 1)[:, None] / (n + 1) * (l2 - l1))
        for j, obstacle in enumerate(obstacles):
            inside = np.flatnonzero(shapely.distance(obstacle, targets) < world.largest_radius)
            if len(inside):
                raise WorldCheckError("landmark[1].at", f"the barrier from landmark[0] to landmark[1] "
                                      f"runs through {walls.polygon_key(j)}: the targets of robots "
                                      f"{_listed(inside)} "
                                      f"(of the team's {n}, spaced evenly) are within a robot's radius of "
                                      "it, where no disc can stand")

    def warnings(self, physical: bool) -> list[str]:
        """The barrier's line crossing an obstacle between targets: the robots must go around it."""
        world = self.world
        line = shapely.LineString([world.landmark[0].at, world.landmark[1].at])
        walls = world_walls(world)
        return [f"landmark[1].at: the barrier from landmark[0] to landmark[1] crosses {walls.polygon_key(j)} "
                "between two targets: robots moving along it must go around"
                for j, polygon in enumerate(walls.polygons) if line.intersects(shapely.Polygon(polygon))]

    def targets(self, position: np.ndarray) -> np.ndarray:
        """Each robot's evenly spaced point h_i between L1 and L2 (ordered along u)."""
        l1, u, span = self.info.landmark_frame()
        order = np.argsort((position - l1) @ u, kind="stable")
        i = np.arange(1, len(position) + 1)[:, None]
        out = np.empty_like(position)
        out[order] = l1 + i * span / (len(position) + 1) * u
        return out
