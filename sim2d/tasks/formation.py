"""Formation metrics of coverage runs (ALGORITHMS.md 7), computed per recorded period.

- Sweep: the boundary segment at the formation's foot (the one nearest the
  robot closest to B) gives the direction phi_b and the normal n_B toward
  the robots' side; robots are ordered by distance from B, z_1 nearest; the
  foot p_b is the mean of s_{z_i} - i d n_B projected on the segment's line;
  robot z_i's error is ||s_{z_i} - (p_b + i d n_B)||.
- Barrier: robots sorted by q = u . (s - L1); error ||s_{z_i} - h_i||,
  h_i = L1 + i D / (n + 1) u.
- Corridor: robots sorted across the corridor; the targets are evenly
  spaced (d1 - d2) / (n + 1) across it, at the team's mean position along it.

Only robots alive at a period count, and n is their number.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim2d.sim.recorder import Trajectory
from sim2d.sim.sensing import BoundarySensor
from sim2d.sim.space import WALL_RADIUS
from sim2d.types import wrap
from sim2d.world.events import event_period
from sim2d.world.schema import World


def _segments(points: list[tuple[float, float]]) -> tuple[np.ndarray, np.ndarray]:
    p = np.asarray(points, dtype=float)
    d = np.diff(p, axis=0)
    return p[:-1], d / np.linalg.norm(d, axis=1)[:, None]


@dataclass(frozen=True)
class SweepFoot:
    """The boundary segment at the formation's foot: its start, direction phi_b and normal n_B."""

    start: np.ndarray
    direction: float
    normal: np.ndarray


def sweep_foot(world: World, position: np.ndarray) -> SweepFoot:
    """The segment nearest the robot closest to B, with n_B toward the robots' side."""
    boundary = world.boundary[0]
    pts = np.asarray(boundary.points, dtype=float)
    start, tangent = _segments(boundary.points)
    rel = position[:, None, :] - start[None]
    along = np.clip((rel * tangent[None]).sum(-1), 0.0, np.linalg.norm(pts[1:] - start, axis=1))
    foot = start[None] + along[..., None] * tangent[None]
    dist = np.linalg.norm(position[:, None, :] - foot, axis=-1)  # (robots, segments)
    seg = int(np.argmin(dist[int(np.argmin(dist.min(axis=1)))]))
    t = tangent[seg]
    normal = np.array([t[1], -t[0]]) if boundary.side == "right" else np.array([-t[1], t[0]])
    return SweepFoot(start[seg], float(np.arctan2(t[1], t[0])), normal)


def sweep_targets(world: World, position: np.ndarray) -> np.ndarray:
    """Each robot's target p_b + i d n_B (robots ordered by distance from B, z_1 nearest)."""
    foot = sweep_foot(world, position)
    d = float(world.controller.params["spacing"])
    t = np.array([np.cos(foot.direction), np.sin(foot.direction)])
    order = np.argsort((position - foot.start) @ foot.normal, kind="stable")
    i = np.arange(1, len(position) + 1)[:, None]
    mean = (position[order] - i * d * foot.normal).mean(axis=0)
    p_b = foot.start + ((mean - foot.start) @ t) * t
    out = np.empty_like(position)
    out[order] = p_b + i * d * foot.normal
    return out


def barrier_targets(world: World, position: np.ndarray) -> np.ndarray:
    """Each robot's evenly spaced point h_i between the landmarks L1 and L2 (ordered along u)."""
    l1, l2 = (np.asarray(lm.at, dtype=float) for lm in world.landmark[:2])
    span = np.linalg.norm(l2 - l1)
    u = (l2 - l1) / span
    order = np.argsort((position - l1) @ u, kind="stable")
    i = np.arange(1, len(position) + 1)[:, None]
    out = np.empty_like(position)
    out[order] = l1 + i * span / (len(position) + 1) * u
    return out


def corridor_frame(world: World) -> tuple[np.ndarray, np.ndarray, float, float]:
    """(m, l, d2, d1): the corridor direction, its right normal l, and the walls at l . p = d."""
    a, b = (np.asarray(p, dtype=float) for p in world.corridor.axis)
    m = (b - a) / np.linalg.norm(b - a)
    normal = np.array([m[1], -m[0]])
    c = float(normal @ a)
    half = world.corridor.width / 2
    return m, normal, c - half, c + half


def corridor_targets(world: World, position: np.ndarray) -> np.ndarray:
    """Each robot's target: evenly spaced across the corridor, at the team's mean position along it."""
    m, normal, d2, d1 = corridor_frame(world)
    q = position @ normal
    order = np.argsort(q, kind="stable")
    i = np.arange(1, len(position) + 1)
    across = d2 + i * (d1 - d2) / (len(position) + 1)
    out = np.empty_like(position)
    out[order] = across[:, None] * normal + (position @ m).mean() * m
    return out


TARGETS = {"sweep": sweep_targets, "barrier": barrier_targets, "corridor": corridor_targets}


