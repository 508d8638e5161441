"""Start poses respect the world: random deployment and stated poses stay clear of obstacles and
walls, inside the arena and the corridor, on the team's side of solid boundaries; and a physical
world whose robots could cross a wall in one physics step is refused."""

from __future__ import annotations

import copy

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse.csgraph import connected_components

from sim2d import load_world
from sim2d.sim.deploy import _connected, deploy
from sim2d.sim.network import disk_graph
from sim2d.sim.simulation import simulate
from sim2d.world.geometry import WALL_RADIUS
from sim2d.world.loading import WorldError
from sim2d.world.resources import COLLISION_SLOP, MAX_STEP_TRAVEL, contact_depth
from sim2d.world.schema import WorldCheckError
from tests.conftest import SMALL, make_world

SQUARE = [[0.8, 0.8], [1.2, 0.8], [1.2, 1.2], [0.8, 1.2]]


def _doc(**sections):
    doc = copy.deepcopy(SMALL)
    doc.update(sections)
    return doc


def _posed(poses, **sections):
    doc = _doc(**sections)
    doc["robots"]["count"] = len(poses)
    doc["robots"]["deploy"] = {"poses": poses}
    return doc


@pytest.mark.parametrize(("doc", "key", "says"), [
    (_posed([[0, 0, 0], [1.1, 1.0, 0]], obstacle=[{"polygon": SQUARE}]),
     "robots.deploy.poses[1]", "robot 1 at (1.1, 1): its disc (radius 0.15 m) overlaps obstacle[0]"),
    (_posed([[0, 0, 0], [0.7, 1.0, 0]], obstacle=[{"polygon": SQUARE}]),  # 0.1 m from its face
     "robots.deploy.poses[1]", "overlaps obstacle[0]"),
    (_posed([[0, 0, 0], [3, 0.5, 0]], arena={"min": [-1, -1], "max": [2, 2]}),
     "robots.deploy.poses[1]", "robot 1 at (3, 0.5): its disc (radius 0.15 m) is not inside the arena"),
    (_posed([[0, 0, 0], [1.9, 0.5, 0]], arena={"min": [-1, -1], "max": [2, 2]}),
     "robots.deploy.poses[1]", "is not inside the arena"),
    (_posed([[0.5, 0, 0], [0.1, 0.5, 0]], boundary=[{"points": [[0, -5], [0, 5]], "side": "right"}]),
     "robots.deploy.poses[1]", "overlaps the wall of boundary[0]"),
    (_posed([[0.5, 0, 0], [-0.5, 0.5, 0]], boundary=[{"points": [[0, -5], [0, 5]], "side": "right"}]),
     "robots.deploy.poses[1]", "robot 1 at (-0.5, 0.5): it is behind the solid boundary[0] (the team "
     "is on its right)"),
    (_posed([[0.5, 0, 0], [0.5, 3.0, 0]], corridor={"axis": [[-5, 0], [5, 0]], "width": 2.0}),
     "robots.deploy.poses[1]", "outside the corridor's walls"),
])
def test_a_stated_pose_that_breaks_the_world_names_its_key_and_robot(doc, key, says):
    with pytest.raises(WorldError) as err:
        make_world(doc)
    assert err.value.path == key
    assert says in err.value.message


def test_a_join_inside_an_obstacle_or_behind_a_solid_boundary_is_refused():
    doc = _doc(obstacle=[{"polygon": SQUARE}], boundary=[{"points": [[-1, -5], [-1, 5]]}])
    doc["event"] = [{"at": 1.0, "join": [[1.5, 1.5, 0]]}, {"at": 2.0, "join": [[0.5, 0.5, 0], [1, 1, 0]]}]
    with pytest.raises(WorldError) as err:
        make_world(doc)
    assert err.value.path == "event[1].join[1]"
    assert "robot 7 at (1, 1): its disc (radius 0.15 m) overlaps obstacle[0]" in err.value.message
    doc["event"] = [{"at": 1.0, "join": [[-2, 0, 0]]}]
    with pytest.raises(WorldError, match=r"event\[0\].join\[0\]: robot 5 at \(-2, 0\): it is behind"):
        make_world(doc)
    doc["event"] = [{"at": 1.0, "join": [[-1, 6, 0]]}]  # beyond the boundary's end: nothing to be behind
    make_world(doc)


def test_a_pose_beside_a_boundary_end_is_not_behind_it():
    make_world(_posed([[0.5, 0, 0], [-0.5, 5.5, 0]], boundary=[{"points": [[0, -5], [0, 5]]}]))


