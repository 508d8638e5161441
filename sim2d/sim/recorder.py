"""Recording a run into preallocated arrays, one row per control period.

Everything a video or a figure needs is recorded here at run time (the
links of each period's graph as the controllers saw it, each alive robot's
target point), so that reading a run back never re-derives it.
"""

from __future__ import annotations

import numpy as np

from sim2d.types import Command, RobotState, Trajectory


class Recorder:
    """Preallocated (K + 1, n) arrays filled in place; `trajectory(k)` cuts them to k periods."""

    def __init__(self, periods: int, n: int, coordination: bool, samples: int = 1, rays: int = 0,
                 contacts: bool = False) -> None:
        rows = periods + 1
        self.samples = samples
        frames = periods * samples + 1 if samples > 1 else 0
        self.frame_t = np.zeros(frames)
        self.frame_position = np.zeros((frames, n, 2))
        self.frame_heading = np.zeros((frames, n))
        self.frame_alive = np.zeros((frames, n), dtype=bool)
        self.t = np.zeros(rows)
        self.position = np.zeros((rows, n, 2))
        self.heading = np.zeros((rows, n))
        self.speed = np.zeros((rows, n))
        self.turn_rate = np.zeros((rows, n))
        self.alive = np.zeros((rows, n), dtype=bool)
        self.neighbour_count = np.zeros((rows, n), dtype=np.int32)
        self.links: list[np.ndarray] = []
        self.target: np.ndarray | None = None  # allocated with the first period that has targets
        self.coordination = np.zeros((rows, n)) if coordination else None
        self.ranges = np.zeros((rows, n, rays), dtype=np.float32) if rays else None
        self.contacts = (np.full(periods, np.inf), np.full(periods, np.inf),
                         np.zeros(periods, dtype=np.int64)) if contacts else None
        self.command_speed = np.zeros((periods, n))
        self.command_angle = np.zeros((periods, n))
        self.command_is_heading: bool | None = None

    def state(self, k: int, t: float, state: RobotState, rows: slice, alive: np.ndarray,
              neighbour_count: np.ndarray, links: np.ndarray, target: np.ndarray | None = None,
              ranges: np.ndarray | None = None) -> None:
        """Row k of the state arrays from rows `rows` of the batch's `state`, this world's `alive`,
        neighbour counts and links ((links, 2), i < j) of the period's graph, its targets ((n, 2), NaN
        for robots not alive) and range readings ((n, rays), kept as float32)."""
        self.t[k] = t
        self.position[k] = state.position[rows]
        self.heading[k] = state.heading[rows]
        self.speed[k] = state.speed[rows]
        self.turn_rate[k] = state.turn_rate[rows]
        self.alive[k] = alive
        self.neighbour_count[k] = neighbour_count
        self.links.append(links)
        if target is not None:
            if self.target is None:
                self.target = np.full(self.position.shape, np.nan)
            self.target[k] = target
        if ranges is not None:
            self.ranges[k] = ranges
        if self.samples > 1:
            self.frame(k * self.samples, t, state, rows, alive)

    @property
    def rows(self) -> int:
        """State rows recorded so far."""
        return len(self.links)

    def frame(self, row: int, t: float, state: RobotState, rows: slice, alive: np.ndarray) -> None:
        """Row `row` of the frame arrays (period k is row k * samples) from rows `rows` of `state`."""
        self.frame_t[row] = t
        self.frame_position[row] = state.position[rows]
        self.frame_heading[row] = state.heading[rows]
        self.frame_alive[row] = alive

    def command(self, k: int, command: Command) -> None:
        """Row k of the command arrays."""
        self.command_speed[k] = command.speed
        is_heading = command.heading is not None
        self.command_angle[k] = command.heading if is_heading else command.turn_rate
        if self.command_is_heading is None:
            self.command_is_heading = is_heading
        elif self.command_is_heading != is_heading:
            raise ValueError("a controller must not switch between heading and turn-rate commands")

    def contact(self, k: int, separation: float, clearance: float, violations: int) -> None:
        """Period k's deepest contacts over its physics steps (`sim2d.chipmunk.ContactWatch`)."""
        for series, value in zip(self.contacts, (separation, clearance, violations), strict=True):
            series[k] = value

    def coordinate(self, k: int, values: np.ndarray) -> None:
        """Row k of the coordination variables."""
        if self.coordination is not None:
            self.coordination[k] = values

    def trajectory(self, periods_done: int) -> Trajectory:
        """The arrays of periods 0..periods_done: views cut to length, of rows no later period
        writes (so a trajectory taken mid-run stays as it was, and a batch of long runs holds its
        recording once)."""
        rows = slice(0, periods_done + 1)
        cmd = slice(0, periods_done)
        heading_cmd = self.command_is_heading is not False
        frames = slice(0, periods_done * self.samples + 1) if self.samples > 1 else None
        return Trajectory(
            t=self.t[rows],
            position=self.position[rows],
            heading=self.heading[rows],
            speed=self.speed[rows],
            turn_rate=self.turn_rate[rows],
            alive=self.alive[rows],
            neighbour_count=self.neighbour_count[rows],
            coordination=None if self.coordination is None else self.coordination[rows],
            command_speed=self.command_speed[cmd],
            command_heading=self.command_angle[cmd] if heading_cmd else None,
            command_turn_rate=None if heading_cmd else self.command_angle[cmd],
            links=np.concatenate(self.links[:periods_done + 1]).reshape(-1, 2),
            link_offsets=np.concatenate([[0], np.cumsum([len(x) for x in self.links[:periods_done + 1]])]),
            target=None if self.target is None else self.target[rows],
            ranges=None if self.ranges is None else self.ranges[rows],
            **({} if self.contacts is None else dict(zip(
                ("contact_separation", "contact_clearance", "contact_violations"),
                (series[cmd] for series in self.contacts), strict=True))),
            **({} if frames is None else {
                "frame_t": self.frame_t[frames],
                "frame_position": self.frame_position[frames],
                "frame_heading": self.frame_heading[frames],
                "frame_alive": self.frame_alive[frames],
            }),
        )
