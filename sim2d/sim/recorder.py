"""Recording a run into preallocated arrays, one row per control period (or per m-th: `[run]
record_every`).

Everything a video or a figure needs is recorded here at run time (the
links of each period's graph as the controllers saw it, each alive robot's
target point), so that reading a run back never re-derives it.

With `record_every` = m > 1 the state rows hold periods 0, m, 2m, ... and
the last period run: period k is written into row ceil(k / m), so a row
between two kept periods holds the latest period written there until a kept
period takes it over, and a run that ends anywhere ends on its last period.
The command rows hold the commands of the kept periods (one per state row
but the last, as without decimation); the contact series keep every period
(one number a world and period, not one a robot).
"""

from __future__ import annotations

import mmap

import numpy as np
from numba import njit

from sim2d.types import Command, RobotState, Trajectory

HUGE_PAGE_SIZE = 4 << 20  # numpy asks for 2 MiB pages for an array this large or larger


def _zeros(shape: tuple[int, ...], dtype: type = np.float64) -> np.ndarray:
    """np.zeros(shape, dtype) for an array of several worlds' rows (shape[0] worlds) or of 4 MiB or
    more, in memory the kernel maps and zeroes 4 KiB at a time as it is first written. numpy asks for
    2 MiB pages for a large array, and a world's rows are contiguous, so one period's row of every
    world touches a page of each world: the whole recording was zeroed and resident from the first
    period on (512 worlds of 10 robots on diff_drive, 8,000 periods: 3.1 GB after the reset, which
    took 2.9-9.0 s; benchmarks/README.md, "SpaceIO's own accessors, a batch's recording page by
    page"). A large team's rows are written once each, and a 2 MiB page first written in a run's
    loop is slow to come by: recording a period of 10^6 robots took 98-110 ms in them and 31-32 ms
    in 4 KiB pages (benchmarks/README.md, "A million robots' graph in cell order, their points mixed
    in one pass"). A small array of one world stays numpy's."""
    size = int(np.prod(shape)) * np.dtype(dtype).itemsize
    if (shape[0] < 2 and size < HUGE_PAGE_SIZE) or size == 0:
        return np.zeros(shape, dtype)
    pages = mmap.mmap(-1, size)
    if hasattr(mmap, "MADV_NOHUGEPAGE"):  # where the system gives huge pages unasked
        pages.madvise(mmap.MADV_NOHUGEPAGE)
    return np.frombuffer(pages, dtype=dtype).reshape(shape)


