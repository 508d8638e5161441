"""The shared vocabulary of sim2d: robot specs, perceptions, commands, and the plugin protocols.

This module is a leaf: it imports numpy only (scipy's sparse array and the
world types appear in annotations alone), so that `sim2d.controllers`,
`sim2d.robots` and a plugin author's code can depend on it without loading
the engine. The protocols say what a controller, a robot model and a task
must provide; `missing_members` checks a class against one before anything
is instantiated, and `sim2d.check_controller` / `sim2d.check_model` check a
plugin's behaviour.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar, Generic, Protocol, TypeVar, get_origin, runtime_checkable

import numpy as np

if TYPE_CHECKING:
    from scipy.sparse import csr_array


T = TypeVar("T")
TWO_PI = 2.0 * np.pi
VIOLATION_DEPTH = 0.01
"""Overlap with an obstacle or a wall (m) counted as a violation (`obstacle_violations`): a drive
pushing into a wall at the default acceleration settles about 3 mm deep (docs/algorithms.md,
"Contacts"), a disc entering it deeper."""


def link_rows(indptr: np.ndarray) -> np.ndarray:
    """The row of every stored entry of a CSR pattern (its `indptr`): with a graph's, each robot's
    index once per link it has."""
    return np.repeat(np.arange(len(indptr) - 1), np.diff(indptr))


def wrap(angle: np.ndarray) -> np.ndarray:
    """Angle wrapped to [-pi, pi] (round-to-nearest turn; faster than a modulo)."""
    return angle - TWO_PI * np.rint(angle / TWO_PI)


@dataclass(frozen=True)
class RobotSpec:
    """Physical description shared by every robot of a team.

    Speeds are in m/s, turn rates in rad/s, accelerations in m/s^2 and rad/s^2.
    `v_max` and `w_max` are optional caps on top of the wheel-speed limit; `None`
    means only the wheels limit. `heading_steps = M > 0` makes the heading a
    stepper with levels {0, Q, ..., (M-1)Q}, Q = 2 pi / M. What only some
    models have (a drive that slows while it turns, a bicycle's least turning
    radius) is each model's own parameters (`RobotModel.Params`).
    """

    radius: float = 0.15
    mass: float = 1.0
    wheel_base: float = 0.25
    wheel_radius: float = 0.05
    wheel_speed_max: float = 20.0
    v_max: float | None = None
    w_max: float | None = None
    accel_max: float = 4.0
    angular_accel_max: float = 40.0
    traction: float = 8.0
    heading_steps: int = 0

    @property
    def wheel_v_max(self) -> float:
        """Forward speed with both wheels at `wheel_speed_max` (m/s)."""
        return self.wheel_radius * self.wheel_speed_max

    @property
    def wheel_w_max(self) -> float:
        """Turn rate with the wheels at +/- `wheel_speed_max` (rad/s)."""
        return 2.0 * self.wheel_radius * self.wheel_speed_max / self.wheel_base


@dataclass(frozen=True)
class RobotState:
    """State of every robot at one instant, as the robot's own sensors see it."""

    position: np.ndarray  # (n, 2) m
    heading: np.ndarray  # (n,) rad, counter-clockwise from +x
    speed: np.ndarray  # (n,) m/s, forward speed (negative when reversing)
    turn_rate: np.ndarray  # (n,) rad/s


@dataclass(frozen=True)
class BoundaryView:
    """What each robot's boundary sensor reports this period.

    Rows of robots that detect nothing (farther than R_b) hold NaN in `point`,
    `direction` and `distance` and 0 in `side`.
    """

    detected: np.ndarray  # (n,) bool
    point: np.ndarray  # (n, 2) nearest boundary point f
    direction: np.ndarray  # (n,) local boundary direction phi_0, in the sweep direction
    distance: np.ndarray  # (n,) delta, distance to f
    side: np.ndarray  # (n,) +1 robot left of the direction of travel, -1 right, 0 none


