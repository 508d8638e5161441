"""The range sensor: distances along each robot's rays to walls, obstacles and other robots.

Every ray is cast at once in numpy against the surfaces near its robot:
the walls (each a capsule, the physics' segment of half-thickness
WALL_RADIUS: two offset faces and two round ends), the obstacles' edges,
and the discs of the other robots present. Only surfaces within the
sensor's range of a robot are tried (cKDTrees of the faces' and edges'
pieces, of the round ends and of the robots), so the cost grows with what
each robot can see, not with the size of the world. A ray that hits
nothing within `max_range` reads `max_range`; a ray from inside a wall or
an obstacle reads 0.
"""

from __future__ import annotations

import numpy as np
import shapely
from scipy.spatial import cKDTree

from sim2d.types import TWO_PI, wrap
from sim2d.world.geometry import WALL_RADIUS, Walls


def ray_angles(rays: int, fov: float) -> np.ndarray:
    """The rays' directions relative to the heading: evenly spaced over a full turn, or spanning
    [-fov / 2, fov / 2] (one ray: straight ahead)."""
    if fov >= TWO_PI - 1e-12:
        return np.arange(rays) * (TWO_PI / rays)
    if rays == 1:
        return np.zeros(1)
    return np.linspace(-fov / 2, fov / 2, rays)


