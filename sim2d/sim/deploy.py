"""Initial poses: explicit, or drawn at random in a polygon region."""

from __future__ import annotations

import numpy as np
import shapely
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from sim2d.sim.network import disk_graph
from sim2d.world.placement import Placement
from sim2d.world.schema import World, WorldCheckError

DRAW_TRIES = 200
POINT_TRIES = 200


def _draw_positions(region: shapely.Polygon, place: Placement, n: int, gap: float,
                    rng: np.random.Generator) -> np.ndarray | None:
    """n points inside `region` where a robot may stand (`place`), pairwise at least `gap` apart
    (rejection sampling).

    Candidates are drawn in batches and taken in draw order, each if it lies
    at least `gap` from every point taken before it; the neighbour searches
    are cKDTree queries, so only candidates that clash with an earlier one
    are looked at one by one.
    """
    xmin, ymin, xmax, ymax = region.bounds
    shapely.prepare(region)
    points = np.empty((0, 2))
    for _ in range(POINT_TRIES):
        need = n - len(points)
        cand = rng.uniform((xmin, ymin), (xmax, ymax), size=(4 * need + 8, 2))
        cand = cand[shapely.contains_xy(region, cand[:, 0], cand[:, 1])]
        cand = cand[place.clear(cand)]
        keep = np.ones(len(cand), dtype=bool)
        if len(points) and len(cand):
            _, nearest = cKDTree(points).query(cand)
            keep = np.hypot(*(points[nearest] - cand).T) >= gap
        pairs = cKDTree(cand).query_pairs(gap, output_type="ndarray")  # i < j
        pairs = pairs[np.hypot(*(cand[pairs[:, 0]] - cand[pairs[:, 1]]).T) < gap]
        for i, j in pairs[np.argsort(pairs[:, 1], kind="stable")].tolist():
            if keep[i] and keep[j]:  # j comes after i, which is taken: j is not
                keep[j] = False
        points = np.vstack([points, cand[keep][:need]])
        if len(points) == n:
            return points
    return None


def deploy(world: World, rng: np.random.Generator) -> np.ndarray:
    """(n, 3) poses [x, y, theta] in robot order.

    Explicit poses without a heading get one drawn from the `heading` range.

    A random deployment keeps robot discs apart (centres at least 2 radii plus
    1 mm apart) and where a robot may stand (`sim2d.world.placement`: clear
    of obstacles and walls, inside the arena and the corridor, on the team's
    side of solid boundaries) and, with `connected = true`, redraws until the disk graph of
    radius R_c is connected; both with bounded tries and an error naming
    `robots.deploy` when the region cannot hold the team.
    """
    spec = world.robots
    d = spec.deploy
    if d.poses is not None:
        poses = np.array([(*p[:2], p[2] if len(p) == 3 else np.nan) for p in d.poses])
        drawn = np.isnan(poses[:, 2])
        poses[drawn, 2] = rng.uniform(d.heading[0], d.heading[1], size=int(drawn.sum()))
        return poses
    region, place = shapely.Polygon(d.region), Placement(world)
    for _ in range(DRAW_TRIES):
        pos = _draw_positions(region, place, spec.count, 2.0 * spec.radius + 1e-3, rng)
        if pos is None:
            raise WorldCheckError(
                "robots.deploy.region",
                f"could not place {spec.count} non-overlapping robots of radius {spec.radius} m "
                f"in the region, clear of obstacles and walls, after {POINT_TRIES} rounds of sampling",
            )
        heading = rng.uniform(d.heading[0], d.heading[1], size=spec.count)
        if not d.connected:
            return np.column_stack([pos, heading])
        alive = np.ones(spec.count, dtype=bool)
        graph = disk_graph(pos, alive, world.comm_range)
        if connected_components(graph, directed=False)[0] == 1:
            return np.column_stack([pos, heading])
    raise WorldCheckError(
        "robots.deploy.connected",
        f"no connected deployment (disk graph of radius R_c = {world.comm_range} m) found in "
        f"{DRAW_TRIES} draws: enlarge robots.comm_range or shrink robots.deploy.region",
    )
