"""What the neighbours receive of a robot's messages: [network] delay and bits.

Every robot broadcasts its measured position and heading and, with a
controller that has coordination variables, its coordination variable, each
period. With `delay = d` the neighbours receive the message sent d periods
ago (or the one sent when the robot joined, if that is later: no robot hears
of another before it exists). With `bits = b` every number is rounded to a
grid of 2^b levels: an angle (a heading, a coordination variable) to steps
of 2 pi / 2^b, a position coordinate to steps of 2 R_c / 2^b. b bits suffice
for a position because a receiver lies within R_c of the sender, so the
coordinate modulo 2 R_c identifies the grid point (docs/algorithms.md,
"Limited communication"). The robot's own values reach its own controller
exact and current.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from sim2d.types import TWO_PI, Messages


class Channel:
    """The messages of a team, or of a batch's teams side by side (`arrives`: each robot's joining
    period), kept for `delay` periods and rounded to `bits`."""

    def __init__(self, delay: int, bits: int, comm_range: float, arrives: np.ndarray) -> None:
        self.delay = delay
        self.arrives = arrives
        self.steps = None if bits == 0 else (2.0 * comm_range / 2**bits, TWO_PI / 2**bits)
        self.sent: deque[tuple[np.ndarray, np.ndarray, np.ndarray | None]] = deque(maxlen=delay + 1)

    @property
    def exact(self) -> bool:
        """True when every message arrives current and unrounded (the default)."""
        return self.delay == 0 and self.steps is None

    def deliver(self, k: int, position: np.ndarray, heading: np.ndarray, coordination: np.ndarray | None,
                rows: slice | np.ndarray = slice(None)) -> Messages:
        """Send period k's messages of the robots `rows` (every robot, or the rows of a batch's
        worlds still running: the others' are sent as NaN); return what their neighbours receive
        in period k. Each robot's message depends on its own row alone."""
        if self.steps is not None:
            length, angle = self.steps
            position = np.round(position / length) * length
            heading = np.round(heading / angle) * angle
            if coordination is not None:
                coordination = np.round(coordination / angle) * angle
        if self.delay == 0:
            return Messages(position, coordination, heading)
        self.sent.append((self._every(position, rows), self._every(heading, rows),
                          None if coordination is None else self._every(coordination, rows)))
        rows = np.arange(len(self.arrives))[rows]
        age = np.clip(k - self.arrives[rows], 0, len(self.sent) - 1)  # periods since each message was sent
        at = len(self.sent) - 1 - age
        position, heading = (np.stack([m[field] for m in self.sent])[at, rows] for field in (0, 1))
        if coordination is not None:
            coordination = np.stack([m[2] for m in self.sent])[at, rows]
        return Messages(position, coordination, heading)

    def _every(self, values: np.ndarray, rows: slice | np.ndarray) -> np.ndarray:
        """`values` of the robots `rows` as a copy for every robot the channel carries (NaN for the
        others)."""
        out = np.full((len(self.arrives), *values.shape[1:]), np.nan)
        out[rows] = values
        return out
