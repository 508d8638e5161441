"""A differential-drive robot as a pymunk dynamic disc, driven in bulk."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar, Literal

import numpy as np
import pymunk
from numba import njit
from pydantic import Field
from pymunk import batch

from sim2d.chipmunk import SpaceIO
from sim2d.params import Bool, Parameters
from sim2d.robots import drive_law
from sim2d.robots.limits import snap_heading, speed_cap, turn_rate_cap
from sim2d.robots.registry import MODELS
from sim2d.types import Command, RobotSpec, RobotState

_F = batch.BodyFields
_READ = _F.ANGLE | _F.POSITION | _F.VELOCITY | _F.ANGULAR_VELOCITY  # read for a state
_WRITE = _F.VELOCITY | _F.ANGULAR_VELOCITY
STEP_FIELDS = _F.ANGLE | _F.VELOCITY | _F.ANGULAR_VELOCITY  # what the drive law reads: not the positions
ABSENT = pymunk.ShapeFilter(categories=0, mask=0)  # a robot that has not joined yet collides with nothing


def _records(space: pymunk.Space) -> int:
    """How many floats a read of every body of `space` holds (static bodies included)."""
    buffer = batch.Buffer()
    batch.get_space_bodies(space, _READ, buffer)
    return len(buffer.float_buf()) // 8


def space_slabs(spaces: list[pymunk.Space]) -> tuple[np.ndarray, np.ndarray, SpaceIO]:
    """One (worlds, bodies, fields) array for all reads of every space's bodies and one for all writes,
    and the spaces' `SpaceIO`, each space bound to its own slab of them, so a read or a write copies
    nothing."""
    read, write = batch.get_body_layout(_READ), batch.get_body_layout(_WRITE)
    rows = {_records(space) // read.float_stride for space in spaces}
    if len(rows) != 1:
        raise ValueError("diff_drive: the worlds of a lockstep batch must hold the same bodies")
    rows = rows.pop()
    slab_in = np.zeros((len(spaces), rows, read.float_stride))
    slab_out = np.zeros((len(spaces), rows, write.float_stride))
    return slab_in, slab_out, SpaceIO(spaces, _READ, list(slab_in), _WRITE, list(slab_out))


class DriveParams(Parameters):
    """The `[robots.holonomic]` keys: the drive's own parameters."""

    slow_while_turning: Bool = Field(False, description="forward speed times max(0, cos e) on the heading "
                                     "error e, so that a robot turning far does not drive off the wrong way")


class RollingParams(DriveParams):
    """The `[robots.diff_drive]` keys (and the base of `[robots.bicycle]`'s): a wheeled drive's own."""

    integration: Literal["midpoint", "euler"] = Field(
        "midpoint", description="each physics step moves along the mid-step heading (second order), or "
        "along the heading at its start: forward Euler, the Robotarium simulator's integration")


@njit(cache=True)
def _state_rows(robots: np.ndarray, at: np.ndarray, cos: np.ndarray, sin: np.ndarray, position: np.ndarray,
                speed: np.ndarray, turn_rate: np.ndarray) -> None:
    """Each robot's position, forward speed vx cos + vy sin and turn rate, robot after robot, from
    its read record ((worlds, n, record) `robots`; `at` holds where x, vx and the angular velocity
    are; `cos` and `sin` of its heading, numpy's)."""
    worlds, n, _ = robots.shape
    x, vx, omega = at[0], at[1], at[2]
    for b in range(worlds):
        for i in range(n):
            k = b * n + i
            position[k, 0], position[k, 1] = robots[b, i, x], robots[b, i, x + 1]
            speed[k] = robots[b, i, vx] * cos[k] + robots[b, i, vx + 1] * sin[k]
            turn_rate[k] = robots[b, i, omega]


