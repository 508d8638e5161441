"""One controller over every world of a batch, for a controller class that declares `lockstep = True`.

Such a law is called once per period over all B worlds' robots (rows
b n .. (b + 1) n are world b's) with the worlds' perceptions side by side and
their graphs block by block, so no message crosses from one world to
another. Its class promises what makes that equal to B separate calls, bit
for bit: robot i's command is arithmetic on its own row and its
neighbours' only (no sums, extremes or draws over the team), its state is
per-robot arrays, and it raises only for the world (a missing boundary or
task key), never for one team's state. `sim2d.check_controller` tests the
promise (docs/architecture.md, "Seeds in lockstep").
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import csr_array

from sim2d.sim.lanes import block_diagonal, blocks, command_part, stack
from sim2d.types import Command, Controller, ObstacleView, Perception


def join_obstacles(views: list[ObstacleView | None]) -> ObstacleView | None:
    """B worlds' obstacle views as one, each world's detections made when first read."""
    if views[0] is None:
        return None
    return ObstacleView(
        views[0].keys,
        lambda: (stack([v.point for v in views]), stack([v.distance for v in views])),
        lambda: tuple(stack(parts) for parts in zip(*(v.surfaces() for v in views), strict=True)))


def obstacle_rows(view: ObstacleView | None, rows: slice) -> ObstacleView | None:
    """One world's rows of several worlds' obstacle view (detected when first read, for them all)."""
    if view is None:
        return None
    return ObstacleView(view.keys, lambda: (view.point[rows], view.distance[rows]),
                        lambda: tuple(part[rows] for part in view.surfaces()))


def join_perceptions(perceptions: list[Perception]) -> Perception:
    """B worlds' perceptions as one of B n robots (period, time and task knowledge of the latest)."""
    latest = max(perceptions, key=lambda p: p.k)
    return Perception(
        k=latest.k, t=latest.t, T=latest.T,
        position=stack([p.position for p in perceptions]),
        heading=stack([p.heading for p in perceptions]),
        speed=stack([p.speed for p in perceptions]),
        alive=stack([p.alive for p in perceptions]),
        neighbours=block_diagonal([p.neighbours for p in perceptions]),
        boundary=stack([p.boundary for p in perceptions]), task=latest.task,
        obstacles=join_obstacles([p.obstacles for p in perceptions]),
        ranges=stack([p.ranges for p in perceptions]), messages=stack([p.messages for p in perceptions]),
        robots=stack([p.robots for p in perceptions]),
    )


class SharedController:
    """A lockstep controller over B worlds of n robots: `decide` steps it once for them all."""

    def __init__(self, controller: Controller, worlds: int, n: int) -> None:
        self.controller = controller
        self.worlds, self.n = worlds, n
        self.command: Command | None = None
        self._weights: csr_array | None = None  # the law's W of its last step, once asked for

    def reset(self, rng: np.random.Generator) -> None:
        """Reset the law for all B n robots (a lockstep law draws nothing from `rng`)."""
        self.controller.reset(self.worlds * self.n, rng)

    def decide(self, perception: Perception) -> None:
        """This period's commands of every world's robots, from their perceptions side by side
        (`join_perceptions`)."""
        self.command = self.controller.step(perception)
        self._weights = None

    def share(self, b: int) -> LaneShare:
        """World b's part, to stand in for its own controller."""
        return LaneShare(self, b)

    def commands(self, b: int) -> Command:
        """World b's rows of the command last decided."""
        return command_part(self.command, b, self.n)

    def weight_matrix(self, b: int) -> csr_array | None:
        """World b's block of the law's weight matrix W of its last step (its rows are each as the
        world's law alone makes them: the law is row-local); an AttributeError for a law without."""
        if self._weights is None:
            self._weights = self.controller.weight_matrix
        return None if self._weights is None else blocks(self._weights, self.n, [b])


class LaneShare:
    """One world's rows of a SharedController, in place of that world's own controller (the engine
    takes its commands from `SharedController.commands`): `coordination` is its rows of the state."""

    def __init__(self, shared: SharedController, b: int) -> None:
        self.shared, self.b = shared, b

    @property
    def circular(self) -> bool:
        """Whether the coordination variables are angles."""
        return self.shared.controller.circular

    @property
    def weight_matrix(self) -> csr_array | None:
        """This world's weight matrix of the last step (`SharedController.weight_matrix`; a law
        without one has none: then this is no `WeightMatrixSource`)."""
        return self.shared.weight_matrix(self.b)

    @property
    def coordination(self) -> np.ndarray | None:
        """This world's coordination variables after the last step."""
        values, n = self.shared.controller.coordination, self.shared.n
        return None if values is None else values[self.b * n:(self.b + 1) * n]

    def reset(self, n: int, rng: np.random.Generator) -> None:
        """Nothing: the shared law is reset once for the batch."""
