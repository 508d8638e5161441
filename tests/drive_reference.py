"""The drive law of `DiffDrive` and `Bicycle` written in numpy, over the whole team at once: the
reference `sim2d.robots.drive_law`'s kernels must match bit for bit (tests/robots/test_physics.py).

This is the form the law had before it was compiled, the form the goldens were recorded with; it
reads the model's held command and state and returns the write slab it would set.
"""

from __future__ import annotations

import numpy as np

from sim2d.robots import drive_law as law
from sim2d.robots.bicycle import turn_limit
from sim2d.robots.diff_drive import DiffDrive
from sim2d.robots.limits import saturate, speed_cap
from sim2d.types import wrap


def _unit(heading32: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return np.cos(heading32).astype(np.float64), np.sin(heading32).astype(np.float64)


def numpy_drive(model: DiffDrive, dt: float) -> np.ndarray:
    """The write slab the law sets for one physics step of `model`'s current state and command."""
    spec, targets = model.spec, model._targets
    angle, omega, vx, vy = model._angle, model._omega, model._vx, model._vy
    v_want, w_want = law.wanted(spec, targets, bool(model._modes[law.BY_HEADING]), angle, dt,
                                bool(model._modes[law.SLOW_WHILE_TURNING]))
    midpoint = bool(model._modes[law.MIDPOINT])
    heading32 = wrap(angle).astype(np.float32 if midpoint else np.float64)
    cos, sin = _unit(heading32)
    v_now = vx * cos + vy * sin
    lateral = vy * cos - vx * sin
    dv, dw = v_want - v_now, w_want - omega
    excess = np.maximum(np.abs(dv) * (1.0 / (spec.accel_max * dt)),
                        np.abs(dw) * (1.0 / (spec.angular_accel_max * dt)))
    np.maximum(excess, 1.0, out=excess)
    v, w = v_now + dv / excess, omega + dw / excess
    if model.steered:
        cap = speed_cap(spec)
        v = np.clip(v, -cap, cap)
        limit = turn_limit(v, model.min_turn_radius, spec)
        w = np.clip(w, -limit, limit)
    else:
        v, w = saturate(v, w, spec)
    if model._modes[law.WITH_GAINS]:
        right, left = targets[law.GAIN_RIGHT], targets[law.GAIN_LEFT]
        mean, diff = 0.5 * (right + left), right - left
        v, w = v * mean + (0.25 * spec.wheel_base) * w * diff, v * diff / spec.wheel_base + w * mean
    grip = spec.traction * dt
    lateral -= np.maximum(np.minimum(lateral, grip), -grip)
    cm, sm = _unit(heading32 + (0.5 * dt * w).astype(np.float32) if midpoint else heading32)
    norm = 1.0 / np.sqrt(cm * cm + sm * sm)
    cm *= norm
    sm *= norm
    out = np.zeros_like(model._write)
    n = model.n
    at_v, at_w = model._modes[law.AT_WRITE_V], model._modes[law.AT_WRITE_W]
    out[:, :n, at_v] = v * cm - lateral * sm
    out[:, :n, at_v + 1] = v * sm + lateral * cm
    out[:, :n, at_w] = w
    return out
