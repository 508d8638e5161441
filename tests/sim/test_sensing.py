"""Boundary sensing, and solid geometry (obstacles, corridor walls) in a physical run."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from sim2d import load_world
from sim2d.sim.sensing import BoundarySensor, ObstacleSensor, nearest_on_lines
from sim2d.sim.simulation import simulate
from sim2d.world.geometry import WALL_RADIUS, corridor_walls, world_walls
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


def shapely_detections(sensor: ObstacleSensor, position: np.ndarray, alive: np.ndarray, ranges: float):
    """The obstacle detector's (point, distance) with shapely's nearest point of every shape for every
    robot (no bounding box first)."""
    n = len(position)
    point, distance = np.full((n, len(sensor.shapes), 2), np.nan), np.full((n, len(sensor.shapes)), np.nan)
    for s, (geom, thickness) in enumerate(sensor.shapes):
        nearest = shapely.get_coordinates(shapely.shortest_line(geom, shapely.points(position)))[::2]
        gap = position - nearest
        centre = np.hypot(gap[:, 0], gap[:, 1])
        surface = np.maximum(centre - thickness, 0.0)
        seen = alive & (surface <= ranges)
        toward = np.divide(gap, centre[:, None], out=np.zeros_like(gap), where=centre[:, None] > 0)
        on = nearest + toward * np.minimum(thickness, centre)[:, None]
        point[seen, s], distance[seen, s] = on[seen], surface[seen]
    return point, distance


@pytest.mark.parametrize("name", ["sweep_obstacle", "corridor_obstacles", "blanket_lloyd_office",
                                  "barrier_obstacle_field"])
def test_the_obstacle_detector_equals_shapely_for_every_robot(name):
    """The detector asks shapely only for robots the bounding box leaves within range: its points and
    distances equal shapely's for every robot, bit for bit, robots at R_s of a surface included."""
    world = load_world(name)
    walls = world_walls(world)
    sensor = ObstacleSensor(walls, 1.0)
    rng = np.random.default_rng(7)
    boxes = np.concatenate(sensor.boxes)
    (x0, y0), (x1, y1) = boxes[:, 0].min(axis=0), boxes[:, 1].max(axis=0)
    position = rng.uniform([x0 - 2, y0 - 2], [x1 + 2, y1 + 2], (4000, 2))
    # and on a 0.1 m grid: robots exactly as near two walls (a tie shapely breaks in its own order)
    position = np.vstack([position, np.round(rng.uniform([x0 - 2, y0 - 2], [x1 + 2, y1 + 2], (4000, 2)), 1)])
    # robots 1 m from each wall segment's surface, beside its first end
    ends = [np.asarray(line.coords)[:2] for geom, _ in sensor.shapes if geom.geom_type == "MultiLineString"
            for line in shapely.get_parts(geom)]
    for (ax, ay), (bx, by) in ends:
        normal = np.array([ay - by, bx - ax]) / np.hypot(bx - ax, by - ay)
        position = np.vstack([position, [ax, ay] + (1.0 + WALL_RADIUS) * normal])
    alive = rng.uniform(size=len(position)) < 0.9
    point, distance = sensor.view(position, alive).point, sensor.view(position, alive).distance
    want_point, want_distance = shapely_detections(sensor, position, alive, 1.0)
    assert point.tobytes() == want_point.tobytes() and distance.tobytes() == want_distance.tobytes()
    assert (~np.isnan(distance)).sum() > 50  # a test that detects something


def test_a_walls_nearest_points_are_shapelys_and_its_ties_are_left_to_shapely():
    """The compiled nearest points of a wall's segments equal GEOS's bit for bit wherever no two
    segments tie; on the diagonals of a box's corners they tie, and are flagged."""
    rng = np.random.default_rng(11)
    box = np.array([[(0, 0), (8, 0)], [(8, 0), (8, 8)], [(8, 8), (0, 8)], [(0, 8), (0, 0)]], dtype=float)
    chain = rng.uniform(-5, 5, (12, 2))
    for segments in (box, np.stack([chain[:-1], chain[1:]], axis=1), box[:1], np.array([[(1, 1), (1, 1)]])):
        geom = shapely.MultiLineString(list(segments))
        shapely.prepare(geom)
        position = np.vstack([rng.uniform(-6, 9, (5000, 2)), np.round(rng.uniform(-6, 9, (5000, 2)), 1),
                              segments[:, 0], segments[:, 1], 0.5 * (segments[:, 0] + segments[:, 1])])
        want = shapely.get_coordinates(shapely.shortest_line(geom, shapely.points(position)))[::2]
        point, tied = nearest_on_lines(segments, position)
        assert point[~tied].tobytes() == want[~tied].tobytes()
        assert tied.mean() < 0.05
    point, tied = nearest_on_lines(box, np.array([[1.0, 1.0], [3.0, 1.0], [np.nan, 1.0]]))
    assert tied.tolist() == [True, False, True] and point[1].tolist() == [3.0, 0.0]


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
