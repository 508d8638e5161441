"""The spread of a metric over runs: median, p5 and p95 (linear-interpolation percentiles)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np


def percentiles(values: list[float]) -> dict[str, float | None]:
    """Median, p5 and p95 of `values` (all None when there are none)."""
    if not len(values):
        return {"median": None, "p5": None, "p95": None}
    got = np.asarray(values, dtype=float)
    return {name: float(np.percentile(got, q)) for name, q in (("median", 50), ("p5", 5), ("p95", 95))}


BOOTSTRAP = 10_000  # resamples of the runs (of the pairs, for a paired comparison)
CONFIDENCE = 0.95
ALPHA, POWER = 0.05, 0.8  # for the seeds a difference needs
WILCOXON_EFFICIENCY = 3 / np.pi  # the signed-rank test's asymptotic efficiency against the paired t-test
MIN_WILCOXON_PAIRS = 6  # fewer pairs cannot reach a two-sided p below 0.05


def bootstrap_interval(values: np.ndarray, statistic: Callable[..., np.ndarray], seed: int = 0
                       ) -> tuple[float, float]:
    """The 95 % percentile-bootstrap interval (low, high) of `statistic` (a numpy reduction taking
    `axis`, e.g. np.median) of `values`: BOOTSTRAP resamples, seeded."""
    rng = np.random.default_rng(seed)
    resampled = statistic(values[rng.integers(0, len(values), (BOOTSTRAP, len(values)))], axis=1)
    tail = 100 * (1 - CONFIDENCE) / 2
    low, high = np.percentile(resampled, [tail, 100 - tail])
    return float(low), float(high)


def paired_tests(a: list[float], b: list[float], seed: int = 0) -> dict[str, float | int | None]:
    """What a reviewer asks of a paired comparison of the pairs (a_i, b_i) where both reached.

    - `wilcoxon_p`: the two-sided p-value of the Wilcoxon signed-rank test of
      a - b (scipy; zero differences dropped, as in Wilcoxon's own test; None
      when every difference is zero);
    - `ratio_ci_low`, `ratio_ci_high`: a 95 % percentile-bootstrap interval of
      the median paired ratio a / b (pairs with b > 0; 10,000 resamples, seeded);
    - `seeds_needed`: the pairs a two-sided test at alpha 0.05 needs for power
      0.8 against the observed effect, n = ((z_0.975 + z_0.8) / d)^2 with
      d = mean(a - b) / sd(a - b), divided by the signed-rank test's efficiency
      3 / pi, and at least 6 (the signed-rank test's smallest two-sided
      p-value for 5 pairs is 0.0625); None when there is no difference to detect.
    """
    from scipy import stats

    x, y = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    diff = x - y
    out: dict[str, float | int | None] = {"wilcoxon_p": None, "ratio_ci_low": None,
                                          "ratio_ci_high": None, "seeds_needed": None}
    if np.any(diff != 0):
        out["wilcoxon_p"] = float(stats.wilcoxon(diff[diff != 0]).pvalue)
    keep = y > 0
    if keep.sum() >= 2:
        out["ratio_ci_low"], out["ratio_ci_high"] = bootstrap_interval(x[keep] / y[keep], np.median, seed)
    if len(diff) >= 2 and diff.std(ddof=1) > 0 and diff.mean() != 0:
        d = abs(diff.mean()) / diff.std(ddof=1)
        z = stats.norm.ppf(1 - ALPHA / 2) + stats.norm.ppf(POWER)
        out["seeds_needed"] = max(MIN_WILCOXON_PAIRS, int(np.ceil((z / d) ** 2 / WILCOXON_EFFICIENCY)))
    return out
