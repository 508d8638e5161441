"""What the robots' sensors report: the boundary detector (nearest point, tangent, side) and the
obstacle detector (the nearest point of each obstacle and wall in range)."""

from __future__ import annotations

import numpy as np
import shapely

from sim2d.types import BoundaryView, ObstacleView
from sim2d.world.geometry import Polyline, Walls


class BoundarySensor:
    """Detects a polyline boundary B within R_b of each robot (shapely, vectorised).

    Reports the nearest point f on B, its distance delta, the local boundary
    direction phi_0 (the direction of the segment holding f, in the sweep
    direction = vertex order; at a vertex, the segment ahead) and the side of
    the direction of travel the robot is on (+1 left, -1 right).
    """

    def __init__(self, points: list[tuple[float, float]], boundary_range: float) -> None:
        self.polyline = Polyline(points)
        self.boundary_range = boundary_range

    def view(self, position: np.ndarray, alive: np.ndarray) -> BoundaryView:
        """The detections of this period; robots farther than R_b (or dead) see nothing."""
        f, seg, dist, side = self.polyline.locate(position)
        detected = alive & (dist <= self.boundary_range)
        return BoundaryView(
            detected=detected,
            point=np.where(detected[:, None], f, np.nan),
            direction=np.where(detected, self.polyline.angle[seg], np.nan),
            distance=np.where(detected, dist, np.nan),
            side=np.where(detected, side, 0),
        )


class ObstacleSensor:
    """Detects each obstacle polygon and each solid wall within R_s of each robot (shapely, vectorised).

    Reports, per robot and shape, the nearest point of the shape's surface
    (walls have the physics' half-thickness WALL_RADIUS) and its distance
    from the robot's centre; 0 and the robot's own position for a robot
    inside an obstacle.
    """

    def __init__(self, walls: Walls, sensing_range: float) -> None:
        shapes = walls.shapes()
        self.keys = tuple(key for key, _, _ in shapes)
        self.shapes = [(geom, thickness) for _, geom, thickness in shapes]
        self.sensing_range = sensing_range

    def view(self, position: np.ndarray, alive: np.ndarray) -> ObstacleView:
        """The detections of this period, made when first read; shapes farther than R_s (and every
        shape, for the dead) are NaN."""
        return ObstacleView(self.keys, lambda: self._detect(position.copy(), alive.copy()))

    def _detect(self, position: np.ndarray, alive: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(point, distance) of every robot and shape."""
        n, m = len(position), len(self.shapes)
        point = np.full((n, m, 2), np.nan)
        distance = np.full((n, m), np.nan)
        robots = shapely.points(position)
        for s, (geom, thickness) in enumerate(self.shapes):
            nearest = shapely.get_coordinates(shapely.shortest_line(geom, robots)).reshape(n, 2, 2)[:, 0]
            gap = position - nearest
            centre = np.hypot(gap[:, 0], gap[:, 1])
            surface = np.maximum(centre - thickness, 0.0)
            seen = alive & (surface <= self.sensing_range)
            # on a wall's surface: from its centre line toward the robot by the half-thickness
            toward = np.divide(gap, centre[:, None], out=np.zeros_like(gap), where=centre[:, None] > 0)
            on_surface = nearest + toward * np.minimum(thickness, centre)[:, None]
            point[seen, s] = on_surface[seen]
            distance[seen, s] = surface[seen]
        return point, distance
