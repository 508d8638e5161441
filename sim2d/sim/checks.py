"""Checks a plugin author runs on their own classes: `check_controller` and `check_model`.

Each raises `PluginCheckError` with one line saying what is wrong, or
returns a short description of what it checked:

- the class has the members of its protocol (`sim2d.types`), before it is
  instantiated;
- it runs in the given world for a few periods: commands (or states) of
  shape (n,), finite for every alive robot;
- it is deterministic: the same seed and inputs give bit-identical outputs;
- a controller is local: robot i's command does not change when robots
  that no message can bring to i change (`check_locality`);
- a class that declares `lockstep` (a controller or a model) moves or
  commands each of 3 worlds run together exactly as that world alone.

`sim2d check WORLD --plugin FILE.py` runs them on the plugin classes a world
names.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse.csgraph import shortest_path

from sim2d.sim.lockstep import SharedController, join_perceptions
from sim2d.sim.network import disk_graph
from sim2d.sim.sensing import BoundarySensor
from sim2d.sim.simulation import (
    Simulation,
    SimulationError,
    build_model,
    check_command,
    initial_poses,
    robot_spec,
    run_rngs,
)
from sim2d.sim.space import build_space
from sim2d.types import (
    Command,
    Controller,
    Messages,
    Perception,
    RobotModel,
    RobotState,
    TaskInfo,
    TeamView,
    lockstep,
    message,
    missing_members,
)
from sim2d.world.geometry import world_walls
from sim2d.world.loading import build_task
from sim2d.world.schema import World, team_world

CHECK_PERIODS = 5


class PluginCheckError(ValueError):
    """A plugin class does not do what its protocol asks."""


def _require(cls: type, protocol: type, kind: str) -> None:
    missing = missing_members(cls, protocol)
    if missing:
        raise PluginCheckError(f"{cls.__name__} is not a {kind}: it has no {', '.join(missing)}")


def hops(controller: Controller) -> int:
    """How far a message brings information: 2 when robots send their neighbour lists, else 1."""
    return 2 if "neighbours" in controller.message else 1


def check_locality(cls: type, params: dict, task: TaskInfo, sensor: BoundarySensor | None = None,
                   comm_range: float = 1.5, n: int = 40, seed: int = 5, channel: bool = False
                   ) -> tuple[int, int]:
    """Robot i's command ignores robots beyond its message reach; (robots checked, robots reached).

    n robots at random in a square of side 5.3 R_c, the disk graph held
    fixed; with `channel`, the messages carry values that differ from the
    senders' own (as a delayed or quantised channel's do). For every robot i
    with robots out of reach, those robots get new headings, speeds and
    positions: i's command must not change. As a
    check that the test has teeth, moving i's neighbours must change it for
    most robots ("reached").
    """
    rng = np.random.default_rng(seed)
    side = 5.3 * comm_range
    pos = rng.uniform(0, side, (n, 2))
    heading = rng.uniform(0, np.pi, n)
    speed = rng.uniform(0, 0.5, n)
    alive = np.ones(n, dtype=bool)
    graph = disk_graph(pos, alive, comm_range)
    distance = shortest_path(graph, unweighted=True)
    garble = np.random.default_rng(seed + 1)  # the channel's difference, apart from the layout's draws
    shift, turn = garble.normal(0, 0.1, (n, 2)), garble.normal(0, 0.1, n)
    team = np.arange(n) % 2  # two teams of robots that sense to different ranges (a mixed team's)
    robots = TeamView(team, np.full(n, 0.15), np.full(n, 1.0), np.full(n, 2.0), np.where(team, 1.6, 0.8))

    def command(p: np.ndarray, h: np.ndarray, s: np.ndarray) -> Command:
        controller = cls(**params)
        controller.reset(n, np.random.default_rng(0))
        view = None if sensor is None else sensor.view(p, alive)
        messages = Messages(p + shift, h + turn) if channel else None
        return controller.step(Perception(k=0, t=0.0, T=0.5, position=p, heading=h, speed=s,
                                          alive=alive, neighbours=graph, boundary=view, task=task,
                                          messages=messages, robots=robots))

    limit = hops(cls(**params))
    before = command(pos, heading, speed)
    checked = reached = 0
    for i in range(n):
        far = np.flatnonzero(distance[i] > limit)
        if len(far) == 0:
            continue
        h2, s2, p2 = heading.copy(), speed.copy(), pos.copy()
        h2[far] = rng.uniform(0, np.pi, len(far))
        s2[far] += 1.0
        p2[far] += rng.normal(0, 0.01, (len(far), 2))
        after = command(p2, h2, s2)
        for name in ("speed", "heading", "turn_rate"):
            a, b = getattr(after, name), getattr(before, name)
            if a is not None and a[i] != b[i]:
                raise PluginCheckError(f"{cls.__name__} is not local: robot {i}'s {name} changed when "
                                       f"robots {limit + 1} or more hops away changed")
        checked += 1
        near = np.flatnonzero(distance[i] == 1)
        if len(near):
            h3, p3 = heading.copy(), pos.copy()
            h3[near] += 1.0
            p3[near] += 0.3
            moved = command(p3, h3, speed)
            angle = moved.heading if moved.heading is not None else moved.turn_rate
            reference = before.heading if before.heading is not None else before.turn_rate
            reached += bool(angle[i] != reference[i] or moved.speed[i] != before.speed[i])
    return checked, reached


def _commands(cls: type, world: World, periods: int) -> list[tuple[Perception, Command]]:
    """The controller's commands for the first periods of the world, driving the robots with them,
    each with the perception it answered."""
    sim = Simulation(world)
    obs = sim.reset()
    controller = cls(**world.controller.params)
    controller.reset(sim.n, run_rngs(world)[2])
    out = []
    for _ in range(min(periods, world.run.periods)):
        cmd = controller.step(obs.perception)
        try:
            check_command(cmd, sim.n, obs.perception.alive, obs.perception.k)
        except SimulationError as exc:
            raise PluginCheckError(f"{cls.__name__}: {exc}") from None
        out.append((obs.perception, cmd))
        obs = sim.step(cmd)
        if sim.status != "ok":
            raise PluginCheckError(f"{cls.__name__}: the run failed: {sim.error}")
    return out


def _same(a: np.ndarray | None, b: np.ndarray | None) -> bool:
    return (a is None and b is None) or (a is not None and b is not None and a.tobytes() == b.tobytes())


def _same_command(a: Command, b: Command) -> bool:
    return all(_same(getattr(a, f), getattr(b, f)) for f in ("speed", "heading", "turn_rate"))


def check_controller(cls: type, world: World, periods: int = CHECK_PERIODS) -> str:
    """Check a controller class in `world` (its `[controller]` parameters); what was checked."""
    _require(cls, Controller, "controller")
    controller = cls(**world.controller.params)
    said = message(controller)
    if not isinstance(said, tuple) or not all(isinstance(m, str) for m in said):
        raise PluginCheckError(f"{cls.__name__} must say what each robot sends its neighbours: "
                               "message = a tuple of names, e.g. ('coordination', 'position')")
    first = _commands(cls, world, periods)
    again = _commands(cls, world, periods)
    for k, ((_, a), (_, b)) in enumerate(zip(first, again, strict=True)):
        if not _same_command(a, b):
            raise PluginCheckError(f"{cls.__name__} is not deterministic: period {k} differs between "
                                   "two runs with the same seed")
    task = build_task(world).info
    sensor = BoundarySensor(world.boundary[0].points, world.boundary_range) if world.boundary else None
    checked, reached = check_locality(cls, world.controller.params, task, sensor, world.comm_range)
    together = ""
    if lockstep(cls):
        _check_lockstep(cls, world, periods)
        together = ", once over 3 worlds as alone"
    return (f"controller {cls.__name__}: {len(first)} periods of commands finite and of shape "
            f"({world.team_size},), deterministic, local within {hops(controller)} hop(s) "
            f"({checked} robots checked, {reached} reached by their neighbours){together}")


def _check_lockstep(cls: type, world: World, periods: int, worlds: int = 3) -> None:
    """A controller that declares lockstep, stepped once over `worlds` seeds' perceptions side by side,
    must command each world's robots exactly as it does that world alone."""
    runs = [_commands(cls, world.with_seed(world.run.seed + b), periods) for b in range(worlds)]
    shared = SharedController(cls(**world.controller.params), worlds, world.team_size)
    shared.reset(run_rngs(world)[2])
    for k, period in enumerate(zip(*runs, strict=True)):
        shared.decide(join_perceptions([perception for perception, _ in period]))
        for b, (_, own) in enumerate(period):
            if not _same_command(own, shared.commands(b)):
                raise PluginCheckError(f"{cls.__name__} declares lockstep, but at period {k} its commands "
                                       f"for world {b} of {worlds} differ from that world's alone")


