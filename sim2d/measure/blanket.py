"""Blanket coverage measures of a team in a region: Voronoi cells, covered fraction, cost, holes.

- `voronoi_cells`: the Voronoi partition of the region by the robots
  (GEOS's Voronoi diagram, clipped to the region), one cell per robot.
- `covered_fraction`: area of the region inside the union of the robots'
  sensing discs, over the region's area.
- `locational_cost`: H = sum_i int_{V_i} |q - p_i|^2 phi(q) dq over the
  Voronoi cells (phi: the uniform density, or `sim2d.density`'s), the cost
  Lloyd's iteration decreases (Cortes et al. 2004), in m^4.
- `limited_cost`: H_{r/2} of Cortes, Martinez & Bullo 2005, the cost the
  r-limited Lloyd law decreases: inside each robot's disc of radius r / 2 the
  cell's second moment about the robot, outside it (r / 2)^2 per unit mass.
- `largest_hole`: the area of the largest connected part of the region no
  disc covers, m^2.
- `fit_lattice`, `lattice_error`, `six_connected`: how near the robots are to
  the triangular lattice of edge sqrt(3) R_s that fits them, and how many of
  its interior robots link to all six lattice neighbours.
"""

from __future__ import annotations

import numpy as np
import shapely
from scipy.sparse import coo_array
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from sim2d import lattice
from sim2d.density import Density, mass_centroid, moment

DISC_SEGMENTS = 64  # per quarter circle, for the sensing discs
SAME_SPOT = 1e-6  # m: robots nearer than this are on one spot (GEOS's Voronoi diagram needs them merged)


def voronoi_cells(points: np.ndarray, region: shapely.Geometry) -> list[shapely.Geometry]:
    """The Voronoi cell of each of the distinct `points` within `region`, in their order."""
    if len(points) == 1:
        return [region]
    # GEOS builds broken cells (zero-length edges, overlaps) for points nearly on one circle, as a
    # team on a lattice is; on the points rounded to 1e-9 m it does not (measured: 0 of 3,606
    # frames of gathered lattice teams fail, against 2,591 unrounded)
    cells = shapely.voronoi_polygons(shapely.multipoints(np.round(points, 9)), extend_to=region, ordered=True)
    return [cell.intersection(region) for cell in shapely.get_parts(cells)]


