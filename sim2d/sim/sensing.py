"""What the robots' sensors report: the boundary detector (nearest point, tangent, side)."""

from __future__ import annotations

import numpy as np

from sim2d.types import BoundaryView
from sim2d.world.geometry import Polyline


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
