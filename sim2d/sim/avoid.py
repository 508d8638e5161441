"""The `[avoid]` layer: each robot steers its command away from what its range sensor shows near it.

Between the controller and the safety layer (and the robot model, when the
world has no `[safety]`), so that it composes with any law. Robot i reads
its range sensor and sees the surface points its scan shows
(`sim2d.sim.ranging.scan_surfaces`: the hits, joined into a polyline where
neighbouring hits are closer than a robot's diameter); each point k at
surface distance s_k and world bearing b_k has the closeness
a_k = clip((D - s_k) / D, 0, 1), D = `distance`. The command's direction
phi (the commanded heading, or for a turn-rate command the mid-period
heading theta + T omega / 2) is steered by the point that threatens it most,
the largest a_k max(0, cos(phi - b_k)): with b its bearing and a its
closeness, phi is turned towards the tangent b - pi/2 (the surface on the
robot's left) by the fraction a,

    phi' = phi + a wrap(b - pi/2 - phi),

so a robot about to touch (a = 1) moves along the surface, never at it, and
always the same way round: turning to the tangent on phi's side instead
leaves a robot whose goal lies straight behind an obstacle turning left and
right in turn in front of it (measured in docs/algorithms.md); a
turn-rate command becomes omega + 2 wrap(phi' - phi) / T. While it turns a
unicycle moves along its current heading theta, so the speed (at most
robots.v_max: a law may ask for more than the robot can do) is cut by the
point it closes on fastest:

    v' = min(v, v_max) (1 - max_k a_k max(0, cos(theta - b_k))).

This is the reactive "steer away from what the sensor sees" of
potential-field and Braitenberg-style obstacle avoidance, reduced to
turning from the most threatening point (Khatib 1986 sums a push from every
point). Like any such reactive rule it can trap a robot in
a concave pocket whose tangent leads back in; the world
`barrier_obstacle_field` measures it on convex obstacles. Each robot uses
only its own readings, heading and command: the layer is local.
"""

from __future__ import annotations

import numpy as np

from sim2d.sim.ranging import scan_surfaces
from sim2d.types import Command, Perception, wrap


class AvoidLayer:
    """The world's `[avoid]` layer for robots of `radius` and top speed `v_max` (None: none) with a
    range sensor's (angles, max_range, full_turn)."""

    def __init__(self, distance: float, radius: float, scan: tuple[np.ndarray, float, bool],
                 v_max: float | None) -> None:
        self.distance, self.radius = distance, radius
        self.scan = scan
        self.v_max = np.inf if v_max is None else v_max

    def steer(self, command: Command, p: Perception) -> Command:
        """The command turned and slowed away from what each alive robot's scan shows near it."""
        angles, max_range, full_turn = self.scan
        point, distance = scan_surfaces(p.position, p.heading, p.ranges, angles, max_range, self.radius,
                                        full_turn)
        seen = ~np.isnan(distance)
        gap = np.where(seen[..., None], point - p.position[:, None, :], 0.0)
        surface = np.where(seen, distance, np.inf) - self.radius
        closeness = np.where(seen & p.alive[:, None],
                             np.clip((self.distance - surface) / self.distance, 0.0, 1.0), 0.0)
        if not closeness.any():
            return command
        T = p.T
        if command.heading is not None:
            direction = command.heading
        else:
            direction = p.heading + 0.5 * T * command.turn_rate
        bearing = np.arctan2(gap[..., 1], gap[..., 0])  # (n, points)
        rows = np.arange(p.n)
        worst = np.argmax(closeness * np.maximum(np.cos(direction[:, None] - bearing), 0.0), axis=1)
        b, a = bearing[rows, worst], closeness[rows, worst]
        turn = np.where(np.cos(direction - b) > 0, a * wrap(b - 0.5 * np.pi - direction), 0.0)
        closing = (closeness * np.maximum(np.cos(p.heading[:, None] - bearing), 0.0)).max(axis=1)
        near = closeness.max(axis=1) > 0
        speed = np.where(near, np.minimum(command.speed, self.v_max) * (1.0 - closing), command.speed)
        if command.heading is not None:
            return Command(speed, heading=np.where(near, wrap(command.heading + turn), command.heading))
        return Command(speed, turn_rate=command.turn_rate + 2.0 * turn / T)