@MODELS.register("diff_drive")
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
      approximation of the arc): no sideways slip in free motion (with
      `integration = "euler"`, along theta itself, in float64: forward
      Euler, as the Robotarium's simulator steps, `sim2d.robotarium`). The unit
      vectors are computed in float32 (numpy vectorises float32
      trigonometry, 5x faster than float64 here, and a direction good to
      1e-7 rad is far below anything the physics resolves: pymunk's
      collision slop here is 1 mm), the written one renormalised in
      float64; every other quantity of the law stays float64.

    The law is compiled (`sim2d.robots.drive_law`) and runs over every
    robot of every world in one call.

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
    first; the batch records are then [robots | static bodies]. In a mixed
    team (`sim2d.sim.teams`) every team's robots are, team after team, and
    each team's drive works on its own rows of the shared records.
    """

    physical: ClassVar[bool] = True
    lockstep: ClassVar[bool] = True
    steered: ClassVar[bool] = False  # the reachable set: the wheel-speed diamond (a bicycle's: steered)
    Params: ClassVar[type[Parameters]] = RollingParams

    def __init__(self, spec: RobotSpec, poses: np.ndarray,
                 space: pymunk.Space | Sequence[pymunk.Space], **params: Any) -> None:
        self.add_bodies(spec, poses, space, **params)
        self.bind(*space_slabs(self.spaces), first=0)

    def add_bodies(self, spec: RobotSpec, poses: np.ndarray,
                   space: pymunk.Space | Sequence[pymunk.Space], **params: Any) -> None:
        """The first half of building: the robots' bodies, added to each space (a mixed team's models
        each add theirs to the spaces they share, `sim2d.sim.teams`, then `bind`)."""
        self.settings = self.Params.model_validate(params)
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
        self._poses = np.column_stack([poses[:, :2], heading])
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

    def bind(self, slab_in: np.ndarray, slab_out: np.ndarray, io: SpaceIO | None, first: int) -> None:
        """The second half: the drive's arrays as views of the (worlds, bodies, fields) read and write
        slabs of every space's bodies (`space_slabs`), its robots being bodies first .. first + n of
        each space; `io` reads and steps the spaces (None for a model whose spaces a mixed team's
        `Teams` reads and steps)."""
        spec, n, worlds = self.spec, self.n, len(self.spaces)
        read, write = batch.get_body_layout(_READ), batch.get_body_layout(_WRITE)
        off = {f: read[f][0] for f in read.fields}
        self._io = io
        self._stepped = None if io is None else io.reading(STEP_FIELDS)
        self._read = slab_in[:, first:]  # the kernels index a robot's row from 0
        self._write = slab_out[:, first:]
        self._read_bodies()
        p = off[_F.POSITION]
        if not np.allclose(self._read[:, :n, p:p + 2].reshape(-1, 2), self._poses[:, :2]):
            raise RuntimeError("diff_drive: robots must be the first bodies of each space")
        # (worlds, n) strided views of each scalar a read fills (for `lateral_speed` and the drives
        # written in numpy; `state` reads the records by their offsets): the slabs are filled in
        # place, so the views stay current
        wvel = write[_F.VELOCITY][0]
        if (wvel, write[_F.ANGULAR_VELOCITY][0]) != (0, 2):
            raise RuntimeError("diff_drive: pymunk's batch layout is not (velocity, angular velocity)")
        robots_in = self._read[:, :n]
        self._angle = robots_in[..., off[_F.ANGLE]]
        self._robots_in = robots_in
        self._state_at = np.array([p, off[_F.VELOCITY], off[_F.ANGULAR_VELOCITY]])
        v = off[_F.VELOCITY]
        self._vx, self._vy = robots_in[..., v], robots_in[..., v + 1]
        self._omega = robots_in[..., off[_F.ANGULAR_VELOCITY]]
        # the kernels' inputs (sim2d.robots.drive_law): the held command, the spec, the switches
        # and field offsets, and the law's float32 and float64 rows
        law = drive_law
        self._w_cap = turn_rate_cap(spec)
        self._targets = np.zeros((6, worlds, n))
        self._targets[law.HEADING] = self._poses[:, 2].reshape(worlds, n)
        self._targets[law.TURN_CAP] = self._w_cap
        self._params = np.zeros(11)
        self._params[[law.ACCEL_MAX, law.ANGULAR_ACCEL_MAX, law.WHEEL_V_MAX, law.WHEEL_W_MAX,
                      law.WHEEL_BASE, law.TRACTION, law.SPEED_CAP, law.MIN_TURN_RADIUS]] = [
            spec.accel_max, spec.angular_accel_max, spec.wheel_v_max, spec.wheel_w_max, spec.wheel_base,
            spec.traction, speed_cap(spec), self.min_turn_radius]
        self._params[law.V_MAX] = np.inf if spec.v_max is None else spec.v_max
        self._params[law.W_MAX] = np.inf if spec.w_max is None else spec.w_max
        euler = isinstance(self.settings, RollingParams) and self.settings.integration == "euler"
        self._modes = np.zeros(13, dtype=np.int64)
        self._modes[[law.BY_HEADING, law.SLOW_WHILE_TURNING, law.STEERED, law.HAS_V_MAX, law.HAS_W_MAX,
                     law.MIDPOINT, law.AT_ANGLE, law.AT_OMEGA, law.AT_VX, law.AT_VY, law.AT_WRITE_V,
                     law.AT_WRITE_W]] = [
            True, self.settings.slow_while_turning, self.steered, spec.v_max is not None,
            spec.w_max is not None, not euler,
            off[_F.ANGLE], off[_F.ANGULAR_VELOCITY], v, v + 1, wvel, write[_F.ANGULAR_VELOCITY][0]]
        self._trig = np.zeros((4, worlds, n), dtype=np.float64 if euler else np.float32)
        self._work = np.zeros((5, worlds, n))
        self._driven = self._work[:law.ERR]  # (v, w, lateral) of the last physics step
        self._rows = (*self._trig, self._work[law.ERR], self._work[law.COS_ERR])  # views, made once
        self._law = (self._read, self._modes, self._targets, self._params, self._trig, self._work,
                     self._write)  # the kernels' arguments, in `drive`'s order

    @property
    def min_turn_radius(self) -> float:
        """The least turning radius the drive law bounds a steered robot's turn rate by (m); none for a
        robot that turns on the spot."""
        return np.inf

    def _read_bodies(self) -> None:
        """Every body of every space into `_read` (one bulk read of each space, in one call)."""
        if self._io is not None:
            self._io.read()

    def state(self) -> RobotState:
        """Positions, body headings, forward speeds and turn rates, read in bulk (contiguous copies)."""
        self._read_bodies()
        angle = self._angle.flatten()
        position, speed, turn_rate = np.empty((len(angle), 2)), np.empty(len(angle)), np.empty(len(angle))
        _state_rows(self._robots_in, self._state_at, np.cos(angle), np.sin(angle), position, speed, turn_rate)
        return RobotState(position, angle, speed, turn_rate)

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

    def place(self, robots: np.ndarray, poses: np.ndarray) -> None:
        """Put `robots` (indices into the stacked team) down at `poses` [x, y, theta], at rest (the
        heading on its stepper level): their bodies teleported in their spaces."""
        heading = np.asarray(poses[:, 2], dtype=float)
        if self.spec.heading_steps:
            heading = snap_heading(heading, self.spec.heading_steps)
        for i, (x, y), angle in zip(robots, poses[:, :2], heading, strict=True):
            body = self._shapes[i].body
            body.position = (float(x), float(y))
            body.angle = float(angle)
            body.velocity = (0.0, 0.0)
            body.angular_velocity = 0.0
            self.spaces[i // self.n].reindex_shapes_for_body(body)

    def set_wheel_gains(self, gains: np.ndarray) -> None:
        """Factors (robots, 2) on each robot's right and left wheel speed until the next call: the
        drive's (v, w) become what the wheels turning that much faster or slower give."""
        shape = self._driven.shape[1:]
        self._targets[drive_law.GAIN_RIGHT] = np.reshape(gains[:, 0], shape)
        self._targets[drive_law.GAIN_LEFT] = np.reshape(gains[:, 1], shape)
        self._modes[drive_law.WITH_GAINS] = True

    def set_command(self, command: Command, alive: np.ndarray) -> None:
        """Hold `command` as the drive target until the next call."""
        shape = self._driven.shape[1:]
        by_heading = command.heading is not None
        steer = command.heading if by_heading else command.turn_rate
        if by_heading and self.spec.heading_steps:
            steer = snap_heading(np.reshape(steer, shape), self.spec.heading_steps)
        self._modes[drive_law.BY_HEADING] = by_heading
        drive_law.hold(np.asarray(alive, dtype=bool).reshape(shape),
                       np.asarray(command.speed, dtype=np.float64).reshape(shape),
                       np.asarray(steer, dtype=np.float64).reshape(shape), by_heading, self._w_cap,
                       self._targets)

    def drive(self, dt: float) -> None:
        """Every robot's drive velocity for one physics step, into the write slab (the kernels of
        `sim2d.robots.drive_law`, with numpy's float32 cosines and sines between them)."""
        law = drive_law
        robots, modes, targets, params, trig, work, out = self._law
        heading32, cos32, sin32, mid32, err, cos_err = self._rows
        law.headings(robots, modes, targets, trig, work)
        np.cos(heading32, cos32)
        np.sin(heading32, sin32)
        if self.settings.slow_while_turning and modes[law.BY_HEADING]:
            np.cos(err, cos_err)
        params[law.DT] = dt
        law.drive(robots, modes, targets, params, trig, work)
        np.cos(mid32, cos32)
        np.sin(mid32, sin32)
        law.write(work, trig, out, modes)

    def step_physics(self, dt: float) -> None:
        """Set every robot's drive velocity for one physics step, then step every space (the bodies
        read for what the drive law needs: their positions are read for a state)."""
        self._io.read(self._stepped)
        self.drive(dt)
        self._io.write_and_step(dt)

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