class ObstacleView:
    """What each robot's obstacle detector reports this period (sensing range R_s).

    Shape s is `keys[s]` of the world (`obstacle[i]`, `arena`, `boundary[i]`,
    `corridor`): `point[i, s]` is the nearest point of its surface to robot
    i and `distance[i, s]` how far that is from the robot's centre (0 inside
    an obstacle); NaN when the shape is farther than R_s (or robot i is dead).
    The detections are made when first read (`detect()` returns both), so a
    law that never looks costs nothing. `surfaces()` reports the same per
    piece of surface instead (each wall segment, each convex piece of an
    obstacle as the physics has them), for a law that must keep clear of
    all of them at once (in a corner, the nearest point of the arena is on
    one wall only).
    """

    def __init__(self, keys: tuple[str, ...], detect: Callable[[], tuple[np.ndarray, np.ndarray]],
                 surfaces: Callable[[], tuple[np.ndarray, np.ndarray]] | None = None) -> None:
        self.keys = keys
        self._detect = detect
        self._surfaces = surfaces
        self._found: tuple[np.ndarray, np.ndarray] | None = None
        self._pieces: tuple[np.ndarray, np.ndarray] | None = None

    def surfaces(self) -> tuple[np.ndarray, np.ndarray]:
        """(n, pieces, 2) nearest points and (n, pieces) distances of every wall segment and convex piece
        of an obstacle within R_s (NaN beyond it; 0 and the robot's position for a robot inside one)."""
        if self._pieces is None:
            self._pieces = self._surfaces() if self._surfaces is not None else self._detections()
        return self._pieces

    def _detections(self) -> tuple[np.ndarray, np.ndarray]:
        if self._found is None:
            self._found = self._detect()
        return self._found

    @property
    def point(self) -> np.ndarray:
        """(n, shapes, 2) nearest surface points (NaN beyond R_s)."""
        return self._detections()[0]

    @property
    def distance(self) -> np.ndarray:
        """(n, shapes) their distances from the robots' centres (NaN beyond R_s)."""
        return self._detections()[1]

    def nearest(self) -> tuple[np.ndarray, np.ndarray]:
        """Each robot's nearest detected surface point (n, 2) and its distance (n,) (NaN if none)."""
        n = len(self.distance)
        if not self.keys:
            return np.full((n, 2), np.nan), np.full(n, np.nan)
        seen = ~np.isnan(self.distance)
        which = np.argmin(np.where(seen, self.distance, np.inf), axis=1)
        rows = np.arange(n)
        found = seen[rows, which]
        point = np.where(found[:, None], self.point[rows, which], np.nan)
        return point, np.where(found, self.distance[rows, which], np.nan)


Point2 = tuple[float, float]


@dataclass(frozen=True)
class SweepInfo:
    """What a sweep task tells every robot: the line's spacing d (m), its speed v_0 along the
    boundary B (m/s), and the side of B the team is on ("left" or "right" of its direction)."""

    spacing: float
    sweep_speed: float
    side: str


@dataclass(frozen=True)
class CorridorInfo:
    """What a corridor sweep tells every robot: the corridor's centre line (two points, in the sweep
    direction), its width (m), and the sweep speed v_0 along it (m/s)."""

    axis: tuple[Point2, Point2]
    width: float
    sweep_speed: float

    def frame(self) -> tuple[np.ndarray, np.ndarray, float, float]:
        """(m, l, d2, d1): the corridor direction m, its right normal l, and the walls at l . p = d."""
        a, b = (np.asarray(x, dtype=float) for x in self.axis)
        m = (b - a) / np.linalg.norm(b - a)
        normal = np.array([m[1], -m[0]])
        centre, half = float(normal @ a), self.width / 2
        return m, normal, centre - half, centre + half


@dataclass(frozen=True)
class BlanketInfo:
    """What a blanket task tells every robot: the region to cover and its holes (polygons of [x, y],
    m), the density's bumps (each {"at": [x, y], "sigma": s, "weight": w}) and the target kind
    ("centroid" or "lattice")."""

    region: tuple[Point2, ...]
    holes: tuple[tuple[Point2, ...], ...] = ()
    density: tuple[Mapping[str, Any], ...] = ()
    target: str = "centroid"


@dataclass(frozen=True)
class FormationInfo:
    """What a formation task tells every robot: the shape ("line", "wedge" or "square") and the
    spacing of neighbouring slots (m)."""

    shape: str
    spacing: float


