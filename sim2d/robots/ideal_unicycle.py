"""The ideal unicycle: the report's discrete-time kinematics, outside pymunk."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from numba import njit

from sim2d.params import Parameters
from sim2d.robots.limits import snap_heading
from sim2d.robots.registry import MODELS
from sim2d.types import TWO_PI, Command, RobotSpec, RobotState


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
        n = len(self._heading)
        by_heading = command.heading is not None
        steer = command.heading if by_heading else command.turn_rate
        v, new, travel, w = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
        _steer(np.asarray(alive, dtype=bool), np.asarray(command.speed, dtype=np.float64),
               np.asarray(steer, dtype=np.float64), self._heading, by_heading,
               np.inf if spec.v_max is None else spec.v_max, np.inf if spec.w_max is None else spec.w_max,
               T, spec.heading_steps or 0, v, new, travel, w)
        old = self._heading
        step, position, turn_rate = np.empty((n, 2)), np.empty((n, 2)), np.empty(n)
        _move(self._position, v, np.cos(travel), np.sin(travel), new, old, T, step, position, turn_rate)
        inside = [RobotState(self._position + (j / samples) * step,
                             new if by_heading else old + (j * T / samples) * w,
                             v, turn_rate) for j in range(1, samples)]
        self._position = position
        self._turn_rate = turn_rate
        self._heading = new
        self._speed = v
        return inside


@njit(cache=True)
def _steer(alive: np.ndarray, speed: np.ndarray, steer: np.ndarray, old: np.ndarray, by_heading: bool,
           v_max: float, w_max: float, T: float, steps: int, v: np.ndarray, new: np.ndarray,
           travel: np.ndarray, w: np.ndarray) -> None:
    """Each robot's speed (0 if not alive, clipped to v_max), its heading at the period's end and the
    heading it travels along, and its turn rate (turn-rate commands: 0 if not alive, clipped to
    w_max) into `v`, `new`, `travel` and `w`: np.where, np.clip and `snap_heading`'s arithmetic
    (steps > 0) value for value."""
    q = TWO_PI / steps if steps else 0.0
    for i in range(len(old)):
        v[i] = _clip(speed[i] if alive[i] else 0.0, v_max)
        if by_heading:
            heading = steer[i] if alive[i] else old[i]
        else:
            w[i] = _clip(steer[i] if alive[i] else 0.0, w_max)
            heading = old[i] + T * w[i]
            travel[i] = old[i] + 0.5 * T * w[i]
        new[i] = (np.rint(heading / q) % steps) * q if steps else heading
        if by_heading:
            travel[i] = new[i]


@njit(cache=True, inline="always")
def _clip(x: float, bound: float) -> float:
    """np.clip(x, -bound, bound) (a NaN stays NaN)."""
    return -bound if x < -bound else bound if x > bound else x


@njit(cache=True)
def _move(position: np.ndarray, v: np.ndarray, cos: np.ndarray, sin: np.ndarray, new: np.ndarray,
          old: np.ndarray, T: float, step: np.ndarray, moved: np.ndarray, turn_rate: np.ndarray) -> None:
    """Each robot's straight step T v (cos, sin) into `step`, its position after it into `moved`, and
    its turn rate over the period, the heading's change wrapped to [-pi, pi] over T (`wrap`'s
    arithmetic), into `turn_rate`."""
    for i in range(len(v)):
        step[i, 0] = T * v[i] * cos[i]
        step[i, 1] = T * v[i] * sin[i]
        moved[i, 0] = position[i, 0] + step[i, 0]
        moved[i, 1] = position[i, 1] + step[i, 1]
        change = new[i] - old[i]
        turn_rate[i] = (change - TWO_PI * np.rint(change / TWO_PI)) / T
