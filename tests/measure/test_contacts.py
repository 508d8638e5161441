"""Contacts are measured as they happen: at every physics step for robots in the physics, along the
straight paths of ideal robots, never only at the per-period samples."""

from __future__ import annotations

import copy
import gc
import weakref

import numpy as np
import pymunk
import pytest
import shapely
from pymunk import batch

from sim2d.chipmunk import ContactWatch
from sim2d.measure.contacts import Clearance
from sim2d.measure.separation import sampled_separation, swept_separation
from sim2d.robots.diff_drive import DiffDrive
from sim2d.sim.simulation import simulate
from sim2d.sim.space import build_space
from sim2d.types import VIOLATION_DEPTH, Command, RobotSpec
from sim2d.world.geometry import Walls, world_walls
from sim2d.world.loading import load_world
from tests.conftest import SMALL, make_world

R = 0.15


def _posed(poses, **sections):
    doc = copy.deepcopy(SMALL)
    doc.update(sections)
    doc["robots"]["count"] = len(poses)
    doc["robots"]["deploy"] = {"poses": poses}
    doc["controller"] = {"name": "faulty:Straight"}
    return doc


def test_ideal_robots_passing_through_each_other_between_samples_are_caught():
    # two robots 1 m apart swap places within one period: the samples show them 1 m apart
    position = np.array([[[0.0, 0.0], [1.0, 0.0]], [[1.0, 0.0], [0.0, 0.0]]])
    assert np.isclose(sampled_separation(position, R), 1.0 - 2 * R)
    assert np.isclose(swept_separation(position, R), -2 * R)
    passing = np.array([[[0.0, 0.0], [1.0, 0.5]], [[1.0, 0.0], [0.0, 0.5]]])  # pass 0.5 m apart
    assert np.isclose(swept_separation(passing, R), 0.5 - 2 * R)