@dataclass(frozen=True)
class TaskInfo:
    """Task knowledge every robot is told (the same for all; no breach of locality).

    The common knowledge of every world, and the task's own, typed: `sweep`,
    `corridor`, `blanket` or `formation`, set by the task of that kind (None
    for the others); a task of your own tells its robots what it likes as
    `plugin` (its `told()` returns `{"plugin": ...}`).
    """

    kind: str = "consensus"
    speed: float = 0.0  # constant speed for laws that steer heading only (m/s)
    heading_steps: int = 0  # M of the robots' heading stepper (0: continuous)
    landmarks: tuple[Point2, ...] = ()
    sensing_range: float | None = None  # R_s, m: how far each robot's own sensors reach
    comm_range: float | None = None  # R_c, m: how far each robot's messages reach
    sweep: SweepInfo | None = None
    corridor: CorridorInfo | None = None
    blanket: BlanketInfo | None = None
    formation: FormationInfo | None = None
    plugin: Any = None

    def landmark_frame(self) -> tuple[np.ndarray, np.ndarray, float]:
        """(L1, u, D): the first landmark, the unit vector toward the second, their distance."""
        l1, l2 = (np.asarray(x, dtype=float) for x in self.landmarks[:2])
        span = float(np.linalg.norm(l2 - l1))
        return l1, (l2 - l1) / span, span


@dataclass(frozen=True)
class TeamView:
    """Each robot's team and its own limits, rows in robot order: the same every period, and known to
    every robot (a robot's kind is on its hull, as its number is). `v_max` and `w_max` are the
    drive's top forward speed and turn rate (m/s, rad/s; inf where nothing caps them), `radius` its
    disc's (m), `sensing_range` its R_s (m)."""

    team: np.ndarray  # (n,) team index, [[team]] order (0 for a team of one kind)
    radius: np.ndarray
    v_max: np.ndarray
    w_max: np.ndarray
    sensing_range: np.ndarray


@dataclass(frozen=True)
class Messages:
    """What each robot's neighbours receive from it this period ([network] delay and bits).

    Row j is robot j's broadcast as it arrives: its measured position and
    heading and, for a controller with coordination variables, its
    coordination variable, as j sent them `delay` periods ago (or when it
    joined, if later), rounded to the grid of `bits` (docs/algorithms.md,
    "Limited communication"). `heading` None: the senders' current measured
    headings.
    """

    position: np.ndarray
    coordination: np.ndarray | None = None
    heading: np.ndarray | None = None


@dataclass(frozen=True)
class Perception:
    """Everything a controller may use in one control period.

    Row i of every array is robot i's own measurement; `neighbours` is the 0/1
    communication graph of this period (the dead have no edges; its entries
    are read-only: a law that weighs the links builds its own array). Robot i's
    command may depend only on its own row and on the rows of robots that can
    reach it by a message. `boundary` is the boundary detector's view (worlds
    with a `[[boundary]]`), `obstacles` the obstacle detector's (worlds with
    obstacles or solid walls), `ranges` the range sensor's distances along
    each robot's rays (with `[robots.range_sensor]`; NaN rows for the dead);
    docs/architecture.md, "What each range governs". `robots` is each robot's
    team and own limits (a mixed team's differ, `[[team]]`). `messages` is what the
    neighbours' messages carry when the channel is not exact; None means
    every message is its sender's current value (read them with
    `sent_position`, `sent_heading` and `sent_coordination`).
    """

    k: int
    t: float
    T: float
    position: np.ndarray
    heading: np.ndarray
    speed: np.ndarray
    alive: np.ndarray
    neighbours: csr_array
    boundary: BoundaryView | None = None
    task: TaskInfo = field(default_factory=TaskInfo)
    obstacles: ObstacleView | None = None
    ranges: np.ndarray | None = None  # (n, rays) m, with [robots.range_sensor]
    messages: Messages | None = None
    robots: TeamView | None = None

    @property
    def n(self) -> int:
        """Number of robots, alive and dead."""
        return len(self.heading)

    @property
    def sent_position(self) -> np.ndarray:
        """Row j: robot j's position as its neighbours receive it."""
        return self.position if self.messages is None else self.messages.position

    @property
    def sent_heading(self) -> np.ndarray:
        """Row j: robot j's heading as its neighbours receive it."""
        if self.messages is None or self.messages.heading is None:
            return self.heading
        return self.messages.heading

    def sent_coordination(self, own: np.ndarray) -> np.ndarray:
        """Row j: robot j's coordination variable as its neighbours receive it (`own`: the current ones)."""
        if self.messages is None or self.messages.coordination is None:
            return own
        return self.messages.coordination


