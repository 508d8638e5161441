"""Robots ordered along a line: each one's nearest neighbour on either side (sweep, barrier, corridor)."""

from __future__ import annotations

import numpy as np


def nearest_on_each_side(indptr: np.ndarray, own: np.ndarray, other: np.ndarray
                         ) -> tuple[np.ndarray, np.ndarray]:
    """Per robot, the largest neighbour value below its own and the smallest above (NaN if none).

    `other` holds, for each link of the CSR pattern `indptr`, the neighbour's
    value; a neighbour at exactly the robot's own value is on neither side.
    """
    n = len(indptr) - 1
    rows = np.repeat(np.arange(n), np.diff(indptr))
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
