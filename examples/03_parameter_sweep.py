"""03 A parameter sweep: the barrier gain g over a few seeds, with --set style overrides, each gain's
seeds run in lockstep (one Simulation of many seeds; each run equals its single run bit for bit)."""

from _short import SHORT, periods

import sim2d

seeds = range(2 if SHORT else 10)
for gain in (0.25, 0.5, 1.0):
    world = sim2d.load_world("barrier_landmarks", [periods(800, 100), f"controller.gain={gain}"])
    results = sim2d.Batch(world, seeds=seeds).run()
    formed = [r.metrics["formation_error"] < 1e-6 for r in results]
    print(f"gain {gain}: formed in {sum(formed)} of {len(formed)} seeds")
# more seeds, on every core or a cluster: `sim2d batch ... --grid controller.gain=0.25,0.5,1` (example 07)
