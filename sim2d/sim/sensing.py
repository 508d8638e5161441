"""What the robots' sensors report: the boundary detector (nearest point, tangent, side) and the
obstacle detector (the nearest point of each obstacle and wall in range)."""

from __future__ import annotations

import numpy as np
import shapely

from sim2d.measure.boxes import BOX_MARGIN, box_distance, part_boxes
from sim2d.sim.space import convex_pieces
from sim2d.types import BoundaryView, ObstacleView
from sim2d.world.geometry import WALL_RADIUS, Polyline, Walls


class BoundarySensor:
    """Detects a polyline boundary B within R_b of each robot (`Polyline.locate`, compiled).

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
    """Detects each obstacle polygon and each solid wall within R_s of each robot (shapely, vectorised;
    R_s the team's, or each robot's).

    Reports, per robot and shape, the nearest point of the shape's surface
    (walls have the physics' half-thickness WALL_RADIUS) and its distance
    from the robot's centre; 0 and the robot's own position for a robot
    inside an obstacle. Each robot's detections are its own, so the robots
    of several worlds of the same walls are sensed side by side (rows
    j n .. (j + 1) n world j's, each robot of a world with the R_s given for
    its row of that world).
    """

    def __init__(self, walls: Walls, sensing_range: float | np.ndarray) -> None:
        shapes = walls.shapes()
        self.keys = tuple(key for key, _, _ in shapes)
        self.shapes = [(geom, thickness) for _, geom, thickness in shapes]
        self.sensing_range = sensing_range  # R_s, or each robot's (a mixed team's)
        # the pieces of surface: every wall segment, and every convex piece of every obstacle (as the
        # physics has them), a piece's edges reduced to its nearest point
        pieces = [piece for polygon in walls.polygons for piece in convex_pieces(polygon)]
        edges = [np.stack([p, np.roll(p, -1, axis=0)], axis=1) for p in pieces]
        self.edges = np.concatenate([walls.segments.reshape(-1, 2, 2), *edges])  # (edges, 2, 2)
        self.thickness = np.concatenate([np.full(len(walls.segments), WALL_RADIUS),
                                         np.zeros(sum(len(e) for e in edges))])
        segments = len(walls.segments)
        self.surface_of = np.concatenate([np.arange(segments),
                                          *(np.full(len(e), segments + i) for i, e in enumerate(edges))])
        self.surfaces = segments + len(pieces)
        self.pieces = [shapely.Polygon(p) for p in pieces]
        self.boxes = [part_boxes(geom) for geom, _ in self.shapes]

    def view(self, position: np.ndarray, alive: np.ndarray) -> ObstacleView:
        """The detections of this period, made when first read; shapes farther than R_s (and every
        shape, for the dead) are NaN."""
        position, alive = position.copy(), alive.copy()
        return ObstacleView(self.keys, lambda: self._detect(position, alive),
                            lambda: self._surfaces(position, alive))

    def _surfaces(self, position: np.ndarray, alive: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(point, distance) of every robot and piece of surface (numpy: the nearest point of each
        edge, and of each convex piece its nearest edge's)."""
        n, segments = len(position), self.surfaces - len(self.pieces)
        a, b = self.edges[:, 0], self.edges[:, 1]
        ab = b - a
        rel = position[:, None, :] - a  # (n, edges, 2)
        t = np.clip(np.einsum("nek,ek->ne", rel, ab) / np.einsum("ek,ek->e", ab, ab), 0.0, 1.0)
        nearest = a + t[..., None] * ab
        gap = position[:, None, :] - nearest
        centre = np.hypot(gap[..., 0], gap[..., 1])
        surface = np.maximum(centre - self.thickness, 0.0)
        toward = np.divide(gap, centre[..., None], out=np.zeros_like(gap), where=centre[..., None] > 0)
        on = nearest + toward * np.minimum(self.thickness, centre)[..., None]
        point = np.empty((n, self.surfaces, 2))
        distance = np.empty((n, self.surfaces))
        point[:, :segments], distance[:, :segments] = on[:, :segments], surface[:, :segments]
        rows = np.arange(n)
        for i, piece in enumerate(self.pieces):
            mine = np.flatnonzero(self.surface_of == segments + i)
            best = mine[np.argmin(surface[:, mine], axis=1)]
            inside = shapely.contains_xy(piece, position[:, 0], position[:, 1])
            point[:, segments + i] = np.where(inside[:, None], position, on[rows, best])
            distance[:, segments + i] = np.where(inside, 0.0, surface[rows, best])
        seen = alive[:, None] & (distance <= self._ranges(n)[:, None])
        return np.where(seen[..., None], point, np.nan), np.where(seen, distance, np.nan)

    def _ranges(self, robots: int) -> np.ndarray:
        """Each of `robots` robots' R_s (one world's given per robot: repeated world after world)."""
        ranges = np.atleast_1d(np.asarray(self.sensing_range, dtype=float))
        return np.tile(ranges, robots // len(ranges)) if len(ranges) > 1 else np.full(robots, ranges[0])

    def _detect(self, position: np.ndarray, alive: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(point, distance) of every robot and shape: shapely's nearest point for the robots that
        the bounding boxes of the shape's parts do not already put out of range."""
        n, m = len(position), len(self.shapes)
        point = np.full((n, m, 2), np.nan)
        distance = np.full((n, m), np.nan)
        ranges = self._ranges(n)
        for s, (geom, thickness) in enumerate(self.shapes):
            # the distance to the boxes is at most the shape's; the margin keeps out only robots that
            # shapely's rounding could not bring within range
            beyond = box_distance(position, self.boxes[s]) - thickness > ranges + BOX_MARGIN
            near = np.flatnonzero(alive & ~beyond)
            if not len(near):
                continue
            at = position[near]
            found = shapely.shortest_line(geom, shapely.points(at))
            nearest = shapely.get_coordinates(found).reshape(len(near), 2, 2)[:, 0]
            gap = at - nearest
            centre = np.hypot(gap[:, 0], gap[:, 1])
            surface = np.maximum(centre - thickness, 0.0)
            seen = surface <= ranges[near]
            # on a wall's surface: from its centre line toward the robot by the half-thickness
            toward = np.divide(gap, centre[:, None], out=np.zeros_like(gap), where=centre[:, None] > 0)
            on_surface = nearest + toward * np.minimum(thickness, centre)[:, None]
            point[near[seen], s] = on_surface[seen]
            distance[near[seen], s] = surface[seen]
        return point, distance
