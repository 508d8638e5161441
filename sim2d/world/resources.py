"""What a run of a world would ask of this machine and of its physics, checked before anything is allocated.

A world whose recording would not fit in this machine's memory, or whose
physics would take more steps per control period than `MAX_SUBSTEPS`, is
refused up front with a line that says how much it would need and which
keys drive it (`check_resources`, called by the loader). So is a physical
world whose robots could cross a wall (`check_step_travel`). pymunk finds
contacts after it moves the bodies, and a disc whose centre has crossed a
wall's centre line is pushed out on the far side. How deep a disc goes
(`contact_depth`), measured with one `diff_drive` robot driving at a solid
wall at top speed over a grid of speeds (0.8 to 12 m/s), accelerations (4
to 1000 m/s^2) and physics steps (1/60 to 1/250 s), within 10 % (the
measurements: docs/algorithms.md, "Contacts"):

- at impact, the step of travel at top speed, v dt;
- pushing on against the wall: each physics step the contact stops the
  disc, the drive regains u = min(v, accel_max dt) of speed and moves the
  disc u dt deeper, and the contact's bias takes back the share
  f = 1 - COLLISION_BIAS^dt of the overlap (a half at dt = 1/60 s, a
  quarter at 1/160 s), so the disc settles u dt / f deep, plus the slop
  the solver leaves alone (COLLISION_SLOP).

The deeper of the two is kept within `MAX_STEP_TRAVEL` of the radius. Two
robots driving at each other overlap by twice as much (each pushes), so
within the radius. `[noise] wheel` multiplies each wheel's speed by a
factor within 1 +- 4 sigma (`WHEEL_SIGMAS`), and the top speed counts it.
"""

from __future__ import annotations

import math
import os

import numpy as np
import shapely

from sim2d.world.schema import World, WorldCheckError, team_keys

MAX_STEP_TRAVEL = 0.5  # a robot's disc goes at most this fraction of its radius into a wall
COLLISION_SLOP = 1e-3
"""Allowed overlap of shapes (m); pymunk's default of 0.1 is far too loose for robots of 0.15 m."""
COLLISION_BIAS = 0.5**60
"""Fraction of an overlap left after one second: half of it is corrected every 1/60 s (pymunk's
default, 10 % per 1/60 s, let a robot driving into a wall settle 1.2 cm deep, this bias 3 mm)."""
WHEEL_SIGMAS = 4.0  # [noise] wheel: each wheel's factor 1 + e is kept within 1 +- this many sigma
MAX_SUBSTEPS = 100_000  # physics steps per control period (control_period / physics_dt)
RECORD_SHARE = 0.8  # the recording may take at most this share of the machine's memory
# bytes recorded per robot and period: position 16, heading, speed, turn rate, coordination 8 each,
# alive 1, neighbour count 4, target 16, command speed and angle 16
BYTES_PER_ROBOT_PERIOD = 16 + 4 * 8 + 1 + 4 + 16 + 16
BYTES_PER_ROBOT_FRAME = 16 + 8 + 1  # frame position, heading, alive
# the links of a period: the neighbour search's pairs, the sparse graph, the weights, while a period is
# computed (measured: 208-256 bytes per undirected link, 0.75 to 68 million links), and each period's
# recorded pairs (12.6 bytes per link and period, 2 to 20 periods)
BYTES_PER_LINK = 260
BYTES_PER_LINK_PERIOD = 13


def physical_memory() -> int:
    """This machine's memory in bytes."""
    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")


def recording_bytes(world: World) -> int:
    """Bytes of the arrays a run records (the links come on top, a few bytes per link and period)."""
    n, periods, samples = world.team_size, world.run.periods, world.run.samples
    frames = periods * samples + 1 if samples > 1 else 0
    sensor = world.robots.range_sensor
    per_period = BYTES_PER_ROBOT_PERIOD + (0 if sensor is None else 4 * sensor.rays)  # float32 readings
    return world.run.rows * n * per_period + frames * n * BYTES_PER_ROBOT_FRAME


def expected_links(world: World) -> float:
    """Undirected links a period, estimated from the deployment: a fixed topology's, or every robot's
    share of the disk of R_c at the density of the deploy region (or of the stated poses' bounding
    box), at most all pairs. Teams that gather during a run have more."""
    n = world.team_size
    if world.network.kind == "fixed":
        return float(np.triu(np.asarray(world.network.adjacency), 1).sum())
    area = 0.0  # a mixed team's: every team's deploy area, as if apart
    for team in world.teams:
        deploy = team.deploy
        if deploy.region is not None:
            area += shapely.Polygon(deploy.region).area
        else:
            xy = np.array([p[:2] for p in deploy.poses])
            area += float(np.prod(np.maximum(np.ptp(xy, axis=0), team.radius)))
    degree = min(n - 1.0, n / area * math.pi * world.comm_range**2)
    return n * degree / 2


def _gib(b: float) -> str:
    return f"{b / 2**30:.3g} GiB"


