"""Power cells: the Voronoi cells of robots that sense to different ranges (a mixed team's Lloyd).

A leaf module (numpy and shapely), shared by the `lloyd` law's `cells =
"power"` and the blanket task's `target = "power"`. Robot i with weight
w_i = R_i^2 (its sensing range squared) owns the points q with
|q - p_i|^2 - w_i <= |q - p_j|^2 - w_j for every j: the power diagram
(Laguerre-Voronoi) that Pimenta, Kumar, Mesquita & Pereira 2008 ("Sensing
and coverage for a network of heterogeneous robots", CDC) partition a
heterogeneous team's region by. With equal weights it is the Voronoi
diagram. The line between i and j is perpendicular to p_j - p_i at
t = (d^2 + w_i - w_j) / (2 d) from p_i, d = |p_j - p_i|; a robot with a
much smaller range than its neighbour's may lie outside its own cell, and
a cell may be empty.
"""

from __future__ import annotations

import numpy as np
import shapely

COINCIDENT = 1e-12  # m: a robot this close to another bounds no cell side of it


def power_halves(own: np.ndarray, w_own: float, others: np.ndarray, w_others: np.ndarray, size: float
                 ) -> np.ndarray:
    """Per row of `others`, the square of side 2 `size` on own's side of the power line (a line
    farther than `size` / 2 from own is drawn at that distance: the square then still holds, or
    misses, every point within `size` / 2 of own as the half-plane does)."""
    u = others - own
    d = np.hypot(u[:, 0], u[:, 1])
    u /= d[:, None]
    t = np.clip((d * d + w_own - w_others) / (2.0 * d), -size / 2, size / 2)
    line = own + t[:, None] * u
    t = np.column_stack([-u[:, 1], u[:, 0]])
    corners = np.stack([line + size * t, line - size * t, line - size * t - 2 * size * u,
                        line + size * t - 2 * size * u], axis=1)
    return shapely.polygons(corners)


def power_cell(region: shapely.Geometry, own: np.ndarray, w_own: float, others: np.ndarray,
               w_others: np.ndarray) -> shapely.Geometry:
    """Own's power cell in `region` against `others` (rows, with their weights; robots within
    COINCIDENT of own are left out)."""
    apart = np.hypot(*(others - own).T) > COINCIDENT
    others, w_others = others[apart], w_others[apart]
    if not len(others):
        return region
    xmin, ymin, xmax, ymax = region.bounds
    centre = np.array([xmin + xmax, ymin + ymax]) / 2
    far = np.hypot(*(own - centre))
    size = 2 * (np.hypot(xmax - xmin, ymax - ymin) + far)  # the region lies within size / 2 of own
    return shapely.intersection_all([region, *power_halves(own, w_own, others, w_others, size)])


def power_cells(points: np.ndarray, weights: np.ndarray, region: shapely.Geometry) -> list[shapely.Geometry]:
    """Each point's power cell in `region` against all the others (the whole team's partition)."""
    everyone = np.arange(len(points))
    return [power_cell(region, p, w, points[everyone != i], weights[everyone != i])
            for i, (p, w) in enumerate(zip(points, weights, strict=True))]
