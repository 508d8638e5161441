"""Sweep coverage: a line of robots perpendicular to a boundary B, spaced d, sweeping along B at v_0.

The targets (Cheng & Savkin 2011; docs/algorithms.md, "Sweep"): the
boundary segment at the formation's foot (the one nearest the robot closest
to B) gives the direction phi_b and the normal n_B toward the robots' side;
robots are ordered by distance from B, z_1 nearest; the foot p_b is the mean
of s_{z_i} - i d n_B projected on the segment's line; robot z_i's target is
p_b + i d n_B.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely
from numba import njit
from pydantic import Field

from sim2d.params import Finite, Length, Parameters
from sim2d.tasks.registry import TASKS
from sim2d.tasks.targets import TargetTask, check_sweep_speed, smoothness
from sim2d.types import SweepInfo, Trajectory, wrap
from sim2d.world.geometry import WALL_RADIUS, Polyline, world_walls
from sim2d.world.schema import WorldCheckError

CONTACT_GAP = 0.01  # m: a robot's surface this close to a solid boundary counts as pressed on it


class SweepParams(Parameters):
    """The sweep's own `[task]` keys, told to every robot."""

    spacing: Length = Field(description="d, m: the spacing of the line (below min(R_c, R_b))")
    sweep_speed: Finite = Field(description="v_0, m/s: the speed along B")


@dataclass(frozen=True)
class SweepFoot:
    """The boundary segment at each team's foot: its start (B, 2), direction phi_b (B,) and
    normal n_B (B, 2)."""

    start: np.ndarray
    direction: np.ndarray
    normal: np.ndarray


@njit(cache=True)
def _foot_segments(position: np.ndarray, alive: np.ndarray, start: np.ndarray, tangent: np.ndarray,
                   length: np.ndarray, seg: np.ndarray) -> None:
    """Into seg[b]: the segment nearest team b's alive robot nearest the polyline (the first of
    equal robots, then of equal segments). A robot's distance from segment s is |p - (a_s + l t_s)|,
    l its projection on the segment clipped to [0, length_s]."""
    for b in range(len(position)):
        best, closest = np.inf, 0
        for r in range(position.shape[1]):
            if alive[b, r]:
                d = np.inf
                for s in range(len(start)):
                    d = min(d, _from_segment(position[b, r], start[s], tangent[s], length[s]))
                if d < best:
                    best, closest = d, r
        best, seg[b] = np.inf, 0
        for s in range(len(start)):
            d = _from_segment(position[b, closest], start[s], tangent[s], length[s])
            if d < best:
                best, seg[b] = d, s


@njit(cache=True, inline="always")
def _from_segment(p: np.ndarray, a: np.ndarray, t: np.ndarray, length: float) -> float:
    """|p - (a + l t)|, l = (p - a) . t clipped to [0, length]."""
    along = min(max((p[0] - a[0]) * t[0] + (p[1] - a[1]) * t[1], 0.0), length)
    gx = p[0] - (a[0] + along * t[0])
    gy = p[1] - (a[1] + along * t[1])
    return np.sqrt(gx * gx + gy * gy)


