"""When a per-period series settles: the one rule behind iterations to consensus and periods to form."""

from __future__ import annotations

import numpy as np


def settles_below(series: np.ndarray, tolerance: float, start: int = 0) -> int | None:
    """First period k >= `start` from which `series` stays below `tolerance` to the end; None if never.

    A NaN counts as not below. When the series is below from `start` on, the
    answer is `start`; when only the last period is below, it is None (a run
    must show the value stayed there).
    """
    above = np.flatnonzero(~(np.asarray(series)[start:] < tolerance))
    if len(above) == 0:
        return start
    k = start + int(above[-1]) + 1
    return k if k < len(series) else None
