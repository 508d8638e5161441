"""Physics invariants of the robot models (free motion, contacts, walls, stepper)."""

from __future__ import annotations

import itertools
import re

import numpy as np
import pymunk
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sim2d import load_world, simulate
from sim2d.robots import Bicycle, Holonomic, drive_law
from sim2d.robots.diff_drive import DiffDrive
from sim2d.robots.ideal_unicycle import IdealUnicycle
from sim2d.robots.limits import saturate, snap_heading, turn_rate_cap
from sim2d.sim.space import build_space
from sim2d.types import Command, RobotSpec, wrap
from sim2d.world.geometry import WALL_RADIUS, Walls
from tests.conftest import make_world, shipped_doc
from tests.drive_reference import numpy_drive

DT = 1.0 / 60.0
SPEC = RobotSpec(v_max=0.8, w_max=1.5)
NO_WALLS = Walls(np.empty((0, 2, 2)), (), ())


def reachable(v: np.ndarray, w: np.ndarray, spec: RobotSpec, tol: float = 1e-9) -> np.ndarray:
    """Whether each (v, w) lies inside the wheel-speed diamond and the caps."""
    load = np.abs(v) / spec.wheel_v_max + np.abs(w) / spec.wheel_w_max
    ok = load <= 1.0 + tol
    if spec.v_max is not None:
        ok &= np.abs(v) <= spec.v_max * (1 + tol)
    if spec.w_max is not None:
        ok &= np.abs(w) <= spec.w_max * (1 + tol)
    return ok


def spread_out(n: int) -> np.ndarray:
    """n poses 10 m apart (no contacts during the tests' short drives)."""
    return np.column_stack([10.0 * np.arange(n), np.zeros(n), np.linspace(0, 3, n)])


commands = st.lists(
    st.tuples(st.floats(-3, 3), st.floats(-10, 10), st.booleans()), min_size=1, max_size=4
)


@settings(max_examples=25, deadline=None)
@given(commands)
def test_free_motion_stays_reachable_and_does_not_slip(cmds):
    n = len(cmds)
    model = DiffDrive(SPEC, spread_out(n), build_space(NO_WALLS))
    speed = np.array([c[0] for c in cmds])
    angle = np.array([c[1] for c in cmds])
    use_heading = cmds[0][2]
    cmd = (Command(speed, heading=angle) if use_heading else Command(speed, turn_rate=angle))
    model.set_command(cmd, np.ones(n, dtype=bool))
    for _ in range(90):
        before = model.state()
        model.step_physics(DT)
        after = model.state()
        bodies = list(model.spaces[0].bodies)
        body_speed = np.array([b.velocity.length for b in bodies])
        assert reachable(body_speed, after.turn_rate, SPEC).all()
        step = after.position - before.position
        length = np.hypot(step[:, 0], step[:, 1])
        mid = before.heading + 0.5 * (after.heading - before.heading)
        normal = np.abs(-step[:, 0] * np.sin(mid) + step[:, 1] * np.cos(mid))
        moving = length > 1e-9
        assert (normal[moving] <= 0.01 * length[moving]).all()
        # the end-of-step lateral speed is the discretisation's residue, v w dt / 2 at most, plus
        # the float32 direction of the drive law (float32 epsilon, 1.2e-7, times the speed)
        lateral = np.abs(model.lateral_speed())
        bound = body_speed * (1.01 * np.abs(after.turn_rate) * DT / 2 + 2.4e-7) + 1e-12
        assert (lateral <= bound).all()


@settings(max_examples=30, deadline=None)
@given(st.floats(-5, 5), st.floats(-50, 50))
def test_saturation_keeps_turning_radius(v, w):
    sv, sw = saturate(np.array([v]), np.array([w]), SPEC)
    assert reachable(sv, sw, SPEC).all()
    assert np.isclose(sv[0] * w, sw[0] * v, atol=1e-12)  # same ratio v / w
    if reachable(np.array([v]), np.array([w]), SPEC)[0]:
        assert sv[0] == v and sw[0] == w


def edged(bound: float, *edges: float):
    """Floats in [-bound, bound], often exactly one of `edges` (signed zeros always among them)."""
    return st.one_of(st.floats(-bound, bound), st.sampled_from([0.0, -0.0, *edges]))


angles = edged(40, np.pi, -np.pi, 3 * np.pi, 1e-300)
robot_states = st.lists(st.tuples(angles, edged(1), edged(1), edged(2), angles, edged(1),
                                  st.booleans(), st.floats(0.5, 1.5)),
                        min_size=1, max_size=24)


