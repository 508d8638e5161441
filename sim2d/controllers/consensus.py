"""Nearest-neighbour heading consensus: the linear rule and Vicsek's vector average."""

from __future__ import annotations

from typing import Any, ClassVar, Literal

import numpy as np
from pydantic import Field

from sim2d.controllers.registry import CONTROLLERS
from sim2d.controllers.weights import Laziness, mix, scheme_of, square
from sim2d.params import Parameters
from sim2d.types import Command, Perception


class ConsensusParams(Parameters):
    """The `[controller]` keys of `consensus`."""

    rule: Literal["jadbabaie", "vicsek"] = Field(
        "jadbabaie", description="the linear average of the coordination variables, or Vicsek's vector "
                                 "average")
    weights: str = Field("uniform", description="the weighting scheme (`sim2d list schemes`)")
    laziness: Laziness = 0.0


@CONTROLLERS.register("consensus")
class Consensus:
    """Heading consensus by weighted nearest-neighbour averaging.

    ## Reference
    `rule = "jadbabaie"`: phi_i(k+1) = sum_j W_ij(k) phi_j(k), the linear
    average of real-valued coordination variables (Jadbabaie, Lin & Morse
    2003; the report's eq. sim_jadbabie / sim_weighted_avg). It averages angles
    as numbers, so it means what it says only for headings inside a half-open
    interval shorter than pi (the report uses [0, pi)).

    `rule = "vicsek"`: theta_i(k+1) = atan2(sum_j W_ij sin theta_j,
    sum_j W_ij cos theta_j) (Vicsek et al. 1995; eq. vicsek_model with atan2
    for the right quadrant): correct across the 0 / 2 pi cut, not linear.

    ## Parameters
    - `rule`: "jadbabaie" | "vicsek".
    - `weights`: a weighting scheme name (see `controllers.weights`).
    - `laziness`: alpha in [0, 1): W' = (1 - alpha) W + alpha I.

    ## Messages
    `message` lists what each robot sends its neighbours: its coordination
    variable phi_i, plus what the weighting scheme needs (its neighbour list
    for `cosine`). The commanded heading is phi_i(k+1), held for the period;
    the speed is the world's constant speed.
    """

    lockstep = True  # row-local, no draws: run once over a batch's worlds (sim2d.sim.lockstep)
    Params: ClassVar[type[Parameters]] = ConsensusParams

    def __init__(self, **params: Any) -> None:
        p = ConsensusParams.model_validate(params)
        self.rule = p.rule
        self.scheme = scheme_of(p.weights, p.laziness, without_boundary="consensus")
        self.message = ("coordination", *self.scheme.message)
        self.circular = p.rule == "vicsek"
        self.coordination: np.ndarray | None = None
        self._weights = None

    def reset(self, n: int, rng: np.random.Generator) -> None:
        """Forget the coordination variables; they start from the first measured headings."""
        self.coordination = None
        self._weights = None

    @property
    def weight_matrix(self):
        """The sparse n x n W of the last step (None before the first)."""
        return None if self._weights is None else square(self._weights)

    def step(self, perception: Perception) -> Command:
        """One averaging update phi(k+1) = W(k) phi(k) (or its vector form)."""
        phi = perception.heading.copy() if self.coordination is None else self.coordination
        sent = perception.sent_coordination(phi)
        w = self.scheme.weights(perception.neighbours)
        if self.rule == "jadbabaie":
            phi = mix(w, phi, sent)
        else:
            sin, cos = np.sin(phi), np.cos(phi)
            sent_sin, sent_cos = (sin, cos) if sent is phi else (np.sin(sent), np.cos(sent))
            phi = np.arctan2(mix(w, sin, sent_sin), mix(w, cos, sent_cos))
        self.coordination = phi
        self._weights = w
        return Command(speed=np.full(perception.n, perception.task.speed), heading=phi.copy())
