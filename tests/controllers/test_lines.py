"""The nearest neighbour on either side of a robot's line, compiled (`sim2d.controllers.lines`):
bit for bit the numpy rule it replaced."""

from __future__ import annotations

import numpy as np

from sim2d.controllers.lines import nearest_on_each_side, sides_across
from sim2d.types import link_rows


def reference(indptr: np.ndarray, own: np.ndarray, other: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The numpy form: the largest value below, the smallest above, by reductions over each row."""
    n = len(indptr) - 1
    rows = link_rows(indptr)
    below = np.where(other < own[rows], other, -np.inf)
    above = np.where(other > own[rows], other, np.inf)
    lo, hi = np.full(n, -np.inf), np.full(n, np.inf)
    has = np.diff(indptr) > 0
    if len(other):
        lo[has] = np.maximum.reduceat(below, indptr[:-1][has])
        hi[has] = np.minimum.reduceat(above, indptr[:-1][has])
    return np.where(np.isfinite(lo), lo, np.nan), np.where(np.isfinite(hi), hi, np.nan)


def graphs(rng: np.random.Generator, count: int):
    for k in range(count):
        n = int(rng.integers(0, 30))
        indptr = np.concatenate([[0], np.cumsum(rng.integers(0, 6, size=n))]).astype(np.int64)
        indices = rng.integers(0, max(n, 1), size=indptr[-1])
        own = rng.integers(-3, 4, size=n).astype(float)  # ties with the neighbours' values
        other = rng.integers(-4, 5, size=indptr[-1]).astype(float)
        if k % 3 == 0:
            other[rng.random(len(other)) < 0.2] = np.nan
        if k % 5 == 0:
            other[rng.random(len(other)) < 0.2] = rng.choice([np.inf, -np.inf])
            own[rng.random(n) < 0.1] = np.nan
        yield indptr, indices, own, other


def same(a: tuple[np.ndarray, np.ndarray], b: tuple[np.ndarray, np.ndarray]) -> bool:
    return all(np.array_equal(x, y, equal_nan=True) for x, y in zip(a, b, strict=True))


def test_nearest_on_each_side_is_the_numpy_rule():
    for indptr, _, own, other in graphs(np.random.default_rng(0), 400):
        assert same(nearest_on_each_side(indptr, own, other), reference(indptr, own, other))


def test_the_sweep_s_sides_across_its_line_are_the_numpy_rule_on_the_neighbours_q():
    rng = np.random.default_rng(1)
    for indptr, indices, _, _ in graphs(rng, 400):
        n = len(indptr) - 1
        position = rng.normal(size=(n, 2)) * 5.0
        theta = rng.uniform(-np.pi, np.pi, size=n)
        sin, cos = np.sin(theta), np.cos(theta)
        for sigma in (1.0, -1.0):
            own = sigma * (position[:, 0] * sin - position[:, 1] * cos)
            rows = link_rows(indptr)
            q = sigma * (position[indices, 0] * sin[rows] - position[indices, 1] * cos[rows])
            assert same(sides_across(indptr, indices, position, sin, cos, sigma, own),
                        reference(indptr, own, q))
