"""The report's chapter 5 example 1 (66 robots), with both rules."""

from __future__ import annotations

import numpy as np
import pytest

from sim2d import load_world, simulate
from sim2d.measure.consensus import circular_spread


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_linear_rule_reaches_a_common_value(seed):
    result = simulate(load_world("consensus_random_66", [f"run.seed={seed}"]))
    m = result.metrics
    assert result.status == "ok"
    assert m["iterations_to_consensus"] is not None
    assert 5 <= m["iterations_to_consensus"] <= 40  # an independent re-implementation: median 17
    phi = result.trajectory.coordination
    assert np.ptp(phi[-1]) < 1e-8
    # a convex combination at every step: the common value lies inside the initial range
    assert phi[0].min() <= m["final_coordination_mean"] <= phi[0].max()
    assert m["heading_spread"] < 1e-8


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_vicsek_rule_reaches_consensus_measured_circularly(seed):
    world = load_world("consensus_random_66", ["controller.rule=vicsek", f"run.seed={seed}"])
    result = simulate(world)
    assert result.metrics["iterations_to_consensus"] is not None
    assert circular_spread(result.trajectory.heading[-1]) < 1e-8


def test_uniform_count_lands_near_the_reference():
    counts = [simulate(load_world("consensus_random_66", [f"run.seed={s}", "run.duration=25"]))
              .metrics["iterations_round4"] for s in range(12)]
    # measured: median 15 over seeds 0-39 with headings U[0, pi) (17.5 with U[0, 2 pi), where an
    # independent re-implementation found 17; docs/consensus.md)
    assert 13 <= np.median(counts) <= 17
