"""When each robot of a world's team is present: [[event]] failures and arrivals, per control period.

The team is the `robots.count` robots deployed at t = 0 followed by every
robot an event's `join` adds, numbered on in the order the events are
listed. A robot takes part (is "alive") from the first period k with
kT >= the time it joins until the first period with kT >= the time it fails.
"""

from __future__ import annotations

import math

import numpy as np

from sim2d.world.schema import World

NEVER = np.iinfo(np.int64).max


def event_period(world: World, at: float) -> int:
    """The first period k with kT >= `at`."""
    return math.ceil(at / world.run.control_period - 1e-9)


def arrival_periods(world: World) -> np.ndarray:
    """Per robot of the team, the period it joins (0 for the robots deployed at the start)."""
    out = [np.zeros(world.robot_count, dtype=np.int64)]
    out += [np.full(len(e.join), event_period(world, e.at)) for e in world.event]
    return np.concatenate(out)


def arrival_period(world: World, robot: int) -> int:
    """The period robot `robot` of the team joins (`arrival_periods` of one robot)."""
    joiner = robot - world.robot_count
    if joiner < 0:
        return 0
    for event in world.event:
        if joiner < len(event.join):
            return event_period(world, event.at)
        joiner -= len(event.join)
    raise IndexError(f"robot {robot} is not in the team of {world.team_size}")


def failure_periods(world: World) -> np.ndarray:
    """Per robot of the team, the period it fails (NEVER if it does not)."""
    out = np.full(world.team_size, NEVER)
    for event in world.event:
        out[event.fail] = np.minimum(out[event.fail], event_period(world, event.at))
    return out


def join_poses(world: World) -> np.ndarray:
    """(joiners, 3) poses [x, y, theta] of the robots events add, in team order."""
    poses = [pose for e in world.event for pose in e.join]
    return np.array(poses, dtype=float).reshape(-1, 3)


def moves(world: World) -> dict[int, list[tuple[str, int, tuple[float, float, float]]]]:
    """The robots events move, by period: (key of the move, robot, pose [x, y, theta]) in event order."""
    out: dict[int, list[tuple[str, int, tuple[float, float, float]]]] = {}
    for e, event in enumerate(world.event):
        for j, move in enumerate(event.move):
            out.setdefault(event_period(world, event.at), []).append((f"event[{e}].move[{j}]", move.robot,
                                                                      move.to))
    return out


def present(world: World, periods: np.ndarray) -> np.ndarray:
    """(len(periods), team) mask: the robot has joined by that period (failed robots stay present)."""
    return arrival_periods(world)[None, :] <= np.asarray(periods)[:, None]