@dataclass(frozen=True)
class Command:
    """What a controller asks of every robot for one control period.

    `speed` is the forward speed (m/s); exactly one of `heading` (rad, absolute)
    and `turn_rate` (rad/s) is given.
    """

    speed: np.ndarray
    heading: np.ndarray | None = None
    turn_rate: np.ndarray | None = None

    def __post_init__(self) -> None:
        if (self.heading is None) == (self.turn_rate is None):
            raise ValueError("a Command takes exactly one of heading and turn_rate")


@dataclass(frozen=True)
class Trajectory:
    """A run's recorded arrays (docs/architecture.md, "Run folders").

    State arrays have one row per recorded period: every period 0..K (K + 1
    rows), or with `[run] record_every` = m periods 0, m, 2m, ... and the last,
    K; `period` holds each row's period. Command arrays have one row per state
    row but the last, the command of that row's period (K rows when every
    period is recorded); the contact series one per executed period (K). `coordination` is None when the
    controller exposes none; exactly one of `command_heading` and
    `command_turn_rate` is set. The `product_*` series (rank and ergodicity
    coefficients of the products of weight matrices, see `sim2d.measure.diagnostics`)
    are present when the world asks for weight-matrix diagnostics. The links
    of period k (the graph as delivered, lost links gone, each undirected link once as
    i < j) are `links[link_offsets[r]:link_offsets[r + 1]]` for its row r. `target` holds
    each alive robot's target point per period for tasks that have one (NaN
    for the others).
    """

    t: np.ndarray
    position: np.ndarray
    heading: np.ndarray
    speed: np.ndarray
    turn_rate: np.ndarray
    alive: np.ndarray
    neighbour_count: np.ndarray
    coordination: np.ndarray | None
    command_speed: np.ndarray
    command_heading: np.ndarray | None
    command_turn_rate: np.ndarray | None
    links: np.ndarray | None = None  # (links, 2) int32, every period's in turn
    link_offsets: np.ndarray | None = None  # (K + 2,) int64
    target: np.ndarray | None = None  # (K + 1, n, 2)
    ranges: np.ndarray | None = None  # (K + 1, n, rays) float32, with [robots.range_sensor]
    # robots in the physics, per executed period (K,): the least robot-robot and robot-obstacle/wall
    # contact distance over its physics steps (inf: no contact) and the robot-steps overlapping an
    # obstacle or wall by more than VIOLATION_DEPTH
    contact_separation: np.ndarray | None = None
    contact_clearance: np.ndarray | None = None
    contact_violations: np.ndarray | None = None
    product_rank: np.ndarray | None = None  # (K,) with [diagnostics] weight_matrices
    product_kappa: np.ndarray | None = None
    product_nu: np.ndarray | None = None
    # with [run] frame_period = T / m for m > 1: the states every T / m, (K m + 1) rows
    frame_t: np.ndarray | None = None
    frame_position: np.ndarray | None = None
    frame_heading: np.ndarray | None = None
    frame_alive: np.ndarray | None = None
    period: np.ndarray | None = None  # (rows,) int64, each state row's period (given: 0, 1, 2, ...)

    def __post_init__(self) -> None:
        if self.period is None:  # a run folder of before record_every, or a trajectory made by hand
            object.__setattr__(self, "period", np.arange(len(self.t)))

    @property
    def periods(self) -> int:
        """K, the number of executed control periods."""
        return int(self.period[-1]) if len(self.period) else 0

    def period_links(self, row: int) -> np.ndarray:
        """(links, 2) robot pairs i < j linked in the period of state row `row` (none when the run
        recorded no links)."""
        if self.links is None:
            return np.empty((0, 2), dtype=np.int32)
        return self.links[self.link_offsets[row]:self.link_offsets[row + 1]]

    def arrays(self) -> dict[str, np.ndarray]:
        """The arrays that are present, by their file names."""
        return {k: v for k, v in self.__dict__.items() if v is not None}


class Registry(Generic[T]):
    """Name -> class table, filled explicitly; a duplicate name is an error."""

    def __init__(self, kind: str) -> None:
        self.kind = kind
        self._entries: dict[str, T] = {}

    def register(self, name: str) -> Callable[[T], T]:
        """Class decorator adding the class under `name`."""

        def add(cls: T) -> T:
            if name in self._entries:
                raise ValueError(f"duplicate {self.kind} name {name!r}")
            self._entries[name] = cls
            return cls

        return add

    def get(self, name: str) -> T:
        """The class registered as `name`; KeyError lists the known names."""
        try:
            return self._entries[name]
        except KeyError:
            known = ", ".join(sorted(self._entries))
            raise KeyError(f"unknown {self.kind} {name!r} (known: {known})") from None

    def names(self) -> list[str]:
        """Registered names, sorted."""
        return sorted(self._entries)


