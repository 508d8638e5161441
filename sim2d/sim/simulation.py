"""A run you can step: `Simulation(world)`, `reset()`, `step()` per control period, `result()`.

The simulation owns the loop ("do not override"): each period it senses,
asks the controller (or takes your command), checks the command, records,
and advances the robot model. A fault inside a period (a controller
raising, a non-finite command, Ctrl-C) ends the run early but keeps every
period recorded so far: `result()` carries its status and error message.
`simulate(world)` is the loop to the end.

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
from collections.abc import Callable
from dataclasses import dataclass, field, fields, replace
from typing import Any

import numpy as np

from sim2d.measure.consensus import consensus_metrics
from sim2d.measure.diagnostics import ProductDiagnostics, diagnostics_metrics
from sim2d.plugins import load_plugins
from sim2d.sim.deploy import deploy
from sim2d.sim.network import NetworkModel
from sim2d.sim.recorder import Recorder, Trajectory
from sim2d.sim.sensing import BoundarySensor
from sim2d.sim.space import build_space
from sim2d.types import Command, Coordinating, Perception, RobotSpec, RobotState, WeightMatrixSource
from sim2d.world.events import arrival_periods, failure_periods, join_poses
from sim2d.world.geometry import world_walls
from sim2d.world.loading import WorldError, build_controller, build_task, model_class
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


def robot_spec(world: World) -> RobotSpec:
    """The RobotSpec of a world's team."""
    return RobotSpec(**{f.name: getattr(world.robots, f.name) for f in fields(RobotSpec)})


def check_command(command: Command, n: int, alive: np.ndarray, k: int) -> None:
    """Shapes (n,) and finite values for every alive robot, or a SimulationError."""
    if not isinstance(command, Command):
        raise SimulationError(f"expected a sim2d.types.Command at period {k}, got {type(command).__name__}")
    for name in ("speed", "heading", "turn_rate"):
        value = getattr(command, name)
        if value is None:
            continue
        if np.shape(value) != (n,):
            raise SimulationError(
                f"controller returned {name} of shape {np.shape(value)}, expected ({n},) at period {k}"
            )
        finite = np.isfinite(value)
        if finite.all():
            continue
        bad = np.flatnonzero(alive & ~finite)
        if len(bad):
            raise SimulationError(
                f"controller returned a non-finite {name} ({value[bad[0]]}) for robot {bad[0]} "
                f"at period {k}"
            )


def run_rngs(world: World) -> list[np.random.Generator]:
    """Independent generators for deployment, network and controller, from the run's seed."""
    return [np.random.default_rng(s) for s in np.random.SeedSequence(world.run.seed).spawn(3)]


def initial_poses(world: World, rng: np.random.Generator) -> np.ndarray:
    """The (team, 3) start poses, joining robots' last; a region that cannot hold the team is a WorldError."""
    try:
        return np.vstack([deploy(world, rng), join_poses(world)])
    except WorldCheckError as exc:
        raise WorldError(world.source or world.name, exc.path, exc.message) from None


