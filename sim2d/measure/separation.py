"""How close robots came to each other: at the recorded samples, and along straight paths between them.

Robots outside the physics (`ideal_unicycle`) move in a straight line
within a period, so their closest approach is exact: two robots' relative
motion is linear, and its nearest point to the origin is that of a
segment (`swept_separation`). Robots in the physics are also watched at
every physics step as they touch (`sim2d.chipmunk`, `sim2d.measure.contacts`).
"""

from __future__ import annotations

import itertools

import numpy as np
from scipy.spatial import cKDTree

from sim2d.cell_list import by_cell, least_gap_in_cells, nearest_in_cells

DENSE_PAIRS = 4096  # up to this many robot pairs, all distances at once beat a search of near pairs
SAMPLED = 4096  # about this many robots' nearest neighbours bound the nearest pair's distance


def _nearest(points: np.ndarray) -> tuple[float, cKDTree]:
    """The least distance between two of `points` ((n, 2), n >= 2), as the k-d tree's
    nearest-neighbour query of every point measures it, and the tree. The nearest neighbours of
    every (n / SAMPLED)-th point (of every point, for fewer than 2 SAMPLED) bound it from above;
    the tree's distances of the pairs within that bound (widened a hair: the tree tests a pair's
    squared distance, which can round just above the bound's square) hold it (3.7 s -> 1.2 s at
    10^6 robots: benchmarks/README.md, "Sparse arrays without their checks, and fewer calls a
    period")."""
    tree = cKDTree(points)
    bound = tree.query(points[::max(1, len(points) // SAMPLED)], k=2)[0][:, 1].min()
    if len(points) < 2 * SAMPLED:  # every point was asked
        return float(bound), tree
    near = tree.sparse_distance_matrix(tree, bound * (1.0 + 1e-9) + 1e-12, output_type="ndarray")
    return float(near["v"][near["i"] != near["j"]].min()), tree


def _least_swept_gap(start: np.ndarray, end: np.ndarray, radius: np.ndarray, extra: float) -> float:
    """The least surface gap of two robots moving straight from `start` to `end` ((n, 2) each,
    n >= 2; `radius` each robot's), over the pairs at most d + their two travels + `extra` apart at
    the start, d the distance of a pair near one another, at least the nearest pair's (a pair
    farther apart than the nearest pair plus both robots' travel cannot come nearer): the compiled
    cell list's pairs in neighbouring cells about the team's mean spacing plus twice the longest
    travel wide, d the least of them (the cells made again when the pair found needs wider ones),
    the gaps `_closest`'s bit for bit (without a k-d tree or arrays of the pairs:
    benchmarks/README.md, "Metrics at the end of a large team's run")."""
    travel = np.hypot(end[:, 0] - start[:, 0], end[:, 1] - start[:, 1])
    reach = 2.0 * float(travel.max()) + extra
    span = float(np.max(start.max(axis=0) - start.min(axis=0)))
    side = max(span / np.sqrt(len(start)), 1e-9) + reach
    cells = by_cell(start, side)  # at most (sqrt(n) + 1)^2 cells: a 2 x 2 block of them holds two robots
    near = np.sqrt(nearest_in_cells(cells)) + extra
    wide = near + reach - extra  # the farthest apart two robots may start and still be measured
    if wide > side:  # the pair found is farther apart than the cells are wide
        cells = by_cell(start, wide)
    return least_gap_in_cells(cells, end, radius, travel, near)


def _closest(rel: np.ndarray, drift: np.ndarray) -> np.ndarray:
    """Least |rel + t drift| over t in [0, 1] (arrays of (..., 2))."""
    speed2 = np.sum(drift * drift, axis=-1)
    t = np.clip(-np.sum(rel * drift, axis=-1) / np.where(speed2 > 0, speed2, 1.0), 0.0, 1.0)
    closest = rel + t[..., None] * drift
    return np.hypot(closest[..., 0], closest[..., 1])


def _pairs_gap(rel: np.ndarray, i: np.ndarray, j: np.ndarray, radius: np.ndarray) -> float:
    """Least surface gap of pairs (i, j) at centre distances `rel` (m)."""
    return float((rel - (radius[i] + radius[j])).min())


def _mixed_sampled(position: np.ndarray, radius: np.ndarray) -> float:
    """`sampled_separation` of robots of different radii."""
    n = position.shape[1]
    if n * n <= DENSE_PAIRS:
        i, j = np.triu_indices(n, 1)
        gap = position[:, i] - position[:, j]
        return _pairs_gap(np.hypot(gap[..., 0], gap[..., 1]), i, j, radius)
    best = np.inf
    slack = 2.0 * float(radius.max() - radius.min())
    for p in position:  # a pair farther apart than the nearest one plus the radii's spread cannot be nearer
        nearest, tree = _nearest(p)
        pairs = tree.query_pairs(nearest + slack + 1e-12, output_type="ndarray")
        i, j = pairs[:, 0], pairs[:, 1]
        best = min(best, _pairs_gap(np.hypot(*(p[i] - p[j]).T), i, j, radius))
    return best


def _mixed_swept(position: np.ndarray, radius: np.ndarray) -> float:
    """`swept_separation` of robots of different radii."""
    n = position.shape[1]
    if n * n <= DENSE_PAIRS:
        i, j = np.triu_indices(n, 1)
        rel = position[:-1, i] - position[:-1, j]
        return _pairs_gap(_closest(rel, position[1:, i] - position[1:, j] - rel), i, j, radius)
    best = np.inf
    slack = 2.0 * float(radius.max() - radius.min())
    for start, end in itertools.pairwise(position):
        best = min(best, _least_swept_gap(start, end, radius, slack + 1e-12))
    return best


def sampled_separation(position: np.ndarray, radius: float | np.ndarray) -> float | None:
    """Closest approach of any two robot surfaces at the recorded positions (m; < 0: overlap);
    `radius` the team's, or each robot's (a mixed team)."""
    n = position.shape[1]
    if n < 2:
        return None
    if np.ndim(radius):
        return _mixed_sampled(position, np.asarray(radius, dtype=float))
    if n * n <= DENSE_PAIRS:
        i, j = np.triu_indices(n, 1)
        gap = position[:, i] - position[:, j]
        best = float(np.sqrt((gap**2).sum(axis=-1).min()))
    else:
        best = min(_nearest(p)[0] for p in position)
    return best - 2.0 * radius


def swept_separation(position: np.ndarray, radius: float | np.ndarray) -> float | None:
    """Closest approach of any two robot surfaces, each robot moving in a straight line between its
    recorded positions ((K + 1, n, 2); m, < 0: overlap; None for fewer than two robots)."""
    n = position.shape[1]
    if n < 2 or len(position) == 1:
        return sampled_separation(position, radius)
    if np.ndim(radius):
        return _mixed_swept(position, np.asarray(radius, dtype=float))
    if n * n <= DENSE_PAIRS:
        i, j = np.triu_indices(n, 1)
        rel = position[:-1, i] - position[:-1, j]
        drift = position[1:, i] - position[1:, j] - rel
        return float(_closest(rel, drift).min() - 2.0 * radius)
    best = np.inf
    centres = np.zeros(n)  # the gaps of the centres: less the radii after
    for start, end in itertools.pairwise(position):
        best = min(best, _least_swept_gap(start, end, centres, 1e-12))
    return best - 2.0 * radius
