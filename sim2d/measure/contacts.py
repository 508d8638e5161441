"""Closest approaches of a run: of robots to each other and to obstacles and walls, between the
per-period samples, not only at them.

Robots in the physics overlap what they touch by a little (pymunk resolves a
contact after it has happened), and a per-period sample of the positions
misses most of it: their contacts are watched at every physics step
(`sim2d.chipmunk.ContactWatch`, the trajectory's `contact_*` series).
Robots outside the physics move in a straight line within a period, so
their closest approaches are exact (`sim2d.measure.separation`; a disc
sweeping a segment comes nearest an obstacle where the segment does). The
metrics:

- `min_separation`: the least surface distance of two robots (m; < 0: overlap);
- `min_clearance`: the least surface distance of a robot to an obstacle or a
  solid wall (m; < 0: overlap; None in a world without either); a robot
  outside the physics whose centre enters an obstacle reads -radius or less;
- `obstacle_violations`: robot-physics-steps overlapping an obstacle or a
  wall by more than VIOLATION_DEPTH (a robot pressed into two at once counts
  twice; robots outside the physics: counted at the physics steps of
  `run.physics_dt` along their straight paths).

Robots in the physics are measured at their contacts and at their recorded
positions (their paths between samples are not straight, so nothing is
interpolated). A run recording every m-th period (`[run] record_every`)
has neither every period's positions nor their straight paths: its
separation and clearance are not measured (None), nor the violations of
robots outside the physics (`sim2d.measure.decimated`).
"""

from __future__ import annotations

import numpy as np
import shapely

from sim2d.measure.boxes import BOX_MARGIN, box_distance, part_boxes
from sim2d.measure.separation import sampled_separation, swept_separation
from sim2d.types import VIOLATION_DEPTH, Trajectory


class Clearance:
    """Surface distances of robot discs to a world's obstacles and solid walls, given as (prepared
    geometry, half-thickness) pairs (`sim2d.world.geometry.Walls.shapes`)."""

    def __init__(self, shapes: list[tuple[shapely.Geometry, float]], radius: float | np.ndarray) -> None:
        self.shapes = shapes
        self.radius = radius  # the team's, or each robot's
        self.boxes = [part_boxes(geom) for geom, _ in shapes]

    def of(self, geometry: np.ndarray, robots: np.ndarray | int = 0) -> np.ndarray:
        """Least surface distance of the disc of each of `robots` swept along its geometry (points or
        segments)."""
        gaps = [shapely.distance(geom, geometry) - thickness for geom, thickness in self.shapes]
        radius = self.radius[robots] if np.ndim(self.radius) else self.radius
        return np.min(gaps, axis=0) - radius

    def _lower_bounds(self, low: np.ndarray, high: np.ndarray, robots: np.ndarray) -> np.ndarray:
        """A lower bound of the clearance of each of `robots` anywhere in its region [low, high]: the
        region's distance to the shapes' part boxes, less the shapes' half-thickness and its radius."""
        radius = self.radius[robots] if np.ndim(self.radius) else self.radius
        return np.min([box_distance(low, high, boxes) - thickness for boxes, (_, thickness)
                       in zip(self.boxes, self.shapes, strict=True)], axis=0) - radius

    def swept(self, position: np.ndarray, alive: np.ndarray, substeps: int) -> tuple[float, int]:
        """(min_clearance, obstacle_violations) of alive robots moving straight between recorded
        positions, violations counted at `substeps` points per period.

        Only the paths whose bounding boxes do not already put them beyond both the path nearest by
        its box and the violation depth are measured by shapely (the boxes' distances are at most
        the shapes', so the least clearance and every violating path are among them), and the
        points inside the violating paths all in one call.
        """
        start, end = position[:-1], position[1:]
        active = alive[:-1] if len(position) > 1 else alive
        if len(position) == 1:
            start = end = position
        k, i = np.nonzero(active)
        if not len(k):
            return np.inf, 0
        a, b = start[k, i], end[k, i]
        low = self._lower_bounds(np.minimum(a, b), np.maximum(a, b), i)
        first = np.argmin(low)  # a NaN position's first: then every path is measured
        found = self._paths(a[[first]], b[[first]], i[[first]])[0]
        near = np.flatnonzero(~(low > max(found + BOX_MARGIN, -VIOLATION_DEPTH + BOX_MARGIN)))
        a, b, i = a[near], b[near], i[near]
        nearest = self._paths(a, b, i)
        deep = np.flatnonzero(nearest < -VIOLATION_DEPTH)  # count the physics steps inside
        t = (np.arange(1, substeps + 1)[:, None] / substeps)[None]
        inside = a[deep, None] + t * (b[deep] - a[deep])[:, None]
        hits = self.of(shapely.points(inside.reshape(-1, 2)), np.repeat(i[deep], substeps))
        return float(nearest.min()), int((hits < -VIOLATION_DEPTH).sum())

    def _paths(self, a: np.ndarray, b: np.ndarray, robots: np.ndarray) -> np.ndarray:
        """`of` the straight paths a -> b of `robots` (a path shorter than 1e-9 m is its point: GEOS
        divides by the length)."""
        moved = np.hypot(*(b - a).T) > 1e-9
        paths = np.where(moved, shapely.linestrings(np.stack([a, b], axis=1)), shapely.points(a))
        return self.of(paths, robots)

    def sampled(self, position: np.ndarray, alive: np.ndarray) -> float:
        """Least clearance of the alive robots at the recorded positions (shapely's distances of the
        samples whose distance to the shapes' bounding boxes does not put them beyond the one
        nearest by its boxes: the least of all, as the box distances are at most the shapes')."""
        k, i = np.nonzero(alive)
        if not len(k):
            return np.inf
        at = position[k, i]
        low = self._lower_bounds(at, at, i)
        first = np.argmin(low)  # a NaN position's first: then every sample is measured
        found = self.of(shapely.points(at[[first]]), i[[first]])[0]
        near = np.flatnonzero(~(low > found + BOX_MARGIN))
        return float(self.of(shapely.points(at[near]), i[near]).min())


def _metric(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


def contact_metrics(traj: Trajectory, clear: Clearance, physical: bool, substeps: int,
                    every_period: bool = True) -> dict[str, float | int | None]:
    """min_separation, min_clearance and obstacle_violations of a run (see the module's text), with the
    world's obstacles and walls and the robots' radii in `clear`; of a recording of every m-th period
    (not `every_period`), only the violations its contact series count."""
    if not every_period:
        violations = (int(traj.contact_violations.sum())
                      if physical and traj.contact_violations is not None else None)
        return {"min_separation": None, "min_clearance": None, "obstacle_violations": violations}
    radius = clear.radius
    if not physical:
        nearest, violations = (clear.swept(traj.position, traj.alive, substeps) if clear.shapes
                               else (np.inf, 0))
        return {"min_separation": swept_separation(traj.position, radius),
                "min_clearance": _metric(nearest), "obstacle_violations": violations}
    separation = sampled_separation(traj.position, radius)
    nearest = clear.sampled(traj.position, traj.alive) if clear.shapes else np.inf
    violations = 0
    if traj.contact_separation is not None and len(traj.contact_separation):
        touched = float(traj.contact_separation.min())
        separation = touched if separation is None else min(separation, touched)
        nearest = min(nearest, float(traj.contact_clearance.min()))
        violations = int(traj.contact_violations.sum())
    return {"min_separation": _metric(separation) if separation is not None else None,
            "min_clearance": _metric(nearest), "obstacle_violations": violations}