@njit(cache=True)
def _keys(position: np.ndarray, alive: np.ndarray, start: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """(B, n): each alive robot's distance from its team's foot along n_B, (p - start) . n_B; inf
    for the others (so that a sort puts them last)."""
    teams, n = alive.shape
    key = np.empty((teams, n))
    for b in range(teams):
        for r in range(n):
            key[b, r] = ((position[b, r, 0] - start[b, 0]) * normal[b, 0]
                         + (position[b, r, 1] - start[b, 1]) * normal[b, 1]) if alive[b, r] else np.inf
    return key


@njit(cache=True)
def _placed(position: np.ndarray, alive: np.ndarray, order: np.ndarray, start: np.ndarray,
            normal: np.ndarray, t: np.ndarray, spacing: float, out: np.ndarray) -> None:
    """Into out (B, n, 2): robot z_k's target p_b + k d n_B (z_k the k-th of `order`, k from 1), NaN
    for the robots not alive. p_b is the foot `start` plus the projection on the segment's direction
    `t` of the mean of s_{z_k} - k d n_B less the foot, the mean summed robot after robot in order,
    as a cumulative sum adds them (k d is float(k) d, then times n_B, as numpy broadcasts it)."""
    teams, n = alive.shape
    for b in range(teams):
        count = 0
        for r in range(n):
            count += alive[b, r]
        first = order[b, 0]  # 1 d is d itself
        sx = position[b, first, 0] - spacing * normal[b, 0]
        sy = position[b, first, 1] - spacing * normal[b, 1]
        for k in range(1, count):
            step = np.float64(k + 1) * spacing
            sx += position[b, order[b, k], 0] - step * normal[b, 0]
            sy += position[b, order[b, k], 1] - step * normal[b, 1]
        along = (sx / count - start[b, 0]) * t[b, 0] + (sy / count - start[b, 1]) * t[b, 1]
        x, y = start[b, 0] + along * t[b, 0], start[b, 1] + along * t[b, 1]
        for k in range(n):
            r = order[b, k]
            if alive[b, r]:
                step = np.float64(k + 1) * spacing
                out[b, r, 0], out[b, r, 1] = x + step * normal[b, 0], y + step * normal[b, 1]
            else:
                out[b, r, 0], out[b, r, 1] = np.nan, np.nan


QUICK_SORT_FROM = 8192  # keys from which numpy's unstable sort and a check beat its stable sort


def _stable_order(key: np.ndarray) -> np.ndarray:
    """np.argsort(key, axis=1, kind="stable"). From QUICK_SORT_FROM keys on, numpy's unstable sort
    where it leaves every row strictly increasing: the one order that sorts keys all different (3-4.5x
    faster from 10^4 keys, 2-5x slower, with its check, below a few thousand)."""
    if key.size >= QUICK_SORT_FROM:
        order = np.argsort(key, axis=1)
        ranked = np.take_along_axis(key, order, axis=1)
        if (ranked[:, 1:] > ranked[:, :-1]).all():
            return order
    return np.argsort(key, axis=1, kind="stable")


@TASKS.register("sweep")
class Sweep(TargetTask):
    """The line perpendicular to the first [[boundary]], on its `side`, moving along it.

    `team_targets` computes the targets of B teams (a lockstep batch's
    worlds) at once, in two compiled passes about numpy's cosines of the
    feet and its stable sort; each team's are what it alone would get, bit
    for bit (element-wise arithmetic, and the mean summed robot after robot;
    tests/tasks/test_sweep_targets.py holds the numpy it equals).
    """

    Params = SweepParams
    headline = ("formation_error", "periods_to_form", "spacing_error", "min_separation", "max_speed")

    def check(self) -> None:
        """A sweep needs a [[boundary]]."""
        if not self.world.boundary:
            raise WorldCheckError("task.kind", "a sweep task needs a [[boundary]]")
        self.boundary = self.world.boundary[0]
        self.polyline = Polyline(self.boundary.points)
        check_sweep_speed(self.world, self.settings.sweep_speed)

    def told(self) -> dict[str, SweepInfo]:
        """The line's spacing and speed along B, and the team's side of B, told to every robot."""
        settings = self.settings
        return {"sweep": SweepInfo(settings.spacing, settings.sweep_speed, self.world.boundary[0].side)}

    def warnings(self, physical: bool) -> list[str]:
        """An obstacle across the line a robot sweeps (its i d offset of B on the team's side, i = 1..n):
        that robot must go around it."""
        side = 1.0 if self.boundary.side == "left" else -1.0  # shapely offsets to the left when > 0
        boundary = shapely.LineString(self.boundary.points)
        spacing, n = self.settings.spacing, self.world.team_size
        lines = [shapely.offset_curve(boundary, side * i * spacing) for i in range(1, n + 1)]
        out = []
        walls = world_walls(self.world)
        for j, polygon in enumerate(walls.polygons):
            obstacle = shapely.Polygon(polygon).buffer(self.world.largest_radius)
            crossed = [i + 1 for i, line in enumerate(lines) if line.intersects(obstacle)]
            if crossed:
                robots = ", ".join(map(str, crossed))
                out.append(f"{walls.polygon_key(j)}: it lies across the lines the sweep's robots {robots} "
                           f"(counted from boundary[0], {spacing:g} m apart) sweep along: they must go "
                           "around it")
        return out

    def feet(self, position: np.ndarray, alive: np.ndarray) -> SweepFoot:
        """Each team's segment nearest its alive robot closest to B, with n_B toward the robots'
        side ((B, n, 2) positions, (B, n) alive; every team has an alive robot)."""
        line = self.polyline
        seg = np.empty(len(position), dtype=np.int64)
        _foot_segments(position, alive, line.start, line.tangent, line.length, seg)
        side = (1.0, -1.0) if self.boundary.side == "right" else (-1.0, 1.0)  # n_B = side * (t_y, t_x)
        return SweepFoot(line.start[seg], line.angle[seg], line.tangent[seg][:, ::-1] * side)

    def targets(self, position: np.ndarray) -> np.ndarray:
        """Each robot's target p_b + i d n_B (robots ordered by distance from B, z_1 nearest)."""
        return self.team_targets(position[None], np.ones((1, len(position)), dtype=bool))[0]

    def team_targets(self, position: np.ndarray, alive: np.ndarray) -> np.ndarray:
        """`targets` of the alive robots of B teams ((B, n, 2) positions, (B, n) alive; every team
        has an alive robot), NaN for the others."""
        foot = self.feet(position, alive)
        t = np.stack([np.cos(foot.direction), np.sin(foot.direction)], axis=-1)
        order = _stable_order(_keys(position, alive, foot.start, foot.normal))  # alive first, z_1 nearest
        out = np.empty_like(position)
        _placed(position, alive, order, foot.start, foot.normal, t, self.settings.spacing, out)
        return out

    def boundary_periods(self, traj: Trajectory) -> dict[str, int]:
        """Periods with some alive robot on the wrong side of B, and with one pressed against it.

        The side is the boundary sensor's (nearest point, local segment); pressed
        means the robot's surface within 1 cm of the wall's surface.
        """
        want = 1 if self.boundary.side == "left" else -1
        period, robot = np.nonzero(traj.alive)  # every alive robot of every period, located at once
        reach = self.world.per_robot("radius")[robot] + WALL_RADIUS + CONTACT_GAP  # each its own disc
        _, _, distance, side = self.polyline.locate(traj.position[period, robot])
        return {"periods_across_boundary": len(np.unique(period[side == -want])),
                "periods_against_boundary": len(np.unique(period[distance <= reach]))}

    def shape_metrics(self, traj: Trajectory, position: np.ndarray, alive: np.ndarray
                      ) -> dict[str, Any]:
        """Spacing, heading and sweep-speed errors; turning and retreat; boundary crossings."""
        foot = self.feet(position[None], np.ones((1, len(position)), dtype=bool))
        phi_b = float(foot.direction[0])
        start, normal = foot.start[0], foot.normal[0]
        d = self.settings.spacing
        t = np.array([np.cos(phi_b), np.sin(phi_b)])
        dist = np.sort((position - start) @ normal)
        gaps = np.diff(np.concatenate([[0.0], dist]))
        metrics: dict[str, Any] = {
            "spacing_error": float(np.abs(gaps - d).max()),
            "heading_error": float(np.abs(wrap(traj.heading[-1][alive] - phi_b)).max()),
        }
        if len(traj.t) > 1:
            step = (traj.position[-1] - traj.position[-2])[alive] @ t / (traj.t[-1] - traj.t[-2])
            metrics["sweep_speed_error"] = float(abs(step.mean() - self.settings.sweep_speed))
        metrics |= smoothness(traj, float(self.polyline.angle[0]))
        metrics |= self.boundary_periods(traj)
        return metrics
