"""The typed, immutable description of a scenario, as a world file states it.

Each TOML section is a frozen pydantic model with unknown keys forbidden, so
a typo is an error, never silently ignored. Checks that span sections (an
adjacency matrix against the robot count, event indices, room in the
deployment region) live in `check_world`, which names the key it blames.
These are checks of data alone: nothing here looks up a controller, a
robot model or a task (the loader does that, `sim2d.world.loading`), so a
world read back from a run folder is validated without running any code it
names. The README's "A world file, in short" shows the sections.
"""

from __future__ import annotations

import itertools
import math
from typing import Annotated, Any, Literal

import numpy as np
import shapely
from pydantic import BeforeValidator, ConfigDict, Field, field_validator, model_validator

from sim2d.params import (
    MAX_COORDINATE,
    Bool,
    Coordinate,
    Finite,
    Int,
    Length,
    NonNegativeFinite,
    Parameters,
    Point,
    PositiveFinite,
    Range,
)
from sim2d.types import RobotSpec
from sim2d.world.angles import parse_angle

MAX_ANGLE = 1e6  # rad: an angle is finite and no larger than this
Angle = Annotated[float, BeforeValidator(parse_angle),
                  Field(ge=-MAX_ANGLE, le=MAX_ANGLE, allow_inf_nan=False)]
MIN_LENGTH = 1e-6  # m: boundary segments, the corridor axis and the barrier's span are at least this long
MAX_PERIODS = 1e12  # control periods of one run
MAX_DIAGNOSED_ROBOTS = 500  # dense weight-matrix products beyond this team size are refused
_SPEC = RobotSpec()  # the physical defaults live in one place


class Section(Parameters):
    """A world-file table: frozen, unknown keys forbidden."""


class WorldCheckError(ValueError):
    """A cross-section check failed; `path` is the key it blames."""

    def __init__(self, path: str, message: str) -> None:
        super().__init__(message)
        self.path = path
        self.message = message


def apart(a: Point, b: Point) -> bool:
    """Whether two points are at least MIN_LENGTH apart."""
    return math.hypot(a[0] - b[0], a[1] - b[1]) >= MIN_LENGTH


def _simple_polyline(points: list[Point], what: str) -> list[Point]:
    if not all(apart(a, b) for a, b in itertools.pairwise(points)):
        raise ValueError(f"{what} repeats a point (consecutive points at least {MIN_LENGTH:g} m apart)")
    if not shapely.LineString(points).is_simple:
        raise ValueError(f"{what} crosses itself")
    return points


def valid_polygon(points: list[Point], what: str) -> list[Point]:
    poly = shapely.Polygon(points)
    if not poly.is_valid or poly.area <= 0.0:
        raise ValueError(f"{what} must be a simple polygon with positive area (no self-intersection)")
    return points


