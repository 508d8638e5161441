"""The per-period series the metrics are made of, computed over all periods at once, equal to the
per-period loops they replaced (written out here), dead robots, NaNs and ties included."""

from __future__ import annotations

import numpy as np
import pytest

from sim2d.measure.consensus import circular_spread, circular_spreads, iterations_round4, spread_series
from sim2d.tasks.targets import error_series
from sim2d.types import Trajectory


def _cases(seed: int):
    rng = np.random.default_rng(seed)
    for _ in range(60):
        periods, n = int(rng.integers(1, 30)), int(rng.integers(1, 9))
        values = rng.normal(0.0, float(rng.choice([1e-5, 1e-3, 1.0])), (periods, n))
        values[rng.random((periods, n)) < 0.2] = 0.5  # ties, and rows that agree
        values[rng.random((periods, n)) < 0.03] = np.nan
        values[rng.random(periods) < 0.1] = np.where(np.arange(n) % 2, np.pi, 0.0)  # no mean direction
        alive = rng.random((periods, n)) > float(rng.choice([0.0, 0.3, 0.9]))
        yield values, alive


def _circular_spread(angles):
    """The circular spread of one period's angles, written out as it was computed period by period."""
    if len(angles) < 2:
        return 0.0
    s, c = np.sin(angles).sum(), np.cos(angles).sum()
    if np.hypot(s, c) < 1e-12 * len(angles):
        return 2.0 * np.pi
    return float(2.0 * np.abs(np.angle(np.exp(1j * (angles - np.arctan2(s, c))))).max())


def _spread_loop(values, alive, circular):
    out = np.zeros(len(values))
    for k, (v, a) in enumerate(zip(values, alive, strict=True)):
        v = v[a]
        if len(v) > 1:
            out[k] = _circular_spread(v) if circular else float(v.max() - v.min())
    return out


def _round4_loop(values, alive):
    for k, (v, a) in enumerate(zip(values, alive, strict=True)):
        r = np.round(v[a], 4)
        if len(r) == 0 or (r == r[0]).all():
            return k
    return None


def _error_loop(position, target, alive):
    out = np.full(len(position), np.nan)
    err = np.linalg.norm(position - target, axis=-1)
    for k, a in enumerate(alive):
        if a.any():
            out[k] = err[k, a].max()
    return out


@pytest.mark.parametrize("seed", range(3))
def test_the_series_equal_their_loops_bit_for_bit(seed):
    rng = np.random.default_rng(100 + seed)
    found = set()
    for values, alive in _cases(seed):
        for circular in (False, True):
            got = spread_series(values, alive, circular)
            assert got.tobytes() == _spread_loop(values, alive, circular).tobytes()
        assert np.array([circular_spread(v[a]) for v, a in zip(values, alive, strict=True)]).tobytes() == (
            _spread_loop(values, alive, True).tobytes())
        assert circular_spreads(values, alive).tobytes() == _spread_loop(values, alive, True).tobytes()
        got = iterations_round4(values, alive)
        assert got == _round4_loop(values, alive)
        found.add(got is None)
        position = rng.normal(0.0, 2.0, (*values.shape, 2))
        target = np.where(alive[..., None], position + rng.normal(0.0, 1.0, position.shape), np.nan)
        traj = Trajectory(t=np.arange(len(values), dtype=float), position=position, heading=values,
                          speed=values, turn_rate=values, alive=alive,
                          neighbour_count=np.zeros(values.shape, np.int32), coordination=None,
                          command_speed=values[1:], command_heading=values[1:], command_turn_rate=None,
                          target=target)
        assert np.array_equal(error_series(traj), _error_loop(position, target, alive), equal_nan=True)
    assert found == {True, False}  # periods that agree, and runs that never do
