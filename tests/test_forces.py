"""Virtual-force deployment: the law's step against a per-robot reference, its obstacle push, and
the shipped world's coverage."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from sim2d import load_world, simulate
from sim2d.controllers import VirtualForces
from sim2d.sim.network import disk_graph
from sim2d.types import ObstacleView, Perception, TaskInfo

A = np.sqrt(3.0)
SQUARE = [(0.0, 0.0), (6.0, 0.0), (6.0, 6.0), (0.0, 6.0)]
TASK = TaskInfo(kind="blanket", params={"region": SQUARE}, sensing_range=1.0)


def _team(seed: int, n: int) -> Perception:
    """n robots over the square, some of them outside it."""
    rng = np.random.default_rng(seed)
    pos = rng.uniform(-0.3, 6.3, (n, 2))
    alive = np.ones(n, dtype=bool)
    return Perception(k=0, t=0.0, T=1.0, position=pos, heading=rng.uniform(0, 2 * np.pi, n),
                      speed=np.zeros(n), alive=alive, neighbours=disk_graph(pos, alive, 2.0), task=TASK)


def _reference_forces(p: Perception, i: int, spacing: float, gain: float) -> np.ndarray:
    """Robot i's step under the virtual forces, one neighbour and one edge at a time."""
    region = shapely.Polygon(SQUARE)
    force = np.zeros(2)
    for j in p.neighbours.indices[p.neighbours.indptr[i]:p.neighbours.indptr[i + 1]]:
        gap = p.sent_position[j] - p.position[i]
        d = np.hypot(*gap)
        force += (d - spacing) * gap / d  # w_a = w_r = 1: one spring law either side of d_th
    here = shapely.Point(p.position[i])
    edge = np.array(region.exterior.interpolate(region.exterior.project(here)).coords[0])
    delta = np.hypot(*(p.position[i] - edge))
    inward = (p.position[i] - edge) / delta
    force += (max(0.0, spacing / 2 - delta) if region.contains(here) else -(spacing / 2 + delta)) * inward
    return gain * force


@pytest.mark.parametrize("seed", [0, 1])
def test_virtual_forces_match_a_per_robot_reference(seed):
    p = _team(seed, n=30)
    command = VirtualForces(gain=0.2).step(p)
    outside = 0
    for i in range(p.n):
        want = _reference_forces(p, i, A, 0.2)
        got = command.speed[i] * p.T * np.array([np.cos(command.heading[i]), np.sin(command.heading[i])])
        assert got == pytest.approx(want, abs=1e-9)
        outside += not shapely.Polygon(SQUARE).contains(shapely.Point(p.position[i]))
    assert outside > 0


def test_virtual_forces_cover_the_square_of_the_lattice_world():
    result = simulate(load_world("blanket_vff", ["run.duration=100"]))
    assert result.metrics["covered_fraction"] > 0.999
    assert result.metrics["periods_to_cover"] is not None


def test_a_detected_obstacle_nearer_than_half_the_spacing_pushes_away():
    p = _team(2, n=1)
    p = Perception(**{**p.__dict__, "position": np.array([[3.0, 3.0]])})
    view = ObstacleView(("obstacle[0]",), lambda: (np.array([[[3.5, 3.0]]]), np.array([[0.5]])))
    command = VirtualForces(gain=1.0).step(Perception(**{**p.__dict__, "obstacles": view}))
    assert command.speed[0] == pytest.approx(A / 2 - 0.5)
    assert command.heading[0] == pytest.approx(np.pi)
