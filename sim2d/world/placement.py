"""Where a robot may stand: clear of obstacles and walls, inside the arena, on the team's side of
solid boundaries and inside the corridor.

One rule for random deployment (`sim2d.sim.deploy` draws only where it
holds) and for the poses a world file states (`check_placement`, called by
the loader, names the key and the robot of a pose that breaks it).
A robot's disc of radius r is clear of an obstacle when its centre is at
least r from the polygon, and of a wall when at least r + WALL_RADIUS from
the segment (walls have that half-thickness in the physics).
"""

from __future__ import annotations

import numpy as np
import shapely

from sim2d.world.events import arrival_period, event_period
from sim2d.world.geometry import WALL_RADIUS, Polyline, nearest_on_segments, world_walls
from sim2d.world.schema import World, WorldCheckError, team_keys

CLEAR = 0
OBSTACLE = 1
OUTSIDE_ARENA = 2
WALL = 3
BEHIND_BOUNDARY = 4
OUTSIDE_CORRIDOR = 5


class Placement:
    """The static geometry a robot's start pose must respect, prepared for many queries."""

    def __init__(self, world: World, radius: float | None = None) -> None:
        self.world = world
        self.radius = world.teams[0].radius if radius is None else radius  # the robot's (a team's)
        walls = world_walls(world)
        self.obstacles = [(walls.polygon_key(i), shapely.Polygon(p)) for i, p in enumerate(walls.polygons)]
        for _, polygon in self.obstacles:
            shapely.prepare(polygon)
        self.walls = [(key, np.ascontiguousarray(segs[:, 0]), np.ascontiguousarray(segs[:, 1]))
                      for key, segs in walls.groups()]
        arena = world.arena
        self.arena = None
        if arena is not None:
            (x0, y0), (x1, y1) = arena.min, arena.max
            self.arena = (x0 + self.radius, y0 + self.radius, x1 - self.radius, y1 - self.radius)
        self.boundaries = [(i, Polyline(b.points), 1 if b.side == "left" else -1)
                           for i, b in enumerate(world.boundary) if b.solid]  # (index, line, team side)

    def faults(self, xy: np.ndarray) -> np.ndarray:
        """Per position (m, 2), CLEAR or the first rule the robot's disc there breaks."""
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        code = np.full(len(xy), CLEAR)

        def mark(bad: np.ndarray, rule: int) -> None:
            code[(code == CLEAR) & bad] = rule

        if self.arena is not None:
            x0, y0, x1, y1 = self.arena
            mark(~((xy[:, 0] >= x0) & (xy[:, 0] <= x1) & (xy[:, 1] >= y0) & (xy[:, 1] <= y1)),
                 OUTSIDE_ARENA)
        for rule, _, overlaps in self._overlaps(xy):
            mark(overlaps, rule)
        for _, line, team_side in self.boundaries:
            mark(_behind(line, team_side, xy), BEHIND_BOUNDARY)
        if self.world.corridor is not None:
            mark(_outside_corridor(self.world, xy), OUTSIDE_CORRIDOR)
        return code

    def _overlaps(self, xy: np.ndarray):
        """(OBSTACLE or WALL, key, per position whether the disc there overlaps it) of each obstacle
        polygon, then each wall (its distance from the segments' centre lines compiled, as the
        boundary sensor's projection)."""
        r = self.radius
        points = shapely.points(xy) if self.obstacles else None
        for key, polygon in self.obstacles:
            yield OBSTACLE, key, shapely.distance(polygon, points) < r
        for key, a, b in self.walls:
            yield WALL, key, np.sqrt(nearest_on_segments(xy, a, b)[2]) < r + WALL_RADIUS

    def clear(self, xy: np.ndarray) -> np.ndarray:
        """Per position, whether a robot may stand there."""
        return self.faults(xy) == CLEAR

    def describe(self, x: float, y: float, rule: int) -> str:
        """What a robot at (x, y) breaks, naming the world key of the obstacle or wall."""
        r = self.radius
        if rule in (OBSTACLE, WALL):  # the first shape it overlaps, as `faults` found it
            key = next(k for kind, k, overlaps in self._overlaps(np.array([[x, y]]))
                       if kind == rule and overlaps[0])
            if rule == OBSTACLE:
                return f"its disc (radius {r} m) overlaps {key}"
            return f"its disc (radius {r} m) overlaps the wall of {key} (half-thickness {WALL_RADIUS} m)"
        if rule == BEHIND_BOUNDARY:
            i, _, side = next(b for b in self.boundaries if _behind(b[1], b[2], np.array([[x, y]]))[0])
            return (f"it is behind the solid boundary[{i}] (the team is on its "
                    f"{'left' if side > 0 else 'right'})")
        if rule == OUTSIDE_CORRIDOR:
            return "it is outside the corridor's walls"
        return f"its disc (radius {r} m) is not inside the arena"


