"""A differential-drive robot as a pymunk dynamic disc, driven in bulk."""

from __future__ import annotations

from typing import ClassVar

import numpy as np
import pymunk
from pymunk import batch

from robots.limits import saturate, snap_heading, turn_rate_cap, wrap
from sim2d.types import Command, RobotSpec, RobotState

_READ = (
    batch.BodyFields.ANGLE
    | batch.BodyFields.POSITION
    | batch.BodyFields.VELOCITY
    | batch.BodyFields.ANGULAR_VELOCITY
)
_WRITE = batch.BodyFields.VELOCITY | batch.BodyFields.ANGULAR_VELOCITY


class DiffDrive:
    """Differential-drive unicycle on a pymunk disc body.

    ## Model
    Every physics step the drive reads all robot bodies at once (pymunk's
    batch API) and sets their velocities:

    - the wanted (v, w): v from the command, w from a saturated heading
      feedback w = sign(e) min(w_cap, |e| / dt, sqrt(2 alpha |e|)) on the
      heading error e (time-optimal braking, so no overshoot), or the
      commanded turn rate;
    - approached from the body's measured (v, w) by at most `accel_max * dt`
      and `angular_accel_max * dt` (along the straight segment between the
      two points): a bounded motor force, so contacts push the robot like a
      real body;
    - scaled into the reachable set (wheel-speed diamond and caps), keeping
      the turning radius: the drive never commands outside it;
    - lateral velocity (a push, or the discretisation's end-of-step residue)
      decays by at most `traction * dt`: the wheels' grip, which ideal rolling
      makes exact in free motion;
    - the forward velocity is set along the mid-step heading theta + w dt / 2,
      so each step's displacement lies along that heading (a second-order
      approximation of the arc): no sideways slip in free motion.

    Failed robots brake to rest and stay in the space as obstacles.

    ## Reference state
    Robots must be the only non-static bodies of the space and be added
    first; the batch records are then [robots | static bodies].
    """

    physical: ClassVar[bool] = True

    def __init__(self, spec: RobotSpec, poses: np.ndarray, space: pymunk.Space) -> None:
        if space is None:
            raise ValueError("diff_drive needs a pymunk space")
        self.spec = spec
        self.space = space
        self.n = len(poses)
        moment = pymunk.moment_for_circle(spec.mass, 0.0, spec.radius)
        heading = np.asarray(poses[:, 2], dtype=float)
        if spec.heading_steps:
            heading = snap_heading(heading, spec.heading_steps)
        for (x, y), angle in zip(poses[:, :2], heading, strict=True):
            body = pymunk.Body(spec.mass, moment)
            body.position = (float(x), float(y))
            body.angle = float(angle)
            shape = pymunk.Circle(body, spec.radius)
            shape.friction = 0.3
            shape.elasticity = 0.0
            space.add(body, shape)
        layout = batch.get_body_layout(_READ)
        self._stride = layout.float_stride
        self._angle_col = layout[batch.BodyFields.ANGLE][0]
        self._pos_col = layout[batch.BodyFields.POSITION][0]
        self._vel_col = layout[batch.BodyFields.VELOCITY][0]
        self._omega_col = layout[batch.BodyFields.ANGULAR_VELOCITY][0]
        self._read_buffer = batch.Buffer()
        rows = self._read()
        if len(rows) < self.n or not np.allclose(
            rows[: self.n, self._pos_col:self._pos_col + 2], poses[:, :2]
        ):
            raise RuntimeError("diff_drive: robots must be the first bodies of the space")
        wlayout = batch.get_body_layout(_WRITE)
        self._wvel = wlayout[batch.BodyFields.VELOCITY][0]
        self._wang = wlayout[batch.BodyFields.ANGULAR_VELOCITY][0]
        # rows after the robots are static bodies: their zero velocities are written back as read
        self._write_array = np.zeros((len(rows), wlayout.float_stride))
        self._write_buffer = batch.Buffer()
        self._write_buffer.set_float_buf(self._write_array.reshape(-1))
        self._w_cap = turn_rate_cap(spec)
        self._target_heading = heading.copy()
        self._target_speed = np.zeros(self.n)
        self._target_turn_rate: np.ndarray | None = None
        self._alive = np.ones(self.n, dtype=bool)

    def _read(self) -> np.ndarray:
        """All body records as a (bodies, fields) view of the read buffer (valid until the next read)."""
        self._read_buffer.clear()
        batch.get_space_bodies(self.space, _READ, self._read_buffer)
        return np.frombuffer(self._read_buffer.float_buf(), dtype=np.float64).reshape(
            -1, self._stride
        )

    def _robot_columns(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Contiguous copies of angle, x-y position, x and y velocity, angular velocity of the robots."""
        cols = self._read()[: self.n].T.copy()
        p, v = self._pos_col, self._vel_col
        return cols[self._angle_col], cols[p:p + 2].T, cols[v], cols[v + 1], cols[self._omega_col]

    def state(self) -> RobotState:
        """Positions, body headings, forward speeds and turn rates, read in bulk."""
        angle, pos, vx, vy, omega = self._robot_columns()
        speed = vx * np.cos(angle) + vy * np.sin(angle)
        return RobotState(pos, angle, speed, omega)  # already copies of the read buffer

    def lateral_speed(self) -> np.ndarray:
        """Body speed normal to the heading right now (m/s): slip, or a push."""
        angle, _, vx, vy, _ = self._robot_columns()
        return vy * np.cos(angle) - vx * np.sin(angle)

    def set_command(self, command: Command, alive: np.ndarray) -> None:
        """Hold `command` as the drive target until the next call."""
        self._alive = np.asarray(alive, dtype=bool)
        self._target_speed = np.where(self._alive, command.speed, 0.0)
        if command.heading is not None:
            heading = command.heading
            if self.spec.heading_steps:
                heading = snap_heading(heading, self.spec.heading_steps)
            self._target_heading = heading
            self._target_turn_rate = None
        else:
            self._target_turn_rate = np.where(self._alive, command.turn_rate, 0.0)

    def step_physics(self, dt: float) -> None:
        """Set every robot's drive velocity for one physics step, then step the space."""
        spec = self.spec
        angle, _, vx, vy, omega = self._robot_columns()
        cos, sin = np.cos(angle), np.sin(angle)
        v_now = vx * cos + vy * sin
        lateral = vy * cos - vx * sin
        if self._target_turn_rate is None:
            err = wrap(self._target_heading - angle)
            size = np.abs(err)
            mag = np.minimum(size / dt, np.sqrt(2.0 * spec.angular_accel_max * size))
            w_want = np.copysign(np.minimum(mag, self._w_cap), err)
            w_want[~self._alive] = 0.0
        else:
            w_want = self._target_turn_rate
        # step toward the wanted (v, w) by at most the acceleration limits, then scale into the
        # reachable set: from a reachable start this converges to saturate(wanted), keeping
        # the turning radius, and a body pushed outside the set is brought back at once
        dv, dw = self._target_speed - v_now, w_want - omega
        tiny = 1e-300  # no division by zero when a robot is already at its target
        frac = np.minimum(spec.accel_max * dt / np.maximum(np.abs(dv), tiny),
                          spec.angular_accel_max * dt / np.maximum(np.abs(dw), tiny))
        np.minimum(frac, 1.0, out=frac)
        v, w = saturate(v_now + frac * dv, omega + frac * dw, spec)
        grip = spec.traction * dt
        lateral -= np.maximum(np.minimum(lateral, grip), -grip)
        mid = angle + 0.5 * dt * w
        cm, sm = np.cos(mid), np.sin(mid)
        out = self._write_array[: self.n]
        out[:, self._wvel] = v * cm - lateral * sm
        out[:, self._wvel + 1] = v * sm + lateral * cm
        out[:, self._wang] = w
        batch.set_space_bodies(self.space, _WRITE, self._write_buffer)
        self.space.step(dt)

    def advance(self, command: Command, alive: np.ndarray, T: float, substeps: int) -> None:
        """Hold `command` for one control period: `substeps` physics steps of T / substeps."""
        self.set_command(command, alive)
        dt = T / substeps
        for _ in range(substeps):
            self.step_physics(dt)
