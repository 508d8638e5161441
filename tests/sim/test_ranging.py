"""The range sensor and the obstacle detector: analytic distances in a known room, against an
independent shapely construction, in a run's perception and trajectory, and their noise."""

from __future__ import annotations

import copy

import numpy as np
import pytest
import shapely

from sim2d.output.results import read_trajectory, write_run
from sim2d.sim.ranging import RangeSensor, ray_angles
from sim2d.sim.sensing import ObstacleSensor
from sim2d.sim.simulation import Simulation, simulate
from sim2d.world.geometry import WALL_RADIUS, Walls, polyline_segments
from tests.conftest import SMALL, make_world

W = WALL_RADIUS
BOX = np.array([[2.0, 2.0], [3.0, 2.0], [3.0, 2.5], [2.0, 2.5]])
ROOM = Walls(polyline_segments([(0, 0), (4, 0), (4, 3), (0, 3), (0, 0)]), ("arena",) * 4, (BOX,))


def _read(sensor: RangeSensor, position, heading, alive=None, present=None):
    n = len(position)
    alive = np.ones(n, bool) if alive is None else np.asarray(alive)
    present = np.ones(n, bool) if present is None else np.asarray(present)
    return sensor.read(np.asarray(position, float), np.asarray(heading, float), alive, present)


def test_ranges_in_a_known_room_equal_the_analytic_distances():
    sensor = RangeSensor(ROOM, 0.15, 4, 2 * np.pi, 10.0)
    got = _read(sensor, [[1.0, 1.0], [2.5, 1.0]], [0.0, 0.0])
    # rays at 0, 90, 180, 270 degrees: the other robot's disc, the walls' faces, the box's bottom
    assert np.allclose(got, [[2.5 - 0.15 - 1.0, 3 - 1 - W, 1 - W, 1 - W],
                             [4 - 2.5 - W, 2.0 - 1.0, 2.5 - 1.0 - 0.15, 1 - W]])
    diagonal = _read(sensor, [[1.0, 1.0]], [np.pi / 4])[0, 0]  # toward the box's corner (2, 2)
    assert np.isclose(diagonal, np.hypot(1.0, 1.0))
    corner = _read(sensor, [[3.5, 0.5]], [-np.pi / 4])[0, 0]  # into the corner: the two faces meet
    assert np.isclose(corner, np.sqrt(2) * (0.5 - W))
    stub = RangeSensor(Walls(np.array([[[0.0, 0.0], [1.0, 0.0]]]), ("wall",), ()), 0.15, 1, 0.1, 10.0)
    assert np.isclose(_read(stub, [[2.0, 0.0]], [np.pi])[0, 0], 1.0 - W)  # the wall's round end
    assert np.isclose(_read(stub, [[1.5, 0.5]], [-3 * np.pi / 4])[0, 0], np.hypot(0.5, 0.5) - W)


def test_a_ray_that_hits_nothing_reads_max_range_and_inside_reads_zero():
    sensor = RangeSensor(ROOM, 0.15, 1, 0.1, 0.5)
    assert _read(sensor, [[1.0, 1.0]], [0.0])[0, 0] == 0.5
    assert _read(sensor, [[2.5, 2.2]], [0.0])[0, 0] == 0.0  # inside the box
    assert _read(sensor, [[0.01, 1.0]], [np.pi / 2])[0, 0] == 0.0  # inside a wall
    short = RangeSensor(Walls(np.empty((0, 2, 2)), (), (np.array([[0, 0], [9, 0], [9, 9], [0, 9.0]]),)),
                        0.15, 3, 2 * np.pi, 0.2)
    assert (_read(short, [[4.5, 4.5]], [0.0]) == 0.0).all()  # deep inside a large obstacle


def test_the_dead_read_nothing_and_absent_robots_block_nothing():
    sensor = RangeSensor(ROOM, 0.15, 1, 0.1, 10.0)
    got = _read(sensor, [[1.0, 1.0], [2.0, 1.0]], [0.0, 0.0], alive=[True, False])
    assert np.isclose(got[0, 0], 1.0 - 0.15) and np.isnan(got[1]).all()  # a failed robot still blocks
    got = _read(sensor, [[1.0, 1.0], [2.0, 1.0]], [0.0, 0.0], alive=[True, False], present=[True, False])
    assert np.isclose(got[0, 0], 4 - 1 - W)


def test_a_field_of_view_spans_the_heading():
    assert np.allclose(ray_angles(3, np.pi / 2), [-np.pi / 4, 0, np.pi / 4])
    assert np.allclose(ray_angles(4, 2 * np.pi), [0, np.pi / 2, np.pi, 3 * np.pi / 2])
    assert ray_angles(1, 1.0).tolist() == [0.0]


@pytest.mark.parametrize(("rays", "fov", "reach"), [(16, 2 * np.pi, 5.0), (9, np.pi / 2, 5.0),
                                                    (1, 2 * np.pi, 5.0), (16, 2 * np.pi, 0.7)])