class Recorder:
    """Preallocated (worlds, rows, n) arrays of a batch's worlds (rows = K + 1, or ceil(K / m) + 1
    recording every m-th period), filled in place a period at a time for every world that senses
    it; `trajectory(b)` cuts world b's to the periods it has run (world b's rows of each array are
    contiguous, as a single run's are)."""

    def __init__(self, worlds: int, periods: int, n: int, coordination: bool, samples: int = 1,
                 rays: int = 0, contacts: bool = False, every: int = 1) -> None:
        if samples > 1 and every > 1:
            raise ValueError("frames between control periods are recorded for every period")
        self.n, self.samples, self.every = n, samples, every
        rows = self.row(periods) + 1
        frames = periods * samples + 1 if samples > 1 else 0
        self.frame_t = np.zeros(frames)
        self.frame_position = _zeros((worlds, frames, n, 2))
        self.frame_heading = _zeros((worlds, frames, n))
        self.frame_alive = _zeros((worlds, frames, n), bool)
        self.t = np.zeros((worlds, rows))
        self.period = np.zeros((worlds, rows), dtype=np.int64)
        self.position = _zeros((worlds, rows, n, 2))
        self.heading = _zeros((worlds, rows, n))
        self.speed = _zeros((worlds, rows, n))
        self.turn_rate = _zeros((worlds, rows, n))
        self.alive = _zeros((worlds, rows, n), bool)
        self.neighbour_count = _zeros((worlds, rows, n), np.int32)
        # per kept period: the links of the worlds recorded, world after world, each world's robots
        # numbered from 0, and how many each world has (a world records every kept period from 0
        # until it ends, so its r-th record is row r); a world's links of a period between kept
        # ones wait in `pending` until the next kept period
        self.links: list[np.ndarray] = []
        self.link_counts = np.zeros((worlds, rows), dtype=np.int64)
        self.pending: list[np.ndarray | None] = [None] * worlds
        self._by_world: tuple[int, np.ndarray, np.ndarray] | None = None
        self.last = np.full(worlds, -1, dtype=np.int64)  # each world's last period recorded
        self._every_world = np.arange(worlds)
        self.target: np.ndarray | None = None  # allocated with the first period that has targets
        self.targeted = np.zeros(worlds, dtype=bool)  # which worlds had targets in some period
        self.coordination = _zeros((worlds, rows, n)) if coordination else None
        self.ranges = _zeros((worlds, rows, n, rays), np.float32) if rays else None
        self.contacts = (np.full((worlds, periods), np.inf), np.full((worlds, periods), np.inf),
                         np.zeros((worlds, periods), dtype=np.int64)) if contacts else None
        self.command_speed = _zeros((worlds, rows - 1, n))
        self.command_angle = _zeros((worlds, rows - 1, n))
        self.command_is_heading = np.ones(worlds, dtype=bool)  # as the last command of each world

    def state(self, k: int, t: float, worlds: slice | np.ndarray, state: RobotState, alive: np.ndarray,
              neighbour_count: np.ndarray, links: np.ndarray, ends: np.ndarray, target: np.ndarray | None,
              targeted: np.ndarray, ranges: np.ndarray | None = None) -> None:
        """Period k's state of `worlds` (every world: slice(None)), at time t, into its row: their
        states, alive robots, neighbour counts, targets (NaN for robots not alive; None: no world has
        any) and range readings (kept as float32) side by side (rows j n .. (j + 1) n are the j-th
        world's), which of them have targets, and the links ((links, 2), i < j) of their
        block-diagonal graph (the j-th world's are rows ends[j] .. ends[j + 1])."""
        n, row = self.n, self.row(k)
        index = self._every_world[worlds]
        count = len(index)
        _write_states(index, row, t, k, state.position.reshape(-1, 2), state.heading.reshape(-1),
                      state.speed.reshape(-1), state.turn_rate.reshape(-1), alive.reshape(-1),
                      neighbour_count.reshape(-1), self.t, self.period, self.position, self.heading,
                      self.speed, self.turn_rate, self.alive, self.neighbour_count, self.last)
        per = ends[1:] - ends[:-1]
        # each world's links numbered as alone (one world's are: the links themselves, kept as given)
        own = links if count == 1 else links - np.repeat(np.arange(count, dtype=links.dtype) * n,
                                                          per)[:, None]
        kept = k % self.every == 0
        if kept:
            self.link_counts[worlds, len(self.links)] = per
            self.links.append(own)
        if self.every > 1:
            for j, b in enumerate(index):
                self.pending[b] = None if kept else own[ends[j]:ends[j + 1]]
        if target is not None:
            if self.target is None:  # NaN in the rows written so far, each later row written in turn
                self.target = _zeros(self.position.shape)
                self.target[:, :row + 1] = np.nan
            self.target[worlds, row] = target.reshape(count, n, 2)
            self.targeted[index[targeted]] = True
        elif self.target is not None:  # no targets this period (or a row an earlier period wrote into)
            self.target[worlds, row] = np.nan
        if ranges is not None:
            self.ranges[worlds, row] = ranges.reshape(count, n, -1)
        if self.samples > 1:
            self.frame(k * self.samples, t, worlds, state, alive)

    def row(self, k: int) -> int:
        """The state row period k is written into: ceil(k / m)."""
        return -(-k // self.every)

    def last_period(self, b: int) -> int:
        """World b's last period recorded (-1: none yet)."""
        return int(self.last[b])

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
        """Period k's commands of `worlds`, side by side (by heading or by turn rate, as every earlier
        command of theirs), into its row when it is a kept period."""
        is_heading = command.heading is not None
        self.command_is_heading[worlds] = is_heading
        if k % self.every:
            return
        row, count = k // self.every, len(self.command_speed[worlds])
        self.command_speed[worlds, row] = np.asarray(command.speed).reshape(count, self.n)
        angle = command.heading if is_heading else command.turn_rate
        self.command_angle[worlds, row] = np.asarray(angle).reshape(count, self.n)

    def contact(self, k: int, worlds: slice | np.ndarray, separation: np.ndarray, clearance: np.ndarray,
                violations: np.ndarray) -> None:
        """Period k's deepest contacts over its physics steps of `worlds` (`sim2d.chipmunk.ContactWatch`)."""
        separations, clearances, counts = self.contacts
        separations[worlds, k] = separation
        clearances[worlds, k] = clearance
        counts[worlds, k] = violations

    def coordinate(self, k: int, worlds: slice | np.ndarray, values: np.ndarray) -> None:
        """The coordination variables of `worlds` at the start of period k (theirs side by side), into
        the row of period k's state."""
        if self.coordination is not None:
            row = self.row(k)
            self.coordination[worlds, row] = np.reshape(values, self.coordination[worlds, row].shape)

    def _links_by_world(self) -> tuple[np.ndarray, np.ndarray]:
        """Every link recorded so far, world after world (each world's in the order of its records),
        and where each world's start (made once for the records there are)."""
        records = len(self.links)
        if self._by_world is None or self._by_world[0] != records:
            links = self._joined()
            counts = self.link_counts[:, :records]
            if len(counts) > 1:  # each record's links are world after world: regroup them by world
                owner = np.repeat(np.tile(np.arange(len(counts)), records), counts.T.reshape(-1))
                links = links[np.argsort(owner, kind="stable")]
            self._by_world = (records, links, np.concatenate([[0], np.cumsum(counts.sum(axis=1))]))
        return self._by_world[1:]

    def _joined(self) -> np.ndarray:
        """Every record's links in one array, each record becoming a view of its rows there, so that
        each record's own array is let go as it is copied (the recording holds its links once: a
        million robots' 24 periods of links are 0.8 GB)."""
        out = np.empty((sum(len(part) for part in self.links), 2), dtype=np.int32)
        at = 0
        for r, part in enumerate(self.links):
            out[at:at + len(part)] = part
            self.links[r] = out[at:at + len(part)]
            at += len(part)
        return out

    def trajectory(self, b: int) -> Trajectory:
        """World b's arrays of the periods it has recorded: views cut to length, of rows no later period
        writes but the last (so a trajectory taken mid-run stays as it was, but for its last row when
        that is between kept periods, and a batch of long runs holds its recording once)."""
        last = int(self.last[b])
        recorded = self.row(last) + 1
        rows, cmd = slice(0, recorded), slice(0, recorded - 1)
        heading_cmd = bool(self.command_is_heading[b])
        frames = slice(0, last * self.samples + 1) if self.samples > 1 else None
        every, starts = self._links_by_world()
        kept = last // self.every + 1
        offsets = np.concatenate([[0], np.cumsum(self.link_counts[b, :kept])])
        links = every[starts[b]:starts[b] + offsets[-1]]
        if self.pending[b] is not None:  # the last period, between kept ones
            links = np.concatenate([links, self.pending[b]])
            offsets = np.append(offsets, len(links))
        return Trajectory(
            t=self.t[b, rows],
            period=self.period[b, rows],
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
            links=links,
            link_offsets=offsets,
            target=self.target[b, rows] if self.targeted[b] else None,
            ranges=None if self.ranges is None else self.ranges[b, rows],
            **({} if self.contacts is None else dict(zip(
                ("contact_separation", "contact_clearance", "contact_violations"),
                (series[b, :last] for series in self.contacts), strict=True))),
            **({} if frames is None else {
                "frame_t": self.frame_t[frames],
                "frame_position": self.frame_position[b, frames],
                "frame_heading": self.frame_heading[b, frames],
                "frame_alive": self.frame_alive[b, frames],
            }),
        )


@njit(cache=True)
def _write_states(index: np.ndarray, row: int, t: float, k: int, position: np.ndarray, heading: np.ndarray,
                  speed: np.ndarray, turn_rate: np.ndarray, alive: np.ndarray, count: np.ndarray,
                  t_out: np.ndarray, period_out: np.ndarray, position_out: np.ndarray,
                  heading_out: np.ndarray, speed_out: np.ndarray, turn_rate_out: np.ndarray,
                  alive_out: np.ndarray, count_out: np.ndarray, last: np.ndarray) -> None:
    """`Recorder.state`'s rows of the worlds `index` (their robots side by side in the sources, the
    j-th world's rows j n .. (j + 1) n) in one compiled pass: each value as numpy's assignment
    casts it, and period k as each world's last."""
    n = alive_out.shape[2]
    for j in range(len(index)):
        b = index[j]
        t_out[b, row] = t
        period_out[b, row] = k
        last[b] = k
        for i in range(n):
            r = j * n + i
            position_out[b, row, i, 0] = position[r, 0]
            position_out[b, row, i, 1] = position[r, 1]
            heading_out[b, row, i] = heading[r]
            speed_out[b, row, i] = speed[r]
            turn_rate_out[b, row, i] = turn_rate[r]
            alive_out[b, row, i] = alive[r]
            count_out[b, row, i] = count[r]