@settings(max_examples=80, deadline=None)
@given(robot_states, st.sampled_from(["heading", "turn_rate"]), st.booleans(), st.booleans(), st.booleans(),
       st.sampled_from([DiffDrive, Bicycle]), st.sampled_from([1, 2, 3]), st.sampled_from(["midpoint", "euler"]))
def test_the_compiled_drive_law_equals_it_in_numpy_bit_for_bit(robots, mode, slow, capped, wheels, model_class,
                                                               worlds, integration):
    """The drive law's kernels (`sim2d.robots.drive_law`) set every velocity to the bits of the
    law written in numpy over the whole team (tests/drive_reference.py), in lockstep batches too:
    the goldens and a batch row's equality with its single run rest on it."""
    # a wheel base of 0.3 m: a quarter of it is not exact, as a quarter of the default 0.25 m is
    spec = SPEC if capped else RobotSpec(wheel_base=0.3)
    robots = robots * worlds
    n = len(robots)
    spaces = [build_space(NO_WALLS) for _ in range(worlds)]
    model = model_class(spec, spread_out(n), spaces, slow_while_turning=slow, integration=integration)
    bodies = [body for space in spaces for body in space.bodies]
    for body, (angle, vx, vy, omega, *_) in zip(bodies, robots, strict=True):
        body.angle, body.velocity, body.angular_velocity = angle, (vx, vy), omega
    _, _, _, _, target, speed, alive, gain = zip(*robots, strict=True)
    command = (Command(np.array(speed), heading=np.array(target)) if mode == "heading"
               else Command(np.array(speed), turn_rate=np.array(target)))
    model.set_command(command, np.array(alive))
    if wheels:
        model.set_wheel_gains(np.column_stack([gain, gain[::-1]]))
    model._read_bodies()
    model.drive(DT)
    assert model._write.tobytes() == numpy_drive(model, DT).tobytes()


