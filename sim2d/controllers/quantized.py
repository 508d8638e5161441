"""Quantized heading consensus on a stepper (report chapter 4; docs/algorithms.md, "Quantized consensus").

Headings are integer levels m in {0, ..., M-1}, theta = m Q, Q = 2 pi / M.
All arithmetic is on integers; a vector mean becomes a level by
floor(a / Q + 1e-9) mod M (the 1e-9 absorbs rounding: without it a mean of
exactly 11 levels comes out as 10.999999999999998 and floors to 10).
"""

from __future__ import annotations

from typing import Any, ClassVar, Literal

import numpy as np
from pydantic import Field
from scipy.sparse import csr_array

from sim2d.controllers.registry import CONTROLLERS
from sim2d.params import Parameters
from sim2d.types import Command, Perception, link_rows

SNAP = 1e-9


class QuantizedParams(Parameters):
    """The `[controller]` keys of `quantized`."""

    rule: Literal["floor", "biased"] = Field("floor", description="Savkin's floor rule, or the report's "
                                             "biased strategy")
    bias: Literal["floor", "ceil"] = Field("floor", description="the neighbour-biased rounding of the "
                                           "biased rule")
    mean: Literal["raw", "vector"] = Field("raw", description="average the level numbers, or the levels' "
                                           "unit vectors")


def _edges(adjacency) -> tuple[np.ndarray, np.ndarray, csr_array]:
    """Directed edge lists (i, j) of a symmetric 0/1 matrix and the (E, n) row-summing matrix."""
    a = csr_array(adjacency)
    n = a.shape[0]
    rows = link_rows(a.indptr)
    cols = a.indices
    summing = csr_array((np.ones(len(rows), dtype=np.int64), (np.arange(len(rows)), rows)),
                        shape=(len(rows), n))
    return rows, cols, summing


def _angle_level(angle: np.ndarray, steps: int, bias: str) -> np.ndarray:
    """A mean angle in radians as a level: floor (or ceil) of angle / Q, snapped, mod M."""
    x = np.mod(angle, 2 * np.pi) / (2 * np.pi / steps)
    level = np.floor(x + SNAP) if bias == "floor" else np.ceil(x - SNAP)
    return level.astype(np.int64) % steps


def quantized_update(levels: np.ndarray, adjacency, steps: int, rule: str = "floor",
                     bias: str = "floor", mean: str = "raw", sent: np.ndarray | None = None
                     ) -> np.ndarray:
    """One synchronous update of every robot's level; `levels` is (..., n) integers.

    `sent` holds the levels the neighbours receive (default: `levels`).

    - `rule = "floor"` (Savkin 2008): m_i <- floor of the mean of m_i and its
      neighbours' levels (raw: integer division of the sum; vector: the
      Vicsek mean angle of their unit vectors, snapped down to a level).
    - `rule = "biased"` (the report's strategy): with D_i = |N_i| m_i -
      sum_j m_j (vector: the sum of the level differences wrapped to
      [-M/2, M/2)), keep m_i when |N_i| = 0 or D_i = 0; when |D_i| <= |N_i|
      take the neighbours' mean rounded by `bias` (floor or ceil); else the
      floor rule. The report's "in case of cyclic behaviour" trigger is not
      defined; the branches apply every period, as its equations read.

    A leading batch axis lets a test run every start state at once.
    """
    m = np.asarray(levels, dtype=np.int64)
    heard = m if sent is None else np.asarray(sent, dtype=np.int64)
    rows, cols, summing = _edges(adjacency)
    degree = np.asarray(summing.sum(axis=0)).ravel()
    q = 2 * np.pi / steps

    def neighbour_sum(values: np.ndarray) -> np.ndarray:
        return values[..., cols] @ summing

    if mean == "raw":
        floor_rule = (m + neighbour_sum(heard)) // (1 + degree)
    else:
        s = np.sin(m * q) + neighbour_sum(np.sin(heard * q))
        c = np.cos(m * q) + neighbour_sum(np.cos(heard * q))
        floor_rule = _angle_level(np.arctan2(s, c), steps, "floor")
    if rule == "floor":
        return floor_rule
    if mean == "raw":
        sums = neighbour_sum(heard)
        d = degree * m - sums
        safe = np.maximum(degree, 1)
        towards = sums // safe if bias == "floor" else -((-sums) // safe)
    else:
        half = steps // 2
        d = ((m[..., rows] - heard[..., cols] + half) % steps - half) @ summing
        angle = np.arctan2(neighbour_sum(np.sin(heard * q)), neighbour_sum(np.cos(heard * q)))
        towards = _angle_level(angle, steps, bias)
    keep = (degree == 0) | (d == 0)
    near = ~keep & (np.abs(d) <= degree)
    return np.where(keep, m, np.where(near, towards, floor_rule))


@CONTROLLERS.register("quantized")
class QuantizedHeading:
    """Heading consensus for robots with an M-level heading stepper.

    ## Reference
    Savkin 2008 (the floor rule) and the report's chapter 4 (the biased
    strategy); see `quantized_update` for the exact rules.

    ## Parameters
    - `rule`: "floor" | "biased".
    - `bias`: "floor" | "ceil", the neighbour-biased rounding of the biased rule.
    - `mean`: "raw" (average the level numbers, what the formulas imply; it
      points the wrong way across the seam: 0 and 342 degrees average to 162)
      or "vector" (average the levels' unit vectors).

    ## Assumptions
    The robots have `heading_steps = M` (told to every robot as task
    knowledge). Levels start from the measured headings, rounded to the grid.
    Commanded headings are always on the grid.

    ## Expected result (docs/algorithms.md, "Quantized consensus"; checked exhaustively)
    The floor rule with raw levels never cycles on a fixed connected graph;
    with vector means a ring of 4 cycles (0,1,11,10) <-> (1,0,10,11); the
    biased rule creates period-2 cycles (two robots at levels 0 and 1 swap
    forever) rather than removing them.
    """

    circular = True
    message = ("level",)
    lockstep = True  # row-local, no draws: run once over a batch's worlds (sim2d.sim.lockstep)

    Params: ClassVar[type[Parameters]] = QuantizedParams

    def __init__(self, **params: Any) -> None:
        p = QuantizedParams.model_validate(params)
        self.rule, self.bias, self.mean = p.rule, p.bias, p.mean
        self.levels: np.ndarray | None = None
        self.coordination: np.ndarray | None = None

    def reset(self, n: int, rng: np.random.Generator) -> None:
        """Forget the levels; they start from the first measured headings."""
        self.levels = None
        self.coordination = None

    def step(self, perception: Perception) -> Command:
        """One level update; the command is the new level's heading."""
        steps = perception.task.heading_steps
        if steps < 2:
            raise ValueError("the quantized controller needs robots with heading_steps >= 2")
        q = 2 * np.pi / steps
        if self.levels is None:
            self.levels = np.round(np.mod(perception.heading, 2 * np.pi) / q).astype(np.int64) % steps
        sent = perception.sent_coordination(self.levels * q)  # the neighbours' levels, as angles
        heard = np.round(np.mod(sent, 2 * np.pi) / q).astype(np.int64) % steps
        self.levels = quantized_update(self.levels, perception.neighbours, steps, self.rule,
                                       self.bias, self.mean, heard)
        self.coordination = self.levels * q
        return Command(np.full(perception.n, perception.task.speed), heading=self.coordination.copy())
