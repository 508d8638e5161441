"""Formation building: robots agree on a heading and a formation centre, and take their slots.

docs/blanket.md, "Formation building", states the law and what it was measured to do.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from pydantic import Field

from sim2d import shapes
from sim2d.controllers.registry import CONTROLLERS
from sim2d.params import Bool, Parameters
from sim2d.types import Command, Perception


class FormationParams(Parameters):
    """The `[controller]` keys of `formation`."""

    leader: Bool = Field(False, description="robot 0 leads (keeps its heading and centre), or leaderless")


@CONTROLLERS.register("formation")
class FormationBuilding:
    """Leaderless or led formation building: a common heading and a given shape, from random starts.

    ## Reference
    The survey's formation building (Savkin & Teimoori 2009, cited as
    `savkin2009decentralized`): vehicles with speed and turn-rate limits
    reach a common heading and a given formation shape (line, wedge, square),
    leaderless or with a leader whose heading the others come to. Robot i
    keeps a heading phi_i and an estimate c_i of the formation's centre,
    starting from its measured heading and from the centre its own slot d_i
    implies, c_i = p_i - R(phi_i) d_i. Every period it averages both with its
    neighbours' by the nearest-neighbour rule (phi as unit vectors, uniform
    weights over itself and its neighbours), moves the centre on by the
    formation speed v, c_i <- mean(c_j) + v T u(phi_i), and heads for its
    slot c_i + R(phi_i) d_i. With `leader = true` robot 0 is the leader: it
    keeps its first heading and the centre its own slot implies, and never
    averages.

    ## Parameters
    - `leader`: False (leaderless) or True (robot 0 leads).

    ## Task knowledge and messages
    The formation task's `shape` and `spacing` and the formation speed v
    (`robots.speed`) are told to every robot. Each robot sends phi_i and c_i;
    they arrive exact and current (`[network] delay` and `bits` do not apply
    to them). A robot's slot is the one of its index in a team of n.
    """

    message = ("heading", "centre")
    Params: ClassVar[type[Parameters]] = FormationParams

    def __init__(self, **params: Any) -> None:
        self.leader = FormationParams.model_validate(params).leader

    def reset(self, n: int, rng: np.random.Generator) -> None:
        """Forget the headings and centres; each robot's start from its first measurements."""
        self.started = np.zeros(n, dtype=bool)
        self.phi = np.zeros(n)
        self.centre = np.zeros((n, 2))

    def step(self, perception: Perception) -> Command:
        """One averaging update of phi and c, then each robot toward its slot."""
        p = perception
        if p.task.formation is None:
            raise ValueError("the formation controller needs a formation task's [task] shape and spacing")
        slot = shapes.slots(p.task.formation.shape, p.n, p.task.formation.spacing)
        new = p.alive & ~self.started
        self.phi[new] = p.heading[new]
        self.centre[new] = p.position[new] - shapes.turned(slot[new], p.heading[new])
        self.started |= new
        graph = p.neighbours
        count = np.diff(graph.indptr) + 1.0
        turn = np.exp(1j * self.phi)
        phi = np.angle(graph @ turn + turn)
        centre = (graph @ self.centre + self.centre) / count[:, None]
        moving = p.alive.copy()
        if self.leader:
            moving[0] = False
            self.centre[0] = p.position[0] - shapes.turned(slot[:1], self.phi[:1])[0]
        self.phi = np.where(moving, phi, self.phi)
        self.centre = np.where(moving[:, None], centre, self.centre)
        self.centre += p.task.speed * p.T * np.column_stack([np.cos(self.phi), np.sin(self.phi)])
        step = np.where(p.alive[:, None], self.centre + shapes.turned(slot, self.phi) - p.position, 0.0)
        length = np.hypot(step[:, 0], step[:, 1])
        return Command(speed=length / p.T,
                       heading=np.where(length > 1e-12, np.arctan2(step[:, 1], step[:, 0]), self.phi))
