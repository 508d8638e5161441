"""A run you can step: `Simulation(world)`, `reset()`, `step()` per control period, `result()`.

The simulation owns the loop ("do not override"): each period it senses,
asks the controller (or takes your command), checks the command, records,
and advances the robot model. A fault inside a period (a controller
raising, a non-finite command, Ctrl-C) ends the run early but keeps every
period recorded so far: `result()` carries its status and error message.
`simulate(world)` is the loop to the end.

`Batch(world, seeds=range(64))` runs the world once per seed, all in
lockstep in one process: the robot model moves every world's robots at
once (for the shipped models, one drive law over all of them and one pymunk
space per world), a controller that declares `lockstep` is stepped once
over every world (`sim2d.sim.lockstep`), the disk graphs (one
block-diagonal graph), the boundary and obstacle detectors, a task's
`team_targets`, the links that fail, the range sensor, sensor noise and
the channel (each world's draws from its own generators), the avoidance
and safety layers, the recording and the observation are made once over
them all, and what each world keeps of its own (a task without
`team_targets`, the landing checks of events, faults) runs in one place,
`_Runs._own_stages`.
Every seed's result equals the single run of that seed bit for bit
(`Simulation` and `Batch` are the one engine, `_Runs`, with one lane or
one per seed).

    >>> from sim2d import Simulation, load_world
    >>> sim = Simulation(load_world("consensus_random_66", ["run.duration=2"]))
    >>> obs = sim.reset()
    >>> obs.perception.k, obs.state.position.shape
    (0, (66, 2))
    >>> while not sim.done:
    ...     obs = sim.step()
    >>> sim.result().trajectory.periods
    4
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field, fields, replace
from typing import Any

import numpy as np
from numba import njit

from sim2d.cell_list import upper_links
from sim2d.chipmunk import ContactWatch
from sim2d.measure.consensus import consensus_metrics, links_beyond_range
from sim2d.measure.contacts import Clearance, contact_metrics
from sim2d.measure.decimated import unmeasured
from sim2d.measure.diagnostics import ProductDiagnostics, diagnostics_metrics
from sim2d.measure.teams import team_metrics
from sim2d.plugins import load_plugins
from sim2d.robots.limits import speed_cap, turn_rate_cap
from sim2d.sim.avoid import AvoidLayer
from sim2d.sim.channel import Channel
from sim2d.sim.deploy import deploy
from sim2d.sim.lanes import blocks, command_part, link_ends, part, span, stack
from sim2d.sim.lockstep import SharedController, join_perceptions, obstacle_rows
from sim2d.sim.network import NetworkModel, disk_graphs, radio_graphs
from sim2d.sim.ranging import RangeSensor
from sim2d.sim.recorder import Recorder, Trajectory
from sim2d.sim.safety import SafetyFilter
from sim2d.sim.sensing import BoundarySensor, ObstacleSensor
from sim2d.sim.space import build_space
from sim2d.sim.teams import Teams, team_index
from sim2d.types import (
    Command,
    Coordinating,
    Perception,
    RobotSpec,
    RobotState,
    Task,
    TeamView,
    lockstep,
    neighbourhood,
    places,
    team_targets,
    wrap,
)
from sim2d.world.events import arrival_periods, failure_periods, join_poses, moves
from sim2d.world.geometry import Walls, world_walls
from sim2d.world.loading import WorldError, build_controller, build_task, model_class
from sim2d.world.resources import WHEEL_SIGMAS
from sim2d.world.schema import World, WorldCheckError


class SimulationError(RuntimeError):
    """The run cannot go on (e.g. a non-finite command); the message names robot and period."""


@dataclass
class RunResult:
    """What a run produced. `status` is "ok", "error" or "interrupted"."""

    world: World
    trajectory: Trajectory
    metrics: dict[str, Any]
    wall_time: float
    status: str = "ok"
    error: str | None = None
    info: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Observation:
    """What a period shows: the perception the controller gets, the true state of every robot, and
    the task's target point of every alive robot ((n, 2), NaN for the others; None without targets)."""

    perception: Perception
    state: RobotState
    target: np.ndarray | None = None


def robot_spec(world: World, team: int = 0) -> RobotSpec:
    """The RobotSpec of a world's team (a mixed team's: of team `team`)."""
    return RobotSpec(**{f.name: getattr(world.teams[team], f.name) for f in fields(RobotSpec)})


def team_view(world: World, physical: bool) -> TeamView:
    """Each robot's team and own limits (`Perception.robots`): a drive in the physics is capped by its
    wheels too, an ideal one by v_max and w_max only."""
    specs = [robot_spec(world, t) for t in range(len(world.teams))]
    inf = float("inf")
    if physical:
        v, w = [speed_cap(s) for s in specs], [turn_rate_cap(s) for s in specs]
    else:
        v = [inf if s.v_max is None else s.v_max for s in specs]
        w = [inf if s.w_max is None else s.w_max for s in specs]
    team = world.team_of
    return TeamView(team, np.array([s.radius for s in specs])[team], np.array(v)[team], np.array(w)[team],
                    world.sensing_ranges)


def check_command(command: Command, n: int, alive: np.ndarray, k: int) -> None:
    """Shapes (n,) and finite values for every alive robot, or a SimulationError."""
    if not isinstance(command, Command):
        raise SimulationError(f"expected a sim2d.types.Command at period {k}, got {type(command).__name__}")
    for name in ("speed", "heading", "turn_rate"):
        value = getattr(command, name)
        if value is None:
            continue
        if (value.shape if isinstance(value, np.ndarray) else np.shape(value)) != (n,):
            raise SimulationError(
                f"controller returned {name} of shape {np.shape(value)}, expected ({n},) at period {k}"
            )
        if _all_finite(np.asarray(value, dtype=np.float64)):
            continue
        bad = np.flatnonzero(alive & ~np.isfinite(value))
        if len(bad):
            raise SimulationError(
                f"controller returned a non-finite {name} ({value[bad[0]]}) for robot {bad[0]} "
                f"at period {k}"
            )


@njit(cache=True)
def _all_finite(values: np.ndarray) -> bool:
    """Whether every value is finite (a compiled pass: numpy's isfinite and all are two calls)."""
    for v in values:
        if not np.isfinite(v):
            return False
    return True


@njit(cache=True)
def _alive_at(arrives: np.ndarray, fails: np.ndarray, k: int) -> np.ndarray:
    """Which robots take part in period k: arrived by it and not yet failed ((arrives <= k) &
    (fails > k) in one compiled pass)."""
    alive = np.empty(arrives.shape, dtype=np.bool_)
    for b in range(arrives.shape[0]):
        for i in range(arrives.shape[1]):
            alive[b, i] = arrives[b, i] <= k and fails[b, i] > k
    return alive