def test_a_pose_behind_a_boundary_a_hair_short_of_its_end_is_behind_it():
    """Its nearest point is 0.5 mm from the end, not the end (a tolerance of 1e-5 relative, 1 mm
    at y = 100 m, once let it stand there)."""
    doc = _posed([[0.5, 0, 0], [-0.5, 99.9995, 0]], boundary=[{"points": [[0, -5], [0, 100]]}])
    with pytest.raises(WorldError, match="behind the solid boundary"):
        make_world(doc)


def test_deployment_needing_the_obstacles_room_says_so():
    doc = _doc(obstacle=[{"polygon": [[-0.1, -0.1], [2.1, -0.1], [2.1, 1.9], [-0.1, 1.9]]}])
    with pytest.raises(WorldCheckError, match="clear of obstacles and walls"):
        deploy(make_world(doc), np.random.default_rng(0))


def test_a_deployment_is_connected_exactly_when_scipy_finds_one_component():
    rng = np.random.default_rng(5)
    verdicts = set()
    for n in (1, 2, 3, 6, 12, 40):
        for _ in range(50):
            graph = disk_graph(rng.uniform(0.0, 4.0, (n, 2)), np.ones(n, dtype=bool), rng.uniform(0.3, 2.5))
            one = connected_components(graph, directed=False)[0] == 1
            assert _connected(graph.indptr, graph.indices) == one
            verdicts.add(one)
    assert verdicts == {True, False}


def _boxes(draw_box):
    """Axis-aligned obstacle rectangles inside the 2 x 2 m region."""
    return st.lists(draw_box, min_size=1, max_size=4)


BOX = st.tuples(st.floats(0.0, 1.8), st.floats(0.0, 1.8), st.floats(0.05, 0.6), st.floats(0.05, 0.6))


@settings(max_examples=200, deadline=None)
@given(boxes=_boxes(BOX), seed=st.integers(0, 2**32 - 1), solid=st.booleans(),
       join=st.tuples(st.floats(-0.1, 1.8), st.floats(-0.1, 2.1)))
def test_random_deployment_and_joins_never_overlap_an_obstacle_or_leave_the_arena(boxes, seed, solid, join):
    polygons = [[[x, y], [x + w, y], [x + w, y + h], [x, y + h]] for x, y, w, h in boxes]
    doc = _doc(obstacle=[{"polygon": p} for p in polygons],
               arena={"min": [-0.2, -0.2], "max": [1.9, 2.2], "solid": solid})
    doc["robots"]["count"] = 4
    doc["robots"]["deploy"]["connected"] = False
    doc["event"] = [{"at": 1.0, "join": [[*join, 0.0]]}]
    r = 0.15
    margin = r + (WALL_RADIUS if solid else 0.0)
    join_clear = (all(shapely.Polygon(p).distance(shapely.Point(join)) >= r for p in polygons)
                  and -0.2 + margin <= join[0] <= 1.9 - margin and -0.2 + margin <= join[1] <= 2.2 - margin)
    try:
        world = make_world(doc)
    except WorldError as exc:  # a join that breaks the rule is refused, naming its key
        assert exc.path == "event[0].join[0]" and not join_clear
        return
    assert join_clear
    try:
        poses = deploy(world, np.random.default_rng(seed))
    except WorldCheckError as exc:  # a layout with no room is an error, never a bad placement
        assert exc.path == "robots.deploy.region"
        return
    points = shapely.points(poses[:, :2])
    for p in polygons:
        assert (shapely.distance(shapely.Polygon(p), points) >= r).all()
    assert (poses[:, 0] >= -0.2 + margin).all() and (poses[:, 0] <= 1.9 - margin).all()
    assert (poses[:, 1] >= -0.2 + margin).all() and (poses[:, 1] <= 2.2 - margin).all()
    gaps = np.hypot(*(poses[:, None, :2] - poses[None, :, :2]).transpose(2, 0, 1))
    assert (gaps[~np.eye(4, dtype=bool)] >= 2 * r).all()


def _dash(speed: float, start_x: float, accel: float = 1000.0, physics_dt: float = 1 / 60) -> dict:
    """One diff_drive robot driving straight at a solid arena wall (x = 2 m)."""
    doc = _posed([[start_x, 0.0, 0.0]], arena={"min": [-5, -2], "max": [2, 2]})
    doc["run"] = {"duration": 4.0, "control_period": 1.0, "physics_dt": physics_dt}
    doc["robots"].update(model="diff_drive", v_max=speed, speed=speed, wheel_speed_max=1000.0,
                         accel_max=accel)
    doc["controller"] = {"name": "faulty:Straight"}
    return doc