def targets(world: World, position: np.ndarray) -> np.ndarray:
    """The target point of every robot in `position` for the world's formation task."""
    return TARGETS[world.task.kind](world, position)


def errors(world: World, position: np.ndarray) -> np.ndarray:
    """Each robot's distance to its target point."""
    return np.linalg.norm(position - targets(world, position), axis=1)


def error_series(world: World, traj: Trajectory) -> np.ndarray:
    """Per recorded period, the max error over alive robots (NaN with fewer than one)."""
    out = np.full(len(traj.t), np.nan)
    for k, (pos, alive) in enumerate(zip(traj.position, traj.alive, strict=True)):
        if alive.any():
            out[k] = errors(world, pos[alive]).max()
    return out


def periods_to_form(series: np.ndarray, tolerance: float, start: int = 0) -> int | None:
    """First period (from `start`) after which the error stays below `tolerance`; None if never."""
    above = np.flatnonzero(~(series[start:] < tolerance))
    if len(above) == 0:
        return start
    k = start + int(above[-1]) + 1
    return k if k < len(series) else None


CONTACT_GAP = 0.01  # m: a robot's surface this close to a solid boundary counts as pressed on it


def boundary_periods(world: World, traj: Trajectory) -> dict[str, int]:
    """Periods with some alive robot on the wrong side of B, and with one pressed against it.

    The side is the boundary sensor's (nearest point, local segment); pressed
    means the robot's surface within 1 cm of the wall's surface.
    """
    boundary = world.boundary[0]
    sensor = BoundarySensor(boundary.points, np.inf)
    want = 1 if boundary.side == "left" else -1
    reach = world.robots.radius + WALL_RADIUS + CONTACT_GAP
    across = against = 0
    for pos, alive in zip(traj.position, traj.alive, strict=True):
        view = sensor.view(pos, alive)
        across += bool((view.side[alive] == -want).any())
        against += bool((view.distance[alive] <= reach).any())
    return {"periods_across_boundary": across, "periods_against_boundary": against}


def smoothness(traj: Trajectory, sweep_direction: float | None) -> dict[str, float]:
    """Per robot total turning, worst single-period heading change, distance moved backwards."""
    turn = np.abs(wrap(np.diff(traj.heading, axis=0)))
    total = turn.sum(axis=0)
    out = {"turning_mean": float(total.mean()), "turning_worst": float(total.max()),
           "max_heading_step": float(turn.max(initial=0.0))}
    if sweep_direction is not None:
        t0 = np.array([np.cos(sweep_direction), np.sin(sweep_direction)])
        back = np.maximum(0.0, -(np.diff(traj.position, axis=0) @ t0)).sum(axis=0)
        out |= {"retreat_mean": float(back.mean()), "retreat_worst": float(back.max())}
    return out


def formation_metrics(world: World, traj: Trajectory, physical: bool
                      ) -> dict[str, float | int | None]:
    """formation_error (final max), its mean, spacing, heading and speed errors, periods to form.

    "Formed" means below `task.tolerance`, or `task.physical_tolerance` for
    robots in the physics when the world sets one.
    """
    kind = world.task.kind
    tol = world.task.physical_tolerance if physical else None
    tol = world.task.tolerance if tol is None else tol
    series = error_series(world, traj)
    alive = traj.alive[-1]
    pos = traj.position[-1][alive]
    metrics: dict[str, float | int | None] = {}
    err = errors(world, pos)
    if kind == "sweep":
        foot = sweep_foot(world, pos)
        phi_b = foot.direction
        d = float(world.controller.params["spacing"])
        t = np.array([np.cos(phi_b), np.sin(phi_b)])
        dist = np.sort((pos - foot.start) @ foot.normal)
        gaps = np.diff(np.concatenate([[0.0], dist]))
        metrics["spacing_error"] = float(np.abs(gaps - d).max())
        metrics["heading_error"] = float(np.abs(wrap(traj.heading[-1][alive] - phi_b)).max())
        if len(traj.t) > 1:
            step = (traj.position[-1] - traj.position[-2])[alive] @ t / (traj.t[-1] - traj.t[-2])
            v0 = float(world.controller.params["sweep_speed"])
            metrics["sweep_speed_error"] = float(abs(step.mean() - v0))
        b0 = np.asarray(world.boundary[0].points, dtype=float)
        first = b0[1] - b0[0]
        metrics |= smoothness(traj, float(np.arctan2(first[1], first[0])))
        metrics |= boundary_periods(world, traj)
    else:
        metrics |= smoothness(traj, None)
    metrics["formation_error"] = float(err.max())
    metrics["formation_error_mean"] = float(err.mean())
    metrics["periods_to_form"] = periods_to_form(series, tol)
    if world.event:
        k_event = min(event_period(world, e.at) for e in world.event)
        if 0 < k_event < len(series):
            metrics["formation_error_before_event"] = float(series[k_event - 1])
            reformed = periods_to_form(series, tol, k_event)
            metrics["periods_to_reform"] = None if reformed is None else reformed - k_event
    return metrics
