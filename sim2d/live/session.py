"""A run that can be watched and steered while it goes, every intervention kept as world data.

`LiveRun` steps a `Simulation` at a real-time factor and takes commands
from any thread: pause, resume, one step, the speed, a restart with
another seed, stop; and the interventions, each of which becomes an
`[[event]]` of the run's world at the period it is made (t = kT):

- move robot i to (x, y, theta): `move = [{robot = i, to = [x, y, theta]}]`;
- fail robot i: `fail = [i]`;
- add a robot at (x, y, theta): `join = [[x, y, theta]]`.

An intervention at period k builds the world with its event and simulates
it again from the start to period k (at full speed: what was shown before
k is what the new world gives, the run being deterministic), so the run
that goes on is always the ordinary run of its world, and the folder
written at the end (`out`) holds that world: `sim2d.read_world(out)`,
simulated again, or `sim2d run out`, reproduces the live run bit for bit.
An intervention the world refuses (a robot put inside an obstacle, onto
another robot, outside the arena) changes nothing and says why.

A run stopped before its world's duration is written as the world cut to
the periods it ran (`run.duration = kT`).
"""

from __future__ import annotations

import math
import queue
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from sim2d import interrupts
from sim2d.live.frames import row, scene, states
from sim2d.output.results import write_run
from sim2d.sim.simulation import RunResult, Simulation, simulate
from sim2d.types import covered_region
from sim2d.world.events import arrival_periods
from sim2d.world.loading import WorldError, with_events, world_of
from sim2d.world.schema import World, WorldCheckError

IDLE = 0.02  # s between looks at the commands while paused or finished


class Refused(ValueError):
    """An intervention the world does not allow; nothing changed."""


