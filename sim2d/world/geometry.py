"""The static geometry of a world as plain segments and polygons.

One source for the physics (pymunk walls), sensing and plots, so all three
agree on where a wall is.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim2d.world.schema import World


@dataclass(frozen=True)
class Walls:
    """Solid segments (m, 2, 2) and polygons of a world."""

    segments: np.ndarray
    polygons: tuple[np.ndarray, ...]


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


def world_walls(world: World) -> Walls:
    """Every solid segment (arena, solid boundaries, corridor) and obstacle polygon."""
    segs: list[np.ndarray] = []
    if world.arena is not None and world.arena.solid:
        (x0, y0), (x1, y1) = world.arena.min, world.arena.max
        corners = [(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)]
        segs.append(polyline_segments(corners))
    for b in world.boundary:
        if b.solid:
            segs.append(polyline_segments(b.points))
    if world.corridor is not None:
        segs.append(corridor_walls(world.corridor.axis, world.corridor.width))
    segments = np.concatenate(segs) if segs else np.empty((0, 2, 2))
    polygons = tuple(np.asarray(o.polygon, dtype=float) for o in world.obstacle)
    return Walls(segments, polygons)
