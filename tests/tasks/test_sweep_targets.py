"""The sweep task's targets: the compiled foot of each team and sum over its robots in order are the
numpy forms they replaced, bit for bit."""

from __future__ import annotations

import numpy as np

from sim2d.tasks.sweep import QUICK_SORT_FROM, _foot_segments, _ordered_sums, _stable_order
from sim2d.world.geometry import Polyline


def test_ordered_sums_are_the_last_entries_of_cumulative_sums():
    rng = np.random.default_rng(2)
    for teams, n in ((1, 1), (1, 9), (4, 30), (16, 6)):
        position = rng.normal(size=(teams, n, 2)) * 10.0
        step = rng.normal(size=(teams, n, 2))
        order = np.argsort(rng.random((teams, n)), axis=1)
        count = rng.integers(1, n + 1, size=teams)
        team = np.arange(teams)[:, None]
        want = np.cumsum(position[team, order] - step, axis=1)[team[:, 0], count - 1]
        assert np.array_equal(_ordered_sums(position, order, step, count), want)


def test_each_team_s_foot_is_the_segment_nearest_its_robot_nearest_the_boundary():
    rng = np.random.default_rng(3)
    for teams, n, m in ((1, 1, 1), (3, 8, 4), (8, 6, 2), (2, 40, 7)):
        line = Polyline(np.cumsum(rng.normal(size=(m + 1, 2)) * 3.0, axis=0))
        position = rng.normal(size=(teams, n, 2)) * 6.0
        position[0, -1] = line.start[-1]  # on a vertex: equally near two segments
        alive = rng.random((teams, n)) < 0.7
        alive[:, 0] = True
        rel = position[:, :, None, :] - line.start
        along = np.minimum(np.maximum((rel * line.tangent).sum(-1), 0.0), line.length)
        gap = position[:, :, None, :] - (line.start + along[..., None] * line.tangent)
        dist = np.sqrt((gap * gap).sum(-1))
        closest = np.where(alive, dist.min(axis=2), np.inf).argmin(axis=1)
        seg = np.empty(teams, dtype=np.int64)
        _foot_segments(position, alive, line.start, line.tangent, line.length, seg)
        np.testing.assert_array_equal(seg, dist[np.arange(teams), closest].argmin(axis=1))


def test_the_robots_are_ordered_as_a_stable_sort_orders_them_with_ties_or_without():
    """`_stable_order` against numpy's stable sort, below and above QUICK_SORT_FROM keys: keys all
    different, ties on a lattice, and the dead robots' infinities."""
    rng = np.random.default_rng(4)
    for shape in ((3, 10), (1, QUICK_SORT_FROM), (2, QUICK_SORT_FROM)):
        distinct = rng.uniform(0.0, 100.0, shape)
        lattice = np.floor(distinct / 5.0)
        dead = np.where(rng.random(shape) < 0.1, np.inf, distinct)
        for key in (distinct, lattice, dead):
            assert np.array_equal(_stable_order(key), np.argsort(key, axis=1, kind="stable"))
