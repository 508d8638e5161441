"""A density over the plane, and integrals under it over polygons (for Voronoi coverage).

The density is phi(q) = 1 + sum_k w_k exp(-|q - c_k|^2 / (2 sigma_k^2)): the
uniform density plus Gaussian bumps (`[task] density`, docs/blanket.md).
A polygon's mass, centroid and second moment under phi are integrated over
a constrained Delaunay triangulation of it, each triangle cut into m^2
equal triangles no wider than a quarter of the narrowest bump, with the
edge-midpoint rule on each (exact for quadratics, so the second moment
under a flat density is exact; error O(h^4) for a smooth phi). Under the
uniform density (no bumps) the callers use the exact polygon formulas
instead.

A leaf module (numpy and shapely only), shared by the Lloyd controller and
the blanket measures.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from functools import cache

import numpy as np
import shapely

MOST_CUTS = 64  # per triangle edge: a bound on the work for a cell much wider than a bump


@dataclass(frozen=True)
class Density:
    """phi(q) = 1 + sum_k weight_k exp(-|q - at_k|^2 / (2 sigma_k^2)); no bumps: uniform."""

    at: np.ndarray  # (k, 2)
    sigma: np.ndarray  # (k,)
    weight: np.ndarray  # (k,)

    @classmethod
    def of(cls, bumps: Iterable[Mapping]) -> Density:
        """The density of `[task] density`: a list of {at, sigma, weight} tables."""
        bumps = list(bumps)
        return cls(np.array([b["at"] for b in bumps], dtype=float).reshape(-1, 2),
                   np.array([b["sigma"] for b in bumps], dtype=float),
                   np.array([b["weight"] for b in bumps], dtype=float))

    @property
    def uniform(self) -> bool:
        """True without bumps."""
        return len(self.sigma) == 0

    def __call__(self, points: np.ndarray) -> np.ndarray:
        """phi at each point (..., 2)."""
        gap = np.asarray(points)[..., None, :] - self.at
        return 1.0 + (self.weight * np.exp(-(gap * gap).sum(axis=-1) / (2.0 * self.sigma ** 2))).sum(axis=-1)


@cache
def _barycentric(m: int) -> np.ndarray:
    """(3 m^2, 2) barycentric (a, b) of the edge midpoints of a triangle's m^2 equal sub-triangles."""
    up = [((i, j), (i + 1, j), (i, j + 1)) for i in range(m) for j in range(m - i)]
    down = [((i + 1, j), (i, j + 1), (i + 1, j + 1)) for i in range(m - 1) for j in range(m - 1 - i)]
    corners = np.array(up + down, dtype=float) / m  # (m^2, 3, 2)
    return ((corners + np.roll(corners, -1, axis=1)) / 2).reshape(-1, 2)


def samples(polygon: shapely.Geometry, density: Density) -> tuple[np.ndarray, np.ndarray]:
    """Quadrature points (p, 2) of a polygon and their weights (area times phi)."""
    parts = shapely.get_parts(shapely.constrained_delaunay_triangles(polygon))
    if len(parts) == 0:
        return np.empty((0, 2)), np.empty(0)
    corners = shapely.get_coordinates(shapely.get_exterior_ring(parts)).reshape(len(parts), 4, 2)[:, :3]
    edge = np.hypot(*np.diff(corners[:, [0, 1, 2, 0]], axis=1).transpose(2, 0, 1)).max()
    m = int(np.clip(np.ceil(edge / (density.sigma.min() / 4.0)), 1, MOST_CUTS))
    ab = _barycentric(m)
    u, v = corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]
    points = corners[:, None, 0] + ab[None, :, :1] * u[:, None] + ab[None, :, 1:] * v[:, None]
    area = 0.5 * np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]) / len(ab)  # each point: a third of a part
    points = points.reshape(-1, 2)
    return points, np.repeat(area, len(ab)) * density(points)


def mass_centroid(polygon: shapely.Geometry, density: Density) -> tuple[float, np.ndarray]:
    """int phi over the polygon, and its centre of mass under phi (NaN when the mass is 0)."""
    points, weight = samples(polygon, density)
    mass = float(weight.sum())
    return mass, (weight @ points / mass if mass > 0 else np.full(2, np.nan))


def moment(polygon: shapely.Geometry, about: np.ndarray, density: Density) -> float:
    """int |q - about|^2 phi(q) dq over the polygon."""
    points, weight = samples(polygon, density)
    gap = points - about
    return float(weight @ (gap * gap).sum(axis=1))
