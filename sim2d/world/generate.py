"""Worlds by the thousand: `sim2d generate KIND --seed N` and `sim2d.generate(kind, seed, **params)`.

Each kind draws a world for one task from its seed (`numpy.random.default_rng(seed)`): `draw`
gives the world document, an ordinary world that `sim2d generate` writes as TOML and `generate`
validates as a World, recording the seed and the parameters in its
description and `[run] seed`. A draw is validated as any world is, and the task's own checks of
what it can do there run too (`sim2d.world.loading.build_task`, `sim2d.types.task_warnings`); a
draw that fails them, or would be warned about, is drawn again from the same generator (at most
`TRIES` times), so the world for a seed is always the same and always passes `sim2d check`
without a warning.

- `consensus`: robots in a square, headings U[0, pi), the disk graph connected at the start.
- `formation`: formation building of a random shape (line, wedge, square) and spacing.
- `barrier`: two landmarks (n + 1) spacing apart at a random angle, obstacles off the line.
- `sweep`: a boundary that turns (segments of random length, turns up to `turn` either way away
  from or toward the team), the team on its right, obstacles off the swept lines.
- `corridor`: a corridor at a random angle, as wide as the team needs and a little more.
- `blanket`: a random star-shaped region, a hole in it with probability `holes` (where one fits on
  the far side of the centre from the start), a Gaussian-mixture
  density of `bumps` bumps, Lloyd's law.

Obstacles (`obstacles` of them, squares and triangles of `size` [low, high] m, rotated at random)
never overlap each other, keep `clearance` from each other and from the team's deployment, and
keep off the task's line or region boundary as each kind says.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import shapely
from pydantic import Field, ValidationError

from sim2d.params import Finite, Int, Length, Parameters, describe_error
from sim2d.world.loading import WorldError, build_task, validate_world
from sim2d.world.schema import World

TRIES = 100


class GenerateParams(Parameters):
    """What every kind's draw takes (`sim2d generate KIND --param robots=8`, or keywords)."""

    robots: Int = Field(6, ge=1, le=200, description="team size")
    obstacles: Int = Field(0, ge=0, le=50, description="obstacles to place")
    size: tuple[Length, Length] = Field((0.5, 1.5), description="obstacle size range [low, high], m")
    clearance: Length = Field(0.5, description="free space kept around every obstacle, m")
    turn: Finite = Field(60.0, ge=0.0, le=90.0, description="largest turn of a sweep's boundary, degrees")
    holes: Finite = Field(0.5, ge=0.0, le=1.0, description="probability of a hole in a blanket's region")
    bumps: Int = Field(2, ge=0, le=10, description="Gaussian bumps of a blanket's density")


def _shape(rng: np.random.Generator, centre: np.ndarray, size: float) -> shapely.Polygon:
    if rng.random() < 0.5:
        shape = shapely.box(-size / 2, -size / 2, size / 2, size / 2)
    else:
        angles = np.array([0.0, 2 * np.pi / 3, 4 * np.pi / 3])
        shape = shapely.Polygon(np.column_stack([np.cos(angles), np.sin(angles)]) * size / 2)
    shape = shapely.affinity.rotate(shape, rng.uniform(0, 360), origin=(0, 0))
    return shapely.affinity.translate(shape, *centre)


def place_obstacles(rng: np.random.Generator, p: GenerateParams, area: shapely.Geometry,
                    keep_off: shapely.Geometry) -> list[list[list[float]]]:
    """`p.obstacles` polygons inside `area`, `p.clearance` from each other and from `keep_off`."""
    placed: list[shapely.Polygon] = []
    low, high = p.size
    x0, y0, x1, y1 = area.bounds
    for _ in range(p.obstacles):
        for _ in range(TRIES):
            shape = _shape(rng, rng.uniform((x0, y0), (x1, y1)), rng.uniform(low, high))
            if (area.contains(shape) and shape.distance(keep_off) > p.clearance
                    and all(shape.distance(q) > p.clearance for q in placed)):
                placed.append(shape)
                break
        else:
            raise ValueError(f"no room for obstacle {len(placed)} of {p.obstacles}")
    return [[[round(x, 3), round(y, 3)] for x, y in q.exterior.coords[:-1]] for q in placed]


def _box(x0: float, y0: float, x1: float, y1: float) -> list[list[float]]:
    return [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]


def _robots(p: GenerateParams, region: list[list[float]], **more: Any) -> dict[str, Any]:
    return {"count": p.robots, "model": "ideal_unicycle", "radius": 0.15, "v_max": 0.8, "w_max": 1.5,
            "comm_range": 2.0, **more,
            "deploy": {"region": region, "heading": [0.0, "2pi"], "connected": True}}


def _run(duration: float, seed: int) -> dict[str, Any]:
    return {"duration": duration, "control_period": 1.0, "seed": seed}


def consensus(rng: np.random.Generator, p: GenerateParams, seed: int) -> dict[str, Any]:
    side = round(float(rng.uniform(1.0, 1.6)) * math.sqrt(p.robots), 2)
    robots = _robots(p, _box(0.0, 0.0, side, side), comm_range=1.5, speed=0.002)
    robots["deploy"]["heading"] = [0.0, "pi"]
    return {"run": {"duration": 250.0, "control_period": 0.5, "seed": seed}, "robots": robots,
            "controller": {"name": "consensus"}, "task": {"kind": "consensus"}}


