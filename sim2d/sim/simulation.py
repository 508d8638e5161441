"""The run loop: sensing, controller, robot model, recording; one control period at a time.

The engine owns the loop ("do not override"); a controller only fills in
`step(perception) -> Command`. A fault inside the loop (a controller raising,
a non-finite command, Ctrl-C) ends the run early but keeps every period
recorded so far: the result carries its status and error message.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field, fields, replace
from typing import Any

import numpy as np

from sim2d import robots
from sim2d.measure.consensus import consensus_metrics
from sim2d.measure.diagnostics import ProductDiagnostics, diagnostics_metrics
from sim2d.sim.network import NetworkModel
from sim2d.sim.recorder import Recorder, Trajectory
from sim2d.sim.sensing import BoundarySensor
from sim2d.sim.space import build_space
from sim2d.tasks.formation import formation_metrics
from sim2d.types import Command, Perception, RobotSpec, TaskInfo
from sim2d.world.deploy import deploy
from sim2d.world.events import arrival_periods, failure_periods, join_poses
from sim2d.world.geometry import world_walls
from sim2d.world.loading import WorldError, build_controller, resolve_class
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


def robot_spec(world: World) -> RobotSpec:
    """The RobotSpec of a world's team."""
    return RobotSpec(**{f.name: getattr(world.robots, f.name) for f in fields(RobotSpec)})


def task_info(world: World) -> TaskInfo:
    """The task knowledge every robot is told."""
    side = world.boundary[0].side if world.boundary else None
    corridor = world.corridor
    return TaskInfo(
        kind=world.task.kind,
        speed=world.robots.speed,
        heading_steps=world.robots.heading_steps,
        landmarks=tuple(tuple(lm.at) for lm in world.landmark),
        boundary_side=side,
        corridor_axis=None if corridor is None else corridor.axis,
        corridor_width=None if corridor is None else corridor.width,
    )


def check_command(command: Command, n: int, alive: np.ndarray, k: int) -> None:
    """Shapes (n,) and finite values for every alive robot, or a SimulationError."""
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


def check_deployment(world: World) -> np.ndarray:
    """The start poses the run with this seed would use (for `sim2d check`)."""
    return initial_poses(world, run_rngs(world)[0])


def simulate(world: World, progress: Callable[[int], None] | None = None) -> RunResult:
    """Run a world to its end (or to the first fault) and compute its metrics."""
    started = time.perf_counter()
    rng_deploy, rng_network, rng_controller = run_rngs(world)
    n = world.team_size
    T = world.run.control_period
    K = world.run.periods
    substeps = world.run.substeps
    spec = robot_spec(world)
    poses = initial_poses(world, rng_deploy)
    model_cls = resolve_class(world.robots.model, robots.MODELS)
    space = build_space(world_walls(world)) if model_cls.physical else None
    model = model_cls(spec, poses, space)
    controller = build_controller(world)
    controller.reset(n, rng_controller)
    network = NetworkModel(world.network.kind, world.comm_range, world.network.adjacency,
                           world.network.dropout, rng_network)
    sensor = (BoundarySensor(world.boundary[0].points, world.boundary_range)
              if world.boundary else None)
    task = task_info(world)
    fails = failure_periods(world)
    arrives = arrival_periods(world)
    joins = set(arrives[world.robots.count:].tolist())
    has_coordination = hasattr(controller, "coordination")
    samples = world.run.samples
    rec = Recorder(K, n, has_coordination, samples)
    diag = ProductDiagnostics(n, K) if world.diagnostics.weight_matrices else None
    status, error, k = "ok", None, 0
    try:
        for k in range(K + 1):
            alive = (arrives <= k) & (fails > k)
            if joins and (k == 0 or k in joins):
                model.set_present(arrives <= k)
            state = model.state()
            graph = network.graph(state.position, alive)
            rec.state(k, k * T, state, alive, np.diff(graph.indptr))
            if k == 0 and has_coordination:
                rec.coordinate(0, state.heading)
            if k == K:
                break
            perception = Perception(
                k=k, t=k * T, T=T, position=state.position, heading=state.heading,
                speed=state.speed, alive=alive, neighbours=graph,
                boundary=None if sensor is None else sensor.view(state.position, alive),
                task=task,
            )
            command = controller.step(perception)
            check_command(command, n, alive, k)
            rec.command(k, command)
            if has_coordination:
                rec.coordinate(k + 1, controller.coordination)
            if diag is not None:
                weights = getattr(controller, "weight_matrix", None)
                if weights is None:
                    raise SimulationError(f"controller {world.controller.name!r} exposes no "
                                          "weight_matrix, needed by [diagnostics] weight_matrices")
                diag.add(weights)
            inside = model.advance(command, alive, T, substeps, samples)
            if samples > 1:
                if len(inside) != samples - 1:
                    raise SimulationError(f"robot model returned {len(inside)} states inside period "
                                          f"{k}, expected {samples - 1} ([run] frame_period)")
                for j, between in enumerate(inside, 1):
                    rec.frame(k * samples + j, (k + j / samples) * T, between, alive)
            if progress is not None:
                progress(k + 1)
    except SimulationError as exc:
        status, error = "error", str(exc)
    except KeyboardInterrupt:
        status, error = "interrupted", f"interrupted at period {k}"
    except Exception as exc:  # a user's controller or model failing must not lose the run
        status, error = "error", f"{type(exc).__name__} at period {k}: {exc}"
    trajectory = rec.trajectory(k)
    metrics = consensus_metrics(trajectory, spec.radius, world.task.consensus_tolerance,
                                bool(getattr(controller, "circular", False)))
    if world.task.kind != "consensus" and trajectory.alive[-1].any():
        metrics.update(formation_metrics(world, trajectory, model_cls.physical))
    if diag is not None:
        series = diag.arrays()
        trajectory = replace(trajectory, **series)
        mean_w = diag.total / diag.count if diag.count else None
        metrics.update(diagnostics_metrics(series["product_rank"], series["product_kappa"],
                                           series["product_nu"], mean_w))
    info = {"physics_dt": T / substeps if model_cls.physical else None,
            "substeps": substeps if model_cls.physical else None}
    return RunResult(world, trajectory, metrics, time.perf_counter() - started, status, error, info)
