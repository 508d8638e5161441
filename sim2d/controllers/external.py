"""Commands from outside sim2d: a Robotarium script (`sim2d.robotarium`) or anything else that gives
`Simulation.step` a command every period."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from pydantic import Field

from sim2d.controllers.registry import CONTROLLERS
from sim2d.params import Parameters
from sim2d.types import Command, Perception


class ExternalParams(Parameters):
    """The `[controller]` keys of `external`."""

    source: str = Field("", description="what gave the commands (a script's path, say), for the record")


@CONTROLLERS.register("external")
class External:
    """No law: every period's command is given to `Simulation.step(command)` by whoever drives the run.

    A world with this controller records a run whose commands came from
    elsewhere (`sim2d.robotarium` writes such worlds): its folder renders,
    replays and is measured like any other, and the commands it drove with
    are in its trajectory. It cannot be run again by itself: asked for a
    command, it stops the run with a line saying where the commands came
    from.
    """

    message = ()
    Params: ClassVar[type[Parameters]] = ExternalParams

    def __init__(self, **params: Any) -> None:
        self.source = ExternalParams.model_validate(params).source

    def reset(self, n: int, rng: np.random.Generator) -> None:
        """No state."""

    def step(self, perception: Perception) -> Command:
        """Refused: the commands of this world come from outside."""
        origin = f" (they came from {self.source})" if self.source else ""
        raise ValueError("the controller 'external' has no law: its commands are given to "
                         f"Simulation.step(command) by whatever drives the run{origin}")