@pytest.mark.parametrize("mode", ["heading", "turn_rate"])
@pytest.mark.parametrize("worlds", [1, 3])
def test_a_held_command_and_a_state_are_what_numpy_makes_of_them(mode, worlds):
    """`DiffDrive.set_command` holds, bit for bit, what np.where makes of the command (the robots not
    alive at rest: speed, turn cap and turn rate 0; a heading kept for every robot), and `state`
    reads what numpy makes of the bodies (position, vx cos + vy sin, turn rate)."""
    rng = np.random.default_rng(worlds)
    n = 5 * worlds
    spaces = [build_space(NO_WALLS) for _ in range(worlds)]
    model = DiffDrive(SPEC, spread_out(n), spaces)
    for body in (body for space in spaces for body in space.bodies):
        body.angle, body.angular_velocity = rng.uniform(-9.0, 9.0), rng.normal()
        body.velocity = tuple(rng.normal(size=2))
    speed, steer = rng.normal(size=n), np.where(rng.random(n) < 0.2, -0.0, rng.normal(size=n))
    alive = rng.random(n) < 0.7
    model.set_command(Command(speed, heading=steer) if mode == "heading" else Command(speed, turn_rate=steer),
                      alive)
    law, shape = drive_law, (worlds, n // worlds)
    here = alive.reshape(shape)
    assert model._targets[law.SPEED].tobytes() == np.where(here, speed.reshape(shape), 0.0).tobytes()
    assert model._targets[law.TURN_CAP].tobytes() == np.where(here, turn_rate_cap(SPEC), 0.0).tobytes()
    held = law.HEADING if mode == "heading" else law.TURN_RATE
    want = steer.reshape(shape) if mode == "heading" else np.where(here, steer.reshape(shape), 0.0)
    assert model._targets[held].tobytes() == want.tobytes()
    state = model.state()
    bodies = [body for space in spaces for body in space.bodies][:n]
    angle = np.array([body.angle for body in bodies])
    vx, vy = np.array([body.velocity for body in bodies]).T
    assert state.position.tobytes() == np.array([body.position for body in bodies]).tobytes()
    assert state.heading.tobytes() == angle.tobytes()
    assert state.speed.tobytes() == (vx * np.cos(angle) + vy * np.sin(angle)).tobytes()
    assert state.turn_rate.tobytes() == np.array([body.angular_velocity for body in bodies]).tobytes()


def test_whole_runs_move_the_same_driven_by_the_law_in_numpy(monkeypatch):
    """Whole runs, contacts, a failure, wheel noise and slowing while turning included."""
    doc = shipped_doc("sweep_failure")
    doc["event"][0]["at"] = 30.0
    doc["run"]["duration"] = 60.0
    doc["robots"] |= {"model": "diff_drive", "radius": 0.45, "diff_drive": {"slow_while_turning": True}}
    doc["noise"] = {"wheel": 0.05}
    world = make_world(doc)
    compiled = simulate(world)
    assert compiled.trajectory.alive[-1].sum() == world.team_size - 1

    def in_numpy(model, dt):
        model._write[...] = numpy_drive(model, dt)

    monkeypatch.setattr(DiffDrive, "drive", in_numpy)
    reference = simulate(world)
    for key, array in compiled.trajectory.arrays().items():
        assert array.tobytes() == reference.trajectory.arrays()[key].tobytes(), key
    assert compiled.metrics == reference.metrics and compiled.metrics["min_separation"] < 0.0


@pytest.mark.parametrize("model_class", [DiffDrive, Bicycle, Holonomic])
def test_robot_driven_at_a_wall_stops_at_it(model_class):
    walls = Walls(np.array([[[2.0, -5.0], [2.0, 5.0]]]), ("wall",), ())
    model = model_class(SPEC, np.array([[0.0, 0.0, 0.0]]), build_space(walls))
    model.set_command(Command(np.array([0.8]), heading=np.array([0.0])), np.array([True]))
    face = 2.0 - WALL_RADIUS - SPEC.radius
    deepest = -np.inf
    for _ in range(600):
        model.step_physics(DT)
        deepest = max(deepest, model.state().position[0, 0] - face)
    state = model.state()
    assert deepest <= SPEC.v_max * DT  # one step of travel, before the contact is found
    assert abs(state.position[0, 0] - face) < 0.005
    assert abs(state.speed[0]) < 1e-6


@pytest.mark.parametrize("model_class", [DiffDrive, Bicycle, Holonomic])
def test_discs_do_not_interpenetrate(model_class):
    rng = np.random.default_rng(3)
    n = 12
    square = np.array([[0, 0], [3, 0], [3, 3], [0, 3], [0, 0]], dtype=float)
    walls = Walls(np.stack([square[:-1], square[1:]], axis=1), ("arena",) * (len(square) - 1), ())
    grid = np.stack(np.meshgrid(np.linspace(0.5, 2.5, 4), np.linspace(0.7, 2.3, 3)), -1)
    poses = np.column_stack([grid.reshape(-1, 2), rng.uniform(0, 2 * np.pi, n)])
    model = model_class(SPEC, poses, build_space(walls))
    worst = 0.0
    for k in range(20):  # everyone heads for the centre, then somewhere random
        if k % 5 == 0:
            goal = np.full((n, 2), 1.5) if k == 0 else rng.uniform(0.3, 2.7, (n, 2))
            d = goal - model.state().position
            cmd = Command(np.full(n, 0.8), heading=np.arctan2(d[:, 1], d[:, 0]))
        model.advance(cmd, np.ones(n, dtype=bool), 0.5, 30)
        p = model.state().position
        gap = np.hypot(*(p[:, None] - p[None]).transpose(2, 0, 1)) + np.eye(n) * 9
        worst = max(worst, 2 * SPEC.radius - gap.min())
        assert (np.abs(p - 1.5) <= 1.5 - WALL_RADIUS - SPEC.radius + 0.02).all()  # inside the arena
    assert worst < SPEC.v_max * DT + 0.005


def test_diff_drive_converges_to_the_ideal_unicycle_as_dt_shrinks():
    rng = np.random.default_rng(1)
    K, T = 40, 0.5
    speeds = rng.uniform(0.1, 0.5, K)
    headings = np.cumsum(rng.uniform(-0.4, 0.4, K))
    generous = RobotSpec(wheel_speed_max=1e4, accel_max=1e6, angular_accel_max=1e8,
                         traction=1e6)
    poses = np.array([[0.0, 0.0, 0.0]])
    alive = np.ones(1, dtype=bool)
    ideal = IdealUnicycle(generous, poses)
    for k in range(K):
        ideal.advance(Command(speeds[k:k + 1], heading=headings[k:k + 1]), alive, T, 1)
    errors = []
    for substeps in (15, 30, 60, 120):
        model = DiffDrive(generous, poses, build_space(NO_WALLS))
        for k in range(K):
            model.advance(Command(speeds[k:k + 1], heading=headings[k:k + 1]), alive, T, substeps)
        errors.append(np.hypot(*(model.state().position - ideal.state().position)[0]))
    assert all(b < 0.6 * a for a, b in itertools.pairwise(errors))
    assert errors[1] < 0.005  # 30 substeps = the default dt of 1/60 s at T = 0.5 s


def test_stepper_headings_settle_on_the_grid():
    steps = 20
    q = 2 * np.pi / steps
    rng = np.random.default_rng(0)
    n = 6
    target = rng.uniform(-4, 4, n)
    spec = RobotSpec(v_max=0.8, w_max=1.5, heading_steps=steps)
    poses = spread_out(n)
    alive = np.ones(n, dtype=bool)
    cmd = Command(np.full(n, 0.3), heading=target)
    ideal = IdealUnicycle(spec, poses)
    ideal.advance(cmd, alive, 1.0, 1)
    levels = ideal.state().heading / q
    assert np.array_equal(levels, np.round(levels))
    assert np.array_equal(ideal.state().heading, snap_heading(target, steps))
    physical = DiffDrive(spec, poses, build_space(NO_WALLS))
    for _ in range(5):
        physical.advance(cmd, alive, 1.0, 60)
    err = wrap(physical.state().heading - snap_heading(target, steps))
    assert np.abs(err).max() < 1e-3


def test_failed_robots_brake_and_stay():
    model = DiffDrive(SPEC, spread_out(2), build_space(NO_WALLS))
    model.advance(Command(np.full(2, 0.8), heading=np.zeros(2)), np.ones(2, dtype=bool), 1.0, 60)
    start = model.state().position.copy()
    model.advance(Command(np.full(2, 0.8), heading=np.zeros(2)), np.array([True, False]), 1.0, 60)
    state = model.state()
    assert abs(state.speed[1]) < 1e-9
    moved = np.hypot(*(state.position - start).T)
    assert moved[1] < 0.8 ** 2 / (2 * SPEC.accel_max) + 1e-6  # braking distance
    assert moved[0] > 0.7


def test_a_robot_not_yet_present_touches_nothing():
    poses = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])  # robot 1 waits on robot 0's path
    model = DiffDrive(SPEC, poses, build_space(NO_WALLS))
    model.set_present(np.array([True, False]))
    for _ in range(3):
        model.advance(Command(np.array([0.8, 0.0]), heading=np.zeros(2)), np.array([True, False]), 1.0, 60)
    state = model.state()
    assert state.position[0, 0] > 2.0 and abs(state.position[0, 1]) < 1e-9  # drove straight through
    assert np.allclose(state.position[1], [1.0, 0.0])
    model.set_present(np.ones(2, dtype=bool))  # once present, it is an obstacle again
    model.advance(Command(np.array([-0.8, 0.0]), heading=np.array([np.pi, 0.0])), np.ones(2, dtype=bool), 3.0, 180)
    assert model.state().position[0, 0] > 1.0 + 2 * SPEC.radius - 0.01