class LiveRun:
    """A world's run, stepped at `speed` times real time (0: as fast as it goes), steerable from
    other threads (the module docstring). `publish(kind, data)` is called from the run's thread
    with ("scene", dict) when the team or the world changes and ("row", bytes) every period."""

    def __init__(self, world: World, speed: float = 1.0, out: str | Path | None = None,
                 publish: Callable[[str, Any], None] | None = None) -> None:
        self.original = world
        self.speed = check_speed(speed)
        self.out = None if out is None else Path(out)
        self.publish = publish or (lambda kind, data: None)
        self.paused = False
        self.cells = False  # the viewer asked for Voronoi cells
        self.result: RunResult | None = None
        self._commands: queue.Queue = queue.Queue()
        self._stopped = threading.Event()
        self._start(world)

    # commands, from any thread; each is carried out by the run's thread between two periods
    def command(self, op: str, **args: Any) -> threading.Event:
        """Queue a command: "pause", "resume", "step", "speed" (value), "restart" (seed), "stop",
        "cells" (on), "move" (robot, x, y, heading), "fail" (robot), "add" (x, y, heading). The
        event returned is set once it is carried out; a refusal is published as ("refused", text)."""
        done = threading.Event()
        self._commands.put((op, args, done))
        return done

    def stop(self) -> None:
        """End the live run (the loop writes the folder and returns)."""
        self.command("stop")

    @property
    def k(self) -> int:
        return self.sim.k

    @property
    def finished(self) -> bool:
        return self.sim.done

    def run(self) -> RunResult:
        """Step until stopped (the world's end pauses the run: restart or stop it); write the folder
        at the end of each run and when stopped; the result of the last run."""
        deadline = time.perf_counter()
        try:
            while not self._stopped.is_set():
                with interrupts.held():  # an intervention's new world replaces the old one whole
                    self._carry_out()
                if self._stopped.is_set():
                    break
                if self.sim.done:
                    if self.result is None:
                        self._finish(self.sim.result())
                    time.sleep(IDLE)
                    continue
                if self.paused:
                    time.sleep(IDLE)
                    deadline = time.perf_counter()
                    continue
                if self.speed:
                    wait = deadline - time.perf_counter()
                    if wait > 0:
                        time.sleep(min(wait, IDLE))
                        continue
                    period = self.world.run.control_period / self.speed
                    deadline = max(deadline, time.perf_counter() - 1.0) + period
                with interrupts.held():  # Ctrl-C comes between periods: the run so far is whole
                    self.sim.step()
                    self._show()
        finally:
            if self.result is None:
                with interrupts.held():
                    self._finish(self._cut())
        return self.result

    # the run's thread
    def _start(self, world: World) -> None:
        self.world = world
        self.sim = Simulation(world)
        self.sim.reset()
        self.result = None
        self._scene()

    def _scene(self) -> None:
        self.task = self.sim.task
        view = scene(self.world, self.task, self.sim.observation)
        self.names = view["metrics"]
        self.region = covered_region(self.task)
        self.last_scene = view | {"speed": self.speed, "paused": self.paused}
        self.publish("scene", self.last_scene)
        self._show()

    def _show(self) -> None:
        obs = self.sim.observation
        region = self.region if self.cells else None
        self.last_row = row(self.world, obs, states(self.world, obs), self.names, region)
        self.publish("row", self.last_row)

    def _carry_out(self) -> None:
        while True:
            try:
                op, args, done = self._commands.get_nowait()
            except queue.Empty:
                return
            try:
                self._apply(op, args)
            except Refused as exc:
                self.publish("refused", str(exc))
            except (KeyError, TypeError, ValueError) as exc:  # a command missing or misspelling a value
                self.publish("refused", f"{op}: bad arguments {args!r} ({type(exc).__name__}: {exc})")
            finally:
                done.set()

    def _apply(self, op: str, args: dict[str, Any]) -> None:
        if op == "pause":
            self.paused = True
        elif op == "resume":
            self.paused = False
        elif op == "step":  # one period, then paused
            self.paused = True
            if not self.sim.done:
                self.sim.step()
                self._show()
        elif op == "speed":
            self.speed = check_speed(args["value"])
        elif op == "cells":
            self.cells = bool(args["on"])
            self._show()
        elif op == "stop":
            self._stopped.set()
        elif op == "restart":
            self._start(self.original.with_seed(int(args["seed"])))
        elif op in ("move", "fail", "add"):
            self._intervene(op, args)
        else:
            raise Refused(f"unknown command {op!r}")

    def _intervene(self, op: str, args: dict[str, Any]) -> None:
        """Rebuild the world with the intervention's event at this period and run it again to here."""
        if self.sim.done:
            raise Refused("the run is over: restart it to intervene")
        k, n = self.sim.k, self.sim.n
        obs = self.sim.observation
        if op == "fail":
            robot = _robot(args, n)
            if not obs.perception.alive[robot]:
                raise Refused(f"robot {robot} is not alive")
            event = {"fail": [robot]}
        else:
            pose = [float(args["x"]), float(args["y"]), float(args.get("heading", 0.0))]
            if not all(math.isfinite(v) for v in pose):
                raise Refused(f"{op}: the pose {pose} is not finite")
            robot = _robot(args, n) if op == "move" else None
            present = arrival_periods(self.world) <= k
            if robot is not None and not present[robot]:
                raise Refused(f"robot {robot} has not joined yet")
            others = present & (np.arange(n) != robot)
            radius = obs.perception.robots.radius
            own = radius[robot] if robot is not None else self.world.robots.radius  # a joining robot's
            gap = np.hypot(*(obs.state.position[others] - pose[:2]).T) - radius[others] - own
            if len(gap) and gap.min() < 0:
                j = int(np.flatnonzero(others)[np.argmin(gap)])
                raise Refused(f"{op} refused: at ({pose[0]:.3g}, {pose[1]:.3g}) its disc would overlap "
                              f"robot {j}'s")
            event = {"move": [{"robot": robot, "to": pose}]} if op == "move" else {"join": [pose]}
        try:
            world = with_events(self.world, [{"at": k * self.world.run.control_period, **event}])
        except (WorldError, WorldCheckError) as exc:
            raise Refused(f"{op} refused: {str(exc).split(': ', 1)[-1]}") from None
        sim = Simulation(world)
        sim.reset()
        while sim.k < k and not sim.done:
            sim.step()
        if sim.error:
            raise Refused(f"{op} refused: {sim.error}")
        self.world, self.sim = world, sim
        self._scene() if op == "add" else self._show()

    def _cut(self) -> RunResult:
        """The result of a run stopped at period k before its end: its world cut to k periods, run
        again (the same periods, so the same trajectory)."""
        k = self.sim.k
        world = world_of(self.world, [f"run.duration={max(k, 1) * self.world.run.control_period!r}"])
        self.world = world
        return simulate(world)

    def _finish(self, result: RunResult) -> None:
        """Write the run's folder (when there is `out`), then hold its result and say it ended."""
        try:
            if self.out is not None:
                write_run(result, self.out)
        finally:
            self.result = result
        self.publish("ended", {"status": result.status, "periods": result.trajectory.periods,
                               "out": None if self.out is None else str(self.out)})


def _robot(args: dict[str, Any], n: int) -> int:
    robot = args.get("robot")
    if not isinstance(robot, int) or isinstance(robot, bool) or not 0 <= robot < n:
        raise Refused(f"expected a robot index in 0..{n - 1}, got {robot!r}")
    return robot


def check_speed(speed: Any) -> float:
    """A real-time factor: 0 (as fast as possible) or 0.1 to 10."""
    value = float(speed)
    if not (value == 0 or 0.1 <= value <= 10):
        raise Refused(f"speed must be 0 (as fast as possible) or within 0.1..10, got {speed!r}")
    return value
