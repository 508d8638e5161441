"""Reachable commands of a differential-drive robot and the heading stepper.

A differential drive with wheel radius r, wheel base b and wheel speeds limited
to |omega| <= wheel_speed_max reaches the (v, w) "diamond"
|v| / (r omega_max) + |w| / (2 r omega_max / b) <= 1, further cut by the optional
caps |v| <= v_max and |w| <= w_max.
"""

from __future__ import annotations

import numpy as np

from sim2d.types import TWO_PI, RobotSpec


def turn_rate_cap(spec: RobotSpec) -> float:
    """Largest turn rate the robot can reach at zero forward speed (rad/s)."""
    cap = spec.wheel_w_max
    return min(cap, spec.w_max) if spec.w_max is not None else cap


def speed_cap(spec: RobotSpec) -> float:
    """Largest forward speed: the wheels' top speed, and at most `v_max` (m/s)."""
    cap = spec.wheel_v_max
    return min(cap, spec.v_max) if spec.v_max is not None else cap


def saturate(v: np.ndarray, w: np.ndarray, spec: RobotSpec) -> tuple[np.ndarray, np.ndarray]:
    """Scale each (v, w) pair into the reachable set, keeping the turning radius.

    Both components are multiplied by the same factor s <= 1, the largest that
    puts the pair inside the wheel-speed diamond and the caps (scaling both
    wheels together rather than clipping each, so the robot follows the same
    arc, only slower).
    """
    av, aw = np.abs(v), np.abs(w)
    load = av * (1.0 / spec.wheel_v_max) + aw * (1.0 / spec.wheel_w_max)
    if spec.v_max is not None:
        np.maximum(load, av * (1.0 / spec.v_max), out=load)
    if spec.w_max is not None:
        np.maximum(load, aw * (1.0 / spec.w_max), out=load)
    np.maximum(load, 1.0, out=load)
    return v / load, w / load


def snap_heading(heading: np.ndarray, steps: int) -> np.ndarray:
    """Nearest stepper level of each heading: one of {0, Q, ..., (M-1)Q}, Q = 2 pi / M."""
    q = TWO_PI / steps
    return (np.round(heading / q) % steps) * q
