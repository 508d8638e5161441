"""What every shipped task shares: its own `[task]` keys validated, and the knowledge robots are told.

A task of your own subclasses `TaskBase` (or any class satisfying
`sim2d.types.Task`), declares its parameters as a `Params` model and
registers itself where it is defined: `@sim2d.tasks.TASKS.register("name")`.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from pydantic import ValidationError

from sim2d.params import Parameters, describe_error
from sim2d.types import TaskInfo, Trajectory
from sim2d.world.schema import World, WorldCheckError


class NoParams(Parameters):
    """A task without parameters of its own: any extra `[task]` key is an error."""


def task_info(world: World, **told: Any) -> TaskInfo:
    """The task knowledge every robot of `world` is told, with the task's own (`told`: its typed
    information, e.g. `sweep=SweepInfo(...)`)."""
    return TaskInfo(
        kind=world.task.kind,
        speed=world.robots.speed,
        heading_steps=world.robots.heading_steps,
        landmarks=tuple(tuple(lm.at) for lm in world.landmark),
        sensing_range=world.sensing_range,
        comm_range=world.comm_range,
        **told,
    )


class TaskBase:
    """A task bound to one world: `Params` validates its keys, `check` what it needs of the world.

    Subclasses set `Params`, `headline` and `converged`, and override `check`,
    `targets` and `metrics` where they have something to say.
    """

    Params: ClassVar[type[Parameters]] = NoParams
    headline: ClassVar[tuple[str, ...]] = ()
    converged: ClassVar[str] = ""

    def __init__(self, world: World) -> None:
        self.world = world
        try:
            self.settings = self.Params.model_validate(world.task.params)
        except ValidationError as err:
            raise WorldCheckError(*describe_error(err, "task")) from None
        self.check()
        self.info = task_info(world, **self.told())

    def told(self) -> dict[str, Any]:
        """The task's own knowledge every robot is told, as `TaskInfo` fields (none by default)."""
        return {}

    def check(self) -> None:
        """Raise `WorldCheckError` naming the key when the world lacks what the task needs."""

    def targets(self, position: np.ndarray) -> np.ndarray | None:
        """No target points."""
        return None

    def metrics(self, trajectory: Trajectory, physical: bool) -> dict[str, Any]:
        """No metrics beyond the task-independent ones."""
        return {}
