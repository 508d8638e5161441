"""The safety layer (`[safety]`): a command changed as little as possible so that robots keep a clearance.

Between the controller and the robot model, each robot's commanded motion
for the coming period, the displacement d^ = T v (cos theta, sin theta), is
replaced by the nearest displacement d that satisfies a discrete-time
control-barrier condition for everything the robot perceives near it
(`safe_displacement`). For a surface point o at surface distance s beyond
the clearance c (s = |p - o| - r - c for an obstacle or a wall, the obstacle
detector's nearest point of each piece of it within R_s, every wall
segment and every convex piece of an obstacle, so that a robot in a corner
keeps clear of both walls; |p_i - p_j| - 2r - c for a neighbour j, whose position robot i
has by message), with the unit normal n pointing from o to the robot:

    n . d >= -gamma s          (a neighbour: -gamma s / 2, each robot taking half)

so that the margin shrinks by at most the fraction gamma per period and
never turns negative along the straight displacement's first-order change
(the linearised discrete-time barrier of Agrawal & Sreenath 2017, applied
to the single-integrator displacement as in the safety barrier certificates
of Wang, Ames & Egerstedt 2017). The nearest d solves a small quadratic
program per robot, min |d - d^|^2 over those half-planes, solved by
Hildreth's dual coordinate ascent (exact at convergence; all robots at
once). The new command heads along d at |d| / T; the speed is further cut
so that moving along the robot's current heading, which a unicycle keeps
while it turns, satisfies the same conditions.

With `circulation` kappa > 0 (an option; the plain layer is kappa = 0) a
robot whose displacement breaks a bound, by b at most, for the surface
with tangent t = (n_y, -n_x) (clockwise around it), drops the part of its
displacement that runs counter-clockwise along t and adds kappa b along t,
before the projection: a robot driven straight at an obstacle slides
around it instead of waiting in front of it, always the same way round, and
two robots driven at each other pass on their left (the circulation of
"gyroscopic" avoidance; docs/algorithms.md, "Safety", measures both).

With `obstacles = "ranges"` a robot knows of walls, obstacles and other
robots only by its range sensor: the surface points are the scan's
(`sim2d.sim.ranging.scan_surfaces`: its hits, joined into a polyline where
neighbouring rays' hits are closer than a robot's diameter, the nearest
point of each such segment and each hit joined to no other). A flat face
between two rays is then seen where it is, with its own normal; a convex
corner between two rays is cut by the chord, nearer than the surface
(docs/algorithms.md, "From range readings", measures the obstacle worlds).

Each robot uses only its own position and heading, its obstacle detector's
view (or its own range readings) and its neighbours' positions: the layer is
as local as the laws.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from sim2d.sim.ranging import scan_surfaces
from sim2d.types import Command, Perception

SWEEPS = 50  # Hildreth sweeps over the constraints, at most (it stops at a fixed point)


def safe_displacement(wanted: np.ndarray, normal: np.ndarray, bound: np.ndarray, active: np.ndarray
                      ) -> np.ndarray:
    """The d nearest `wanted` (n, 2) with normal[:, k] . d >= bound[:, k] for every active k
    ((n, K, 2), (n, K), (n, K)); the normals are unit vectors.

    Hildreth's sweeps, compiled (`_hildreth`): constraint after constraint,
    every robot's multiplier stepped at once, the sweeps stopping when one
    moves no robot's d; tests/sim/test_safety.py holds the same sweeps in
    numpy and checks them against it bit for bit."""
    d = np.array(wanted, dtype=np.float64)
    used = np.flatnonzero(active.any(axis=0))  # a constraint no robot has never moves d: skipped
    _hildreth(np.ascontiguousarray(normal, dtype=np.float64), np.ascontiguousarray(bound, dtype=np.float64),
              np.ascontiguousarray(active, dtype=np.bool_), used, d)
    return d


@njit(cache=True)
def _hildreth(normal: np.ndarray, bound: np.ndarray, active: np.ndarray, used: np.ndarray, d: np.ndarray
              ) -> None:
    """`safe_displacement`'s sweeps on d in place: for constraint k, each robot's step
    bound - a . d (0 where k is not active), its multiplier max(lam + step, 0) (NaN kept, as numpy's
    maximum keeps it), and, where some robot's multiplier changed, every robot's d moved by its
    change along a."""
    n = len(d)
    lam = np.zeros(bound.shape)
    new = np.empty(n)
    for _ in range(SWEEPS):
        moved = False
        for k in used:
            changed = False
            for i in range(n):
                step = 0.0
                if active[i, k]:
                    step = bound[i, k] - (normal[i, k, 0] * d[i, 0] + normal[i, k, 1] * d[i, 1])
                v = lam[i, k] + step
                new[i] = v if v > 0.0 or v != v else 0.0
                if new[i] - lam[i, k] != 0.0:
                    changed = True
            if changed:
                for i in range(n):
                    change = new[i] - lam[i, k]
                    d[i, 0] += change * normal[i, k, 0]
                    d[i, 1] += change * normal[i, k, 1]
                    lam[i, k] = new[i]
                moved = True
        if not moved:  # a fixed point: every further sweep would leave d as it is
            break


class SafetyFilter:
    """The world's `[safety]` layer for a team of robots of `radius`."""

    def __init__(self, clearance: float, gain: float, robots: bool, circulation: float,
                 radius: float, scan: tuple[np.ndarray, float, bool] | None = None) -> None:
        self.clearance, self.gain, self.robots, self.radius = clearance, gain, robots, radius
        self.circulation = circulation
        self.scan = scan  # (angles, max_range, full_turn) of the range sensor that replaces the detector

    def constraints(self, p: Perception) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per robot, the (normal, bound, active) of each obstacle, wall and neighbour it perceives."""
        n, r, c, g = p.n, self.radius, self.clearance, self.gain
        parts = []
        surfaces = None
        if self.scan is not None:  # what the range sensor shows
            angles, max_range, full_turn = self.scan
            surfaces = scan_surfaces(p.position, p.heading, p.ranges, angles, max_range, r, full_turn)
        elif p.obstacles is not None and p.obstacles.keys:
            surfaces = p.obstacles.surfaces()  # every wall segment and obstacle piece in range
        if surfaces is not None:
            point, distance = surfaces
            gap = p.position[:, None, :] - point  # (n, pieces, 2)
            dist = np.hypot(gap[..., 0], gap[..., 1])
            seen = ~np.isnan(distance) & (dist > 0)
            normal = np.divide(gap, dist[..., None], out=np.zeros_like(gap), where=seen[..., None])
            parts.append((normal, np.where(seen, -g * (distance - r - c), 0.0), seen))
        if self.robots:
            graph = p.neighbours
            degree = np.diff(graph.indptr)
            width = int(degree.max(initial=0))
            if width:
                rows = np.repeat(np.arange(n), degree)
                slot = np.arange(len(rows)) - np.repeat(graph.indptr[:-1], degree)
                cols = np.zeros((n, width), dtype=np.intp)
                active = np.zeros((n, width), dtype=bool)
                cols[rows, slot], active[rows, slot] = graph.indices, True
                gap = p.position[:, None, :] - p.sent_position[cols]
                dist = np.hypot(gap[..., 0], gap[..., 1])
                active &= dist > 0
                normal = np.divide(gap, dist[..., None], out=np.zeros_like(gap), where=active[..., None])
                parts.append((normal, np.where(active, -0.5 * g * (dist - 2 * r - c), 0.0), active))
        if not parts:
            return np.zeros((n, 0, 2)), np.zeros((n, 0)), np.zeros((n, 0), dtype=bool)
        return tuple(np.concatenate(x, axis=1) for x in zip(*parts, strict=True))

    def circulate(self, wanted: np.ndarray, normal: np.ndarray, bound: np.ndarray, active: np.ndarray
                  ) -> np.ndarray:
        """Each blocked robot's displacement turned clockwise around the surface that blocks it most."""
        cut = np.where(active, np.maximum(bound - np.einsum("ikj,ij->ik", normal, wanted), 0.0), 0.0)
        rows = np.arange(len(wanted))
        worst = np.argmax(cut, axis=1)
        b = cut[rows, worst]
        tangent = np.column_stack([normal[rows, worst, 1], -normal[rows, worst, 0]])
        back = np.minimum(np.einsum("ij,ij->i", tangent, wanted), 0.0)  # its counter-clockwise part
        return wanted + np.where(b > 0, self.circulation * b - back, 0.0)[:, None] * tangent

    def filter(self, command: Command, p: Perception) -> Command:
        """The command each alive robot may execute safely (dead robots' rows unchanged)."""
        normal, bound, active = self.constraints(p)
        active &= p.alive[:, None]
        if not active.any():
            return command
        T = p.T
        if command.heading is not None:
            direction = command.heading
        else:  # a turn-rate command moves along the mid-period heading
            direction = p.heading + 0.5 * T * command.turn_rate
        wanted = (T * command.speed)[:, None] * np.column_stack([np.cos(direction), np.sin(direction)])
        aim = wanted
        if self.circulation:
            aim = self.circulate(wanted, normal, bound, active)
        d = safe_displacement(aim, normal, bound, active)
        length = np.hypot(d[:, 0], d[:, 1])
        changed = ~np.all(np.isclose(d, wanted, rtol=0.0, atol=1e-12), axis=1) & p.alive
        speed = np.where(changed, length / T, command.speed)
        heading = command.heading
        if heading is not None:
            moving = changed & (length > 1e-12)
            heading = np.where(moving, np.arctan2(d[:, 1], d[:, 0]), heading)
        # while it turns a unicycle moves along its current heading: keep that motion safe too
        along = np.column_stack([np.cos(p.heading), np.sin(p.heading)])
        rate = np.einsum("ikj,ij->ik", normal, along) * T  # n . (T e) per unit speed
        closing = active & (rate < 0)
        cap = np.where(closing, bound / np.where(closing, rate, -1.0), np.inf).min(axis=1)
        speed = np.where(p.alive & (speed > 0), np.minimum(speed, np.maximum(cap, 0.0)), speed)
        if command.heading is not None:
            return Command(speed, heading=heading)
        return Command(speed, turn_rate=command.turn_rate)
