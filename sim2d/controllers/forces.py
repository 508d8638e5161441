"""Virtual-force deployment: neighbours pull and push each other toward a spacing; the region's
edges and obstacles push.

docs/blanket.md, "Virtual-force deployment", states the law and what it was measured to do.
"""

from __future__ import annotations

from typing import Any, ClassVar, Literal

import numpy as np
import shapely
from pydantic import Field

from sim2d.controllers.lloyd import region_of, step_command
from sim2d.controllers.registry import CONTROLLERS
from sim2d.params import Gain, Length, Parameters
from sim2d.types import Command, Perception, link_rows

EPS = 1e-9  # m: robots on one spot push each other along no direction


class ForcesParams(Parameters):
    """The `[controller]` keys of `forces`."""

    push: Literal["inverse", "linear"] = Field(
        "inverse", description="pushes of w / distance (as the survey states them), or linear ones, "
                               "continuous at the threshold")
    spacing: Length | None = Field(None, description="d_th, m (none: sqrt(3) R_s, the lattice edge)")
    attraction: Gain = Field(1.0, description="w_a of the neighbours' pull")
    repulsion: Gain = Field(1.0, description="w_r of the neighbours' push")
    wall: Gain = Field(1.0, description="w_w of the edges' and obstacles' push")
    gain: Gain = Field(0.05, description="g, m per unit force: the step is g times the total force")


@CONTROLLERS.register("forces")
class VirtualForces:
    """Robots spread by virtual forces: springs to their neighbours, and pushes off edges and obstacles.

    ## Reference
    The virtual-force deployment the survey compares against (Zou &
    Chakrabarty 2003, "Sensor deployment and target localization based on
    virtual forces"; Howard, Mataric & Sukhatme 2002, "Mobile sensor network
    deployment using potential fields"), as the survey states Zou &
    Chakrabarty's forces (eq. total_force_polar): a neighbour j at distance
    d along the unit vector u pulls robot i by w_a (d - d_th) u when d >
    d_th, and pushes it by w_r / d against u when d < d_th. An edge of the
    region (or of one of its holes) nearer than d_th / 2 pushes the robot
    inward by w_w / delta, and a robot outside the region is pulled back by
    w_w (d_th / 2 + delta); a detected obstacle nearer than d_th / 2 pushes
    by w_w / delta away from its nearest point (the edges and obstacles are
    sim2d's choice). The robot moves by the total force times the gain:
    p_i <- p_i + g F_i.

    ## Parameters
    - `push`: "inverse" (as the survey states it): pushes of w / distance.
      They jump from w / d_th to nothing at d_th, and the team never comes
      to rest (the survey notes the instability at the threshold distance;
      docs/blanket.md measures it). "linear": pushes of w (d_th - d) and w
      (d_th / 2 - delta), continuous at the threshold.
    - `spacing`: d_th, m; default sqrt(3) R_s (the lattice edge of a
      triangular covering).
    - `attraction`, `repulsion`, `wall`: w_a, w_r and w_w, default 1.
    - `gain`: g, m per unit force, default 0.05.

    ## Task knowledge and messages
    The blanket task's region and R_s are told to every robot; each robot
    sends its position. The obstacle pushes come from the robot's own
    obstacle detector (worlds with obstacles).
    """

    message = ("position",)
    lockstep = True  # row-local, no draws: run once over a batch's worlds (sim2d.sim.lockstep)

    Params: ClassVar[type[Parameters]] = ForcesParams

    def __init__(self, **params: Any) -> None:
        p = ForcesParams.model_validate(params)
        self.push, self.spacing, self.gain = p.push, p.spacing, p.gain
        self.attraction, self.repulsion, self.wall = p.attraction, p.repulsion, p.wall

    def reset(self, n: int, rng: np.random.Generator) -> None:
        """No state."""

    def _push(self, distance: np.ndarray, reach: float) -> np.ndarray:
        """The size of a push from `distance` (0 from `reach` on): 1 / distance, or reach - distance."""
        if self.push == "inverse":
            return np.where(distance < reach, 1.0 / np.maximum(distance, EPS), 0.0)
        return np.maximum(0.0, reach - distance)

    def _edges(self, p: Perception, reach: float) -> np.ndarray:
        """Per robot, the push of the region's edges (inward) within `reach`, and the pull back in."""
        region = region_of(p.task.blanket)
        points = shapely.points(p.position)
        line = shapely.shortest_line(points, region.boundary)
        nearest = shapely.get_coordinates(line).reshape(-1, 2, 2)[:, 1]
        away = p.position - nearest
        delta = np.hypot(away[:, 0], away[:, 1])
        unit = np.divide(away, delta[:, None], out=np.zeros_like(away), where=delta[:, None] > 0)
        inside = shapely.contains(region, points)
        push = np.where(inside, self._push(delta, reach), -(reach + delta))
        return self.wall * push[:, None] * unit

    def _obstacles(self, p: Perception, reach: float) -> np.ndarray:
        """Per robot, the push away from its nearest detected obstacle within `reach`."""
        if p.obstacles is None or not p.obstacles.keys:
            return np.zeros((p.n, 2))
        point, distance = p.obstacles.nearest()
        away = p.position - point
        seen = ~np.isnan(distance) & (distance < reach) & (distance > 0)
        unit = np.divide(away, distance[:, None], out=np.zeros_like(away), where=seen[:, None])
        return self.wall * np.where(seen, self._push(distance, reach), 0.0)[:, None] * unit

    def step(self, perception: Perception) -> Command:
        """Each robot by the gain times its total virtual force."""
        p = perception
        if p.task.blanket is None or p.task.sensing_range is None:
            raise ValueError("the forces controller needs a blanket task's [task] region and R_s")
        spacing = np.sqrt(3.0) * p.task.sensing_range if self.spacing is None else self.spacing
        graph = p.neighbours
        rows = link_rows(graph.indptr)
        gap = p.sent_position[graph.indices] - p.position[rows]
        d = np.hypot(gap[:, 0], gap[:, 1])
        unit = np.divide(gap, d[:, None], out=np.zeros_like(gap), where=d[:, None] > 0)
        push = self.repulsion * self._push(d, spacing)
        pull = np.where(d > spacing, self.attraction * (d - spacing), -push)
        force = np.zeros((p.n, 2))
        np.add.at(force, rows, pull[:, None] * unit)
        force += self._edges(p, spacing / 2) + self._obstacles(p, spacing / 2)
        step = np.where(p.alive[:, None], self.gain * force, 0.0)
        return step_command(step, p)