def _states(cls: type, world: World, periods: int, worlds: int = 1) -> list[RobotState]:
    """The states of a fixed command sequence from the world's start poses (with `worlds` > 1, of
    that many worlds in lockstep, the seed's first and the next seeds' after it)."""
    spec = robot_spec(world)
    poses = [initial_poses(w, run_rngs(w)[0]) for w in
             [world.with_seed(world.run.seed + b) for b in range(worlds)]]
    spaces = [build_space(world_walls(world)) for _ in poses] if cls.physical else None
    model = build_model(cls, spec, poses, spaces, world.robots.model_params(world.robots.model))
    n, run = worlds * len(poses[0]), world.run
    alive = np.ones(n, dtype=bool)
    model.set_present(alive)
    states = [model.state()]
    for k in range(periods):
        command = Command(np.full(n, 0.5 * spec.wheel_v_max), heading=np.full(n, 0.3 * k))
        inside = model.advance(command, alive, run.control_period, run.substeps, run.samples)
        if len(inside) != run.samples - 1:
            raise PluginCheckError(f"{cls.__name__}.advance returned {len(inside)} states inside the "
                                   f"period, expected {run.samples - 1} ([run] frame_period)")
        states += [*inside, model.state()]
    for j, state in enumerate(states):
        for name, shape in (("position", (n, 2)), ("heading", (n,)), ("speed", (n,)), ("turn_rate", (n,))):
            value = np.asarray(getattr(state, name))
            if value.shape != shape or not np.isfinite(value).all():
                raise PluginCheckError(f"{cls.__name__}: state {j} has {name} of shape {value.shape} "
                                       f"(expected {shape}) or non-finite values")
    return states


