"""What the robots' sensors report: the boundary detector (nearest point, tangent, side)."""

from __future__ import annotations

import numpy as np
import shapely

from sim2d.types import BoundaryView


class BoundarySensor:
    """Detects a polyline boundary B within R_b of each robot (shapely, vectorised).

    Reports the nearest point f on B, its distance delta, the local boundary
    direction phi_0 (the direction of the segment holding f, in the sweep
    direction = vertex order; at a vertex, the segment ahead) and the side of
    the direction of travel the robot is on (+1 left, -1 right).
    """

    def __init__(self, points: list[tuple[float, float]], boundary_range: float) -> None:
        p = np.asarray(points, dtype=float)
        self.line = shapely.LineString(p)
        shapely.prepare(self.line)
        d = np.diff(p, axis=0)
        length = np.hypot(d[:, 0], d[:, 1])
        self._start = np.concatenate([[0.0], np.cumsum(length)[:-1]])
        self._tangent = d / length[:, None]
        self._angle = np.arctan2(d[:, 1], d[:, 0])
        self.boundary_range = boundary_range

    def view(self, position: np.ndarray, alive: np.ndarray) -> BoundaryView:
        """The detections of this period; robots farther than R_b (or dead) see nothing."""
        pts = shapely.points(position)
        s = shapely.line_locate_point(self.line, pts)
        f = shapely.get_coordinates(shapely.line_interpolate_point(self.line, s))
        rel = position - f
        dist = np.hypot(rel[:, 0], rel[:, 1])
        seg = np.clip(np.searchsorted(self._start, s, side="right") - 1, 0, len(self._start) - 1)
        t = self._tangent[seg]
        side = np.where(t[:, 0] * rel[:, 1] - t[:, 1] * rel[:, 0] >= 0.0, 1, -1)
        detected = alive & (dist <= self.boundary_range)
        return BoundaryView(
            detected=detected,
            point=np.where(detected[:, None], f, np.nan),
            direction=np.where(detected, self._angle[seg], np.nan),
            distance=np.where(detected, dist, np.nan),
            side=np.where(detected, side, 0),
        )
