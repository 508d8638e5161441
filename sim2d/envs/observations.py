"""What a robot senses, as a learner's observation: its own measurements and its neighbours' messages.

Each robot's observation is a dict of arrays, every one in its own frame
(x ahead, y to its left) where it is a place, from what the simulation hands
its controller (`sim2d.types.Perception`) and nothing else:

- `own` (6,): alive (1 or 0), speed (m/s), cos and sin of its measured
  heading, its measured position x, y (m); bounds [0, 1], +- the top speed,
  [-1, 1], the reach box;
- `neighbours` (K, 5): the K nearest robots it hears: the position each
  sent, relative, x and y (m); cos and sin of the heading it sent, relative
  to its own; 1 for a slot that holds one; bounds +- the message reach,
  [-1, 1], [0, 1];
- `boundary` (5,), with a `[[boundary]]`: detected, the nearest boundary
  point x, y (m), cos and sin of the boundary's direction relative to its
  heading; bounds [0, 1], +- R_b, [-1, 1];
- `obstacle` (3,), with obstacles or solid walls: detected, the nearest
  obstacle or wall point x, y (m); bounds [0, 1], +- R_s;
- `ranges` (rays,), with `[robots.range_sensor]`: each ray's reading (m);
  bounds [0, max_range];
- `landmarks` (L, 2), with landmarks: each one's place x, y (m); bounds
  +- the landmark reach.

Positions and headings are measured ones (`[noise] position` and
`heading`); a neighbour's are what its message carries (`[network] delay`,
`bits` and the lost links apply: the graph is this period's as delivered). The
bounds are finite and hold what a run can produce, with noise clipped:

- top speed: the robots' (`sim2d.world.resources.top_speed`, wheel noise
  counted);
- the reach box: the deployment's bounding box (region or poses, and the
  poses of robots that join or are moved) grown by the top speed times the
  run's duration, plus four standard deviations of position noise;
- the message reach: R_c, plus twice the top speed times `delay` control
  periods, half a `bits` grid step, and eight standard deviations of
  position noise; for a law that hears its Voronoi neighbours wherever they
  are, the reach box's diagonal;
- R_b and R_s grow by four standard deviations of position noise; the
  landmark reach is the farthest any landmark is from a corner of the
  reach box.

A value beyond its bound (position noise beyond its four standard
deviations, a disc pushed faster than its drive goes) is clipped to it. A
robot that is not alive (failed, or not joined yet) observes zeros.
`flat` joins the entries into one vector per robot, in the dict's key
order (`gymnasium.spaces.flatten` gives the same).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from gymnasium import spaces
from numba import njit

from sim2d.types import Perception, neighbourhood
from sim2d.world.geometry import world_walls
from sim2d.world.loading import controller_class
from sim2d.world.resources import top_speed
from sim2d.world.schema import World

NEIGHBOURS = 6  # neighbour slots in an observation
NOISE_SIGMAS = 4.0  # position noise counted in the bounds, in standard deviations


def reach_box(world: World) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) corners of the box every robot stays in: the bounding box of the deployment and of
    the poses robots join or are moved to, grown by the top speed times the duration (and the
    position noise)."""
    points = [np.asarray(t.deploy.region if t.deploy.region is not None else [p[:2] for p in t.deploy.poses])
              for t in world.teams]
    points += [np.asarray([pose[:2] for event in world.event for pose in event.join]).reshape(-1, 2),
               np.asarray([move.to[:2] for event in world.event for move in event.move]).reshape(-1, 2)]
    xy = np.vstack(points)
    margin = top_speed(world)[1] * world.run.duration + NOISE_SIGMAS * world.noise.position
    return xy.min(axis=0) - margin, xy.max(axis=0) + margin


