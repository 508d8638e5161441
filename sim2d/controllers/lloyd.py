"""Voronoi (Lloyd) coverage: each robot moves toward the centroid of its Voronoi cell in the region.

docs/blanket.md, "Voronoi (Lloyd) coverage", states the law and what it was measured to do.
"""

from __future__ import annotations

from typing import Any, ClassVar, Literal

import numpy as np
import shapely
from pydantic import Field, model_validator

from sim2d.cells import COINCIDENT, power_cell
from sim2d.controllers.registry import CONTROLLERS
from sim2d.density import Density, mass_centroid
from sim2d.params import Finite, Length, Parameters
from sim2d.types import BlanketInfo, Command, Perception


class LloydParams(Parameters):
    """The `[controller]` keys of `lloyd`."""

    gain: Finite = Field(1.0, gt=0.0, le=1.0, description="g in (0, 1]: each period the robot moves g of "
                         "the way to its cell's centroid (1: Lloyd's iteration)")
    cells: Literal["voronoi", "limited", "heard", "power"] = Field(
        "voronoi", description="the Voronoi cell (each robot hears its Voronoi neighbours), the r-limited "
                               "cell, the cell cut by the robots within R_c only, or the power cell of "
                               "weights R_s^2 cut by the robots within R_c (a mixed team's)")
    cell_range: Length | None = Field(None, description="r of the limited cells, m, at most R_c "
                                      "(none: R_c); only with cells = \"limited\"")

    @model_validator(mode="after")
    def _range_for_limited(self) -> LloydParams:
        if self.cell_range is not None and self.cells != "limited":
            raise ValueError(f"cell_range is the r of cells = \"limited\" (cells is {self.cells!r})")
        return self


def region_of(blanket: BlanketInfo) -> shapely.Polygon:
    """The blanket task's region (`[task] region` and `holes`) as a polygon."""
    return shapely.Polygon(blanket.region, blanket.holes)


def step_command(step: np.ndarray, p: Perception) -> Command:
    """The command that moves each robot by `step` (n, 2) in one period; a robot not moving keeps
    its heading."""
    return Command(speed=np.hypot(step[:, 0], step[:, 1]) / p.T,
                   heading=np.where(np.any(step, axis=1), np.arctan2(step[:, 1], step[:, 0]), p.heading))


def centroid(cell: shapely.Geometry, density: Density) -> np.ndarray:
    """A cell's centroid (its area's, or its mass's under the density); NaN for an empty cell."""
    if cell.is_empty or cell.area <= 0:
        return np.full(2, np.nan)
    return shapely.get_coordinates(cell.centroid)[0] if density.uniform else mass_centroid(cell, density)[1]


def half_planes(own: np.ndarray, others: np.ndarray, size: float) -> np.ndarray:
    """Per row of `others`, the square of side 2 `size` on own's side of the perpendicular bisector."""
    mid = (own + others) / 2
    u = others - own
    u /= np.hypot(u[:, 0], u[:, 1])[:, None]
    t = np.column_stack([-u[:, 1], u[:, 0]])
    corners = np.stack([mid + size * t, mid - size * t, mid - size * t - 2 * size * u,
                        mid + size * t - 2 * size * u], axis=1)
    return shapely.polygons(corners)