def formation(rng: np.random.Generator, p: GenerateParams, seed: int) -> dict[str, Any]:
    side = round(float(rng.uniform(1.5, 2.5)) * math.sqrt(p.robots), 2)
    shape = str(rng.choice(["line", "wedge", "square"]))
    return {"run": _run(300.0, seed),
            "robots": _robots(p, _box(0.0, 0.0, side, side), comm_range=4.0, speed=0.1),
            "controller": {"name": "formation"},
            "task": {"kind": "formation", "shape": shape, "spacing": round(float(rng.uniform(0.8, 1.5)), 2),
                     "tolerance": 1e-3, "physical_tolerance": 0.05}}


def barrier(rng: np.random.Generator, p: GenerateParams, seed: int) -> dict[str, Any]:
    spacing = float(rng.uniform(0.8, 1.6))
    span = (p.robots + 1) * spacing
    angle = rng.uniform(0, 2 * np.pi)
    l2 = span * np.array([np.cos(angle), np.sin(angle)])
    line = shapely.LineString([(0.0, 0.0), l2])
    normal = np.array([-np.sin(angle), np.cos(angle)])
    mid = l2 / 2 - normal * 2.5  # the team starts on one side of the line
    deploy = shapely.Polygon(mid + np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * [span / 2.5, 1.2])
    deploy = shapely.affinity.rotate(deploy, angle, origin=tuple(mid), use_radians=True)
    area = line.buffer(span / 2 + 4.0)
    obstacles = place_obstacles(rng, p, area, shapely.union_all([line.buffer(0.5), deploy]))
    return {"run": _run(800.0, seed), "landmark": [{"name": "L1", "at": [0.0, 0.0]},
                                                   {"name": "L2", "at": [round(c, 3) for c in l2]}],
            "obstacle": [{"polygon": q} for q in obstacles],
            "robots": _robots(p, [[round(x, 3), round(y, 3)] for x, y in deploy.exterior.coords[:-1]],
                              comm_range=round(2.0 * spacing, 3)),
            "controller": {"name": "barrier"},
            "task": {"kind": "barrier", "tolerance": 1e-6, "physical_tolerance": 0.02}}


def sweep(rng: np.random.Generator, p: GenerateParams, seed: int) -> dict[str, Any]:
    spacing = round(float(rng.uniform(1.0, 1.8)), 2)
    heading, point, points = np.pi / 2, np.array([0.0, 25.0]), [[0.0, -10.0], [0.0, 25.0]]
    turns = int(rng.integers(1, 4))
    for _ in range(turns):  # 140 m beyond the first corner in all: more than the sweep covers in its run
        heading += math.radians(rng.uniform(-p.turn, p.turn))
        point = point + 140.0 / turns * rng.uniform(0.9, 1.1) * np.array([np.cos(heading), np.sin(heading)])
        points.append([round(c, 3) for c in point])
    boundary = shapely.LineString(points)
    swept = shapely.union_all([shapely.offset_curve(boundary, -i * spacing) for i in range(1, p.robots + 1)])
    team = shapely.box(0.2, 0.0, 4.0, 3.0)  # near the shore: robots beyond R_b of it would not see it
    area = shapely.Polygon(shapely.offset_curve(boundary, -(p.robots + 4) * spacing).coords[:] +
                           boundary.coords[::-1]).buffer(0)
    keep_off = shapely.union_all([swept.buffer(0.6), team, boundary.buffer(0.6)])
    obstacles = place_obstacles(rng, p, area, keep_off)
    return {"run": _run(2600.0, seed),
            "boundary": [{"name": "shore", "points": points, "side": "right", "solid": True}],
            "obstacle": [{"polygon": q} for q in obstacles],
            "robots": _robots(p, _box(0.2, 0.0, 4.0, 3.0), sensing_range=2.0,
                              boundary_range=2.0, comm_range=round(1.5 * spacing + 0.5, 2)),
            "controller": {"name": "sweep", "weights": "uniform"},
            "task": {"kind": "sweep", "spacing": spacing, "sweep_speed": 0.05, "tolerance": 1e-6,
                     "physical_tolerance": 0.02}}


def corridor(rng: np.random.Generator, p: GenerateParams, seed: int) -> dict[str, Any]:
    gap = float(rng.uniform(0.9, 1.5))
    width = round((p.robots + 1) * gap, 2)
    angle = rng.uniform(0, 2 * np.pi)
    u = np.array([np.cos(angle), np.sin(angle)])
    n = np.array([-u[1], u[0]])
    end = 60.0 * u
    start = 1.5 * u
    corners = [start + s * n * (width / 2 - 0.4) + a * u for s, a in ((-1, 0), (1, 0), (1, 3), (-1, 3))]
    return {"run": _run(600.0, seed),
            "corridor": {"axis": [[0.0, 0.0], [round(c, 3) for c in end]], "width": width},
            "robots": _robots(p, [[round(x, 3), round(y, 3)] for x, y in corners],
                              comm_range=round(2.0 * gap, 2)),
            "controller": {"name": "corridor"},
            "task": {"kind": "corridor", "sweep_speed": 0.05, "tolerance": 1e-6, "physical_tolerance": 0.02}}