@dataclass(frozen=True)
class ObservationLayout:
    """The observation of a world's robots: which entries it has, their bounds, and `observe`."""

    bounds: dict[str, tuple[np.ndarray, np.ndarray]]  # per entry, (low, high) of one robot's
    neighbours: int
    dtype: type
    flat: bool

    @classmethod
    def of(cls, world: World, neighbours: int = NEIGHBOURS, dtype: type = np.float32,
           flat: bool = False) -> ObservationLayout:
        """The layout of `world`'s robots with `neighbours` slots (see the module docstring)."""
        if neighbours < 0:
            raise ValueError(f"neighbours must be 0 or more, got {neighbours}")
        speed = top_speed(world)[1]
        low, high = reach_box(world)
        noise = NOISE_SIGMAS * world.noise.position
        network, T = world.network, world.run.control_period
        if neighbourhood(controller_class(world)) == "voronoi":
            hears = float(np.hypot(*(high - low)))
        else:
            grid = 2.0 * world.comm_range / 2**network.bits if network.bits else 0.0
            hears = world.comm_range + 2.0 * speed * network.delay * T + grid / 2 + 2 * noise
        bounds = {
            "own": (np.array([0.0, -speed, -1.0, -1.0, *low]), np.array([1.0, speed, 1.0, 1.0, *high])),
            "neighbours": (np.tile([-hears, -hears, -1.0, -1.0, 0.0], (neighbours, 1)),
                           np.tile([hears, hears, 1.0, 1.0, 1.0], (neighbours, 1))),
        }
        if world.boundary:
            r = world.boundary_range + noise
            bounds["boundary"] = (np.array([0.0, -r, -r, -1.0, -1.0]), np.array([1.0, r, r, 1.0, 1.0]))
        walls = world_walls(world)
        if walls.polygons or len(walls.segments):
            r = world.sensing_range + noise
            bounds["obstacle"] = (np.array([0.0, -r, -r]), np.array([1.0, r, r]))
        sensor = world.robots.range_sensor
        if sensor is not None:
            bounds["ranges"] = (np.zeros(sensor.rays), np.full(sensor.rays, sensor.max_range))
        if world.landmark:
            corners = np.array([[x, y] for x in (low[0], high[0]) for y in (low[1], high[1])])
            at = np.array([lm.at for lm in world.landmark])
            far = float(np.hypot(*(corners[:, None] - at[None]).transpose(2, 0, 1)).max())
            bounds["landmarks"] = (np.full((len(at), 2), -far), np.full((len(at), 2), far))
        return cls({key: bounds[key] for key in sorted(bounds)}, neighbours, dtype, flat)

    def space(self, robots: int | None = None) -> spaces.Space:
        """One robot's observation space (`robots`: the stacked space of that many)."""
        def box(low: np.ndarray, high: np.ndarray) -> spaces.Box:
            if robots is not None:
                low = np.broadcast_to(low, (robots, *low.shape))
                high = np.broadcast_to(high, (robots, *high.shape))
            return spaces.Box(low.astype(self.dtype), high.astype(self.dtype), dtype=self.dtype)

        if self.flat:
            return box(*(np.concatenate([b.reshape(-1) for b in pair]) for pair in zip(*self.bounds.values(),
                                                                                       strict=True)))
        return spaces.Dict({key: box(*pair) for key, pair in self.bounds.items()})

    def observe(self, p: Perception) -> dict[str, np.ndarray] | np.ndarray:
        """Every robot's observation, stacked: {key: (n, ...)} (or (n, size) when flat); row i only from
        robot i's own measurements and the messages it receives."""
        n, alive = p.n, p.alive
        c, s = np.cos(p.heading), np.sin(p.heading)
        parts = {"own": np.column_stack([alive, p.speed, c, s, p.position])}
        parts["neighbours"] = self._neighbours(p, c, s)
        if "boundary" in self.bounds:
            b = p.boundary
            x, y = _ahead(b.point - p.position, c, s)
            rel = b.direction - p.heading
            parts["boundary"] = np.column_stack([b.detected, x, y, np.cos(rel), np.sin(rel)])
        if "obstacle" in self.bounds:
            point, distance = p.obstacles.nearest()
            x, y = _ahead(point - p.position, c, s)
            parts["obstacle"] = np.column_stack([~np.isnan(distance), x, y])
        if "ranges" in self.bounds:
            parts["ranges"] = p.ranges
        if "landmarks" in self.bounds:
            at = np.asarray(p.task.landmarks, dtype=float)
            d = at[None, :, :] - p.position[:, None, :]
            parts["landmarks"] = np.stack(_ahead(d, c[:, None], s[:, None]), axis=-1)
        out = {}
        for key, (low, high) in self.bounds.items():  # within the bounds; 0 (clipped) for NaN and the dead
            value = np.ascontiguousarray(parts[key], dtype=np.float64).reshape(n, -1)
            bounded = np.empty(value.shape, dtype=self.dtype)
            _bounded(value, np.asarray(alive, dtype=bool), low.reshape(-1), high.reshape(-1), bounded)
            out[key] = bounded.reshape(n, *low.shape)
        if self.flat:
            return np.concatenate([value.reshape(n, -1) for value in out.values()], axis=1)
        return out

    def _neighbours(self, p: Perception, c: np.ndarray, s: np.ndarray) -> np.ndarray:
        """(n, K, 5): each robot's K nearest heard robots by their messages, nearest first (ties by index)."""
        n, k = p.n, self.neighbours
        out = np.zeros((n, k, 5))
        g = p.neighbours
        if not k or not g.nnz:
            return out
        link = np.full(n * k, -1, dtype=np.int64)
        _slots(g.indptr, g.indices, p.sent_position, p.position, c, s, out, link)
        filled = np.flatnonzero(link >= 0)
        rel = p.sent_heading[g.indices[link[filled]]] - p.heading[filled // k]
        slots = out.reshape(n * k, 5)
        slots[filled, 2] = np.cos(rel)
        slots[filled, 3] = np.sin(rel)
        return out


def _ahead(d: np.ndarray, c: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World-frame offsets d (..., 2) in the frame of a robot whose heading has cosine c and sine s:
    (ahead, to the left)."""
    return c * d[..., 0] + s * d[..., 1], -s * d[..., 0] + c * d[..., 1]


@njit(cache=True)
def _bounded(value: np.ndarray, alive: np.ndarray, low: np.ndarray, high: np.ndarray,
             out: np.ndarray) -> None:
    """out[i, j]: value[i, j] within [low[j], high[j]], or 0 within them where the value is NaN or
    robot i is not alive, in out's dtype: np.clip, isnan, where and astype in one pass, value for
    value (a zero clipped to a bound of zero may keep the other sign than numpy's loop gives it)."""
    n, m = value.shape
    for i in range(n):
        for j in range(m):
            v = value[i, j]
            if v != v or not alive[i]:
                v = 0.0
            v = v if v > low[j] else low[j]
            out[i, j] = v if v < high[j] else high[j]


@njit(cache=True)
def _slots(indptr: np.ndarray, cols: np.ndarray, sent: np.ndarray, position: np.ndarray, c: np.ndarray,
           s: np.ndarray, out: np.ndarray, link: np.ndarray) -> None:
    """Each robot's K nearest heard robots into `out` (n, K, 5): the sent position ahead and to the
    left (`_ahead`'s arithmetic) and 1 (the relative heading's cosine and sine are left to numpy), and
    into `link` (n K,) the link each slot holds; nearest first (by x^2 + y^2: libm's hypot took 60 % of
    the pass), ties by column, NaN distances last (`np.lexsort((cols, x**2 + y**2, rows))`'s order
    within a row), a row's links sorted by insertion (a robot hears a few) in scratch rows as long as
    the longest."""
    k, rows = out.shape[1], len(indptr) - 1
    most = 0
    for row in range(rows):
        most = max(most, indptr[row + 1] - indptr[row])
    x, y, distance = np.empty(most), np.empty(most), np.empty(most)
    order = np.empty(most, dtype=np.int64)
    for row in range(rows):
        start, end = indptr[row], indptr[row + 1]
        heard = cols[start:end]
        for j in range(end - start):
            dx = sent[heard[j], 0] - position[row, 0]
            dy = sent[heard[j], 1] - position[row, 1]
            x[j] = c[row] * dx + s[row] * dy
            y[j] = -s[row] * dx + c[row] * dy
            distance[j] = x[j] * x[j] + y[j] * y[j]
            place = j
            while place > 0 and _before(distance, heard, j, order[place - 1]):
                order[place] = order[place - 1]
                place -= 1
            order[place] = j
        for place in range(min(k, end - start)):
            j = order[place]
            out[row, place, 0], out[row, place, 1], out[row, place, 4] = x[j], y[j], 1.0
            link[row * k + place] = start + j


@njit(cache=True)
def _before(distance: np.ndarray, cols: np.ndarray, a: int, b: int) -> bool:
    """Whether link a comes before link b: nearer, or as near (both NaN too) with the smaller column."""
    da, db = distance[a], distance[b]
    if da == db or (np.isnan(da) and np.isnan(db)):
        return cols[a] < cols[b]
    return not np.isnan(da) and (np.isnan(db) or da < db)