FACE = 2.0 - 0.15 - WALL_RADIUS  # where the disc touches the wall


def test_a_world_whose_robots_could_cross_a_wall_in_one_step_is_refused():
    with pytest.raises(WorldError) as err:
        make_world(_dash(6.0, -3.0))
    assert err.value.path == "robots.v_max"
    assert "moves 0.1 m per physics step (run.physics_dt = 0.0167 s)" in err.value.message
    assert "lower run.physics_dt to at most 0.0125 s" in err.value.message
    doc = _dash(6.0, -3.0)
    del doc["robots"]["v_max"]
    doc["robots"]["wheel_speed_max"] = 120.0  # 6 m/s on 5 cm wheels
    with pytest.raises(WorldError, match=r"robots\.wheel_speed_max: a robot at its top speed"):
        make_world(doc)
    doc["robots"]["model"] = "ideal_unicycle"  # no contacts to miss
    make_world(doc)
    with pytest.raises(WorldError) as err:  # 0.067 m per step, but regained at once
        make_world(_dash(4.0, -3.0))
    assert err.value.path == "robots.accel_max"
    assert "the contact taking back 50% of the overlap a step, holds its disc 0.134 m deep" in err.value.message
    assert "lower robots.accel_max to at most 133 m/s^2" in err.value.message
    with pytest.raises(WorldError) as err:  # a finer step corrects less of the overlap each step
        make_world(_dash(12.0, -3.0, accel=940.0, physics_dt=0.00625))
    assert "taking back 23% of the overlap a step, holds its disc 0.161 m deep" in err.value.message
    doc = _dash(1.0, -3.0, accel=4.0)
    doc["noise"] = {"wheel": 0.3}  # wheels up to 1 + 4 sigma = 2.2 times as fast: 2.2 m/s on 0.05 m wheels
    doc["robots"].update(v_max=None, wheel_speed_max=44.0)
    with pytest.raises(WorldError, match=r"robots.wheel_speed_max: a robot at its top speed \(4.84 m/s, "
                                         r"robots.wheel_speed_max with \[noise\] wheel = 0.3\) moves 0.0807 m"):
        make_world(doc)


@pytest.mark.parametrize("start_x", [-4.0, -4.02, -4.05, -4.1])
def test_at_the_fastest_allowed_speed_and_push_a_disc_goes_as_deep_as_the_model_says(start_x):
    fastest = MAX_STEP_TRAVEL * 0.15 * 60  # 4.5 m/s: 0.075 m per step
    x = simulate(make_world(_dash(fastest, start_x, accel=4.0))).trajectory.position[:, 0, 0]
    # the contact's bias takes back half the overlap beyond the slop each step: the push of two steps
    assert abs(x[-1] - (FACE + contact_depth(fastest, 4.0, 1 / 60)[1])) < 5e-4  # 3.2 mm deep
    assert contact_depth(fastest, 4.0, 1 / 60)[1] == pytest.approx(COLLISION_SLOP + 2 * (4.0 / 60) / 60)
    hardest = (MAX_STEP_TRAVEL * 0.15 - COLLISION_SLOP) / 2 * 60  # regained at once: 0.075 m deep
    x = simulate(make_world(_dash(hardest, start_x))).trajectory.position[:, 0, 0]
    assert abs(x[-1] - (FACE + MAX_STEP_TRAVEL * 0.15)) < 5e-4
    assert simulate(make_world(_dash(6.0, start_x, physics_dt=1 / 80, accel=4.0))
                    ).trajectory.position[:, 0, 0].max() < FACE + 0.003  # the remedy the message gives


@pytest.mark.parametrize(("speed", "physics_dt"), [(12.0, 0.00625), (6.0, 0.004)])
def test_at_a_fine_step_the_largest_allowed_push_holds_the_disc_half_its_radius_deep(speed, physics_dt):
    """The check's model (docs/algorithms.md, "Contacts") is what pymunk does: at the largest
    acceleration it allows, the disc settles at the limit, not past it (with the model of a half taken
    back per step, 12 m/s at 1/160 s sat 0.161 m deep)."""
    from sim2d.world.resources import COLLISION_BIAS

    share = 1 - COLLISION_BIAS**physics_dt
    accel = (MAX_STEP_TRAVEL * 0.15 - COLLISION_SLOP) * share / physics_dt**2 * (1 - 1e-9)
    x = simulate(make_world(_dash(speed, -4.0, accel=accel, physics_dt=physics_dt))).trajectory.position[:, 0, 0]
    assert x.max() - FACE <= MAX_STEP_TRAVEL * 0.15 + 1e-4
    assert x[-1] - FACE == pytest.approx(MAX_STEP_TRAVEL * 0.15, abs=5e-4)


