"""The spread of a metric over runs: median, p5 and p95 (linear-interpolation percentiles)."""

from __future__ import annotations

import numpy as np


def percentiles(values: list[float]) -> dict[str, float | None]:
    """Median, p5 and p95 of `values` (all None when there are none)."""
    if not len(values):
        return {"median": None, "p5": None, "p95": None}
    got = np.asarray(values, dtype=float)
    return {name: float(np.percentile(got, q)) for name, q in (("median", 50), ("p5", 5), ("p95", 95))}
