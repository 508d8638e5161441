"""The sweep law's two compiled passes against the law's arithmetic in numpy, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from sim2d.controllers.sweep import PARALLEL, _line_frame, _velocity


def _in_numpy(position, mean, m_b, f, t, cos, sin, det, left, right, sigma, d, T, v0, rule):
    """C, c_ii, sigma q_i and the velocity, element-wise: the numpy the passes replaced."""
    x, y = position[:, 0], position[:, 1]
    c_big = cos * mean[:, 0] + sin * mean[:, 1] + m_b * (f[:, 0] * cos + f[:, 1] * sin)
    c_own = x * cos + y * sin
    own = sigma * (x * sin - y * cos)
    along = t[:, 0] * cos + t[:, 1] * sin
    with np.errstate(divide="ignore", invalid="ignore"):
        shift = np.where(np.abs(along) < PARALLEL, 0.0, (c_big - (f[:, 0] * cos + f[:, 1] * sin)) / along)
    b = f + shift[:, None] * t
    qb = sigma * (b[:, 0] * sin - b[:, 1] * cos)
    if rule == "corrected":
        behind = det & (qb >= own)
        right = np.where(behind & ~np.isnan(right) & (right <= qb), np.nan, right)
        left = np.where(behind | (det & (np.isnan(left) | (qb > left))), qb, left)
    else:
        right = np.where(det & (qb <= own), qb, right)
        left = np.where(det & (qb >= own), qb, left)
    has_l, has_r = ~np.isnan(left), ~np.isnan(right)
    one_side = np.where(has_l, (left + own + d) / 2, np.where(has_r, (right + own - d) / 2, own))
    target = np.where(has_l & has_r, (left + right) / 2, one_side)
    vbar = sigma * (target - own) / T
    vhat = (c_big - c_own + v0 * T) / T
    return c_big, c_own, own, np.column_stack([vbar * sin + vhat * cos, -vbar * cos + vhat * sin])


@pytest.mark.parametrize("rule", ["corrected", "as_written"])
def test_the_line_frame_and_the_velocity_are_the_numpy_law_bit_for_bit(rule):
    """Robots that see the boundary and robots that do not, neighbours on no side, one side or both,
    the boundary's point on a neighbour's q or the robot's own, and a boundary along the line."""
    rng = np.random.default_rng(6)
    for _ in range(300):
        n = int(rng.integers(1, 12))
        position, mean, f = (rng.normal(0.0, 3.0, (n, 2)) for _ in range(3))
        theta, phi0 = rng.uniform(-np.pi, np.pi, n), rng.uniform(-np.pi, np.pi, n)
        cos, sin = np.cos(theta), np.sin(theta)
        t = np.column_stack([np.cos(phi0), np.sin(phi0)])
        along_line = rng.random(n) < 0.2  # t perpendicular to e_T: the boundary runs along the line
        t[along_line] = np.column_stack([-sin, cos])[along_line]
        m_b = np.where(rng.random(n) < 0.5, 0.0, rng.random(n))
        det = rng.random(n) < 0.6
        sigma = float(rng.choice([1.0, -1.0]))
        d, T, v0 = float(rng.uniform(0.5, 2.0)), float(rng.choice([0.1, 1.0])), float(rng.uniform(0, 0.2))
        own = sigma * (position[:, 0] * sin - position[:, 1] * cos)
        left, right = own - rng.uniform(0.1, 2.0, n), own + rng.uniform(0.1, 2.0, n)
        left[rng.random(n) < 0.3] = np.nan
        right[rng.random(n) < 0.3] = np.nan
        mine = along_line & (rng.random(n) < 0.3)  # the boundary's point at the robot's own q (b = f)
        f[mine] = position[mine]
        on = along_line & ~mine & (rng.random(n) < 0.5)  # a neighbour exactly at the boundary's point
        right[on] = (sigma * (f[:, 0] * sin - f[:, 1] * cos))[on]
        want = _in_numpy(position, mean, m_b, f, t, cos, sin, det, left, right, sigma, d, T, v0, rule)
        frame = _line_frame(position, mean, m_b, f, cos, sin, sigma)
        got = np.empty((n, 2))
        _velocity(det, f, t, cos, sin, *frame, left, right, sigma, d, T, v0, rule == "corrected", got)
        for a, b in zip((*frame, got), want, strict=True):
            assert a.tobytes() == b.tobytes()