def test_slowing_while_turning_keeps_a_reversing_robot_from_driving_off():
    reached = {}
    for slow in (False, True):
        model = DiffDrive(SPEC, np.array([[0.0, 0.0, 0.0]]), build_space(NO_WALLS), slow_while_turning=slow)
        model.set_command(Command(np.array([0.5]), heading=np.array([np.pi])), np.ones(1, dtype=bool))
        xs = []
        for _ in range(180):  # 3 s: the half turn takes pi / 1.5 = 2.1 s
            model.step_physics(1 / 60)
            xs.append(model.state().position[0, 0])
        reached[slow] = max(xs), xs[-1]
    assert reached[False][0] > 0.3  # the plain drive goes the wrong way while it turns
    assert reached[True][0] < 1e-6  # slowed by cos e: no forward motion until |e| < pi / 2
    assert reached[True][1] < -0.1  # and then it goes the commanded way


def test_the_limits_bind_the_drive_and_contacts_may_push_the_body_past_them(monkeypatch):
    """v_max and w_max are the drive's: every velocity it sets is within them, also in a crowd.

    The recorded `speed` and `turn_rate` are the body's measured motion, which
    other robots can push beyond the limits (documented in docs/reliability.md).
    """
    peaks = []
    real = DiffDrive.drive

    def spy(model, dt):
        real(model, dt)
        v, w = model._driven[0], model._driven[1]
        peaks.append((np.abs(v).max(), np.abs(w).max()))

    monkeypatch.setattr(DiffDrive, "drive", spy)
    world = load_world("consensus_random_66", ["robots.model=diff_drive", "robots.speed=0.8",
                                               "robots.v_max=0.8", "robots.w_max=1.5", "run.duration=10"])
    result = simulate(world)
    assert result.status == "ok" and len(peaks) == 20 * 30
    assert max(v for v, _ in peaks) <= 0.8 * (1 + 1e-12) and max(w for _, w in peaks) <= 1.5 * (1 + 1e-12)
    assert result.metrics["min_separation"] < 0.0  # a crowd: the robots are in contact
    assert result.metrics["max_turn_rate"] > 1.5  # and pushes turn bodies faster than the drive (1.89 rad/s)


