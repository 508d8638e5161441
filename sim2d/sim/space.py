"""The pymunk space of a physical run: zero gravity, static walls and obstacles."""

from __future__ import annotations

import numpy as np
import pymunk
import shapely
from pymunk.autogeometry import convex_decomposition

from sim2d.world.geometry import WALL_RADIUS, Walls
from sim2d.world.resources import COLLISION_BIAS, COLLISION_SLOP


def convex_pieces(polygon: np.ndarray) -> list[np.ndarray]:
    """A polygon as convex pieces whose union is exactly it: itself when convex, else pymunk's convex
    decomposition (at zero tolerance), or a constrained Delaunay triangulation where that does not
    give back the polygon. `pymunk.Poly` takes the convex hull of its points, so a concave
    obstacle given to it whole would be solid where it is hollow."""
    shape = shapely.Polygon(polygon)
    if shape.convex_hull.area - shape.area <= 1e-12 * shape.area:
        return [np.asarray(polygon, dtype=float)]
    ring = [tuple(p) for p in shapely.geometry.polygon.orient(shape, 1.0).exterior.coords]  # closed, ccw
    pieces = [np.asarray(piece, dtype=float)[:-1] for piece in convex_decomposition(ring, 0.0)]
    union = shapely.union_all([shapely.Polygon(piece) for piece in pieces])
    if union.symmetric_difference(shape).area > 1e-9 * shape.area:
        triangles = shapely.get_parts(shapely.constrained_delaunay_triangles(shape))
        pieces = [np.asarray(t.exterior.coords)[:-1] for t in triangles]
    return pieces


def build_space(walls: Walls) -> pymunk.Space:
    """A fresh single-threaded space with the static geometry (robots are added by their model)."""
    space = pymunk.Space()
    space.gravity = (0.0, 0.0)
    space.collision_slop = COLLISION_SLOP
    space.collision_bias = COLLISION_BIAS
    static = space.static_body
    shapes: list[pymunk.Shape] = []
    for a, b in walls.segments:
        seg = pymunk.Segment(static, tuple(a), tuple(b), WALL_RADIUS)
        shapes.append(seg)
    for poly in walls.polygons:
        shapes += [pymunk.Poly(static, [tuple(p) for p in piece]) for piece in convex_pieces(poly)]
    for s in shapes:
        s.friction = 0.3
        s.elasticity = 0.0
    space.add(*shapes)
    return space
