"""Front-wheel-steered robots: a turn rate bounded by the speed over the least turning radius."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from pydantic import Field

from sim2d.params import Length, Parameters
from sim2d.robots.diff_drive import DiffDrive, RollingParams
from sim2d.robots.ideal_unicycle import IdealUnicycle
from sim2d.robots.limits import snap_heading
from sim2d.robots.registry import MODELS
from sim2d.types import Command, RobotSpec, RobotState, wrap

RADIUS = Field(0.5, description="R_min, m: the least turning radius (turn rate at most |v| / R_min)")


class SteeringParams(Parameters):
    """The `[robots.ideal_bicycle]` keys: the least turning radius."""

    min_turn_radius: Length = RADIUS


class BicycleParams(RollingParams):
    """The `[robots.bicycle]` keys: the least turning radius, and the drive's own."""

    min_turn_radius: Length = RADIUS


def turn_limit(v: np.ndarray, min_turn_radius: float, spec: RobotSpec) -> np.ndarray:
    """The largest turn rate at forward speed v: |v| / R_min, and at most `w_max` (rad/s)."""
    limit = np.abs(v) / min_turn_radius
    return limit if spec.w_max is None else np.minimum(limit, spec.w_max)


@MODELS.register("bicycle")
class Bicycle(DiffDrive):
    """A bicycle (front-wheel steering) on a pymunk disc body.

    ## Model
    The survey's third kinematics ("Implementation Robots"): x' = v cos
    theta, y' = v sin theta, theta' = w with |w| <= |v| / R_min
    (`[robots.bicycle] min_turn_radius`; a steering angle limit delta_max on a
    wheel base L gives R_min = L / tan delta_max) and |v| at most `v_max`
    (or the wheels' top speed). It cannot turn on the spot: a robot that
    must turn round drives an arc of radius R_min or more. Everything else
    is `diff_drive`'s: acceleration limits, the grip against sideways slip,
    contacts, failures, worlds in lockstep. (`slow_while_turning` would hold
    a bicycle that faces away from its goal still: leave it off.) In the
    drive law (`sim2d.robots.drive_law`) v is clipped to its cap and then w
    to the turn limit at that v, in place of the wheel-speed diamond.
    """

    steered = True
    Params: ClassVar[type[Parameters]] = BicycleParams

    @property
    def min_turn_radius(self) -> float:
        """R_min, m (`[robots.bicycle] min_turn_radius`)."""
        return self.settings.min_turn_radius


@MODELS.register("ideal_bicycle")
class IdealBicycle(IdealUnicycle):
    """The ideal bicycle: the ideal unicycle's discrete steps with the heading's turn bounded.

    ## Model
    Per period the heading turns toward the command by at most T |v| / R_min
    (and T `w_max`), turn-rate commands are capped at |v| / R_min, and the
    robot moves T v along the mid-period heading; |v| is capped at `v_max`,
    as the ideal unicycle's. No contacts. R_min is `[robots.ideal_bicycle]
    min_turn_radius`.
    """

    Params: ClassVar[type[Parameters]] = SteeringParams

    def __init__(self, spec: RobotSpec, poses: np.ndarray, space: object = None, **params: Any) -> None:
        super().__init__(spec, poses, space, **params)
        self.min_turn_radius = self.settings.min_turn_radius

    def advance(self, command: Command, alive: np.ndarray, T: float, substeps: int,
                samples: int = 1) -> list[RobotState]:
        """One control period: the heading turned toward the command within the limit, then T v."""
        spec = self.spec
        v = np.where(alive, command.speed, 0.0)
        if spec.v_max is not None:
            v = np.clip(v, -spec.v_max, spec.v_max)
        limit = T * turn_limit(v, self.min_turn_radius, spec)
        old = self._heading
        if command.heading is not None:
            turn = np.clip(wrap(np.where(alive, command.heading, old) - old), -limit, limit)
        else:
            turn = np.clip(T * np.where(alive, command.turn_rate, 0.0), -limit, limit)
        new = old + turn
        if spec.heading_steps:
            new = snap_heading(new, spec.heading_steps)
            turn = wrap(new - old)
        travel = old + 0.5 * turn
        step = (T * v)[:, None] * np.column_stack((np.cos(travel), np.sin(travel)))
        inside = [RobotState(self._position + (j / samples) * step, old + (j / samples) * turn, v, turn / T)
                  for j in range(1, samples)]
        self._position = self._position + step
        self._turn_rate = turn / T
        self._heading = new
        self._speed = v
        return inside