@CONTROLLERS.register("lloyd")
class Lloyd:
    """Robots spread over a region, each toward the centroid of its cell (under a density).

    ## Reference
    The survey's `V_rn-cntrd` law (Cortes, Martinez, Karatas & Bullo 2004,
    "Coverage control for mobile sensing networks"): robot i's cell V_i is
    the part of the region nearer to it than to any other robot, its
    command the step p_i <- p_i + g (c_i - p_i) toward the cell's centroid
    c_i (its centre of mass under the task's density phi, `[task] density`,
    the uniform density without one). The paper's robots hear their Voronoi
    neighbours (the Delaunay graph), which bound V_i; the law then decreases
    the locational cost H = sum_i int_{V_i} |q - p_i|^2 phi(q) dq.

    ## Parameters
    - `gain`: g in (0, 1], default 1 (Lloyd's iteration: each period to the centroid).
    - `cells`: which cell a robot moves in (docs/blanket.md measures each):
      - "voronoi" (the paper's): its Voronoi cell. Each robot hears its
        Voronoi neighbours as well as the robots within R_c; where a Voronoi
        neighbour is farther than R_c, the run counts the link-periods
        beyond R_c (`links_beyond_range`) and says so.
      - "limited": the r-limited cell V_i ∩ B(p_i, r / 2) of Cortes,
        Martinez & Bullo 2005 ("Spatially-distributed coverage optimization
        and control with limited-range interactions"), r = `cell_range`
        (default R_c, at most R_c): robots within r bound it exactly, so the
        radio suffices. The law decreases their limited-range cost
        H_{r/2} = sum_i [int_{V_i ∩ B} |q - p_i|^2 phi + (r/2)^2 int_{V_i \\ B} phi].
      - "heard": the cell cut by the robots within R_c only (sim2d's law
        before the paper's cells): where a Voronoi neighbour is out of range
        the cell is larger than V_i, and no cost is known to decrease (H
        rises in some runs).
      - "power": for robots that sense to different ranges R_i (a mixed
        team, `[[team]]`): the power cell of weights R_i^2 (`sim2d.cells`;
        Pimenta, Kumar, Mesquita & Pereira 2008, "Sensing and coverage for
        a network of heterogeneous robots"), cut by the robots within R_c.
        Moving to its centroid decreases H_P = sum_i int_{P_i} (|q - p_i|^2
        - R_i^2) phi(q) dq when every power neighbour is heard; with equal
        ranges it is "heard". Each robot's R_s is its team's, known to all
        (`Perception.robots`).
    - `cell_range`: r of "limited", m (None: R_c).

    ## Task knowledge and messages
    The blanket task's region (`[task] region`, `holes`) and density are told to every
    robot, and so is its own R_c; each robot sends its position. Robot i's
    cell uses its own position and its neighbours' messages only; a robot
    with no neighbours takes the whole region (cut to r / 2). The cells are
    computed one robot at a time (shapely), a cost linear in the team and
    its links.
    """

    message = ("position",)
    lockstep = True  # row-local, no draws: run once over a batch's worlds (sim2d.sim.lockstep)
    Params: ClassVar[type[Parameters]] = LloydParams

    def __init__(self, **params: Any) -> None:
        p = LloydParams.model_validate(params)
        self.gain, self.cells, self.cell_range = p.gain, p.cells, p.cell_range
        # the links a robot hears on: the radio's (R_c), or also its Voronoi neighbours' (the paper's)
        self.neighbourhood = "voronoi" if p.cells == "voronoi" else "radio"

    def reset(self, n: int, rng: np.random.Generator) -> None:
        """No state."""

    def centroids(self, p: Perception) -> np.ndarray:
        """Each alive robot's cell centroid from its own position and its neighbours' (NaN: no cell)."""
        if p.task.blanket is None:
            raise ValueError("the lloyd controller needs a blanket task's [task] region")
        region = region_of(p.task.blanket)
        density = Density.of(p.task.blanket.density)
        reach = self._reach(p)
        if self.cells == "power":
            return self._power_centroids(p, region, density)
        xmin, ymin, xmax, ymax = region.bounds
        centre, diagonal = np.array([xmin + xmax, ymin + ymax]) / 2, np.hypot(xmax - xmin, ymax - ymin)
        out = np.full((p.n, 2), np.nan)
        own, sent, graph = p.position, p.sent_position, p.neighbours
        for i in np.flatnonzero(p.alive):
            others = sent[graph.indices[graph.indptr[i]:graph.indptr[i + 1]]]
            others = others[np.hypot(*(others - own[i]).T) > COINCIDENT]
            far = np.hypot(*(np.vstack([own[i], others]) - centre).T).max()
            size = 2 * (diagonal + far)  # every half-plane square then holds the whole region
            cell = shapely.intersection_all([region, *half_planes(own[i], others, size)])
            if reach is not None:
                cell = cell.intersection(shapely.Point(own[i]).buffer(reach / 2, quad_segs=64))
            out[i] = centroid(cell, density)
        return out

    def _power_centroids(self, p: Perception, region: shapely.Geometry, density: Density) -> np.ndarray:
        """Each alive robot's power-cell centroid from its neighbours' positions and ranges."""
        if p.robots is None:
            raise ValueError("cells = \"power\" needs each robot's sensing range (Perception.robots)")
        weight = p.robots.sensing_range ** 2
        out = np.full((p.n, 2), np.nan)
        own, sent, graph = p.position, p.sent_position, p.neighbours
        for i in np.flatnonzero(p.alive):
            heard = graph.indices[graph.indptr[i]:graph.indptr[i + 1]]
            out[i] = centroid(power_cell(region, own[i], weight[i], sent[heard], weight[heard]), density)
        return out

    def _reach(self, p: Perception) -> float | None:
        """r of the limited cells (None for the others)."""
        if self.cells != "limited":
            return None
        radio = p.task.comm_range
        if self.cell_range is None:
            if radio is None:
                raise ValueError("cells = \"limited\" needs cell_range or the robots' R_c")
            return radio
        if radio is not None and self.cell_range > radio:
            raise ValueError(f"cell_range {self.cell_range} m exceeds R_c = {radio} m: the robots "
                             "within r would not all be heard")
        return self.cell_range

    def step(self, perception: Perception) -> Command:
        """Each robot toward its cell's centroid by the gain; a robot without a cell stays."""
        p = perception
        c = self.centroids(p)
        step = np.where(np.isnan(c), 0.0, self.gain * (c - p.position))
        return step_command(step, p)
