"""Virtual-force deployment: the law's step against a per-robot reference, its obstacle push, and
the shipped world's coverage."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from sim2d import load_world, simulate
from sim2d.controllers import VirtualForces
from sim2d.sim.network import disk_graph
from sim2d.types import BlanketInfo, ObstacleView, Perception, TaskInfo

A = np.sqrt(3.0)
SQUARE = [(0.0, 0.0), (6.0, 0.0), (6.0, 6.0), (0.0, 6.0)]
TASK = TaskInfo(kind="blanket", blanket=BlanketInfo(region=tuple(SQUARE)), sensing_range=1.0)


def _team(seed: int, n: int) -> Perception:
    """n robots over the square, some of them outside it."""
    rng = np.random.default_rng(seed)
    pos = rng.uniform(-0.3, 6.3, (n, 2))
    alive = np.ones(n, dtype=bool)
    return Perception(k=0, t=0.0, T=1.0, position=pos, heading=rng.uniform(0, 2 * np.pi, n),
                      speed=np.zeros(n), alive=alive, neighbours=disk_graph(pos, alive, 2.0), task=TASK)


def _push(distance: float, reach: float, push: str) -> float:
    if distance >= reach:
        return 0.0
    return 1.0 / distance if push == "inverse" else reach - distance


def _reference_forces(p: Perception, i: int, push: str, gain: float) -> np.ndarray:
    """Robot i's step under the virtual forces (all weights 1), one neighbour and one edge at a time."""
    region = shapely.Polygon(SQUARE)
    force = np.zeros(2)
    for j in p.neighbours.indices[p.neighbours.indptr[i]:p.neighbours.indptr[i + 1]]:
        gap = p.sent_position[j] - p.position[i]
        d = np.hypot(*gap)
        force += ((d - A) if d > A else -_push(d, A, push)) * gap / d
    here = shapely.Point(p.position[i])
    edge = np.array(region.exterior.interpolate(region.exterior.project(here)).coords[0])
    delta = np.hypot(*(p.position[i] - edge))
    inward = (p.position[i] - edge) / delta
    force += (_push(delta, A / 2, push) if region.contains(here) else -(A / 2 + delta)) * inward
    return gain * force


@pytest.mark.parametrize("push", ["inverse", "linear"])
@pytest.mark.parametrize("seed", [0, 1])
def test_virtual_forces_match_a_per_robot_reference(seed, push):
    p = _team(seed, n=30)
    command = VirtualForces(push=push, gain=0.2).step(p)
    outside = 0
    for i in range(p.n):
        want = _reference_forces(p, i, push, 0.2)
        got = command.speed[i] * p.T * np.array([np.cos(command.heading[i]), np.sin(command.heading[i])])
        assert got == pytest.approx(want, abs=1e-9)
        outside += not shapely.Polygon(SQUARE).contains(shapely.Point(p.position[i]))
    assert outside > 0


def test_virtual_forces_cover_the_square_and_the_inverse_push_never_rests():
    runs = {push: simulate(load_world("blanket_vff", ["run.duration=100", f"controller.push={push}"]))
            for push in ("inverse", "linear")}
    for result in runs.values():
        assert result.metrics["covered_fraction"] > 0.999
    jitter = {push: np.hypot(*np.diff(r.trajectory.position[-20:], axis=0).T).max() for push, r in runs.items()}
    assert jitter["inverse"] > 2 * jitter["linear"]


def test_a_detected_obstacle_nearer_than_half_the_spacing_pushes_away():
    p = _team(2, n=1)
    p = Perception(**{**p.__dict__, "position": np.array([[3.0, 3.0]])})
    view = ObstacleView(("obstacle[0]",), lambda: (np.array([[[3.5, 3.0]]]), np.array([[0.5]])))
    for push, size in (("inverse", 1 / 0.5), ("linear", A / 2 - 0.5)):
        command = VirtualForces(push=push, gain=1.0).step(Perception(**{**p.__dict__, "obstacles": view}))
        assert command.speed[0] == pytest.approx(size)
        assert command.heading[0] == pytest.approx(np.pi)
