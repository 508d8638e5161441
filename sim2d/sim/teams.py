"""A mixed team's robot model: one model per team (`[[team]]`), over the same worlds, moved as one.

Robots are numbered team after team, so team t's robots are rows
first_t .. first_t + n_t of each world. `Teams` gives every team's model
its rows of the stacked command and puts their states back in robot order;
to the engine it is one robot model. Ideal teams move each by its own
model. Teams in the physics share each world's pymunk space, so that their
robots collide with one another: every team's model adds its bodies to the
spaces (`add_bodies`), then binds its drive to its rows of one read and one
write slab of every body (`bind`), and `Teams` reads every space once per
physics step, lets each team's drive set its robots' velocities, and steps
every space once (what `DiffDrive.step_physics` does for one team).
"""

from __future__ import annotations

from dataclasses import fields
from typing import Any

import numpy as np

from sim2d.chipmunk import SpaceIO
from sim2d.robots.diff_drive import STEP_FIELDS, space_slabs
from sim2d.types import Command, RobotState


def team_index(team_of: np.ndarray, worlds: int) -> list[np.ndarray]:
    """Per team, the rows of its robots in the stacked (worlds x n) arrays, world after world."""
    n = len(team_of)
    offsets = (np.arange(worlds) * n)[:, None]
    return [(offsets + np.flatnonzero(team_of == t)[None]).reshape(-1) for t in range(team_of.max() + 1)]


class Teams:
    """Every team's robot model as one (the `RobotModel` protocol over the whole stacked team).

    `models[t]` moves team t's robots, rows `index[t]` of every stacked array;
    `io` reads and steps the spaces the teams share (None for ideal teams, each
    of whose models moves on its own).
    """

    def __init__(self, models: list[Any], index: list[np.ndarray], io: SpaceIO | None) -> None:
        self.models, self.index, self._io = models, index, io
        self._stepped = None if io is None else io.reading(STEP_FIELDS)
        self.physical = io is not None
        self.size = sum(len(rows) for rows in index)
        self._team = np.empty(self.size, dtype=np.int64)  # stacked row -> its team and its row there
        self._local = np.empty(self.size, dtype=np.int64)
        for t, rows in enumerate(index):
            self._team[rows], self._local[rows] = t, np.arange(len(rows))

    @classmethod
    def in_physics(cls, members: list[tuple[type, Any, dict[str, Any]]], poses: np.ndarray,
                   spaces: list[Any], index: list[np.ndarray]) -> Teams:
        """Teams sharing the `spaces`: member t is (model class, its RobotSpec, its own parameters), its
        robots rows `index[t]` of the stacked `poses`."""
        models = []
        for (model_class, spec, params), rows in zip(members, index, strict=True):
            model = model_class.__new__(model_class)
            model.add_bodies(spec, poses[rows], spaces, **params)
            models.append(model)
        slab_in, slab_out, io = space_slabs(spaces)
        io.read()
        first = 0
        for model in models:
            model.bind(slab_in, slab_out, None, first)
            first += model.n
        return cls(models, index, io)

    def _merge(self, parts: list[RobotState]) -> RobotState:
        """Each team's state put back in robot order."""
        out = {}
        for f in fields(RobotState):
            arrays = [getattr(p, f.name) for p in parts]
            whole = np.empty((self.size, *arrays[0].shape[1:]), dtype=arrays[0].dtype)
            for rows, a in zip(self.index, arrays, strict=True):
                whole[rows] = a
            out[f.name] = whole
        return RobotState(**out)

    def _read(self) -> None:
        if self._io is not None:
            self._io.read()

    def state(self) -> RobotState:
        """Every robot's state, in robot order."""
        self._read()
        return self._merge([model.state() for model in self.models])

    def set_present(self, present: np.ndarray) -> None:
        """Each team's share of the mask to its model."""
        for model, rows in zip(self.models, self.index, strict=True):
            model.set_present(present[rows])

    def place(self, robots: np.ndarray, poses: np.ndarray) -> None:
        """Each robot put down by its team's model."""
        robots = np.asarray(robots, dtype=np.int64)
        for t, model in enumerate(self.models):
            mine = self._team[robots] == t
            if mine.any():
                model.place(self._local[robots[mine]], poses[mine])

    def set_wheel_gains(self, gains: np.ndarray) -> None:
        """Each team's share of the wheel factors to its model."""
        for model, rows in zip(self.models, self.index, strict=True):
            model.set_wheel_gains(gains[rows])

    @staticmethod
    def _share(command: Command, rows: np.ndarray) -> Command:
        """A team's rows of a command."""
        heading, turn_rate = command.heading, command.turn_rate
        return Command(np.asarray(command.speed)[rows],
                       heading=None if heading is None else np.asarray(heading)[rows],
                       turn_rate=None if turn_rate is None else np.asarray(turn_rate)[rows])

    def advance(self, command: Command, alive: np.ndarray, T: float, substeps: int,
                samples: int = 1) -> list[RobotState]:
        """Hold `command` for one control period: ideal teams each by its model; teams in the physics
        `substeps` shared physics steps (the states inside, as a model's `advance` returns them)."""
        shares = [(self._share(command, rows), alive[rows]) for rows in self.index]
        if not self.physical:
            inside = [model.advance(c, a, T, substeps, samples)
                      for model, (c, a) in zip(self.models, shares, strict=True)]
            return [self._merge(list(states)) for states in zip(*inside, strict=True)]
        for model, (c, a) in zip(self.models, shares, strict=True):
            model.set_command(c, a)
        dt = T / substeps
        every = substeps // samples
        inside = []
        for i in range(1, substeps + 1):
            self._io.read(self._stepped)
            for model in self.models:
                model.drive(dt)
            self._io.write_and_step(dt)
            if i % every == 0 and i < substeps:
                inside.append(self.state())
        return inside
