"""What a run of a world would ask of this machine, estimated before anything is allocated.

A world whose recording would not fit in this machine's memory, or whose
physics would take more steps per control period than `MAX_SUBSTEPS`, is
refused up front with a line that says how much it would need and which
keys drive it (`check_resources`, called by the loader).
"""

from __future__ import annotations

import os

from sim2d.world.schema import World, WorldCheckError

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
    return (periods + 1) * n * BYTES_PER_ROBOT_PERIOD + frames * n * BYTES_PER_ROBOT_FRAME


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
