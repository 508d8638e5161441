"""Initial poses: explicit, or drawn at random in a polygon region."""

from __future__ import annotations

import numpy as np
import shapely
from numba import njit
from scipy.spatial import cKDTree

from sim2d.cell_list import cell_list_graph, upper_links
from sim2d.sim.network import disk_graph
from sim2d.world.placement import Placement
from sim2d.world.schema import Robots, World, WorldCheckError, team_keys

DRAW_TRIES = 200
POINT_TRIES = 200


@njit(cache=True)
def _first_drawn(pairs: np.ndarray, keep: np.ndarray) -> None:
    """In draw order, candidate j is left out (keep[j] False) when it clashes with an earlier one
    still kept; `pairs` (i < j) are the clashes. A candidate's fate depends on earlier ones only, so
    the clashes are taken by their later candidate (a counting sort)."""
    n = len(keep)
    start = np.zeros(n + 1, dtype=np.int64)
    for k in range(len(pairs)):
        start[pairs[k, 1] + 1] += 1
    for j in range(n):
        start[j + 1] += start[j]
    earlier = np.empty(len(pairs), dtype=np.int64)
    at = start[:-1].copy()
    for k in range(len(pairs)):
        j = pairs[k, 1]
        earlier[at[j]] = pairs[k, 0]
        at[j] += 1
    for j in range(n):
        if keep[j]:
            for k in range(start[j], start[j + 1]):
                if keep[earlier[k]]:
                    keep[j] = False
                    break


@njit(cache=True)
def _connected(indptr: np.ndarray, indices: np.ndarray) -> bool:
    """Whether the undirected graph of CSR rows (indptr, indices) is one component: every vertex
    reached from vertex 0 (a search in one compiled pass; scipy's connected_components checks and
    converts its input at a cost of about 0.2 ms a draw, a third of a small team's deployment)."""
    n = len(indptr) - 1
    if n < 2:
        return True
    seen = np.zeros(n, dtype=np.bool_)
    stack = np.empty(n, dtype=np.int64)
    seen[0], stack[0] = True, 0
    top, reached = 1, 1
    while top:
        top -= 1
        i = stack[top]
        for k in range(indptr[i], indptr[i + 1]):
            j = indices[k]
            if not seen[j]:
                seen[j] = True
                stack[top] = j
                top += 1
                reached += 1
    return reached == n


def _draw_positions(region: shapely.Polygon, place: Placement, n: int, gap: float,
                    rng: np.random.Generator, taken: np.ndarray, room: np.ndarray) -> np.ndarray | None:
    """n points inside `region` where a robot may stand (`place`), pairwise at least `gap` apart
    and at least `room[j]` from each point `taken[j]` (robots of other teams; rejection sampling).

    Candidates are drawn in batches of four times the points still wanted and
    taken in draw order, each if it lies at least `gap` from every point taken
    before it. A batch is looked at in pieces of the points wanted, in order,
    until enough are taken (a candidate's fate depends on those before it
    only, so the points are those of the whole batch): the clashes among the
    points taken and a piece (found by the compiled cell list,
    `sim2d.cell_list`; no two points taken clash) are settled in draw
    order by one compiled pass (`_first_drawn`).
    """
    xmin, ymin, xmax, ymax = region.bounds
    shapely.prepare(region)
    points = np.empty((0, 2))
    for _ in range(POINT_TRIES):
        need = n - len(points)
        batch = rng.uniform((xmin, ymin), (xmax, ymax), size=(4 * need + 8, 2))
        for first in range(0, len(batch), need + 8):
            cand = _kept(batch[first:first + need + 8], region, place, gap, points, taken, room)
            points = np.vstack([points, cand[:n - len(points)]])
            if len(points) == n:
                return points
    return None