def test_bulk_space_io_moves_bodies_exactly_as_pymunk_public_calls():
    """SpaceIO's direct C calls read, write and step as pymunk.batch and Space.step do, contacts included,
    for each of the spaces it steps in one call, every field of a body's record (each accessor); a read
    of some fields (`reading`) reads those and leaves the others as they were."""
    from pymunk import batch

    from sim2d.chipmunk import SpaceIO

    f = batch.BodyFields
    fields = f.POSITION | f.VELOCITY | f.ANGLE | f.ANGULAR_VELOCITY | f.FORCE | f.TORQUE
    layout = batch.get_body_layout(fields)
    spaces = []
    for _ in range(3):
        box = np.array([[-1.0, -1.0], [2.5, -1.0], [2.5, 1.5], [-1.0, 1.5], [-1.0, -1.0]])
        space = build_space(Walls(np.stack([box[:-1], box[1:]], axis=1), ("arena",) * (len(box) - 1), ()))
        for i in range(5):
            body = pymunk.Body(1.0, 1.0)
            body.position = (0.3 * i, 0.1 * i)
            space.add(body, pymunk.Circle(body, 0.2))
        spaces.append(space)
    rows = len(spaces[0].bodies) + 1
    read, write = np.zeros((2, rows + 1, layout.float_stride)), np.zeros((2, rows, layout.float_stride))
    io = SpaceIO(spaces[1:], fields, list(read), fields, list(write))
    public_read, public_write = batch.Buffer(), batch.Buffer()
    public_array = np.zeros((rows, layout.float_stride))
    public_write.set_float_buf(public_array.reshape(-1))
    v = layout[batch.BodyFields.VELOCITY][0]
    some = io.reading(f.ANGLE | f.VELOCITY)
    unread = np.ones(layout.float_stride, dtype=bool)
    for field in (f.ANGLE, f.VELOCITY):
        at, size = layout[field]
        unread[at:at + size] = False
    contacts = 0
    for step in range(200):
        public_read.clear()
        batch.get_space_bodies(spaces[0], fields, public_read)
        got = np.frombuffer(public_read.float_buf()).reshape(rows, -1)
        if step % 2:
            io.read()
        else:
            before = read.copy()
            io.read(some)
            for b in range(2):
                assert read[b][:rows, ~unread].tobytes() == got[:, ~unread].tobytes(), (b, step)
                assert read[b][:, unread].tobytes() == before[b][:, unread].tobytes(), (b, step)
            io.read()
        for b in range(2):
            assert read[b, :rows].tobytes() == got.tobytes(), (b, step)
        push = np.zeros((rows, 2))
        push[:5] = [np.cos(step / 9 + i), np.sin(step / 7 - i)]
        for array in (public_array, *write):
            array[:] = got
            array[:, v:v + 2] += push
        batch.set_space_bodies(spaces[0], fields, public_write)
        spaces[0].step(1 / 60)
        io.write_and_step(1 / 60)
        arbiters = batch.Buffer()
        batch.get_space_arbiters(spaces[2], batch.ArbiterFields.BODY_A_ID, arbiters)
        contacts += len(arbiters.int_buf()) > 0
    assert contacts > 100  # the discs pushed each other and the walls most of the time


