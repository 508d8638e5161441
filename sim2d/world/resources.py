"""What a run of a world would ask of this machine and of its physics, checked before anything is allocated.

A world whose recording would not fit in this machine's memory, or whose
physics would take more steps per control period than `MAX_SUBSTEPS`, is
refused up front with a line that says how much it would need and which
keys drive it (`check_resources`, called by the loader). So is a physical
world whose robots could cross a wall (`check_step_travel`). pymunk finds
contacts after it moves the bodies, and a disc whose centre has crossed a
wall's centre line is pushed out on the far side. Two things take it
there, both measured with one `diff_drive` robot driving at a solid wall:

- the step of travel at top speed, v dt: a robot of radius 0.15 m hitting
  the wall at 20 m/s (0.33 m per step) went through for some start
  positions and not others;
- a drive pushing on against the wall: each physics step the contact
  stops the disc, the drive regains min(v, accel_max dt) of speed and
  moves the disc that much times dt deeper, and the contact's bias takes
  back half the overlap, so the disc settles 2 min(v, accel_max dt) dt deep
  (0.151 m measured for 0.150 m predicted at 4.5 m/s, accel_max =
  1000 m/s^2, dt = 1/60 s). With the default accel_max (4 m/s^2) that is
  2 mm; a drive of 6 m/s that regains its speed at once went through a
  wall at r = 0.15 m, one of 2.5 m/s at r = 0.05 m.

Both are kept to `MAX_STEP_TRAVEL` of the radius.
"""

from __future__ import annotations

import os

from sim2d.world.schema import World, WorldCheckError

MAX_STEP_TRAVEL = 0.5  # a robot at top speed moves at most this fraction of its radius per physics step
MAX_SUBSTEPS = 100_000  # physics steps per control period (control_period / physics_dt)
RECORD_SHARE = 0.8  # the recording may take at most this share of the machine's memory
# bytes recorded per robot and period: position 16, heading, speed, turn rate, coordination 8 each,
# alive 1, neighbour count 4, target 16, command speed and angle 16
BYTES_PER_ROBOT_PERIOD = 16 + 4 * 8 + 1 + 4 + 16 + 16
BYTES_PER_ROBOT_FRAME = 16 + 8 + 1  # frame position, heading, alive


def physical_memory() -> int:
    """This machine's memory in bytes."""
    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")


def recording_bytes(world: World) -> int:
    """Bytes of the arrays a run records (the links come on top, a few bytes per link and period)."""
    n, periods, samples = world.team_size, world.run.periods, world.run.samples
    frames = periods * samples + 1 if samples > 1 else 0
    sensor = world.robots.range_sensor
    per_period = BYTES_PER_ROBOT_PERIOD + (0 if sensor is None else 4 * sensor.rays)  # float32 readings
    return (periods + 1) * n * per_period + frames * n * BYTES_PER_ROBOT_FRAME


def _gib(b: float) -> str:
    return f"{b / 2**30:.3g} GiB"


def check_resources(world: World, physical: bool) -> None:
    """Refuse a world whose recording or physics this machine cannot hold (WorldCheckError)."""
    run = world.run
    if physical and run.substeps > MAX_SUBSTEPS:
        raise WorldCheckError("run.physics_dt", f"control_period / physics_dt = {run.substeps:.3g} physics "
                              f"steps per control period, more than {MAX_SUBSTEPS:,}: raise physics_dt")
    need, have = recording_bytes(world), RECORD_SHARE * physical_memory()
    if need > have:
        n, periods = world.team_size, run.periods
        key = "robots.count" if n > periods else "run.duration"
        frames = f" x {run.samples} frames per period (run.frame_period)" if run.samples > 1 else ""
        raise WorldCheckError(key, f"recording this run needs about {_gib(need)} ({n:,} robots (robots.count "
                              f"and joins) x {periods + 1:,} periods (run.duration / run.control_period)"
                              f"{frames}), more than {_gib(have)} of this machine's memory")


def check_step_travel(world: World) -> None:
    """Refuse a physical world whose robots could cross a wall (WorldCheckError naming the speed or
    acceleration key and run.physics_dt): the step of travel at top speed and the depth a drive
    pushing into a wall holds must each stay within MAX_STEP_TRAVEL of the radius."""
    robots, run = world.robots, world.run
    wheels = robots.wheel_radius * robots.wheel_speed_max
    if robots.v_max is not None and robots.v_max <= wheels:
        key, top = "robots.v_max", robots.v_max
    else:
        key, top = "robots.wheel_speed_max", wheels
    dt = run.control_period / run.substeps
    allowed = MAX_STEP_TRAVEL * robots.radius
    over = allowed * (1.0 + 1e-9)  # a limit the message suggests is accepted despite rounding
    limit = f"more than {MAX_STEP_TRAVEL:g} x its radius (robots.radius = {robots.radius:g} m)"
    travel = top * dt
    if travel > over:
        raise WorldCheckError(key, f"a robot at its top speed ({top:g} m/s, {key}) moves {travel:.3g} m per "
                              f"physics step (run.physics_dt = {dt:.3g} s), {limit}: it could pass through "
                              f"a wall; lower run.physics_dt to at most {allowed / top:.3g} s or the speed")
    regained = min(top, robots.accel_max * dt)
    depth = 2.0 * regained * dt
    if depth > over:
        raise WorldCheckError("robots.accel_max", f"a drive pushing into a wall regains {regained:.3g} m/s "
                              f"per physics step (robots.accel_max = {robots.accel_max:g} m/s^2, "
                              f"run.physics_dt = {dt:.3g} s) and holds its disc {depth:.3g} m deep in "
                              f"the wall, {limit}: it could pass through; lower robots.accel_max to at "
                              f"most {allowed / (2.0 * dt * dt):.3g} m/s^2 or run.physics_dt")
