"""`sim2d.robotarium.Robotarium`: the Robotarium's argument checks and call order, its kinematics where
no contact occurs (against the Robotarium's own simulator, `rps.robotarium`), bodies where they
collide, the sensors, the checks it prints, and the run folder an experiment leaves."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
import rps.robotarium as rps_robotarium

import sim2d.robotarium as robotarium
from sim2d import Simulation, read_trajectory, read_world
from sim2d.robotarium import gritsbot as g
from sim2d.robotarium import sensors
from sim2d.robotarium.api import threshold, uni_to_diff
from sim2d.world.loading import world_of

STARTS = np.array([[-1.0, 0.0, 1.0], [0.0, 0.3, -0.2], [0.3, -2.0, 2.5]])


def new(tmp_path, n=3, starts=STARTS, **kwargs):
    return robotarium.Robotarium(number_of_robots=n, show_figure=False, sim_in_real_time=False,
                                 initial_conditions=starts.copy(), out=tmp_path / "run", **kwargs)


def drive(r, commands: np.ndarray) -> np.ndarray:
    """Poses (K, 3, N) before each of the K steps with commands (K, 2, N)."""
    poses = []
    for command in commands:
        poses.append(np.array(r.get_poses(), copy=True))
        r.set_velocities(np.arange(command.shape[1]), command.copy())
        r.step()
    return np.array(poses)


def held_commands(seed: int, steps: int = 600, hold: int = 60, n: int = 3) -> np.ndarray:
    """(steps, 2, n) unicycle commands within the wheel limits, each held for `hold` steps."""
    rng = np.random.default_rng(seed)
    v, w = rng.uniform(-0.1, 0.1, (steps // hold, n)), rng.uniform(-1.5, 1.5, (steps // hold, n))
    commands = np.repeat(np.stack([v, w], axis=1), hold, axis=0)
    assert np.abs(uni_to_diff(commands.transpose(1, 0, 2).reshape(2, -1))).max() < g.MAX_WHEEL_VELOCITY
    return commands


def lag_bound(commands: np.ndarray) -> np.ndarray:
    """Per robot, how far a robot whose wheel rims accelerate at most ACCELERATION_LIMIT (its turn
    rate at 2 a / BASE_LENGTH, both ramped together) can end from the kinematic unicycle that takes
    each command at once (docs/robotarium.md, "Kinematics"): each change (dv, dw) is reached after
    tau = max(|dv| / a, |dw| / alpha), the speed lagging |dv| (tau / 2 + dt) of path and the heading
    dw (tau / 2 + dt) for good; each step then goes |v| dt along a heading off by the lags so far."""
    a = g.ACCELERATION_LIMIT
    alpha, dt = 2 * a / g.BASE_LENGTH, g.TIME_STEP
    previous = np.zeros(commands.shape[1:])
    along = np.zeros(commands.shape[2])
    heading = np.zeros(commands.shape[2])
    across = np.zeros(commands.shape[2])
    for command in commands:
        change = command - previous
        tau = np.maximum(np.abs(change[0]) / a, np.abs(change[1]) / alpha)
        along += np.abs(change[0]) * (tau / 2 + dt)
        after = heading + change[1] * (tau / 2 + dt)
        across += np.abs(command[0]) * dt * np.maximum(np.abs(heading), np.abs(after))
        heading, previous = after, command
    return along + across


@pytest.mark.parametrize("seed", [1, 2])
def test_apart_it_follows_the_robotariums_own_integration(tmp_path, seed):
    """Identical commands from identical starts, robots far apart: with the acceleration limit lifted
    sim2d's bodies move as the Robotarium's simulator integrates its unicycles, to 1e-9 m; with it,
    within the lag the limit allows, and measurably off (the limit is felt)."""
    commands = held_commands(seed)
    reference = drive(rps_robotarium.Robotarium(number_of_robots=3, show_figure=False, sim_in_real_time=False,
                                                initial_conditions=STARTS.copy()), commands)
    lifted = drive(new(tmp_path, acceleration_limit=None), commands)
    assert np.abs(lifted - reference).max() < 1e-9
    limited = drive(new(tmp_path / "limited"), commands)
    off = np.hypot(*(limited[:, :2] - reference[:, :2]).transpose(1, 0, 2)).max(axis=0)
    assert np.all(off <= lag_bound(commands)) and off.max() > 1e-3


def test_where_robots_collide_sim2d_keeps_them_apart_and_the_robotarium_does_not(tmp_path):
    """Two robots driven head on: the Robotarium's unicycles pass through each other; sim2d's discs
    meet and stop (they overlap at most a few millimetres), and sim2d counts the contact."""
    starts = np.array([[-0.5, 0.5], [0.0, 0.0], [0.0, np.pi]])
    commands = np.repeat(np.array([[[0.15, 0.15], [0.0, 0.0]]]), 200, axis=0)
    reference = drive(rps_robotarium.Robotarium(number_of_robots=2, show_figure=False, sim_in_real_time=False,
                                                initial_conditions=starts.copy()), commands)
    r = new(tmp_path, 2, starts)
    ours = drive(r, commands)
    gap = lambda poses: np.hypot(*(poses[:, :2, 0] - poses[:, :2, 1]).T)  # noqa: E731
    assert gap(reference).min() < 0.01  # through each other
    assert gap(ours).min() > g.ROBOT_DIAMETER - 0.006
    assert gap(ours)[-1] < g.ROBOT_DIAMETER + 0.002  # pressed together, not bounced apart
    r.debug()
    measured = json.loads((tmp_path / "run" / "summary.json").read_text())["robotarium"]
    assert measured["robot_contacts"] > 50 and measured["robots_too_close"] > 50


def test_the_robotariums_argument_checks_and_call_order(tmp_path):
    with pytest.raises(AssertionError, match="NumberOfRobots must be an integer"):
        robotarium.Robotarium(number_of_robots=2.0)
    with pytest.raises(AssertionError, match=">= 0 and <= 50"):
        robotarium.Robotarium(number_of_robots=51)
    with pytest.raises(AssertionError, match="3 x 2"):
        robotarium.Robotarium(number_of_robots=2, initial_conditions=np.zeros((2, 2)))
    with pytest.raises(AssertionError, match="ShowFigure must be a boolean"):
        robotarium.Robotarium(number_of_robots=2, show_figure=1)
    with pytest.raises(TypeError, match="show_everything"):
        robotarium.Robotarium(number_of_robots=2, show_everything=True)
    with pytest.raises(ValueError, match="M x 2 x 2"):
        robotarium.Robotarium(number_of_robots=2, obstacles=np.zeros((2, 2)))
    r = new(tmp_path)
    r.get_poses()
    with pytest.raises(AssertionError, match="once per call of step"):
        r.get_poses()
    r.step()
    with pytest.raises(AssertionError, match="call get_poses before calling step"):
        r.step()
    r.get_poses()
    r.set_velocities(np.arange(3), np.array([[np.nan, 0, 0], [0, 0, 0]]))
    with pytest.raises(ValueError, match="robot 0 a non-finite command"):
        r.step()
    with pytest.raises(NotImplementedError, match="get_magnetic_fields"):
        r.get_magnetic_fields()


def test_the_constants_are_the_gritsbots(tmp_path):
    r = new(tmp_path)
    assert (r.TIME_STEP, r.ROBOT_DIAMETER, r.WHEEL_RADIUS, r.BASE_LENGTH, r.MAX_LINEAR_VELOCITY) == (
        0.033, 0.11, 0.016, 0.105, 0.2)
    assert r.BOUNDARIES.tolist() == [-1.6, 1.6, -1.0, 1.0] and r.MAX_WHEEL_VELOCITY == 12.5
    world = r._world
    assert world.robots.model == "diff_drive" and world.run.substeps == 1
    assert world.robots.wheel_speed_max * world.robots.wheel_radius == pytest.approx(0.2)


def test_thresholding_clips_each_wheel_as_the_robotarium_does():
    commands = np.array([[0.3, 0.1, -0.2, 0.0], [0.0, 5.0, 1.0, -20.0]])
    wheels = uni_to_diff(threshold(commands))
    assert np.abs(wheels).max() == pytest.approx(g.MAX_WHEEL_VELOCITY)
    expected = np.clip(uni_to_diff(commands), -12.5, 12.5)
    assert np.allclose(wheels, expected, atol=1e-12)


def test_a_distance_sensor_reads_the_wall_and_the_robot_ahead():
    """The true distance from each sensor's mount along its ray (noise-free geometry)."""
    poses = np.array([[0.0, 0.0], [0.0, 0.8], [0.0, 0.0]])  # robot 1 straight above robot 0
    wall = np.array([[[0.5, -1.0], [0.5, 1.0]]])
    true = sensors.true_distances(poses, wall, g.ROBOT_DIAMETER / 2)
    mount = 0.05 + g.CENTER_OFFSET
    assert true[3, 0] == pytest.approx(0.5 - mount)  # ahead: the wall
    half_chord = np.sqrt((g.ROBOT_DIAMETER / 2) ** 2 - g.CENTER_OFFSET ** 2)  # the ray passes 1 cm off its centre
    assert true[1, 0] == pytest.approx(0.8 - 0.06 - half_chord)  # left: robot 1's disc
    assert true[5, 0] == np.inf  # right: nothing within 1.2 m
    assert true[2, 0] == pytest.approx((0.5 - 0.04 - g.CENTER_OFFSET) * np.sqrt(2))  # at pi/4, from (0.05, 0.05)


