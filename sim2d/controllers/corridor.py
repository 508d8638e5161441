"""The corridor sweep: a barrier across a corridor that sweeps along it (Cheng & Savkin 2011)."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from pydantic import Field

from sim2d.controllers.barrier import BarrierGain
from sim2d.controllers.lines import between_ends, toward
from sim2d.controllers.registry import CONTROLLERS
from sim2d.controllers.weights import Laziness, mix, scheme_of
from sim2d.params import Parameters
from sim2d.types import Command, Perception


class CorridorParams(Parameters):
    """The `[controller]` keys of `corridor`."""

    gain: BarrierGain = 0.5
    weights: str = Field("uniform", description="the weighting scheme of the along-corridor mean")
    laziness: Laziness = 0.0


@CONTROLLERS.register("corridor")
class CorridorSweep:
    """A barrier across a corridor that sweeps along it at v_0 (Cheng & Savkin 2011).

    ## Reference
    docs/algorithms.md, "Corridor": walls W1 = {l . p = d1}, W2 = {l . p = d2}, l the right
    normal of the corridor direction m. Across: the barrier rule on q = l . s
    with the walls as virtual ends (spacing (d1 - d2) / (n + 1)); along:
    a_i <- the weighted mean of a = m . s over the robot and its neighbours,
    plus v_0 T.

    ## Parameters
    - `gain`: g of the barrier rule, default 0.5.
    - `weights`, `laziness`: the weighting scheme of the along-corridor mean.

    ## Task knowledge and messages
    The corridor (axis and width) and the corridor task's `[task]
    sweep_speed` (v_0, m/s) are told to every robot; each robot sends its
    position.
    """

    message = ("position",)
    lockstep = True  # row-local, no draws: run once over a batch's worlds (sim2d.sim.lockstep)

    Params: ClassVar[type[Parameters]] = CorridorParams

    def __init__(self, **params: Any) -> None:
        p = CorridorParams.model_validate(params)
        self.gain = p.gain
        self.scheme = scheme_of(p.weights, p.laziness, without_boundary="the corridor")
        self.message = ("position", *self.scheme.message)

    def reset(self, n: int, rng: np.random.Generator) -> None:
        """No state."""

    def step(self, perception: Perception) -> Command:
        """One period of the corridor law for every robot."""
        p = perception
        if p.task.corridor is None:
            raise ValueError("the corridor controller needs a [corridor] and [task] sweep_speed")
        m, normal, d2, d1 = p.task.corridor.frame()
        q, a = p.position @ normal, p.position @ m
        sent_q, sent_a = (q, a) if p.messages is None else (p.sent_position @ normal, p.sent_position @ m)
        across = between_ends(q, sent_q, p.neighbours, d2, d1, self.gain)
        w = self.scheme.weights(p.neighbours)
        along = mix(w, a, sent_a) + p.task.corridor.sweep_speed * p.T
        target = across[:, None] * normal + along[:, None] * m
        return toward(p.position, target, p.T)