def check_model(cls: type, world: World, periods: int = CHECK_PERIODS) -> str:
    """Check a robot-model class on `world`'s team and start poses; what was checked."""
    _require(cls, RobotModel, "robot model")
    first, again = _states(cls, world, periods), _states(cls, world, periods)
    for j, (a, b) in enumerate(zip(first, again, strict=True)):
        if not all(_same(np.asarray(getattr(a, f)), np.asarray(getattr(b, f)))
                   for f in ("position", "heading", "speed", "turn_rate")):
            raise PluginCheckError(f"{cls.__name__} is not deterministic: state {j} differs between "
                                   "two runs from the same poses and commands")
    if not lockstep(cls):
        return (f"robot model {cls.__name__}: {periods} periods, states finite and of shape "
                f"({world.team_size}, ...), deterministic")
    n = world.team_size
    for j, (a, b) in enumerate(zip(first, _states(cls, world, periods, worlds=3), strict=True)):
        if not all(_same(np.asarray(getattr(a, f)), np.asarray(getattr(b, f))[:n])
                   for f in ("position", "heading", "speed", "turn_rate")):
            raise PluginCheckError(f"{cls.__name__} declares lockstep, but state {j} of a world "
                                   "driven with two others differs from the same world alone")
    return (f"robot model {cls.__name__}: {periods} periods, states finite and of shape "
            f"({n}, ...), deterministic, in lockstep with 2 other worlds as alone")


def check_plugins(world: World) -> list[str]:
    """Run the checks on every class the world names that sim2d does not ship; what was checked."""
    from sim2d.controllers import CONTROLLERS
    from sim2d.robots import MODELS
    from sim2d.world.loading import controller_class, model_class

    out = []
    for t, team in enumerate(world.teams):
        if team.model not in MODELS.names():
            out.append(check_model(model_class(world, t), team_world(world, t)))
    if world.controller.name not in CONTROLLERS.names():
        out.append(check_controller(controller_class(world), world))
    return out