def distinct_points(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The distinct points (robots within `SAME_SPOT` of each other share a cell; the first of them
    stands for all) and each point's row among them."""
    pairs = cKDTree(points).query_pairs(SAME_SPOT, output_type="ndarray")
    n = len(points)
    links = coo_array((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    _, row = connected_components(links, directed=False)  # labelled in the order of first members
    first = np.unique(row, return_index=True)[1]
    return points[first], row


def centroids(points: np.ndarray, region: shapely.Geometry, density: Density | None = None) -> np.ndarray:
    """The centroid of each point's Voronoi cell, under `density` if given (NaN for an empty cell)."""
    unique, row = distinct_points(points)
    out = np.full(unique.shape, np.nan)
    for i, cell in enumerate(voronoi_cells(unique, region)):
        if cell.area > 0:
            out[i] = cell_centroid(cell, density)
    return out[row]


def cell_centroid(cell: shapely.Geometry, density: Density | None) -> np.ndarray:
    """A cell's centroid: its area's (exact), or its mass's under a density with bumps."""
    if density is None or density.uniform:
        return shapely.get_coordinates(cell.centroid)[0]
    return mass_centroid(cell, density)[1]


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


def locational_cost(points: np.ndarray, region: shapely.Geometry, density: Density | None = None) -> float:
    """H of the robots' Voronoi partition of the region (under `density` if given), m^4; robots on
    one spot share a cell."""
    unique = distinct_points(points)[0]
    cells = voronoi_cells(unique, region)
    if density is None or density.uniform:
        return sum(second_moment(cell, p) for p, cell in zip(unique, cells, strict=True))
    return sum(moment(cell, p, density) for p, cell in zip(unique, cells, strict=True))


def limited_cost(points: np.ndarray, region: shapely.Geometry, reach: float,
                 density: Density | None = None) -> float:
    """H_{r/2} of the robots' Voronoi partition of the region, r = `reach` (the discs drawn as the
    Lloyd law draws them), m^4; robots on one spot share a cell."""
    unique = distinct_points(points)[0]
    total = 0.0
    for p, cell in zip(unique, voronoi_cells(unique, region), strict=True):
        disc = shapely.Point(p).buffer(reach / 2, quad_segs=DISC_SEGMENTS)
        near, far = cell.intersection(disc), cell.difference(disc)
        if density is None or density.uniform:
            total += second_moment(near, p) + (reach / 2) ** 2 * far.area
        else:
            total += moment(near, p, density) + (reach / 2) ** 2 * mass_centroid(far, density)[0]
    return total


def _uncovered(points: np.ndarray, region: shapely.Geometry, radius: float | np.ndarray) -> shapely.Geometry:
    discs = shapely.buffer(shapely.points(points), radius, quad_segs=DISC_SEGMENTS)
    return region.difference(shapely.union_all(discs))


def covered_fraction(points: np.ndarray, region: shapely.Geometry, radius: float | np.ndarray) -> float:
    """Share of the region's area within `radius` of some point (each point's own, an array)."""
    return 1.0 - _uncovered(points, region, radius).area / region.area


def coverage_series(position: np.ndarray, alive: np.ndarray, region: shapely.Geometry,
                    radius: float | np.ndarray) -> np.ndarray:
    """Per recorded period (rows of `position` (K + 1, n, 2) and `alive`), the covered fraction of
    the region by the alive robots' discs (`radius` the team's, or each robot's (n,)); a period in
    which no robot moved repeats the one before."""
    out = np.zeros(len(position))
    for k, (p, here) in enumerate(zip(position, alive, strict=True)):
        if k and np.array_equal(p, position[k - 1]) and np.array_equal(here, alive[k - 1]):
            out[k] = out[k - 1]
        elif here.any():
            out[k] = covered_fraction(p[here], region, radius[here] if np.ndim(radius) else radius)
    return out


def largest_hole(points: np.ndarray, region: shapely.Geometry, radius: float | np.ndarray) -> float:
    """Area of the largest connected part of the region farther than `radius` (each point's own, an
    array) from every point."""
    return max((part.area for part in shapely.get_parts(_uncovered(points, region, radius))), default=0.0)


def fit_lattice(points: np.ndarray, spacing: float) -> tuple[np.ndarray, float]:
    """(origin, angle) of the lattice of edge `spacing` that fits the points.

    The angle is the mean direction, in the lattice's 60 degree symmetry, of
    the pairs of points between 0.8 and 1.2 edges apart (0 without such
    pairs); the origin, per lattice coordinate, the circular mean of the
    points' coordinates modulo 1. Points on one lattice give that lattice.
    """
    gap = points[:, None, :] - points[None, :, :]
    length = np.hypot(gap[..., 0], gap[..., 1])
    pair = np.triu((length > 0.8 * spacing) & (length < 1.2 * spacing), 1)
    turn = np.exp(6j * np.arctan2(gap[..., 1], gap[..., 0])[pair]).sum()
    angle = float(np.angle(turn) / 6.0 % lattice.SIXTY) if abs(turn) > 0 else 0.0
    phase = np.exp(2j * np.pi * lattice.coordinates(points, np.zeros(2), angle, spacing)).sum(axis=0)
    return lattice.position(np.angle(phase) / (2 * np.pi), np.zeros(2), angle, spacing), angle


def lattice_targets(points: np.ndarray, spacing: float) -> np.ndarray:
    """Each point's nearest vertex of the lattice that fits the points."""
    origin, angle = fit_lattice(points, spacing)
    return lattice.position(lattice.nearest(points, origin, angle, spacing), origin, angle, spacing)


def lattice_error(points: np.ndarray, spacing: float) -> np.ndarray:
    """Each point's distance to its nearest vertex of the lattice that fits the points, m."""
    return np.hypot(*(points - lattice_targets(points, spacing)).T)


def six_connected(points: np.ndarray, region: shapely.Geometry, radius: float, comm_range: float
                  ) -> float | None:
    """Share of the interior robots linked to a robot on each of their six lattice neighbours.

    On the lattice of edge sqrt(3) `radius` that fits the points, a robot is
    interior when all six neighbours of its vertex lie in the region's
    covering set (within `radius` of it); a neighbour vertex counts when a
    robot nearest to it is within `comm_range`. None without interior robots.
    """
    spacing = np.sqrt(3.0) * radius
    origin, angle = fit_lattice(points, spacing)
    index = lattice.nearest(points, origin, angle, spacing)
    cover = {tuple(v) for v in lattice.covering_set(region, origin, angle, spacing, radius)}
    linked = []
    for i, vertex in enumerate(index):
        around = vertex + lattice.NEIGHBOURS
        if not all(tuple(w) in cover for w in around):
            continue
        near = np.hypot(*(points - points[i]).T) <= comm_range
        linked.append(all(np.any(near & np.all(index == w, axis=1)) for w in around))
    return float(np.mean(linked)) if linked else None