def _behind(line: Polyline, team_side: int, xy: np.ndarray) -> np.ndarray:
    """Positions on the far side of a boundary from the team, where the boundary separates them
    (the nearest point is not one of its two ends: beyond an end it is the end itself, exactly)."""
    if not len(xy):
        return np.zeros(0, dtype=bool)
    f, _, _, side = line.locate(xy)
    at_end = np.all(f == line.start[0], axis=1) | np.all(f == line.end[-1], axis=1)
    return (side != team_side) & ~at_end


def _outside_corridor(world: World, xy: np.ndarray) -> np.ndarray:
    """Positions beside the corridor's length but beyond one of its walls."""
    a, b = (np.asarray(p, dtype=float) for p in world.corridor.axis)
    length = float(np.linalg.norm(b - a))
    m = (b - a) / length
    rel = xy - a
    along = rel @ m
    across = rel @ np.array([-m[1], m[0]])
    return (along >= 0.0) & (along <= length) & (np.abs(across) > world.corridor.width / 2)


def check_placement(world: World) -> None:
    """Explicit start poses, joins and moves must be placeable, and robots placed at once must not
    overlap (WorldCheckError naming the key and robot): a random deployment keeps the same rules. A
    robot may be moved once it has joined (failed or not)."""
    stated: list[tuple[str, int, float, float, float]] = []  # (key, team index, x, y, when)
    robot = 0
    for key, team in zip(team_keys(world), world.teams, strict=True):
        for i, pose in enumerate(team.deploy.poses or []):
            stated.append((f"{key}.deploy.poses[{i}]", robot + i, pose[0], pose[1], 0.0))
        robot += team.count
    for e, event in enumerate(world.event):
        for j, pose in enumerate(event.join):
            stated.append((f"event[{e}].join[{j}]", robot, pose[0], pose[1], event.at))
            robot += 1
    for e, event in enumerate(world.event):
        for j, move in enumerate(event.move):
            key, k = f"event[{e}].move[{j}]", event_period(world, event.at)
            joins = arrival_period(world, move.robot)
            if joins > k:
                raise WorldCheckError(key, f"robot {move.robot} joins at period {joins}, after this move at "
                                           f"period {k}")
            stated.append((key, move.robot, move.to[0], move.to[1], event.at))
    if not stated:
        return
    xy = np.array([(x, y) for _, _, x, y, _ in stated])
    radius = world.per_robot("radius")[[robot for _, robot, *_ in stated]]
    places = {r: Placement(world, r) for r in np.unique(radius).tolist()}
    faults = np.empty(len(xy), dtype=np.int64)
    for r, place in places.items():
        faults[radius == r] = place.faults(xy[radius == r])
    for (key, robot, x, y, _), r, rule in zip(stated, radius.tolist(), faults, strict=True):
        if rule != CLEAR:
            raise WorldCheckError(key, f"robot {robot} at ({x:g}, {y:g}): {places[r].describe(x, y, rule)}")
    # robots placed at one time (the start, or one event's joins) before any of them moves
    when = np.array([t for *_, t in stated])
    gap = np.hypot(*(xy[:, None] - xy[None]).transpose(2, 0, 1))
    clash = ((gap < radius[:, None] + radius[None]) & (when[:, None] == when[None])
             & np.triu(np.ones_like(gap, bool), 1))
    if clash.any():
        first, second = (int(v) for v in np.argwhere(clash)[np.argmin(np.argwhere(clash)[:, 1])])
        key, robot, x, y, _ = stated[second]
        raise WorldCheckError(key, f"robot {robot} at ({x:g}, {y:g}): its disc (radius {radius[second]:g} m) "
                                   f"overlaps robot {stated[first][1]}'s at ({stated[first][2]:g}, "
                                   f"{stated[first][3]:g})")