@njit(cache=True)
def _alive_worlds(alive: np.ndarray) -> np.ndarray:
    """The worlds ((B, n) `alive`) with some robot alive, in order (one compiled pass: numpy's any
    along the rows and flatnonzero are two calls)."""
    found = np.empty(alive.shape[0], dtype=np.int64)
    count = 0
    for b in range(alive.shape[0]):
        for here in alive[b]:
            if here:
                found[count] = b
                count += 1
                break
    return found[:count]


def run_rngs(world: World) -> list[np.random.Generator]:
    """Independent generators for deployment, network, controller, sensors and actuators, from the
    run's seed (each SeedSequence child is the same however many are spawned, so adding one changes
    no other)."""
    return [np.random.default_rng(s) for s in np.random.SeedSequence(world.run.seed).spawn(5)]


def initial_poses(world: World, rng: np.random.Generator) -> np.ndarray:
    """The (team, 3) start poses, joining robots' last; a region that cannot hold the team is a WorldError."""
    try:
        return np.vstack([deploy(world, rng), join_poses(world)])
    except WorldCheckError as exc:
        raise WorldError(world.source or world.name, exc.path, exc.message) from None


def _team_targets(task: Task, position: np.ndarray, alive: np.ndarray
                  ) -> tuple[np.ndarray | None, np.ndarray]:
    """The targets of B worlds' robots side by side ((B n, 2), NaN for the robots not alive) by the
    task's `team_targets`, once over the worlds (every world's task is the same world's), and which
    worlds have them ((B,): not those whose robots are all down); None and none for a task without
    target points, and when the task has no `team_targets` (each world then asks its own task,
    `_Lane.sense`)."""
    worlds, n = alive.shape
    batched = team_targets(task)
    targeted = np.zeros(worlds, dtype=bool)
    if batched is None:
        return None, targeted
    some = _alive_worlds(alive)
    every = len(some) == worlds
    found = (None if not len(some) else
             batched(position, alive) if every else batched(position[some], alive[some]))
    if found is None:  # no task with team_targets, no robot alive, or a task without target points
        return None, targeted
    targeted[some] = True
    if every:
        return np.asarray(found).reshape(-1, 2), targeted
    out = np.full((worlds, n, 2), np.nan)
    out[some] = found
    return out.reshape(-1, 2), targeted


def _well_formed(command: Any, size: int) -> bool:
    """Whether a batch's command is a Command of shape (size,) and finite throughout (then every
    world's rows pass `check_command`; else each world's are checked on their own)."""
    if not isinstance(command, Command):
        return False
    values = [v for v in (command.speed, command.heading, command.turn_rate) if v is not None]
    return all(np.shape(v) == (size,) and _all_finite(np.asarray(v, dtype=np.float64)) for v in values)


def _stack_targets(targets: list[np.ndarray | None], n: int) -> tuple[np.ndarray | None, np.ndarray]:
    """Several worlds' targets side by side, NaN rows for a world without (None when none has any),
    and which have them."""
    targeted = np.array([t is not None for t in targets])
    if not targeted.any():
        return None, targeted
    return np.concatenate([np.full((n, 2), np.nan) if t is None else t for t in targets]), targeted


def _taken(seen: tuple[Observation, int, bool, np.ndarray], robots: TeamView) -> Observation:
    """One world's observation out of several worlds' side by side: `seen` is (the side-by-side
    observation, the world's place j in it, whether it has targets, its alive robots)."""
    whole, j, targeted, alive = seen
    p, n = whole.perception, len(alive)
    rows = slice(j * n, (j + 1) * n)
    perception = Perception(
        k=p.k, t=p.t, T=p.T, position=p.position[rows], heading=p.heading[rows],
        speed=p.speed[rows], alive=alive, neighbours=blocks(p.neighbours, n, [j]),
        boundary=part(p.boundary, j, n), task=p.task, obstacles=obstacle_rows(p.obstacles, rows),
        ranges=part(p.ranges, j, n), messages=part(p.messages, j, n), robots=robots)
    return Observation(perception, part(whole.state, j, n), whole.target[rows] if targeted else None)


class Observations(Sequence):
    """A batch's observations of one period: `obs[b]` is world b's `Observation` (taken out of the
    worlds' side-by-side observation when first read), `side_by_side()` all of them as one (rows
    b n .. (b + 1) n world b's, one block-diagonal graph) without taking any out. A world that has
    ended shows the observation of its last period."""

    def __init__(self, lanes: list[_Lane]) -> None:
        self._lanes = lanes
        self._seen = [lane._seen for lane in lanes]

    def __len__(self) -> int:
        return len(self._lanes)

    def __getitem__(self, b: int | slice) -> Any:
        if isinstance(b, slice):
            return [self[i] for i in range(len(self))[b]]
        lane, seen = self._lanes[b], self._seen[b]
        return lane.observation if lane._seen is seen else _taken(seen, lane.robots)

    def side_by_side(self, worlds: Sequence[int] | None = None) -> Observation:
        """The observations of `worlds` (every world by default) as one, rows in the order given."""
        worlds = list(range(len(self))) if worlds is None else list(worlds)
        wholes = {id(self._seen[b][0]) for b in worlds}
        whole = self._seen[worlds[0]][0]
        n = len(self._seen[worlds[0]][3])
        if (len(wholes) == 1 and len(whole.perception.alive) == len(worlds) * n
                and all(self._seen[b][1] == j for j, b in enumerate(worlds))):
            return whole  # as sensed: these worlds, and only they, sensed this period together
        parts = [self[b] for b in worlds]
        target, _ = _stack_targets([o.target for o in parts], n)
        return Observation(join_perceptions([o.perception for o in parts]), stack([o.state for o in parts]),
                           target)


