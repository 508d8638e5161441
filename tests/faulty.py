"""Plugins for the tests (a file they name, its classes `faulty:Class`): controllers that misbehave
on purpose (one of them declared lockstep), a model without lockstep, a controller that drives
straight ahead, a controller and a task that take their time (for signals), and a task whose measures
fail."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from sim2d.params import Finite, Parameters
from sim2d.robots import IdealUnicycle
from sim2d.tasks import Blanket, Consensus
from sim2d.types import Command, Perception


class Straight:
    """Every robot at the task's speed (or its own of `speeds`) along heading 0 (or its own of `headings`)."""

    message = ("nothing",)

    def __init__(self, speeds: list[float] | None = None, headings: list[float] | None = None) -> None:
        self.speeds, self.headings = speeds, headings

    def reset(self, n: int, rng: np.random.Generator) -> None:
        """Nothing to reset."""

    def step(self, perception: Perception) -> Command:
        """Speed `robots.speed` (or `speeds`), heading 0 (or `headings`)."""
        speed = np.full(perception.n, perception.task.speed) if self.speeds is None else np.array(self.speeds)
        heading = np.zeros(perception.n) if self.headings is None else np.array(self.headings, dtype=float)
        return Command(speed, heading=heading)


class NanAtPeriod:
    """Commands heading 0 until period `at`, then NaN for robot `robot`."""

    message = ("nothing",)

    def __init__(self, at: int = 3, robot: int = 2) -> None:
        self.at, self.robot = at, robot

    def reset(self, n: int, rng: np.random.Generator) -> None:
        """Nothing to reset."""

    def step(self, perception: Perception) -> Command:
        """Heading 0, speed 0.1, with one NaN from period `at` on."""
        heading = np.zeros(perception.n)
        if perception.k >= self.at:
            heading[self.robot] = np.nan
        return Command(np.full(perception.n, 0.1), heading=heading)


class RaisesAtPeriod(NanAtPeriod):
    """Raises a RuntimeError at period `at`."""

    def step(self, perception: Perception) -> Command:
        """Fails at period `at`."""
        if perception.k >= self.at:
            raise RuntimeError("sensor driver crashed")
        return super().step(perception)


class FailsForSomeSeeds:
    """Raises in reset for about half of the seeds (the run's own generator decides)."""

    message = ("nothing",)

    def __init__(self, **params: object) -> None:
        self.params = params

    def reset(self, n: int, rng: np.random.Generator) -> None:
        """Fails when the seed's first draw is below one half."""
        if rng.random() < 0.5:
            raise RuntimeError("this seed fails on purpose")

    def step(self, perception: Perception) -> Command:
        """Heading 0 at speed 0.1."""
        return Command(np.full(perception.n, 0.1), heading=np.zeros(perception.n))


class StepFailsForSomeSeeds(FailsForSomeSeeds):
    """Starts for every seed, then raises at period 2 for about half of them."""

    def reset(self, n: int, rng: np.random.Generator) -> None:
        """Draws whether this seed fails."""
        self.fails = rng.random() < 0.5

    def step(self, perception: Perception) -> Command:
        """As FailsForSomeSeeds, but raising at period 2 where the seed fails."""
        if self.fails and perception.k == 2:
            raise RuntimeError("this seed fails on purpose")
        return super().step(perception)


class NanBeyond(Straight):
    """Straight on, declared lockstep; from period 2, NaN speed for every robot beyond x = `beyond`
    (robot by robot, so it faults the seeds that have such a robot and no others)."""

    lockstep = True

    def __init__(self, beyond: float = 1.7) -> None:
        super().__init__()
        self.beyond = beyond

    def step(self, perception: Perception) -> Command:
        """Straight on, NaN where the robot is beyond the line."""
        command = super().step(perception)
        if perception.k < 2:
            return command
        return Command(np.where(perception.position[:, 0] > self.beyond, np.nan, command.speed),
                       heading=command.heading)


class PerWorldUnicycle(IdealUnicycle):
    """The ideal unicycle declared unable to drive several worlds at once (a plugin model's default)."""

    lockstep = False


class UnplaceableUnicycle(IdealUnicycle):
    """The ideal unicycle without `place` (a plugin model that cannot move a robot)."""

    place = None


class BlanketMeasureFails(Blanket):
    """The blanket task, whose measures of a finished run fail."""

    def metrics(self, trajectory, physical):
        """Fails, as a plugin task's measure might."""
        raise RuntimeError("no measure today")


class SlowStart(Straight):
    """Straight on; its reset writes the file `marker`, then takes `seconds` (a run still being built)."""

    message = ("nothing",)

    def __init__(self, marker: str = "", seconds: float = 0.0) -> None:
        super().__init__()
        self.marker, self.seconds = marker, seconds

    def reset(self, n: int, rng: np.random.Generator) -> None:
        """Marks the file, then waits."""
        Path(self.marker).write_text("building")
        time.sleep(self.seconds)


class SlowParams(Parameters):
    """The file to mark and how long the measures then take."""

    marker: str
    seconds: Finite


class SlowMeasures(Consensus):
    """The consensus task, whose measures of a finished run write the file `marker`, then take `seconds`."""

    Params = SlowParams

    def metrics(self, trajectory, physical):
        """Marks the file, waits, then measures as the consensus task does."""
        Path(self.settings.marker).write_text("measuring")
        time.sleep(self.settings.seconds)
        return super().metrics(trajectory, physical)
