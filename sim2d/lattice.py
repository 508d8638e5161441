"""Triangular lattices: vertices, nearest vertices, and the covering set of a region.

A lattice V[q, theta] with edge `a` is the set of points q + a (m e1 + l e2)
for integers m, l, with e1 = (cos theta, sin theta) and e2 the same turned
by 60 degrees; a vertex is named by its index (m, l). A lattice is the same
for theta and theta + 60 degrees (with other indices), and for q and any of
its vertices. With a = sqrt(3) R_s the discs of radius R_s about the vertices
cover the plane, and the covering set of a region is the vertices whose disc
meets it (docs/blanket.md, "Triangular-lattice coverage").

A leaf module (numpy and shapely only), shared by the lattice controller
and the blanket measures. Every function takes per-row `origin` (..., 2) and
`angle` (...) so that each robot may use a lattice of its own.
"""

from __future__ import annotations

import numpy as np
import shapely

SIXTY = np.pi / 3
# the six lattice neighbours of vertex (m, l), counter-clockwise from e1
NEIGHBOURS = np.array([[1, 0], [0, 1], [-1, 1], [-1, 0], [0, -1], [1, -1]])
_CORNERS = np.array([[0, 0], [1, 0], [0, 1], [1, 1]])


def basis(angle: np.ndarray, spacing: float) -> np.ndarray:
    """(..., 2, 2): columns a e1 and a e2 of the lattice turned by `angle`."""
    angle = np.asarray(angle, dtype=float)
    out = np.empty((*angle.shape, 2, 2))
    out[..., 0, 0], out[..., 1, 0] = np.cos(angle), np.sin(angle)
    out[..., 0, 1], out[..., 1, 1] = np.cos(angle + SIXTY), np.sin(angle + SIXTY)
    return spacing * out


def position(index: np.ndarray, origin: np.ndarray, angle: np.ndarray, spacing: float) -> np.ndarray:
    """The points (..., 2) of the vertices `index` (..., 2)."""
    return np.asarray(origin) + np.einsum("...ij,...j->...i", basis(angle, spacing), np.asarray(index, float))


def coordinates(points: np.ndarray, origin: np.ndarray, angle: np.ndarray, spacing: float) -> np.ndarray:
    """The lattice coordinates (..., 2) of `points`: real (m, l) with points = position((m, l))."""
    b = basis(angle, spacing)
    inverse = np.stack([np.stack([b[..., 1, 1], -b[..., 0, 1]], axis=-1),
                        np.stack([-b[..., 1, 0], b[..., 0, 0]], axis=-1)], axis=-2)
    det = spacing * spacing * np.sin(SIXTY)
    return np.einsum("...ij,...j->...i", inverse, np.asarray(points) - origin) / det


def nearest(points: np.ndarray, origin: np.ndarray, angle: np.ndarray, spacing: float) -> np.ndarray:
    """The index (..., 2) of each point's nearest vertex (ties: the first of the cell's corners).

    A point lies in the parallelogram of two equilateral triangles at the
    floor of its coordinates, and its nearest vertex is a corner of it.
    """
    base = np.floor(coordinates(points, origin, angle, spacing)).astype(np.int64)
    candidates = base[..., None, :] + _CORNERS
    where = position(candidates, np.asarray(origin)[..., None, :], np.asarray(angle)[..., None], spacing)
    distance = np.hypot(*np.moveaxis(where - np.asarray(points)[..., None, :], -1, 0))
    best = np.argmin(distance, axis=-1)
    return np.take_along_axis(candidates, best[..., None, None], axis=-2)[..., 0, :]


def covering_set(region: shapely.Geometry, origin: np.ndarray, angle: float, spacing: float,
                 radius: float) -> np.ndarray:
    """The indices (k, 2) of the vertices within `radius` of `region`, sorted by (m, l)."""
    xmin, ymin, xmax, ymax = region.bounds
    box = np.array([[xmin, ymin], [xmax, ymin], [xmin, ymax], [xmax, ymax]])
    box = box + radius * np.array([[-1, -1], [1, -1], [-1, 1], [1, 1]])
    corner = coordinates(box, origin, angle, spacing)
    low, high = np.floor(corner.min(axis=0)).astype(int), np.ceil(corner.max(axis=0)).astype(int)
    first, second = np.meshgrid(np.arange(low[0], high[0] + 1), np.arange(low[1], high[1] + 1), indexing="ij")
    index = np.column_stack([first.ravel(), second.ravel()])
    where = position(index, origin, angle, spacing)
    return index[shapely.dwithin(shapely.points(where), region, radius)]
