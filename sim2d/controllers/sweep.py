"""Sweep coverage along a boundary (Cheng & Savkin 2011; the report's chapter 3).

docs/algorithms.md, "Sweep", states the law with its corrections.
"""

from __future__ import annotations

from typing import Any, ClassVar, Literal

import numpy as np
from pydantic import Field

from sim2d.controllers.lines import sides_across, spacing_target
from sim2d.controllers.registry import CONTROLLERS
from sim2d.controllers.weights import Laziness, VirtualMember, mix, scheme_of, virtual_weight
from sim2d.params import Parameters
from sim2d.types import Command, Perception

PARALLEL = 1e-6  # |t . e_T| below this: the boundary runs along the line, take b = f
STILL = 1e-12  # speeds below this count as v = 0: the heading stays Theta


class SweepParams(Parameters):
    """The `[controller]` keys of `sweep`."""

    weights: str = Field("uniform", description="the weighting scheme (`sim2d list schemes`)")
    laziness: Laziness = 0.0
    boundary_rule: Literal["corrected", "as_written"] = Field(
        "corrected", description="the boundary as an end neighbour: the corrected rule, or the report's "
                                 "printed one (swapped; it crosses the boundary)")


@CONTROLLERS.register("sweep")
class Sweep:
    """Robots form a line perpendicular to the boundary B, spaced d, and sweep along B at v_0.

    ## Reference
    Cheng & Savkin 2011 (uniform weights) and the report's chapter 3 (the
    `boundary` weighted averages), with the corrections of docs/algorithms.md
    ("Sweep"):
    c and q are recomputed from measured positions every period, the
    moving line is {p : p . u(phi_b) = c_0 + k T v_0}, and the boundary acts
    as an end neighbour with the rule "if the boundary point's q is beyond
    the robot's, it is the left neighbour (the robot is pushed back); else
    the nearer of it and the left neighbour wins". The report's printed rule
    ("q_r := q_b if q_b <= q_i; q_l := q_b if q_b >= q_i", swapped) is
    `boundary_rule = "as_written"`: it crosses the boundary.

    ## Task knowledge
    The sweep task's `[task] spacing` (d, m; below min(R_c, R_b)) and
    `sweep_speed` (v_0, m/s), and the side of B the team is on, told to
    every robot (`TaskInfo.sweep`, a `SweepInfo`).

    ## Parameters
    - `weights`: a weighting scheme (`uniform`, `boundary`, `cosine`);
      `laziness` as for every scheme.
    - `boundary_rule`: "corrected" | "as_written".

    ## Per robot, per period (from its own sensors and its neighbours' messages)
    Members: itself, its neighbours F and, when it detects B within R_b, the
    boundary as virtual member 0 at the nearest point f with heading phi_0.
    Theta = sum w h over members (coordination variables; phi_0 unwrapped to
    within pi of the robot's own), phi_i(k+1) = Theta, e_T = u(Theta),
    e_L = (sin Theta, -cos Theta); C = sum m (point . e_T); c_ii = s_i . e_T;
    q = s . e_L; the spacing target Q from the nearest neighbours in q (and
    the boundary point b on the line p . e_T = C); vbar = (Q - q_i) / T,
    vhat = (C - c_ii + v_0 T) / T; the command is the velocity
    vbar e_L + vhat e_T: speed hypot(vbar, vhat) and its direction, which
    equals the report's Theta + beta - pi/2 (vhat >= 0) or
    Theta - beta - pi/2 (vhat < 0), beta = arccos(vbar / v).

    Ties: a neighbour at exactly the robot's q is neither its left nor its
    right neighbour; a speed below 1e-12 m/s keeps the heading Theta.

    ## Messages
    Each robot sends its coordination variable phi_j and its position s_j.
    """

    circular = False
    message = ("coordination", "position")
    lockstep = True  # row-local, no draws: run once over a batch's worlds (sim2d.sim.lockstep)

    Params: ClassVar[type[Parameters]] = SweepParams

    def __init__(self, **params: Any) -> None:
        p = SweepParams.model_validate(params)
        self.scheme = scheme_of(p.weights, p.laziness)
        self.message = ("coordination", "position", *self.scheme.message)
        self.boundary_rule = p.boundary_rule
        self.coordination: np.ndarray | None = None

    def reset(self, n: int, rng: np.random.Generator) -> None:
        """Coordination variables start from the first measured headings."""
        self.coordination = None

    def step(self, perception: Perception) -> Command:
        """One period of the sweep law for every robot."""
        p = perception
        if p.boundary is None:
            raise ValueError("the sweep controller needs a [[boundary]] in the world")
        if p.task.sweep is None:
            raise ValueError("the sweep controller needs [task] spacing and sweep_speed (a sweep task)")
        T, d = p.T, p.task.sweep.spacing
        phi = p.heading.copy() if self.coordination is None else self.coordination
        view = p.boundary
        det = view.detected
        f = np.where(det[:, None], view.point, 0.0)
        phi0 = np.where(det, view.direction, 0.0)
        phi0 = phi + np.angle(np.exp(1j * (phi0 - phi)))  # within pi of the robot's own
        t = np.column_stack([np.cos(phi0), np.sin(phi0)])
        sent = p.sent_position
        virtual = VirtualMember(det, f, np.column_stack([-t[:, 1], t[:, 0]]), p.position, sent)
        w = self.scheme.weights(p.neighbours, virtual)
        m = self.scheme.track_weights(p.neighbours, virtual) if self.scheme.track_differs else w
        w_b = virtual_weight(w)
        theta = mix(w, phi, p.sent_coordination(phi)) + w_b * phi0
        cos, sin = np.cos(theta), np.sin(theta)
        x, y = p.position[:, 0], p.position[:, 1]
        m_b = w_b if m is w else virtual_weight(m)
        mean = mix(m, p.position, sent)
        c_big = cos * mean[:, 0] + sin * mean[:, 1] + m_b * (f[:, 0] * cos + f[:, 1] * sin)
        c_own = x * cos + y * sin
        q_own = x * sin - y * cos
        graph = p.neighbours
        sigma = 1.0 if p.task.sweep.side != "left" else -1.0
        own = sigma * q_own
        left, right = sides_across(graph.indptr, graph.indices, sent, sin, cos, sigma, own)
        # the boundary as an end neighbour, at b on the line p . e_T = C through B's direction
        along = t[:, 0] * cos + t[:, 1] * sin
        with np.errstate(divide="ignore", invalid="ignore"):
            shift = np.where(np.abs(along) < PARALLEL, 0.0,
                             (c_big - (f[:, 0] * cos + f[:, 1] * sin)) / along)
        b = f + shift[:, None] * t
        qb = sigma * (b[:, 0] * sin - b[:, 1] * cos)
        if self.boundary_rule == "corrected":
            behind = det & (qb >= own)
            right = np.where(behind & ~np.isnan(right) & (right <= qb), np.nan, right)
            left = np.where(behind | (det & (np.isnan(left) | (qb > left))), qb, left)
        else:  # as printed: q_r := q_b if q_b <= q_i; q_l := q_b if q_b >= q_i
            right = np.where(det & (qb <= own), qb, right)
            left = np.where(det & (qb >= own), qb, left)
        target = spacing_target(own, left, right, d)
        vbar = sigma * (target - own) / T
        vhat = (c_big - c_own + p.task.sweep.sweep_speed * T) / T
        vel_x = vbar * sin + vhat * cos
        vel_y = -vbar * cos + vhat * sin
        speed = np.hypot(vel_x, vel_y)
        heading = np.where(speed < STILL, theta, np.arctan2(vel_y, vel_x))
        self.coordination = np.where(p.alive, theta, phi)
        return Command(speed=speed, heading=heading)
