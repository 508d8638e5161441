"""Robots ordered along a line (sweep, barrier, corridor): each one's nearest neighbour on either side, the
barrier rule between two ends, and the command that reaches a target in one period."""

from __future__ import annotations

import numpy as np

from sim2d.types import Command, link_rows


def nearest_on_each_side(indptr: np.ndarray, own: np.ndarray, other: np.ndarray
                         ) -> tuple[np.ndarray, np.ndarray]:
    """Per robot, the largest neighbour value below its own and the smallest above (NaN if none).

    `other` holds, for each link of the CSR pattern `indptr`, the neighbour's
    value; a neighbour at exactly the robot's own value is on neither side.
    """
    n = len(indptr) - 1
    rows = link_rows(indptr)
    below = np.where(other < own[rows], other, -np.inf)
    above = np.where(other > own[rows], other, np.inf)
    lo = np.full(n, -np.inf)
    hi = np.full(n, np.inf)
    has = np.diff(indptr) > 0
    if len(other):
        lo[has] = np.maximum.reduceat(below, indptr[:-1][has])
        hi[has] = np.minimum.reduceat(above, indptr[:-1][has])
    return np.where(np.isfinite(lo), lo, np.nan), np.where(np.isfinite(hi), hi, np.nan)


def spacing_target(p: np.ndarray, left: np.ndarray, right: np.ndarray, d: float) -> np.ndarray:
    """Q: the midpoint of the two nearest neighbours, or a spacing d beyond the one there is."""
    has_l, has_r = ~np.isnan(left), ~np.isnan(right)
    one_side = np.where(has_l, (left + p + d) / 2, np.where(has_r, (right + p - d) / 2, p))
    return np.where(has_l & has_r, (left + right) / 2, one_side)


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
