"""The sweep task's targets: the compiled sum over each team's robots in order is the cumulative
sum it replaced, bit for bit."""

from __future__ import annotations

import numpy as np

from sim2d.tasks.sweep import _ordered_sums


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
