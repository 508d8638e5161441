"""Adjacency matrices the report and docs/algorithms.md use."""

from __future__ import annotations

import numpy as np

TWO_CLIQUES = np.zeros((12, 12), dtype=int)
TWO_CLIQUES[:6, :6] = 1
TWO_CLIQUES[6:, 6:] = 1
TWO_CLIQUES[1, 11] = TWO_CLIQUES[11, 1] = 1  # the report's edge 2-12
np.fill_diagonal(TWO_CLIQUES, 0)

COMPLETE_12 = np.ones((12, 12), dtype=int) - np.eye(12, dtype=int)


def path(n: int) -> np.ndarray:
    """The path graph 0 - 1 - ... - (n-1)."""
    a = np.zeros((n, n), dtype=int)
    i = np.arange(n - 1)
    a[i, i + 1] = a[i + 1, i] = 1
    return a


def ring(n: int) -> np.ndarray:
    """The cycle graph on n robots."""
    a = path(n)
    a[0, n - 1] = a[n - 1, 0] = 1
    return a
