"""Triangular-lattice blanket coverage: the randomized two-stage algorithm (Savkin et al. 2012).

docs/blanket.md, "Triangular-lattice coverage", states the law, the choices
the survey leaves open, and what it was measured to do.
"""

from __future__ import annotations

from typing import Any, ClassVar, Literal

import numpy as np
import shapely
from pydantic import Field
from scipy.sparse import csr_array

from sim2d import lattice
from sim2d.controllers.lloyd import region_of, step_command
from sim2d.controllers.registry import CONTROLLERS
from sim2d.params import Bool, Length, Parameters
from sim2d.types import Command, Perception, link_rows

SQRT3 = np.sqrt(3.0)
TIE = 1e-6  # m: two robots this near in their distances to a vertex are equally near (their lattices differ)


def grid_distance(angle: np.ndarray, other: np.ndarray) -> np.ndarray:
    """How far apart two lattice angles are, given the lattice's 60 degree symmetry (rad)."""
    turn = 6.0 * (angle - other)
    return np.abs(turn - 2.0 * np.pi * np.rint(turn / (2.0 * np.pi))) / 6.0


class LatticeParams(Parameters):
    """The `[controller]` keys of `lattice`."""

    hold: Bool = Field(False, description="Stage A: hold still until the lattice agrees (false: to the "
                       "nearest vertex every period, as the survey states it)")
    stage_b: Literal["as_written", "walk"] = Field(
        "as_written", description="the survey's random move, or the walk: of the robots on one vertex one "
                                  "stays, the others step off")
    mean: Literal["linear", "circular"] = Field(
        "linear", description="theta averaged plainly (as the survey prints the rule), or as 6 theta on "
                              "the circle")
    agreement: Length = Field(1e-2, description="theta (rad) and q (m) within this of every neighbour's "
                              "count as agreed")
    arrival: Length = Field(0.05, description="how near a vertex counts as at it, m")


