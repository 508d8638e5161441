"""03 A parameter sweep: the barrier gain g over a few seeds, with --set style overrides."""

from _short import SHORT, periods

import sim2d

for gain in (0.25, 0.5, 1.0):
    formed = []
    for seed in range(2 if SHORT else 10):
        world = sim2d.load_world("barrier_landmarks", [periods(800, 100), f"controller.gain={gain}",
                                                       f"run.seed={seed}"])
        formed.append(sim2d.simulate(world).metrics["formation_error"] < 1e-6)
    print(f"gain {gain}: formed in {sum(formed)} of {len(formed)} seeds")
