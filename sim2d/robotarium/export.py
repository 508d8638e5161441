"""A world's law as a Robotarium experiment: `sim2d export robotarium WORLD --out experiment.py`.

The script written is self-contained (numpy only; no sim2d) and runs on the
Robotarium as any experiment does. What it holds:

- the world scaled into the arena (`arena_world`): every length times one
  factor s, so that the deployment, the landmarks and the task's region fit
  the arena with a margin, centred on it; the robots are the GRITSbots
  (their own radius and limits), the starts drawn from the world's seed by
  sim2d's deployment in the scaled region;
- the law, written out in numpy: `consensus` (the linear rule, uniform
  weights, on the disk graph of R_c or the world's fixed graph),
  `formation` (formation building, leaderless or led, the formation held in
  place: the arena is too small for it to move on), `lloyd` (Voronoi cells,
  exact polygon clipping, uniform density) and `barrier` (two landmarks);
- the world's control period: the law runs every T / 0.033 iterations and
  gives each robot a target point (or heading); between, the robot drives
  to it (forward or backward, turning toward it) or turns to it;
- `USE_BARRIER_CERTIFICATES = False`: set True to pass every command through
  the Robotarium's unicycle barrier certificates (`rps.utilities`), which
  keep the robots apart and inside the arena but bend the law's paths; sim2d
  does not check the law with them.

What it cannot hold is refused with a line naming the key: other laws or
weightings, obstacles, walls, corridors, a density, more than 50 robots.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from sim2d import __version__, shapes
from sim2d.robotarium import gritsbot as g
from sim2d.sim.simulation import initial_poses, run_rngs
from sim2d.world.loading import WorldError, validate_world
from sim2d.world.schema import World

LAWS = ("consensus", "formation", "lloyd", "barrier")
MARGIN = 0.2  # m kept free between the scaled world and the arena's edge
CLEARANCE = 0.03  # m added to a GRITSbot's radius when the starts are drawn
GROWTH = (1.0, 1.25, 1.5, 2.0, 2.5, 3.0)  # a deployment too small for the GRITSbots grows by these


class ExportError(ValueError):
    """A world the Robotarium export cannot write; the message names the key."""


def _refuse(world: World, key: str, why: str) -> ExportError:
    return ExportError(f"{world.source or world.name}: {key}: {why}")


def check_exportable(world: World) -> None:
    """Raise an ExportError naming the first key of `world` the export cannot carry."""
    c = world.controller
    if c.name not in LAWS:
        raise _refuse(world, "controller.name", f"{c.name!r}: the Robotarium export writes {', '.join(LAWS)}")
    if world.team:
        raise _refuse(world, "team", "the Robotarium's robots are all GRITSbots: a mixed team does not "
                      "export")
    if world.team_size > g.MAX_ROBOTS or world.event:
        raise _refuse(world, "robots.count" if not world.event else "event",
                      f"the Robotarium runs at most {g.MAX_ROBOTS} robots, from the start to the end")
    for key in ("obstacle", "boundary", "corridor"):
        if getattr(world, key):
            raise _refuse(world, key, "the export carries no walls (give the Robotarium's obstacles "
                          "yourself)")
    params = c.params
    only = {"consensus": {"rule": "jadbabaie", "weights": "uniform"}, "lloyd": {"cells": "voronoi"}}
    for key, value in only.get(c.name, {}).items():
        if params.get(key, value) != value:
            raise _refuse(world, f"controller.{key}", f"{params[key]!r}: {c.name} exports with {key} = "
                          f"{value!r} only")
    if c.name == "lloyd" and (world.task.params.get("density") or
                              world.task.params.get("target", "centroid") != "centroid"):
        raise _refuse(world, "task.density", "lloyd exports with centroid targets and a uniform density only")
    if world.network.lossy or world.network.delay or world.network.bits:
        raise _refuse(world, "network", "the export's robots hear each other exactly (no lost links, "
                      "delay or bits)")


def _extent(world: World) -> np.ndarray:
    """The points the scaled world must fit: the deployment, the landmarks, the task's region, and
    the formation's slots around the deployment's centre."""
    points = [np.asarray(world.robots.deploy.region or [p[:2] for p in world.robots.deploy.poses], float)]
    points += [np.array([lm.at for lm in world.landmark], float).reshape(-1, 2)]
    if "region" in world.task.params:
        points.append(np.asarray(world.task.params["region"], float))
    if world.controller.name == "formation":
        slot = shapes.slots(world.task.params["shape"], world.team_size, world.task.params["spacing"])
        reach = np.hypot(*slot.T).max() + world.robots.radius
        centre = points[0].mean(axis=0)
        points.append(centre + reach * np.array([[1, 1], [-1, -1], [1, -1], [-1, 1]]))
    return np.vstack(points)


def arena_frame(world: World) -> tuple[float, np.ndarray]:
    """(s, shift): a point p of the world is s p + shift in the arena."""
    pts = _extent(world)
    low, high = pts.min(axis=0), pts.max(axis=0)
    size = np.maximum(high - low, 1e-9)
    room = np.array([g.BOUNDARIES[1] - g.BOUNDARIES[0], g.BOUNDARIES[3] - g.BOUNDARIES[2]]) - 2 * MARGIN
    s = float(min(room / size))
    return s, -s * (low + high) / 2


def arena_world(world: World) -> tuple[World, float]:
    """`world` scaled into the Robotarium's arena (see the module docstring), GRITSbots for robots,
    and the factor its deployment region was grown by about its centre to hold them (1: not grown;
    a GRITSbot is larger than most worlds' robots scaled)."""
    check_exportable(world)
    s, shift = arena_frame(world)
    doc = world.model_dump(mode="json", exclude={"name", "source", "plugins"})
    move = lambda p: [s * p[0] + shift[0], s * p[1] + shift[1], *p[2:]]  # noqa: E731
    robots, deploy, task = doc["robots"], doc["robots"]["deploy"], doc["task"]
    if deploy["region"] is not None:
        deploy["region"] = [move(p) for p in deploy["region"]]
    if deploy["poses"] is not None:
        deploy["poses"] = [move(p) for p in deploy["poses"]]
    for landmark in doc["landmark"]:
        landmark["at"] = move(landmark["at"])
    for key in ("region",):
        if key in task:
            task[key] = [move(p) for p in task[key]]
    if "holes" in task:
        task["holes"] = [[move(p) for p in hole] for hole in task["holes"]]
    for key in ("spacing", "tolerance", "physical_tolerance"):
        if task.get(key) is not None:
            task[key] = s * task[key]
    for key in ("comm_range", "sensing_range", "boundary_range"):
        if robots.get(key) is not None:
            robots[key] = s * robots[key]
    robots["speed"] = 0.0 if world.controller.name == "formation" else s * robots["speed"]
    robots.update(radius=g.ROBOT_DIAMETER / 2 + CLEARANCE, wheel_base=g.BASE_LENGTH,
                  wheel_radius=g.WHEEL_RADIUS, wheel_speed_max=g.MAX_WHEEL_VELOCITY, v_max=None, w_max=None)
    doc["arena"] = None
    region = deploy["region"]
    for grow in GROWTH:
        if region is not None:
            centre = np.mean(region, axis=0)
            deploy["region"] = (centre + grow * (np.asarray(region) - centre)).tolist()
        try:
            arena = validate_world(doc, world.source or world.name, f"{world.name}_robotarium")
            initial_poses(arena, run_rngs(arena)[0])
            return arena, grow
        except WorldError:
            if region is None or grow == GROWTH[-1]:
                raise
    raise AssertionError("unreachable")


def starts(arena: World) -> np.ndarray:
    """(3, N) the starting poses of the scaled world's seed, headings in [-pi, pi]."""
    poses = initial_poses(arena, run_rngs(arena)[0])
    poses[:, 2] = np.angle(np.exp(1j * poses[:, 2]))
    return poses.T


def _array(a: np.ndarray) -> str:
    return "np.array(" + repr(np.round(np.asarray(a, float), 12).tolist()) + ")"


def export_script(world: World) -> str:
    """The Robotarium experiment of `world`'s law (see the module docstring), as Python source."""
    arena, grown = arena_world(world)
    s, _ = arena_frame(world)
    x0 = starts(arena)
    n = arena.team_size
    c, task, robots = arena.controller, arena.task, arena.robots
    steps = max(1, round(arena.run.control_period / g.TIME_STEP))
    iterations = min(arena.run.periods * steps, g.MAX_ITERATIONS)
    v_max = min(0.75 * g.MAX_LINEAR_VELOCITY, s * world.robots.v_max if world.robots.v_max else math.inf)
    constants: dict[str, Any] = {
        "N": n, "INITIAL_CONDITIONS": _array(x0), "PERIOD": repr(arena.run.control_period),
        "STEPS_PER_PERIOD": steps, "ITERATIONS": iterations, "COMM_RANGE": repr(robots.comm_range),
        "V_MAX": repr(v_max)}
    if arena.network.kind == "fixed":
        constants["ADJACENCY"] = _array(np.asarray(arena.network.adjacency, bool)) + ".astype(bool)"
    if c.name == "consensus":
        constants["LAZINESS"] = repr(c.params.get("laziness", 0.0))
    elif c.name == "formation":
        constants["SLOTS"] = _array(shapes.slots(task.params["shape"], n, task.params["spacing"]))
        constants["LEADER"] = repr(bool(c.params.get("leader", False)))
    elif c.name == "lloyd":
        constants["REGION"] = _array(task.params["region"])
        constants["HOLES"] = "[" + ", ".join(_array(h) for h in task.params.get("holes", [])) + "]"
        constants["GAIN"] = repr(c.params.get("gain", 1.0))
    elif c.name == "barrier":
        constants["L1"], constants["L2"] = (_array(lm.at) for lm in arena.landmark[:2])
        constants["GAIN"] = repr(c.params.get("gain", 0.5))
    grew = f"Its deployment region was grown {grown:g}x to hold the GRITSbots.\n" if grown > 1 else ""
    header = (f'"""{world.name}: the {c.name} law of sim2d\'s world as a Robotarium experiment.\n\n'
              f"Written by sim2d {__version__} (sim2d export robotarium {world.name}): the world scaled by\n"
              f"{s:.4g} into the arena, its starts drawn from seed {world.run.seed}, its law run every\n"
              f"{arena.run.control_period:g} s ({steps} iterations); numpy only. Run it as any Robotarium "
              "script.\n"
              f'{grew}"""\n')
    lines = [header, "import numpy as np", "import rps.robotarium as robotarium", "",
             "# True: every command through the Robotarium's barrier certificates (rps.utilities):",
             "# the robots kept apart and inside the arena, the law's paths bent (sim2d does not",
             "# check the law with them)",
             "USE_BARRIER_CERTIFICATES = False", ""]
    lines += [f"{key} = {value}" for key, value in constants.items()]
    lines += ["", COMMON, LAW[c.name], MAIN]
    return "\n".join(lines)


COMMON = '''

def wrap(angle):
    """Angles wrapped to [-pi, pi]."""
    return np.arctan2(np.sin(angle), np.cos(angle))


def neighbours(x):
    """(N, N) True where robot j is robot i's neighbour (itself excluded)."""
    if "ADJACENCY" in globals():
        return ADJACENCY.copy()
    gap = np.hypot(x[0, :, None] - x[0, None, :], x[1, :, None] - x[1, None, :])
    return (gap <= COMM_RANGE) & ~np.eye(N, dtype=bool)


def drive_to(x, target):
    """Unicycle commands (2, N) driving each robot to its target point (2, N): forward or backward along
    its heading, turning toward the point while it is more than 0.5 mm away."""
    d = target - x[:2]
    distance = np.hypot(d[0], d[1])
    along = d[0] * np.cos(x[2]) + d[1] * np.sin(x[2])
    bearing = wrap(np.arctan2(d[1], d[0]) - x[2])
    bearing = np.where(along < 0, wrap(bearing + np.pi), bearing)  # backing up: face away from the point
    v = np.clip(2.0 * along, -V_MAX, V_MAX)
    w = np.clip(4.0 * bearing, -np.pi, np.pi)
    return np.vstack([v, np.where(distance > 0.0005, w, 0.0)])


def turn_to(x, heading):
    """Unicycle commands (2, N) turning each robot on the spot to its heading."""
    return np.vstack([np.zeros(N), np.clip(5.0 * wrap(heading - x[2]), -np.pi, np.pi)])
'''

LAW = {
    "consensus": '''
def start(x):
    """The coordination variables: each robot's heading."""
    return {"phi": x[2].copy()}


def law(x, state):
    """One period of the linear rule, uniform weights over the robot and its neighbours (with laziness)."""
    a = neighbours(x) | np.eye(N, dtype=bool)
    mean = (a * state["phi"][None, :]).sum(axis=1) / a.sum(axis=1)
    state["phi"] = LAZINESS * state["phi"] + (1 - LAZINESS) * mean
    return "heading", state["phi"]
''',
    "formation": '''
def turned(slots, angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.vstack([c * slots[:, 0] - s * slots[:, 1], s * slots[:, 0] + c * slots[:, 1]])


def start(x):
    """Each robot's heading and the formation centre its own slot implies."""
    return {"phi": x[2].copy(), "centre": x[:2] - turned(SLOTS, x[2])}


def law(x, state):
    """One period of formation building: heading and centre averaged with the neighbours' (headings
    as unit vectors), then each robot's target its slot about its centre (the leader, robot 0,
    keeps its heading and centre)."""
    a = neighbours(x).astype(float)
    count = a.sum(axis=1) + 1.0
    turn = np.exp(1j * state["phi"])
    phi = np.angle(a @ turn + turn)
    centre = (state["centre"] @ a.T + state["centre"]) / count
    if LEADER:
        phi[0], centre[:, 0] = state["phi"][0], x[:2, 0] - turned(SLOTS[:1], state["phi"][:1])[:, 0]
    state["phi"], state["centre"] = phi, centre
    return "point", centre + turned(SLOTS, phi)
''',
    "lloyd": '''
def clip(polygon, point, normal):
    """The part of `polygon` (k, 2) where (q - point) . normal <= 0 (Sutherland-Hodgman, one edge)."""
    out = []
    side = (polygon - point) @ normal
    for k in range(len(polygon)):
        p, q, sp, sq = polygon[k - 1], polygon[k], side[k - 1], side[k]
        if sq <= 0:
            if sp > 0:
                out.append(p + (q - p) * sp / (sp - sq))
            out.append(q)
        elif sp <= 0:
            out.append(p + (q - p) * sp / (sp - sq))
    return np.array(out).reshape(-1, 2)


def moments(polygon):
    """(area, first moment (2,)) of a polygon (k, 2)."""
    if len(polygon) < 3:
        return 0.0, np.zeros(2)
    p, q = polygon, np.roll(polygon, -1, axis=0)
    cross = p[:, 0] * q[:, 1] - q[:, 0] * p[:, 1]
    return cross.sum() / 2, ((p + q) * cross[:, None]).sum(axis=0) / 6


def start(x):
    return {}


def law(x, state):
    """One period of Lloyd's law: each robot g of the way to the centroid of its Voronoi cell in the
    region (holes cut out)."""
    target = x[:2].copy()
    for i in range(N):
        area, moment = 0.0, np.zeros(2)
        for sign, polygon in [(1.0, REGION)] + [(-1.0, hole) for hole in HOLES]:
            cell = polygon
            for j in range(N):
                if j != i and len(cell):
                    mid = (x[:2, i] + x[:2, j]) / 2
                    cell = clip(cell, mid, x[:2, j] - x[:2, i])
            a, m = moments(cell)
            area, moment = area + sign * abs(a), moment + sign * np.sign(a) * m
        if area > 0:
            target[:, i] = x[:2, i] + GAIN * (moment / area - x[:2, i])
    return "point", target
''',
    "barrier": '''
def start(x):
    return {}


def law(x, state):
    """One period of the barrier rule: each robot's projection on L1 L2 toward the midpoint of its
    nearest neighbours on either side (the landmarks as ends) by the gain, its offset by 1 - gain."""
    span = np.linalg.norm(L2 - L1)
    u = (L2 - L1) / span
    u_perp = np.array([-u[1], u[0]])
    rel = x[:2].T - L1
    q, r = rel @ u, rel @ u_perp
    a = neighbours(x)
    target = np.zeros((2, N))
    for i in range(N):
        others = q[a[i]]
        below, above = others[others < q[i]], others[others > q[i]]
        q_l = 0.0 if q[i] <= 0.0 else max(below.max() if below.size else 0.0, 0.0)
        q_r = span if q[i] >= span else min(above.min() if above.size else span, span)
        big_q = q[i] + GAIN * ((q_l + q_r) / 2 - q[i])
        target[:, i] = L1 + big_q * u + (1 - GAIN) * r[i] * u_perp
    return "point", target
''',
}

MAIN = '''
r = robotarium.Robotarium(number_of_robots=N, show_figure=False, initial_conditions=INITIAL_CONDITIONS.copy(),
                          sim_in_real_time=False)
if USE_BARRIER_CERTIFICATES:
    from rps.utilities.barrier_certificates import create_unicycle_barrier_certificate_with_boundary

    barrier = create_unicycle_barrier_certificate_with_boundary()

x = r.get_poses()
state = start(x)
for t in range(ITERATIONS):
    if t:
        x = r.get_poses()
    if t % STEPS_PER_PERIOD == 0:
        kind, goal = law(x, state)
    dxu = drive_to(x, goal) if kind == "point" else turn_to(x, goal)
    if USE_BARRIER_CERTIFICATES:
        dxu = barrier(dxu, x)
    r.set_velocities(np.arange(N), dxu)
    r.step()

r.call_at_scripts_end()
'''