class _Lane:
    """One world of a run: its seed's generators, team, radio, controller, task and events, and its place
    in the batch's recording."""

    def __init__(self, world: World, n: int, physical: bool, walls: Walls) -> None:
        self.world = world
        rng_deploy, rng_network, self.rng_controller, self.rng_sensing, self.rng_wheels = run_rngs(world)
        self.poses = initial_poses(world, rng_deploy)
        self.task = build_task(world)
        self.controller = build_controller(world)
        self.walls = walls
        self.network = NetworkModel(world.network, walls, n, rng_network)
        self.fails = failure_periods(world)
        self.arrives = arrival_periods(world)
        self.joins = set(self.arrives[world.robot_count:].tolist())
        self.join_keys = [f"event[{e}].join[{j}]" for e, event in enumerate(world.event)
                          for j in range(len(event.join))]
        self.moves = moves(world)
        self.physical = physical
        self.robots = team_view(world, physical)
        self.coordinating = isinstance(self.controller, Coordinating)
        # a law that hears its Voronoi neighbours beyond R_c too (the paper's Lloyd cells)
        self.voronoi = neighbourhood(self.controller) == "voronoi"
        self.recorder: Recorder | None = None  # the batch's, set by the Simulation with `b`
        self.periods = world.run.periods
        self.diagnostics = (ProductDiagnostics(n, self.periods)
                            if world.diagnostics.weight_matrices else None)
        self.n = n
        self.status, self.error = "ok", None
        self.user_commands = False
        self.k = 0
        self.done = False
        self.b = 0  # this world's place in its batch (rows b n .. (b + 1) n)
        # the period sensed last: (the batch's observation side by side, this world's place j in it,
        # whether it has targets, its alive robots), set by the batch (`_Runs._observe`); and this
        # world's observation of it, once taken out
        self._seen: tuple[Observation, int, bool, np.ndarray] | None = None
        self._observation: tuple[tuple, Observation] | None = None
        self.command: Command | None = None
        self._result: tuple[int, RunResult] | None = None

    @property
    def own_stages(self) -> bool:
        """Whether this world senses anything on its own, world by world (`sense`)."""
        return bool((self.physical and (self.joins or self.moves)) or team_targets(self.task) is None)

    @property
    def own_decide(self) -> bool:
        """Whether this world's commands take a step of their own, world by world (`decide`): the
        weight-matrix diagnostics."""
        return self.diagnostics is not None

    def sense(self, k: int, position: np.ndarray, alive: np.ndarray, target: np.ndarray | None
              ) -> np.ndarray | None:
        """This world's own stages of period k, from its robots' `position` and `alive` robots: its
        landing checks, and the targets of a task without `team_targets` (else `target`, the
        batch's), which it returns."""
        if self.physical and (k in self.joins or k in self.moves):
            self._check_landings(position, k)
        if team_targets(self.task) is None:
            found = self.task.targets(position[alive]) if alive.any() else None
            target = None
            if found is not None:
                target = np.full((self.n, 2), np.nan)
                target[alive] = found
        return target

    @property
    def alive_now(self) -> np.ndarray:
        """Which robots take part in the period sensed last (none before the first)."""
        return np.zeros(self.n, dtype=bool) if self._seen is None else self._seen[3]

    @property
    def observation(self) -> Observation | None:
        """The observation of the period this world sensed last (None before the first): the batch's
        whole observation when this world sensed alone, else its rows, taken out when first asked for."""
        seen = self._seen
        if seen is None:
            return None
        if self._observation is None or self._observation[0] is not seen:
            whole = seen[0]
            alone = len(seen[3]) == len(whole.perception.alive)
            self._observation = (seen, whole if alone else _taken(seen, self.robots))
        return self._observation[1]

    def _check_landings(self, position: np.ndarray, k: int) -> None:
        """A robot joining the physics at period k, or moved there, must not land on a robot already
        there (pymunk would throw the two apart): a SimulationError naming the event."""
        index = np.arange(self.n)
        count = self.world.robot_count
        landing = {int(i): self.join_keys[i - count]
                   for i in np.flatnonzero((self.arrives == k) & (index >= count))}
        landing |= {robot: key for key, robot, _ in self.moves.get(k, [])}
        placed = np.isin(index, list(landing))
        there = (self.arrives <= k) & ~placed
        radius = self.robots.radius
        for i, key in landing.items():
            gap = np.hypot(*(position[there] - position[i]).T) - radius[there] - radius[i]
            if len(gap) and gap.min() < 0:
                j = int(index[there][np.argmin(gap)])
                x, y = position[i]
                what = "joins" if key.split(".")[1].startswith("join") else "is moved"
                raise SimulationError(f"{key}: robot {i} {what} at ({x:g}, {y:g}) on robot {j}, their discs "
                                      f"overlapping by {-gap.min():.3g} m, at period {k} (a robot in the "
                                      "physics cannot stand in another)")

    def decide(self, command: Command | None, by_law: bool = False, checked: bool = False) -> None:
        """This period's command (the controller's, or `command`: the batch's law's when `by_law`, else
        yours), checked (unless `checked`: the batch's were, as one); the batch records it."""
        world, k = self.world, self.k
        if command is None:
            command = self.controller.step(self.observation.perception)
        elif not by_law:
            self.user_commands = True
        if not checked:
            check_command(command, self.n, self.alive_now, k)
        if self.diagnostics is not None:
            if self.user_commands:
                raise SimulationError(f"period {k} was driven by step(command): it has no weight "
                                      "matrix for [diagnostics] weight_matrices")
            try:  # read once (a `WeightMatrixSource`'s matrix may be made when read)
                matrix = self.controller.weight_matrix
            except AttributeError:
                raise SimulationError(f"controller {world.controller.name!r} exposes no "
                                      "weight_matrix, needed by [diagnostics] weight_matrices") from None
            self.diagnostics.add(matrix)
        self.command = command

    def wheel_gains(self) -> np.ndarray:
        """(n, 2) factors 1 + e on the right and left wheel speeds for this period ([noise] wheel), e
        Gaussian, kept within WHEEL_SIGMAS standard deviations (so the step-travel check can bound the
        speed they give) and the factor at least 0 (a wheel does not turn backwards by noise)."""
        sigma = self.world.noise.wheel
        bound = WHEEL_SIGMAS * sigma
        e = np.clip(self.rng_wheels.normal(0.0, sigma, (self.n, 2)), -bound, bound)
        return np.maximum(1.0 + e, 0.0)

    def fault(self, exc: BaseException) -> None:
        """End this world's run at its last whole period, keeping its status and message."""
        if isinstance(exc, SimulationError):
            self.status, self.error = "error", str(exc)
        elif isinstance(exc, KeyboardInterrupt):
            self.status, self.error = "interrupted", f"{str(exc) or 'interrupted'} at period {self.k}"
        else:  # a user's controller or model failing must not lose the run
            self.status, self.error = "error", f"{type(exc).__name__} at period {self.k}: {exc}"
        self.k = min(self.k, self.recorder.last_period(self.b))  # a period not recorded is cut
        self.done = True

    def result(self, physical: bool, wall_time: float, clearance: Clearance) -> RunResult:
        """The RunResult of the periods run so far: trajectory, metrics, status (`clearance`: the
        world's solid shapes and robot radii, which a batch's worlds share)."""
        if self._result is not None and self._result[0] == self.k:
            return self._result[1]
        world = self.world
        trajectory = self.recorder.trajectory(self.b)
        if self.user_commands:
            trajectory = replace(trajectory, coordination=None)
        circular = bool(self.coordinating and self.controller.circular)
        metrics = consensus_metrics(trajectory, world.task.consensus_tolerance, circular)
        metrics.update(contact_metrics(trajectory, clearance, physical, world.run.substeps,
                                       world.run.record_every == 1))
        if world.team:
            metrics.update(team_metrics(trajectory, world.team_names, self.robots.team))
        if self.voronoi:
            metrics["links_beyond_range"] = links_beyond_range(trajectory, world.comm_range)
        if world.network.lossy:
            metrics["delivery_rate"] = self.network.delivery_rate
        status, error = self.status, self.error
        try:
            metrics.update(self.task.metrics(trajectory, physical))
        except Exception as exc:  # a task's measure failing keeps the run and says so
            status, error = "error", error or f"the task's metrics failed: {type(exc).__name__}: {exc}"
        if world.run.record_every > 1:
            metrics.update(dict.fromkeys(unmeasured(metrics, physical)))
        if self.diagnostics is not None:
            diag = self.diagnostics
            series = diag.arrays()
            trajectory = replace(trajectory, **series)
            mean_w = diag.total / diag.count if diag.count else None
            metrics.update(diagnostics_metrics(series["product_rank"], series["product_kappa"],
                                               series["product_nu"], mean_w))
        info = {"physics_dt": world.run.control_period / world.run.substeps if physical else None,
                "substeps": world.run.substeps if physical else None}
        result = RunResult(world, trajectory, metrics, wall_time, status, error, info)
        self._result = (self.k, result)
        return result


