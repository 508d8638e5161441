"""The static geometry of a world as plain segments and polygons.

One source for the physics (pymunk walls), sensing and plots, so all three
agree on where a wall is.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from numba import njit

from sim2d.world.maps import map_obstacles
from sim2d.world.schema import World

WALL_RADIUS = 0.025
"""Half-thickness of every wall segment (m): walls with thickness do not let fast discs tunnel."""


def nearest_on_segments(position: np.ndarray, a: np.ndarray, b: np.ndarray
                        ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(f, segment, d^2) of every position (n, 2) among the segments a[i] b[i] (m, 2 each): the
    nearest point, the last of the segments equally near (so at a vertex of a polyline the one
    ahead), and the squared distance. A segment's nearest point is its end itself where the
    projection falls beyond it, so two segments meeting at a vertex tie exactly there. A position
    with a NaN coordinate gets NaN, segment m - 1 and d^2 infinity (compiled)."""
    n = len(position)
    f, seg, d2 = np.full((n, 2), np.nan), np.full(n, len(a) - 1, dtype=np.int64), np.full(n, np.inf)
    _nearest(position, a, b, f, seg, d2)
    return f, seg, d2


@njit(cache=True)
def _nearest(position: np.ndarray, a: np.ndarray, b: np.ndarray, f: np.ndarray, seg: np.ndarray,
             d2: np.ndarray) -> None:
    """`nearest_on_segments` into (f, seg, d2), which come as it leaves a NaN position."""
    for k in range(len(position)):
        px, py = position[k, 0], position[k, 1]
        for i in range(len(a)):
            ax, ay = a[i, 0], a[i, 1]
            dx, dy = b[i, 0] - ax, b[i, 1] - ay
            t = ((px - ax) * dx + (py - ay) * dy) / (dx * dx + dy * dy)
            if t <= 0.0:
                fx, fy = ax, ay
            elif t >= 1.0:
                fx, fy = b[i, 0], b[i, 1]
            else:
                fx, fy = ax + t * dx, ay + t * dy
            e = (px - fx) * (px - fx) + (py - fy) * (py - fy)
            if e <= d2[k]:
                d2[k] = e
                seg[k] = i
                f[k, 0] = fx
                f[k, 1] = fy


class Polyline:
    """A polyline's segments (starts, unit tangents, lengths, directions) and nearest points on it.

    The one description of a boundary's segments, for the boundary sensor and
    the sweep's formation targets.
    """

    def __init__(self, points: list[tuple[float, float]]) -> None:
        p = np.asarray(points, dtype=float)
        d = np.diff(p, axis=0)
        self.length = np.hypot(d[:, 0], d[:, 1])
        self.start, self.end = p[:-1], p[1:]
        self.tangent = d / self.length[:, None]
        self.angle = np.arctan2(d[:, 1], d[:, 0])

    def nearest(self, position: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The nearest point f on the polyline of every position, and the index of its segment.

        At a vertex the segment is the one ahead (in vertex order): of segments equally near, the
        last.
        """
        f, seg, _ = nearest_on_segments(np.asarray(position, dtype=float).reshape(-1, 2), self.start,
                                        self.end)
        return f, seg

    def locate(self, position: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(f, segment, distance, side) of every position: the nearest point, its segment, how far,
        and +1 left of the polyline's direction there, -1 right."""
        f, seg = self.nearest(position)
        rel = position - f
        t = self.tangent[seg]
        side = np.where(t[:, 0] * rel[:, 1] - t[:, 1] * rel[:, 0] >= 0.0, 1, -1)
        return f, seg, np.hypot(rel[:, 0], rel[:, 1]), side


@dataclass(frozen=True)
class Walls:
    """Solid segments (m, 2, 2) of a world, the world key each belongs to (`arena`, `map`,
    `boundary[i]`, `corridor`), its obstacle polygons and the key of each (`obstacle[i]`, or
    `map (piece j)`; `obstacle[i]` by position when not given)."""

    segments: np.ndarray
    keys: tuple[str, ...]
    polygons: tuple[np.ndarray, ...]
    polygon_keys: tuple[str, ...] = ()

    def polygon_key(self, i: int) -> str:
        """The world key of obstacle polygon i."""
        return self.polygon_keys[i] if self.polygon_keys else f"obstacle[{i}]"

    def groups(self) -> list[tuple[str, np.ndarray]]:
        """(key, segments) of each wall, in order."""
        keys = np.array(self.keys, dtype=object)
        return [(key, self.segments[keys == key]) for key in dict.fromkeys(self.keys)]

    def shapes(self) -> list[tuple[str, shapely.Geometry, float]]:
        """(key, prepared geometry, half-thickness) of each obstacle (`obstacle[i]`, a polygon, 0)
        and then each wall (its key, its segments, WALL_RADIUS): the solid geometry as the
        detectors, the placement rule and the contact measures see it."""
        shapes = [(self.polygon_key(i), shapely.Polygon(p), 0.0) for i, p in enumerate(self.polygons)]
        shapes += [(key, shapely.MultiLineString(list(segs)), WALL_RADIUS) for key, segs in self.groups()]
        for _, geom, _ in shapes:
            shapely.prepare(geom)
        return shapes


def corridor_walls(axis: tuple[tuple[float, float], tuple[float, float]], width: float
                   ) -> np.ndarray:
    """The two walls (2, 2, 2) parallel to the axis, `width / 2` either side of it."""
    a, b = np.asarray(axis, dtype=float)
    t = (b - a) / np.linalg.norm(b - a)
    normal = np.array([-t[1], t[0]])
    off = 0.5 * width * normal
    return np.array([[a + off, b + off], [a - off, b - off]])


def polyline_segments(points: list[tuple[float, float]]) -> np.ndarray:
    """Consecutive vertex pairs (m, 2, 2) of a polyline."""
    p = np.asarray(points, dtype=float)
    return np.stack([p[:-1], p[1:]], axis=1)


def _box(low, high) -> np.ndarray:
    (x0, y0), (x1, y1) = low, high
    return polyline_segments([(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)])


def world_walls(world: World) -> Walls:
    """Every solid segment (arena, the map's extent, solid boundaries, corridor) and obstacle polygon
    (the world's, then the map's occupied cells: `sim2d.world.maps`)."""
    segs: list[np.ndarray] = []
    keys: list[str] = []
    if world.arena is not None and world.arena.solid:
        segs.append(_box(world.arena.min, world.arena.max))
        keys += ["arena"] * 4
    polygons = [np.asarray(o.polygon, dtype=float) for o in world.obstacle]
    polygon_keys = [f"obstacle[{i}]" for i in range(len(polygons))]
    if world.map is not None:
        pieces, box = map_obstacles(world.map)
        segs.append(_box(*box))
        keys += ["map"] * 4
        polygons += pieces
        polygon_keys += [f"map (piece {j})" for j in range(len(pieces))]
    for i, b in enumerate(world.boundary):
        if b.solid:
            segs.append(polyline_segments(b.points))
            keys += [f"boundary[{i}]"] * (len(b.points) - 1)
    if world.corridor is not None:
        segs.append(corridor_walls(world.corridor.axis, world.corridor.width))
        keys += ["corridor"] * 2
    segments = np.concatenate(segs) if segs else np.empty((0, 2, 2))
    return Walls(segments, tuple(keys), tuple(polygons), tuple(polygon_keys))
