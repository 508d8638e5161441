"""The Robotarium's Python API on sim2d's physics: `Robotarium`, as `rps.robotarium.Robotarium` is used.

An experiment script written for the Robotarium runs on sim2d with one line
changed, `import rps.robotarium as robotarium` to
`import sim2d.robotarium as robotarium`. Its robots are `diff_drive` discs
with the GRITSbot's constants (`sim2d.robotarium.gritsbot`), stepped by
forward Euler at the Robotarium's time step as its own simulator steps
them, but with bodies: they collide, push and stall against the obstacles
instead of passing through. docs/robotarium.md says what differs and why.
"""

from __future__ import annotations

import atexit
import os
import sys
import time
import weakref
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from sim2d.output.results import write_run
from sim2d.robotarium import gritsbot as g
from sim2d.robotarium import sensors
from sim2d.sim.simulation import Simulation
from sim2d.types import Command, wrap
from sim2d.world.loading import validate_world, world_of

OUT_VARIABLE = "SIM2D_ROBOTARIUM_OUT"  # where an experiment's run folder goes, if not `out=`
WATCHING = "a Robotarium script drives this run: the page only watches it"
TOUCH = 1e-3  # m: surfaces this close are in contact (pymunk's collision slop)
DRAWING = {"skip_initialization", "show_arena_boundaries", "show_robot_patches", "show_distance_endpoints",
           "show_distance_rays", "show_obstacles"}  # the Robotarium's switches of its own drawing: ignored
NO_POSES = np.array([])  # the Robotarium's default initial conditions: none given (never written to)


LIVE: weakref.WeakSet[Robotarium] = weakref.WeakSet()  # experiments whose folders are written at exit


@atexit.register
def _write_live() -> None:
    """When Python exits, the folder of every experiment still held that has not written it (a script
    that never called debug(), or that failed)."""
    for experiment in list(LIVE):
        experiment._write()


def _script() -> str:
    """The running script's path, or "python" for an interactive session."""
    main = sys.modules.get("__main__")
    return str(getattr(main, "__file__", "") or "python")


def random_poses(n: int, rng: np.random.Generator, spacing: float = 0.5, width: float = 2.75,
                 height: float = 1.75) -> np.ndarray:
    """(3, n) poses at least `spacing` apart in the width x height box at the arena's centre, headings
    uniform: what the Robotarium draws when a script gives no initial conditions (drawn one robot
    at a time; the spacing is halved whenever 1000 draws find no room)."""
    poses = np.zeros((3, n))
    for i in range(n):
        tries = 0
        while True:
            x, y = rng.uniform(-width / 2, width / 2), rng.uniform(-height / 2, height / 2)
            if i == 0 or np.min(np.hypot(poses[0, :i] - x, poses[1, :i] - y)) >= spacing:
                break
            tries += 1
            if tries % 1000 == 0:
                spacing /= 2
        poses[:, i] = x, y, rng.uniform(-np.pi, np.pi)
    return poses


