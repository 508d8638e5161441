"""Blanket coverage: robots spread over a region so that their sensing discs cover it.

The targets (`[task] target`): with "centroid" (the default) each alive
robot's target is the centroid of its cell in the Voronoi partition of the
region by all alive robots (`sim2d.measure.blanket`), so the formation error
is the largest distance of a robot from its cell's centroid: zero exactly
at a centroidal Voronoi configuration, the fixed point of Lloyd's iteration.
With "lattice" it is the robot's nearest vertex of the triangular lattice
of edge sqrt(3) R_s that fits the team, so the formation error is the
lattice error (docs/blanket.md). With "power" it is the centroid of its
cell in the power diagram of weights R_s^2 of all alive robots
(`sim2d.cells`): a mixed team's, whose robots sense to different ranges.
"""

from __future__ import annotations

from functools import cached_property
from typing import Any, Literal

import numpy as np
import shapely
from pydantic import Field, field_validator

from sim2d.cells import power_cells
from sim2d.density import Density
from sim2d.measure.blanket import (
    cell_centroid,
    centroids,
    coverage_series,
    largest_hole,
    lattice_error,
    lattice_targets,
    locational_cost,
    six_connected,
)
from sim2d.measure.series import period_of, settles_below
from sim2d.params import MAX_GAIN, Finite, Length, Parameters, Point
from sim2d.tasks.registry import TASKS
from sim2d.tasks.targets import TargetTask, smoothness
from sim2d.types import BlanketInfo, Trajectory
from sim2d.world.geometry import WALL_RADIUS, world_walls
from sim2d.world.schema import WorldCheckError, valid_polygon


class Bump(Parameters):
    """One Gaussian bump of the density: weight w exp(-|q - at|^2 / (2 sigma^2)) on top of 1."""

    at: Point = Field(description="the bump's centre [x, y], m")
    sigma: Length = Field(description="its width, m")
    weight: Finite = Field(gt=0, le=MAX_GAIN, description="its height over the uniform density 1")


class BlanketParams(Parameters):
    """The blanket task's own `[task]` keys, told to every robot."""

    region: list[Point] = Field(min_length=3, description="the region to cover, a polygon [[x, y], ...], m")
    holes: list[list[Point]] = Field(default_factory=list, description="polygons cut out of the region")
    density: list[Bump] = Field(default_factory=list, description="bumps on the uniform density (the "
                                "Voronoi cells' centroids and H weigh the region by it)")
    target: Literal["centroid", "lattice", "power"] = Field(
        "centroid", description="each robot's target: its Voronoi cell's centroid, its nearest vertex "
                                "of the triangular lattice (edge sqrt(3) R_s) that fits the team, or its "
                                "power cell's centroid (weights R_s^2, a mixed team's)")
    coverage_tolerance: Finite = Field(1e-3, gt=0, lt=1, description="the region counts as covered when "
                                      "at most this share of it is outside every sensing disc")

    @field_validator("region")
    @classmethod
    def _region(cls, v: list[Point]) -> list[Point]:
        return valid_polygon(v, "region")

    @field_validator("holes")
    @classmethod
    def _holes(cls, v: list[list[Point]]) -> list[list[Point]]:
        return [valid_polygon(h, f"holes[{i}]") for i, h in enumerate(v)]


