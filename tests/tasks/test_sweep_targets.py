"""The sweep task's targets: the compiled foot of each team and its targets are the numpy forms they
replaced, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from sim2d import load_world
from sim2d.tasks.sweep import QUICK_SORT_FROM, _foot_segments, _stable_order
from sim2d.world.geometry import Polyline
from sim2d.world.loading import build_task


def _targets_in_numpy(task, position, alive):
    """`Sweep.team_targets` in numpy: the keys, the targets p_b + i d n_B of the robots in order and
    the mean summed by np.cumsum, element-wise."""
    foot = task.feet(position, alive)
    teams, n = alive.shape
    team = np.arange(teams)[:, None]
    t = np.stack([np.cos(foot.direction), np.sin(foot.direction)], axis=-1)
    normal = foot.normal[:, None, :]
    rel = position - foot.start[:, None, :]
    key = np.where(alive, rel[..., 0] * normal[..., 0] + rel[..., 1] * normal[..., 1], np.inf)
    order = np.argsort(key, axis=1, kind="stable")
    step = np.arange(1, n + 1)[:, None] * task.settings.spacing * normal
    count = alive.sum(axis=1)
    placed = np.cumsum(position[team, order] - step, axis=1)[team[:, 0], count - 1]
    offset = placed / count[:, None] - foot.start
    p_b = foot.start + (offset[:, 0] * t[:, 0] + offset[:, 1] * t[:, 1])[:, None] * t
    out = np.empty_like(position)
    out[team, order] = p_b[:, None, :] + step
    out[~alive] = np.nan
    return out


@pytest.mark.parametrize("name", ["sweep_line", "sweep_arbitrary"])
def test_the_compiled_targets_are_numpys_bit_for_bit(name):
    """Teams of 1 to 40 robots, some down, on lattice points (ties in the order) and at random."""
    task = build_task(load_world(name))
    rng = np.random.default_rng(2)
    lo, hi = np.min(task.polyline.start, axis=0) - 3.0, np.max(task.polyline.start, axis=0) + 3.0
    for teams, n in ((1, 1), (1, 9), (4, 30), (16, 6), (2, 40)):
        for lattice in (False, True):
            position = rng.uniform(lo, hi, (teams, n, 2))
            if lattice:
                position = np.round(position)
            alive = rng.random((teams, n)) < 0.8
            alive[np.arange(teams), rng.integers(0, n, teams)] = True
            got = task.team_targets(position, alive)
            assert got.tobytes() == _targets_in_numpy(task, position, alive).tobytes()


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