def test_ranges_equal_an_independent_shapely_construction(rays, fov, reach):
    rng = np.random.default_rng(3)
    position = np.column_stack([rng.uniform(0.2, 3.8, 12), rng.uniform(0.2, 2.8, 12)])
    heading = rng.uniform(-np.pi, np.pi, 12)
    sensor = RangeSensor(ROOM, 0.15, rays, fov, reach)
    got = _read(sensor, position, heading)
    walls = shapely.union_all([shapely.LineString(s).buffer(W, quad_segs=256) for s in ROOM.segments])
    for i in range(12):
        discs = [shapely.Point(p).buffer(0.15, quad_segs=256) for j, p in enumerate(position) if j != i]
        solid = shapely.union_all([walls, shapely.Polygon(BOX), *discs])
        origin = shapely.Point(position[i])
        for a, angle in enumerate(heading[i] + sensor.angles):
            end = position[i] + reach * np.array([np.cos(angle), np.sin(angle)])
            ray = shapely.LineString([position[i], end])
            if solid.contains(origin):
                expected = 0.0
            else:
                hit = ray.intersection(solid)
                expected = reach if hit.is_empty else origin.distance(hit)
            assert abs(got[i, a] - expected) < 1e-4, (i, a)


def test_the_obstacle_detector_reports_each_shape_in_range():
    view = ObstacleSensor(ROOM, 1.0).view(np.array([[2.5, 1.5], [0.5, 0.5], [2.5, 2.2]]),
                                           np.array([True, True, True]))
    assert view.keys == ("obstacle[0]", "arena")
    assert np.allclose(view.point[0, 0], [2.5, 2.0]) and np.isclose(view.distance[0, 0], 0.5)
    assert np.isnan(view.point[0, 1]).all()  # the nearest wall face is 1.475 m away
    assert np.allclose(view.distance[1], [np.nan, 0.5 - W], equal_nan=True)
    assert np.allclose(view.point[1, 1], [0.5, W]) or np.allclose(view.point[1, 1], [W, 0.5])
    assert view.distance[2, 0] == 0.0  # inside the box
    point, distance = view.nearest()
    assert np.allclose(distance, [0.5, 0.5 - W, 0.0])
    assert np.allclose(point[0], [2.5, 2.0])


def _sensing_doc(**sensor):
    doc = copy.deepcopy(SMALL)
    doc["arena"] = {"min": [-1, -1], "max": [3, 3]}
    doc["obstacle"] = [{"polygon": [[2.2, 2.2], [2.6, 2.2], [2.6, 2.6], [2.2, 2.6]]}]
    doc["robots"]["range_sensor"] = {"rays": 8, "max_range": 2.0, **sensor}
    doc["robots"]["sensing_range"] = 1.5
    return doc


def test_a_run_perceives_ranges_and_obstacles_and_records_the_ranges(tmp_path):
    world = make_world(_sensing_doc())
    sim = Simulation(world)
    obs = sim.reset()
    p = obs.perception
    assert p.ranges.shape == (5, 8) and p.obstacles.keys == ("obstacle[0]", "arena")
    seen = ~np.isnan(p.obstacles.distance)
    assert (p.obstacles.distance[seen] <= 1.5).all()
    result = simulate(world)
    traj = result.trajectory
    assert traj.ranges.shape == (traj.periods + 1, 5, 8) and traj.ranges.dtype == np.float32
    assert np.array_equal(traj.ranges[0], p.ranges.astype(np.float32))
    assert (traj.ranges >= 0).all() and (traj.ranges <= 2.0).all()
    write_run(result, tmp_path / "run")
    assert np.array_equal(read_trajectory(tmp_path / "run").ranges, traj.ranges)


def test_range_noise_is_seeded_and_has_its_spread():
    clean = simulate(make_world(_sensing_doc())).trajectory.ranges
    noisy = simulate(make_world(_sensing_doc(noise=0.02))).trajectory.ranges
    again = simulate(make_world(_sensing_doc(noise=0.02))).trajectory.ranges
    doc = _sensing_doc(noise=0.02)
    doc["run"]["seed"] = 1
    other = simulate(make_world(doc)).trajectory.ranges
    assert np.array_equal(noisy, again) and not np.array_equal(noisy, other)
    inside = (clean > 0.1) & (clean < 1.9)  # away from the clipping at 0 and max_range
    error = (noisy - clean)[inside]
    assert abs(error.std() - 0.02) < 0.003 and abs(error.mean()) < 0.003
    # the noise has its own generator: deployment, network and controller draw as before
    assert np.array_equal(simulate(make_world(_sensing_doc(noise=0.02))).trajectory.position,
                          simulate(make_world(_sensing_doc())).trajectory.position)


@pytest.mark.parametrize("key", ["rays", "max_range"])
def test_a_range_sensor_needs_its_keys(key):
    doc = _sensing_doc()
    del doc["robots"]["range_sensor"][key]
    with pytest.raises(ValueError, match=rf"robots\.range_sensor\.{key}: missing required key"):
        make_world(doc)
