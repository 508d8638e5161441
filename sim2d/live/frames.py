"""What the live page is sent: the scene once (JSON), then one binary row per period.

A row is little-endian, in this order:

- header, 5 x uint32: period k, robots n, links m, rays per robot r (0
  without `[robots.range_sensor]`), flags (1: targets follow, 2: Voronoi
  cell edges follow);
- float32 x (n), y (n), heading (n); uint8 state (n: 0 absent, 1 alive,
  2 failed), padded with zeros to a multiple of 4 bytes;
- with targets: float32 target x (n), y (n) (NaN where none);
- uint32 links (2 m: each link's two robots);
- float32 metrics (one per name the scene lists, NaN where undefined);
- float32 range readings (n r, m; NaN for a robot not alive);
- with cells: uint32 e, then float32 segments (4 e: x0, y0, x1, y1).

The replay page (`sim2d.output.replay`) draws the same rows from its
recorded arrays with the same player (`sim2d/output/player.js`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import shapely

from sim2d.cell_list import upper_links
from sim2d.measure.consensus import circular_spread
from sim2d.output.plots import partition
from sim2d.output.render import follow_window
from sim2d.output.replay import world_scene
from sim2d.sim.simulation import Observation
from sim2d.types import Task, covered_density, covered_region
from sim2d.world.events import arrival_periods
from sim2d.world.schema import World

TARGETS, CELLS = 1, 2  # flags of a row


def scene(world: World, task: Task, first: Observation) -> dict[str, Any]:
    """The static part of the page: geometry, sizes, ranges, the metrics' names, the view; `task`
    the run's, `first` an observation of it (the team's size, whether it has targets)."""
    region = covered_region(task)
    density = covered_density(task)
    static, geometry = world_scene(world)
    points = [*geometry, first.state.position,
              *(np.asarray(t.deploy.region or [], dtype=float).reshape(-1, 2) for t in world.teams)]
    if region is not None:
        points.append(np.asarray(region.exterior.coords))
    every = np.vstack([p for p in points if len(p)] or [np.zeros((1, 2))])
    every = every[np.isfinite(every).all(axis=1)]
    spec = world.robots.range_sensor
    window = follow_window(world, first.state.position[None], first.perception.alive[None])[0]
    return static | {
        "n": first.perception.n, "T": world.run.control_period, "periods": world.run.periods,
        "seed": world.run.seed,
        "sensing_range": world.sensing_range,
        "rays": None if spec is None else {"count": spec.rays, "fov": spec.fov, "max_range": spec.max_range},
        "metrics": metric_names(first),
        "region": None if region is None else [np.asarray(r.coords).tolist()
                                               for r in (region.exterior, *region.interiors)],
        "density": [] if density is None else [
            {"at": at.tolist(), "sigma": float(sigma), "weight": float(weight)}
            for at, sigma, weight in zip(density.at, density.sigma, density.weight, strict=True)],
        "box": [every.min(axis=0).tolist(), every.max(axis=0).tolist()],
        "window": float(window.max()),
    }


def metric_names(obs: Observation) -> list[str]:
    """The per-period metrics a row carries (the replay's): the formation error for a task with
    targets."""
    names = ["alive", "neighbours", "heading_spread"]
    return [*names, "formation_error"] if obs.target is not None else names


def metrics(obs: Observation, names: list[str]) -> np.ndarray:
    """The row's metrics: robots alive, their mean neighbours, heading spread, formation error."""
    p = obs.perception
    alive = p.alive
    count = int(alive.sum())
    degree = np.diff(p.neighbours.indptr) if p.neighbours is not None else np.zeros(p.n)
    out = {"alive": count, "neighbours": degree[alive].mean() if count else 0.0,
           "heading_spread": circular_spread(obs.state.heading[alive])}
    if obs.target is not None and count:
        err = np.linalg.norm(obs.state.position - obs.target, axis=1)[alive]
        out["formation_error"] = float(np.nanmax(err)) if np.isfinite(err).any() else math.nan
    return np.array([out.get(k, math.nan) for k in names], dtype="<f4")


def links(obs: Observation) -> np.ndarray:
    """(m, 2) the period's links, each once (i < j)."""
    graph = obs.perception.neighbours
    if graph is None:
        return np.empty((0, 2), dtype="<u4")
    return upper_links(graph.indptr, graph.indices).astype("<u4")


def cell_edges(world: World, region: Any, obs: Observation) -> np.ndarray:
    """(e, 4) the edges of the alive robots' cells in the task's `region` (none without;
    `sim2d.output.plots.partition`)."""
    alive = obs.perception.alive
    if region is None or alive.sum() < 2:
        return np.empty((0, 4), dtype="<f4")
    edges = []
    for cell in partition(world, obs.state.position, alive, region):
        for part in shapely.get_parts(cell):
            if isinstance(part, shapely.Polygon):
                for ring in (part.exterior, *part.interiors):
                    xy = np.asarray(ring.coords)
                    edges.append(np.column_stack([xy[:-1], xy[1:]]))
    return np.vstack(edges).astype("<f4") if edges else np.empty((0, 4), dtype="<f4")


def states(world: World, obs: Observation) -> np.ndarray:
    """(n,) each robot's state byte at the observation's period: 0 absent, 1 alive, 2 failed."""
    present = arrival_periods(world) <= obs.perception.k
    return np.where(obs.perception.alive, 1, np.where(present, 2, 0))


def row(world: World, obs: Observation, state: np.ndarray, names: list[str], region: Any = None) -> bytes:
    """One period of `world` as the page's binary row (the module docstring's layout); `state` the (n,)
    state bytes (0 absent, 1 alive, 2 failed); with a `region`, the robots' cells in it."""
    p, s = obs.perception, obs.state
    n = p.n
    pairs = links(obs)
    ranges = p.ranges
    rays = 0 if ranges is None else ranges.shape[1]
    edges = None if region is None else cell_edges(world, region, obs)
    flags = (TARGETS if obs.target is not None else 0) | (CELLS if edges is not None else 0)
    parts = [np.array([p.k, n, len(pairs), rays, flags], dtype="<u4"),
             s.position[:, 0].astype("<f4"), s.position[:, 1].astype("<f4"), s.heading.astype("<f4"),
             np.concatenate([state.astype("u1"), np.zeros(-n % 4, dtype="u1")])]
    if obs.target is not None:
        parts += [obs.target[:, 0].astype("<f4"), obs.target[:, 1].astype("<f4")]
    parts += [pairs.reshape(-1), metrics(obs, names)]
    if ranges is not None:
        parts.append(np.where(p.alive[:, None], ranges, np.nan).astype("<f4").reshape(-1))
    if edges is not None:
        parts += [np.array([len(edges)], dtype="<u4"), edges.reshape(-1)]
    return b"".join(np.ascontiguousarray(a).tobytes() for a in parts)