@runtime_checkable
class Controller(Protocol):
    """A decentralized law, called once per control period for every robot at once.

    `__init__(**params)` takes the world's `[controller]` table (minus
    `name`); `reset(n, rng)` is called once before period 0 with the run's
    own generator; `step(perception) -> Command` once per period. Robot i's
    command may depend only on row i of the perception and on the rows of the
    robots that reach i by a message. `message` names what each robot sends
    its neighbours; "neighbours" (its neighbour list) makes the law two-hop.
    An optional class variable `lockstep = True` lets a batch of seeds step
    one instance over all its worlds (`sim2d.sim.lockstep` states the promise).
    An optional `neighbourhood = "voronoi"` makes each robot hear its Voronoi
    neighbours (the Delaunay graph of the alive robots) besides the robots
    within R_c, as Cortes et al. 2004 assume for Lloyd's law; the default,
    "radio", is R_c alone.
    """

    message: tuple[str, ...]

    def reset(self, n: int, rng: np.random.Generator) -> None:
        """Forget every state of a previous run."""

    def step(self, perception: Perception) -> Command:
        """The command of every robot for this period."""


@runtime_checkable
class Coordinating(Protocol):
    """A controller with coordination variables: the (n,) values after its last step.

    `circular` says whether they are angles, compared circularly by the metrics.
    """

    coordination: np.ndarray | None
    circular: bool


@runtime_checkable
class WeightMatrixSource(Protocol):
    """A linear law that exposes the sparse n x n weight matrix W of its last step."""

    weight_matrix: csr_array | None


@runtime_checkable
class RobotModel(Protocol):
    """How a command becomes motion, for every robot of a team at once.

    Built as `Model(spec, poses, space, **params)`; `physical` says whether it
    lives in a pymunk space (then `space` is the run's, else None). `params`
    is the world's table of the model's own parameters (`[robots.MODEL]`),
    which a model with any validates as its `Params` (a
    `sim2d.params.Parameters` table); none for a model without. `advance` holds a
    command for one control period of `substeps` physics steps and returns
    the states at j T / samples inside it, 0 < j < samples. Robots not yet
    present (`set_present`) must touch nothing.

    Optional: a class variable `lockstep = True` says the model can drive B
    independent worlds at once, built as `Model(spec, poses, spaces)` with
    every world's poses stacked and a list of B spaces (None for a model
    that is not physical), each world moving exactly as it would alone
    (`Batch(world, seeds=...)`; see docs/architecture.md,
    "Seeds in lockstep"). Without it a batch builds one model per world.
    Optional too: `set_wheel_gains(gains)`, factors (robots, 2) on each
    robot's right and left wheel speed for the coming period, which a world
    with `[noise] wheel` needs; and `place(robots, poses)`, putting robots
    (indices into the stacked team) down at rest at poses [x, y, theta],
    which a world with `[[event]] move` (and `sim2d live`'s drag) needs.
    """

    physical: ClassVar[bool]

    def state(self) -> RobotState:
        """Positions, headings, forward speeds and turn rates of every robot now."""

    def advance(self, command: Command, alive: np.ndarray, T: float, substeps: int,
                samples: int = 1) -> list[RobotState]:
        """Hold `command` for one control period."""

    def set_present(self, present: np.ndarray) -> None:
        """Which robots take part in contacts (those that have joined)."""