class Simulation:
    """One run of a world, a control period at a time.

    `reset()` deploys the team and builds the space, network, sensors,
    controller and task, and returns the first `Observation`; `step()` runs
    one control period and returns the observation after it; `done` is true
    after the last period or a fault; `result()` is the `RunResult` of the
    periods so far (metrics computed once per period count).
    `step(command)` drives the robots with your own `Command` instead of the
    controller's for that period; a run with such periods records no
    coordination variables (the metrics then use the headings).
    """

    def __init__(self, world: World) -> None:
        self.world = world
        self.done = True
        self.observation: Observation | None = None
        self._result: tuple[int, RunResult] | None = None
        self._started: float | None = None

    def reset(self) -> Observation:
        """Start the run afresh from the world's seed; the observation of period 0."""
        world = self.world
        self._started = time.perf_counter()
        load_plugins(world.plugins)
        rng_deploy, rng_network, rng_controller = run_rngs(world)
        self.n = world.team_size
        self.spec = robot_spec(world)
        poses = initial_poses(world, rng_deploy)
        cls = model_class(world)
        self.physical = bool(cls.physical)
        space = build_space(world_walls(world)) if self.physical else None
        self.model = cls(self.spec, poses, space)
        self.task = build_task(world)
        self.controller = build_controller(world)
        self.controller.reset(self.n, rng_controller)
        self.network = NetworkModel(world.network.kind, world.comm_range, world.network.adjacency,
                                    world.network.dropout, rng_network)
        self.sensor = (BoundarySensor(world.boundary[0].points, world.boundary_range)
                       if world.boundary else None)
        self.fails = failure_periods(world)
        self.arrives = arrival_periods(world)
        self.joins = set(self.arrives[world.robots.count:].tolist())
        self.coordinating = isinstance(self.controller, Coordinating)
        self.recorder = Recorder(world.run.periods, self.n, self.coordinating, world.run.samples)
        self.diagnostics = (ProductDiagnostics(self.n, world.run.periods)
                            if world.diagnostics.weight_matrices else None)
        self.status, self.error = "ok", None
        self.user_commands = False
        self.k = 0
        self._result = None
        self.done = False
        self._observe()
        return self.observation

    def _observe(self) -> None:
        """Sense period k and record its state row."""
        world, k = self.world, self.k
        T = world.run.control_period
        alive = (self.arrives <= k) & (self.fails > k)
        if self.joins and (k == 0 or k in self.joins):
            self.model.set_present(self.arrives <= k)
        state = self.model.state()
        graph = self.network.graph(state.position, alive)
        target = None  # every robot's target point, NaN for the robots not alive
        found = self.task.targets(state.position[alive]) if alive.any() else None
        if found is not None:
            target = np.full((self.n, 2), np.nan)
            target[alive] = found
        self.recorder.state(k, k * T, state, alive, graph, target)
        if k == 0 and self.coordinating:
            self.recorder.coordinate(0, state.heading)
        perception = Perception(
            k=k, t=k * T, T=T, position=state.position, heading=state.heading,
            speed=state.speed, alive=alive, neighbours=graph,
            boundary=None if self.sensor is None else self.sensor.view(state.position, alive),
            task=self.task.info,
        )
        self.observation = Observation(perception, state, target)
        if k == world.run.periods:
            self.done = True

    def step(self, command: Command | None = None) -> Observation:
        """One control period: decide (or take `command`), check, record, act, sense the next period."""
        if self.done:
            raise SimulationError("the run is over: call reset() to run it again")
        world, k = self.world, self.k
        perception = self.observation.perception
        try:
            if command is None:
                command = self.controller.step(perception)
            else:
                self.user_commands = True
            check_command(command, self.n, perception.alive, k)
            self.recorder.command(k, command)
            if self.coordinating:
                self.recorder.coordinate(k + 1, self.controller.coordination)
            if self.diagnostics is not None:
                if self.user_commands:
                    raise SimulationError(f"period {k} was driven by step(command): it has no weight "
                                          "matrix for [diagnostics] weight_matrices")
                if not isinstance(self.controller, WeightMatrixSource):
                    raise SimulationError(f"controller {world.controller.name!r} exposes no "
                                          "weight_matrix, needed by [diagnostics] weight_matrices")
                self.diagnostics.add(self.controller.weight_matrix)
            samples = world.run.samples
            T = world.run.control_period
            inside = self.model.advance(command, perception.alive, T, world.run.substeps, samples)
            if samples > 1:
                if len(inside) != samples - 1:
                    raise SimulationError(f"robot model returned {len(inside)} states inside period "
                                          f"{k}, expected {samples - 1} ([run] frame_period)")
                for j, between in enumerate(inside, 1):
                    self.recorder.frame(k * samples + j, (k + j / samples) * T, between, perception.alive)
            self.k = k + 1
            self._observe()
        except (Exception, KeyboardInterrupt) as exc:
            self._fault(exc)
        return self.observation

    def _fault(self, exc: BaseException) -> None:
        """End the run at the last whole period, keeping its status and message."""
        if isinstance(exc, SimulationError):
            self.status, self.error = "error", str(exc)
        elif isinstance(exc, KeyboardInterrupt):
            self.status, self.error = "interrupted", f"{str(exc) or 'interrupted'} at period {self.k}"
        else:  # a user's controller or model failing must not lose the run
            self.status, self.error = "error", f"{type(exc).__name__} at period {self.k}: {exc}"
        self.k = min(self.k, self.recorder.rows - 1)  # a period whose state was not recorded is cut
        self.done = True

    def run(self, progress: Callable[[int], None] | None = None) -> RunResult:
        """Reset, step to the end (or the first fault), and return the result."""
        self.reset()
        while not self.done:
            self.step()
            if progress is not None and self.status == "ok":
                progress(self.k)
        return self.result()

    def result(self) -> RunResult:
        """The RunResult of the periods run so far: trajectory, metrics, status."""
        if self._started is None:
            raise SimulationError("nothing has run yet: call reset() first")
        if self._result is not None and self._result[0] == self.k:
            return self._result[1]
        world = self.world
        trajectory = self.recorder.trajectory(self.k)
        if self.user_commands:
            trajectory = replace(trajectory, coordination=None)
        circular = bool(self.coordinating and self.controller.circular)
        metrics = consensus_metrics(trajectory, self.spec.radius, world.task.consensus_tolerance, circular)
        metrics.update(self.task.metrics(trajectory, self.physical))
        if self.diagnostics is not None:
            diag = self.diagnostics
            series = diag.arrays()
            trajectory = replace(trajectory, **series)
            mean_w = diag.total / diag.count if diag.count else None
            metrics.update(diagnostics_metrics(series["product_rank"], series["product_kappa"],
                                               series["product_nu"], mean_w))
        info = {"physics_dt": world.run.control_period / world.run.substeps if self.physical else None,
                "substeps": world.run.substeps if self.physical else None}
        result = RunResult(world, trajectory, metrics, time.perf_counter() - self._started,
                           self.status, self.error, info)
        self._result = (self.k, result)
        return result


def simulate(world: World, progress: Callable[[int], None] | None = None) -> RunResult:
    """Run a world to its end (or to the first fault) and compute its metrics."""
    return Simulation(world).run(progress)