def test_the_sensor_noise_is_the_robotariums_model():
    """Over 10^5 readings of a wall 0.5 m away: the dropout and outlier rates, and the spread."""
    rng = np.random.default_rng(0)
    readings = sensors.distances(np.full((7, 15_000), 0.5), rng)
    dropped = np.mean(readings == -1)
    assert dropped == pytest.approx(g.DISTANCE_SENSOR_DROPOUT_PROB, abs=0.003)
    nominal = readings[np.abs(readings - 0.5) < 0.1]
    assert np.std(nominal) == pytest.approx(g.DISTANCE_SENSOR_ERROR * 0.5, rel=0.05)
    assert np.mean(np.abs(readings[readings >= 0] - 0.5) > 0.1) == pytest.approx(
        g.DISTANCE_SENSOR_OUTLIER_PROB * 5 / 6, abs=0.003)  # outliers farther than 0.1 m: 5/6 of the range


def test_the_encoders_count_the_wheel_turns_of_the_motion(tmp_path):
    r = new(tmp_path, 1, np.zeros((3, 1)))
    drive(r, np.repeat(np.array([[[0.1], [0.0]]]), 100, axis=0))
    x = r.get_poses()
    counts = x[0, 0] / g.WHEEL_RADIUS * g.ENCODER_COUNTS_PER_REVOLUTION * g.MOTOR_GEAR_RATIO / (2 * np.pi)
    sigma = g.ENCODER_NOISE_STD * np.sqrt(counts / 100) * np.sqrt(100)  # 100 steps' noise, summed
    assert np.abs(r.get_encoders()[:, 0] - counts).max() < 5 * sigma  # of ~9,100 counts: within 120
    assert r.get_gyros()[2, 0] == pytest.approx(0.0, abs=0.01)
    assert r.get_accelerations()[2, 0] == pytest.approx(-9.81, abs=0.3)
    assert r.get_orientations()[0] == pytest.approx(0.0, abs=2.0) or r.get_orientations()[0] > 358.0


