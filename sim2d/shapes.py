"""Formation shapes: each robot's slot in a line, a wedge or a square, and the shape that fits a team.

A leaf module (numpy only), shared by the formation-building law and the
formation task. Slots are in the formation's frame: x along its heading,
y to its left, centred on the formation's centroid. Robot i takes slot i.
"""

from __future__ import annotations

import numpy as np

SHAPES = ("line", "wedge", "square")


def slots(shape: str, n: int, spacing: float) -> np.ndarray:
    """(n, 2) slots of `shape` with neighbouring robots `spacing` apart, centred.

    - line: abreast, across the heading;
    - wedge: robot 0 at the apex, the others alternately on the left and
      right arms, each arm 45 degrees back from the heading;
    - square: rows of ceil(sqrt(n)) abreast, one behind the other.
    """
    i = np.arange(n)
    if shape == "line":
        out = np.column_stack([np.zeros(n), i * spacing])
    elif shape == "wedge":
        rank, side = (i + 1) // 2, np.where(i % 2 == 1, 1.0, -1.0)
        out = spacing * rank[:, None] * np.column_stack([-np.full(n, np.sqrt(0.5)), side * np.sqrt(0.5)])
    elif shape == "square":
        width = int(np.ceil(np.sqrt(n)))
        out = spacing * np.column_stack([-(i // width), i % width]).astype(float)
    else:
        raise ValueError(f"shape must be one of {', '.join(SHAPES)}, got {shape!r}")
    return out - out.mean(axis=0)


def turned(slots: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """The slots turned by `angle` (one per slot, or one for all)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.column_stack([c * slots[:, 0] - s * slots[:, 1], s * slots[:, 0] + c * slots[:, 1]])


def fit(points: np.ndarray, slots: np.ndarray) -> tuple[np.ndarray, float]:
    """(centre, angle) of the turned and moved slots nearest the points, slot i to point i."""
    centre = points.mean(axis=0)
    rel = points - centre
    angle = np.arctan2((slots[:, 0] * rel[:, 1] - slots[:, 1] * rel[:, 0]).sum(), (slots * rel).sum())
    return centre, float(angle)
