"""A differential-drive robot as a pymunk dynamic disc, driven in bulk."""

from __future__ import annotations

from typing import ClassVar

import numpy as np
import pymunk
from pymunk import batch

from sim2d.robots.limits import saturate, snap_heading, turn_rate_cap
from sim2d.types import Command, RobotSpec, RobotState, wrap

_F = batch.BodyFields
_MOTION = _F.ANGLE | _F.VELOCITY | _F.ANGULAR_VELOCITY  # what the drive law reads every step
_STATE = _MOTION | _F.POSITION  # what sensing reads every control period
_WRITE = _F.VELOCITY | _F.ANGULAR_VELOCITY
ABSENT = pymunk.ShapeFilter(categories=0, mask=0)  # a robot that has not joined yet collides with nothing


def _unit(heading32: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """cos and sin of float32 headings in [-pi, pi], returned as float64.

    numpy vectorises float32 trigonometry (5x faster than float64 here); a
    direction good to 1e-7 rad is far below anything the physics resolves
    (pymunk's collision slop here is 1 mm), and every other quantity of the
    drive law stays float64.
    """
    return np.cos(heading32).astype(np.float64), np.sin(heading32).astype(np.float64)


class _Reader:
    """Bulk reads of some body fields of the first n bodies, one contiguous row per scalar."""

    def __init__(self, space: pymunk.Space, fields: batch.BodyFields, n: int) -> None:
        layout = batch.get_body_layout(fields)
        self.space, self.fields, self.n = space, fields, n
        self.stride = layout.float_stride
        self.offset = {f: layout[f][0] for f in layout.fields}
        self.buffer = batch.Buffer()

    def records(self) -> np.ndarray:
        """Every body's record, (bodies, stride): a view of the buffer, valid until the next read."""
        self.buffer.clear()
        batch.get_space_bodies(self.space, self.fields, self.buffer)
        return np.frombuffer(self.buffer.float_buf(), dtype=np.float64).reshape(-1, self.stride)

    def columns(self) -> np.ndarray:
        """(stride, n) copy: row `offset[field]` (+1 for y) holds that field of every robot."""
        return self.records()[: self.n].T.copy()


class DiffDrive:
    """Differential-drive unicycle on a pymunk disc body.

    ## Model
    Every physics step the drive reads all robot bodies at once (pymunk's
    batch API) and sets their velocities:

    - the wanted (v, w): v from the command, w from a saturated heading
      feedback w = sign(e) min(w_cap, |e| / dt, sqrt(2 alpha |e|)) on the
      heading error e (time-optimal braking, so no overshoot), or the
      commanded turn rate; with `slow_while_turning`, v times max(0, cos e),
      so that a robot turning far does not drive off the wrong way meanwhile;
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
      approximation of the arc): no sideways slip in free motion. The unit
      vectors are computed in float32 (see `_unit`), the written one
      renormalised in float64.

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
        self._shapes = []
        for (x, y), angle in zip(poses[:, :2], heading, strict=True):
            body = pymunk.Body(spec.mass, moment)
            body.position = (float(x), float(y))
            body.angle = float(angle)
            shape = pymunk.Circle(body, spec.radius)
            shape.friction = 0.3
            shape.elasticity = 0.0
            space.add(body, shape)
            self._shapes.append(shape)
        self._state_reader = _Reader(space, _STATE, self.n)
        self._motion_reader = _Reader(space, _MOTION, self.n)
        records = self._state_reader.records()
        p = self._state_reader.offset[_F.POSITION]
        if len(records) < self.n or not np.allclose(records[: self.n, p:p + 2], poses[:, :2]):
            raise RuntimeError("diff_drive: robots must be the first bodies of the space")
        wlayout = batch.get_body_layout(_WRITE)
        self._wvel = wlayout[_F.VELOCITY][0]
        self._wang = wlayout[_F.ANGULAR_VELOCITY][0]
        # rows after the robots are static bodies: their zero velocities are written back as read
        self._write_array = np.zeros((len(records), wlayout.float_stride))
        self._write_buffer = batch.Buffer()
        self._write_buffer.set_float_buf(self._write_array.reshape(-1))
        self._w_cap = turn_rate_cap(spec)
        self._target_heading = heading.copy()
        self._target_speed = np.zeros(self.n)
        self._target_turn_rate: np.ndarray | None = None
        self._turn_cap = np.full(self.n, self._w_cap)

    def _motion(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Angle, x and y velocity, angular velocity of every robot.

        Strided views of the read buffer (no copy: 40 us a step at N = 1000),
        valid until the next read.
        """
        records = self._motion_reader.records()[: self.n]
        off = self._motion_reader.offset
        v = off[_F.VELOCITY]
        return (records[:, off[_F.ANGLE]], records[:, v], records[:, v + 1],
                records[:, off[_F.ANGULAR_VELOCITY]])

    def state(self) -> RobotState:
        """Positions, body headings, forward speeds and turn rates, read in bulk."""
        cols = self._state_reader.columns()
        off = self._state_reader.offset
        angle, p, v = cols[off[_F.ANGLE]], off[_F.POSITION], off[_F.VELOCITY]
        speed = cols[v] * np.cos(angle) + cols[v + 1] * np.sin(angle)
        return RobotState(cols[p:p + 2].T, angle, speed, cols[off[_F.ANGULAR_VELOCITY]])

    def lateral_speed(self) -> np.ndarray:
        """Body speed normal to the heading right now (m/s): slip, or a push."""
        angle, vx, vy, _ = self._motion()
        return vy * np.cos(angle) - vx * np.sin(angle)

    def set_present(self, present: np.ndarray) -> None:
        """Robots not yet present touch nothing: their discs collide again once they join.

        (Called by the engine at the start and at each join; an absent robot,
        never alive, is held at rest at its join pose.)
        """
        for shape, here in zip(self._shapes, present, strict=True):
            shape.filter = pymunk.ShapeFilter() if here else ABSENT

    def set_command(self, command: Command, alive: np.ndarray) -> None:
        """Hold `command` as the drive target until the next call."""
        alive = np.asarray(alive, dtype=bool)
        self._target_speed = np.where(alive, command.speed, 0.0)
        self._turn_cap = np.where(alive, self._w_cap, 0.0)  # the failed brake to rest
        if command.heading is not None:
            heading = command.heading
            if self.spec.heading_steps:
                heading = snap_heading(heading, self.spec.heading_steps)
            self._target_heading = heading
            self._target_turn_rate = None
        else:
            self._target_turn_rate = np.where(alive, command.turn_rate, 0.0)

    def step_physics(self, dt: float) -> None:
        """Set every robot's drive velocity for one physics step, then step the space."""
        spec = self.spec
        angle, vx, vy, omega = self._motion()
        if self._target_turn_rate is None:
            err = wrap(self._target_heading - angle)
            size = np.abs(err)
            mag = np.minimum(size * (1.0 / dt), np.sqrt(size * (2.0 * spec.angular_accel_max)))
            w_want = np.copysign(np.minimum(mag, self._turn_cap), err)
            v_want = (self._target_speed * np.maximum(np.cos(err), 0.0) if spec.slow_while_turning
                      else self._target_speed)
        else:
            w_want, v_want = self._target_turn_rate, self._target_speed
        heading32 = wrap(angle).astype(np.float32)
        cos, sin = _unit(heading32)
        v_now = vx * cos + vy * sin
        lateral = vy * cos - vx * sin
        # step toward the wanted (v, w) by at most the acceleration limits (both components by
        # the same fraction), then scale into the reachable set: from a reachable start this
        # converges to saturate(wanted), keeping the turning radius, and a body pushed outside
        # the set is brought back at once
        dv, dw = v_want - v_now, w_want - omega
        excess = np.maximum(np.abs(dv) * (1.0 / (spec.accel_max * dt)),
                            np.abs(dw) * (1.0 / (spec.angular_accel_max * dt)))
        np.maximum(excess, 1.0, out=excess)
        v, w = saturate(v_now + dv / excess, omega + dw / excess, spec)
        grip = spec.traction * dt
        lateral -= np.maximum(np.minimum(lateral, grip), -grip)
        cm, sm = _unit(heading32 + (0.5 * dt * w).astype(np.float32))
        norm = 1.0 / np.sqrt(cm * cm + sm * sm)  # |u| = 1 in float64: the speed cap holds exactly
        cm *= norm
        sm *= norm
        out = self._write_array[: self.n]
        out[:, self._wvel] = v * cm - lateral * sm
        out[:, self._wvel + 1] = v * sm + lateral * cm
        out[:, self._wang] = w
        batch.set_space_bodies(self.space, _WRITE, self._write_buffer)
        self.space.step(dt)

    def advance(self, command: Command, alive: np.ndarray, T: float, substeps: int,
                samples: int = 1) -> list[RobotState]:
        """Hold `command` for one control period: `substeps` physics steps of T / substeps.

        Returns the states after every substeps / samples physics steps inside
        the period (none for samples = 1); samples must divide substeps.
        """
        self.set_command(command, alive)
        dt = T / substeps
        every = substeps // samples
        inside = []
        for i in range(1, substeps + 1):
            self.step_physics(dt)
            if i % every == 0 and i < substeps:
                inside.append(self.state())
        return inside
