"""Data that crosses the rooms of sim2d: robot specs, perceptions, commands (and `wrap`).

This module is a leaf: it imports numpy and scipy's sparse array type only, so
that `controllers/` and `robots/` can depend on it without depending on the
engine.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Generic, TypeVar

import numpy as np
from scipy.sparse import csr_array

T = TypeVar("T")
TWO_PI = 2.0 * np.pi


def wrap(angle: np.ndarray) -> np.ndarray:
    """Angle wrapped to [-pi, pi] (round-to-nearest turn; faster than a modulo)."""
    return angle - TWO_PI * np.rint(angle / TWO_PI)


@dataclass(frozen=True)
class RobotSpec:
    """Physical description shared by every robot of a team.

    Speeds are in m/s, turn rates in rad/s, accelerations in m/s^2 and rad/s^2.
    `v_max` and `w_max` are optional caps on top of the wheel-speed limit; `None`
    means only the wheels limit. `heading_steps = M > 0` makes the heading a
    stepper with levels {0, Q, ..., (M-1)Q}, Q = 2 pi / M.
    `slow_while_turning` makes a physical drive scale the commanded forward
    speed by max(0, cos e) on its heading error e (an option; off, the drive
    goes at the commanded speed while it turns, as the laws assume).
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
    slow_while_turning: bool = False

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


@dataclass(frozen=True)
class TaskInfo:
    """Task knowledge every robot is told (the same for all; no breach of locality)."""

    kind: str = "consensus"
    speed: float = 0.0  # constant speed for laws that steer heading only (m/s)
    heading_steps: int = 0  # M of the robots' heading stepper (0: continuous)
    landmarks: tuple[tuple[float, float], ...] = ()
    boundary_side: str | None = None  # "left" | "right": the side of B the team is on
    corridor_axis: tuple[tuple[float, float], tuple[float, float]] | None = None
    corridor_width: float | None = None


@dataclass(frozen=True)
class Perception:
    """Everything a controller may use in one control period.

    Row i of every array is robot i's own measurement; `neighbours` is the 0/1
    communication graph of this period (the dead have no edges). Robot i's
    command may depend only on its own row and on the rows of robots that can
    reach it by a message.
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

    @property
    def n(self) -> int:
        """Number of robots, alive and dead."""
        return len(self.heading)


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
