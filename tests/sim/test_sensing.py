"""Boundary sensing, and solid geometry (obstacles, corridor walls) in a physical run."""

from __future__ import annotations

import numpy as np
import pytest

from sim2d.sim.sensing import BoundarySensor
from sim2d.sim.simulation import simulate
from sim2d.world.geometry import corridor_walls
from tests.conftest import make_world


def test_boundary_sensor_reports_point_direction_distance_and_side():
    sensor = BoundarySensor([(0, 0), (0, 4), (-3, 8)], boundary_range=2.0)
    pos = np.array([[1.0, 1.0], [-1.0, 2.0], [5.0, 1.0], [0.5, 4.0], [1.0, 4.0]])
    view = sensor.view(pos, np.array([True, True, True, True, False]))
    assert view.detected.tolist() == [True, True, False, True, False]
    assert np.allclose(view.point[0], [0, 1]) and np.isclose(view.distance[0], 1.0)
    assert np.isclose(view.direction[0], np.pi / 2)
    assert view.side[:2].tolist() == [-1, 1]  # right of the direction of travel, then left
    # at the vertex (0, 4) the segment ahead gives the direction
    assert np.allclose(view.point[3], [0, 4])
    assert np.isclose(view.direction[3], np.arctan2(4, -3))
    assert np.isnan(view.point[2]).all() and view.side[2] == 0


def test_corridor_walls_are_parallel_to_the_axis():
    walls = corridor_walls(((0, 0), (10, 0)), 6.0)
    assert np.allclose(walls[:, :, 1], [[3, 3], [-3, -3]])


def test_physical_robots_stay_inside_a_corridor_and_out_of_obstacles(small_doc):
    small_doc["corridor"] = {"axis": [[-1, 1], [3, 1]], "width": 2.0}
    small_doc["obstacle"] = [{"polygon": [[2.6, 0.2], [3.2, 0.2], [3.2, 1.8], [2.6, 1.8]]}]
    small_doc["robots"].update(model="diff_drive", speed=0.8, v_max=0.8, count=4)
    small_doc["robots"]["deploy"] = {"poses": [[0, 0.5, 0.3], [0, 1.5, -0.3], [0.8, 1, 1.5],
                                               [1.2, 1.0, -1.5]]}
    small_doc["controller"] = {"name": "consensus", "rule": "vicsek"}
    small_doc["run"]["duration"] = 10.0
    traj = simulate(make_world(small_doc)).trajectory
    y = traj.position[:, :, 1]
    r = 0.15
    assert (y > -r).all() and (y < 2 + r).all()  # never through a wall (discs may touch it)
    x = traj.position[:, :, 0]
    assert (x < 2.6 - r + 0.02).all()  # stopped at the obstacle's face
    assert x.max() > 2.0  # and they did drive at it


@pytest.mark.parametrize("rule", ["jadbabaie", "vicsek"])
def test_consensus_world_runs_on_physical_robots(rule):
    from sim2d import load_world

    world = load_world("consensus_random_66", ["robots.model=diff_drive", "run.duration=10",
                                               f"controller.rule={rule}"])
    result = simulate(world)
    assert result.status == "ok"
    assert result.metrics["iterations_to_consensus"] is not None
    assert result.metrics["min_separation"] > -0.005