def _kept(cand: np.ndarray, region: shapely.Polygon, place: Placement, gap: float, points: np.ndarray,
          taken: np.ndarray, room: np.ndarray) -> np.ndarray:
    """The candidates, in draw order, that `_draw_positions` takes after `points`."""
    cand = cand[shapely.contains_xy(region, cand[:, 0], cand[:, 1])]
    cand = cand[place.clear(cand)]
    if len(taken) and len(cand):  # the pairs nearer than the largest room, then each pair's own
        near = cKDTree(cand).sparse_distance_matrix(cKDTree(taken), room.max(), output_type="ndarray")
        clash = np.zeros(len(cand), dtype=bool)
        clash[near["i"][near["v"] < room[near["j"]]]] = True
        cand = cand[~clash]
    both = np.vstack([points, cand])  # the points taken, then the candidates, in draw order
    pairs = (upper_links(*cell_list_graph(both, gap)).astype(np.int64) if len(both) > 1
             else np.empty((0, 2), dtype=np.int64))  # i < j, at most gap apart
    keep = np.ones(len(both), dtype=bool)
    _first_drawn(pairs[np.hypot(*(both[pairs[:, 0]] - both[pairs[:, 1]]).T) < gap], keep)
    return cand[keep[len(points):]]


def _stated(team: Robots, rng: np.random.Generator) -> np.ndarray:
    """A team's explicit poses, a heading drawn from its `heading` range where a pose has none."""
    d = team.deploy
    poses = np.array([(*p[:2], p[2] if len(p) == 3 else np.nan) for p in d.poses])
    drawn = np.isnan(poses[:, 2])
    poses[drawn, 2] = rng.uniform(d.heading[0], d.heading[1], size=int(drawn.sum()))
    return poses


def deploy(world: World, rng: np.random.Generator) -> np.ndarray:
    """(n, 3) poses [x, y, theta] in robot order (a mixed team's team after team).

    Explicit poses without a heading get one drawn from the `heading` range.

    A random deployment keeps robot discs apart (centres at least the two
    radii plus 1 mm apart) and where a robot may stand (`sim2d.world.placement`:
    clear of obstacles and walls, inside the arena and the corridor, on the team's
    side of solid boundaries) and, with `connected = true`, redraws until the disk graph of
    radius R_c is connected; both with bounded tries and an error naming
    `robots.deploy` (a team's `team[i].deploy`) when the region cannot hold the team.
    """
    teams, keys = world.teams, team_keys(world)
    fixed = {t: _stated(team, rng) for t, team in enumerate(teams) if team.deploy.poses is not None}
    if len(fixed) == len(teams):
        return np.vstack([fixed[t] for t in range(len(teams))])
    connected = any(team.deploy.connected for team in teams)
    places = {t: (shapely.Polygon(team.deploy.region), Placement(world, team.radius))
              for t, team in enumerate(teams) if t not in fixed}
    for _ in range(DRAW_TRIES):
        poses = dict(fixed)
        for t, (key, team) in enumerate(zip(keys, teams, strict=True)):
            if t in poses:
                continue
            d, r = team.deploy, team.radius
            placed = [t_ for t_ in range(len(teams)) if t_ in poses]
            taken = np.vstack([poses[t_][:, :2] for t_ in placed]) if placed else np.empty((0, 2))
            room = (np.concatenate([np.full(teams[t_].count, teams[t_].radius) for t_ in placed]) + r + 1e-3
                    if placed else np.empty(0))
            pos = _draw_positions(*places[t], team.count, 2.0 * r + 1e-3, rng, taken, room)
            if pos is None:
                raise WorldCheckError(
                    f"{key}.deploy.region",
                    f"could not place {team.count} non-overlapping robots of radius {r} m "
                    f"in the region, clear of obstacles and walls{' and the other teams' if placed else ''}, "
                    f"after {POINT_TRIES} rounds of sampling",
                )
            poses[t] = np.column_stack([pos, rng.uniform(d.heading[0], d.heading[1], size=team.count)])
        out = np.vstack([poses[t] for t in range(len(teams))])
        if not connected:
            return out
        alive = np.ones(len(out), dtype=bool)
        graph = disk_graph(out[:, :2], alive, world.comm_range)
        if _connected(graph.indptr, graph.indices):
            return out
    key = next(k for k, team in zip(keys, teams, strict=True) if team.deploy.connected)
    raise WorldCheckError(
        f"{key}.deploy.connected",
        f"no connected deployment (disk graph of radius R_c = {world.comm_range} m) found in "
        f"{DRAW_TRIES} draws: enlarge robots.comm_range or shrink {key}.deploy.region",
    )