def _hit_edges(ox: np.ndarray, oy: np.ndarray, dx: np.ndarray, dy: np.ndarray,
               start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """Distance along rays (unit dx, dy) from (ox, oy) to the segments start->end ((k, 2) each;
    the others (k,)): inf for a miss or a parallel ray."""
    ex, ey = end[:, 0] - start[:, 0], end[:, 1] - start[:, 1]
    rx, ry = start[:, 0] - ox, start[:, 1] - oy
    denom = dx * ey - dy * ex
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (rx * ey - ry * ex) / denom
        u = (rx * dy - ry * dx) / denom
    return np.where((denom != 0) & (t >= 0) & (u >= 0) & (u <= 1), t, np.inf)


def _hit_discs(fx: np.ndarray, fy: np.ndarray, dx: np.ndarray, dy: np.ndarray, radius: float
               ) -> np.ndarray:
    """Distance along rays (unit dx, dy) to a disc of `radius`, each ray's origin at (fx, fy) from
    the disc's centre (arrays of one shape): inf for a miss, 0 from inside."""
    b = fx * dx + fy * dy
    c = fx * fx + fy * fy - radius * radius
    disc = b * b - c
    t = -b - np.sqrt(np.maximum(disc, 0.0))
    return np.where(c <= 0, 0.0, np.where((disc >= 0) & (t >= 0), t, np.inf))


def _near(origins: cKDTree, targets: cKDTree, reach: float) -> tuple[np.ndarray, np.ndarray]:
    """(rows, cols): every origin (row) and target (col) within `reach` of each other."""
    pairs = origins.sparse_distance_matrix(targets, reach, output_type="ndarray")
    return pairs["i"].astype(np.intp), pairs["j"].astype(np.intp)


class RangeSensor:
    """Casts `rays` rays over `fov` from each robot's centre, to `max_range`.

    `noise` is the standard deviation (m) of Gaussian noise added to every
    reading (drawn from each world's sensing generator; readings stay in
    [0, max_range]). One sensor reads a batch's worlds side by side, their
    walls the same and their robots seeing only their own world's.
    """

    def __init__(self, walls: Walls, radius: float, rays: int, fov: float, max_range: float,
                 noise: float = 0.0) -> None:
        self.angles = ray_angles(rays, fov)
        self.full_turn = rays == 1 or fov >= TWO_PI - 1e-12  # one ray: no field of view to clip to
        self.cos, self.sin = np.cos(self.angles), np.sin(self.angles)
        self.radius, self.max_range, self.noise = radius, max_range, noise
        seg = walls.segments
        along = seg[:, 1] - seg[:, 0]
        unit = along / np.hypot(along[:, 0], along[:, 1])[:, None]
        side = WALL_RADIUS * np.column_stack([-unit[:, 1], unit[:, 0]])
        edges = [(seg[:, 0] + side, seg[:, 1] + side), (seg[:, 0] - side, seg[:, 1] - side)]
        edges += [(poly, np.roll(poly, -1, axis=0)) for poly in walls.polygons]
        # every edge cut into pieces no longer than the reach, found by their midpoints: a piece
        # holds a point within max_range of a robot only if its midpoint is within reach of it
        self.reach = max(max_range, 2.0 * WALL_RADIUS)  # a robot inside a wall finds its faces
        start = np.concatenate([e[0] for e in edges]).reshape(-1, 2)
        end = np.concatenate([e[1] for e in edges]).reshape(-1, 2)
        cuts = np.maximum(np.ceil(np.hypot(*(end - start).T) / self.reach).astype(np.intp), 1)
        edge = np.repeat(np.arange(len(start)), cuts)
        part = np.arange(len(edge)) - np.repeat(np.cumsum(cuts) - cuts, cuts)
        lo, hi = (part / cuts[edge])[:, None], ((part + 1) / cuts[edge])[:, None]
        self.start = start[edge] + lo * (end - start)[edge]
        self.end = start[edge] + hi * (end - start)[edge]
        self.pieces = cKDTree(0.5 * (self.start + self.end)) if len(edge) else None
        self.caps = seg.reshape(-1, 2)  # the walls' round ends
        self.cap_tree = cKDTree(self.caps) if len(self.caps) else None
        polygons = [shapely.Polygon(p) for p in walls.polygons]
        self.boxes = np.array([p.bounds for p in polygons]).reshape(-1, 4)
        self.polygons = shapely.union_all(polygons) if polygons else None
        self.lines = shapely.MultiLineString(list(seg)) if len(seg) else None
        for geom in (self.polygons, self.lines):
            if geom is not None:
                shapely.prepare(geom)

    def read(self, position: np.ndarray, heading: np.ndarray, alive: np.ndarray, present: np.ndarray,
             rngs: list[np.random.Generator] | None = None) -> np.ndarray:
        """(n, rays) readings of the alive robots (NaN rows for the others); the discs of every
        present robot (joined, failed or not) of the same world block rays. `rngs`: each world's
        sensing generator, for the noise, B worlds of n / B robots side by side (rows b n / B ..
        (b + 1) n / B world b's, its noise drawn as alone); None: one world, without noise."""
        n, m = len(position), len(self.angles)
        team = n if rngs is None else n // len(rngs)
        out = np.full((n, m), np.nan)
        sensing = np.flatnonzero(alive)
        if not len(sensing):
            return out
        origin = position[sensing]
        mine = heading[sensing]
        ch, sh = np.cos(mine)[:, None], np.sin(mine)[:, None]
        dx, dy = ch * self.cos - sh * self.sin, sh * self.cos + ch * self.sin  # (sensing, rays)
        best = np.full((len(sensing), m), np.inf)
        flat = best.reshape(-1)

        def discs(rows: np.ndarray, centres: np.ndarray, radius: float) -> None:
            """The rays of robot rows[p] toward the disc of `radius` at centres[p]."""
            fx, fy = origin[rows, 0] - centres[:, 0], origin[rows, 1] - centres[:, 1]
            half = np.arcsin(np.minimum(radius / np.maximum(np.hypot(fx, fy), 1e-300), 1.0))
            half[fx * fx + fy * fy <= radius * radius] = np.pi  # from inside, every ray
            pair, ray = self._rays_within(np.arctan2(-fy, -fx), half, mine[rows])
            rows = rows[pair]
            hit = _hit_discs(fx[pair], fy[pair], dx[rows, ray], dy[rows, ray], radius)
            np.minimum.at(flat, rows * m + ray, hit)

        origins = cKDTree(origin)
        rows = cols = np.empty(0, np.intp)
        if self.pieces is not None:
            rows, cols = _near(origins, self.pieces, 1.5 * self.reach)  # reach + half a piece
        # only these can be inside a wall or an obstacle: near an edge, or in an obstacle's bounding box
        x, y = origin[:, 0, None], origin[:, 1, None]
        b = self.boxes.T
        in_box = ((x >= b[0]) & (y >= b[1]) & (x <= b[2]) & (y <= b[3])).any(axis=1)
        near = np.union1d(rows, np.flatnonzero(in_box))
        if len(rows):  # the rays of robot rows[p] between the bearings of edge piece cols[p]'s ends
            a, b = self.start[cols] - origin[rows], self.end[cols] - origin[rows]
            to_a, to_b = np.arctan2(a[:, 1], a[:, 0]), np.arctan2(b[:, 1], b[:, 0])
            arc = wrap(to_b - to_a)
            pair, ray = self._rays_within(to_a + arc / 2, np.abs(arc) / 2, mine[rows])
            rows, cols = rows[pair], cols[pair]
            hit = _hit_edges(origin[rows, 0], origin[rows, 1], dx[rows, ray], dy[rows, ray],
                             self.start[cols], self.end[cols])
            np.minimum.at(flat, rows * m + ray, hit)
        if self.cap_tree is not None:
            rows, cols = _near(origins, self.cap_tree, self.max_range + WALL_RADIUS)
            discs(rows, self.caps[cols], WALL_RADIUS)
        others = np.flatnonzero(present)
        if len(others) > 1:  # each pair of present robots of a world once, then from each end that senses
            reach = self.max_range + self.radius  # worlds apart by more than the reach in a third axis
            apart = np.column_stack([position[others], (others // team) * (2.0 * reach + 1.0)])
            pairs = others[cKDTree(apart).query_pairs(reach, output_type="ndarray")]
            slot = np.full(n, -1)
            slot[sensing] = np.arange(len(sensing))
            rows, cols = slot[pairs.reshape(-1)], pairs[:, ::-1].reshape(-1)
            keep = rows >= 0
            discs(rows[keep], position[cols[keep]], self.radius)
        best[near[self._inside(origin[near])]] = 0.0
        reading = np.minimum(best, self.max_range)
        if self.noise > 0 and rngs is not None:
            ends = np.searchsorted(sensing, np.arange(len(rngs) + 1) * team)
            for rng, lo, hi in zip(rngs, ends[:-1], ends[1:], strict=True):
                if hi > lo:
                    reading[lo:hi] = np.clip(reading[lo:hi] + rng.normal(0.0, self.noise, (hi - lo, m)),
                                             0.0, self.max_range)
        out[sensing] = reading
        return out

    def _rays_within(self, bearing: np.ndarray, half: np.ndarray, heading: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray]:
        """(pair, ray) of every ray of a pair's robot (heading) within `half` of the absolute
        `bearing` (half >= pi: every ray)."""
        m = len(self.angles)
        half = half + 1e-9  # the exact hit test decides; a window only leaves out rays that miss
        start = self.angles[0]
        step = self.angles[1] - start if m > 1 else TWO_PI
        if self.full_turn:
            bearing = np.mod(bearing - heading - start, TWO_PI)
            lo = np.ceil((bearing - half) / step).astype(np.intp)
            count = np.minimum(np.floor((bearing + half) / step).astype(np.intp) - lo + 1, m)
        else:
            bearing = wrap(bearing - heading) - start
            lo = np.maximum(np.ceil((bearing - half) / step).astype(np.intp), 0)
            hi = np.minimum(np.floor((bearing + half) / step).astype(np.intp), m - 1)
            count = np.maximum(hi - lo + 1, 0)
        every = half >= np.pi
        lo[every], count[every] = 0, m
        pair = np.repeat(np.arange(len(bearing)), count)
        ray = lo[pair] + np.arange(len(pair)) - np.repeat(np.cumsum(count) - count, count)
        return pair, np.mod(ray, m)

    def _inside(self, position: np.ndarray) -> np.ndarray:
        """Which positions lie inside an obstacle or a wall (their rays read 0)."""
        inside = np.zeros(len(position), dtype=bool)
        if self.polygons is not None:
            inside |= shapely.contains_xy(self.polygons, position[:, 0], position[:, 1])
        if self.lines is not None:
            inside |= shapely.distance(self.lines, shapely.points(position)) < WALL_RADIUS
        return inside


def scan_surfaces(position: np.ndarray, heading: np.ndarray, ranges: np.ndarray, angles: np.ndarray,
                  max_range: float, radius: float, full_turn: bool) -> tuple[np.ndarray, np.ndarray]:
    """The surface points a range scan shows each robot and their distances from it ((n, 2 rays, 2)
    and (n, 2 rays), NaN where none), as `ObstacleView.surfaces` gives the map's: its hits
    o_k (a reading below max_range, at the reading along the ray) joined into a polyline where two
    neighbouring rays' hits are less than a robot's diameter apart (a gap the robot could not pass
    through anyway), and, per robot, the nearest point of each such segment and each hit joined to
    no other (`full_turn`: the last ray neighbours the first). A flat face between two rays is then
    seen where it is, with its own normal; a corner between two rays is cut by the chord, nearer
    than the surface."""
    reading = ranges.astype(float)
    hit = reading < max_range
    bearing = heading[:, None] + angles
    point = position[:, None, :] + reading[..., None] * np.stack([np.cos(bearing), np.sin(bearing)], axis=-1)
    nxt = np.roll(np.arange(len(angles)), -1)
    a, b = point, point[:, nxt]
    joined = hit & hit[:, nxt] & (np.hypot(*(b - a).transpose(2, 0, 1)) < 2.0 * radius)
    if not full_turn:  # the last ray does not neighbour the first
        joined[:, -1] = False
    along = b - a
    length2 = np.einsum("ikj,ikj->ik", along, along)
    scale = np.where(joined & (length2 > 0), length2, 1.0)  # two hits on one spot: that spot
    t = np.clip(np.einsum("ikj,ikj->ik", position[:, None, :] - a, along) / scale, 0.0, 1.0)
    nearest = np.where(joined[..., None], a + t[..., None] * along, np.nan)
    alone = hit & ~joined & ~np.roll(joined, 1, axis=1)
    surface = np.concatenate([nearest, np.where(alone[..., None], point, np.nan)], axis=1)
    gap = surface - position[:, None, :]
    return surface, np.hypot(gap[..., 0], gap[..., 1])