@CONTROLLERS.register("lattice")
class TriangularLattice:
    """Robots take up the vertices of a common triangular lattice, then fill its covering set.

    ## Reference
    The randomized algorithm the survey cites as `savkin2012optimal` (Savkin,
    Javed & Matveev 2012, "Optimal distributed blanket coverage self-deployment
    of mobile wireless sensor networks"). Every robot keeps a lattice angle
    theta_i and a lattice origin q_i. Stage A: robot i moves to the vertex of
    its covering set V[q_i, theta_i] nearest to it (the vertices within R_s of
    the region, edge sqrt(3) R_s), and averages theta_i and q_i with its
    neighbours' by the nearest-neighbour rule (uniform weights over itself and
    its neighbours; the angles as 6 theta on the circle, because the lattice
    repeats every 60 degrees). Stage B: from its vertex v, a robot moves to v
    or to one of v's unoccupied lattice neighbours in the covering set, each
    with equal probability.

    ## Parameters
    - `hold`: False (as the survey states it): in Stage A a robot moves to
      its nearest vertex every period. It then sits at the vertex of its
      lattice nearest to where it was, so it follows its own q_i as the
      origins are averaged, and the team gathers where they agree
      (docs/blanket.md measures it). True: a robot holds its position in
      Stage A until its lattice agrees with its neighbours', then moves.
    - `stage_b`: "as_written": the survey's random move. A robot that moves
      into a free vertex frees its own, so the holes only wander until a
      robot that shares a vertex fills one (docs/blanket.md: 1 of 10 teams
      covers the square in 1,500 periods). "walk": of the robots on one
      vertex one stays: among those within 1e-6 m of the nearest one's
      distance to it, the lowest index. Every other moves to a free lattice
      neighbour, or to any lattice neighbour in the covering set when none
      is free; a robot alone at its vertex stays.
    - `mean`: how theta is averaged. "linear" (as the survey states the
      rule): the plain mean of the neighbours' theta, real numbers in
      [0, 60) degrees. "circular": the mean of exp(6 i theta) on the
      circle, divided by 6, so that theta and theta + 60 degrees count as
      one; it has stable twisted states round a cycle of the graph, in
      which the team never agrees (docs/blanket.md measures both).
    - `agreement`: a robot enters Stage B when its theta and q differ from
      every neighbour's by at most this (rad and m; theta's difference as
      the mean takes it: plain, or modulo 60 degrees) and it is at its vertex;
      default 0.01. Every robot goes on averaging theta and q in Stage B (and
      follows its vertex as the lattice settles).
    - `arrival`: how close to a vertex counts as at it, m; default 0.05.

    ## Task knowledge and messages
    The blanket task's region (`[task] region`, `holes`) and the robot's own
    R_s are told to every robot. Each robot sends its position and its
    theta_i and q_i; a vertex is occupied when a neighbour's position is
    nearest to it. The lattice variables arrive exact and current: `[network]
    delay` and `bits` apply to the positions only. Stage B moves on one
    uniform draw per robot and period (robot i's draw is the i-th of each
    period's n, whatever the others do).
    """

    message = ("position", "lattice")
    Params: ClassVar[type[Parameters]] = LatticeParams

    def __init__(self, **params: Any) -> None:
        p = LatticeParams.model_validate(params)
        self.hold, self.stage_b, self.mean = p.hold, p.stage_b, p.mean
        self.agreement, self.arrival = p.agreement, p.arrival

    def reset(self, n: int, rng: np.random.Generator) -> None:
        """Forget the lattices; each robot's starts from its first measured heading and position."""
        self.rng = rng
        self.started = np.zeros(n, dtype=bool)
        self.angle = np.zeros(n)
        self.origin = np.zeros((n, 2))
        self.settled = np.zeros(n, dtype=bool)  # in Stage B
        self.goal = np.zeros((n, 2), dtype=np.int64)  # Stage B: the vertex it is going to
        self.cover: list[set[tuple[int, int]]] = [set() for _ in range(n)]

    def _spacing(self, p: Perception) -> float:
        if p.task.blanket is None or p.task.sensing_range is None:
            raise ValueError("the lattice controller needs a blanket task's [task] region and R_s")
        return SQRT3 * p.task.sensing_range

    def _agreed(self, graph: csr_array) -> np.ndarray:
        """Per robot: every neighbour's lattice angle and origin within `agreement` of its own."""
        rows = link_rows(graph.indptr)
        cols = graph.indices
        apart = (np.abs(self.angle[rows] - self.angle[cols]) if self.mean == "linear"
                 else grid_distance(self.angle[rows], self.angle[cols]))
        far = ((apart > self.agreement)
               | (np.hypot(*(self.origin[rows] - self.origin[cols]).T) > self.agreement))
        return np.bincount(rows[far], minlength=len(self.angle)) == 0

    def _average(self, graph: csr_array, alive: np.ndarray) -> None:
        """The nearest-neighbour rule on theta (plainly, or as 6 theta on the circle) and q, for the
        alive robots."""
        count = np.diff(graph.indptr) + 1.0
        if self.mean == "linear":
            angle = (graph @ self.angle + self.angle) / count
        else:
            turn = np.exp(6j * self.angle)
            total = graph @ turn + turn
            angle = np.where(np.abs(total) > 0, np.angle(total) / 6.0, self.angle) % lattice.SIXTY
        origin = (graph @ self.origin + self.origin) / count[:, None]
        self.angle = np.where(alive, angle, self.angle)
        self.origin = np.where(alive[:, None], origin, self.origin)

    def _stage_a(self, p: Perception, spacing: float, region, agreed: np.ndarray) -> np.ndarray:
        """Each Stage A robot's nearest vertex of its covering set; robots there and agreed settle."""
        own, target = p.position, p.position.copy()
        moving = np.flatnonzero(p.alive & ~self.settled)
        radius = p.task.sensing_range
        index = lattice.nearest(own[moving], self.origin[moving], self.angle[moving], spacing)
        vertex = lattice.position(index, self.origin[moving], self.angle[moving], spacing)
        inside = shapely.dwithin(shapely.points(vertex), region, radius)
        for row, i in enumerate(moving):
            settle = agreed[i] and inside[row] and np.hypot(*(vertex[row] - own[i])) <= self.arrival
            if not inside[row] or settle:  # the nearest vertex of the lattice is not in the covering set
                cover = lattice.covering_set(region, self.origin[i], self.angle[i], spacing, radius)
                where = lattice.position(cover, self.origin[i], self.angle[i], spacing)
                nearest = int(np.argmin(np.hypot(*(where - own[i]).T)))
                index[row], vertex[row] = cover[nearest], where[nearest]
                settle = agreed[i] and np.hypot(*(vertex[row] - own[i])) <= self.arrival
            if settle:
                self.settled[i] = True
                self.goal[i] = index[row]
                self.cover[i] = {tuple(v) for v in cover}
        go = agreed[moving] | (not self.hold)
        target[moving[go]] = vertex[go]
        return target

    def _stage_b(self, p: Perception, spacing: float, draws: np.ndarray) -> np.ndarray:
        """Each Stage B robot keeps going, or draws its next vertex among v and v's free neighbours."""
        graph, own = p.neighbours, p.position
        rows = link_rows(graph.indptr)
        sent = p.sent_position[graph.indices]
        seen = lattice.nearest(sent, self.origin[rows], self.angle[rows], spacing)  # on the hearer's lattice
        at = lattice.position(self.goal, self.origin, self.angle, spacing)
        away = np.hypot(*(own - at).T)
        taken_by = np.all(seen == self.goal[rows], axis=1) & (np.hypot(*(sent - at[rows]).T) < away[rows])
        taken = np.bincount(rows[taken_by], minlength=p.n) > 0
        for i in np.flatnonzero(p.alive & self.settled & ((away <= self.arrival) | taken)):
            vertex = self.goal[i]
            if taken[i]:
                here = lattice.nearest(own[i], self.origin[i], self.angle[i], spacing)
                vertex = here if tuple(here) in self.cover[i] else vertex
            lo, hi = graph.indptr[i], graph.indptr[i + 1]
            occupied = {tuple(v) for v in seen[lo:hi]}
            around = [w for w in vertex + lattice.NEIGHBOURS if tuple(w) in self.cover[i]]
            free = [w for w in around if tuple(w) not in occupied]
            if self.stage_b == "as_written":
                options = [vertex, *free]
            else:  # walk: of the robots on one vertex one stays, the others step off
                options = (free or around or [vertex]) if self._yields(i, vertex, p, seen[lo:hi],
                                                                       spacing) else [vertex]
            self.goal[i] = options[int(draws[i] * len(options))]
        return lattice.position(self.goal, self.origin, self.angle, spacing)

    def _yields(self, i: int, vertex: np.ndarray, p: Perception, seen: np.ndarray, spacing: float) -> bool:
        """Whether robot i, at `vertex` with the neighbours whose vertices it sees as `seen`, steps
        off: the robots there within TIE of the nearest one's distance are equally near, and of
        those the lowest index stays (one rule for every robot, so exactly one of those who hear
        each other stays)."""
        lo, hi = p.neighbours.indptr[i], p.neighbours.indptr[i + 1]
        here = np.all(seen == vertex, axis=1)
        if not here.any():
            return False
        spot = lattice.position(vertex, self.origin[i], self.angle[i], spacing)
        theirs = np.hypot(*(p.sent_position[p.neighbours.indices[lo:hi][here]] - spot).T)
        mine = np.hypot(*(p.position[i] - spot))
        nearest = min(mine, theirs.min())
        if mine > nearest + TIE:
            return True
        return bool(np.any((theirs <= nearest + TIE) & (p.neighbours.indices[lo:hi][here] < i)))

    def step(self, perception: Perception) -> Command:
        """Stage A for robots still agreeing on a lattice, Stage B for those at a vertex of a common one."""
        p = perception
        spacing = self._spacing(p)
        region = region_of(p.task.blanket)
        draws = self.rng.random(p.n)
        new = p.alive & ~self.started
        self.angle[new] = p.heading[new] % lattice.SIXTY
        self.origin[new] = p.position[new]
        self.started |= new
        agreed = self._agreed(p.neighbours)
        target = self._stage_a(p, spacing, region, agreed)
        self._average(p.neighbours, p.alive)
        settled = p.alive & self.settled
        target[settled] = self._stage_b(p, spacing, draws)[settled]
        step = np.where(p.alive[:, None], target - p.position, 0.0)
        return step_command(step, p)