def test_start_poses_whose_discs_overlap_are_refused_by_name():
    with pytest.raises(WorldError, match=r"robots.deploy.poses\[2\]: robot 2 at \(1.1, 0\): its disc \(radius 0.15 m\) "
                                         r"overlaps robot 0's at \(1, 0\)"):
        load_world("sweep_line", ["robots.count=3", "robots.model=diff_drive",
                                  "robots.deploy={poses = [[1, 0], [3, 1], [1.1, 0]]}"])
    with pytest.raises(WorldError, match=r"event\[0\].join\[1\]: robot 7 at \(5, 5.2\): its disc .* overlaps robot 6's"):
        load_world("sweep_join", ["event.0.join=[[5, 5, 0], [5, 5.2, 0]]"])


def test_a_robot_joining_the_physics_on_another_stops_the_run_in_one_line():
    """sweep_join's seventh robot joins at period 500; placed where robot 0 stands then, the run ends
    there with the event named, every period before kept."""
    world = load_world("sweep_join", ["robots.model=diff_drive", "run.duration=510"])
    where = simulate(load_world("sweep_join", ["robots.model=diff_drive", "run.duration=499"])).trajectory.position[-1, 0]
    landing = load_world("sweep_join", ["robots.model=diff_drive", "run.duration=510",
                                        f"event.0.join=[[{where[0]}, {where[1]}, 0]]"])
    result = simulate(landing)
    assert result.status == "error" and result.error.startswith("event[0].join[0]: robot 6 joins at")
    assert "on robot 0" in result.error and result.trajectory.periods == 499
    assert simulate(world).status == "ok"  # the shipped join lands clear of the team


def test_clashes_among_drawn_candidates_are_settled_in_draw_order():
    """`_first_drawn` against the rule as a loop: pairs (i < j) by j, j left out when i is still kept."""
    from sim2d.sim.deploy import _first_drawn

    rng = np.random.default_rng(3)
    for _ in range(200):
        n = int(rng.integers(1, 60))
        pairs = np.unique(np.sort(rng.integers(0, n, (int(rng.integers(0, 3 * n)), 2)), axis=1), axis=0)
        pairs = pairs[pairs[:, 0] < pairs[:, 1]]
        rng.shuffle(pairs)
        keep = rng.random(n) > 0.2
        want = keep.copy()
        for i, j in pairs[np.argsort(pairs[:, 1], kind="stable")].tolist():
            if want[i] and want[j]:
                want[j] = False
        _first_drawn(pairs.reshape(-1, 2).astype(np.int64), keep)
        assert (keep == want).all()


def test_drawn_points_are_the_candidates_taken_one_by_one_in_draw_order():
    """`_draw_positions` (batches looked at in pieces, the clashes found by the cell list) against
    the rule as a loop over the same draws: a candidate in the region, where a robot may stand,
    clear of the other teams and at least `gap` from every point taken before it."""
    from sim2d.sim.deploy import _draw_positions
    from sim2d.world.placement import Placement

    world = make_world({**SMALL, "obstacle": [{"polygon": [[1, 1], [2, 1], [2, 2], [1, 2]]}]})
    region = shapely.Polygon([(0, 0), (4, 0), (4, 4), (0, 4)])
    place = Placement(world, 0.1)
    for seed, n, gap in [(0, 40, 0.4), (1, 60, 0.35), (2, 5, 1.2), (3, 70, 0.3)]:
        taken = np.random.default_rng(seed + 10).uniform(0, 4, (6, 2))
        room = np.full(6, 0.3)
        got = _draw_positions(region, place, n, gap, np.random.default_rng(seed), taken, room)
        rng, want = np.random.default_rng(seed), []
        while len(want) < n:
            for c in rng.uniform((0, 0), (4, 4), size=(4 * (n - len(want)) + 8, 2)):
                if (len(want) < n and region.contains(shapely.Point(c)) and place.clear(c[None])[0]
                        and (np.hypot(*(taken - c).T) >= room).all()
                        and all(np.hypot(*(c - p)) >= gap for p in want)):
                    want.append(c)
        np.testing.assert_array_equal(got, np.array(want))
