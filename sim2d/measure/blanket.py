"""Blanket coverage measures of a team in a region: Voronoi cells, covered fraction, cost, holes.

- `voronoi_cells`: the Voronoi partition of the region by the robots
  (GEOS's Voronoi diagram, clipped to the region), one cell per robot.
- `covered_fraction`: area of the region inside the union of the robots'
  sensing discs, over the region's area.
- `locational_cost`: H = sum_i int_{V_i} |q - p_i|^2 dq over the Voronoi
  cells (uniform density), the cost Lloyd's iteration decreases (Cortes et al.
  2004), in m^4.
- `largest_hole`: the area of the largest connected part of the region no
  disc covers, m^2.
"""

from __future__ import annotations

import numpy as np
import shapely

DISC_SEGMENTS = 64  # per quarter circle, for the sensing discs


def voronoi_cells(points: np.ndarray, region: shapely.Geometry) -> list[shapely.Geometry]:
    """The Voronoi cell of each of the distinct `points` within `region`, in their order."""
    if len(points) == 1:
        return [region]
    cells = shapely.voronoi_polygons(shapely.multipoints(points), extend_to=region, ordered=True)
    return [cell.intersection(region) for cell in shapely.get_parts(cells)]


def _distinct(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The distinct points (robots on one spot share a cell) and each point's row among them."""
    unique, inverse = np.unique(points, axis=0, return_inverse=True)
    return unique, inverse.ravel()


def centroids(points: np.ndarray, region: shapely.Geometry) -> np.ndarray:
    """The centroid of each point's Voronoi cell (NaN for a point whose cell is empty)."""
    unique, row = _distinct(points)
    out = np.full(unique.shape, np.nan)
    for i, cell in enumerate(voronoi_cells(unique, region)):
        if cell.area > 0:
            out[i] = shapely.get_coordinates(cell.centroid)[0]
    return out[row]


def _ring_moment(ring: np.ndarray, about: np.ndarray) -> float:
    """Signed int |q - about|^2 dq over the polygon a closed ring bounds (+ counter-clockwise)."""
    x, y = (ring - about).T
    x0, y0, x1, y1 = x[:-1], y[:-1], x[1:], y[1:]
    cross = x0 * y1 - x1 * y0
    return float((cross * (x0 * x0 + x0 * x1 + x1 * x1 + y0 * y0 + y0 * y1 + y1 * y1)).sum() / 12.0)


def second_moment(area: shapely.Geometry, about: np.ndarray) -> float:
    """int |q - about|^2 dq over a polygon or multipolygon (holes subtracted)."""
    total = 0.0
    for part in shapely.get_parts(area):
        if not isinstance(part, shapely.Polygon) or part.is_empty:
            continue
        part = shapely.geometry.polygon.orient(part, 1.0)  # exterior counter-clockwise, holes clockwise
        total += _ring_moment(np.asarray(part.exterior.coords), about)
        total += sum(_ring_moment(np.asarray(h.coords), about) for h in part.interiors)
    return total


def locational_cost(points: np.ndarray, region: shapely.Geometry) -> float:
    """H of the robots' Voronoi partition of the region (uniform density), m^4; robots on one spot
    share a cell."""
    unique = _distinct(points)[0]
    return sum(second_moment(cell, p) for p, cell in zip(unique, voronoi_cells(unique, region), strict=True))


def _uncovered(points: np.ndarray, region: shapely.Geometry, radius: float) -> shapely.Geometry:
    discs = shapely.buffer(shapely.points(points), radius, quad_segs=DISC_SEGMENTS)
    return region.difference(shapely.union_all(discs))


def covered_fraction(points: np.ndarray, region: shapely.Geometry, radius: float) -> float:
    """Share of the region's area within `radius` of some point."""
    return 1.0 - _uncovered(points, region, radius).area / region.area


def largest_hole(points: np.ndarray, region: shapely.Geometry, radius: float) -> float:
    """Area of the largest connected part of the region farther than `radius` from every point."""
    return max((part.area for part in shapely.get_parts(_uncovered(points, region, radius))), default=0.0)