def test_bulk_space_io_refuses_a_slab_it_cannot_fill_in_place_and_steps_a_space_of_no_bodies():
    from pymunk import batch

    from sim2d.chipmunk import SpaceIO

    space = pymunk.Space()
    for i in range(3):
        body = pymunk.Body(1.0, 1.0)
        body.position = (float(i), 0.0)
        space.add(body, pymunk.Circle(body, 0.2))
    fields = batch.BodyFields.POSITION
    good = np.zeros((3, 2))  # a record for each body (the space has no static body: no wall asked for one)
    for bad in (np.zeros((2, 2)), np.zeros((6, 2))[::2], np.zeros((3, 3)), np.zeros((3, 2), dtype=np.float32)):
        with pytest.raises(ValueError, match=re.escape(f"at least 3 records of 2 floats, not {bad.dtype} "
                                                       f"{bad.shape}")):
            SpaceIO([space], fields, [bad], fields, [good])
    with pytest.raises(ValueError, match="BODY_ID"):
        SpaceIO([space], fields | batch.BodyFields.BODY_ID, [good], fields, [good])
    with pytest.raises(ValueError, match="not all among the read fields"):
        SpaceIO([space], fields, [good], fields, [good]).reading(fields | batch.BodyFields.ANGLE)
    empty = pymunk.Space()  # a space of no bodies is stepped all the same
    io = SpaceIO([space, empty], fields, [good, np.zeros((0, 2))], fields, [good.copy(), np.zeros((0, 2))])
    io.read()
    io.write_and_step(0.25)
    assert good[:, 0].tolist() == [0.0, 1.0, 2.0] and space.current_time_step == empty.current_time_step == 0.25


CONCAVE = {  # U (cavity 1 m wide and deep), L, and a bar with a V notch in its top face
    "U": np.array([(0, 0), (3, 0), (3, 2), (2, 2), (2, 1), (1, 1), (1, 2), (0, 2)], float),
    "L": np.array([(0, 0), (2, 0), (2, 0.5), (0.5, 0.5), (0.5, 2), (0, 2)], float),
    "notch": np.array([(0, 0), (4, 0), (4, 1), (2.4, 1), (2, 0.4), (1.6, 1), (0, 1)], float),
}


@pytest.mark.parametrize("name", CONCAVE)
def test_a_concave_obstacle_is_convex_pieces_whose_union_is_exactly_it(name):
    import shapely

    from sim2d.sim.space import convex_pieces

    polygon = shapely.Polygon(CONCAVE[name])
    pieces = [shapely.Polygon(p) for p in convex_pieces(CONCAVE[name])]
    assert len(pieces) > 1 and all(p.equals(p.convex_hull) for p in pieces)
    assert shapely.union_all(pieces).symmetric_difference(polygon).area < 1e-12
    assert sum(p.area for p in pieces) == pytest.approx(polygon.area)  # no piece overlaps another


def test_a_robot_in_the_cavity_of_a_u_stays_there_and_drives_to_its_true_face():
    """Given to pymunk whole, the U was its hull: a robot placed legally in the cavity was thrown out at
    34.6 m/s, and one driven into it stopped at the hull's face."""
    walls = Walls(np.empty((0, 2, 2)), (), (CONCAVE["U"],))
    model = DiffDrive(SPEC, np.array([[1.5, 1.6, -np.pi / 2]]), build_space(walls))
    model.set_command(Command(np.array([0.0]), heading=np.array([-np.pi / 2])), np.array([True]))
    for _ in range(60):
        model.step_physics(DT)
    assert np.hypot(*(model.state().position[0] - [1.5, 1.6])) < 1e-9
    model.set_command(Command(np.array([0.5]), heading=np.array([-np.pi / 2])), np.array([True]))
    for _ in range(300):
        model.step_physics(DT)
    state = model.state()  # at the cavity's floor, y = 1: the disc rests on it
    assert state.position[0, 1] - SPEC.radius - 1.0 == pytest.approx(0.0, abs=0.005)
    assert abs(state.speed[0]) < 1e-6


@pytest.mark.parametrize("name", ["L", "notch"])
def test_a_robot_driven_into_a_concave_corner_reaches_the_true_faces(name):
    import shapely

    polygon = shapely.Polygon(CONCAVE[name])
    start, heading = {"L": ((1.5, 1.5), -3 * np.pi / 4), "notch": ((2.0, 2.0), -np.pi / 2)}[name]
    walls = Walls(np.empty((0, 2, 2)), (), (CONCAVE[name],))
    model = DiffDrive(SPEC, np.array([[*start, heading]]), build_space(walls))
    model.set_command(Command(np.array([0.5]), heading=np.array([heading])), np.array([True]))
    for _ in range(600):
        model.step_physics(DT)
    gap = polygon.distance(shapely.Point(model.state().position[0])) - SPEC.radius
    assert abs(gap) < 0.005  # at the polygon itself, neither short of it nor in it
