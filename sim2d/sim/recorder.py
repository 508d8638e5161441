"""Recording a run into preallocated arrays, one row per control period.

Everything a video or a figure needs is recorded here at run time (the
links of each period's graph as the controllers saw it, each alive robot's
target point), so that reading a run back never re-derives it.
"""

from __future__ import annotations

import numpy as np

from sim2d.types import Command, RobotState, Trajectory


class Recorder:
    """Preallocated (worlds, K + 1, n) arrays of a batch's worlds, filled in place a period at a time
    for every world that senses it; `trajectory(b, k)` cuts world b's to k periods (world b's rows
    of each array are contiguous, as a single run's are)."""

    def __init__(self, worlds: int, periods: int, n: int, coordination: bool, samples: int = 1,
                 rays: int = 0, contacts: bool = False) -> None:
        rows = periods + 1
        self.n, self.samples = n, samples
        frames = periods * samples + 1 if samples > 1 else 0
        self.frame_t = np.zeros(frames)
        self.frame_position = np.zeros((worlds, frames, n, 2))
        self.frame_heading = np.zeros((worlds, frames, n))
        self.frame_alive = np.zeros((worlds, frames, n), dtype=bool)
        self.t = np.zeros(rows)
        self.position = np.zeros((worlds, rows, n, 2))
        self.heading = np.zeros((worlds, rows, n))
        self.speed = np.zeros((worlds, rows, n))
        self.turn_rate = np.zeros((worlds, rows, n))
        self.alive = np.zeros((worlds, rows, n), dtype=bool)
        self.neighbour_count = np.zeros((worlds, rows, n), dtype=np.int32)
        # per recorded period: the links of the worlds recorded, world after world, each world's
        # robots numbered from 0, and how many each world has (a world records every period from 0
        # until it ends, so its k-th record is period k)
        self.links: list[np.ndarray] = []
        self.link_counts = np.zeros((worlds, rows), dtype=np.int64)
        self._by_world: tuple[int, np.ndarray, np.ndarray] | None = None
        self.recorded = np.zeros(worlds, dtype=np.int64)
        self.target: np.ndarray | None = None  # allocated with the first period that has targets
        self.targeted = np.zeros(worlds, dtype=bool)  # which worlds had targets in some period
        self.coordination = np.zeros((worlds, rows, n)) if coordination else None
        self.ranges = np.zeros((worlds, rows, n, rays), dtype=np.float32) if rays else None
        self.contacts = (np.full((worlds, periods), np.inf), np.full((worlds, periods), np.inf),
                         np.zeros((worlds, periods), dtype=np.int64)) if contacts else None
        self.command_speed = np.zeros((worlds, periods, n))
        self.command_angle = np.zeros((worlds, periods, n))
        self.command_is_heading = np.ones(worlds, dtype=bool)  # as the last command of each world

    def state(self, k: int, t: float, worlds: slice | np.ndarray, state: RobotState, alive: np.ndarray,
              neighbour_count: np.ndarray, links: np.ndarray, ends: np.ndarray, target: np.ndarray | None,
              targeted: np.ndarray, ranges: np.ndarray | None = None) -> None:
        """Row k of the state arrays of `worlds` (every world: slice(None)), from their states, alive
        robots, neighbour counts, targets (NaN for robots not alive; None: no world has any) and
        range readings (kept as float32) side by side (rows j n .. (j + 1) n are the j-th world's),
        which of them have targets, and the links ((links, 2), i < j) of their block-diagonal graph
        (the j-th world's are rows ends[j] .. ends[j + 1])."""
        n = self.n
        index = np.arange(len(self.recorded))[worlds]
        count = len(index)
        self.t[k] = t
        self.position[worlds, k] = state.position.reshape(count, n, 2)
        self.heading[worlds, k] = state.heading.reshape(count, n)
        self.speed[worlds, k] = state.speed.reshape(count, n)
        self.turn_rate[worlds, k] = state.turn_rate.reshape(count, n)
        self.alive[worlds, k] = alive.reshape(count, n)
        self.neighbour_count[worlds, k] = neighbour_count.reshape(count, n)
        per = np.diff(ends)
        self.link_counts[index, len(self.links)] = per
        self.links.append(links - np.repeat(np.arange(count, dtype=links.dtype) * n, per)[:, None])
        self.recorded[index] = k + 1
        if target is not None:
            if self.target is None:
                self.target = np.full(self.position.shape, np.nan)
            self.target[worlds, k] = target.reshape(count, n, 2)
            self.targeted[index[targeted]] = True
        if ranges is not None:
            self.ranges[worlds, k] = ranges.reshape(count, n, -1)
        if self.samples > 1:
            self.frame(k * self.samples, t, worlds, state, alive)

    def rows(self, b: int) -> int:
        """State rows recorded so far of world b."""
        return int(self.recorded[b])

    def frame(self, row: int, t: float, worlds: slice | np.ndarray, state: RobotState,
              alive: np.ndarray) -> None:
        """Row `row` of the frame arrays of `worlds` (period k is row k * samples), their states and
        alive robots side by side."""
        count = len(self.frame_alive[worlds])
        self.frame_t[row] = t
        self.frame_position[worlds, row] = state.position.reshape(count, self.n, 2)
        self.frame_heading[worlds, row] = state.heading.reshape(count, self.n)
        self.frame_alive[worlds, row] = alive.reshape(count, self.n)

    def command(self, k: int, worlds: slice | np.ndarray, command: Command) -> None:
        """Row k of the command arrays of `worlds`, their commands side by side (by heading or by turn
        rate, as every earlier command of theirs)."""
        count = len(self.command_speed[worlds])
        self.command_speed[worlds, k] = np.reshape(command.speed, (count, self.n))
        is_heading = command.heading is not None
        angle = command.heading if is_heading else command.turn_rate
        self.command_angle[worlds, k] = np.reshape(angle, (count, self.n))
        self.command_is_heading[worlds] = is_heading

    def contact(self, k: int, worlds: slice | np.ndarray, separation: np.ndarray, clearance: np.ndarray,
                violations: np.ndarray) -> None:
        """Period k's deepest contacts over its physics steps of `worlds` (`sim2d.chipmunk.ContactWatch`)."""
        for series, value in zip(self.contacts, (separation, clearance, violations), strict=True):
            series[worlds, k] = value

    def coordinate(self, k: int, worlds: slice | np.ndarray, values: np.ndarray) -> None:
        """Row k of the coordination variables of `worlds`, theirs side by side."""
        if self.coordination is not None:
            self.coordination[worlds, k] = np.reshape(values, self.coordination[worlds, k].shape)

    def _links_by_world(self) -> tuple[np.ndarray, np.ndarray]:
        """Every link recorded so far, world after world (each world's in the order of its records),
        and where each world's start (made once for the records there are)."""
        records = len(self.links)
        if self._by_world is None or self._by_world[0] != records:
            links = np.concatenate(self.links) if records else np.zeros((0, 2), dtype=np.int32)
            counts = self.link_counts[:, :records]
            if len(counts) > 1:  # each record's links are world after world: regroup them by world
                owner = np.repeat(np.tile(np.arange(len(counts)), records), counts.T.reshape(-1))
                links = links[np.argsort(owner, kind="stable")]
            self._by_world = (records, links, np.concatenate([[0], np.cumsum(counts.sum(axis=1))]))
        return self._by_world[1:]

    def trajectory(self, b: int, periods_done: int) -> Trajectory:
        """World b's arrays of periods 0..periods_done: views cut to length, of rows no later period
        writes (so a trajectory taken mid-run stays as it was, and a batch of long runs holds its
        recording once)."""
        rows = slice(0, periods_done + 1)
        cmd = slice(0, periods_done)
        heading_cmd = bool(self.command_is_heading[b])
        frames = slice(0, periods_done * self.samples + 1) if self.samples > 1 else None
        every, starts = self._links_by_world()
        offsets = np.concatenate([[0], np.cumsum(self.link_counts[b, :periods_done + 1])])
        return Trajectory(
            t=self.t[rows],
            position=self.position[b, rows],
            heading=self.heading[b, rows],
            speed=self.speed[b, rows],
            turn_rate=self.turn_rate[b, rows],
            alive=self.alive[b, rows],
            neighbour_count=self.neighbour_count[b, rows],
            coordination=None if self.coordination is None else self.coordination[b, rows],
            command_speed=self.command_speed[b, cmd],
            command_heading=self.command_angle[b, cmd] if heading_cmd else None,
            command_turn_rate=None if heading_cmd else self.command_angle[b, cmd],
            links=every[starts[b]:starts[b] + offsets[-1]],
            link_offsets=offsets,
            target=self.target[b, rows] if self.targeted[b] else None,
            ranges=None if self.ranges is None else self.ranges[b, rows],
            **({} if self.contacts is None else dict(zip(
                ("contact_separation", "contact_clearance", "contact_violations"),
                (series[b, cmd] for series in self.contacts), strict=True))),
            **({} if frames is None else {
                "frame_t": self.frame_t[frames],
                "frame_position": self.frame_position[b, frames],
                "frame_heading": self.frame_heading[b, frames],
                "frame_alive": self.frame_alive[b, frames],
            }),
        )
