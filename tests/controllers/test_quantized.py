"""Quantized headings (chapter 4), exhaustively over all 20^4 start states of small graphs."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from sim2d.controllers.quantized import QuantizedHeading, quantized_update
from sim2d.sim.network import disk_graph
from sim2d.types import Perception, TaskInfo
from tests.graphs import path, ring

M = 20
STATES = np.array(list(itertools.product(range(M), repeat=4)))


def outcome(adjacency, **rule) -> tuple[int, int, int]:
    """(fixed points reached, period-2 cycles entered, neither after 200 steps) over STATES."""
    x, fixed, cycles = STATES, 0, 0
    for _ in range(200):
        y = quantized_update(x, adjacency, M, **rule)
        done = (y == x).all(axis=1)
        fixed += int(done.sum())
        x, y = x[~done], y[~done]
        z = quantized_update(y, adjacency, M, **rule)
        back = (z == x).all(axis=1)
        cycles += int(back.sum())
        x = z[~back]
        if len(x) == 0:
            break
    return fixed, cycles, len(x)


@pytest.mark.parametrize("graph", [ring(4), path(4)], ids=["ring4", "path4"])
def test_floor_rule_with_raw_levels_never_cycles(graph):
    assert outcome(graph) == (M**4, 0, 0)


def test_vector_averaging_cycles_on_the_ring_of_four():
    assert np.array_equal(quantized_update(np.array([0, 1, 11, 10]), ring(4), M, mean="vector"),
                          [1, 0, 10, 11])
    assert np.array_equal(quantized_update(np.array([1, 0, 10, 11]), ring(4), M, mean="vector"),
                          [0, 1, 11, 10])
    assert outcome(ring(4), mean="vector") == (M**4 - 2980, 2980, 0)  # docs/algorithms.md, "Quantized consensus"


def test_biased_rule_two_robots_swap_forever():
    two = np.array([[0, 1], [1, 0]])
    assert np.array_equal(quantized_update(np.array([0, 1]), two, M, rule="biased"), [1, 0])
    assert np.array_equal(quantized_update(np.array([1, 0]), two, M, rule="biased"), [0, 1])


@pytest.mark.parametrize(("bias", "reference"), [("floor", 79_808), ("ceil", 94_104)])
def test_biased_rule_cycles_on_the_ring_of_four(bias, reference):
    fixed, cycles, other = outcome(ring(4), rule="biased", bias=bias)
    assert other == 0 and fixed + cycles == M**4
    assert abs(cycles - reference) <= 0.001 * reference  # measured: exactly the reference


def test_floor_division_is_integer_not_float():
    # (1 + 2 + 2) // 3 = 1; a float mean of radians can be off by one level
    assert quantized_update(np.array([1, 2, 2]), np.ones((3, 3)) - np.eye(3), M).tolist() == [1, 1, 1]


def test_controller_commands_grid_headings_and_keeps_lonely_robots():
    rng = np.random.default_rng(2)
    n = 12
    pos = rng.uniform(0, 5, (n, 2))
    graph = disk_graph(pos, np.ones(n, dtype=bool), 2.0)
    q = 2 * np.pi / M
    for rule in ("floor", "biased"):
        for mean in ("raw", "vector"):
            ctrl = QuantizedHeading(rule=rule, mean=mean)
            ctrl.reset(n, rng)
            heading = rng.uniform(0, 2 * np.pi, n)
            for k in range(5):
                p = Perception(k=k, t=k, T=1.0, position=pos, heading=heading,
                               speed=np.zeros(n), alive=np.ones(n, dtype=bool), neighbours=graph,
                               task=TaskInfo(speed=0.8, heading_steps=M))
                cmd = ctrl.step(p)
                levels = cmd.heading / q
                assert np.array_equal(levels, np.round(levels))
                assert ((levels >= 0) & (levels < M)).all()
                heading = cmd.heading
            lonely = np.diff(graph.indptr) == 0
            start = np.round(np.mod(p.heading, 2 * np.pi) / q) % M
            assert np.array_equal(ctrl.levels[lonely], start[lonely])


def test_controller_needs_a_stepper():
    ctrl = QuantizedHeading()
    ctrl.reset(2, np.random.default_rng(0))
    p = Perception(k=0, t=0, T=1.0, position=np.zeros((2, 2)), heading=np.zeros(2),
                   speed=np.zeros(2), alive=np.ones(2, dtype=bool),
                   neighbours=disk_graph(np.zeros((2, 2)), np.ones(2, dtype=bool), 1.0))
    with pytest.raises(ValueError, match="heading_steps"):
        ctrl.step(p)
