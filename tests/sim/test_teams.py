"""Mixed teams (`[[team]]`): each robot held to its own team's limits, deployed apart, measured by team;
the power-diagram Lloyd against an independent reference; bad team tables named."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from scipy.sparse import csr_array

from sim2d import Batch, Simulation, load_world, simulate
from sim2d.controllers.lloyd import Lloyd
from sim2d.types import BlanketInfo, Perception, TaskInfo, TeamView
from sim2d.world.loading import WorldError, build_task
from tests.conftest import make_world, shipped_doc
from tests.sim.test_simulation import assert_same

IDEAL = ["team.0.model=ideal_unicycle", "team.1.model=ideal_unicycle"]


def caps(world, physical: bool) -> tuple[np.ndarray, np.ndarray]:
    """Each robot's top speed and turn rate, from its team's table (not from the engine's view)."""
    v, w = [], []
    for team in world.teams:
        wheel_v, wheel_w = team.wheel_radius * team.wheel_speed_max, 2 * team.wheel_radius * team.wheel_speed_max
        wheel_w /= team.wheel_base
        top_v = team.v_max if team.v_max is not None else np.inf
        top_w = team.w_max if team.w_max is not None else np.inf
        v += [min(top_v, wheel_v) if physical else top_v] * team.count
        w += [min(top_w, wheel_w) if physical else top_w] * team.count
    return np.array(v), np.array(w)


@pytest.mark.parametrize("sets", [[], IDEAL], ids=["diff_drive", "ideal_unicycle"])
def test_each_robot_obeys_its_own_teams_limits(sets):
    world = load_world("consensus_mixed_speeds", sets)
    result = simulate(world)
    traj, m = result.trajectory, result.metrics
    assert m["min_separation"] > 0  # no robot pushed another past its limits
    v_cap, w_cap = caps(world, physical=not sets)
    alive = traj.alive
    assert (np.abs(traj.speed)[alive] <= np.broadcast_to(v_cap, traj.speed.shape)[alive] + 1e-9).all()
    if not sets:  # (the ideal unicycle takes a commanded heading at once: w_max caps turn-rate commands)
        assert (np.abs(traj.turn_rate)[alive] <= np.broadcast_to(w_cap, traj.turn_rate.shape)[alive] + 1e-9).all()
    # the limits bind team by team: the slow team reaches its own cap, the fast one goes past it
    assert m["slow.peak_speed"] == pytest.approx(0.15, abs=1e-9)
    assert m["fast.peak_speed"] == pytest.approx(0.5, abs=1e-9)
    assert m["fast.path_length"] > 3 * m["slow.path_length"]
    assert (m["fast.robots"], m["slow.robots"]) == (10, 10)


def test_the_perception_carries_each_robots_team_and_limits():
    world = load_world("blanket_lloyd_mixed")
    view = Simulation(world).reset().perception.robots
    assert view.team.tolist() == [0] * 4 + [1] * 8
    assert view.radius.tolist() == [0.2] * 4 + [0.12] * 8
    assert view.sensing_range.tolist() == [2.0] * 4 + [1.0] * 8
    assert view.v_max.tolist() == [0.8] * 4 + [0.4] * 8
    assert view.w_max[4:].tolist() == [2.0] * 8


@pytest.mark.parametrize(("name", "sets"), [
    ("blanket_lloyd_mixed", []), ("consensus_mixed_speeds", []),  # the second: one region for both teams
    ("blanket_lloyd_mixed", ["team.1.deploy.region=[[0.5, 0.5], [2.5, 0.5], [2.5, 2.5], [0.5, 2.5]]"])])
def test_teams_deploy_in_their_regions_apart(name, sets):
    world = load_world(name, sets)
    position = Simulation(world).reset().state.position
    first = 0
    for team in world.teams:
        mine = position[first:first + team.count]
        lo, hi = np.min(team.deploy.region, axis=0), np.max(team.deploy.region, axis=0)
        assert ((mine >= lo) & (mine <= hi)).all()
        first += team.count
    radius = world.per_robot("radius")
    gap = np.hypot(*(position[:, None] - position[None]).transpose(2, 0, 1)) - radius[:, None] - radius[None]
    assert gap[np.triu_indices(len(position), 1)].min() >= 1e-3 - 1e-12


@pytest.mark.parametrize("sets", [["run.duration=20"], ["run.duration=20", *IDEAL]], ids=["physics", "ideal"])
def test_a_mixed_batch_row_equals_its_single_run(sets):
    world = load_world("blanket_lloyd_mixed", sets)
    seeds = [3, 0]
    for seed, got in zip(seeds, Batch(world, seeds=seeds).run(), strict=True):
        assert_same(got, simulate(world.with_seed(seed)))


def test_a_move_event_puts_a_robot_of_either_team_down():
    doc = shipped_doc("blanket_lloyd_mixed")
    doc["run"]["duration"] = 5.0
    doc["event"] = [{"at": 2.0, "move": [{"robot": 1, "to": [4.0, 1.0, 0.0]},
                                         {"robot": 9, "to": [1.0, 7.0, 0.0]}]}]
    traj = simulate(make_world(doc)).trajectory
    assert np.allclose(traj.position[2, [1, 9]], [[4.0, 1.0], [1.0, 7.0]])


def clip(polygon: np.ndarray, normal: np.ndarray, offset: float) -> np.ndarray:
    """Sutherland-Hodgman: the part of a convex polygon where normal . q <= offset."""
    out = []
    for a, b in zip(polygon, np.roll(polygon, -1, axis=0), strict=True):
        fa, fb = normal @ a - offset, normal @ b - offset
        if fa <= 0:
            out.append(a)
        if fa * fb < 0:
            out.append(a + (b - a) * fa / (fa - fb))
    return np.array(out).reshape(-1, 2)


def centroid(polygon: np.ndarray) -> np.ndarray:
    """The area centroid of a simple polygon (shoelace)."""
    x, y = polygon.T
    x1, y1 = np.roll(x, -1), np.roll(y, -1)
    cross = x * y1 - x1 * y
    area = cross.sum() / 2
    return np.array([((x + x1) * cross).sum(), ((y + y1) * cross).sum()]) / (6 * area)


def reference_power_centroids(points: np.ndarray, ranges: np.ndarray, region: np.ndarray) -> np.ndarray:
    """Each point's power-cell centroid by clipping the region with |q - p_i|^2 - R_i^2 <=
    |q - p_j|^2 - R_j^2, i.e. 2 (p_j - p_i) . q <= |p_j|^2 - |p_i|^2 - R_j^2 + R_i^2."""
    out = np.full(points.shape, np.nan)
    for i, p in enumerate(points):
        cell = region.astype(float)
        for j, q in enumerate(points):
            if j != i and len(cell):
                cell = clip(cell, 2 * (q - p), q @ q - p @ p - ranges[j] ** 2 + ranges[i] ** 2)
        if len(cell) >= 3:
            out[i] = centroid(cell)
    return out


CONFIGURATIONS = {
    "square": (np.array([[0.0, 0.0], [8.0, 0.0], [8.0, 8.0], [0.0, 8.0]]),
               np.array([[1.0, 1.0], [6.5, 1.5], [4.0, 4.2], [1.5, 6.0], [6.8, 7.0]]),
               np.array([2.0, 1.0, 1.0, 1.5, 0.5])),
    # a convex pentagon, a small-range robot (1) beside a large-range one (0), whose cell swallows its
    "pentagon": (np.array([[0.0, 0.0], [10.0, 0.0], [12.0, 6.0], [5.0, 10.0], [-2.0, 6.0]]),
                 np.array([[2.0, 2.0], [2.6, 2.3], [8.0, 2.0], [9.0, 6.0], [5.0, 8.0], [1.0, 6.0],
                           [5.0, 4.5], [6.0, 5.0]]),
                 np.array([3.0, 0.4, 1.0, 1.2, 2.0, 0.8, 1.5, 0.6])),
}


@pytest.mark.parametrize("name", CONFIGURATIONS)
def test_power_lloyd_moves_to_the_reference_power_centroids(name):
    region, points, ranges = CONFIGURATIONS[name]
    n = len(points)
    everyone = csr_array(np.ones((n, n)) - np.eye(n))
    view = TeamView(np.zeros(n, int), np.full(n, 0.1), np.full(n, 1.0), np.full(n, 1.0), ranges)
    perception = Perception(k=0, t=0.0, T=1.0, position=points, heading=np.zeros(n), speed=np.zeros(n),
                            alive=np.ones(n, bool), neighbours=everyone,
                            task=TaskInfo(kind="blanket", blanket=BlanketInfo(region=tuple(map(tuple, region)))),
                            robots=view)
    want = reference_power_centroids(points, ranges, region)
    got = Lloyd(cells="power").centroids(perception)
    empty = np.isnan(want[:, 0])
    assert empty.tolist() == ([False] * n if name == "square" else [i == 1 for i in range(n)])
    assert (np.isnan(got[:, 0]) == empty).all()  # the small-range robot beside the large-range one: no cell
    assert np.abs(got[~empty] - want[~empty]).max() < 1e-9
    # the law's step goes there (a robot without a cell stays)
    command = Lloyd(cells="power").step(perception)
    moved = points + command.speed[:, None] * np.column_stack([np.cos(command.heading), np.sin(command.heading)])
    assert np.allclose(moved, np.where(empty[:, None], points, want), atol=1e-9)


@pytest.mark.parametrize("name", CONFIGURATIONS)
def test_equal_ranges_make_the_power_cells_voronoi_cells(name):
    region, points, _ = CONFIGURATIONS[name]
    n = len(points)
    equal = np.full(n, 1.3)
    want = reference_power_centroids(points, np.zeros(n), region)
    assert np.abs(reference_power_centroids(points, equal, region) - want).max() < 1e-9
    everyone = csr_array(np.ones((n, n)) - np.eye(n))
    perception = Perception(k=0, t=0.0, T=1.0, position=points, heading=np.zeros(n), speed=np.zeros(n),
                            alive=np.ones(n, bool), neighbours=everyone,
                            task=TaskInfo(kind="blanket", blanket=BlanketInfo(region=tuple(map(tuple, region)))),
                            robots=TeamView(np.zeros(n, int), equal, equal, equal, equal))
    assert np.abs(Lloyd(cells="heard").centroids(perception) - want).max() < 1e-9
    assert np.abs(Lloyd(cells="power").centroids(perception) - want).max() < 1e-9


def test_the_task_targets_are_the_laws_power_centroids_when_every_robot_is_heard():
    world = load_world("blanket_lloyd_mixed")  # R_c = 12 m spans the 8 m square: every robot hears all
    obs = Simulation(world).reset()
    task = build_task(world)
    alive = obs.perception.alive
    target = task.team_targets(obs.state.position[None], alive[None])[0]
    assert np.abs(Lloyd(cells="power").centroids(obs.perception) - target).max() < 1e-9
    assert np.abs(task.targets(obs.state.position) - target).max() < 1e-12


def test_power_cells_cover_more_of_the_square_than_voronoi_cells():
    """The point of the power diagram (docs/blanket.md, "Mixed teams: Lloyd on power cells"): the
    far-sensing scouts take larger cells, so the union of everyone's sensing discs covers more."""
    power = simulate(load_world("blanket_lloyd_mixed", ["run.duration=100"])).metrics
    voronoi = simulate(load_world("blanket_lloyd_mixed", ["run.duration=100", "controller.cells=heard",
                                                          "task.target=centroid"])).metrics
    assert power["periods_to_form"] is not None and voronoi["periods_to_form"] is not None
    assert power["covered_fraction"] > voronoi["covered_fraction"] + 0.1
    assert power["largest_hole"] < voronoi["largest_hole"] / 5


@pytest.mark.parametrize(("sets", "key", "message"), [
    (["robots.count=3"], "robots.count", "gives each team its own"),
    (["team.1.model=ideal_unicycle"], "team[1].model", "all in the physics or all ideal"),
    (['team.1.diff_drive.integration="rk4"'], "team[1].diff_drive.integration", "'midpoint' or 'euler'"),
    (["team.1.name=scouts"], "team", "distinct team names"),
    (["team.0.colour=1"], "team[0].colour", "unknown key"),
    (["safety.clearance=0.05"], "safety", "one kind of robot"),
    (["team.0.v_max=1000", "team.0.wheel_speed_max=1e5"], "team[0].v_max", "could pass through a wall"),
    (["team.1.deploy.region=[[0, 0], [0.2, 0], [0.2, 0.2]]"], "team[1].deploy.region", "no room for 8 robots"),
])
def test_bad_team_tables_name_the_team_and_key(sets, key, message):
    with pytest.raises(WorldError) as info:
        load_world("blanket_lloyd_mixed", sets)
    assert info.value.path == key and message in str(info.value), str(info.value)


def test_a_world_without_teams_still_needs_count_and_deploy():
    doc = shipped_doc("blanket_lloyd")
    del doc["robots"]["count"]
    with pytest.raises(WorldError) as info:
        make_world(doc)
    assert info.value.path == "robots.count"


def test_each_robots_obstacle_detector_reaches_its_own_teams_range():
    doc = shipped_doc("blanket_lloyd_mixed")
    doc["obstacle"] = [{"polygon": [[3.5, 3.5], [4.5, 3.5], [4.5, 4.5], [3.5, 4.5]]}]
    doc["team"][0]["deploy"] = {"region": [[1.0, 2.0], [3.0, 2.0], [3.0, 6.0], [1.0, 6.0]]}
    doc["team"][1]["deploy"] = {"region": [[4.8, 2.0], [7.0, 2.0], [7.0, 6.0], [4.8, 6.0]]}
    world = make_world(doc)
    obs = Simulation(world).reset()
    position = obs.state.position
    box = shapely.box(3.5, 3.5, 4.5, 4.5)
    true = shapely.distance(box, shapely.points(position))
    seen = ~np.isnan(obs.perception.obstacles.distance[:, 0])
    ranges = world.sensing_ranges
    assert (seen == (true <= ranges)).all()
    assert seen[:4].any() and (~seen[4:]).any() and (true[~seen] < 2.0).any()  # some within a scout's reach
    assert np.allclose(obs.perception.obstacles.distance[seen, 0], true[seen])


def test_the_pages_draw_each_robots_own_disc_and_the_power_cells():
    from sim2d.cells import power_cells
    from sim2d.live import frames
    from sim2d.output.replay import world_scene

    world = load_world("blanket_lloyd_mixed")
    scene, _ = world_scene(world)
    assert scene["radii"] == [0.2] * 4 + [0.12] * 8 and scene["teams"] == [0] * 4 + [1] * 8
    assert scene["sensing_ranges"] == [2.0] * 4 + [1.0] * 8
    sim = Simulation(world)
    obs = sim.reset()
    task = build_task(world)
    edges = frames.cell_edges(world, task.region(), obs)
    cells = power_cells(obs.state.position, world.sensing_ranges**2, task.region())
    assert len(edges) == sum(len(shapely.get_coordinates(c.exterior)) - 1 for c in cells)
    single, _ = world_scene(load_world("blanket_lloyd"))
    assert single["teams"] is None and single["radii"] == [0.15] * 12


def test_a_video_frame_draws_each_robots_disc_number_and_team_colour():
    from dataclasses import replace

    from sim2d.output.render import ROBOT_COLOURS, Frames, RenderOptions

    world = load_world("blanket_lloyd_mixed", ["run.duration=5"])
    traj = simulate(world).trajectory
    drawer = Frames([(world, traj)], replace(RenderOptions(width=320, height=240, fps=10), labels=True)).drawers[0]
    drawer.update(traj.t[3])
    radius = world.per_robot("radius")
    for i in (0, 4):  # a scout and a ground robot
        assert np.allclose(drawer.numbers[i].get_position(), traj.position[3, i] + 1.2 * radius[i])
    assert np.allclose(drawer.discs.get_widths(), 2 * radius)
    assert (drawer.colours[:4] == ROBOT_COLOURS[0]).all() and (drawer.colours[4:] == ROBOT_COLOURS[1]).all()
    drawer.ax.figure.canvas.draw()  # the labelled frame renders
