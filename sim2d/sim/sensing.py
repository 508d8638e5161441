"""What the robots' sensors report: the boundary detector (nearest point, tangent, side) and the
obstacle detector (the nearest point of each obstacle and wall in range)."""

from __future__ import annotations

import numpy as np
import shapely
from numba import njit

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
    """Detects each obstacle polygon and each solid wall within R_s of each robot (shapely's nearest
    points, a wall's compiled to the bit; R_s the team's, or each robot's).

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
        # each wall's segments (m, 2, 2), whose nearest points are found as GEOS finds them; None for
        # an obstacle (shapely's)
        self.segments = [None] * len(walls.polygons) + [segs for _, segs in walls.groups()]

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

    def _nearest(self, s: int, at: np.ndarray) -> np.ndarray:
        """Shapely's nearest point of shape s to each position (k, 2): for a wall, compiled
        (`nearest_on_lines`), shapely's own where two of its segments tie."""
        segments = self.segments[s]
        if segments is None:
            return _shapely_nearest(self.shapes[s][0], at)
        nearest, tied = nearest_on_lines(segments, at)
        if tied.any():
            nearest[tied] = _shapely_nearest(self.shapes[s][0], at[tied])
        return nearest

    def _detect(self, position: np.ndarray, alive: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(point, distance) of every robot and shape: the shape's nearest point (`_nearest`) for the
        robots that the bounding boxes of the shape's parts do not already put out of range."""
        n, m = len(position), len(self.shapes)
        point = np.full((n, m, 2), np.nan)
        distance = np.full((n, m), np.nan)
        ranges = self._ranges(n)
        for s, (_, thickness) in enumerate(self.shapes):
            # the distance to the boxes is at most the shape's; the margin keeps out only robots that
            # shapely's rounding could not bring within range
            beyond = box_distance(position, position, self.boxes[s]) - thickness > ranges + BOX_MARGIN
            near = np.flatnonzero(alive & ~beyond)
            if not len(near):
                continue
            at = position[near]
            nearest = self._nearest(s, at)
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


def _shapely_nearest(geom: shapely.Geometry, at: np.ndarray) -> np.ndarray:
    """Shapely's (GEOS's) nearest point of `geom` to each position (k, 2)."""
    found = shapely.shortest_line(geom, shapely.points(at))
    return shapely.get_coordinates(found).reshape(len(at), 2, 2)[:, 0]


def nearest_on_lines(segments: np.ndarray, position: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The nearest point of the segments (m, 2, 2) to each position (k, 2), computed as GEOS computes a
    line's nearest point (each segment's distance as `Distance::pointToSegment`, its point as
    `LineSegment::closestPoint`, the nearest segment's point kept), and whether another segment is
    exactly as near with another point (a tie GEOS breaks in the order of its own index, so its
    answer is to be asked; a position not finite counts as tied). Compiled."""
    point = np.full((len(position), 2), np.nan)
    tied = np.zeros(len(position), dtype=bool)
    _nearest_on_lines(np.ascontiguousarray(segments, dtype=float),
                      np.ascontiguousarray(position, dtype=float), point, tied)
    return point, tied


@njit(cache=True)
def _nearest_on_lines(segments: np.ndarray, position: np.ndarray, point: np.ndarray,
                      tied: np.ndarray) -> None:
    """`nearest_on_lines` into (point, tied), which come as NaN and False."""
    for k in range(len(position)):
        px, py = position[k, 0], position[k, 1]
        if not (np.isfinite(px) and np.isfinite(py)):
            tied[k] = True
            continue
        best = np.inf
        for i in range(len(segments)):
            ax, ay, bx, by = segments[i, 0, 0], segments[i, 0, 1], segments[i, 1, 0], segments[i, 1, 1]
            da = np.sqrt((px - ax) * (px - ax) + (py - ay) * (py - ay))
            if ax == bx and ay == by:
                dist, qx, qy = da, ax, ay
            else:
                dx, dy = bx - ax, by - ay
                len2 = dx * dx + dy * dy
                r = ((px - ax) * dx + (py - ay) * dy) / len2
                db = np.sqrt((px - bx) * (px - bx) + (py - by) * (py - by))
                if r <= 0.0:
                    dist = da
                elif r >= 1.0:
                    dist = db
                else:
                    dist = abs(((ay - py) * dx - (ax - px) * dy) / len2) * np.sqrt(len2)
                if px == ax and py == ay:
                    r = 0.0
                elif px == bx and py == by:
                    r = 1.0
                if 0.0 < r < 1.0:
                    qx, qy = ax + r * dx, ay + r * dy
                elif da < db:
                    qx, qy = ax, ay
                else:
                    qx, qy = bx, by
            if dist < best:
                best = dist
                point[k, 0], point[k, 1] = qx, qy
                tied[k] = False
            elif dist == best and (qx != point[k, 0] or qy != point[k, 1]):
                tied[k] = True
