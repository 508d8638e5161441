"""The range sensor's cost against the physics of one control period, at 1,000 robots.

Scenario: 1,000 `diff_drive` robots in a 60 x 60 m solid arena with 20
square obstacles, each robot with 32 rays over a full turn to 5 m (about 3
other robots and some walls within reach of each). Timed, interleaved in
one process: one `RangeSensor.read` of every robot, and one control period
of the physics (60 physics steps of 1/60 s at T = 1 s, the robots driving
at 0.5 m/s).
Target: one read costs less than one control period of physics (issue 13).
Run: python -m benchmarks.range_sensor
"""

from __future__ import annotations

import time

import numpy as np

from benchmarks.common import median_times, report
from sim2d import Simulation, load_world

N, RAYS, RANGE = 1000, 32, 5.0


def world():
    rng = np.random.default_rng(0)
    corners = rng.uniform(2, 56, size=(20, 2))
    obstacles = ", ".join(f"{{ polygon = [[{x:.2f}, {y:.2f}], [{x + 2:.2f}, {y:.2f}], [{x + 2:.2f}, "
                          f"{y + 2:.2f}], [{x:.2f}, {y + 2:.2f}]] }}" for x, y in corners)
    return load_world("consensus_random_66", [
        f"robots.count={N}", "robots.model=diff_drive", "robots.speed=0.5", "run.duration=3",
        "robots.deploy.region=[[0.5, 0.5], [59.5, 0.5], [59.5, 59.5], [0.5, 59.5]]",
        "robots.deploy.connected=false", "arena={min = [0, 0], max = [60, 60]}",
        f"obstacle=[{obstacles}]",
        f"robots.range_sensor={{rays = {RAYS}, max_range = {RANGE}}}"])


def main() -> None:
    sim = Simulation(world())
    obs = sim.reset()
    lane = sim.lanes[0]
    state, alive = obs.state, obs.perception.alive
    present = np.ones(N, dtype=bool)

    def read() -> float:
        started = time.perf_counter()
        sim.range_sensor.read(state.position, state.heading, alive, present)
        return time.perf_counter() - started

    def physics() -> float:
        command = lane.controller.step(sim.observation.perception)
        started = time.perf_counter()
        sim.model.advance(command, alive, sim.world.run.control_period, sim.world.run.substeps)
        return time.perf_counter() - started

    reading, period = median_times([read, physics], repeats=5)
    report("range_sensor",
           f"{N} diff_drive robots, {RAYS} rays to {RANGE:g} m, 60 x 60 m arena with 20 obstacles; "
           "median of 5 interleaved rounds after a warm-up",
           ["what", "ms", "ratio to physics"],
           [["one read of every robot", 1e3 * reading, reading / period],
            ["physics of one control period (60 steps)", 1e3 * period, 1.0]])
    print(f"target: a read below one control period of physics: {'met' if reading < period else 'NOT met'}")


if __name__ == "__main__":
    main()
