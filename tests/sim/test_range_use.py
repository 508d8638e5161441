"""The range sensor in use: the scan's surfaces, the safety layer from readings alone, and `[avoid]`."""

from __future__ import annotations

import numpy as np
import pytest

from sim2d.sim.avoid import AvoidLayer
from sim2d.sim.ranging import ray_angles, scan_surfaces
from sim2d.sim.simulation import Batch, simulate
from sim2d.types import Command, Perception
from sim2d.world.loading import WorldError, load_world
from tests.conftest import make_world
from tests.sim.test_safety import BOX, CLEARANCE, _doc

R = 0.15
RANGES = ["safety.obstacles=ranges", "robots.range_sensor.rays=16", "robots.range_sensor.max_range=2.0"]


def _face_scan(x: float, rays: int = 16) -> tuple[np.ndarray, np.ndarray]:
    """The readings of a robot at the origin, heading 0, of a wall x = `x` (its rays hitting it)."""
    angles = ray_angles(rays, 2 * np.pi)
    with np.errstate(divide="ignore"):
        reading = np.where(np.cos(angles) > 1e-9, x / np.cos(angles), 2.0)
    return angles, np.minimum(reading, 2.0)[None]


def test_a_flat_face_between_rays_is_seen_where_it_is():
    angles, reading = _face_scan(0.4)
    point, distance = scan_surfaces(np.zeros((1, 2)), np.zeros(1), reading, angles, 2.0, R, True)
    seen = point[0][~np.isnan(point[0, :, 0])]
    assert np.allclose(seen[:, 0], 0.4)  # every point on the face
    assert np.nanmin(distance) == pytest.approx(0.4, abs=1e-12)  # its nearest: the perpendicular's foot
    assert np.array_equal(np.isnan(distance), np.isnan(point[..., 0]))


def test_hits_farther_apart_than_a_diameter_stay_points():
    angles = ray_angles(4, 2 * np.pi)  # 90 degrees apart
    reading = np.array([[0.5, 0.5, 2.0, 2.0]])
    _, distance = scan_surfaces(np.zeros((1, 2)), np.zeros(1), reading, angles, 2.0, R, True)
    assert np.allclose(np.sort(distance[~np.isnan(distance)]), [0.5, 0.5])  # two hits 0.71 m apart: no chord


@pytest.mark.parametrize("model", ["ideal_unicycle", "diff_drive"])
def test_a_robot_that_knows_the_box_only_by_its_rays_stops_at_its_clearance(model):
    doc = _doc([[0, 0.1, 0]], model=model, **BOX)
    doc["robots"]["range_sensor"] = {"rays": 16, "max_range": 2.0}
    doc["safety"]["obstacles"] = "ranges"
    result = simulate(make_world(doc))
    assert CLEARANCE - 1e-9 <= result.metrics["min_clearance"] < CLEARANCE + 0.01
    assert result.metrics["obstacle_violations"] == 0


OBSTACLE_WORLDS = ["barrier_obstacle", "corridor_obstacles", "sweep_obstacle", "corridor_warehouse_aisle"]


@pytest.mark.slow
@pytest.mark.parametrize("first", [1000, 1025])
@pytest.mark.parametrize("name", OBSTACLE_WORLDS)
def test_the_range_safety_layer_keeps_the_obstacle_worlds_clear_over_unseen_seeds(name, first):
    """50 seeds no test or golden uses, in two lockstep halves; docs/algorithms.md, "Safety" measures the
    office map too."""
    results = Batch(load_world(name, RANGES), seeds=range(first, first + 25)).run()
    assert [r.status for r in results] == ["ok"] * 25
    assert [r.metrics["obstacle_violations"] for r in results] == [0] * 25
    assert min(r.metrics["min_clearance"] for r in results) > 0.0


def _perceive(position, heading, ranges, n):
    return Perception(k=0, t=0.0, T=0.5, position=position, heading=heading, speed=np.zeros(n),
                      alive=np.ones(n, bool), neighbours=None, ranges=ranges)


