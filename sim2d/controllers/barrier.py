"""Barrier coverage between two landmarks, and the corridor sweep (Cheng & Savkin 2009, 2011)."""

from __future__ import annotations

from typing import Annotated, Any, ClassVar

import numpy as np
from pydantic import Field

from sim2d.controllers.lines import nearest_on_each_side
from sim2d.controllers.registry import CONTROLLERS
from sim2d.controllers.weights import SCHEMES, Laziness, mix
from sim2d.params import Finite, Parameters
from sim2d.types import Command, Perception


def _toward(position: np.ndarray, target: np.ndarray, T: float) -> Command:
    """Drive to `target` in one period: speed |target - s| / T along atan2(target - s)."""
    step = target - position
    speed = np.hypot(step[:, 0], step[:, 1]) / T
    return Command(speed=speed, heading=np.arctan2(step[:, 1], step[:, 0]))


def between_ends(q: np.ndarray, sent: np.ndarray, neighbours, low: float, high: float,
                 gain: float) -> np.ndarray:
    """Q = q + g ((q_l + q_r) / 2 - q), with the ends `low`, `high` as virtual neighbours.

    `q` holds each robot's own value, `sent` the values its neighbours
    receive. q_l = low if q <= low, else the nearest neighbour below (or `low`, whichever
    is nearer); q_r likewise with `high` (docs/algorithms.md, "Barrier"). g = 0.5 keeps the
    order of the robots; g = 1 (jump to the midpoint) swaps it.
    """
    left, right = nearest_on_each_side(neighbours.indptr, q, sent[neighbours.indices])
    q_l = np.where(q <= low, low, np.fmax(left, low))
    q_r = np.where(q >= high, high, np.fmin(right, high))
    return q + gain * ((q_l + q_r) / 2 - q)


BarrierGain = Annotated[Finite, Field(gt=0.0, le=1.0, description="g of the barrier rule, in (0, 1]: 0.5 "
                                     "is order-preserving, 1 jumps to the midpoint (and swaps the order)")]


class BarrierParams(Parameters):
    """The `[controller]` keys of `barrier`."""

    gain: BarrierGain = 0.5


class CorridorParams(Parameters):
    """The `[controller]` keys of `corridor`."""

    gain: BarrierGain = 0.5
    weights: str = Field("uniform", description="the weighting scheme of the along-corridor mean")
    laziness: Laziness = 0.0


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
        return _toward(p.position, target, p.T)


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
        self.scheme = SCHEMES.get(p.weights)(laziness=p.laziness)
        if self.scheme.needs_boundary:
            raise ValueError(f"weights {p.weights!r} need a boundary; the corridor has none")
        self.message = ("position", *self.scheme.message)

    def reset(self, n: int, rng: np.random.Generator) -> None:
        """No state."""

    def step(self, perception: Perception) -> Command:
        """One period of the corridor law for every robot."""
        p = perception
        if p.task.corridor_axis is None or "sweep_speed" not in p.task.params:
            raise ValueError("the corridor controller needs a [corridor] and [task] sweep_speed")
        m, normal, d2, d1 = p.task.corridor_frame()
        q, a = p.position @ normal, p.position @ m
        sent_q, sent_a = (q, a) if p.messages is None else (p.sent_position @ normal, p.sent_position @ m)
        across = between_ends(q, sent_q, p.neighbours, d2, d1, self.gain)
        w = self.scheme.weights(p.neighbours)
        along = mix(w, a, sent_a) + float(p.task.params["sweep_speed"]) * p.T
        target = across[:, None] * normal + along[:, None] * m
        return _toward(p.position, target, p.T)
