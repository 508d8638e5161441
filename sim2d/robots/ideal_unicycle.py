"""The ideal unicycle: the report's discrete-time kinematics, outside pymunk."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from sim2d.params import Parameters
from sim2d.robots.limits import snap_heading
from sim2d.robots.registry import MODELS
from sim2d.types import Command, RobotSpec, RobotState, wrap


@MODELS.register("ideal_unicycle")
class IdealUnicycle:
    """Pure kinematics s(k+1) = s(k) + T v u(theta), instant heading, no contacts.

    ## Reference
    The report's robot model (chapter 5, eq. sim_sys1-2), with the heading
    commanded at period k taking effect at once for that period.

    ## Assumptions
    |v| is capped at `v_max` (and turn-rate commands at `w_max`); nothing else
    limits motion. Robots pass through walls and each other: crossings and
    overlaps are measured, not prevented. With `heading_steps = M` the heading
    is exactly the nearest stepper level of the command.

    Turn-rate commands integrate theta(k+1) = theta(k) + T w and move along
    the mid-period heading theta(k) + T w / 2.
    """

    physical: ClassVar[bool] = False
    lockstep: ClassVar[bool] = True  # elementwise: several worlds' robots stacked move as alone
    Params: ClassVar[type[Parameters]] = Parameters  # none of its own

    def __init__(self, spec: RobotSpec, poses: np.ndarray, space: object = None, **params: Any) -> None:
        self.settings = self.Params.model_validate(params)
        self.spec = spec
        self._position = np.array(poses[:, :2], dtype=float)
        heading = np.array(poses[:, 2], dtype=float)
        if spec.heading_steps:
            heading = snap_heading(heading, spec.heading_steps)
        self._heading = heading
        self._speed = np.zeros(len(poses))
        self._turn_rate = np.zeros(len(poses))

    def state(self) -> RobotState:
        """Copies of the current positions, headings, speeds and turn rates."""
        return RobotState(
            self._position.copy(), self._heading.copy(), self._speed.copy(),
            self._turn_rate.copy(),
        )

    def set_present(self, present: np.ndarray) -> None:
        """Nothing to do: ideal robots touch nothing, and absent ones are never alive."""

    def place(self, robots: np.ndarray, poses: np.ndarray) -> None:
        """Put `robots` (indices into the stacked team) down at `poses` [x, y, theta], at rest (the
        heading on its stepper level)."""
        heading = np.asarray(poses[:, 2], dtype=float)
        if self.spec.heading_steps:
            heading = snap_heading(heading, self.spec.heading_steps)
        self._position[robots] = poses[:, :2]
        self._heading[robots] = heading
        self._speed[robots] = 0.0
        self._turn_rate[robots] = 0.0

    def advance(self, command: Command, alive: np.ndarray, T: float, substeps: int,
                samples: int = 1) -> list[RobotState]:
        """Apply `command` for one control period of length T (substeps unused).

        Returns the states at times jT / samples, 0 < j < samples, inside the
        period: on the straight step, with the new heading (turn-rate commands:
        the heading turned by j T w / samples).
        """
        spec = self.spec
        v = np.where(alive, command.speed, 0.0)
        if spec.v_max is not None:
            v = np.clip(v, -spec.v_max, spec.v_max)
        old = self._heading
        if command.heading is not None:
            new = np.where(alive, command.heading, old)
            if spec.heading_steps:
                new = snap_heading(new, spec.heading_steps)
            travel = new
        else:
            w = np.where(alive, command.turn_rate, 0.0)
            if spec.w_max is not None:
                w = np.clip(w, -spec.w_max, spec.w_max)
            new = old + T * w
            if spec.heading_steps:
                new = snap_heading(new, spec.heading_steps)
            travel = old + 0.5 * T * w
        step = (T * v)[:, None] * np.column_stack((np.cos(travel), np.sin(travel)))
        turn_rate = wrap(new - old) / T
        inside = [RobotState(self._position + (j / samples) * step,
                             new if command.heading is not None else old + (j * T / samples) * w,
                             v, turn_rate) for j in range(1, samples)]
        self._position = self._position + step
        self._turn_rate = turn_rate
        self._heading = new
        self._speed = v
        return inside
