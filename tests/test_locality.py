"""Decentralized means local: a robot no message can reach does not change i's command."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.sparse.csgraph import shortest_path

from sim2d import controllers
from sim2d.sim.network import disk_graph
from sim2d.sim.sensing import BoundarySensor
from sim2d.types import Perception, TaskInfo

# every shipped controller, with parameter sets that exercise each of its branches
CASES = {
    "consensus": [{"rule": "jadbabaie"}, {"rule": "vicsek"}, {"laziness": 0.3},
                  {"weights": "cosine"}, {"weights": "cosine", "rule": "vicsek", "laziness": 0.1}],
    "quantized": [{"rule": "floor"}, {"rule": "floor", "mean": "vector"},
                  {"rule": "biased", "bias": "ceil"}, {"rule": "biased", "mean": "vector"}],
    "sweep": [{"spacing": 1.0, "sweep_speed": 0.05},
              {"spacing": 1.0, "sweep_speed": 0.05, "weights": "boundary"},
              {"spacing": 1.0, "sweep_speed": 0.05, "weights": "cosine"},
              {"spacing": 1.0, "sweep_speed": 0.05, "boundary_rule": "as_written"}],
    "barrier": [{"gain": 0.5}, {"gain": 1.0}],
    "corridor": [{"sweep_speed": 0.05}, {"sweep_speed": 0.05, "weights": "cosine"}],
}
SENSOR = BoundarySensor([(0.0, -20.0), (0.0, 20.0)], boundary_range=1.5)
TASK = TaskInfo(speed=0.1, heading_steps=20, landmarks=((0.0, 0.0), (8.0, 0.0)),
                boundary_side="right", corridor_axis=((0.0, 4.0), (8.0, 4.0)), corridor_width=8.0)


def reach(controller) -> int:
    """Hops a message can bring: neighbours, and their neighbour lists when the message has them."""
    return 2 if "neighbours" in controller.message else 1


def test_every_controller_has_locality_cases():
    assert sorted(CASES) == controllers.CONTROLLERS.names()


def perception(pos, heading, speed, graph) -> Perception:
    """Robot i's row: its own state and its own boundary sensor; the graph held fixed."""
    alive = np.ones(len(heading), dtype=bool)
    return Perception(k=0, t=0.0, T=0.5, position=pos, heading=heading, speed=speed,
                      alive=alive, neighbours=graph, boundary=SENSOR.view(pos, alive), task=TASK)


@pytest.mark.parametrize(("name", "params"),
                         [(n, p) for n, ps in CASES.items() for p in ps])
def test_far_robots_do_not_change_a_command(name, params):
    rng = np.random.default_rng(5)
    n = 40
    pos = rng.uniform(0, 8, (n, 2))
    heading = rng.uniform(0, np.pi, n)
    speed = rng.uniform(0, 0.5, n)
    graph = disk_graph(pos, np.ones(n, dtype=bool), 1.5)
    hops = shortest_path(graph, unweighted=True)
    cls = controllers.CONTROLLERS.get(name)
    checked = reached = 0
    hop_limit = reach(cls(**params))
    for i in range(n):
        far = np.flatnonzero(hops[i] > hop_limit)
        if len(far) == 0:
            continue
        base = cls(**params)
        base.reset(n, np.random.default_rng(0))
        before = base.step(perception(pos, heading, speed, graph))
        h2, s2, p2 = heading.copy(), speed.copy(), pos.copy()
        h2[far] = rng.uniform(0, np.pi, len(far))
        s2[far] += 1.0
        p2[far] += rng.normal(0, 0.01, (len(far), 2))
        changed = cls(**params)
        changed.reset(n, np.random.default_rng(0))
        after = changed.step(perception(p2, h2, s2, graph))
        assert after.speed[i] == before.speed[i]
        assert after.heading[i] == before.heading[i]
        near = np.flatnonzero(hops[i] == 1)
        checked += 1
        if len(near):  # and the check has teeth: neighbours' changes do reach robots
            h3, p3 = heading.copy(), pos.copy()
            h3[near] += 1.0
            p3[near] += 0.3
            moved = cls(**params)
            moved.reset(n, np.random.default_rng(0))
            reached += moved.step(perception(p3, h3, speed, graph)).heading[i] != before.heading[i]
    assert checked > 10
    assert reached > checked // 2