class RunSettings(Section):
    """[run]: the three clocks and the seed."""

    duration: PositiveFinite = Field(description="simulated time, s")
    control_period: PositiveFinite = Field(1.0, description="T, s: one controller step")
    physics_dt: PositiveFinite = Field(1.0 / 60.0, description="physics step, s")
    frame_period: PositiveFinite | None = Field(
        None, description="render frame period, s; shorter than control_period, the run also records "
        "the states between control periods")
    seed: Int = Field(0, ge=0, description="the run's seed (a SeedSequence entropy: 0 or more)")
    record_every: Int = Field(
        1, ge=1, description="record every m-th control period's state (and the last period run), for "
        "runs too long or too large to record whole; the metrics are then those of the periods recorded")

    @model_validator(mode="after")
    def _clocks(self) -> RunSettings:
        if self.physics_dt > self.control_period:
            raise ValueError("physics_dt must not exceed control_period")
        periods = self.duration / self.control_period
        if periods > MAX_PERIODS:
            raise ValueError(f"duration / control_period = {periods:.3g} control periods, "
                             f"more than {MAX_PERIODS:.0e}")
        if abs(periods - round(periods)) > 1e-6 * max(1.0, periods):
            raise ValueError("duration must be a whole number of control periods")
        if self.frame_period is not None and self.frame_period < self.control_period:
            samples = self.control_period / self.frame_period
            if abs(samples - round(samples)) > 1e-6 * samples or self.substeps % round(samples):
                raise ValueError(
                    f"frame_period {self.frame_period} s shorter than control_period must divide "
                    f"it into a whole number of frames, each a whole number of physics steps "
                    f"({self.substeps} per period)")
        if self.record_every > 1 and self.samples > 1:
            raise ValueError(f"record_every = {self.record_every} keeps every {self.record_every}-th "
                             f"period, but frame_period {self.frame_period} s records the states between "
                             "every two control periods: give one of them")
        return self

    @property
    def periods(self) -> int:
        """K, the number of control periods."""
        return round(self.duration / self.control_period)

    @property
    def rows(self) -> int:
        """State rows a whole run records: periods 0, m, 2m, ... and the last (m = record_every)."""
        return -(-self.periods // self.record_every) + 1

    @property
    def samples(self) -> int:
        """States recorded per control period: T / frame_period when frames are finer than T, else 1."""
        if self.frame_period is None or self.frame_period >= self.control_period:
            return 1
        return round(self.control_period / self.frame_period)

    @property
    def substeps(self) -> int:
        """Physics steps per control period (physics_dt rounded to divide T)."""
        return max(1, round(self.control_period / self.physics_dt))


class Arena(Section):
    """[arena]: an axis-aligned box of solid walls around the world."""

    min: Point = Field(description="lower-left corner [x, y], m")
    max: Point = Field(description="upper-right corner [x, y], m")
    solid: Bool = Field(True, description="walls the robots of diff_drive collide with")

    @model_validator(mode="after")
    def _ordered(self) -> Arena:
        if not (self.min[0] < self.max[0] and self.min[1] < self.max[1]):
            raise ValueError("min must be below and left of max")
        return self


class Boundary(Section):
    """[[boundary]]: a polyline; vertex order is the sweep direction."""

    name: str | None = Field(None, description="a label for figures")
    points: list[Point] = Field(min_length=2,
        description="the polyline's vertices [x, y], m, in the sweep direction")
    side: Literal["left", "right"] = Field("right",
        description="the side of the direction of travel the team is on")
    solid: Bool = Field(True, description="a wall for diff_drive robots")

    @field_validator("points")
    @classmethod
    def _simple(cls, v: list[Point]) -> list[Point]:
        return _simple_polyline(v, "points")


class Corridor(Section):
    """[corridor]: two parallel solid walls either side of `axis`, `width` apart."""

    axis: tuple[Point, Point] = Field(
        description="two points [x, y] of the centre line, m, in the sweep direction")
    width: Length = Field(description="distance between the walls, m")

    @field_validator("axis")
    @classmethod
    def _distinct(cls, v: tuple[Point, Point]) -> tuple[Point, Point]:
        if not apart(*v):
            raise ValueError(f"axis needs two points at least {MIN_LENGTH:g} m apart")
        return v


class Landmark(Section):
    """[[landmark]]: a named point every robot is told about."""

    name: str = Field(description="the landmark's name")
    at: Point = Field(description="its position [x, y], m")


class Obstacle(Section):
    """[[obstacle]]: a solid polygon."""

    polygon: list[Point] = Field(min_length=3, description="the vertices [x, y], m, of a simple polygon")

    @field_validator("polygon")
    @classmethod
    def _valid(cls, v: list[Point]) -> list[Point]:
        return valid_polygon(v, "polygon")


class MapSpec(Section):
    """[map]: an occupancy grid (a ROS map_server map, or an image) whose occupied cells are solid
    obstacles and whose extent is a solid box around the world (`sim2d.world.maps`)."""

    file: str | None = Field(None, description="a ROS map YAML (image, resolution, origin, "
                             "occupied_thresh, free_thresh, negate), relative to the world file")
    image: str | None = Field(None, description="a PNG or PGM image instead, relative to the world file "
                              "(with resolution and origin here)")
    resolution: PositiveFinite | None = Field(None, description="m per cell (with image)")
    origin: tuple[Coordinate, Coordinate, Finite] | tuple[Coordinate, Coordinate] | None = Field(
        None, description="the lower-left corner of the image [x, y] (m), or [x, y, yaw] with yaw 0 "
        "(with image; default [0, 0])")
    occupied_thresh: Finite = Field(0.65, gt=0.0, lt=1.0, description="a cell is occupied above this "
                                    "occupancy (with image)")
    free_thresh: Finite = Field(0.196, ge=0.0, lt=1.0, description="a cell is free below this occupancy "
                                "(with image)")
    negate: Bool = Field(False, description="white is occupied (with image)")
    unknown: Literal["occupied", "free"] = Field("occupied", description="what cells between the "
                                                 "thresholds count as")
    tolerance: Length = Field(0.05, description="the obstacles' outlines are simplified within this, m")

    @model_validator(mode="after")
    def _one_source(self) -> MapSpec:
        if (self.file is None) == (self.image is None):
            raise ValueError("give exactly one of file (a ROS map YAML) and image")
        if self.image is not None and self.resolution is None:
            raise ValueError("an image needs its resolution (m per cell)")
        if self.file is not None:
            given = [k for k in ("resolution", "origin") if getattr(self, k) is not None]
            given += [k for k in ("occupied_thresh", "free_thresh", "negate")
                      if k in self.model_fields_set]
            if given:
                raise ValueError(f"{', '.join(given)}: set in the map's YAML file, not here")
        if self.origin is not None and len(self.origin) == 3 and self.origin[2] != 0.0:
            raise ValueError("origin: a rotated map (yaw not 0) is not supported")
        if self.free_thresh >= self.occupied_thresh:
            raise ValueError("free_thresh must be below occupied_thresh")
        return self


class Deploy(Section):
    """[robots.deploy]: random in a polygon region, or explicit poses.

    A pose is [x, y, theta], or [x, y] for a heading drawn from `heading`.
    """

    region: list[Point] | None = Field(None, min_length=3,
        description="a polygon [x, y], m, to place the robots in at random")
    heading: tuple[Angle, Angle] = Field((0.0, 2.0 * math.pi),
        description="range [low, high] of the random headings, rad")
    connected: Bool = Field(False, description="redraw until the disk graph of R_c is connected")
    poses: list[tuple[Coordinate, Coordinate, Angle] | tuple[Coordinate, Coordinate]] | None = Field(
        None, description="explicit poses [x, y, theta] (m, rad), or [x, y] for a drawn heading")

    @field_validator("region")
    @classmethod
    def _valid(cls, v: list[Point] | None) -> list[Point] | None:
        return v if v is None else valid_polygon(v, "region")

    @model_validator(mode="after")
    def _one_kind(self) -> Deploy:
        if (self.region is None) == (self.poses is None):
            raise ValueError("give exactly one of region and poses")
        if self.heading[1] < self.heading[0]:
            raise ValueError("heading range must be [low, high] with low <= high")
        return self


MAX_RAYS = 4096  # rays of one robot's range sensor


class RangeSensorSpec(Section):
    """[robots.range_sensor]: rays from each robot's centre, read every control period."""

    rays: Int = Field(ge=1, le=MAX_RAYS, description="number of rays")
    fov: Angle = Field(2.0 * math.pi, gt=0.0, le=2.0 * math.pi + 1e-9,
        description="field of view, rad: a full turn spaces the rays evenly, less spans "
        "[-fov/2, fov/2] about the heading")
    max_range: Length = Field(description="reading of a ray that hits nothing nearer, m")
    noise: NonNegativeFinite = Field(0.0, description="standard deviation of Gaussian noise on each "
                                     "reading, m (seeded from the run's seed)")


class Robots(Section):
    """[robots]: the team, its physical limits and its sensing ranges.

    A robot model's own parameters are a table named after it, e.g.
    `[robots.diff_drive] slow_while_turning = true`, validated by the model
    (the world reference lists each model's); a world may hold tables for
    several models, and the one it runs uses its own.
    """

    model_config = ConfigDict(extra="allow", frozen=True)

    count: Int | None = Field(None, ge=1, description="robots deployed at the start (required without "
                              "[[team]]; a world with teams counts each team's)")
    model: str = Field("diff_drive", description="the robot model: a shipped one (below, \"Robot model "
                       "parameters\"; `sim2d list models`), or a plugin's stem:Class")
    radius: Length = Field(_SPEC.radius, description="disc radius, m")
    mass: PositiveFinite = Field(_SPEC.mass, description="kg")
    wheel_base: Length = Field(_SPEC.wheel_base, description="distance between the wheels, m")
    wheel_radius: Length = Field(_SPEC.wheel_radius, description="m")
    wheel_speed_max: PositiveFinite = Field(_SPEC.wheel_speed_max,
        description="wheel angular speed limit, rad/s")
    v_max: PositiveFinite | None = Field(_SPEC.v_max,
        description="forward speed cap on the drive, m/s (none: the wheels only)")
    w_max: PositiveFinite | None = Field(_SPEC.w_max,
        description="turn-rate cap on the drive, rad/s (none: the wheels only)")
    accel_max: PositiveFinite = Field(_SPEC.accel_max, description="m/s^2")
    angular_accel_max: PositiveFinite = Field(_SPEC.angular_accel_max, description="rad/s^2")
    traction: PositiveFinite = Field(_SPEC.traction, description="grip against sideways slip, m/s^2")
    heading_steps: Int = Field(0, ge=0, description="M levels of a heading stepper (0: continuous)")
    comm_range: Range = Field(description="R_c, m")
    sensing_range: Range | None = Field(None, description="R_s, m (default R_c): how far the obstacle "
                                        "detector sees obstacles and solid walls")
    boundary_range: Range | None = Field(None, description="R_b, m (default R_c)")
    speed: Finite = Field(0.0, description="constant speed for heading-only laws, m/s")
    deploy: Deploy | None = Field(None, description="where the robots start (required without [[team]]; "
                                  "a world with teams deploys each team by its own)")
    range_sensor: RangeSensorSpec | None = Field(None, description="a range sensor on every robot "
                                                 "(none: no rays)")

    @field_validator("heading_steps")
    @classmethod
    def _steps(cls, v: int) -> int:
        if v == 1:
            raise ValueError("heading_steps must be 0 (continuous) or at least 2")
        return v

    def model_params(self, name: str) -> dict[str, Any]:
        """The table of robot model `name`'s own parameters (empty without one)."""
        return dict((self.model_extra or {}).get(name, {}))


TEAM_KEYS = ("count", "model", "radius", "mass", "wheel_base", "wheel_radius", "wheel_speed_max", "v_max",
             "w_max", "accel_max", "angular_accel_max", "traction", "sensing_range", "deploy")


class Team(Section):
    """[[team]]: one team of a mixed team, its robots numbered after the teams before it.

    A key the team leaves out is `[robots]`'s; `comm_range`, `boundary_range`,
    `heading_steps`, `speed` and `range_sensor` are the whole team's and stay
    in `[robots]`. A team's model parameters are a table named after its
    model, e.g. `[team.diff_drive]` (`[robots.MODEL]` otherwise).
    """

    model_config = ConfigDict(extra="allow", frozen=True)

    name: str | None = Field(None, description="what the metrics and pictures call the team (default "
                             "team0, team1, ...)")
    count: Int = Field(ge=1, description="robots of this team")
    model: str | None = Field(None, description="its robot model")
    radius: Length | None = Field(None, description="disc radius, m")
    mass: PositiveFinite | None = Field(None, description="kg")
    wheel_base: Length | None = Field(None, description="m")
    wheel_radius: Length | None = Field(None, description="m")
    wheel_speed_max: PositiveFinite | None = Field(None, description="rad/s")
    v_max: PositiveFinite | None = Field(None, description="forward speed cap, m/s")
    w_max: PositiveFinite | None = Field(None, description="turn-rate cap, rad/s")
    accel_max: PositiveFinite | None = Field(None, description="m/s^2")
    angular_accel_max: PositiveFinite | None = Field(None, description="rad/s^2")
    traction: PositiveFinite | None = Field(None, description="m/s^2")
    sensing_range: Range | None = Field(None, description="R_s of this team's robots, m")
    deploy: Deploy = Field(description="where this team starts")


class Network(Section):
    """[network]: the communication graph."""

    kind: Literal["disk", "fixed"] = Field("disk", description="disk graph of R_c, or a fixed topology")
    adjacency: list[list[Int]] | None = Field(None,
        description="the 0/1 matrix of a fixed topology, robot order")
    loss: Literal["iid", "distance", "gilbert_elliott"] = Field("iid",
        description="how links fail: independently with probability `dropout`, by their length "
                    "(`half_distance`, `fade`), or in bursts (a Gilbert-Elliott channel per link)")
    dropout: Finite = Field(0.0, ge=0.0, lt=1.0,
        description="loss = 'iid': probability a link is lost, per link and period")
    half_distance: Range | None = Field(None, description="loss = 'distance': the link length (m) at "
                                        "which half the periods deliver")
    fade: Length | None = Field(None, description="loss = 'distance': the logistic's width (m), how "
                                "fast delivery falls around half_distance")
    good_to_bad: Finite | None = Field(None, ge=0.0, le=1.0, description="loss = 'gilbert_elliott': "
                                       "probability a good link turns bad, per period")
    bad_to_good: Finite | None = Field(None, gt=0.0, le=1.0, description="loss = 'gilbert_elliott': "
                                       "probability a bad link turns good, per period")
    loss_good: Finite = Field(0.0, ge=0.0, le=1.0, description="loss = 'gilbert_elliott': probability "
                              "a good link loses the period")
    loss_bad: Finite = Field(1.0, ge=0.0, le=1.0, description="loss = 'gilbert_elliott': probability "
                             "a bad link loses the period")
    line_of_sight: Bool = Field(False, description="a link whose segment meets a solid wall or obstacle "
                                "is lost")
    bandwidth: Int | None = Field(None, ge=1, description="at most this many links per robot and "
                                  "period (none: no limit)")
    bandwidth_order: Literal["nearest", "random"] = Field("nearest", description="which links a "
                                                          "bandwidth keeps: the shortest first, or "
                                                          "in a random order")
    delay: Int = Field(0, ge=0, le=1000, description="periods a message takes to arrive (0: the same period)")
    bits: Int = Field(0, ge=0, le=32, description="bits per number of a message: positions to steps of "
                      "2 R_c / 2^bits, coordination variables to 2 pi / 2^bits (0: exact)")

    @property
    def lossy(self) -> bool:
        """Whether links can fail (any loss model, line of sight or bandwidth)."""
        return (self.loss != "iid" or self.dropout > 0.0 or self.line_of_sight
                or self.bandwidth is not None)

    @model_validator(mode="after")
    def _matrix(self) -> Network:
        if self.kind == "fixed" and self.adjacency is None:
            raise ValueError("kind = 'fixed' needs an adjacency matrix")
        if self.kind == "disk" and self.adjacency is not None:
            raise ValueError("adjacency is only for kind = 'fixed'")
        own = {"iid": ("dropout",), "distance": ("half_distance", "fade"),
               "gilbert_elliott": ("good_to_bad", "bad_to_good", "loss_good", "loss_bad")}
        for loss, keys in own.items():
            for key in keys:
                if loss == self.loss and getattr(self, key) is None:
                    raise ValueError(f"loss = {self.loss!r} needs {key}")
                if loss != self.loss and getattr(self, key) != type(self).model_fields[key].default:
                    raise ValueError(f"{key} is only for loss = {loss!r} (this network's loss is "
                                     f"{self.loss!r})")
        if self.bandwidth_order != "nearest" and self.bandwidth is None:
            raise ValueError("bandwidth_order needs a bandwidth")
        return self


class ControllerSpec(Section):
    """[controller]: `name` plus the controller's own parameters."""

    model_config = ConfigDict(extra="allow", frozen=True)

    name: str = Field(
        description="the controller: a shipped one (below, \"Controller parameters\"; `sim2d list "
                    "controllers`), or a plugin's stem:Class")

    @property
    def params(self) -> dict[str, Any]:
        """The table minus `name`: the controller's keyword arguments."""
        return dict(self.model_extra or {})


class TaskSpec(Section):
    """[task]: which coverage problem (`kind`), its tolerances and its own parameters.

    The keys beyond the ones below (the sweep's `spacing` and `sweep_speed`,
    the corridor's `sweep_speed`) belong to the task named by `kind`, which
    validates them (`sim2d.tasks`).
    """

    model_config = ConfigDict(extra="allow", frozen=True)

    kind: str = Field("consensus",
                      description="the task: a shipped one (below, \"Task parameters\"; `sim2d list tasks`), "
                                  "or a plugin's stem:Class")
    tolerance: PositiveFinite = Field(0.01, description="formation error counted as formed, m")
    physical_tolerance: PositiveFinite | None = Field(
        None, description="the same for robots in the physics (default: tolerance), m")
    consensus_tolerance: PositiveFinite = Field(
        1e-4, description="spread of coordination variables counted as consensus"
    )

    @property
    def params(self) -> dict[str, Any]:
        """The task's own parameters: the table minus the keys above."""
        return dict(self.model_extra or {})


class Noise(Section):
    """[noise]: measurement and actuation noise, each drawn from the run's seed (all off by default)."""

    position: NonNegativeFinite = Field(0.0, description="standard deviation of Gaussian noise on each "
                                        "robot's measured position, per axis and period, m")
    heading: NonNegativeFinite = Field(0.0, description="standard deviation of Gaussian noise on each "
                                       "robot's measured heading, per period, rad")
    wheel: NonNegativeFinite = Field(0.0, le=0.5, description="standard deviation of e in the "
                                     "factor 1 + e on each wheel's speed, drawn per robot, wheel and period "
                                     "and kept within 4 standard deviations, the factor at least 0 (robot "
                                     "models with wheels)")


class Safety(Section):
    """[safety]: the safety layer between the controller and the robots (docs/algorithms.md, "Safety")."""

    clearance: Range = Field(0.05, description="surface distance to keep from obstacles, walls and "
                             "neighbours, m")
    gain: Finite = Field(0.5, gt=0.0, le=1.0, description="gamma: the share of the remaining margin a "
                         "robot may close in one period")
    robots: Bool = Field(True, description="keep the clearance from neighbours too (by message)")
    circulation: NonNegativeFinite = Field(0.0, description="kappa: a blocked robot also moves clockwise "
                                           "around what blocks it, kappa times the part of its command "
                                           "the bound cuts (0: the plain layer, which stops in front)")
    obstacles: Literal["map", "ranges"] = Field("map", description="where a robot learns of obstacles "
                                                "and walls: its obstacle detector, which knows the map, "
                                                "or its range sensor's readings alone (needs "
                                                "[robots.range_sensor])")


class Avoid(Section):
    """[avoid]: each robot turns and slows its command away from what its range sensor shows near it
    (docs/algorithms.md, "Avoiding by range readings"); needs [robots.range_sensor]."""

    distance: Length = Field(description="surface distance (m) within which what the scan shows turns "
                             "and slows the robot, the more the nearer")


class Diagnostics(Section):
    """[diagnostics]: optional extra recordings."""

    weight_matrices: Bool = Field(False, description="record rank, kappa and nu of the products of W")


class Move(Section):
    """One robot put down elsewhere: `{robot = i, to = [x, y, theta]}`."""

    robot: Int = Field(description="team index of the robot")
    to: tuple[Coordinate, Coordinate, Angle] = Field(description="its new pose [x, y, theta] (m, rad), at "
                                                     "rest")


class Event(Section):
    """[[event]]: at time `at`, robots fail (team indices), join (new robots at [x, y, theta]) or are
    moved (picked up and put down at rest at a new pose, as a hand or `sim2d live` does)."""

    at: NonNegativeFinite = Field(description="when, s")
    fail: list[Int] = Field([], description="team indices of the robots that fail")
    join: list[tuple[Coordinate, Coordinate, Angle]] = Field([],
        description="poses [x, y, theta] (m, rad) of robots that join")
    move: list[Move] = Field([], description="robots put down at new poses: [{robot = i, to = [x, y, "
                             "theta]}, ...]")

    @model_validator(mode="after")
    def _something_happens(self) -> Event:
        if not self.fail and not self.join and not self.move:
            raise ValueError("give fail = [robot indices], join = [[x, y, theta], ...] or move = "
                             "[{robot = i, to = [x, y, theta]}, ...]")
        return self


class World(Section):
    """A whole scenario. `name`, `source` and `plugins` are set by the loader, never by the file."""

    name: str = "world"
    source: str | None = None
    plugins: tuple[str, ...] = Field((), description="plugin files the user named (--plugin)")
    description: str = Field("", description="what the world shows")
    run: RunSettings
    arena: Arena | None = None
    map: MapSpec | None = None
    boundary: list[Boundary] = Field(default_factory=list)
    corridor: Corridor | None = None
    landmark: list[Landmark] = Field(default_factory=list)
    obstacle: list[Obstacle] = Field(default_factory=list)
    robots: Robots
    team: list[Team] = Field(default_factory=list)
    network: Network = Network()
    controller: ControllerSpec
    task: TaskSpec = TaskSpec()
    diagnostics: Diagnostics = Diagnostics()
    noise: Noise = Noise()
    safety: Safety | None = None
    avoid: Avoid | None = None
    event: list[Event] = Field(default_factory=list)

    def with_seed(self, seed: int) -> World:
        """This world with `[run] seed` set to `seed` (a copy)."""
        return self.model_copy(update={"run": self.run.model_copy(update={"seed": int(seed)})})

    @property
    def teams(self) -> tuple[Robots, ...]:
        """Each team as a whole [robots] table (its own keys over [robots]'s); ([robots],) without
        [[team]]."""
        if not self.team:
            return (self.robots,)
        base = self.robots.model_dump(exclude={"count", "deploy"})
        out = []
        for team in self.team:
            own = team.model_dump(exclude={"name"}, exclude_none=True)
            tables = {**(self.robots.model_extra or {}), **(team.model_extra or {})}
            out.append(Robots.model_validate({**base, **tables, **own}))
        return tuple(out)

    @property
    def team_names(self) -> tuple[str, ...]:
        """Each team's name (team0, team1, ... where unnamed); ("robots",) without [[team]]."""
        if not self.team:
            return ("robots",)
        return tuple(t.name or f"team{i}" for i, t in enumerate(self.team))

    @property
    def robot_count(self) -> int:
        """Robots deployed at the start: robots.count, or every team's."""
        return sum(t.count for t in self.team) if self.team else self.robots.count

    @property
    def team_of(self) -> np.ndarray:
        """(team_size,) each robot's team index (robots joining later are team 0's)."""
        counts = [t.count for t in self.teams]
        counts[0] += self.team_size - self.robot_count
        return np.repeat(np.arange(len(counts)), counts)

    def per_robot(self, key: str) -> np.ndarray:
        """(team_size,) each robot's value of a [robots] key (its team's)."""
        return np.array([getattr(t, key) for t in self.teams], dtype=float)[self.team_of]

    @property
    def model_label(self) -> str:
        """The robot model, or a mixed team's models by team ("scouts: holonomic, ground: diff_drive")."""
        if not self.team:
            return self.robots.model
        return ", ".join(f"{name}: {t.model}" for name, t in zip(self.team_names, self.teams, strict=True))

    @property
    def largest_radius(self) -> float:
        """The largest robot's radius, m: what a margin for any robot of the team needs."""
        return max(t.radius for t in self.teams)

    @property
    def team_size(self) -> int:
        """Every robot of the run: those deployed at the start plus those the events add."""
        return self.robot_count + sum(len(e.join) for e in self.event)

    @property
    def comm_range(self) -> float:
        """R_c, m."""
        return self.robots.comm_range

    @property
    def sensing_range(self) -> float:
        """R_s, m (R_c unless set); a mixed team's largest."""
        if not self.team:
            r = self.robots.sensing_range
            return self.robots.comm_range if r is None else r
        return float(self.sensing_ranges.max())

    @property
    def sensing_ranges(self) -> np.ndarray:
        """(team_size,) each robot's R_s, m (its team's; R_c unless set)."""
        own = [self.robots.comm_range if t.sensing_range is None else t.sensing_range for t in self.teams]
        return np.array(own, dtype=float)[self.team_of]

    @property
    def boundary_range(self) -> float:
        """R_b, m (R_c unless set)."""
        r = self.robots.boundary_range
        return self.robots.comm_range if r is None else r


def team_keys(world: World) -> list[str]:
    """The world-file key of each team: ["robots"], or ["team[0]", "team[1]", ...]."""
    return [f"team[{i}]" for i in range(len(world.team))] if world.team else ["robots"]


def team_world(world: World, i: int) -> World:
    """Team i of a mixed team as a world of its own (its table as [robots], the rest shared); the world
    itself without [[team]]."""
    if not world.team:
        return world
    return world.model_copy(update={"robots": world.teams[i], "team": []})


def team_error(exc: WorldCheckError, world: World, i: int) -> WorldCheckError:
    """A check of `team_world(world, i)` blamed on the key of team i where the key is the team's own."""
    head = exc.path.split(".")
    if world.team and head[0] == "robots" and len(head) > 1 and head[1] in TEAM_KEYS:
        key = f"team[{i}]"
        return WorldCheckError(".".join([key, *head[1:]]), exc.message.replace("robots.", f"{key}."))
    return exc


MIXED_UNSUPPORTED = {"safety": "[safety]", "avoid": "[avoid]"}  # sections that assume one kind of robot


def _check_teams(world: World) -> None:
    """[robots] alone states count and deploy; with [[team]] each team does, and what a mixed team
    cannot have yet is an error naming it."""
    robots = world.robots
    if not world.team:
        for key in ("count", "deploy"):
            if getattr(robots, key) is None:
                raise WorldCheckError(f"robots.{key}", "required (or give the robots as [[team]] tables)")
        return
    for key in ("count", "deploy"):
        if getattr(robots, key) is not None:
            raise WorldCheckError(f"robots.{key}", "a world with [[team]] gives each team its own "
                                  f"(team[i].{key})")
    for key, section in MIXED_UNSUPPORTED.items():
        if getattr(world, key) is not None:
            raise WorldCheckError(key, f"{section} is for a team of one kind of robot (not with [[team]])")
    if robots.range_sensor is not None:
        raise WorldCheckError("robots.range_sensor", "range sensors are for a team of one kind of robot "
                              "(not with [[team]])")
    for e, event in enumerate(world.event):
        if event.join:
            raise WorldCheckError(f"event[{e}].join", "a joining robot has no team (not with [[team]])")
    names = world.team_names
    if len(set(names)) != len(names):
        raise WorldCheckError("team", f"expected distinct team names, got {list(names)}")
    for i, team in enumerate(world.team):
        for name, table in (team.model_extra or {}).items():
            if not isinstance(table, dict):
                raise WorldCheckError(f"team[{i}].{name}", "unknown key (a team's model parameters are a "
                                      "table named after its model, e.g. [team.diff_drive])")


def check_world(world: World) -> None:
    """Checks across sections; raises WorldCheckError naming the key."""
    for name, table in (world.robots.model_extra or {}).items():
        if not isinstance(table, dict):
            raise WorldCheckError(f"robots.{name}", "unknown key (a robot model's own parameters are a "
                                  "table named after it, e.g. [robots.diff_drive])")
    if world.robots.range_sensor is None:
        if world.avoid is not None:
            raise WorldCheckError("avoid", "steers by range readings: give the robots a "
                                  "[robots.range_sensor]")
        if world.safety is not None and world.safety.obstacles == "ranges":
            raise WorldCheckError("safety.obstacles", "'ranges' needs a [robots.range_sensor]")
    _check_teams(world)
    n = world.robot_count
    adjacency = world.network.adjacency
    if adjacency is not None:
        size = len(adjacency)
        if any(len(row) != size for row in adjacency):
            raise WorldCheckError("network.adjacency", "expected a square matrix")
        a = np.asarray(adjacency)
        if size != n:
            raise WorldCheckError(
                "network.adjacency", f"expected {n} x {n} (robots.count = {n}), got {size} x {size}"
            )
        if not np.isin(a, (0, 1)).all():
            raise WorldCheckError("network.adjacency", "expected entries 0 or 1")
        if not (a == a.T).all():
            raise WorldCheckError("network.adjacency", "expected a symmetric matrix")
        if np.diag(a).any():
            raise WorldCheckError("network.adjacency", "expected a zero diagonal")
    for key, team in zip(team_keys(world), world.teams, strict=True):
        n_team, poses, region = team.count, team.deploy.poses, team.deploy.region
        if poses is not None and len(poses) != n_team:
            raise WorldCheckError(f"{key}.deploy.poses", f"expected {n_team} poses ({key}.count = "
                                  f"{n_team}), got {len(poses)}")
        if region is not None:
            area = shapely.Polygon(region).area
            needed = n_team * math.pi * team.radius**2 / 0.4
            if needed > area:
                raise WorldCheckError(
                    f"{key}.deploy.region",
                    f"no room for {n_team} robots of radius {team.radius} m: the region's area is "
                    f"{area:.3g} m^2, random placement needs at least {needed:.3g} m^2",
                )
    reach = abs(world.robots.speed) * world.run.duration
    if reach > MAX_COORDINATE:
        raise WorldCheckError("robots.speed", f"|speed| x run.duration = {reach:.3g} m: the robots would "
                              f"leave the world's {MAX_COORDINATE:.0e} m bound")
    if world.diagnostics.weight_matrices and world.team_size > MAX_DIAGNOSED_ROBOTS:
        raise WorldCheckError("diagnostics.weight_matrices",
                              f"dense weight-matrix products are limited to {MAX_DIAGNOSED_ROBOTS} robots "
                              f"(team of {world.team_size})")
    team = world.team_size
    for e, event in enumerate(world.event):
        bad = [i for i in event.fail if not 0 <= i < team]
        if bad:
            raise WorldCheckError(f"event[{e}].fail",
                                  f"expected robot indices in 0..{team - 1}, got {bad}")
        bad = [m.robot for m in event.move if not 0 <= m.robot < team]
        if bad:
            raise WorldCheckError(f"event[{e}].move",
                                  f"expected robot indices in 0..{team - 1}, got {bad}")
        if event.join and world.network.kind == "fixed":
            raise WorldCheckError(f"event[{e}].join",
                                  "a fixed topology has no row for a joining robot (use kind = \"disk\")")
