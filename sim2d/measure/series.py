"""When a per-period series settles: the one rule behind iterations to consensus and periods to form."""

from __future__ import annotations

import numpy as np


def settles_below(series: np.ndarray, tolerance: float, start: int = 0) -> int | None:
    """First row k >= `start` (a state row: a period, when every period is recorded) from which
    `series` stays below `tolerance` to the end; None if never.

    A NaN counts as not below. When the series is below from `start` on, the
    answer is `start`; when only the last row is below, it is None (a run
    must show the value stayed there). `period_of` turns the row into its period.
    """
    above = np.flatnonzero(~(np.asarray(series)[start:] < tolerance))
    if len(above) == 0:
        return start
    k = start + int(above[-1]) + 1
    return k if k < len(series) else None


def period_of(period: np.ndarray, row: int | None) -> int | None:
    """The period of state row `row` (`Trajectory.period`), None for None."""
    return None if row is None else int(period[row])


def row_of(period: np.ndarray, k: int) -> int:
    """The first state row of period k or later (len(period) when none is)."""
    return int(np.searchsorted(period, k))
