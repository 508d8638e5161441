"""The drive law of `diff_drive` and `bicycle` robots, compiled: one physics step of every robot.

Three numba kernels, with numpy's float32 cosines and sines between them
(`sim2d.robots.diff_drive.DiffDrive.drive` calls them in turn):

1. `headings`: each body's heading wrapped and rounded to float32, and its
   heading error to the commanded heading;
2. `drive`: the wanted (v, w), the acceleration step toward it, the
   reachable set, the wheel factors and the grip, giving each robot's
   driven (v, w, lateral) and its float32 mid-step heading;
3. `write`: the body velocities along the mid-step heading, into the write
   slab.

With `integration = "euler"` (`[robots.diff_drive]`) the step moves along
the heading at its start instead, as a forward-Euler unicycle does (the
Robotarium simulator's integration, `sim2d.robotarium`), and `trig` is
float64, so that such a step is the Euler step to the last bits.

Every kernel makes the IEEE operations (+, -, *, /, sqrt, abs, comparisons,
copysign, rint) of the law as stated in `DiffDrive`'s docstring, in a fixed
order, and numba compiles them without fast-math (no reassociation, no
fused multiply-add), so a robot's velocities do not depend on how many
robots, or worlds, share the call. The transcendental functions stay in
numpy, once over the whole team: numpy's vectorised float32 trigonometry
is what the goldens of the shipped worlds were recorded with.
tests/robots/test_physics.py checks the kernels against the law written in numpy.
`wanted` is the law's first part (the wanted v and w) in numpy, for the
drives written in numpy (`holonomic`) and for that reference.

The kernels take few arrays, each holding several rows, because numba's
call costs about 75 ns per argument (over a third of the drive law's time
at six robots, when each kernel took its rows one by one): `robots` is the
(worlds, bodies, fields) read slab of `DiffDrive` and `out` its write slab;
`modes` (int64) holds the law's switches and where the slabs keep each
field; `targets` (rows SPEED..GAIN_LEFT), `trig` (float32, rows
HEADING32..MID32) and `work` (float64, rows DRIVEN_V..COS_ERR) are
(rows, worlds, robots); `params` holds the spec and the physics step.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from sim2d.types import TWO_PI, RobotSpec, wrap

# rows of `targets`, the held command (set once per control period)
SPEED, TURN_RATE, HEADING, TURN_CAP, GAIN_RIGHT, GAIN_LEFT = range(6)
# entries of `params`: the spec and the physics step
(DT, ACCEL_MAX, ANGULAR_ACCEL_MAX, WHEEL_V_MAX, WHEEL_W_MAX, V_MAX, W_MAX, WHEEL_BASE, TRACTION,
 SPEED_CAP, MIN_TURN_RADIUS) = range(11)
# entries of `modes`: the law's switches, then where the slabs hold each field (fixed at build)
(BY_HEADING, SLOW_WHILE_TURNING, WITH_GAINS, STEERED, HAS_V_MAX, HAS_W_MAX, MIDPOINT,
 AT_ANGLE, AT_OMEGA, AT_VX, AT_VY, AT_WRITE_V, AT_WRITE_W) = range(13)
# rows of `trig` (float32; float64 for Euler steps): the heading, its cosine and sine, the heading
# the step moves along (mid-step, or the heading itself for Euler steps)
HEADING32, COS32, SIN32, MID32 = range(4)
# rows of `work` (float64): the driven (v, w, lateral), the heading error and its cosine
DRIVEN_V, DRIVEN_W, LATERAL, ERR, COS_ERR = range(5)


def wanted(spec: RobotSpec, targets: np.ndarray, by_heading: bool, angle: np.ndarray, dt: float,
           slow_while_turning: bool) -> tuple[np.ndarray, np.ndarray]:
    """The (v, w) a drive aims for, in numpy, for the drives written in numpy (`holonomic`): the
    commanded speed (times max(0, cos e) on the heading error e, slowing while it turns), and the
    saturated heading feedback `drive` makes (or the commanded turn rate)."""
    if not by_heading:
        return targets[SPEED], targets[TURN_RATE]
    err = wrap(targets[HEADING] - angle)
    size = np.abs(err)
    mag = np.minimum(size * (1.0 / dt), np.sqrt(size * (2.0 * spec.angular_accel_max)))
    w_want = np.copysign(np.minimum(mag, targets[TURN_CAP]), err)
    v_want = targets[SPEED] * np.maximum(np.cos(err), 0.0) if slow_while_turning else targets[SPEED]
    return v_want, w_want


@njit(cache=True)
def hold(alive: np.ndarray, speed: np.ndarray, steer: np.ndarray, by_heading: bool, turn_cap: float,
         targets: np.ndarray) -> None:
    """A command held as the drive's targets ((worlds, n) `alive`, `speed` and `steer`): SPEED and
    TURN_CAP (`turn_cap`; both 0 for the robots not alive: the failed brake to rest), and HEADING
    (every robot's `steer`, by_heading) or TURN_RATE (`steer`, 0 for the robots not alive)."""
    _, worlds, n = targets.shape
    for b in range(worlds):
        for i in range(n):
            here = alive[b, i]
            targets[SPEED, b, i] = speed[b, i] if here else 0.0
            targets[TURN_CAP, b, i] = turn_cap if here else 0.0
            if by_heading:
                targets[HEADING, b, i] = steer[b, i]
            else:
                targets[TURN_RATE, b, i] = steer[b, i] if here else 0.0


@njit(cache=True)
def _wrap(angle: float) -> float:
    return angle - TWO_PI * np.rint(angle / TWO_PI)


@njit(cache=True)
def headings(robots: np.ndarray, modes: np.ndarray, targets: np.ndarray, trig: np.ndarray,
             work: np.ndarray) -> None:
    """HEADING32 = wrap(angle), rounded to trig's dtype; ERR = wrap(commanded heading - angle) (heading
    commands)."""
    _, worlds, n = trig.shape
    at_angle = modes[AT_ANGLE]
    for b in range(worlds):
        for i in range(n):
            angle = robots[b, i, at_angle]
            trig[HEADING32, b, i] = _wrap(angle)  # rounded to trig's dtype
            if modes[BY_HEADING]:
                work[ERR, b, i] = _wrap(targets[HEADING, b, i] - angle)


@njit(cache=True)
def drive(robots: np.ndarray, modes: np.ndarray, targets: np.ndarray, params: np.ndarray,
          trig: np.ndarray, work: np.ndarray) -> None:
    """Each robot's driven (v, w, lateral) into `work` and the heading its step moves along into
    MID32 (its float32 mid-step heading, or its heading for Euler steps), from HEADING32, COS32,
    SIN32, ERR and COS_ERR (read with slow_while_turning)."""
    at_omega, at_vx, at_vy = modes[AT_OMEGA], modes[AT_VX], modes[AT_VY]
    dt = params[DT]
    per_dt, brake = 1.0 / dt, 2.0 * params[ANGULAR_ACCEL_MAX]
    to_v, to_w = 1.0 / (params[ACCEL_MAX] * dt), 1.0 / (params[ANGULAR_ACCEL_MAX] * dt)
    per_wheel_v, per_wheel_w = 1.0 / params[WHEEL_V_MAX], 1.0 / params[WHEEL_W_MAX]
    per_v_max, per_w_max = 1.0 / params[V_MAX], 1.0 / params[W_MAX]
    quarter_base, wheel_base = 0.25 * params[WHEEL_BASE], params[WHEEL_BASE]
    grip, half = params[TRACTION] * dt, 0.5 * dt
    cap, turn_radius = params[SPEED_CAP], params[MIN_TURN_RADIUS]
    _, worlds, n = trig.shape
    for b in range(worlds):
        for i in range(n):
            v_want = targets[SPEED, b, i]
            if modes[BY_HEADING]:  # saturated heading feedback
                e = work[ERR, b, i]
                size = abs(e)
                fast, braked = size * per_dt, np.sqrt(size * brake)
                mag = fast if fast < braked else braked
                turn_cap = targets[TURN_CAP, b, i]
                w_want = np.copysign(mag if mag < turn_cap else turn_cap, e)
                if modes[SLOW_WHILE_TURNING]:
                    c = work[COS_ERR, b, i]
                    v_want = v_want * (c if c > 0.0 else 0.0)
            else:
                w_want = targets[TURN_RATE, b, i]
            c, s = np.float64(trig[COS32, b, i]), np.float64(trig[SIN32, b, i])
            omega, vx, vy = robots[b, i, at_omega], robots[b, i, at_vx], robots[b, i, at_vy]
            v_now = vx * c + vy * s
            lateral = vy * c - vx * s
            # a step toward the wanted (v, w) by at most the acceleration limits (both components
            # by the same fraction), then into the reachable set: from a reachable start this
            # converges to the reachable wanted pair, keeping the turning radius, and a body pushed
            # outside the set is brought back at once
            dv, dw = v_want - v_now, w_want - omega
            ev, ew = abs(dv) * to_v, abs(dw) * to_w
            excess = ev if ev > ew else ew
            if excess < 1.0:
                excess = 1.0
            v, w = v_now + dv / excess, omega + dw / excess
            if modes[STEERED]:  # np.clip(v, -cap, cap), then |w| <= |v| / R_min (and w_max)
                v = v if v > -cap else -cap
                v = v if v < cap else cap
                limit = abs(v) / turn_radius
                if modes[HAS_W_MAX]:
                    limit = limit if limit < params[W_MAX] else params[W_MAX]
                w = w if w > -limit else -limit
                w = w if w < limit else limit
            else:  # scaled into the wheel-speed diamond and the caps
                av, aw = abs(v), abs(w)
                load = av * per_wheel_v + aw * per_wheel_w
                if modes[HAS_V_MAX] and av * per_v_max > load:
                    load = av * per_v_max
                if modes[HAS_W_MAX] and aw * per_w_max > load:
                    load = aw * per_w_max
                if load < 1.0:
                    load = 1.0
                v, w = v / load, w / load
            if modes[WITH_GAINS]:
                right, left = targets[GAIN_RIGHT, b, i], targets[GAIN_LEFT, b, i]
                mean, diff = 0.5 * (right + left), right - left
                v, w = v * mean + quarter_base * w * diff, v * diff / wheel_base + w * mean
            held = lateral if lateral < grip else grip
            lateral -= held if held > -grip else -grip
            work[DRIVEN_V, b, i], work[DRIVEN_W, b, i], work[LATERAL, b, i] = v, w, lateral
            if modes[MIDPOINT]:
                trig[MID32, b, i] = trig[HEADING32, b, i] + np.float32(half * w)
            else:
                trig[MID32, b, i] = trig[HEADING32, b, i]


@njit(cache=True)
def write(work: np.ndarray, trig: np.ndarray, out: np.ndarray, modes: np.ndarray) -> None:
    """Body velocity v u + lateral u_perp along the unit vector u of the mid-step heading (COS32
    and SIN32, now of MID32, renormalised in float64, so that the speed cap holds exactly), and
    w, into `out`."""
    _, worlds, n = trig.shape
    at_vx, at_w = modes[AT_WRITE_V], modes[AT_WRITE_W]
    for b in range(worlds):
        for i in range(n):
            cm, sm = np.float64(trig[COS32, b, i]), np.float64(trig[SIN32, b, i])
            norm = 1.0 / np.sqrt(cm * cm + sm * sm)
            cm *= norm
            sm *= norm
            v, lateral = work[DRIVEN_V, b, i], work[LATERAL, b, i]
            out[b, i, at_vx] = v * cm - lateral * sm
            out[b, i, at_vx + 1] = v * sm + lateral * cm
            out[b, i, at_w] = work[DRIVEN_W, b, i]