@TASKS.register("blanket")
class Blanket(TargetTask):
    """Cover `[task] region` (minus `holes`) with the robots' sensing discs of radius R_s."""

    Params = BlanketParams
    headline = ("covered_fraction", "periods_to_cover", "formation_error", "periods_to_form",
                "locational_cost", "largest_hole", "lattice_error", "six_connected")

    def check(self) -> None:
        """The holes lie inside the region and leave some of it."""
        region = shapely.Polygon(self.settings.region)
        for i, hole in enumerate(self.settings.holes):
            if not region.contains(shapely.Polygon(hole)):
                raise WorldCheckError(f"task.holes[{i}]", "a hole must lie inside the region")
        if not self.covered.is_valid or self.covered.area <= 0:
            raise WorldCheckError("task.holes", "the holes must not overlap or cover the region")

    def warnings(self, physical: bool) -> list[str]:
        """Robots in the physics cannot cross obstacles and walls: a part of the region they close off
        from every start is one they cannot cover."""
        if not physical:
            return []
        world, radius = self.world, min(t.radius for t in self.world.teams)  # the smallest robot's reach
        walls = world_walls(world)
        blocked = shapely.union_all(
            [shapely.Polygon(p).buffer(radius) for p in walls.polygons]
            + [shapely.LineString(s).buffer(radius + WALL_RADIUS) for s in walls.segments])
        if blocked.is_empty:
            return []
        starts = shapely.union_all([shapely.MultiPoint([p[:2] for p in t.deploy.poses]) if t.deploy.poses
                                    else shapely.Polygon(t.deploy.region) for t in world.teams])
        extent = shapely.union_all([self.covered, starts, blocked]).envelope.buffer(1.0 + 2 * radius)
        reach = [part for part in shapely.get_parts(extent.difference(blocked)) if part.intersects(starts)]
        cut_off = self.covered.difference(blocked).difference(shapely.union_all(reach))
        parts = [p for p in shapely.get_parts(cut_off) if p.area > np.pi * radius**2]
        if not parts:
            return []
        x, y = parts[0].representative_point().coords[0]
        area = sum(p.area for p in parts)
        return [f"task.region: {area:.3g} m^2 of it (around ({x:.3g}, {y:.3g})) is closed off from the "
                "robots' start by obstacles and walls: robots in the physics cannot reach it"]

    def told(self) -> dict[str, BlanketInfo]:
        """The region and its holes, the density and the target kind, told to every robot."""
        settings = self.settings
        return {"blanket": BlanketInfo(tuple(settings.region), tuple(tuple(h) for h in settings.holes),
                                       tuple(b.model_dump() for b in settings.density), settings.target)}

    @cached_property
    def density(self) -> Density:
        """The density phi the cells are weighed by (uniform without `[task] density`)."""
        return Density.of(b.model_dump() for b in self.settings.density)

    @cached_property
    def ranges(self) -> np.ndarray:
        """Each robot's R_s (its team's), which its power cell is weighed by."""
        return self.world.sensing_ranges

    @cached_property
    def covered(self) -> shapely.Polygon:
        """The region to cover, holes cut out (built once: the targets read it every period)."""
        return shapely.Polygon(self.settings.region, self.settings.holes)

    def region(self) -> shapely.Polygon:
        """The region to cover, holes cut out."""
        return self.covered

    def team_targets(self, position: np.ndarray, alive: np.ndarray) -> list[np.ndarray]:
        """`targets` of the alive robots of B teams ((B, n, 2) positions, (B, n) alive), NaN for the
        others: the power targets need to know which robots are alive (their ranges)."""
        out = []
        for p, here in zip(position, alive, strict=True):
            target = np.full(p.shape, np.nan)
            if self.settings.target == "power":
                target[here] = self._power_centroids(p[here], self.ranges[here])
            else:
                target[here] = self.targets(p[here])
            out.append(target)
        return out

    def _power_centroids(self, position: np.ndarray, ranges: np.ndarray) -> np.ndarray:
        """Each robot's power-cell centroid (weights its R_s^2) within the region, NaN for an empty cell."""
        out = np.full(position.shape, np.nan)
        for i, cell in enumerate(power_cells(position, ranges**2, self.covered)):
            if not cell.is_empty and cell.area > 0:
                out[i] = cell_centroid(cell, self.density)
        return out

    def targets(self, position: np.ndarray) -> np.ndarray:
        """Each robot's Voronoi cell centroid within the region (NaN for a robot whose cell is empty),
        its nearest vertex of the lattice that fits the team, or (the whole team's `position`) its
        power cell's centroid."""
        if self.settings.target == "power":
            if len(position) != self.world.team_size:
                raise ValueError("the power targets of some robots only: ask team_targets with the alive")
            return self._power_centroids(position, self.ranges)
        if self.settings.target == "lattice":
            return lattice_targets(position, np.sqrt(3.0) * self.world.sensing_range)
        return centroids(position, self.covered, self.density)

    def shape_metrics(self, traj: Trajectory, position: np.ndarray, alive: np.ndarray) -> dict[str, Any]:
        """Coverage (final, and the periods until it stays full), H, the largest hole, the lattice error
        and six-connectivity of the final positions (R_s discs)."""
        region, radius, world = self.covered, self.world.sensing_range, self.world
        discs = world.sensing_ranges if world.team else radius  # a mixed team's robots: each its own R_s
        coverage = coverage_series(traj.position, traj.alive, region, discs)
        return smoothness(traj, None) | {
            "covered_fraction": float(coverage[-1]),
            "periods_to_cover": period_of(traj.period, settles_below(1.0 - coverage,
                                                                     self.settings.coverage_tolerance)),
            "locational_cost": locational_cost(position, region, self.density),
            "largest_hole": largest_hole(position, region, discs[alive] if world.team else radius),
            "lattice_error": float(lattice_error(position, np.sqrt(3.0) * radius).max()),
            "six_connected": six_connected(position, region, radius, world.comm_range),
        }
