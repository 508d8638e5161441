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
    - scaled into the reachable set (wheel-speed diamond and caps) keeping the
      turning radius;
    - approached from the body's measured (v, w) by at most `accel_max * dt`
      and `angular_accel_max * dt` (moving along the straight segment between
      the two points, so a reachable start stays reachable): a bounded motor
      force, so contacts push the robot like a real body;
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
        self._col = {f: layout[f][0] for f in (
            batch.BodyFields.ANGLE, batch.BodyFields.POSITION,
            batch.BodyFields.VELOCITY, batch.BodyFields.ANGULAR_VELOCITY,
        )}
        self._read_buffer = batch.Buffer()
        rows = self._read()
        if len(rows) < self.n or not np.allclose(
            rows[: self.n, self._col[batch.BodyFields.POSITION]:][:, :2], poses[:, :2]
        ):
            raise RuntimeError("diff_drive: robots must be the first bodies of the space")
        wlayout = batch.get_body_layout(_WRITE)
        self._wvel = wlayout[batch.BodyFields.VELOCITY][0]
        self._wang = wlayout[batch.BodyFields.ANGULAR_VELOCITY][0]
        self._write_array = np.zeros((len(rows), wlayout.float_stride))
        self._write_buffer = batch.Buffer()
        self._write_buffer.set_float_buf(self._write_array.reshape(-1))
        self._w_cap = turn_rate_cap(spec)
        self._target_heading = heading.copy()
        self._target_speed = np.zeros(self.n)
        self._target_turn_rate: np.ndarray | None = None
        self._alive = np.ones(self.n, dtype=bool)

    def _read(self) -> np.ndarray:
        self._read_buffer.clear()
        batch.get_space_bodies(self.space, _READ, self._read_buffer)
        return np.frombuffer(self._read_buffer.float_buf(), dtype=np.float64).reshape(
            -1, self._stride
        )

    def _robot_rows(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        rows = self._read()
        c = self._col
        angle = rows[: self.n, c[batch.BodyFields.ANGLE]].copy()
        pos = rows[: self.n, c[batch.BodyFields.POSITION]:c[batch.BodyFields.POSITION] + 2].copy()
        vel = rows[: self.n, c[batch.BodyFields.VELOCITY]:c[batch.BodyFields.VELOCITY] + 2].copy()
        omega = rows[: self.n, c[batch.BodyFields.ANGULAR_VELOCITY]].copy()
        return rows, angle, pos, vel, omega

    def state(self) -> RobotState:
        """Positions, body headings, forward speeds and turn rates, read in bulk."""
        _, angle, pos, vel, omega = self._robot_rows()
        speed = vel[:, 0] * np.cos(angle) + vel[:, 1] * np.sin(angle)
        return RobotState(pos, angle, speed, omega)

    def lateral_speed(self) -> np.ndarray:
        """Body speed normal to the heading right now (m/s): slip, or a push."""
        _, angle, _, vel, _ = self._robot_rows()
        return -vel[:, 0] * np.sin(angle) + vel[:, 1] * np.cos(angle)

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
        rows, angle, _, vel, omega = self._robot_rows()
        cos, sin = np.cos(angle), np.sin(angle)
        v_now = vel[:, 0] * cos + vel[:, 1] * sin
        lateral = -vel[:, 0] * sin + vel[:, 1] * cos
        if self._target_turn_rate is None:
            err = wrap(self._target_heading - angle)
            mag = np.minimum(np.abs(err) / dt, np.sqrt(2.0 * spec.angular_accel_max * np.abs(err)))
            w_want = np.sign(err) * np.minimum(mag, self._w_cap)
            w_want = np.where(self._alive, w_want, 0.0)
        else:
            w_want = self._target_turn_rate
        v_want, w_want = saturate(self._target_speed, w_want, spec)
        dv, dw = v_want - v_now, w_want - omega
        with np.errstate(divide="ignore", over="ignore"):
            frac = np.minimum(
                1.0,
                np.minimum(spec.accel_max * dt / np.abs(dv), spec.angular_accel_max * dt / np.abs(dw)),
            )
        v, w = saturate(v_now + frac * dv, omega + frac * dw, spec)
        lateral = lateral - np.clip(lateral, -spec.traction * dt, spec.traction * dt)
        mid = angle + 0.5 * w * dt
        cm, sm = np.cos(mid), np.sin(mid)
        out = self._write_array
        vc = self._col[batch.BodyFields.VELOCITY]
        out[:, self._wvel:self._wvel + 2] = rows[:, vc:vc + 2]
        out[:, self._wang] = rows[:, self._col[batch.BodyFields.ANGULAR_VELOCITY]]
        out[: self.n, self._wvel] = v * cm - lateral * sm
        out[: self.n, self._wvel + 1] = v * sm + lateral * cm
        out[: self.n, self._wang] = w
        batch.set_space_bodies(self.space, _WRITE, self._write_buffer)
        self.space.step(dt)

    def advance(self, command: Command, alive: np.ndarray, T: float, substeps: int) -> None:
        """Hold `command` for one control period: `substeps` physics steps of T / substeps."""
        self.set_command(command, alive)
        dt = T / substeps
        for _ in range(substeps):
            self.step_physics(dt)