class Robotarium:
    """The Robotarium's `Robotarium(**kwargs)` on sim2d (see the module docstring).

    Arguments as the Robotarium's: `number_of_robots` (0 to 50),
    `show_figure`, `sim_in_real_time`, `initial_conditions` (3 x N),
    `use_distance_sensors`, `obstacles` (M x 2 x 2 segments, [k, 0] the start
    and [k, 1] the end), and the drawing switches, accepted and ignored
    (`skip_initialization`, `show_*`): sim2d starts the robots at their
    initial conditions. sim2d's own, all optional: `seed` (the run's seed:
    its random starts and sensor noise), `out` (the run folder; else
    $SIM2D_ROBOTARIUM_OUT, else renders/robotarium/SCRIPT), and
    `acceleration_limit` (m/s^2 at each wheel's rim, `gritsbot.ACCELERATION_LIMIT`;
    None lifts it).
    """

    TIME_STEP = g.TIME_STEP
    MAX_LINEAR_VELOCITY = g.MAX_LINEAR_VELOCITY
    ROBOT_DIAMETER = g.ROBOT_DIAMETER
    WHEEL_RADIUS = g.WHEEL_RADIUS
    BASE_LENGTH = g.BASE_LENGTH
    COLLISION_DIAMETER = g.COLLISION_DIAMETER
    COLLISION_OFFSET = g.COLLISION_OFFSET
    BOUNDARIES = g.BOUNDARIES
    CENTER_OFFSET = g.CENTER_OFFSET
    DISTANCE_SENSOR_ERROR = g.DISTANCE_SENSOR_ERROR
    DISTANCE_SENSOR_DROPOUT_PROB = g.DISTANCE_SENSOR_DROPOUT_PROB
    DISTANCE_SENSOR_OUTLIER_PROB = g.DISTANCE_SENSOR_OUTLIER_PROB
    DISTANCE_SENSOR_RANGE = g.DISTANCE_SENSOR_RANGE
    DISTANCE_SENSORS_ORIENTATION = g.DISTANCE_SENSORS_ORIENTATION
    ENCODER_COUNTS_PER_REVOLUTION = g.ENCODER_COUNTS_PER_REVOLUTION
    MOTOR_GEAR_RATIO = g.MOTOR_GEAR_RATIO
    IMU_ORIENTATION = g.IMU_ORIENTATION
    ENCODER_NOISE_STD = g.ENCODER_NOISE_STD
    ACCELEROMETER_NOISE_STDS = g.ACCELEROMETER_NOISE_STDS
    GYRO_NOISE_STDS = g.GYRO_NOISE_STDS
    ORIENTATION_NOISE_STD = g.ORIENTATION_NOISE_STD
    MAX_WHEEL_VELOCITY = g.MAX_WHEEL_VELOCITY
    MAX_ANGULAR_VELOCITY = g.MAX_ANGULAR_VELOCITY

    def __init__(self, number_of_robots: int = -1, show_figure: bool = False, sim_in_real_time: bool = True,
                 initial_conditions: np.ndarray = NO_POSES, use_distance_sensors: bool = False,
                 obstacles: np.ndarray | None = None, *, seed: int = 0, out: str | Path | None = None,
                 acceleration_limit: float | None = g.ACCELERATION_LIMIT, **drawing: Any) -> None:
        # the Robotarium's argument checks, in its words
        assert isinstance(number_of_robots, int), ("NumberOfRobots must be an integer. Received type "
                                                   f"{type(number_of_robots).__name__}.")
        assert isinstance(show_figure, bool), ("ShowFigure must be a boolean. Received type "
                                               f"{type(show_figure).__name__}.")
        assert isinstance(sim_in_real_time, bool), ("SimInRealTime must be a boolean. Received type "
                                                    f"{type(sim_in_real_time).__name__}.")
        assert isinstance(use_distance_sensors, bool), ("UseDistanceSensors must be a boolean. Received type "
                                                        f"{type(use_distance_sensors).__name__}.")
        assert isinstance(initial_conditions, np.ndarray), (
            f"InitialConditions must be a numpy ndarray. Received type {type(initial_conditions).__name__}.")
        assert 0 <= number_of_robots <= g.MAX_ROBOTS, "Number of robots must be >= 0 and <= 50"
        if initial_conditions.size > 0:
            assert initial_conditions.shape == (3, number_of_robots), (
                "Initial conditions must be a 3 x N array, N the number of robots: expected 3 x "
                f"{number_of_robots}, received {' x '.join(map(str, initial_conditions.shape))}.")
        unknown = sorted(set(drawing) - DRAWING)
        if unknown:
            raise TypeError(f"Robotarium() got unexpected keyword arguments: {', '.join(unknown)}")
        if obstacles is not None:
            obstacles = np.asarray(obstacles, dtype=float)
            if obstacles.ndim != 3 or obstacles.shape[1:] != (2, 2) or not np.isfinite(obstacles).all():
                raise ValueError("obstacles must be a finite M x 2 x 2 array of segments ([k, 0] the start "
                                 f"[x, y], [k, 1] the end), got shape {obstacles.shape}")
            obstacles = obstacles[~np.all(obstacles[:, 0] == obstacles[:, 1], axis=1)]  # points are no walls
        self.number_of_robots = n = number_of_robots
        self.show_figure = show_figure
        self.obstacles = obstacles
        self._real_time = sim_in_real_time
        self._sensing = use_distance_sensors
        self._source = _script()
        self._out = Path(out or os.environ.get(OUT_VARIABLE) or
                         Path("renders") / "robotarium" / (Path(self._source).stem or "python"))
        rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(1)[0])
        self._rng = rng
        poses = (initial_conditions.astype(float) if initial_conditions.size > 0
                 else random_poses(n, rng))
        doc = g.world_doc(poses, obstacles, seed, acceleration_limit, self._source)
        name = f"robotarium-{Path(self._source).stem or 'python'}"
        self._world = world_of(validate_world(doc, self._source, name))
        self._sim = Simulation(self._world)
        self._sim.reset()
        self._segments = np.zeros((0, 2, 2)) if obstacles is None else obstacles
        self._poses = self._read_poses()
        self._velocities = np.zeros((2, n))
        self._speed = np.zeros(n)
        self._turn_rate = np.zeros(n)
        self._distances = np.full((7, n), np.nan)
        self._distance_endpoints = np.full((2, 7, n), np.nan)
        self._accelerations = np.zeros((3, n))
        self._gyros = np.zeros((3, n))
        self._orientations = np.zeros(n)
        self._encoders = np.zeros((2, n))
        self._leds = np.zeros((3, n))
        self._errors: dict[str, int] = {}
        self._measured = {"robot_contacts": 0, "wall_contacts": 0, "stalls": 0, "deepest_overlap": 0.0}
        self._iteration = 0
        self._called_step_already = True
        self._checked_poses_already = False
        self._written = False
        self._previous_render_time = time.perf_counter()
        self._watch = None
        self._fig, self._axes_handle = self._figure()
        if show_figure:
            from sim2d.live.watch import Watch

            self._watch = Watch(self._world, WATCHING)
            self._watch.show(self._sim)
        LIVE.add(self)

    def _figure(self):
        """A matplotlib figure of the arena (off screen): scripts draw on its axes, `_axes_handle`,
        and it is saved with the robots' final poses into the run folder as figure.png."""
        from matplotlib.figure import Figure
        from matplotlib.patches import Rectangle

        b = g.BOUNDARIES
        fig = Figure(figsize=(8.0, 5.0))
        ax = fig.add_axes((0.01, 0.01, 0.98, 0.98))
        ax.set_aspect("equal")
        ax.set_xlim(b[0] - 0.05, b[1] + 0.05)
        ax.set_ylim(b[2] - 0.05, b[3] + 0.05)
        ax.axis("off")
        ax.add_patch(Rectangle((b[0], b[2]), b[1] - b[0], b[3] - b[2], fill=False, linewidth=2))
        for a, z in self._segments:
            ax.plot([a[0], z[0]], [a[1], z[1]], color="0.5", linewidth=4)
        return fig, ax

    def _read_poses(self) -> np.ndarray:
        state = self._sim.observation.state
        return np.vstack([state.position.T, wrap(state.heading)])

    # ---- the Robotarium's API ------------------------------------------------------------------

    def get_poses(self) -> np.ndarray:
        """(3, N) every robot's [x; y; theta], theta in [-pi, pi]: once per step()."""
        assert not self._checked_poses_already, "Can only call get_poses() once per call of step()!"
        self._called_step_already = False
        self._checked_poses_already = True
        return self._poses.copy()

    def set_velocities(self, ids: Any, velocities: np.ndarray) -> None:
        """Set the unicycle commands (2, len(ids)): [v (m/s); w (rad/s)] for the robots `ids`, held
        until changed; thresholded at step() to the wheel-speed limit, as the Robotarium does."""
        velocities = np.asarray(velocities, dtype=float)
        assert velocities.shape[1] <= self.number_of_robots, (
            f"Column count of velocities ({velocities.shape[1]}) must be <= number_of_robots "
            f"({self.number_of_robots})")
        self._velocities[:, ids] = velocities

    def step(self) -> None:
        """One time step: the Robotarium's checks, then its thresholding, then TIME_STEP of sim2d
        physics with the commands held, then the sensors."""
        assert not self._called_step_already, "Make sure you call get_poses before calling step()!"
        self._called_step_already = True
        self._checked_poses_already = False
        if self._iteration >= g.MAX_ITERATIONS:
            raise RuntimeError(f"sim2d.robotarium: an experiment runs at most {g.MAX_ITERATIONS} iterations "
                               f"({g.MAX_ITERATIONS * g.TIME_STEP:.0f} s)")
        if not np.isfinite(self._velocities).all():
            bad = int(np.flatnonzero(~np.isfinite(self._velocities).all(axis=0))[0])
            raise ValueError(f"set_velocities gave robot {bad} a non-finite command "
                             f"{self._velocities[:, bad].tolist()} (iteration {self._iteration})")
        self._validate()
        self._iteration += 1
        self._velocities = threshold(self._velocities)
        before = self._poses
        speed_before, turn_before = self._speed, self._turn_rate
        obs = self._sim.step(Command(self._velocities[0].copy(), turn_rate=self._velocities[1].copy()))
        if self._sim.error is not None:
            self._write()
            raise RuntimeError(f"sim2d.robotarium: the run stopped: {self._sim.error}")
        self._poses = self._read_poses()
        self._speed, self._turn_rate = obs.state.speed.copy(), obs.state.turn_rate.copy()
        self._measure(self._velocities[0])
        rng = self._rng
        if self._sensing:
            true = sensors.true_distances(self._poses, self._segments, g.ROBOT_DIAMETER / 2)
            self._distances = sensors.distances(true, rng)
            self._distance_endpoints = sensors.endpoints(self._poses, self._distances)
        self._encoders += sensors.encoder_counts(sensors.wheel_turns(before, self._poses), rng)
        self._accelerations = sensors.accelerations(self._speed, self._turn_rate, speed_before, turn_before,
                                                    rng)
        self._gyros = sensors.gyros(self._turn_rate, rng)
        self._orientations = sensors.orientations(self._poses[2], rng)
        if self._watch is not None:
            self._watch.show(self._sim)
        if self._real_time:
            wait = g.TIME_STEP - (time.perf_counter() - self._previous_render_time)
            if wait > 0:
                time.sleep(wait)
            self._previous_render_time = time.perf_counter()

    def get_distances(self) -> np.ndarray:
        """(7, N) distance sensor readings (m), -1 where nothing is in range or a reading dropped out;
        NaN before the first step or without `use_distance_sensors`."""
        return self._distances.copy()

    def get_distance_endpoints(self) -> np.ndarray:
        """(2, 7, N) the point each distance reading puts its obstacle at, NaN where there is none."""
        return self._distance_endpoints.copy()

    def get_encoders(self) -> np.ndarray:
        """(2, N) int32 encoder counts of the left and right wheel since the start (the wheel turns that
        roll each body's actual motion, no wheel slip, with the Robotarium's count noise)."""
        return np.int32(self._encoders)

    def get_accelerations(self) -> np.ndarray:
        """(3, N) accelerometer readings (m/s^2, robot frame, gravity on z) from the bodies' motion."""
        return self._accelerations.copy()

    def get_gyros(self) -> np.ndarray:
        """(3, N) gyroscope readings (rad/s) from the bodies' turn rates."""
        return self._gyros.copy()

    def get_orientations(self) -> np.ndarray:
        """(N,) orientation estimates (degrees, [0, 360)) from the bodies' headings."""
        return self._orientations.copy()

    def get_magnetic_fields(self) -> np.ndarray:
        """Not measured: sim2d has no model of the arena's magnetic field."""
        raise NotImplementedError("get_magnetic_fields: sim2d does not model the Robotarium's magnetic field "
                                  "(its magnetometer readings are a recording of that room)")

    def set_leds(self, ids: Any, leds: np.ndarray) -> None:
        """Kept (3, len(ids)) RGB values; sim2d draws no LEDs."""
        self._leds[:, ids] = leds

    def robot_colormap(self):
        """The colour map the Robotarium colours robots by (matplotlib's tab20)."""
        import matplotlib

        return matplotlib.colormaps["tab20"]

    def debug(self) -> None:
        """Print the Robotarium's verdict on the experiment in its terms, then what sim2d measured that
        the Robotarium's simulator cannot, and write the run folder."""
        print(report(self._iteration, self._errors, self._measured))
        self._write()
        print(f"sim2d: the run's folder -> {self._out}")

    call_at_scripts_end = debug  # the name of earlier Robotarium versions

    # ---- checks, measures and the run folder ---------------------------------------------------

    def _validate(self) -> None:
        """The Robotarium's checks of this step's poses and commands (before thresholding)."""
        p, b = self._poses, g.BOUNDARIES
        errors = self._errors
        if np.any((p[0] < b[0]) | (p[0] > b[1]) | (p[1] < b[2]) | (p[1] > b[3])):
            errors["robots_outside_boundaries"] = errors.get("robots_outside_boundaries", 0) + 1
        centres = p[:2] + g.COLLISION_OFFSET * np.vstack([np.cos(p[2]), np.sin(p[2])])
        gap = np.hypot(*(centres[:, :, None] - centres[:, None, :]))
        close = int(np.count_nonzero(np.triu(gap <= g.COLLISION_DIAMETER, 1)))
        if close:
            errors["robots_too_close"] = errors.get("robots_too_close", 0) + close
        if np.any(np.abs(uni_to_diff(self._velocities)) > g.MAX_WHEEL_VELOCITY):
            errors["exceeded_actuator_limits"] = errors.get("exceeded_actuator_limits", 0) + 1

    def _measure(self, commanded: np.ndarray) -> None:
        """What the bodies did this step that the Robotarium cannot see: robots touching each other
        or a wall (pairs and robots counted per step), how deep they overlap, and stalls (a robot at
        a wall moving at less than half its commanded speed)."""
        m, xy = self._measured, self._poses[:2].T
        r = g.ROBOT_DIAMETER / 2
        gap = np.hypot(*(xy[:, None] - xy[None, :]).transpose(2, 0, 1)) - 2 * r
        pairs = np.triu(gap <= TOUCH, 1)
        m["robot_contacts"] += int(np.count_nonzero(pairs))
        if pairs.any():
            m["deepest_overlap"] = max(m["deepest_overlap"], float(-gap[pairs].min()))
        if len(self._segments):
            a, s = self._segments[:, 0], self._segments[:, 1] - self._segments[:, 0]
            t = np.clip(((xy[:, None] - a[None]) * s[None]).sum(-1) / (s * s).sum(-1), 0.0, 1.0)
            foot = a[None] + t[..., None] * s[None]
            wall = np.hypot(*(xy[:, None] - foot).transpose(2, 0, 1)).min(axis=1) - r - g.WALL_THICKNESS / 2
            at_wall = wall <= TOUCH
            m["wall_contacts"] += int(np.count_nonzero(at_wall))
            if at_wall.any():
                m["deepest_overlap"] = max(m["deepest_overlap"], float(-wall[at_wall].min()))
            stalled = at_wall & (np.abs(commanded) > 0.01) & (np.abs(self._speed) < 0.5 * np.abs(commanded))
            m["stalls"] += int(np.count_nonzero(stalled))

    def _write(self) -> None:
        """The run so far as an ordinary sim2d run folder (its world cut to the iterations run), and
        the script's figure; once (at debug(), or when the script ends)."""
        if self._written:
            return
        self._written = True
        result = self._sim.result()
        periods = max(self._iteration, 1)
        world = world_of(result.world, [f"run.duration={periods * g.TIME_STEP!r}"])
        checks = {"iterations": self._iteration, **self._errors, **self._measured}
        info = {**result.info, "robotarium": checks}
        write_run(replace(result, world=world, info=info), self._out)
        ax = self._axes_handle
        ax.plot(self._poses[0], self._poses[1], "o", color="#FFD700", markeredgecolor="k",
                markersize=ax.get_window_extent().width / (g.BOUNDARIES[1] - g.BOUNDARIES[0] + 0.1)
                * g.ROBOT_DIAMETER * 72 / self._fig.dpi)
        self._fig.savefig(self._out / "figure.png", dpi=100)
        if self._watch is not None:
            self._watch.close()


