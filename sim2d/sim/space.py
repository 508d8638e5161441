"""The pymunk space of a physical run: zero gravity, static walls and obstacles."""

from __future__ import annotations

import pymunk

from sim2d.world.geometry import WALL_RADIUS, Walls

COLLISION_SLOP = 1e-3
"""Allowed overlap of shapes (m); pymunk's default of 0.1 is far too loose for robots of 0.15 m."""

COLLISION_BIAS = 0.5**60
"""Fraction of an overlap left after one second: half of it is corrected every 1/60 s.

pymunk moves bodies before it finds new contacts, so a disc hitting a wall
overlaps it by up to one step of travel (v dt) before the contact pushes it
out; pymunk's default (10 % per 1/60 s) lets a robot driving into a wall
settle 1.2 cm deep, this bias 3 mm.
"""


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
        shapes.append(pymunk.Poly(static, [tuple(p) for p in poly]))
    for s in shapes:
        s.friction = 0.3
        s.elasticity = 0.0
    space.add(*shapes)
    return space
