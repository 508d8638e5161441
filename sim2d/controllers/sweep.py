"""Sweep coverage along a boundary (Cheng & Savkin 2011; the report's chapter 3).

docs/algorithms.md, "Sweep", states the law with its corrections.
"""

from __future__ import annotations

from typing import Any, ClassVar, Literal

import numpy as np
from numba import njit
from pydantic import Field

from sim2d.controllers.lines import sides_across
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
        m_b = w_b if m is w else virtual_weight(m)
        mean = mix(m, p.position, sent)
        sigma = 1.0 if p.task.sweep.side != "left" else -1.0
        c_big, c_own, own = _line_frame(p.position, mean, m_b, f, cos, sin, sigma)
        graph = p.neighbours
        left, right = sides_across(graph.indptr, graph.indices, sent, sin, cos, sigma, own)
        vel = np.empty((p.n, 2))
        _velocity(det, f, t, cos, sin, c_big, c_own, own, left, right, sigma, d, T,
                  p.task.sweep.sweep_speed, self.boundary_rule == "corrected", vel)
        vel_x, vel_y = vel[:, 0], vel[:, 1]
        speed = np.hypot(vel_x, vel_y)
        heading = np.where(speed < STILL, theta, np.arctan2(vel_y, vel_x))
        self.coordination = np.where(p.alive, theta, phi)
        return Command(speed=speed, heading=heading)


@njit(cache=True)
def _line_frame(position: np.ndarray, mean: np.ndarray, m_b: np.ndarray, f: np.ndarray, cos: np.ndarray,
                sin: np.ndarray, sigma: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per robot, in the frame (e_T, e_L) of its Theta (cos, sin): C = sum m (point . e_T) (the
    members' `mean` point plus the boundary point f weighted m_b), c_ii = s_i . e_T and its own
    sigma q_i = sigma (s_i . e_L)."""
    n = len(cos)
    c_big, c_own, own = np.empty(n), np.empty(n), np.empty(n)
    for i in range(n):
        x, y, c, s = position[i, 0], position[i, 1], cos[i], sin[i]
        c_big[i] = c * mean[i, 0] + s * mean[i, 1] + m_b[i] * (f[i, 0] * c + f[i, 1] * s)
        c_own[i] = x * c + y * s
        own[i] = sigma * (x * s - y * c)
    return c_big, c_own, own


@njit(cache=True)
def _velocity(det: np.ndarray, f: np.ndarray, t: np.ndarray, cos: np.ndarray, sin: np.ndarray,
              c_big: np.ndarray, c_own: np.ndarray, own: np.ndarray, left: np.ndarray, right: np.ndarray,
              sigma: float, d: float, T: float, v0: float, corrected: bool, vel: np.ndarray) -> None:
    """Per robot, the commanded velocity vbar e_L + vhat e_T into `vel`: the boundary as an end
    neighbour at b, where the line p . e_T = C meets the line through f along B's direction t (f
    itself when they run parallel), by the corrected rule or the printed one; the spacing target Q,
    the midpoint of the nearest neighbours on either side in q or a spacing d beyond the one there
    is; vbar = sigma (Q - q_i) / T, vhat = (C - c_ii + v_0 T) / T."""
    for i in range(len(cos)):
        c, s = cos[i], sin[i]
        along = t[i, 0] * c + t[i, 1] * s
        shift = 0.0 if abs(along) < PARALLEL else (c_big[i] - (f[i, 0] * c + f[i, 1] * s)) / along
        qb = sigma * ((f[i, 0] + shift * t[i, 0]) * s - (f[i, 1] + shift * t[i, 1]) * c)
        lo, hi, q = left[i], right[i], own[i]
        if corrected:
            behind = det[i] and qb >= q
            if behind and hi == hi and hi <= qb:
                hi = np.nan
            if behind or (det[i] and (lo != lo or qb > lo)):
                lo = qb
        else:  # as printed: q_r := q_b if q_b <= q_i; q_l := q_b if q_b >= q_i
            if det[i] and qb <= q:
                hi = qb
            if det[i] and qb >= q:
                lo = qb
        if lo == lo and hi == hi:
            target = (lo + hi) / 2
        elif lo == lo:
            target = (lo + q + d) / 2
        elif hi == hi:
            target = (hi + q - d) / 2
        else:
            target = q
        vbar = sigma * (target - q) / T
        vhat = (c_big[i] - c_own[i] + v0 * T) / T
        vel[i, 0] = vbar * s + vhat * c
        vel[i, 1] = -vbar * c + vhat * s
