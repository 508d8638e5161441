"""Bounding boxes of a shape's parts and the distance to them, a lower bound on the distance to the
shape: the obstacle detector (`sim2d.sim.sensing`) and the clearance metric
(`sim2d.measure.contacts`) ask shapely only about the robots these do not settle."""

from __future__ import annotations

import numpy as np
import shapely

BOX_MARGIN = 1e-6
"""m: how far beyond a bound a robot must be for the box distance to settle it (shapely's rounding of
a distance is far below it)."""


def part_boxes(geom: shapely.Geometry) -> np.ndarray:
    """(parts, 2, 2) bounding boxes [low, high] of a shape's parts (each line of a wall's segments, a
    polygon whole)."""
    return shapely.bounds(shapely.get_parts(geom)).reshape(-1, 2, 2)


BOX_PAIRS = 1 << 20  # (region, box) pairs measured at once, at most


def box_distance(low: np.ndarray, high: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """(n,) distance of each axis-aligned region [low, high] ((n, 2) each; a point: low = high) to the
    nearest of the boxes (m, 2, 2) [low, high]: at most its distance to any shape inside them (0
    within or across a box); the regions BOX_PAIRS / m at a time."""
    step = max(1, BOX_PAIRS // max(1, len(boxes)))
    if len(low) > step:
        return np.concatenate([box_distance(low[first:first + step], high[first:first + step], boxes)
                               for first in range(0, len(low), step)])
    off = np.maximum(np.maximum(boxes[:, 0] - high[:, None], low[:, None] - boxes[:, 1]), 0.0)
    return np.hypot(off[..., 0], off[..., 1]).min(axis=1)