def check_resources(world: World, physical: bool) -> None:
    """Refuse a world whose recording or physics this machine cannot hold (WorldCheckError)."""
    run = world.run
    if physical and run.substeps > MAX_SUBSTEPS:
        raise WorldCheckError("run.physics_dt", f"control_period / physics_dt = {run.substeps:.3g} physics "
                              f"steps per control period, more than {MAX_SUBSTEPS:,}: raise physics_dt")
    links = expected_links(world)
    link_bytes = links * (BYTES_PER_LINK + run.rows * BYTES_PER_LINK_PERIOD)
    recording = recording_bytes(world)
    need, have = recording + link_bytes, RECORD_SHARE * physical_memory()
    if need > have:
        n, rows = world.team_size, run.rows
        every = f" (every {run.record_every}-th: run.record_every)" if run.record_every > 1 else ""
        if link_bytes > recording:
            key = "robots.comm_range"
            why = (f"the robots' links: about {links:.3g} a period at the deployment's density ({n:,} robots "
                   f"(robots.count and joins) with R_c = {world.comm_range:g} m (robots.comm_range) in "
                   "robots.deploy), each held while a period is computed and recorded for "
                   f"{rows:,} periods{every}")
        else:
            key = "robots.count" if n > rows else "run.duration"
            frames = f" x {run.samples} frames per period (run.frame_period)" if run.samples > 1 else ""
            why = (f"{n:,} robots (robots.count and joins) x {rows:,} periods (run.duration / "
                   f"run.control_period){every}{frames}")
        raise WorldCheckError(key, f"this run needs about {_gib(need)} ({why}), more than {_gib(have)} of "
                              "this machine's memory; [run] record_every = m records every m-th period")


def contact_depth(speed: float, accel: float, dt: float) -> tuple[float, float]:
    """How deep a disc driving at a wall at `speed` (m/s) goes in (m), at impact (the step of travel)
    and pushing on with `accel` (m/s^2), at physics step `dt` (s)."""
    regained = min(speed, accel * dt)
    return speed * dt, regained * dt / (1.0 - COLLISION_BIAS**dt) + COLLISION_SLOP


def top_speed(world: World) -> tuple[str, float]:
    """The key that caps a robot's speed and the speed its wheels can reach with `[noise] wheel` (a
    mixed team's fastest team's)."""
    tops = []
    for prefix, robots in zip(team_keys(world), world.teams, strict=True):
        wheels = robots.wheel_radius * robots.wheel_speed_max
        if robots.v_max is not None and robots.v_max <= wheels:
            tops.append((robots.v_max, f"{prefix}.v_max"))
        else:
            tops.append((wheels, f"{prefix}.wheel_speed_max"))
    top, key = max(tops)
    return key, top * (1.0 + WHEEL_SIGMAS * world.noise.wheel)


def check_step_travel(world: World) -> None:
    """Refuse a physical world whose robots could cross a wall (WorldCheckError naming the speed or
    acceleration key and run.physics_dt): the depth a disc goes into a wall, at impact and pushing on
    (`contact_depth`), must stay within MAX_STEP_TRAVEL of the radius."""
    robots, run = world.robots, world.run
    key, top = top_speed(world)
    noisy = f" with [noise] wheel = {world.noise.wheel:g}" if world.noise.wheel else ""
    dt = run.control_period / run.substeps
    allowed = MAX_STEP_TRAVEL * robots.radius
    over = allowed * (1.0 + 1e-9)  # a limit the message suggests is accepted despite rounding
    limit = f"more than {MAX_STEP_TRAVEL:g} x its radius (robots.radius = {robots.radius:g} m)"
    travel, pushed = contact_depth(top, robots.accel_max, dt)
    if travel > over:
        raise WorldCheckError(key, f"a robot at its top speed ({top:.3g} m/s, {key}{noisy}) moves "
                              f"{travel:.3g} m per physics step (run.physics_dt = {dt:.3g} s), {limit}: it "
                              "could pass through a wall; lower run.physics_dt to at most "
                              f"{allowed / top:.3g} s or the speed")
    if pushed > over:
        regained = min(top, robots.accel_max * dt)
        share = 1.0 - COLLISION_BIAS**dt
        raise WorldCheckError("robots.accel_max", f"a drive pushing into a wall regains {regained:.3g} m/s "
                              f"per physics step (robots.accel_max = {robots.accel_max:g} m/s^2, "
                              f"run.physics_dt = {dt:.3g} s{noisy}) and, the contact taking back "
                              f"{share:.0%} of the overlap a step, holds its disc {pushed:.3g} m deep in the "
                              f"wall, {limit}: it could pass through; lower robots.accel_max to at most "
                              f"{(allowed - COLLISION_SLOP) * share / (dt * dt):.3g} m/s^2 or run.physics_dt")


def world_warnings(world: World, physical: bool) -> list[str]:
    """What a valid world may still do wrong, one line each (the command line prints them): a
    `[safety]` layer whose robots can move farther in a period than their obstacle detector sees
    beyond their disc and clearance, which lets them hit what it never saw (robots in the physics:
    their top speed; ideal ones: robots.v_max, when they have one)."""
    out = []
    if world.safety is not None and (physical or world.robots.v_max is not None):
        key, top = top_speed(world) if physical else ("robots.v_max", world.robots.v_max)
        reach = top * world.run.control_period
        radius, clearance = world.robots.radius, world.safety.clearance
        ranges = world.safety.obstacles == "ranges"
        sensor, what = (("robots.range_sensor.max_range", "range sensor") if ranges else
                        ("robots.sensing_range", "obstacle detector"))
        sees = (world.robots.range_sensor.max_range if ranges else world.sensing_range) - radius - clearance
        if reach > sees:
            out.append(f"{sensor}: a robot may move {reach:.3g} m in a control period ({key} x "
                       f"run.control_period), farther than its {what} sees beyond its disc and "
                       f"clearance ({sees:.3g} m: {sensor} - robots.radius - safety.clearance): "
                       f"[safety] cannot keep it clear of what it has not seen; raise {sensor} "
                       f"to at least {reach + radius + clearance:.3g} m, or lower the speed or "
                       "run.control_period")
    return out