def blanket(rng: np.random.Generator, p: GenerateParams, seed: int) -> dict[str, Any]:
    radius = 1.2 * math.sqrt(p.robots)
    k = int(rng.integers(6, 11))
    angles = np.sort(rng.uniform(0, 2 * np.pi, k))
    reach = radius * rng.uniform(0.7, 1.0, k)
    region = shapely.Polygon(np.column_stack([reach * np.cos(angles), reach * np.sin(angles)]))
    region = shapely.convex_hull(region) if not region.is_valid else region
    out = [[round(x, 3), round(y, 3)] for x, y in region.exterior.coords[:-1]]
    centre = np.array(region.centroid.coords[0])
    towards = np.array(region.exterior.coords[0]) - centre
    corner = centre + towards * 0.5
    deploy = shapely.box(*(corner - 1.2), *(corner + 1.2)).intersection(region.buffer(-0.3))
    task: dict[str, Any] = {"kind": "blanket", "region": out, "tolerance": 1e-3, "physical_tolerance": 0.02}
    if rng.random() < p.holes:  # a hole on the far side of the centre from the team's start
        hole = shapely.Point(centre - 0.4 * towards).buffer(0.1 * radius, quad_segs=2)
        if region.buffer(-0.4).contains(hole) and hole.distance(deploy) > 0.3:
            task["holes"] = [[[round(x, 3), round(y, 3)] for x, y in hole.exterior.coords[:-1]]]
    middle = np.array(region.centroid.coords[0])
    task["density"] = [{"at": [round(c, 3) for c in middle + rng.normal(0, 0.3 * radius, 2)],
                        "sigma": round(float(rng.uniform(0.2, 0.5)) * radius, 3),
                        "weight": round(float(rng.uniform(1.0, 5.0)), 2)} for _ in range(p.bumps)]
    return {"run": _run(300.0, seed),
            "robots": _robots(p, [[round(x, 3), round(y, 3)] for x, y in deploy.exterior.coords[:-1]],
                              comm_range=round(3 * radius, 2), sensing_range=1.5),
            "controller": {"name": "lloyd"}, "task": task}


KINDS: dict[str, Callable[[np.random.Generator, GenerateParams, int], dict[str, Any]]] = {
    "consensus": consensus, "formation": formation, "barrier": barrier, "sweep": sweep,
    "corridor": corridor, "blanket": blanket}


def draw(kind: str, seed: int, **params: Any) -> dict[str, Any]:
    """The world document of `kind` drawn from `seed` (see the module docstring), checked."""
    return _drawn(kind, seed, params)[0]


def _drawn(kind: str, seed: int, params: dict[str, Any]) -> tuple[dict[str, Any], World]:
    """The document `draw` gives and the world it validated to."""
    from sim2d.types import task_warnings
    from sim2d.world.loading import model_class

    if kind not in KINDS:
        raise ValueError(f"unknown kind {kind!r}: expected one of {', '.join(KINDS)}")
    if not isinstance(seed, int) or isinstance(seed, bool) or not 0 <= seed <= 10**9:
        raise ValueError(f"seed: expected a whole number from 0 to 1e9, got {seed!r}")
    try:
        settings = GenerateParams.model_validate(params)
    except ValidationError as err:
        key, message = describe_error(err)
        raise ValueError(f"--param {key}: {message}") from None
    rng = np.random.default_rng(seed)
    given = ", ".join(f"{k}={v}" for k, v in params.items())
    problem = ""
    for _ in range(TRIES):
        try:
            doc = KINDS[kind](rng, settings, seed)
        except ValueError as exc:  # no room for the obstacles: draw again
            problem = str(exc)
            continue
        said = f"generated: sim2d generate {kind} --seed {seed}" + (f" ({given})" if given else "")
        doc = {"description": said, **doc}
        try:
            world = validate_world(doc, f"generated {kind} {seed}", f"{kind}_{seed}")
            warned = task_warnings(build_task(world), bool(model_class(world).physical))
        except WorldError as exc:
            problem = str(exc)
            continue
        if not warned:
            return doc, world
        problem = warned[0]
    raise ValueError(f"{kind} seed {seed}: no world passed its checks in {TRIES} draws (last: {problem})")


def generate(kind: str, seed: int, **params: Any) -> World:
    """The world of `kind` drawn from `seed`, ready to simulate: `sim2d.simulate(sim2d.generate(...))`.

    >>> import sim2d
    >>> world = sim2d.generate("barrier", 3, obstacles=2)
    >>> world.name, world.team_size, len(world.obstacle)
    ('barrier_3', 6, 2)
    """
    return _drawn(kind, seed, params)[1]


def toml_text(doc: dict[str, Any]) -> str:
    """A world document as TOML."""
    import tomli_w

    return tomli_w.dumps(doc)
