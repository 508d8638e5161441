"""A differential-drive robot as a pymunk dynamic disc, driven in bulk."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import ClassVar

import numpy as np
import pymunk
from pymunk import batch

from sim2d.robots.bulk import SpaceIO
from sim2d.robots.limits import saturate, snap_heading, turn_rate_cap
from sim2d.types import TWO_PI, Command, RobotSpec, RobotState, wrap

_F = batch.BodyFields
_READ = _F.ANGLE | _F.POSITION | _F.VELOCITY | _F.ANGULAR_VELOCITY  # read every physics step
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


def _wrap1(angle: float) -> float:
    """`wrap` of one angle, bit for bit (np.rint keeps the sign of a zero turn: a - (+-0))."""
    try:
        turns = round(angle / TWO_PI)
    except (ValueError, OverflowError):  # not finite: not a number, as wrap gives
        return angle - angle
    return angle - TWO_PI * turns if turns else angle + 0.0


def _records(space: pymunk.Space) -> int:
    """How many floats a read of every body of `space` holds (static bodies included)."""
    buffer = batch.Buffer()
    batch.get_space_bodies(space, _READ, buffer)
    return len(buffer.float_buf()) // 8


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

    With wheel factors (`set_wheel_gains`, the world's `[noise] wheel`) the
    wheels turn at those multiples of the speeds the drive sets, once the
    set's limits are applied (a noisy motor may exceed them by its factor).

    Failed robots brake to rest and stay in the space as obstacles.

    ## Worlds in lockstep
    `space` is one pymunk space, or a list of B spaces holding B independent
    worlds of n = len(poses) / B robots each (rows b n .. (b + 1) n of every
    array are world b's). The drive law runs once over all B x n robots; each
    space is read, written and stepped on its own, so a world moves exactly
    as it would alone, contacts included (every operation of the law is
    elementwise).

    ## Reference state
    Robots must be the only non-static bodies of each space and be added
    first; the batch records are then [robots | static bodies].
    """

    physical: ClassVar[bool] = True
    lockstep: ClassVar[bool] = True
    per_robot_up_to: ClassVar[int] = 16  # a batch of at most this many robots in all drives one at a time

    def __init__(self, spec: RobotSpec, poses: np.ndarray,
                 space: pymunk.Space | Sequence[pymunk.Space]) -> None:
        if space is None:
            raise ValueError("diff_drive needs a pymunk space")
        self.spaces = [space] if isinstance(space, pymunk.Space) else list(space)
        self.spec = spec
        worlds = len(self.spaces)
        if worlds == 0 or len(poses) % worlds:
            raise ValueError(f"diff_drive: {len(poses)} poses do not split into {worlds} worlds")
        self.n = n = len(poses) // worlds
        moment = pymunk.moment_for_circle(spec.mass, 0.0, spec.radius)
        heading = np.asarray(poses[:, 2], dtype=float)
        if spec.heading_steps:
            heading = snap_heading(heading, spec.heading_steps)
        self._shapes = []
        for b, space_b in enumerate(self.spaces):
            for (x, y), angle in zip(poses[b * n:(b + 1) * n, :2], heading[b * n:(b + 1) * n], strict=True):
                body = pymunk.Body(spec.mass, moment)
                body.position = (float(x), float(y))
                body.angle = float(angle)
                shape = pymunk.Circle(body, spec.radius)
                shape.friction = 0.3
                shape.elasticity = 0.0
                space_b.add(body, shape)
                self._shapes.append(shape)
        read, write = batch.get_body_layout(_READ), batch.get_body_layout(_WRITE)
        rows = {_records(space_b) // read.float_stride for space_b in self.spaces}
        if len(rows) != 1:
            raise ValueError("diff_drive: the worlds of a lockstep batch must hold the same bodies")
        rows = rows.pop()
        off = {f: read[f][0] for f in read.fields}
        # one (worlds, bodies, fields) array for all reads and one for all writes; each space's
        # batch buffer is bound to its own slab, so a read or a write copies nothing. A read
        # appends to its buffer and pymunk reallocates a buffer it fills to the last float, which
        # a slab inside a larger array must never be: each read slab has one spare record
        self._read = np.zeros((worlds, rows + 1, read.float_stride))
        self._write = np.zeros((worlds, rows, write.float_stride))
        self._io = [SpaceIO(space_b, _READ, slab_in, _WRITE, slab_out)
                    for space_b, slab_in, slab_out in zip(self.spaces, self._read, self._write, strict=True)]
        self._read_bodies()
        p = off[_F.POSITION]
        if not np.allclose(self._read[:, :n, p:p + 2].reshape(-1, 2), poses[:, :2]):
            raise RuntimeError("diff_drive: robots must be the first bodies of each space")
        # (worlds, n) strided views of each scalar the drive law reads and writes: the slabs are
        # filled in place, so the views stay current
        wvel = write[_F.VELOCITY][0]
        if (wvel, write[_F.ANGULAR_VELOCITY][0]) != (0, 2):
            raise RuntimeError("diff_drive: pymunk's batch layout is not (velocity, angular velocity)")
        robots_in, robots_out = self._read[:, :n], self._write[:, :n]
        self._angle = robots_in[..., off[_F.ANGLE]]
        self._x, self._y = robots_in[..., p], robots_in[..., p + 1]
        v = off[_F.VELOCITY]
        self._vx, self._vy = robots_in[..., v], robots_in[..., v + 1]
        self._omega = robots_in[..., off[_F.ANGULAR_VELOCITY]]
        self._fields = (off[_F.ANGLE], off[_F.ANGULAR_VELOCITY], v, v + 1)  # for _drive_each
        self._out_vx, self._out_vy = robots_out[..., wvel], robots_out[..., wvel + 1]
        self._out_w = robots_out[..., write[_F.ANGULAR_VELOCITY][0]]
        self._w_cap = turn_rate_cap(spec)
        self._target_heading = heading.reshape(worlds, n)
        self._target_speed = np.zeros((worlds, n))
        self._target_turn_rate: np.ndarray | None = None
        self._turn_cap = np.full((worlds, n), self._w_cap)
        self._gains: tuple[np.ndarray, np.ndarray] | None = None  # right, left wheel factors
        self._each: tuple | None = None  # the held command as lists, for _drive_each

    def _read_bodies(self) -> None:
        """Every body of every space into `_read` (one bulk read per space)."""
        for io in self._io:
            io.read()

    def state(self) -> RobotState:
        """Positions, body headings, forward speeds and turn rates, read in bulk (contiguous copies)."""
        self._read_bodies()
        angle = self._angle.flatten()
        speed = self._vx.flatten() * np.cos(angle) + self._vy.flatten() * np.sin(angle)
        position = np.column_stack([self._x.flatten(), self._y.flatten()])
        return RobotState(position, angle, speed, self._omega.flatten())

    def lateral_speed(self) -> np.ndarray:
        """Body speed normal to the heading right now (m/s), every robot: slip, or a push."""
        self._read_bodies()
        angle = self._angle
        lateral = self._vy * np.cos(angle) - self._vx * np.sin(angle)
        return lateral.reshape(-1)

    def set_present(self, present: np.ndarray) -> None:
        """Robots not yet present touch nothing: their discs collide again once they join.

        (Called by the engine at the start and at each join; an absent robot,
        never alive, is held at rest at its join pose.)
        """
        for shape, here in zip(self._shapes, present, strict=True):
            shape.filter = pymunk.ShapeFilter() if here else ABSENT

    def set_wheel_gains(self, gains: np.ndarray) -> None:
        """Factors (robots, 2) on each robot's right and left wheel speed until the next call: the
        drive's (v, w) become what the wheels turning that much faster or slower give."""
        shape = self._turn_cap.shape
        self._gains = (np.reshape(gains[:, 0], shape), np.reshape(gains[:, 1], shape))
        self._each = None

    def set_command(self, command: Command, alive: np.ndarray) -> None:
        """Hold `command` as the drive target until the next call."""
        shape = self._turn_cap.shape
        alive = np.asarray(alive, dtype=bool).reshape(shape)
        self._each = None
        self._target_speed = np.where(alive, np.reshape(command.speed, shape), 0.0)
        self._turn_cap = np.where(alive, self._w_cap, 0.0)  # the failed brake to rest
        if command.heading is not None:
            heading = np.reshape(command.heading, shape)
            if self.spec.heading_steps:
                heading = snap_heading(heading, self.spec.heading_steps)
            self._target_heading = heading
            self._target_turn_rate = None
        else:
            self._target_turn_rate = np.where(alive, np.reshape(command.turn_rate, shape), 0.0)

    def _reachable(self, v: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(v, w) scaled into the wheel-speed diamond and the caps, keeping the turning radius."""
        return saturate(v, w, self.spec)

    def _wanted(self, angle: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """The (v, w) the drive aims for: the commanded speed, and the heading feedback (or the
        commanded turn rate)."""
        spec = self.spec
        if self._target_turn_rate is not None:
            return self._target_speed, self._target_turn_rate
        err = wrap(self._target_heading - angle)
        size = np.abs(err)
        mag = np.minimum(size * (1.0 / dt), np.sqrt(size * (2.0 * spec.angular_accel_max)))
        w_want = np.copysign(np.minimum(mag, self._turn_cap), err)
        v_want = (self._target_speed * np.maximum(np.cos(err), 0.0) if spec.slow_while_turning
                  else self._target_speed)
        return v_want, w_want

    def _drive(self, dt: float) -> None:
        """Every robot's drive velocity for one physics step, into the write slab."""
        if self._turn_cap.size <= self.per_robot_up_to:
            self._drive_each(dt)
        else:
            self._drive_all(dt)

    def _drive_all(self, dt: float) -> None:
        """The drive law in numpy, once over all robots of all worlds."""
        spec = self.spec
        angle, omega, vx, vy = self._angle, self._omega, self._vx, self._vy
        v_want, w_want = self._wanted(angle, dt)
        heading32 = wrap(angle).astype(np.float32)
        cos, sin = _unit(heading32)
        v_now = vx * cos + vy * sin
        lateral = vy * cos - vx * sin
        # step toward the wanted (v, w) by at most the acceleration limits (both components by
        # the same fraction), then scale into the reachable set: from a reachable start this
        # converges to the reachable wanted pair, keeping the turning radius, and a body pushed
        # outside the set is brought back at once
        dv, dw = v_want - v_now, w_want - omega
        excess = np.maximum(np.abs(dv) * (1.0 / (spec.accel_max * dt)),
                            np.abs(dw) * (1.0 / (spec.angular_accel_max * dt)))
        np.maximum(excess, 1.0, out=excess)
        v, w = self._reachable(v_now + dv / excess, omega + dw / excess)
        if self._gains is not None:  # wheels at g_r (v + w b / 2) / r_w and g_l (v - w b / 2) / r_w
            right, left = self._gains
            mean, diff = 0.5 * (right + left), right - left
            v, w = v * mean + (0.25 * spec.wheel_base) * w * diff, v * diff / spec.wheel_base + w * mean
        grip = spec.traction * dt
        lateral -= np.maximum(np.minimum(lateral, grip), -grip)
        cm, sm = _unit(heading32 + (0.5 * dt * w).astype(np.float32))
        norm = 1.0 / np.sqrt(cm * cm + sm * sm)  # |u| = 1 in float64: the speed cap holds exactly
        cm *= norm
        sm *= norm
        np.subtract(v * cm, lateral * sm, out=self._out_vx)  # the static bodies' rows stay zero
        np.add(v * sm, lateral * cm, out=self._out_vy)
        self._out_w[...] = w

    def _drive_each(self, dt: float) -> None:
        """The drive law one robot at a time in Python floats: `_drive_all`, bit for bit, at half
        its cost for a few robots (a numpy call on a handful of numbers costs about what the
        arithmetic of one robot does in Python).

        Every step is the same IEEE operation in the same order as in `_drive_all` (+, -, *, /,
        sqrt, abs, min, max and copysign round alike in numpy and in Python); the float32 headings
        and every cosine and sine are still computed by numpy, on the whole team at once.
        """
        spec = self.spec
        if self._each is None:
            self._each = self._per_robot_targets()
        speed, turn_rate, heading, turn_cap, gains = self._each
        at_angle, at_omega, at_vx, at_vy = self._fields
        robots = self._read[:, :self.n].reshape(-1, self._read.shape[2]).tolist()
        wrapped = [_wrap1(row[at_angle]) for row in robots]
        heading32 = np.array(wrapped, dtype=np.float32)
        cos, sin = np.cos(heading32).tolist(), np.sin(heading32).tolist()
        if turn_rate is None:
            err = [_wrap1(target - row[at_angle]) for target, row in zip(heading, robots, strict=True)]
            if spec.slow_while_turning:
                slow = [c if c > 0.0 else 0.0 for c in np.cos(np.array(err)).tolist()]
        per_dt, brake = 1.0 / dt, 2.0 * spec.angular_accel_max
        to_v, to_w = 1.0 / (spec.accel_max * dt), 1.0 / (spec.angular_accel_max * dt)
        per_wheel_v, per_wheel_w = 1.0 / spec.wheel_v_max, 1.0 / spec.wheel_w_max
        per_v_max = None if spec.v_max is None else 1.0 / spec.v_max
        per_w_max = None if spec.w_max is None else 1.0 / spec.w_max
        quarter_base, grip = 0.25 * spec.wheel_base, spec.traction * dt
        driven = []  # (v, w, lateral) per robot
        for i, row in enumerate(robots):
            if turn_rate is None:  # _wanted's heading feedback
                e = err[i]
                size = abs(e)
                fast, braked = size * per_dt, math.sqrt(size * brake)
                mag = fast if fast < braked else braked
                cap = turn_cap[i]
                v_want, w_want = speed[i], math.copysign(mag if mag < cap else cap, e)
                if spec.slow_while_turning:
                    v_want *= slow[i]
            else:
                v_want, w_want = speed[i], turn_rate[i]
            c, s, omega, vx, vy = cos[i], sin[i], row[at_omega], row[at_vx], row[at_vy]
            v_now = vx * c + vy * s
            lateral = vy * c - vx * s
            dv, dw = v_want - v_now, w_want - omega
            ev, ew = abs(dv) * to_v, abs(dw) * to_w
            excess = ev if ev > ew else ew
            if excess < 1.0:
                excess = 1.0
            v, w = v_now + dv / excess, omega + dw / excess
            av, aw = abs(v), abs(w)  # saturate
            load = av * per_wheel_v + aw * per_wheel_w
            if per_v_max is not None and av * per_v_max > load:
                load = av * per_v_max
            if per_w_max is not None and aw * per_w_max > load:
                load = aw * per_w_max
            if load < 1.0:
                load = 1.0
            v, w = v / load, w / load
            if gains is not None:
                right, left = gains[0][i], gains[1][i]
                mean, diff = 0.5 * (right + left), right - left
                v, w = v * mean + quarter_base * w * diff, v * diff / spec.wheel_base + w * mean
            held = lateral if lateral < grip else grip
            lateral -= held if held > -grip else -grip
            driven.append((v, w, lateral))
        half = 0.5 * dt
        mid32 = heading32 + np.array([half * w for _, w, _ in driven], dtype=np.float32)
        out = []  # (vx, vy, w) per robot: the write layout's order
        for (v, w, lateral), cm, sm in zip(driven, np.cos(mid32).tolist(), np.sin(mid32).tolist(),
                                           strict=True):
            norm = 1.0 / math.sqrt(cm * cm + sm * sm)
            cm *= norm
            sm *= norm
            out.append((v * cm - lateral * sm, v * sm + lateral * cm, w))
        n = self.n
        for b in range(len(self._io)):
            self._write[b, :n] = out[b * n:(b + 1) * n]

    def _per_robot_targets(self) -> tuple:
        """The held command as lists for `_drive_each`: speeds, turn rates (or None), headings,
        turn caps, and the wheel factors (or None)."""
        turn_rate = None if self._target_turn_rate is None else self._target_turn_rate.ravel().tolist()
        gains = None if self._gains is None else (self._gains[0].ravel().tolist(),
                                                  self._gains[1].ravel().tolist())
        return (self._target_speed.ravel().tolist(), turn_rate, self._target_heading.ravel().tolist(),
                self._turn_cap.ravel().tolist(), gains)

    def step_physics(self, dt: float) -> None:
        """Set every robot's drive velocity for one physics step, then step every space."""
        self._read_bodies()
        self._drive(dt)
        for io in self._io:
            io.write_and_step(dt)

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