CHUNK_ROBOTS = 512
"""A physical model in lockstep drives at most this many robots (whole worlds of them, at least one)
as one model; a batch of more runs as models of that many, one after another, each all of a period's
physics steps: a physics step of one model steps each of its worlds' pymunk spaces, and those of a few
hundred worlds do not stay in the processor's caches from one step to the next
(benchmarks/README.md, "Worlds in chunks, VMAS side by side")."""


class _Chunks:
    """A robot model over several worlds as models of a few worlds each, run one after another: a
    world each for a model without `lockstep` (a plugin's); for a physical one with it, chunks of up
    to CHUNK_ROBOTS robots. Worlds never touch one another's robots, so each world moves as alone."""

    def __init__(self, cls: type, spec: RobotSpec, poses: list[np.ndarray],
                 spaces: list[Any] | None, params: dict[str, Any], worlds: int) -> None:
        self.n = len(poses[0])
        starts = range(0, len(poses), worlds)
        if worlds == 1:
            self.models = [cls(spec, p, s, **params)
                           for p, s in zip(poses, spaces or [None] * len(poses), strict=True)]
        else:
            self.models = [cls(spec, np.vstack(poses[b:b + worlds]), spaces[b:b + worlds], **params)
                           for b in starts]
        self.rows = [slice(b * self.n, min(b + worlds, len(poses)) * self.n) for b in starts]

    def state(self) -> RobotState:
        """Every world's state, stacked."""
        return stack([m.state() for m in self.models])

    def set_present(self, present: np.ndarray) -> None:
        """Each chunk's share of the mask to its own model."""
        for model, rows in zip(self.models, self.rows, strict=True):
            model.set_present(present[rows])

    def place(self, robots: np.ndarray, poses: np.ndarray) -> None:
        """Each chunk's robots to its own model (`robots` index the stacked team)."""
        for model, rows in zip(self.models, self.rows, strict=True):
            mine = (robots >= rows.start) & (robots < rows.stop)
            if mine.any():
                model.place(robots[mine] - rows.start, poses[mine])

    def set_wheel_gains(self, gains: np.ndarray) -> None:
        """Each chunk's share of the wheel factors to its own model."""
        for model, rows in zip(self.models, self.rows, strict=True):
            model.set_wheel_gains(gains[rows])

    def advance(self, command: Command, alive: np.ndarray, T: float, substeps: int,
                samples: int = 1) -> list[RobotState]:
        """Each chunk's share of the command to its own model, which runs the period's physics steps;
        the states inside, stacked."""
        inside = [m.advance(span(command, rows), alive[rows], T, substeps, samples)
                  for m, rows in zip(self.models, self.rows, strict=True)]
        return [stack(states) for states in zip(*inside, strict=True)]