@runtime_checkable
class Task(Protocol):
    """A coverage problem: what a world asks of the team and how a run of it is measured.

    Built as `Task(world)`, which validates the task's own `[task]`
    parameters and what the task needs of the world (raising
    `sim2d.world.schema.WorldCheckError` naming the key). `info` is what
    every robot is told (its `params` are the task's own keys);
    `targets(position)` each alive
    robot's target point this period (None for tasks without one);
    `metrics(trajectory, physical)` the task's numbers of a run. A task may
    also have `team_targets(position, alive)`: the targets of B teams at once
    ((B, n, 2) positions and (B, n) alive, NaN for the robots not alive;
    None for a task without target points), each team's equal to what
    `targets` gives it alone, which a lockstep batch then calls once per
    period (docs/architecture.md). `headline`
    names the metrics the command line prints, `converged` the metric that
    counts a run as converged (None when the run never converges). A task
    that covers an area may have `region()`, the area as a shapely polygon,
    which the pictures draw (`covered_region`), and any task
    `warnings(physical)`: what it may find hard in its world, one line each
    naming the key, which `sim2d run` and `sim2d check` print
    (`task_warnings`).
    """

    headline: ClassVar[tuple[str, ...]]
    converged: ClassVar[str]
    info: TaskInfo

    def targets(self, position: np.ndarray) -> np.ndarray | None:
        """(m, 2) target points of the m robots at `position`, or None."""

    def metrics(self, trajectory: Trajectory, physical: bool) -> dict[str, Any]:
        """The task's metrics of a recorded run."""


def missing_members(cls: type, protocol: type) -> list[str]:
    """The methods and class variables of `protocol` that class `cls` lacks (sorted).

    Instance attributes a protocol declares (such as a controller's `message`)
    exist only once the class is instantiated; `sim2d.check_controller`
    checks those.
    """
    wanted = set()
    for base in protocol.__mro__:
        if base in (object, Protocol, Generic) or not getattr(base, "_is_protocol", False):
            continue
        wanted |= {name for name, value in vars(base).items()
                   if not name.startswith("_") and inspect.isfunction(value)}
        wanted |= {name for name, hint in vars(base).get("__annotations__", {}).items()
                   if "ClassVar" in str(hint) or get_origin(hint) is ClassVar}
    return sorted(name for name in wanted if not hasattr(cls, name))


# The protocols' optional members, read here and nowhere else: a class without one has the default.

def lockstep(cls: type) -> bool:
    """Whether a controller or robot model class runs a batch's worlds at once (`lockstep = True`;
    default False: one instance per world)."""
    return bool(getattr(cls, "lockstep", False))


def neighbourhood(controller: Controller) -> str:
    """Which robots a controller's robots hear: "radio" (within R_c, the default) or "voronoi" (also
    their Voronoi neighbours)."""
    return getattr(controller, "neighbourhood", "radio")


def team_targets(task: Task) -> Callable[[np.ndarray, np.ndarray], list[np.ndarray]] | None:
    """A task's `team_targets` (the targets of B teams at once), or None: asked a team at a time."""
    return getattr(task, "team_targets", None)


def shares_space(cls: type) -> bool:
    """Whether a robot model class can move one team of a mixed team in a space other teams' models
    share (`add_bodies`, then `bind` to its rows of the spaces' slabs, then `drive` per physics
    step: `sim2d.sim.teams`)."""
    return all(callable(getattr(cls, name, None)) for name in ("add_bodies", "bind", "drive"))


def places(cls: type) -> bool:
    """Whether a robot model class can put robots down at new poses (`place(robots, poses)`)."""
    return callable(getattr(cls, "place", None))


def sets_wheel_gains(cls: type) -> bool:
    """Whether a robot model class has wheels to make noisy (`set_wheel_gains(gains)`)."""
    return callable(getattr(cls, "set_wheel_gains", None))


def parameters(cls: type) -> type | None:
    """A controller's or task's table of parameters (`Params`, a `sim2d.params.Parameters`), or None
    for a class that takes its keyword arguments as they come."""
    return getattr(cls, "Params", None)


def task_warnings(task: Task, physical: bool) -> list[str]:
    """What a task may find hard in its world, one line each naming the key (its `warnings(physical)`,
    where it has one; `physical`: the robots are in the physics): what it cannot do at all is its
    `check`'s WorldCheckError."""
    warnings = getattr(task, "warnings", None)
    return [] if warnings is None else list(warnings(physical))


def covered_density(task: Task) -> Any:
    """The density a task weighs its region by (its `density`, a `sim2d.density.Density`), for the
    pictures to draw, or None for a task without one."""
    return getattr(task, "density", None)


def covered_region(task: Task) -> Any:
    """The area a task covers (its `region()`, a shapely polygon) for the pictures to draw, or None
    for a task without one."""
    region = getattr(task, "region", None)
    return None if region is None else region()


def message(controller: Controller) -> tuple[str, ...] | None:
    """What a controller's robots send their neighbours (`message`), or None if it does not say."""
    return getattr(controller, "message", None)