def test_avoid_turns_a_robot_along_the_face_it_drives_at_and_slows_it():
    angles, reading = _face_scan(0.4)
    layer = AvoidLayer(0.6, R, (angles, 2.0, True), v_max=0.5)
    p = _perceive(np.zeros((1, 2)), np.zeros(1), reading, 1)
    out = layer.steer(Command(np.array([2.0]), heading=np.array([0.1])), p)
    a = (0.6 - (0.4 - R)) / 0.6
    assert out.heading[0] == pytest.approx(0.1 + a * (-0.5 * np.pi - 0.1))  # towards the tangent, face on its left
    assert out.speed[0] == pytest.approx(0.5 * (1 - a))  # v_max, cut by the closing part
    rate = layer.steer(Command(np.array([0.3]), turn_rate=np.array([0.4])), p)
    direction = 0.5 * 0.5 * 0.4
    assert rate.turn_rate[0] == pytest.approx(0.4 + 2 * a * (-0.5 * np.pi - direction) / 0.5)
    clear = Command(np.array([0.3]), heading=np.array([0.1]))
    nothing = layer.steer(clear, _perceive(np.zeros((1, 2)), np.zeros(1), np.full((1, 16), 2.0), 1))
    assert nothing is clear
    away = layer.steer(Command(np.array([0.3]), heading=np.array([np.pi])), p)  # commanded away: not turned,
    assert away.heading[0] == np.pi and away.speed[0] == pytest.approx(0.3 * (1 - a))  # slowed while it turns
    backing = layer.steer(Command(np.array([0.3]), heading=np.array([np.pi])),
                          _perceive(np.zeros((1, 2)), np.array([np.pi]), np.roll(reading, 8, axis=1), 1))  # facing away
    assert backing.heading[0] == np.pi and backing.speed[0] == 0.3


def test_a_robots_avoided_command_depends_only_on_its_own_readings():
    rng = np.random.default_rng(0)
    n = 8
    angles = ray_angles(16, 2 * np.pi)
    layer = AvoidLayer(0.8, R, (angles, 2.0, True), v_max=None)
    position, heading = rng.uniform(0, 5, (n, 2)), rng.uniform(-np.pi, np.pi, n)
    ranges = rng.uniform(0.2, 2.0, (n, 16)).astype(np.float32)
    command = Command(np.full(n, 0.4), heading=rng.uniform(-np.pi, np.pi, n))
    before = layer.steer(command, _perceive(position, heading, ranges, n))
    for j in range(n):  # another robot's readings, place and heading change nothing of robot i's
        moved, turned, read = position.copy(), heading.copy(), ranges.copy()
        moved[j] += 1.0
        turned[j] += 0.5
        read[j] = rng.uniform(0.2, 2.0, 16)
        after = layer.steer(command, _perceive(moved, turned, read, n))
        others = np.arange(n) != j
        assert np.array_equal(after.speed[others], before.speed[others]), j
        assert np.array_equal(after.heading[others], before.heading[others]), j


def test_the_obstacle_field_is_crossed_by_rays_alone():
    world = load_world("barrier_obstacle_field")
    assert world.safety is None and world.avoid is not None
    results = Batch(world, seeds=range(2000, 2006)).run()
    for r in results:
        assert r.metrics["periods_to_form"] is not None
        assert r.metrics["obstacle_violations"] == 0
    without = simulate(load_world("barrier_obstacle_field", ["run.seed=2000"]).model_copy(update={"avoid": None}))
    assert without.metrics["min_clearance"] < 0  # the field is in the way: robots drive into it


def test_range_safety_without_a_range_sensor_is_an_error_naming_the_key():
    with pytest.raises(WorldError, match=r"safety\.obstacles: 'ranges' needs a \[robots\.range_sensor\]"):
        load_world("barrier_landmarks", ["safety.obstacles=ranges", "safety.clearance=0.05"])


def test_avoid_without_a_range_sensor_is_an_error_naming_it():
    doc = _doc([[0, 0.1, 0]], **BOX)
    doc["avoid"] = {"distance": 0.5}
    with pytest.raises(WorldError, match=r"avoid: steers by range readings"):
        make_world(doc)


def test_a_robot_reading_zero_from_inside_an_obstacle_sees_a_surface_at_its_centre():
    angles = ray_angles(8, 2 * np.pi)
    point, distance = scan_surfaces(np.array([[1.0, 2.0]]), np.zeros(1), np.zeros((1, 8)), angles, 2.0, R,
                                    True)
    assert np.array_equal(distance[~np.isnan(distance)], np.zeros(8))  # every segment: zero length, no NaN
    assert np.allclose(point[0][~np.isnan(point[0, :, 0])], [1.0, 2.0])
