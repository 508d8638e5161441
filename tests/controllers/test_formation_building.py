"""Formation building: the shapes' slots, the fit of a shape to a team, the law against a per-robot
reference, and the shipped wedge forming with and without a leader."""

from __future__ import annotations

import numpy as np
import pytest

from sim2d import load_world, shapes, simulate
from sim2d.controllers import FormationBuilding
from sim2d.sim.network import disk_graph
from sim2d.types import FormationInfo, Perception, TaskInfo

TASK = TaskInfo(kind="formation", speed=0.2, formation=FormationInfo(shape="wedge", spacing=1.5))


def _gaps(slot: np.ndarray) -> np.ndarray:
    d = np.hypot(*(slot[:, None] - slot[None]).transpose(2, 0, 1))
    return np.sort(d[d > 0])


@pytest.mark.parametrize("n", [1, 4, 7, 9])
def test_the_shapes_put_neighbours_spacing_apart_about_their_centroid(n):
    line, wedge, square = (shapes.slots(s, n, 1.5) for s in shapes.SHAPES)
    for slot in (line, wedge, square):
        assert slot.mean(axis=0) == pytest.approx(np.zeros(2), abs=1e-12)
        assert n == 1 or _gaps(slot)[0] == pytest.approx(1.5)
    assert np.ptp(line[:, 0]) == 0  # abreast
    if n >= 3:
        arm = wedge[1] - wedge[0]  # 45 degrees back on the left
        assert np.degrees(np.arctan2(arm[1], arm[0])) == pytest.approx(135.0)
        assert wedge[0, 0] == wedge[:, 0].max()  # robot 0 at the apex
    assert len(np.unique(square[:, 0])) == int(np.ceil(n / np.ceil(np.sqrt(n))))


def test_the_fit_finds_the_turn_and_the_move():
    slot = shapes.slots("square", 9, 1.0)
    centre, angle = np.array([3.0, -2.0]), 0.7
    points = centre + shapes.turned(slot, angle)
    got_centre, got_angle = shapes.fit(points, slot)
    assert got_centre == pytest.approx(centre) and got_angle == pytest.approx(angle)


def _team(seed: int, n: int = 12) -> Perception:
    rng = np.random.default_rng(seed)
    pos = rng.uniform(0, 6, (n, 2))
    alive = np.ones(n, dtype=bool)
    return Perception(k=0, t=0.0, T=1.0, position=pos, heading=rng.uniform(-np.pi, np.pi, n),
                      speed=np.zeros(n), alive=alive, neighbours=disk_graph(pos, alive, 2.5), task=TASK)


@pytest.mark.parametrize("leader", [False, True])
@pytest.mark.parametrize("seed", [0, 1])
def test_the_law_matches_a_per_robot_reference(seed, leader):
    p = _team(seed)
    slot = shapes.slots("wedge", p.n, 1.5)
    c = FormationBuilding(leader=leader)
    c.reset(p.n, np.random.default_rng(0))
    phi = p.heading.copy()
    centre = p.position - shapes.turned(slot, phi)
    for _ in range(3):
        command = c.step(p)
        new_phi, new_centre = phi.copy(), centre.copy()
        for i in range(p.n):
            heard = [i, *p.neighbours.indices[p.neighbours.indptr[i]:p.neighbours.indptr[i + 1]]]
            if not (leader and i == 0):
                new_phi[i] = np.angle(sum(np.exp(1j * phi[j]) for j in heard))
                new_centre[i] = sum(centre[j] for j in heard) / len(heard)
            else:
                new_centre[i] = p.position[0] - shapes.turned(slot[:1], phi[:1])[0]
            new_centre[i] += 0.2 * np.array([np.cos(new_phi[i]), np.sin(new_phi[i])])
            goal = new_centre[i] + shapes.turned(slot[i:i + 1], new_phi[i])[0]
            end = p.position[i] + command.speed[i] * np.array([np.cos(command.heading[i]),
                                                               np.sin(command.heading[i])])
            assert end == pytest.approx(goal, abs=1e-9)
        phi, centre = new_phi, new_centre


@pytest.mark.parametrize("model", ["ideal_unicycle", "diff_drive"])
def test_the_wedge_forms_and_with_a_leader_takes_the_leader_s_heading(model):
    world = [f"robots.model={model}"]
    free = simulate(load_world("formation_wedge", world))
    led = simulate(load_world("formation_wedge", [*world, "controller.leader=true"]))
    for result in (free, led):
        assert result.metrics["periods_to_form"] is not None
        assert result.metrics["heading_spread"] < 1e-6
    start = led.trajectory.heading[0, 0]
    assert abs(np.angle(np.exp(1j * (led.trajectory.heading[-1] - start)))).max() < 1e-6


def test_the_law_needs_a_formation_task():
    p = _team(0)
    c = FormationBuilding()
    c.reset(p.n, np.random.default_rng(0))
    with pytest.raises(ValueError, match="needs a formation task's"):
        c.step(Perception(**{**p.__dict__, "task": TaskInfo()}))
