"""Robots ordered along a line (sweep, barrier, corridor): each one's nearest neighbour on either side, the
barrier rule between two ends, and the command that reaches a target in one period."""

from __future__ import annotations

import numpy as np
from numba import njit

from sim2d.types import Command


def nearest_on_each_side(indptr: np.ndarray, own: np.ndarray, other: np.ndarray
                         ) -> tuple[np.ndarray, np.ndarray]:
    """Per robot, the largest neighbour value below its own and the smallest above (NaN if none).

    `other` holds, for each link of the CSR pattern `indptr`, the neighbour's
    value; a neighbour at exactly the robot's own value is on neither side
    (compiled: one pass over the links).
    """
    left, right = np.empty(len(own)), np.empty(len(own))
    _sides(np.asarray(indptr, dtype=np.int64), np.asarray(own, dtype=float), np.asarray(other, dtype=float),
           left, right)
    return left, right


@njit(cache=True)
def _sides(indptr: np.ndarray, own: np.ndarray, other: np.ndarray, left: np.ndarray, right: np.ndarray
           ) -> None:
    """`nearest_on_each_side` into (left, right)."""
    for i in range(len(own)):
        lo, hi = -np.inf, np.inf
        for k in range(indptr[i], indptr[i + 1]):
            lo, hi = _take(lo, hi, own[i], other[k])
        left[i], right[i] = _finite_or_nan(lo), _finite_or_nan(hi)


def sides_across(indptr: np.ndarray, indices: np.ndarray, position: np.ndarray, sin: np.ndarray,
                 cos: np.ndarray, sigma: float, own: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """`nearest_on_each_side` of the neighbours' q across each robot's line: robot i's value of
    neighbour j at `position[j]` = (x_j, y_j) is sigma (x_j sin_i - y_j cos_i), the sweep's
    (sim2d.controllers.sweep), made link by link (no per-link arrays)."""
    left, right = np.empty(len(own)), np.empty(len(own))
    _sides_across(indptr, indices, position, sin, cos, sigma, own, left, right)
    return left, right


@njit(cache=True)
def _sides_across(indptr: np.ndarray, indices: np.ndarray, position: np.ndarray, sin: np.ndarray,
                  cos: np.ndarray, sigma: float, own: np.ndarray, left: np.ndarray, right: np.ndarray
                  ) -> None:
    """`sides_across` into (left, right)."""
    for i in range(len(own)):
        lo, hi = -np.inf, np.inf
        for k in range(indptr[i], indptr[i + 1]):
            j = indices[k]
            lo, hi = _take(lo, hi, own[i], sigma * (position[j, 0] * sin[i] - position[j, 1] * cos[i]))
        left[i], right[i] = _finite_or_nan(lo), _finite_or_nan(hi)


@njit(cache=True, inline="always")
def _take(lo: float, hi: float, own: float, v: float) -> tuple[float, float]:
    """(lo, hi) with the neighbour value v taken where it is nearer `own` below or above (a NaN, or
    exactly `own`, is on neither side)."""
    if v < own and v > lo:
        lo = v
    if v > own and v < hi:
        hi = v
    return lo, hi


@njit(cache=True, inline="always")
def _finite_or_nan(best: float) -> float:
    """NaN where no finite value was found."""
    return best if np.isfinite(best) else np.nan


def toward(position: np.ndarray, target: np.ndarray, T: float) -> Command:
    """Drive to `target` in one period: speed |target - s| / T along atan2(target - s)."""
    step = target - position
    speed = np.hypot(step[:, 0], step[:, 1]) / T
    return Command(speed=speed, heading=np.arctan2(step[:, 1], step[:, 0]))


def between_ends(q: np.ndarray, sent: np.ndarray, neighbours, low: float, high: float,
                 gain: float) -> np.ndarray:
    """Q = q + g ((q_l + q_r) / 2 - q), with the ends `low`, `high` as virtual neighbours.

    `q` holds each robot's own value, `sent` the values its neighbours
    receive. q_l = low if q <= low, else the nearest neighbour below (or `low`, whichever
    is nearer); q_r likewise with `high` (docs/algorithms.md, "Barrier"). g = 0.5 keeps the
    order of the robots; g = 1 (jump to the midpoint) swaps it.
    """
    left, right = nearest_on_each_side(neighbours.indptr, q, sent[neighbours.indices])
    q_l = np.where(q <= low, low, np.fmax(left, low))
    q_r = np.where(q >= high, high, np.fmin(right, high))
    return q + gain * ((q_l + q_r) / 2 - q)