def test_the_run_folder_is_an_ordinary_run_and_cannot_be_run_again_by_itself(tmp_path):
    r = new(tmp_path)
    drive(r, held_commands(3, steps=90, hold=30))
    r.debug()
    folder = tmp_path / "run"
    traj = read_trajectory(folder)
    world = read_world(folder)
    assert traj.periods == 90 and world.run.periods == 90 and world.controller.name == "external"
    assert (folder / "figure.png").is_file()
    sim = Simulation(world_of(world))
    sim.reset()
    sim.step()
    assert "the controller 'external' has no law" in sim.error


def test_an_experiment_that_never_calls_debug_still_leaves_its_folder(tmp_path):
    """The folder is written when the script ends, whether it calls debug() or not, and when it fails."""
    script = tmp_path / "experiment.py"
    script.write_text(
        "import numpy as np\nimport sim2d.robotarium as robotarium\n"
        "r = robotarium.Robotarium(number_of_robots=2, sim_in_real_time=False)\n"
        "for _ in range(20):\n    r.get_poses()\n    r.set_velocities(np.arange(2), np.ones((2, 2)) * 0.1)\n    r.step()\n"
        "raise SystemExit('the script failed here')\n", encoding="utf-8")
    done = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True,
                          env={"SIM2D_ROBOTARIUM_OUT": str(tmp_path / "out"), "PATH": "/usr/bin:/bin"}, timeout=120)
    assert done.returncode == 1 and "the script failed here" in done.stderr
    assert read_trajectory(tmp_path / "out").periods == 20


def test_show_figure_is_the_live_page_and_the_scripts_drawing_lands_in_the_folder(tmp_path):
    """show_figure=True serves the live page, which watches each step and refuses to steer; what a
    script draws on `_axes_handle` (matplotlib axes of the arena) is saved as figure.png."""
    from matplotlib.axes import Axes
    from matplotlib.patches import Circle

    from tests.watching import watch_three_steps

    r = robotarium.Robotarium(number_of_robots=2, show_figure=True, sim_in_real_time=False,
                              initial_conditions=np.array([[-0.5, 0.5], [0.0, 0.0], [0.0, 0.0]]),
                              out=tmp_path / "run")
    assert isinstance(r._axes_handle, Axes)
    r._axes_handle.add_patch(Circle((0.0, 0.5), 0.1, color="tab:red"))
    scene, first, later, note = watch_three_steps(r._watch.server, lambda: drive(r, np.zeros((3, 2, 2))))
    assert scene["n"] == 2 and (first, later) == (0, 3)
    assert note["kind"] == "refused" and "Robotarium script" in note["data"]
    r.debug()
    assert r._watch.server is None
    from matplotlib.image import imread

    picture = imread(tmp_path / "run" / "figure.png")
    red = (picture[..., 0] > 0.7) & (picture[..., 1] < 0.4) & (picture[..., 2] < 0.4)
    assert red.sum() > 100  # the script's circle is in the saved figure


def test_in_real_time_a_step_takes_the_robotariums_time_step(tmp_path):
    import time

    r = robotarium.Robotarium(number_of_robots=2, sim_in_real_time=True, out=tmp_path / "run",
                              initial_conditions=np.array([[-0.5, 0.5], [0.0, 0.0], [0.0, 0.0]]))
    started = time.perf_counter()
    drive(r, np.zeros((30, 2, 2)))
    assert time.perf_counter() - started >= 29 * g.TIME_STEP
