"""Barrier coverage between two landmarks (Cheng & Savkin 2009)."""

from __future__ import annotations

from typing import Annotated, Any, ClassVar

import numpy as np
from pydantic import Field

from sim2d.controllers.lines import between_ends, toward
from sim2d.controllers.registry import CONTROLLERS
from sim2d.params import Finite, Parameters
from sim2d.types import Command, Perception

BarrierGain = Annotated[Finite, Field(gt=0.0, le=1.0, description="g of the barrier rule, in (0, 1]: 0.5 "
                                     "is order-preserving, 1 jumps to the midpoint (and swaps the order)")]


class BarrierParams(Parameters):
    """The `[controller]` keys of `barrier`."""

    gain: BarrierGain = 0.5


@CONTROLLERS.register("barrier")
class Barrier:
    """Robots spread evenly between two landmarks L1 and L2.

    ## Reference
    Cheng & Savkin 2009 and the report's survey (docs/algorithms.md, "Barrier"): targets
    h_i = L1 + i D / (n + 1) u, D = |L2 - L1|, u = (L2 - L1) / D. Each robot
    moves its projection q = u . (s - L1) toward the midpoint of its nearest
    neighbours on either side (the landmarks as virtual end neighbours) by the
    gain g, and its offset r = u_perp . (s - L1) by (1 - g) toward the line.
    Requires D / (n + 1) < R_c.

    ## Parameters
    - `gain`: g in (0, 1], default 0.5 (order-preserving); g = 1 is the
      "jump to the midpoint" rule, whose simultaneous jumps swap the order.

    ## Task knowledge and messages
    L1 and L2 are the world's first two landmarks, told to every robot; each
    robot sends its position.
    """

    message = ("position",)
    lockstep = True  # row-local, no draws: run once over a batch's worlds (sim2d.sim.lockstep)

    Params: ClassVar[type[Parameters]] = BarrierParams

    def __init__(self, **params: Any) -> None:
        self.gain = BarrierParams.model_validate(params).gain

    def reset(self, n: int, rng: np.random.Generator) -> None:
        """No state."""

    def step(self, perception: Perception) -> Command:
        """One period of the barrier rule for every robot."""
        p = perception
        if len(p.task.landmarks) < 2:
            raise ValueError("the barrier controller needs two landmarks")
        l1, u, span = p.task.landmark_frame()
        u_perp = np.array([-u[1], u[0]])
        rel = p.position - l1
        q, r = rel @ u, rel @ u_perp
        sent = q if p.messages is None else (p.sent_position - l1) @ u
        big_q = between_ends(q, sent, p.neighbours, 0.0, span, self.gain)
        target = l1 + big_q[:, None] * u + ((1 - self.gain) * r)[:, None] * u_perp
        return toward(p.position, target, p.T)