def uni_to_diff(velocities: np.ndarray) -> np.ndarray:
    """(2, N) left and right wheel speeds (rad/s) of unicycle commands [v; w]."""
    r, b = g.WHEEL_RADIUS, g.BASE_LENGTH
    return np.vstack([(2 * velocities[0] - b * velocities[1]) / (2 * r),
                      (2 * velocities[0] + b * velocities[1]) / (2 * r)])


def threshold(velocities: np.ndarray) -> np.ndarray:
    """Unicycle commands with each wheel's speed clipped to MAX_WHEEL_VELOCITY, as the Robotarium
    thresholds them (a turn and a drive at once lose the turn's share first; the arc is not kept)."""
    wheels = np.clip(uni_to_diff(velocities), -g.MAX_WHEEL_VELOCITY, g.MAX_WHEEL_VELOCITY)
    r, b = g.WHEEL_RADIUS, g.BASE_LENGTH
    return np.vstack([r / 2 * (wheels[0] + wheels[1]), r / b * (wheels[1] - wheels[0])])


def report(iterations: int, errors: dict[str, int], measured: dict[str, float]) -> str:
    """The Robotarium's verdict in its words, then sim2d's measures of the bodies."""
    lines = [f"Your simulation took approximately {iterations * g.TIME_STEP:.2f} real seconds to execute.",
             ""]
    close, out = errors.get("robots_too_close", 0), errors.get("robots_outside_boundaries", 0)
    actuator = errors.get("exceeded_actuator_limits", 0)
    if close + out == 0 and actuator == 0:
        lines.append("No errors or warnings in your simulation!  Your script will run on the Robotarium!")
    elif close + out == 0:
        lines += ["No hard errors detected, your script will run on the Robotarium!",
                  f"WARNING: {actuator} out of {iterations} (~{100 * actuator / max(iterations, 1):.0f}%) "
                  "timesteps had velocity command(s) exceed actuator limits."]
    else:
        lines += ["Errors detected, your script will NOT run on the Robotarium!", "Errors:"]
        if close:
            lines.append(f"\t Simulation had {close} time steps where robots were too close (potential "
                         "collision).")
        if out:
            lines.append(f"\t Simulation had {out} time steps where robots were outside boundaries.")
        if actuator:
            lines.append(f"\t Simulation had {actuator} time steps where the actuator limits were "
                         "exceeded.")
    lines += ["", "sim2d measured what the Robotarium's simulator cannot (its robots pass through each other "
              "and the walls):",
              f"\t robot-robot contacts: {measured['robot_contacts']} (pairs touching, summed over steps)",
              f"\t robot-wall contacts: {measured['wall_contacts']} (robots touching an obstacle, summed "
              "over steps)",
              f"\t stalls against walls: {measured['stalls']} (a robot at a wall moving at less than half "
              "its commanded speed, summed over steps)",
              f"\t deepest overlap of two bodies: {1000 * measured['deepest_overlap']:.1f} mm"]
    return "\n".join(lines)
