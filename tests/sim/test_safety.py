"""The safety layer: the nearest safe command, robots that keep their clearance, and locality."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from scipy.sparse import csr_array

from sim2d.sim.safety import SWEEPS, SafetyFilter, safe_displacement
from sim2d.sim.simulation import simulate
from sim2d.types import Command, Perception
from tests.conftest import SMALL, make_world

R, CLEARANCE = 0.15, 0.05


def test_the_nearest_safe_displacement_is_the_projection():
    wanted = np.array([[1.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    normal = np.array([[[-1.0, 0.0], [0.0, -1.0]], [[-1.0, 0.0], [0.0, -1.0]], [[-1.0, 0.0], [0.0, -1.0]]])
    bound = np.array([[-2.0, -2.0], [-0.25, -2.0], [-0.25, -0.5]])
    active = np.ones((3, 2), dtype=bool)
    d = safe_displacement(wanted, normal, bound, active)
    assert np.array_equal(d[0], wanted[0])  # already safe: unchanged, exactly
    assert np.allclose(d[1], [0.25, 0.0])  # one wall ahead: up to it
    assert np.allclose(d[2], [0.25, 0.5])  # a corner: both faces
    inactive = safe_displacement(wanted, normal, bound, np.zeros((3, 2), dtype=bool))
    assert np.array_equal(inactive, wanted)


def _sweeps_in_numpy(wanted, normal, bound, active):
    """Hildreth's sweeps of `safe_displacement` in numpy: the compiled ones' reference."""
    d = wanted.copy()
    lam = np.zeros(bound.shape)
    for _ in range(SWEEPS):
        moved = False
        for k in np.flatnonzero(active.any(axis=0)):
            a = normal[:, k]
            step = np.where(active[:, k], bound[:, k] - np.einsum("ij,ij->i", a, d), 0.0)
            new = np.maximum(lam[:, k] + step, 0.0)
            change = new - lam[:, k]
            if change.any():
                d += change[:, None] * a
                lam[:, k] = new
                moved = True
        if not moved:
            break
    return d


def test_the_compiled_sweeps_are_numpys_bit_for_bit():
    """Random problems of 1 to 12 robots and 0 to 6 constraints, some inactive, with zeros of both
    signs in the wanted displacements, the normals and the bounds, and corners that take many sweeps."""
    rng = np.random.default_rng(7)
    for _ in range(400):
        n, k = int(rng.integers(1, 13)), int(rng.integers(0, 7))
        angle = rng.choice([0.0, np.pi / 2, np.pi, -np.pi / 2, *rng.uniform(-np.pi, np.pi, 3)], (n, k))
        normal = np.stack([np.cos(angle), np.sin(angle)], axis=-1)
        normal[rng.random((n, k, 2)) < 0.1] *= -0.0  # a signed zero, where a component was
        wanted = rng.choice([0.0, -0.0, 0.3, -1.0, *rng.normal(0.0, 1.0, 3)], (n, 2))
        bound = rng.choice([0.0, -0.0, -0.2, 0.1, *rng.normal(-0.5, 0.5, 3)], (n, k))
        active = rng.random((n, k)) < 0.7
        got = safe_displacement(wanted, normal, bound, active)
        assert got.tobytes() == _sweeps_in_numpy(wanted, normal, bound, active).tobytes()


def _doc(poses, headings_toward=None, safety=True, model="ideal_unicycle", **sections):
    doc = copy.deepcopy(SMALL)
    doc.update(sections)
    doc["robots"].update(model=model, speed=0.5, v_max=0.8, count=len(poses), comm_range=3.0)
    doc["robots"]["deploy"] = {"poses": poses}
    doc["controller"] = {"name": "faulty:Straight"}
    doc["run"] = {"duration": 12.0, "control_period": 1.0}
    if safety:
        doc["safety"] = {"clearance": CLEARANCE}
    return doc


BOX = {"obstacle": [{"polygon": [[2, -0.5], [2.4, -0.5], [2.4, 0.5], [2, 0.5]]}]}


@pytest.mark.parametrize("model", ["ideal_unicycle", "diff_drive"])
def test_a_robot_driving_at_an_obstacle_stops_at_its_clearance(model):
    unsafe = simulate(make_world(_doc([[0, 0.1, 0]], safety=False, model=model, **BOX)))
    safe = simulate(make_world(_doc([[0, 0.1, 0]], model=model, **BOX)))
    assert unsafe.metrics["min_clearance"] < 0  # through it, or against it
    assert CLEARANCE - 1e-9 <= safe.metrics["min_clearance"] < CLEARANCE + 0.01  # stops just short
    assert safe.metrics["obstacle_violations"] == 0


def test_a_robot_driving_at_a_neighbour_keeps_its_clearance():
    # robot 0 drives at robot 1, which stands still: robot 0 alone keeps the pair apart
    doc = _doc([[0, 0, 0], [1.0, 0.0, 0]])
    doc["controller"] = {"name": "faulty:Straight", "speeds": [0.5, 0.0]}
    safe = simulate(make_world(doc))
    assert safe.metrics["min_separation"] >= CLEARANCE - 1e-9
    del doc["safety"]
    assert simulate(make_world(doc)).metrics["min_separation"] < 0


def test_the_layer_leaves_safe_commands_alone():
    doc = _doc([[0, 0, 0], [0, 2.0, 0]])  # side by side, 2 m apart, driving the same way
    safe, free = simulate(make_world(doc)), simulate(make_world(_doc([[0, 0, 0], [0, 2.0, 0]], safety=False)))
    assert np.array_equal(safe.trajectory.position, free.trajectory.position)


def test_a_robots_safe_command_depends_only_on_what_it_perceives():
    rng = np.random.default_rng(0)
    n = 12
    position = rng.uniform(0, 4, (n, 2))
    heading = rng.uniform(-np.pi, np.pi, n)
    close = np.hypot(*(position[:, None] - position[None]).transpose(2, 0, 1)) < 1.2
    np.fill_diagonal(close, False)
    graph = csr_array(close.astype(float))

    def perceive(pos):
        return Perception(k=0, t=0.0, T=1.0, position=pos, heading=heading, speed=np.zeros(n),
                          alive=np.ones(n, bool), neighbours=graph)

    layer = SafetyFilter(CLEARANCE, 0.5, True, 0.0, R)
    command = Command(np.full(n, 0.6), heading=heading + 0.3)
    before = layer.filter(command, perceive(position))
    for j in range(n):  # move robot j; only j and its neighbours may change
        moved = position.copy()
        moved[j] += 0.3
        after = layer.filter(command, perceive(moved))
        differ = (after.speed != before.speed) | (after.heading != before.heading)
        reach = close[j] | (np.arange(n) == j)
        assert not (differ & ~reach).any(), j


@pytest.mark.parametrize("model", ["ideal_unicycle", "diff_drive"])
def test_circulation_takes_a_robot_driven_head_on_at_an_obstacle_around_it(model):
    doc = _doc([[0, 0.0, 0]], model=model, **BOX)  # straight at the middle of the box's face
    plain = simulate(make_world(doc))
    doc["safety"]["circulation"] = 1.0
    around = simulate(make_world(doc))
    assert plain.trajectory.position[-1, 0, 0] < 2.0 - R  # waits in front of it
    end = around.trajectory.position[-1, 0]
    assert end[0] > 2.4 + R + CLEARANCE  # past it
    assert end[1] > 0.5  # clockwise around the box: over its top
    assert around.metrics["min_clearance"] >= CLEARANCE - 0.005
    assert around.metrics["obstacle_violations"] == 0


def test_circulation_lets_two_robots_driven_at_each_other_pass_keeping_their_clearance():
    doc = _doc([[0, 0, 0], [4.0, 0.0, "pi"]])
    doc["controller"] = {"name": "faulty:Straight", "headings": [0.0, np.pi]}
    plain = simulate(make_world(doc))
    doc["safety"]["circulation"] = 1.0
    passing = simulate(make_world(doc))
    x_plain, x_pass = plain.trajectory.position[-1, :, 0], passing.trajectory.position[-1, :, 0]
    assert x_plain[0] < x_plain[1]  # the plain layer: they stop face to face
    assert x_pass[0] > x_pass[1] + 2 * R  # with circulation they have passed each other
    assert passing.metrics["min_separation"] >= CLEARANCE - 1e-9


def test_circulation_goes_round_clockwise_even_when_the_command_slants_the_other_way():
    # driven down-right at the box's left face: the command's part along the face points
    # counter-clockwise (down); the plain layer slides down and under the box, circulation
    # drops that part and goes clockwise, over the top
    doc = _doc([[1.2, 0.3, -np.pi / 4]], **BOX)
    doc["controller"] = {"name": "faulty:Straight", "headings": [-np.pi / 4]}
    plain = simulate(make_world(doc)).trajectory.position[:, 0]
    doc["safety"]["circulation"] = 1.0
    around = simulate(make_world(doc))
    path = around.trajectory.position[:, 0]
    assert plain[:, 1].min() < -0.5 - R and plain[:, 1].max() < 0.5  # under the box
    assert path[:, 1].max() > 0.5 + R  # over it
    assert path[-1, 0] > 2.4 + R + CLEARANCE
    assert around.metrics["min_clearance"] >= CLEARANCE - 1e-9


def test_every_piece_of_surface_in_range_is_reported_against_shapely():
    """Each wall segment, and each convex piece of an obstacle as the physics has them."""
    import shapely

    from sim2d.sim.sensing import ObstacleSensor
    from sim2d.sim.space import convex_pieces
    from sim2d.world.geometry import WALL_RADIUS, Walls

    arena = np.array([[[0, 0], [4, 0]], [[4, 0], [4, 4]], [[4, 4], [0, 4]], [[0, 4], [0, 0]]], float)
    u = np.array([(1, 1), (3, 1), (3, 3), (2.5, 3), (2.5, 1.5), (1.5, 1.5), (1.5, 3), (1, 3)], float)
    sensor = ObstacleSensor(Walls(arena, ("arena",) * 4, (u,)), 1.0)
    rng = np.random.default_rng(0)
    position = np.vstack([rng.uniform(0.2, 3.8, (200, 2)), [[2.0, 2.5], [1.2, 2.0]]])  # in the cavity; inside
    _, distance = sensor.view(position, np.ones(len(position), bool)).surfaces()
    surfaces = [(shapely.LineString(s), WALL_RADIUS) for s in arena]
    surfaces += [(shapely.Polygon(piece), 0.0) for piece in convex_pieces(u)]
    assert distance.shape == (len(position), 4 + 3)  # four walls, the U as three pieces
    for i, p in enumerate(position):
        for k, (shape, thickness) in enumerate(surfaces):
            want = max(shape.distance(shapely.Point(p)) - thickness, 0.0)
            if want <= 1.0:
                assert distance[i, k] == pytest.approx(want, abs=1e-12)
            else:
                assert np.isnan(distance[i, k])


def test_in_a_corner_a_robot_keeps_clear_of_both_walls():
    """The arena used to be one surface with one nearest point: a robot 4.5 cm (beyond its clearance)
    from one wall and driven at the other went into that one."""
    arena = {"arena": {"min": [0, 0], "max": [4, 4]}}
    start = [0.025 + R + CLEARANCE + 0.045, 0.025 + R + CLEARANCE + 0.2, -np.pi / 2]  # the bottom wall ahead
    for model in ("ideal_unicycle", "diff_drive"):
        doc = _doc([start], **arena)
        doc["controller"] = {"name": "faulty:Straight", "headings": [-np.pi / 2 - 0.2]}  # into the corner
        result = simulate(make_world(doc))
        gaps = result.trajectory.position[:, 0] - 0.025 - R
        assert gaps.min() >= 0.0, model  # no wall touched
        assert result.metrics["obstacle_violations"] == 0


def test_a_layer_that_cannot_see_as_far_as_a_robot_moves_is_warned_of_and_the_remedy_holds(tmp_path, capsys):
    """At 1.6 m per period with R_s = 1 m a robot 1.05 m from the box does not see it, and is in it a
    period later (the warning says so up front); with R_s as the warning asks, it stops at its clearance."""
    import tomli_w

    from sim2d.cli import main
    from tests.conftest import FAULTY

    doc = _doc([[0.95, 0.1, 0]], **BOX)
    doc["robots"].update(speed=1.6, v_max=1.6, sensing_range=1.0)
    path = tmp_path / "blind.toml"
    path.write_text(tomli_w.dumps(doc))
    capsys.readouterr()
    assert main(["check", str(path), "--plugin", str(FAULTY)]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"sim2d: warning: {path}: robots.sensing_range: a robot may move "
                                               "1.6 m in a control period")
    assert "raise robots.sensing_range to at least 1.8 m" in err[0]
    blind = simulate(make_world(doc))
    assert blind.metrics["min_clearance"] == pytest.approx(-R)  # its centre in the box
    doc["robots"]["sensing_range"] = 1.8
    seeing = simulate(make_world(doc))
    assert seeing.metrics["min_clearance"] >= CLEARANCE * 0.5 and seeing.metrics["obstacle_violations"] == 0