def build_model(cls: type, spec: RobotSpec, poses: list[np.ndarray], spaces: list[Any] | None,
                params: dict[str, Any]) -> Any:
    """The robot model of one world (poses[0], spaces[0]), or of several: for a class with
    `lockstep`, one model over them all (ideal) or over chunks of them (physical, `_Chunks`), else
    one per world; `params`: the model's own table."""
    if len(poses) == 1:
        return cls(spec, poses[0], None if spaces is None else spaces[0], **params)
    if not lockstep(cls):
        return _Chunks(cls, spec, poses, spaces, params, 1)
    worlds = max(1, CHUNK_ROBOTS // len(poses[0]))
    if spaces is None or len(poses) <= worlds:
        return cls(spec, np.vstack(poses), spaces, **params)
    return _Chunks(cls, spec, poses, spaces, params, worlds)


def world_model(world: World, classes: list[type], poses: list[np.ndarray], spaces: list[Any] | None) -> Any:
    """The robot model of a world's worlds (`build_model`); a mixed team's: one per team, as one
    (`sim2d.sim.teams`)."""
    if not world.team:
        return build_model(classes[0], robot_spec(world), poses, spaces,
                           world.robots.model_params(world.robots.model))
    index = team_index(world.team_of, len(poses))
    members = [(cls, robot_spec(world, t), team.model_params(team.model))
               for t, (cls, team) in enumerate(zip(classes, world.teams, strict=True))]
    if spaces is not None:
        return Teams.in_physics(members, np.vstack(poses), spaces, index)
    mine = [np.flatnonzero(world.team_of == t) for t in range(len(members))]
    return Teams([build_model(cls, spec, [p[rows] for p in poses], None, params)
                  for (cls, spec, params), rows in zip(members, mine, strict=True)], index, None)


def _brake(lane: _Lane, heading_kind: bool) -> Command:
    """The command of a world that has ended while others run on: stand still (its robots count as dead)."""
    zero = np.zeros(lane.n)
    if heading_kind:
        return Command(zero, heading=lane.observation.state.heading)
    return Command(zero, turn_rate=zero)


class _Runs:
    """What `Simulation` (one world) and `Batch` (one world per seed, in lockstep) share: the worlds
    as lanes of one engine, a control period at a time over all of them (a single run is the engine
    with one lane, `seeds` None). Each public class gives its own typed observations and results."""

    def __init__(self, world: World, seeds: list[int] | None) -> None:
        self.world = world
        self.seeds = seeds
        self.done = True
        self.lanes: list[_Lane] = []
        self.shared: SharedController | None = None
        self._started: float | None = None

    @property
    def k(self) -> int:
        """The current period (for a batch, the furthest any world has reached)."""
        return max(lane.k for lane in self.lanes)

    @property
    def task(self) -> Task:
        """The first world's task (every world of a batch has the same)."""
        return self.lanes[0].task

    def _reset(self) -> None:
        """Start the run afresh from the world's seed (or seeds) and sense period 0."""
        world = self.world
        self._started = time.perf_counter()
        self._clearance: Clearance | None = None  # the metrics' shapes, made when first asked for
        load_plugins(world.plugins)
        self.n = world.team_size
        run = world.run  # its derived figures, read once
        self._T, self._periods = run.control_period, run.periods
        self._substeps, self._samples = run.substeps, run.samples
        worlds = [world] if self.seeds is None else [world.with_seed(s) for s in self.seeds]
        classes = [model_class(world, t) for t in range(len(world.teams))]
        self.physical = bool(classes[0].physical)
        walls = world_walls(world)  # the seeds' worlds differ in their draws only
        spec = world.robots.range_sensor
        self.range_sensor = (None if spec is None else
                             RangeSensor(walls, world.robots.radius, spec.rays, spec.fov, spec.max_range,
                                         spec.noise))
        scan = (None if self.range_sensor is None else
                (self.range_sensor.angles, self.range_sensor.max_range, self.range_sensor.full_turn))
        self.safety = (None if world.safety is None else
                       SafetyFilter(world.safety.clearance, world.safety.gain, world.safety.robots,
                                    world.safety.circulation, world.robots.radius,
                                    scan if world.safety.obstacles == "ranges" else None))
        self.avoid = (None if world.avoid is None else
                      AvoidLayer(world.avoid.distance, world.robots.radius, scan, world.robots.v_max))
        self.lanes = [_Lane(w, self.n, self.physical, walls) for w in worlds]
        first = self.lanes[0]
        rays = 0 if world.robots.range_sensor is None else world.robots.range_sensor.rays
        self.recorder = Recorder(len(worlds), world.run.periods, self.n, first.coordinating,
                                 world.run.samples, rays, contacts=self.physical,
                                 every=world.run.record_every)
        for b, lane in enumerate(self.lanes):
            lane.b, lane.recorder = b, self.recorder
        self._arrives = np.stack([lane.arrives for lane in self.lanes])
        self._fails = np.stack([lane.fails for lane in self.lanes])
        self._joins = set().union(*(lane.joins for lane in self.lanes))  # the periods some world has joins
        self.channel = Channel(world.network.delay, world.network.bits, world.comm_range,
                               self._arrives.reshape(-1))
        self._robots = stack([lane.robots for lane in self.lanes])
        self._own = any(lane.own_stages for lane in self.lanes)
        self._own_decide = any(lane.own_decide for lane in self.lanes)
        self._kind: bool | None = None  # whether the commands are headings (None before the first)
        self.sensor = (BoundarySensor(world.boundary[0].points, world.boundary_range)
                       if world.boundary else None)
        sees = world.sensing_ranges if world.team else world.sensing_range  # a mixed team's: each its own
        self.obstacles = ObstacleSensor(walls, sees) if walls.polygons or len(walls.segments) else None
        spaces = [build_space(lane.walls) for lane in self.lanes] if self.physical else None
        self.watch = None if spaces is None else ContactWatch(spaces)
        poses = [lane.poses for lane in self.lanes]
        self.shared = self._shared_controller()
        for lane in self.lanes:
            lane.controller.reset(self.n, lane.rng_controller)
        moved = [key for period in self.lanes[0].moves.values() for key, _, _ in period]
        for cls, team in zip(classes, world.teams, strict=True):
            if moved and not places(cls):
                raise SimulationError(f"{moved[0]}: the robot model {team.model!r} cannot move a robot "
                                      "(it has no place(robots, poses) method)")
        self.model = world_model(world, classes, poses, spaces)
        self.done = False
        self._observe(self.lanes, self._states(0), faults=False)

    def _observe(self, lanes: list[_Lane], state: RobotState, faults: bool = True) -> None:
        """Sense the period the running `lanes` have reached, from every world's `state` (stacked):
        a task's `team_targets` once over all of them, each world's own stages where the world has
        some (`_own_stages`), then, over every world still sensing, the graphs (disk or fixed, a
        law's Voronoi neighbours, the links that fail), the range sensor, the noise, the channel,
        the boundary and obstacle detectors, the recording and the observation, side by side (one
        block-diagonal graph)."""
        n, world, k = self.n, self.world, lanes[0].k
        T = self._T
        self._whole = None  # until every world has sensed this period
        which = [lane.b for lane in lanes]
        alive = _alive_at(self._arrives, self._fails, k)
        if len(lanes) < len(self.lanes):
            state, alive = self._rows(state, which), alive[which]
        position = state.position.reshape(len(lanes), n, 2)
        target, targeted = _team_targets(lanes[0].task, position, alive)
        if self._own:
            lanes, state, alive, target, targeted = self._own_stages(lanes, state, alive, target, targeted,
                                                                     faults)
            if not lanes:
                return
            which = [lane.b for lane in lanes]
            position = state.position.reshape(len(lanes), n, 2)
        disk = disk_graphs(position, alive, world.comm_range) if world.network.kind == "disk" else None
        graph = radio_graphs(disk, position, alive, [lane.network for lane in lanes], lanes[0].voronoi)
        ranges = (None if self.range_sensor is None else
                  self.range_sensor.read(state.position, state.heading, alive.reshape(-1),
                                         (self._arrives[which] <= k).reshape(-1),
                                         [lane.rng_sensing for lane in lanes]))
        position, heading = self._measured(lanes, state)
        messages = None
        if not self.channel.exact:
            rows = slice(None) if len(lanes) == len(self.lanes) else self._rows_of(which)
            messages = self.channel.deliver(k, position, heading, self._coordination(lanes, heading), rows)
        if k == 0 and lanes[0].coordinating:  # the laws start from the measured headings
            self.recorder.coordinate(0, self._worlds(lanes), heading)
        links = upper_links(graph.indptr, graph.indices)
        indptr = graph.indptr
        self.recorder.state(k, k * T, self._worlds(lanes), state, alive, indptr[1:] - indptr[:-1], links,
                            link_ends(links, n, len(lanes)), target, targeted, ranges)
        self._alive = alive = alive.reshape(-1)  # the robots of the worlds sensing now taking part
        perception = Perception(
            k=k, t=k * T, T=T, position=position, heading=heading, speed=state.speed,
            alive=alive, neighbours=graph,
            boundary=None if self.sensor is None else self.sensor.view(state.position, alive),
            task=lanes[0].task.info,
            obstacles=None if self.obstacles is None else self.obstacles.view(state.position, alive),
            ranges=ranges, messages=messages,
            robots=self._robots if len(lanes) == len(self.lanes) else stack([lane.robots for lane in lanes]),
        )
        whole = Observation(perception, state, target)
        self._whole = whole if len(lanes) == len(self.lanes) else None
        for j, (lane, has, rows) in enumerate(zip(lanes, targeted.tolist(), alive.reshape(len(lanes), n),
                                                  strict=True)):
            lane._seen = (whole, j, has, rows)
        if k == self._periods:
            for lane in lanes:
                lane.done = True

    def _measured(self, lanes: list[_Lane], state: RobotState) -> tuple[np.ndarray, np.ndarray]:
        """The positions and headings the running `lanes`' robots measure ([noise] position and
        heading: each world's draws from its own sensing generator, after its range noise)."""
        noise, n = self.world.noise, self.n
        position, heading = state.position, state.heading
        if noise.position:
            position = position + np.concatenate([lane.rng_sensing.normal(0.0, noise.position, (n, 2))
                                                  for lane in lanes])
        if noise.heading:
            heading = wrap(heading + np.concatenate([lane.rng_sensing.normal(0.0, noise.heading, n)
                                                     for lane in lanes]))
        return position, heading

    def _coordination(self, lanes: list[_Lane], heading: np.ndarray) -> np.ndarray | None:
        """What the running `lanes`' robots send as their coordination variables: their controllers'
        (a law that has none yet: the measured `heading`), None for a law without."""
        if not lanes[0].coordinating:
            return None
        n = self.n
        return np.concatenate([heading[j * n:(j + 1) * n] if values is None else values
                               for j, values in enumerate(lane.controller.coordination for lane in lanes)])

    def _own_stages(self, lanes: list[_Lane], state: RobotState, alive: np.ndarray, target: np.ndarray | None,
                    targeted: np.ndarray, faults: bool
                    ) -> tuple[list[_Lane], RobotState, np.ndarray, np.ndarray | None, np.ndarray]:
        """The one place a batch's period goes world by world: each world's own stages
        (`_Lane.sense`: landings, a task without `team_targets`), each on its own rows. A world
        whose stage raises ends there when `faults` (else the error propagates); returns the worlds
        still sensing, their rows of `state` and `alive`, their targets side by side, and which of
        them have targets."""
        n, k = self.n, lanes[0].k
        kept, found = [], []
        for j, lane in enumerate(lanes):
            try:
                found.append(lane.sense(k, state.position[j * n:(j + 1) * n], alive[j],
                                        target[j * n:(j + 1) * n] if targeted[j] else None))
                kept.append(j)
            except Exception as exc:
                if not faults:
                    raise
                lane.fault(exc)
        if len(kept) < len(lanes):
            lanes, state, alive = [lanes[j] for j in kept], self._rows(state, kept), alive[kept]
        if not kept:
            return [], state, alive, None, targeted
        target, targeted = _stack_targets(found, n)
        return lanes, state, alive, target, targeted

    def _side_by_side(self) -> Observation:
        """Every world's observation side by side: the one sensed, when every world sensed the period
        together (`Observations.side_by_side`, without asking each world)."""
        return Observations(self.lanes).side_by_side() if self._whole is None else self._whole

    def _worlds(self, lanes: list[_Lane]) -> slice | np.ndarray:
        """Where `lanes` are in the batch's recording: every world, or their places."""
        return slice(None) if len(lanes) == len(self.lanes) else np.array([lane.b for lane in lanes])

    def _rows_of(self, worlds: list[int]) -> np.ndarray:
        """The stacked rows of `worlds`."""
        n = self.n
        return np.concatenate([np.arange(b * n, (b + 1) * n) for b in worlds])

    def _rows(self, value: Any, worlds: list[int]) -> Any:
        """The rows of `worlds` of a stacked state or command."""
        rows = self._rows_of(worlds)
        return replace(value, **{f.name: getattr(value, f.name)[rows] for f in fields(value)
                                 if getattr(value, f.name) is not None})

    def _decided(self, lanes: list[_Lane], command: Command) -> None:
        """Record the running `lanes`' commands of period k (rows of every world's `command`) and their
        controllers' coordination variables after it."""
        k, worlds = lanes[0].k, self._worlds(lanes)
        if len(lanes) < len(self.lanes):
            command = self._rows(command, [lane.b for lane in lanes])
        self.recorder.command(k, worlds, command)
        if not lanes[0].coordinating:
            return
        n = self.n  # NaN for a law that has none yet (its periods were your commands)
        if self.shared is not None:  # one law's variables over every world
            values = self.shared.controller.coordination
            values = np.full(len(self.lanes) * n, np.nan) if values is None else values
            if len(lanes) < len(self.lanes):
                values = values.reshape(len(self.lanes), n)[[lane.b for lane in lanes]].reshape(-1)
        else:
            values = np.concatenate([np.full(n, np.nan) if v is None else v
                                     for v in (lane.controller.coordination for lane in lanes)])
        self.recorder.coordinate(k + 1, worlds, values)

    def _moved(self, lanes: list[_Lane], inside: list[RobotState]) -> None:
        """Record the running `lanes`' period k: its deepest contacts and the states inside it ([run]
        frame_period; every world's, stacked); move them on to period k + 1."""
        k, worlds = lanes[0].k, self._worlds(lanes)
        if self.watch is not None:
            seen = self.watch.take()
            if len(lanes) < len(self.lanes):
                seen = tuple(value[worlds] for value in seen)
            self.recorder.contact(k, worlds, *seen)
        samples = self._samples
        if samples > 1:
            if len(inside) != samples - 1:
                raise SimulationError(f"robot model returned {len(inside)} states inside period "
                                      f"{k}, expected {samples - 1} ([run] frame_period)")
            T = self._T
            alive = np.concatenate([lane.alive_now for lane in lanes])
            for j, between in enumerate(inside, 1):
                if len(lanes) < len(self.lanes):
                    between = self._rows(between, [lane.b for lane in lanes])
                self.recorder.frame(k * samples + j, (k + j / samples) * T, worlds, between, alive)
        for lane in lanes:
            lane.k = k + 1

    def _shared_controller(self) -> SharedController | None:
        """For a batch whose controller class declares `lockstep`, one instance over every world,
        each lane holding its share; else None (every lane steps its own)."""
        lanes = self.lanes
        first = lanes[0].controller
        if len(lanes) == 1 or not lockstep(type(first)):
            return None
        shared = SharedController(first, len(lanes), self.n)
        shared.reset(lanes[0].rng_controller)
        for b, lane in enumerate(lanes):
            lane.controller = shared.share(b)
        return shared

    def _states(self, k: int) -> RobotState:
        """Every world's state at the start of period k (joins and moves applied), stacked."""
        if (self._joins and (k == 0 or k in self._joins)
                and any(lane.joins and (k == 0 or k in lane.joins) for lane in self.lanes if not lane.done)):
            self.model.set_present(np.concatenate([lane.arrives <= k for lane in self.lanes]))
        moved = self.lanes[0].moves.get(k)
        if moved:
            worlds = [b for b, lane in enumerate(self.lanes) if not lane.done]
            robots = np.array([b * self.n + robot for b in worlds for _, robot, _ in moved], dtype=np.int64)
            poses = np.array([pose for _ in worlds for _, _, pose in moved], dtype=float)
            self.model.place(robots, poses)
        return self.model.state()

    def _period(self, command: Command | list[Command | None] | None) -> None:
        """One control period: decide (or take `command`), check, record, act, sense the next period
        (`step` but for the observation it returns)."""
        if self.done:
            raise SimulationError("the run is over: call reset() to run it again")
        world, k = self.world, self.k
        commands, by_law = self._given(command)
        try:
            whole, running = self._decide(command, commands, by_law)
            if running:
                kind = whole.heading is not None
                if self._kind is not None and kind != self._kind:
                    raise ValueError("a controller must not switch between heading and turn-rate commands")
                self._kind = kind
                ran = set(running)
                if world.noise.wheel:
                    self.model.set_wheel_gains(np.concatenate(
                        [lane.wheel_gains() if lane in ran else np.ones((self.n, 2)) for lane in self.lanes]))
                self._decided(running, whole)
                alive = (self._alive if len(running) == len(self.lanes) else
                         np.concatenate([lane.alive_now if lane in ran else np.zeros(self.n, bool)
                                         for lane in self.lanes]))
                inside = self.model.advance(whole, alive, self._T, self._substeps, self._samples)
                self._moved(running, inside)
                self._observe(running, self._states(k + 1))
        except (Exception, KeyboardInterrupt) as exc:  # the model, or Ctrl-C: every world still running
            for lane in self.lanes:
                if not lane.done:
                    lane.fault(exc)
        self.done = all(lane.done for lane in self.lanes)

    def _given(self, command: Command | list[Command | None] | None) -> tuple[list[Any], bool]:
        """`step`'s `command` as one per world (a side-by-side Command standing for each) and whether
        every running world's is the law's (None), or a SimulationError for a batch given too few or
        too many, or commands for only some worlds while its law runs once over them all."""
        worlds = len(self.lanes)
        if self.seeds is None:
            return [command], command is None
        if command is None:  # the law's for every world (the run is not over: some world runs)
            return [None] * worlds, True
        commands = [command] * worlds if isinstance(command, Command) else command or [None] * worlds
        if len(commands) != worlds:
            raise SimulationError(f"step() got {len(commands)} commands for {worlds} seeds")
        by_law = {c is None for lane, c in zip(self.lanes, commands, strict=True) if not lane.done}
        if self.shared is not None and len(by_law) > 1:
            raise SimulationError(f"the controller {self.world.controller.name!r} runs once over every "
                                  "world of this batch: step() takes commands for every world or "
                                  "for none")
        return commands, by_law == {True}

    def _decide(self, command: Command | list[Command | None] | None, commands: list[Any], by_law: bool
                ) -> tuple[Command | None, list[_Lane]]:
        """This period's commands of every world side by side (a brake for a world that has ended),
        and the worlds running on: the batch's law's (once over all worlds, for a `lockstep` law),
        or `command`'s (`commands`: one per world, or a Command of every world's rows side by side;
        `by_law`: none was given for a running world).
        Taken as they are when every world runs and needs no step of its own (`_Lane.own_decide`)
        and the command is well formed as one; else world by world (`_Lane.decide`), where a world
        whose command fails ends alone. The running worlds' commands then go through the avoidance
        and safety layers together (`_layered`)."""
        n, worlds, k = self.n, len(self.lanes), self.k
        side_by_side = self.seeds is not None and isinstance(command, Command)
        given_checked = side_by_side and _well_formed(command, worlds * n)
        shared = self.shared is not None and by_law
        checked = given_checked
        if shared:
            try:
                self.shared.decide(self._side_by_side().perception)
                checked = _well_formed(self.shared.command, worlds * n)
            except Exception as exc:  # the law failed for the world: every world still running
                for lane in self.lanes:
                    if not lane.done:
                        lane.fault(exc)
                return None, []
        if checked and not self._own_decide and not any(lane.done for lane in self.lanes):
            if not shared:
                for lane in self.lanes:
                    lane.user_commands = True
            return self._layered(self.shared.command if shared else command, self.lanes), list(self.lanes)
        if side_by_side:
            commands = [command_part(command, b, n) for b in range(worlds)]
        running = []
        for b, (lane, given) in enumerate(zip(self.lanes, commands, strict=True)):
            if lane.done:
                continue
            try:
                if shared:
                    lane.decide(self.shared.commands(b), by_law=True, checked=checked)
                else:
                    lane.decide(given, checked=given_checked)
                running.append(lane)
            except Exception as exc:
                lane.fault(exc)
        if not running:
            return None, []
        heading_kind = running[0].command.heading is not None
        for lane in running[1:]:
            if (lane.command.heading is not None) != heading_kind:
                raise SimulationError(f"period {k}: the worlds of a batch must all be "
                                      "commanded by heading or all by turn rate")
        if len(self.lanes) == 1:  # a single run's command as it is
            return self._layered(running[0].command, running), running
        ran = set(running)
        moving = [lane.command if lane in ran else _brake(lane, heading_kind) for lane in self.lanes]
        whole = Command(
            np.concatenate([c.speed for c in moving]),
            heading=np.concatenate([c.heading for c in moving]) if heading_kind else None,
            turn_rate=None if heading_kind else np.concatenate([c.turn_rate for c in moving]))
        return self._layered(whole, running), running

    def _layered(self, command: Command, running: list[_Lane]) -> Command:
        """Every world's checked `command` side by side, the running worlds' rows through the avoidance
        and safety layers, once over all of them (each robot's change its own: the layers are
        local, so the worlds' rows are each as alone)."""
        if self.avoid is None and self.safety is None:
            return command
        every = len(running) == len(self.lanes)
        worlds = [lane.b for lane in running]
        perception = (self._side_by_side() if every else
                      Observations(self.lanes).side_by_side(worlds)).perception
        mine = command if every else self._rows(command, worlds)
        if self.avoid is not None:
            mine = self.avoid.steer(mine, perception)
        if self.safety is not None:
            mine = self.safety.filter(mine, perception)
        if every:
            return mine
        rows = self._rows_of(worlds)
        out = {}
        for f in fields(command):
            whole = getattr(command, f.name)
            if whole is not None:
                whole = whole.copy()
                whole[rows] = getattr(mine, f.name)
            out[f.name] = whole
        return Command(**out)

    def interrupt(self, exc: KeyboardInterrupt) -> None:
        """End every world still running at its last whole period, as Ctrl-C does inside `step`."""
        for lane in self.lanes:
            if not lane.done:
                lane.fault(exc)
        self.done = True

    def _run(self, progress: Callable[[int], None] | None) -> None:
        """Reset and step to the end (or until every world has ended)."""
        self._reset()
        while not self.done:
            self._period(None)
            if progress is not None and any(lane.status == "ok" for lane in self.lanes):
                progress(self.k)

    def _trajectories(self) -> list[Trajectory]:
        """Each world's recording so far."""
        return [self.recorder.trajectory(lane.b) for lane in self.lanes]

    def _results(self) -> list[RunResult]:
        """Each world's RunResult of the periods run so far."""
        if self._started is None:
            raise SimulationError("nothing has run yet: call reset() first")
        wall_time = (time.perf_counter() - self._started) / len(self.lanes)
        if self._clearance is None:  # every world's walls and robots are the first's
            first, world = self.lanes[0], self.world
            self._clearance = Clearance([(geom, thickness) for _, geom, thickness in first.walls.shapes()],
                                        first.robots.radius if world.team else world.robots.radius)
        return [lane.result(self.physical, wall_time, self._clearance) for lane in self.lanes]


class Simulation(_Runs):
    """One run of a world, a control period at a time.

    `reset()` deploys the team and builds the space, network, sensors,
    controller and task, and returns the first `Observation`; `step()` runs
    one control period and returns the observation after it; `done` is true
    after the last period or a fault; `result()` is the `RunResult` of the
    periods so far (metrics computed once per period count).
    `step(command)` drives the robots with your own `Command` instead of the
    controller's for that period; a run with such periods records no
    coordination variables (the metrics then use the headings). Many seeds
    of one world run fastest as a `Batch`.
    """

    def __init__(self, world: World) -> None:
        super().__init__(world, None)

    @property
    def observation(self) -> Observation | None:
        """The observation of the current period (None before `reset()`)."""
        return self.lanes[0].observation if self.lanes else None

    @property
    def status(self) -> str:
        """"ok", "error" or "interrupted"."""
        return self.lanes[0].status

    @property
    def error(self) -> str | None:
        """The message of the fault that ended the run, else None."""
        return self.lanes[0].error

    @property
    def ended(self) -> bool:
        """Whether the run has ended, at its last period or at a fault."""
        return self.lanes[0].done

    def reset(self) -> Observation:
        """Start the run afresh from the world's seed; the observation of period 0."""
        self._reset()
        return self.lanes[0].observation

    def step(self, command: Command | None = None) -> Observation:
        """One control period: decide (or take `command`), check, record, act, sense the next period."""
        self._period(command)
        return self.lanes[0].observation

    def run(self, progress: Callable[[int], None] | None = None) -> RunResult:
        """Reset, step to the end (or the first fault), and return the result."""
        self._run(progress)
        return self.result()

    def trajectory(self) -> Trajectory:
        """What has been recorded so far, without the metrics `result()` computes."""
        return self._trajectories()[0]

    def result(self) -> RunResult:
        """The RunResult of the periods run so far."""
        return self._results()[0]


class Batch(_Runs):
    """One run of a world per seed, all in lockstep in one process, a control period at a time.

    Every world of the batch is the same world file with `[run] seed` set to
    one seed. `reset()` and `step()` return one observation per seed
    (`Observations`: `obs[b]` is seed b's, taken out of every world's
    observation side by side when first read, and `obs.side_by_side()` is
    that one); `step(commands)` takes a list (None where the controller
    decides) or one `Command` of every world's robots side by side (rows
    b n .. (b + 1) n seed b's; its shape and values checked as one);
    `status`, `error` and `ended` are lists, and `result()` returns one
    `RunResult` per seed (its `wall_time` is the batch's divided by the
    number of seeds). A world that faults ends there while the others go
    on; `done` is true once every world has ended. When the controller
    declares `lockstep`, a period takes commands for every world or for
    none. Every seed's result equals `Simulation` of that seed bit for bit.
    """

    def __init__(self, world: World, seeds: Iterable[int]) -> None:
        seeds = [int(s) for s in seeds]
        if not seeds:
            raise ValueError("Batch(world, seeds) needs at least one seed")
        super().__init__(world, seeds)

    @property
    def observation(self) -> Observations | None:
        """The observations of the current period, one per seed (None before `reset()`)."""
        return Observations(self.lanes) if self.lanes else None

    @property
    def status(self) -> list[str]:
        """Per seed: "ok", "error" or "interrupted"."""
        return [lane.status for lane in self.lanes]

    @property
    def error(self) -> list[str | None]:
        """Per seed: the message of the fault that ended its run, else None."""
        return [lane.error for lane in self.lanes]

    @property
    def ended(self) -> list[bool]:
        """Per seed: whether its run has ended, at its last period or at a fault."""
        return [lane.done for lane in self.lanes]

    def reset(self) -> Observations:
        """Start every seed's run afresh; their observations of period 0."""
        self._reset()
        return Observations(self.lanes)

    def step(self, command: Command | list[Command | None] | None = None) -> Observations:
        """One control period of every world still running: decide (or take `command`: one per seed,
        or every world's side by side), check, record, act, sense the next period."""
        self._period(command)
        return Observations(self.lanes)

    def run(self, progress: Callable[[int], None] | None = None) -> list[RunResult]:
        """Reset, step until every world has ended, and return one result per seed."""
        self._run(progress)
        return self.result()

    def trajectory(self) -> list[Trajectory]:
        """What each seed has recorded so far, without the metrics `result()` computes."""
        return self._trajectories()

    def result(self) -> list[RunResult]:
        """One RunResult per seed, of the periods run so far."""
        return self._results()


def simulate(world: World, progress: Callable[[int], None] | None = None) -> RunResult:
    """Run a world to its end (or to the first fault) and compute its metrics."""
    return Simulation(world).run(progress)