@pytest.mark.parametrize("layout", ["random", "lattice", "clustered", "two on one spot", "two robots"])
def test_the_nearest_pair_is_the_least_nearest_neighbour_distance_of_every_robot(layout):
    """`_nearest` (a bound from some robots' nearest neighbours, then the tree's distances within it)
    against the k-d tree's nearest neighbour of every robot: the same distance, bit for bit; and a
    team of mixed radii's separation against all pairs."""
    from scipy.spatial import cKDTree

    from sim2d.measure.separation import SAMPLED, _nearest

    rng = np.random.default_rng(5)
    n = 3 * SAMPLED
    grid = np.arange(111) * 1.5
    points = {"random": rng.uniform(0, 120, (n, 2)),
              "lattice": np.stack(np.meshgrid(grid, grid), -1).reshape(-1, 2) + rng.normal(0, 1e-4, (111**2, 2)),
              "clustered": rng.normal(0, 1, (n, 2)) * rng.choice([0.01, 10.0], (n, 1)),
              "two on one spot": rng.uniform(0, 120, (n, 2)),
              "two robots": np.array([[0.0, 0.0], [3.0, 4.0]])}[layout]
    if layout == "two on one spot":
        points[n // 3] = points[2 * n // 3]
    assert _nearest(points)[0] == cKDTree(points).query(points, k=2)[0][:, 1].min()
    some = points[:1500]
    radius = rng.uniform(0.1, 0.3, len(some))
    i, j = np.triu_indices(len(some), 1)
    gap = np.hypot(*(some[i] - some[j]).T) - radius[i] - radius[j]
    assert np.isclose(sampled_separation(some[None], radius), gap.min(), rtol=0, atol=1e-12)


def test_swept_separation_of_a_large_team_equals_all_pairs():
    rng = np.random.default_rng(1)
    start = rng.uniform(0, 10, size=(80, 2))  # 80 robots: more pairs than the dense path takes
    position = np.stack([start, start + rng.normal(0, 0.8, (80, 2)), start + rng.normal(0, 1.6, (80, 2))])
    i, j = np.triu_indices(80, 1)
    rel = position[:-1, i] - position[:-1, j]
    drift = position[1:, i] - position[1:, j] - rel
    t = np.clip(-np.sum(rel * drift, -1) / np.sum(drift * drift, -1), 0, 1)
    brute = np.hypot(*(rel + t[..., None] * drift).transpose(2, 0, 1)).min() - 2 * R
    assert np.isclose(swept_separation(position, R), brute, rtol=0, atol=1e-12)
    assert swept_separation(position, R) < sampled_separation(position, R)


@pytest.mark.parametrize("layout", ["random", "clustered", "lattice", "two far apart", "on one spot",
                                    "two meet"])
def test_swept_separation_takes_the_least_of_every_pair_bit_for_bit(layout):
    """A large team's swept separation (its pairs found by the cell list, each within a near pair's
    distance plus both robots' travel) against `_closest` of every pair: the same number, bit for
    bit, one radius and mixed."""
    from sim2d.measure.separation import _closest, _mixed_swept

    rng = np.random.default_rng(8)
    n = {"two far apart": 2, "lattice": 144}.get(layout, 150)
    grid = np.stack(np.meshgrid(np.arange(12), np.arange(12)), -1).reshape(-1, 2) * 1.2  # standing still
    # 1.2 m apart in cells 1.1 m wide (the team's mean spacing): the cells are made again
    start = {"random": rng.uniform(0, 30, (n, 2)),
             "clustered": rng.normal(0, 1, (n, 2)) * rng.choice([0.01, 10.0], (n, 1)),
             "lattice": grid + rng.normal(0, 1e-4, grid.shape),
             "two far apart": np.array([[0.0, 0.0], [30.0, 40.0]]),
             "on one spot": np.zeros((n, 2)),
             "two meet": rng.uniform(0, 30, (n, 2))}[layout]
    pace = rng.choice([0.0, 0.3, 1.0, 4.0], (1, n, 1))  # robots standing, slow and fast
    steps = rng.normal(0, 0.3, (4, n, 2)) * pace * (layout not in ("lattice", "two meet"))
    if layout == "two meet":  # 12 m apart, they pass 1 cm apart: only their two travels together reach
        start[:2] = [[-20.0, 15.0], [-8.0, 15.01]]
        steps[0, :2] = [[8.0, 0.0], [-8.0, 0.0]]
    position = np.cumsum(np.concatenate([start[None], steps]), axis=0)
    i, j = np.triu_indices(n, 1)
    rel = position[:-1, i] - position[:-1, j]
    closest = _closest(rel, position[1:, i] - position[1:, j] - rel)
    if n * n > 4096:
        assert swept_separation(position, R) == float(closest.min()) - 2 * R
    radius = rng.uniform(0.1, 0.3, n)
    assert _mixed_swept(position, radius) == float((closest - (radius[i] + radius[j])).min())


@pytest.mark.parametrize("name", ["sweep_line", "corridor_obstacles", "blanket_lloyd_office",
                                  "barrier_obstacle_field"])
def test_the_sampled_clearance_is_the_least_of_every_samples(name):
    """`Clearance.sampled` measures with shapely only the samples its boxes leave in the running: the
    same number as every sample's distance, bit for bit (random walks, dead robots, mixed radii)."""
    walls = world_walls(load_world(name))
    shapes = [(geom, thickness) for _, geom, thickness in walls.shapes()]
    rng = np.random.default_rng(3)
    boxes = np.array([shapely.bounds(geom) for geom, _ in shapes])
    low, high = boxes[:, :2].min(axis=0), boxes[:, 2:].max(axis=0)
    for radius in (0.15, rng.uniform(0.1, 0.4, 12)):
        clear = Clearance(shapes, radius)
        for _ in range(20):
            position = rng.uniform(low - 1, high + 1, (1, 12, 2)) + np.cumsum(rng.normal(0, 0.2, (60, 12, 2)), 0)
            alive = rng.uniform(size=(60, 12)) < 0.9
            k, i = np.nonzero(alive)
            every = float(clear.of(shapely.points(position[k, i]), i).min())
            assert clear.sampled(position, alive) == every


def _swept_by_every_path(clear, position, alive, substeps):
    """`Clearance.swept` measuring every path with shapely, and the points inside each violating path
    one path at a time: the reference its bounding boxes must equal."""
    start, end = (position[:-1], position[1:]) if len(position) > 1 else (position, position)
    k, i = np.nonzero(alive[:-1] if len(position) > 1 else alive)
    a, b = start[k, i], end[k, i]
    moved = np.hypot(*(b - a).T) > 1e-9
    nearest = clear.of(np.where(moved, shapely.linestrings(np.stack([a, b], axis=1)), shapely.points(a)), i)
    violations = 0
    for p in np.flatnonzero(nearest < -VIOLATION_DEPTH):
        t = np.arange(1, substeps + 1)[:, None] / substeps
        violations += int((clear.of(shapely.points(a[p] + t * (b[p] - a[p])), i[p]) < -VIOLATION_DEPTH).sum())
    return float(nearest.min()), violations


@pytest.mark.parametrize("name", ["sweep_line", "corridor_obstacles", "blanket_lloyd_office",
                                  "barrier_obstacle_field"])
def test_the_swept_clearance_and_violations_are_those_of_every_path(name):
    """`Clearance.swept` measures with shapely only the paths its boxes leave in the running: the same
    least clearance and violations as every path measured, bit for bit (random walks into and
    through the obstacles, robots standing still, dead robots, mixed radii, one period)."""
    walls = world_walls(load_world(name))
    shapes = [(geom, thickness) for _, geom, thickness in walls.shapes()]
    rng = np.random.default_rng(4)
    boxes = np.array([shapely.bounds(geom) for geom, _ in shapes])
    low, high = boxes[:, :2].min(axis=0), boxes[:, 2:].max(axis=0)
    deep = 0
    for radius in (0.15, rng.uniform(0.1, 0.4, 12)):
        clear = Clearance(shapes, radius)
        for periods in (1, 2, 40, 40, 40):
            steps = rng.normal(0, 0.4, (periods, 12, 2)) * (rng.uniform(size=(periods, 12, 1)) < 0.8)
            position = rng.uniform(low - 1, high + 1, (1, 12, 2)) + np.cumsum(steps, 0)
            alive = rng.uniform(size=(periods, 12)) < 0.9
            got = clear.swept(position, alive, 6)
            assert got == _swept_by_every_path(clear, position, alive, 6)
            deep += got[1] > 0
    assert deep  # some paths went through a shape


def test_an_ideal_robot_driving_through_an_obstacle_counts_its_violations():
    doc = _posed([[0.0, 0.0, 0.0]], obstacle=[{"polygon": [[1.0, -0.5], [1.4, -0.5], [1.4, 0.5], [1.0, 0.5]]}])
    doc["robots"].update(speed=0.5)
    doc["run"] = {"duration": 4.0, "control_period": 1.0, "physics_dt": 0.1}
    result = simulate(make_world(doc))
    x = result.trajectory.position[:, 0, 0]
    assert np.allclose(x, [0, 0.5, 1.0, 1.5, 2.0])  # straight through it: ideal robots touch nothing
    assert result.metrics["min_clearance"] <= -R  # its centre went in
    # overlap beyond 1 cm while the disc's front is past x = 1.01 and its back before x = 1.39
    steps = np.arange(1, 41) * 0.05  # positions after each physics step of 0.1 s
    assert result.metrics["obstacle_violations"] == int(((steps > 1.0 - R + VIOLATION_DEPTH)
                                                         & (steps < 1.4 + R - VIOLATION_DEPTH)).sum())


def test_physical_overlaps_are_the_deepest_of_every_physics_step():
    # a crowd pushing together, with a frame recorded after every physics step to compare against
    world = load_world("consensus_random_66", ["robots.model=diff_drive", "robots.speed=0.8",
                                               "robots.v_max=0.8", "run.duration=6",
                                               "run.frame_period=0.016666666666666666"])
    result = simulate(world)
    traj = result.trajectory
    every_step = sampled_separation(traj.frame_position, world.robots.radius)
    per_period = sampled_separation(traj.position, world.robots.radius)
    assert every_step < per_period  # the samples miss the deepest moments
    assert np.isclose(result.metrics["min_separation"], every_step, rtol=0, atol=1e-9)
    samples = world.run.samples  # each period's deepest contact is its deepest physics step
    for k, touched in enumerate(traj.contact_separation):
        steps = traj.frame_position[k * samples + 1:(k + 1) * samples + 1]
        assert np.isclose(touched, sampled_separation(steps, world.robots.radius), rtol=0, atol=1e-9)


def test_a_robot_pushing_a_wall_is_measured_as_deep_as_it_sinks():
    doc = _posed([[0.0, 0.0, 0.0]], arena={"min": [-5, -2], "max": [2, 2]})
    doc["run"] = {"duration": 4.0, "control_period": 1.0}
    doc["robots"].update(model="diff_drive", speed=1.0, v_max=1.0)
    result = simulate(make_world(doc))
    depth = 2.0 - R - 0.025 - result.trajectory.position[-1, 0, 0]  # about -3.2 mm: pushed in
    assert depth < -0.002
    # deepest at the impact, which the samples never see: at most one step of travel in
    assert -1.0 / 60 - 1e-3 < result.metrics["min_clearance"] < depth - 0.003
    assert result.metrics["obstacle_violations"] == 0  # within VIOLATION_DEPTH
    deep = copy.deepcopy(doc)  # a drive that regains 2.2 m/s each step sinks 7.4 cm deep, the most allowed
    deep["robots"].update(speed=2.2, v_max=2.2, wheel_speed_max=1000.0, accel_max=1000.0)
    result = simulate(make_world(deep))
    assert result.metrics["min_clearance"] < -0.07
    assert result.metrics["obstacle_violations"] > 60  # every step of pushing, for seconds


def _batch_api_deepest(space: pymunk.Space) -> tuple[float, float, int]:
    """(separation, clearance, violations) of the step just made, from pymunk's batch API: the
    arbiters touching now (a count above 0) and their depths (`cpArbiterGetDepth`, as the watch)."""
    fields = (batch.ArbiterFields.BODY_A_ID | batch.ArbiterFields.BODY_B_ID
              | batch.ArbiterFields.CONTACT_COUNT | batch.ArbiterFields.DISTANCE_1
              | batch.ArbiterFields.DISTANCE_2)
    buffer = batch.Buffer()
    batch.get_space_arbiters(space, fields, buffer)
    ids = np.frombuffer(buffer.int_buf(), dtype=np.uintp).reshape(-1, 3)
    distance = np.frombuffer(buffer.float_buf(), dtype=np.float64).reshape(-1, 2)
    touching = ids[:, 2] > 0
    depth = np.where(ids[:, 2] == 2, distance.min(axis=1), distance[:, 0])[touching]
    static = space.static_body.id
    walled = ((ids[:, 0] == static) | (ids[:, 1] == static))[touching]
    return (float(depth[~walled].min()) if (~walled).any() else np.inf,
            float(depth[walled].min()) if walled.any() else np.inf,
            int((depth[walled] < -VIOLATION_DEPTH).sum()))


def test_the_contact_watch_sees_every_step_what_pymunk_reports_and_lives_with_its_space():
    """ContactWatch is a compiled callback of its own (sim2d/chipmunk.py): on a crowd pressed
    into a wall, every physics step it must report, to the bit, what pymunk's batch API gives for
    the step's arbiters, and to 1e-12 m what pymunk's public `on_collision` pre-solve callback
    computes from `Arbiter.contact_point_set`; the space, not the caller, keeps it alive."""
    box = np.array([[[-1.0, -1.0], [1.0, -1.0]], [[1.0, -1.0], [1.0, 1.0]],
                    [[1.0, 1.0], [-1.0, 1.0]], [[-1.0, 1.0], [-1.0, -1.0]]])
    walls = Walls(box, ("arena",) * 4, ())
    poses = np.array([[x, y, 0.0] for x in (-0.5, -0.2, 0.1, 0.4, 0.7) for y in (-0.3, 0.0, 0.3)])
    spec = RobotSpec(radius=R, v_max=1.0)
    command = Command(np.full(len(poses), 1.0), heading=np.zeros(len(poses)))
    watched, reported, public_seen = [], [], []
    for watching in (True, False):
        space = build_space(walls)
        model = DiffDrive(spec, poses, space)
        model.set_command(command, np.ones(len(poses), dtype=bool))
        if watching:
            watch = weakref.ref(ContactWatch([space]))
            gc.collect()
            assert watch() is not None
        else:
            deepest = [np.inf, np.inf, 0]

            def public(arbiter, space, data, deepest=deepest):
                points = arbiter.contact_point_set.points
                if not points:
                    return
                depth = min(p.distance for p in points)
                if any(s.body.body_type == pymunk.Body.STATIC for s in arbiter.shapes):
                    deepest[1] = min(deepest[1], depth)
                    deepest[2] += depth < -VIOLATION_DEPTH
                else:
                    deepest[0] = min(deepest[0], depth)

            space.on_collision(pre_solve=public)
        for _ in range(90):
            model.step_physics(1 / 60)
            if watching:
                watched.append(tuple(seen[0].item() for seen in watch().take()))
                reported.append(_batch_api_deepest(space))
            else:
                public_seen.append(tuple(deepest))
                deepest[:] = [np.inf, np.inf, 0]
    assert watched == reported
    assert np.allclose(np.array(watched), np.array(public_seen), rtol=0.0, atol=1e-12)
    separation, clearance, _ = zip(*watched, strict=True)
    assert max(separation) < 0.0 and min(clearance) < 0.0  # touching all along, and at the wall


def test_the_pymunk_internals_are_checked_against_the_installed_version():
    """sim2d.chipmunk reaches below pymunk's public API: it refuses a pymunk it was not checked against,
    loudly, and pyproject.toml pins the same range."""
    import tomllib
    from importlib import metadata
    from pathlib import Path

    from sim2d.chipmunk import CHECKED, check_pymunk

    check_pymunk(metadata.version("pymunk"))  # the installed one is in range, or nothing here would run
    with pytest.raises(RuntimeError, match=r"checked against pymunk 7.4 \(>= 7.4, < 7.5\); pymunk 7.5.0 is installed"):
        check_pymunk("7.5.0")
    with pytest.raises(RuntimeError, match=r"pymunk 6\.9\.0 is installed"):
        check_pymunk("6.9.0")
    pins = tomllib.loads((Path(__file__).parents[2] / "pyproject.toml").read_text())["project"]["dependencies"]
    (low, high) = CHECKED
    assert f"pymunk>={low[0]}.{low[1]},<{high[0]}.{high[1]}" in pins


def test_space_io_refuses_a_platform_whose_c_calls_pass_a_cpvect_otherwise():
    """SpaceIO calls Chipmunk's getters and setters with a cpVect as two doubles: the System V x86-64
    and AArch64 conventions; Windows passes a 16-byte struct by reference."""
    import platform
    import sys

    from sim2d.chipmunk import check_calling_convention

    check_calling_convention(sys.platform, platform.machine())  # this machine's, or no physics would run
    for system, machine in (("linux", "x86_64"), ("darwin", "arm64"), ("linux", "aarch64")):
        check_calling_convention(system, machine)
    for system, machine in (("win32", "AMD64"), ("linux", "ppc64le"), ("linux", "i686")):
        with pytest.raises(RuntimeError, match=f"{system} on {machine} is not a platform known to pass it so"):
            check_calling_convention(system, machine)
