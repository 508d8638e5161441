"""An omnidirectional (holonomic) robot: it moves in any direction at once, its body turning apart."""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from sim2d.params import Parameters
from sim2d.robots import drive_law
from sim2d.robots.diff_drive import DiffDrive, DriveParams
from sim2d.robots.limits import speed_cap
from sim2d.robots.registry import MODELS


@MODELS.register("holonomic")
class Holonomic(DiffDrive):
    """An omnidirectional robot (three omni wheels, say) on a pymunk disc body.

    ## Model
    The survey's holonomic kinematics ("Implementation Robots"): every
    degree of freedom is driven, so the commanded velocity v u(heading) is
    the one the robot aims for at once, in any direction, with no turn
    first. Every physics step the body's velocity steps toward it by at most
    `accel_max * dt` (as a vector) and is capped at `v_max` (or the wheels'
    top speed); the body's angle follows the commanded heading with
    `diff_drive`'s heading feedback and limits, apart from the motion (a
    turn-rate command turns the body and the direction of travel with it).
    There is no sideways slip to resist: sideways is a direction it drives.
    Contacts, failures and worlds in lockstep are `diff_drive`'s; wheel
    noise (`[noise] wheel`) is not modelled for it.

    Its ideal counterpart is `ideal_unicycle`, which takes the commanded
    heading at once and moves T v along it: an omnidirectional robot's
    discrete-time kinematics exactly.
    """

    Params: ClassVar[type[Parameters]] = DriveParams  # no `integration`: it moves along the command

    def drive(self, dt: float) -> None:
        """Every robot's velocity toward v u(heading) within the acceleration and speed limits."""
        spec = self.spec
        angle, omega, vx, vy = self._angle, self._omega, self._vx, self._vy
        by_heading = bool(self._modes[drive_law.BY_HEADING])
        v_want, w_want = drive_law.wanted(spec, self._targets, by_heading, angle, dt,
                                          self.settings.slow_while_turning)
        direction = self._targets[drive_law.HEADING] if by_heading else angle
        dvx, dvy = v_want * np.cos(direction) - vx, v_want * np.sin(direction) - vy
        excess = np.maximum(np.hypot(dvx, dvy) * (1.0 / (spec.accel_max * dt)), 1.0)
        ux, uy = vx + dvx / excess, vy + dvy / excess
        over = np.maximum(np.hypot(ux, uy) * (1.0 / speed_cap(spec)), 1.0)
        dw = w_want - omega
        w = omega + dw / np.maximum(np.abs(dw) * (1.0 / (spec.angular_accel_max * dt)), 1.0)
        out = self._write[:, :self.n]
        at_v, at_w = self._modes[drive_law.AT_WRITE_V], self._modes[drive_law.AT_WRITE_W]
        np.divide(ux, over, out=out[..., at_v])
        np.divide(uy, over, out=out[..., at_v + 1])
        out[..., at_w] = w
