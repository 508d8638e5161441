"""Blanket coverage: robots spread over a region so that their sensing discs cover it.

The targets: each alive robot's target is the centroid of its cell in the
Voronoi partition of the region by all alive robots (`sim2d.measure.blanket`),
so the formation error is the largest distance of a robot from its cell's
centroid: zero exactly at a centroidal Voronoi configuration, the fixed
point of Lloyd's iteration (docs/blanket.md).
"""

from __future__ import annotations

from functools import cached_property
from typing import Any

import numpy as np
import shapely
from pydantic import Field, field_validator

from sim2d.measure.blanket import centroids, covered_fraction, largest_hole, locational_cost
from sim2d.tasks.formation import FormationTask, smoothness
from sim2d.types import Trajectory
from sim2d.world.schema import Point, Section, WorldCheckError, valid_polygon


class BlanketParams(Section):
    """The blanket task's own `[task]` keys, told to every robot."""

    region: list[Point] = Field(min_length=3, description="the region to cover, a polygon [[x, y], ...], m")
    holes: list[list[Point]] = Field(default_factory=list, description="polygons cut out of the region")

    @field_validator("region")
    @classmethod
    def _region(cls, v: list[Point]) -> list[Point]:
        return valid_polygon(v, "region")

    @field_validator("holes")
    @classmethod
    def _holes(cls, v: list[list[Point]]) -> list[list[Point]]:
        return [valid_polygon(h, f"holes[{i}]") for i, h in enumerate(v)]


class Blanket(FormationTask):
    """Cover `[task] region` (minus `holes`) with the robots' sensing discs of radius R_s."""

    Params = BlanketParams
    headline = ("covered_fraction", "formation_error", "periods_to_form", "locational_cost",
                "largest_hole")

    def check(self) -> None:
        """The holes lie inside the region and leave some of it."""
        region = shapely.Polygon(self.settings.region)
        for i, hole in enumerate(self.settings.holes):
            if not region.contains(shapely.Polygon(hole)):
                raise WorldCheckError(f"task.holes[{i}]", "a hole must lie inside the region")
        if not self.region.is_valid or self.region.area <= 0:
            raise WorldCheckError("task.holes", "the holes must not overlap or cover the region")

    @cached_property
    def region(self) -> shapely.Polygon:
        """The region to cover, holes cut out (built once: the targets read it every period)."""
        return shapely.Polygon(self.settings.region, self.settings.holes)

    def targets(self, position: np.ndarray) -> np.ndarray:
        """Each robot's Voronoi cell centroid within the region (NaN for a robot whose cell is empty)."""
        return centroids(position, self.region)

    def shape_metrics(self, traj: Trajectory, position: np.ndarray, alive: np.ndarray) -> dict[str, Any]:
        """Covered fraction, locational cost H and largest hole of the final positions (R_s discs)."""
        region, radius = self.region, self.world.sensing_range
        return smoothness(traj, None) | {
            "covered_fraction": covered_fraction(position, region, radius),
            "locational_cost": locational_cost(position, region),
            "largest_hole": largest_hole(position, region, radius),
        }
